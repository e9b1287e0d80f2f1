#include "frdac/pipeline/pipeline.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <limits>
#include <chrono>
#include <cmath>
#include <fmt/format.h>
#include <stdexcept>

#include "frdac/core/closest_point.hpp"
#include "frdac/core/downsample.hpp"
#include "frdac/registration/spatial_grid.hpp"
#include "frdac/core/timer.hpp"
#include "frdac/pipeline/model_state.hpp"
#include "frdac/pipeline/teleop_state.hpp"

namespace frdac::pipeline {




/// Outcome of the newest frame, good or bad, for the supervisor on the haptic side.
struct FrdacPipeline::FrameEvent {
  std::uint64_t seq = 0;
  double t_capture = 0.0;
  double t_delivered = 0.0;
  bool ok = false;
  FaultCause cause = FaultCause::None;
  std::string reason;
};

std::string PipelineConfig::validate() const {
  if (camera_points < 3) return "camera_points must be >= 3";
  if (!(ctg_radius >= 0.0) || !std::isfinite(ctg_radius)) return "ctg_radius must be finite and >= 0";
  if (!(ctg_length >= 0.0) || !std::isfinite(ctg_length)) return "ctg_length must be finite and >= 0";
  if (!(tick_period > 0.0) || !std::isfinite(tick_period)) return "tick_period must be > 0";
  if (!(surgeon_speed > 0.0) || !std::isfinite(surgeon_speed)) return "surgeon_speed must be > 0";
  if (!(query_margin >= 0.0)) return "query_margin must be >= 0";
  if (!(max_command_lead > 0.0) || !std::isfinite(max_command_lead)) return "max_command_lead must be > 0";
  if (ryden_cloud_points < 1) return "ryden_cloud_points must be >= 1";
  if (ryden_uncapped_max_iterations < 1) return "ryden_uncapped_max_iterations must be >= 1";
  if (!(plausibility.min_singular > 0.0 && plausibility.min_singular < plausibility.max_singular))
    return "plausibility band must satisfy 0 < min_singular < max_singular";
  if (auto r = control::validate(controller); !r.empty()) return "controller: " + r;
  if (teleop.enabled) {
    if (auto r = teleop::validate(teleop.map); !r.empty()) return "teleop: " + r;
    if (!(teleop.fade_time > 0.0) || !std::isfinite(teleop.fade_time)) return "teleop: fade_time must be > 0";
  }
  if (auto r = control::validate(ryden); !r.empty()) return "ryden: " + r;
  if (prediction.enabled)
    if (auto r = pipeline::validate(prediction); !r.empty()) return "prediction: " + r;
  if (nonrigid.enabled) {
    if (nonrigid.source_points < 3 || nonrigid.target_points < 3) return "nonrigid: source_points and target_points must be >= 3";
    if (nonrigid.neighbours < 1 || nonrigid.neighbours > 16) return "nonrigid: neighbours must be in [1, 16]";
    if (!(nonrigid.max_displacement > 0.0)) return "nonrigid: max_displacement must be > 0";
    if (auto r = nonrigid::validate(nonrigid.bcpp.bcpd); !r.empty()) return "nonrigid: " + r;
  }
  return {};
}

namespace {

control::VirtualSurgeonConfig surgeon_config(const PipelineConfig& c) {
  control::VirtualSurgeonConfig s = c.surgeon;
  s.stride_max = c.surgeon_speed * c.tick_period;
  return s;
}

control::DissipativeConfig controller_config(const PipelineConfig& c) {
  control::DissipativeConfig d = c.controller;
  // The DIBS query reports v_pen tool -> tissue (Algorithm 1's FRDAC branch); the baseline wiring
  // feeds HIP -> proxy (away from the tissue). Each method tells the controller which it sends.
  d.v_pen_points_to = c.method == Method::Ours ? control::PenAxis::tissue : control::PenAxis::tool;
  return d;
}

bool finite(const Vec3& v) { return v.allFinite(); }

/// For every query point: the `k` nearest of the points `grid` was built on (growing-radius search)
/// and normalised inverse-square-distance weights.
void bind_to_nearest(const std::vector<Vec3>& queries, int k, const registration::SpatialGrid& grid, double start_radius,
                     std::vector<std::int32_t>& idx, std::vector<double>& w) {
  const std::size_t K = static_cast<std::size_t>(k);
  idx.assign(queries.size() * K, 0);
  w.assign(queries.size() * K, 0.0);
  std::vector<std::pair<double, int>> found;
  for (std::size_t q = 0; q < queries.size(); ++q) {
    found.clear();
    for (double r = start_radius; found.size() < K; r *= 2.0) {
      found.clear();
      grid.for_each_in_radius(queries[q], r, [&](int i, double d2) { found.emplace_back(d2, i); });
      if (r > 1e3) break;  // fewer source points than k: take what exists
    }
    const std::size_t n = std::min(K, found.size());
    if (n == 0) throw std::invalid_argument("pipeline: non-rigid binding found no model point");
    std::partial_sort(found.begin(), found.begin() + static_cast<std::ptrdiff_t>(n), found.end());
    double sum = 0.0;
    for (std::size_t j = 0; j < K; ++j) {
      const auto& [d2, i] = found[std::min(j, n - 1)];
      const double wj = j < n ? 1.0 / std::max(d2, 1e-12) : 0.0;
      idx[q * K + j] = i;
      w[q * K + j] = wj;
      sum += wj;
    }
    for (std::size_t j = 0; j < K; ++j) w[q * K + j] /= sum;
  }
}

SupervisorConfig supervisor_config(const PipelineConfig& c) {
  SupervisorConfig s = c.supervisor;
  if (c.method == Method::Ours && c.bound.enabled && s.max_error_bound <= 0.0) s.max_error_bound = c.bound.max_bound;
  return s;
}

}  // namespace

FrdacPipeline::FrdacPipeline(const PipelineConfig& config, PipelineInputs inputs)
    : config_(config),
      inputs_(std::move(inputs)),
      controller_(controller_config(config)),
      proxy_(config.ryden),
      surgeon_(surgeon_config(config)),
      supervisor_(supervisor_config(config)) {
  if (auto r = config_.validate(); !r.empty()) throw std::invalid_argument("pipeline config: " + r);
  if (inputs_.reference_model.empty()) throw std::invalid_argument("pipeline: empty reference trajectory");
  if (!all_finite(inputs_.reference_model)) throw std::invalid_argument("pipeline: non-finite reference trajectory");
  if (inputs_.cloud_model.size() < 3) throw std::invalid_argument("pipeline: the registration model cloud has fewer than 3 points");
  if (auto r = validate(inputs_.cloud_model); !r.empty()) throw std::invalid_argument("pipeline: model cloud: " + r);
  if (!inputs_.T_psmbase_camera.matrix().allFinite()) throw std::invalid_argument("pipeline: non-finite T_psmbase_camera");
  if (config_.method == Method::Ours) {
    if (auto r = validate(inputs_.mesh_model); !r.empty()) throw std::invalid_argument("pipeline: model mesh: " + r);
  }
  config_.surgeon = surgeon_config(config_);
  local_errors_ = LocalErrorTracker(config_.bound);
  if (config_.method == Method::Ryden && config_.ryden_uncapped_every > 0) {
    control::RydenConfig uc = config_.ryden;
    uc.max_iterations = config_.ryden_uncapped_max_iterations;
    uncapped_ = std::make_unique<control::RydenProxy>(uc);
  }
  config_.controller = controller_config(config_);
  tracker_ = std::make_unique<registration::RegistrationTracker>(inputs_.cloud_model, config_.registration);
  if (config_.method == Method::Ours) {
    dibs_ = std::make_unique<proximity::ProximityModel>(inputs_.mesh_model, config_.dibs);
    scratch_vertices_.resize(inputs_.mesh_model.vertices.size());
    if (config_.nonrigid.enabled) {
      // Uniform subset of the model cloud; every mesh vertex and reference point is bound to it once.
      const PointCloud sub = downsample_uniform(inputs_.cloud_model, config_.nonrigid.source_points);
      nr_.source = sub.points;
      registration::SpatialGrid grid;
      grid.build(nr_.source, 0.01);
      bind_to_nearest(inputs_.mesh_model.vertices, config_.nonrigid.neighbours, grid, 0.005, nr_.mesh_idx, nr_.mesh_w);
      bind_to_nearest(inputs_.reference_model, config_.nonrigid.neighbours, grid, 0.02, nr_.ref_idx, nr_.ref_w);
      nr_displacement_.resize(nr_.source.size());
    }
    Vec3 c = Vec3::Zero();
    for (const auto& v : inputs_.mesh_model.vertices) c += v;
    model_centroid_ = c / static_cast<double>(inputs_.mesh_model.vertices.size());
    control_points_ = MotionPredictor::control_points_of(inputs_.mesh_model.vertices);
    if (config_.bound.enabled) {
      if (!inputs_.cloud_model.has_normals())
        throw std::invalid_argument("pipeline: the error bound needs the model cloud's normals");
      model_grid_.build(inputs_.cloud_model.points, 0.005);
      tre_ = CalibrationTre(inputs_.calibration_fiducials_R, inputs_.calibration_fre);
    }
    if (config_.prediction.enabled) {
      predictor_ = std::make_unique<MotionPredictor>(config_.prediction, control_points_);
      predicted_reference_.resize(inputs_.reference_model.size());
    }
  } else {
    Vec3 c = Vec3::Zero();
    for (const auto& v : inputs_.cloud_model.points) c += v;
    model_centroid_ = c / static_cast<double>(inputs_.cloud_model.size());
  }
  if (config_.teleop.enabled) teleop_ = std::make_unique<TeleopState>(config_);
  reset(0.0);
}

FrdacPipeline::~FrdacPipeline() = default;


double FrdacPipeline::model_features_ms() const { return tracker_->model_features_ms(); }

std::vector<Vec3> FrdacPipeline::reference_R() const {
  auto s = state_.load();
  return s ? s->reference_R : std::vector<Vec3>{};
}

Affine3 FrdacPipeline::T_psmbase_model() const {
  auto s = state_.load();
  return s ? s->T_psmbase_model : Affine3::Identity();
}

void FrdacPipeline::reset(double t0) {
  surgeon_.reset();
  controller_.reset();
  proxy_.reset();
  if (uncapped_) uncapped_->reset();
  ticks_ = 0;
  query_.reset();
  supervisor_.reset(t0);
  have_prev_tip_ = false;
  have_command_ = false;
  last_outward_.setZero();
  blocked_ = false;
  blocked_normal_.setZero();
  if (teleop_) teleop_ = std::make_unique<TeleopState>(config_);
  // A model published before the reset stays valid: tell the supervisor about it again.
  seen_event_ = 0;
  current_.reset();
}

bool FrdacPipeline::refine_nonrigid(const PointCloud& cloud_ds, const Affine3& T_camera_model, FrameReport& rep) {
  Stopwatch sw;
  const NonrigidConfig& c = config_.nonrigid;
  const PointCloud target = downsample_uniform(cloud_ds, c.target_points);
  const auto r = nonrigid::register_bcpd_pp(nr_.source, target.points, c.bcpp, T_camera_model);
  rep.nonrigid_ms = sw.elapsed_ms();
  if (!r.ok() || r.deformed.size() != nr_.source.size()) {
    rep.nonrigid_reason = fmt::format("BCPD++ {}: {}", nonrigid::to_string(r.status), r.reason);
    return false;
  }
  double worst = 0.0;
  for (std::size_t j = 0; j < nr_.source.size(); ++j) {
    nr_displacement_[j] = r.deformed[j] - T_camera_model * nr_.source[j];
    const double d = nr_displacement_[j].norm();
    worst = std::isfinite(d) ? std::max(worst, d) : std::numeric_limits<double>::infinity();
  }
  rep.nonrigid_max_displacement = worst;
  if (!(worst <= c.max_displacement)) {
    rep.nonrigid_reason = fmt::format("BCPD++ displacement {:.1f} mm above the {:.1f} mm bound: kept the tracked transform",
                                      worst * 1e3, c.max_displacement * 1e3);
    return false;
  }
  return true;
}

void FrdacPipeline::retire(std::shared_ptr<const ModelState> old) noexcept {
  if (!old) return;
  const std::size_t t = retired_.tail.load(std::memory_order_relaxed);
  if (t - retired_.head.load(std::memory_order_acquire) < RetiredRing::kSlots) {
    retired_.slot[t % RetiredRing::kSlots] = std::move(old);  // the slot is empty: nothing is freed here
    retired_.tail.store(t + 1, std::memory_order_release);
  }
  // else the ring is full (eight model changes without a camera frame cannot happen: every change is
  // a frame); `old` is then released here, the only case in which the tick frees a state.
}

void FrdacPipeline::drain_retired() noexcept {
  const std::size_t t = retired_.tail.load(std::memory_order_acquire);
  for (std::size_t h = retired_.head.load(std::memory_order_relaxed); h != t; ++h) {
    retired_.slot[h % RetiredRing::kSlots].reset();
    retired_.head.store(h + 1, std::memory_order_release);
  }
}

void FrdacPipeline::publish_event(const FrameReport& rep, bool ok) {
  auto ev = std::make_shared<FrameEvent>();
  ev->seq = next_event_++;
  ev->t_capture = rep.t_capture;
  ev->t_delivered = rep.t_delivered;
  ev->ok = ok;
  ev->cause = rep.cause;
  ev->reason = rep.reason;
  event_.store(std::move(ev));
}

std::string FrdacPipeline::implausible_reason(const Affine3& T_camera_model, const Affine3& T_psmbase_model) const {
  Eigen::JacobiSVD<Mat3> svd(T_camera_model.linear());
  const Vec3 sv = svd.singularValues();
  const Vec3 centroid_R = T_psmbase_model * model_centroid_;
  if (!T_psmbase_model.matrix().allFinite()) return "non-finite transform";
  if (T_camera_model.linear().determinant() <= 0.0) return "reflection (det <= 0)";
  if (sv(2) < config_.plausibility.min_singular || sv(0) > config_.plausibility.max_singular)
    return fmt::format("singular values {:.3f}..{:.3f} outside [{:.2f}, {:.2f}]", sv(2), sv(0),
                       config_.plausibility.min_singular, config_.plausibility.max_singular);
  if (have_good_ && (centroid_R - last_centroid_R_).norm() > config_.plausibility.max_jump)
    return fmt::format("model jumped {:.1f} mm since the last good frame", (centroid_R - last_centroid_R_).norm() * 1e3);
  return {};
}

std::optional<Affine3> FrdacPipeline::model_used_at(double t_capture) const {
  if (!config_.bound.enabled || !prev_model_) return std::nullopt;
  bool predicted = false;
  Similarity3 dT;
  if (prev_prediction_ && prev_prediction_->ok()) dT = prev_prediction_->correction(t_capture, &predicted);
  return predicted ? Affine3(dT.affine() * *prev_model_) : *prev_model_;
}

Vec3 FrdacPipeline::displaced(const std::vector<std::int32_t>& idx, const std::vector<double>& w, std::size_t i) const {
  const std::size_t K = static_cast<std::size_t>(config_.nonrigid.neighbours);
  Vec3 d = Vec3::Zero();
  for (std::size_t j = 0; j < K; ++j) d += w[i * K + j] * nr_displacement_[static_cast<std::size_t>(idx[i * K + j])];
  return Vec3(inputs_.T_psmbase_camera.linear() * d);  // camera -> R (a direction)
}

bool FrdacPipeline::update_ours_model(const PointCloud& cloud_ds, double t_capture, const Affine3& T_psmbase_model,
                                      const std::optional<Affine3>& T_used_now, bool nonrigid, ModelState& state,
                                      FrameReport& rep) {
  const auto& V = inputs_.mesh_model.vertices;
  const Mat3 L = T_psmbase_model.linear();
  const Vec3 t = T_psmbase_model.translation();
  // A similarity registration moves the AC mesh rigidly and scales it: DIBS follows it by pose
  // (O(1), exact); anything else (affine refinement) needs the certified refit.
  const double det = L.determinant();
  const double scale = det > 0.0 ? std::cbrt(det) : 0.0;
  const bool similarity =
      !nonrigid && config_.dibs_pose_update && scale > 0.0 &&
      (L.transpose() * L - scale * scale * Mat3::Identity()).cwiseAbs().maxCoeff() <= 1e-9 * scale * scale;
  proximity::UpdateResult up;
  if (similarity) {
    if (!dibs_base_is_model_) {  // the base was overwritten by an affine frame: restore it with the pose, one publish
      up = dibs_->update(V, {scale, L / scale, t});
      dibs_base_is_model_ = up.status == proximity::UpdateStatus::Ok;
    } else {
      up = dibs_->update_pose({scale, L / scale, t});
    }
    rep.dibs_posed = true;
    if (config_.bound.enabled) measure_motion(t_capture, T_psmbase_model, state);
    if (predictor_) state.prediction = predictor_->push(t_capture, T_psmbase_model);
    if (config_.bound.enabled) prev_prediction_ = state.prediction;
  } else {
    if (predictor_) predictor_->reset();  // the prediction models similarity motion only
    prediction_errors_.clear();
    if (config_.bound.enabled) {
      measure_motion(t_capture, T_psmbase_model, state);
      prev_prediction_.reset();
    }
  }
  if (config_.bound.enabled) local_error(cloud_ds, T_psmbase_model, T_used_now, t_capture, state);
  if (!similarity) {  // affine or non-rigid: transform the vertices and refit
    for (std::size_t i = 0; i < V.size(); ++i)
      scratch_vertices_[i] = L * V[i] + t + (nonrigid ? displaced(nr_.mesh_idx, nr_.mesh_w, i) : Vec3::Zero());
    rep.nonrigid_applied = nonrigid;
    up = dibs_->update(scratch_vertices_);
    dibs_base_is_model_ = false;
  }
  state.dibs_version = up.version;
  if (up.status != proximity::UpdateStatus::Ok) {
    rep.cause = FaultCause::RegistrationImplausible;
    rep.reason = "DIBS update rejected the model: " + up.reason;
    return false;
  }
  if (config_.rebuild_on_stretch && up.rebuild_recommended) {
    dibs_->rebuild();
    rep.rebuilt = true;
  }
  return true;
}

FrameReport FrdacPipeline::on_camera_frame(const PointCloud& cloud_camera, double t_delivered) noexcept {
  drain_retired();
  FrameReport rep;
  Stopwatch total;
  rep.t_capture = cloud_camera.stamp;
  rep.t_delivered = t_delivered;
  auto fail = [&](FaultCause cause, std::string reason) {
    rep.cause = cause;
    rep.reason = std::move(reason);
    publish_event(rep, false);
    rep.total_ms = total.elapsed_ms();
    return rep;
  };
  try {
    // 1. Validate at the boundary.
    if (cloud_camera.empty()) return fail(FaultCause::RegistrationFailed, "empty camera cloud");
    PointCloud clean;
    const PointCloud* input = &cloud_camera;
    if (!all_finite(cloud_camera.points)) {
      // Drop non-finite points (a sensor glitch must not poison the k-d trees); report it.
      clean.stamp = cloud_camera.stamp;
      clean.points.reserve(cloud_camera.size());
      for (const auto& p : cloud_camera.points)
        if (p.allFinite()) clean.points.push_back(p);
      input = &clean;
      if (clean.size() < 3) return fail(FaultCause::NonFiniteInput, "camera cloud has fewer than 3 finite points");
    }
    // 2. Registration (AC generation).
    Stopwatch sw;
    const PointCloud cloud_ds = downsample_uniform(*input, config_.camera_points);
    rep.registration = tracker_->update(cloud_ds);
    rep.registration_ms = sw.elapsed_ms();
    if (rep.registration.status == registration::TrackStatus::Failed || !rep.registration.has_model)
      return fail(FaultCause::RegistrationFailed,
                  rep.registration.reason.empty() ? "registration failed" : rep.registration.reason);
    // 3. Plausibility of the new model.
    const Affine3 T_camera_model = rep.registration.T_camera_model;
    const Affine3 T_psmbase_model = inputs_.T_psmbase_camera * T_camera_model;
    if (std::string why = implausible_reason(T_camera_model, T_psmbase_model); !why.empty())
      return fail(FaultCause::RegistrationImplausible, std::move(why));
    last_centroid_R_ = T_psmbase_model * model_centroid_;
    rep.T_psmbase_model = T_psmbase_model;
    const std::optional<Affine3> T_used_now = model_used_at(cloud_camera.stamp);
    // 4. Model update: the reference and (ours) the AC mesh in R with the DIBS refit (double-buffered),
    // or (Rydén) the downsampled cloud in R.
    auto state = std::make_shared<ModelState>();
    state->T_psmbase_model = T_psmbase_model;
    state->t_capture = cloud_camera.stamp;
    state->registration_ms = rep.registration_ms;
    sw.reset();
    // 4a. Non-rigid refinement (optional): displacement of each registered model point vs the
    // tracked transform, in the camera frame; applied to the mesh and the reference.
    const bool nonrigid = config_.method == Method::Ours && config_.nonrigid.enabled && refine_nonrigid(cloud_ds, T_camera_model, rep);
    state->reference_R.reserve(inputs_.reference_model.size());
    for (std::size_t i = 0; i < inputs_.reference_model.size(); ++i)
      state->reference_R.push_back(T_psmbase_model * inputs_.reference_model[i] +
                                   (nonrigid ? displaced(nr_.ref_idx, nr_.ref_w, i) : Vec3::Zero()));
    if (config_.method == Method::Ours) {
      if (!update_ours_model(cloud_ds, cloud_camera.stamp, T_psmbase_model, T_used_now, nonrigid, *state, rep))
        return fail(rep.cause, rep.reason);
    } else {
      const PointCloud small = downsample_uniform(*input, config_.ryden_cloud_points);
      state->cloud_R.reserve(small.size());
      for (const auto& p : small.points) state->cloud_R.push_back(inputs_.T_psmbase_camera * p);
    }
    rep.model_update_ms = sw.elapsed_ms();
    state->version = next_version_++;
    state->published = std::chrono::steady_clock::now();
    rep.version = state->version;
    state_.store(std::move(state));
    have_good_ = true;
    rep.ok = true;
    publish_event(rep, true);
  } catch (const std::exception& e) {
    rep.ok = false;
    rep.cause = FaultCause::RegistrationFailed;
    rep.reason = std::string("exception in the camera half: ") + e.what();
    publish_event(rep, false);
  }
  rep.total_ms = total.elapsed_ms();
  return rep;
}

/// The values one tick's stages share.
struct FrdacPipeline::TickState {
  bool finite_all = false;  // every input and intermediate of this tick is usable
  double clearance = std::numeric_limits<double>::infinity();  // the method's clearance for the supervisor
  Vec3 outward = Vec3::Zero();  // the constraint's outward direction
  control::TargetUpdate tu;
  control::DissipativeInput din;
  // What the controller integrates and its motion gate sees: the tool's own motion and the target
  // direction (virtual surgeon), or the hand's motion mapped to R and the hand's goal (teleoperation).
  Vec3 dx_ctl = Vec3::Zero(), v_mov = Vec3::Zero();
  double move_distance = std::numeric_limits<double>::infinity();
  Similarity3 dT;                // the motion prediction to this tick's time
  bool use_prediction = false;
  std::span<const Vec3> used_reference;  // the reference this tick tracked (for d_reference_curve)
};

TickOutput FrdacPipeline::tick(const TickInput& in) noexcept {
  TickOutput out;
  const auto t_start = std::chrono::steady_clock::now();
  double measurement_s = 0.0;             // the uncapped proxy's time: not part of this tick's cost
  const bool sample_uncapped = uncapped_ && (ticks_++ % config_.ryden_uncapped_every == 0);
  out.command = in.setpoint;  // default: hold the setpoint

  adopt_newest(out, measurement_s);

  const bool inputs_finite = finite(in.tip) && finite(in.setpoint) && finite(in.rcm) && std::isfinite(in.t);
  const Vec3 dx_tool = (have_prev_tip_ && inputs_finite) ? Vec3(in.tip - prev_tip_) : Vec3::Zero();
  if (inputs_finite) {
    prev_tip_ = in.tip;
    have_prev_tip_ = true;
  }

  TickState ts;
  ts.finite_all = inputs_finite;
  ts.outward = last_outward_;
  ts.dx_ctl = dx_tool;
  if (config_.teleop.enabled) teleop_begin(in, inputs_finite, ts.dx_ctl, ts.v_mov, ts.move_distance);
  if (current_ && inputs_finite) {
    update_target(in, ts, out);
    // 3. AC evaluation.
    if (config_.method == Method::Ours) evaluate_ours(in, ts, out);
    else evaluate_ryden(in, ts, out, sample_uncapped, measurement_s);
    // 4. Enforcement: the dissipative controller (runs every tick; releases itself outside).
    const control::DissipativeOutput ctl = controller_.update(ts.din);
    if (!ctl.ok() && !ts.din.none_in_range) ts.finite_all = ts.finite_all && ctl.ok();
    out.force = ctl.force;
    if (!finite(out.force)) {
      out.force.setZero();
      ts.finite_all = false;
    }
  }
  if (ts.outward.allFinite() && ts.outward.squaredNorm() > 0.5) last_outward_ = ts.outward;
  blocked_ = out.violation && ts.finite_all && ts.outward.allFinite() && ts.outward.squaredNorm() > 0.5;
  if (blocked_) blocked_normal_ = ts.outward.normalized();

  // 5. Supervisor decides what the robot may do.
  const SafetyDecision dec = supervisor_.on_tick(in.t, ts.finite_all, ts.clearance, out.bound.total);
  out.safety = dec.state;
  if (teleop_) {
    // 6'. Teleoperation: the faded force for the hand, the backstopped goal for the PSM.
    teleop_finish(in, inputs_finite, current_ && ts.finite_all, dec,
                  config_.controller.d_safe + (config_.bound.enabled ? out.bound.total + out.local_offset : 0.0), out);
  } else {
    surgeon_command(in, dec, ts, inputs_finite, out);
  }
  if (config_.bound.enabled && inputs_finite) {
    // Where the camera half measures the local offset: around the tip. (Centred on the model's
    // closest point instead, the tool's own occlusion leaves a biased sample: the misses rose
    // 5-15x in the dynamic scenarios.)
    tool_x_.store(in.tip.x(), std::memory_order_relaxed);
    tool_y_.store(in.tip.y(), std::memory_order_relaxed);
    tool_z_.store(in.tip.z(), std::memory_order_relaxed);
  }
  out.tick_cost_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count() - measurement_s;
  if (config_.measure_reference_curve && !ts.used_reference.empty())
    out.d_reference_curve = distance_to_closed_polyline(in.tip, ts.used_reference);
  return out;
}

void FrdacPipeline::adopt_newest(TickOutput& out, double& measurement_s) noexcept {
  if (auto ev = event_.load(); ev && ev->seq != seen_event_) {
    seen_event_ = ev->seq;
    supervisor_.on_frame(ev->t_capture, ev->t_delivered, ev->ok, ev->cause, ev->reason);
  }
  if (auto s = state_.load(); s && (!current_ || s->version != current_->version)) {
    retire(std::move(current_));
    current_ = std::move(s);
    out.new_model = true;
    out.registration_ms = current_->registration_ms;
    out.model_wall_age_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - current_->published).count();
    if (config_.method == Method::Ryden) {
      out.cloud_build_s = proxy_.set_cloud(std::span<const Vec3>(current_->cloud_R)).build_time_s;
      if (uncapped_) {
        const auto t_m = std::chrono::steady_clock::now();
        uncapped_->set_cloud(std::span<const Vec3>(current_->cloud_R));
        measurement_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_m).count();
      }
    }
  }
  out.have_model = current_ != nullptr;
  out.model_version = current_ ? current_->version : 0;
}

void FrdacPipeline::update_target(const TickInput& in, TickState& ts, TickOutput& out) noexcept {
  if (current_->prediction && current_->prediction->ok())
    ts.dT = current_->prediction->correction(in.t, &ts.use_prediction);
  std::span<const Vec3> reference(current_->reference_R);
  if (ts.use_prediction && predicted_reference_.size() == current_->reference_R.size()) {
    for (std::size_t i = 0; i < predicted_reference_.size(); ++i)
      predicted_reference_[i] = ts.dT * current_->reference_R[i];
    reference = std::span<const Vec3>(predicted_reference_);
    out.predicted = true;
  } else {
    ts.use_prediction = false;
  }
  // Teleoperation: the operator has reached a target when the hand's mapped goal has (the
  // backstop may hold the tool itself short of a target inside the engaged zone).
  // The virtual surgeon's blocked rule sees the constraint as it was on the previous tick.
  ts.tu = teleop_ ? surgeon_.update_target(reference, teleop_->goal)
                  : surgeon_.update_target(reference, in.tip, blocked_ ? &blocked_normal_ : nullptr);
  ts.used_reference = reference;
  out.reached_blocked = ts.tu.reached_blocked;
  out.target_index = ts.tu.index;
  out.target = ts.tu.target;
  out.finished = ts.tu.finished;
  if (!config_.teleop.enabled) {
    ts.v_mov = ts.tu.v_mov;
    ts.move_distance = ts.tu.distance;
  }
}

void FrdacPipeline::evaluate_ours(const TickInput& in, TickState& ts, TickOutput& out) noexcept {
  const auto t_ac = std::chrono::steady_clock::now();
  control::DissipativeInput& din = ts.din;
  // The constraint engages at d_safe + give + m(t): the query must see that far (m as it is now,
  // not capped), and the controller sees the clearance less give + m.
  const bool bounded = config_.bound.enabled;
  if (bounded) out.bound = error_bound(in, ts.use_prediction);
  const double m = bounded ? out.bound.total + config_.bound.give : 0.0;
  if (!std::isfinite(m)) ts.finite_all = false;  // unknown error: the supervisor holds, zero force
  // The local refit: the model shifted by o_k along its normal at the tool (clearance - o_k).
  const double o = bounded ? current_->local_offset : 0.0;
  out.local_offset = o;
  const double max_clearance =
      config_.controller.d_safe + (std::isfinite(m) ? m : 0.0) + std::max(0.0, o) + config_.query_margin;
  const auto q = query_tool(query_, in.tip, in.rcm, max_clearance, ts.dT, ts.use_prediction);
  if (!ts.use_prediction) out.predicted = false;
  // Teleoperation renders the constraint at the hand's mapped goal: at the backstopped tool the
  // penetration is gone and the hand would feel nothing (docs/teleop.md, "Rendering").
  const proximity::ProximityResult* qr = &q;
  if (teleop_) {
    teleop_->dT = ts.dT;
    teleop_->use_prediction = ts.use_prediction;
    teleop_->goal_query = query_tool(teleop_->goal_query_state, teleop_->goal, in.rcm, max_clearance, ts.dT,
                                     teleop_->use_prediction);
    qr = &teleop_->goal_query;
  }
  out.ac_eval_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_ac).count();
  din.v_mov = ts.v_mov;
  din.target_distance = ts.move_distance;
  din.dx = ts.dx_ctl;
  din.period = config_.tick_period;
  if (q.status == proximity::QueryStatus::Ok) {
    out.d_min = q.d_min - o;
    out.d_phantom = q.d_min - o;
    out.p_tool = q.p_tool;
    out.p_tissue = q.p_tissue;
    ts.clearance = q.d_min - o;
    ts.outward = -q.direction;
    out.violation = q.d_min - o <= config_.controller.d_safe + m;
  } else if (q.status == proximity::QueryStatus::NoneInRange) {
    out.d_phantom = max_clearance - std::max(0.0, o);  // at least this far: logged as the cut-off
  }
  if (qr->status == proximity::QueryStatus::Ok) {
    din.d_min = qr->d_min - o - m;
    din.v_pen = qr->v_pen;
  } else if (qr->status == proximity::QueryStatus::NoneInRange) {
    din.none_in_range = true;
  }
  if ((q.status != proximity::QueryStatus::Ok && q.status != proximity::QueryStatus::NoneInRange) ||
      (qr->status != proximity::QueryStatus::Ok && qr->status != proximity::QueryStatus::NoneInRange))
    ts.finite_all = false;  // invalid query input or empty model: safe output
}

void FrdacPipeline::evaluate_ryden(const TickInput& in, TickState& ts, TickOutput& out, bool sample_uncapped,
                                   double& measurement_s) noexcept {
  const auto t_ac = std::chrono::steady_clock::now();
  // The uncapped proxy starts from the loop proxy's state, so a sample times this one evaluation
  // without the cap (not the motion of every tick since the last sample).
  if (sample_uncapped) {
    if (proxy_.has_proxy()) uncapped_->set_proxy(proxy_.proxy());
    else uncapped_->reset();
  }
  // Teleoperation: the HIP is the hand's mapped goal (the proxy is then the backstopped goal).
  const Vec3 hip = teleop_ ? teleop_->goal : in.tip;
  const auto pr = proxy_.evaluate(hip);
  if (teleop_) teleop_->ryden_goal = pr;
  out.ac_eval_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_ac).count();
  if (sample_uncapped) {
    const auto t_m = std::chrono::steady_clock::now();
    const auto upr = uncapped_->evaluate(hip);
    const double dt_m = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_m).count();
    out.ac_eval_uncapped_s = dt_m;
    out.proxy_iterations_uncapped = upr.iterations;
    measurement_s += dt_m;
  }
  out.proxy_iterations = pr.iterations;
  out.d_phantom = proxy_.nearest_point_distance(in.tip);
  out.p_tool = pr.hip;
  out.p_tissue = pr.proxy;
  out.violation = pr.violation;
  if (pr.violation) ts.outward = pr.v_pen;
  ts.clearance = std::isfinite(out.d_phantom) ? out.d_phantom - config_.ctg_radius
                                              : std::numeric_limits<double>::infinity();
  ts.din = control::controller_input_from_proxy(pr, config_.controller, ts.v_mov, ts.move_distance, ts.dx_ctl,
                                                config_.tick_period);
  if (pr.status == control::ProxyStatus::bad_input) ts.finite_all = false;
}

void FrdacPipeline::surgeon_command(const TickInput& in, const SafetyDecision& dec, const TickState& ts,
                                    bool inputs_finite, TickOutput& out) noexcept {
  if (!dec.allow_constraint) out.force.setZero();
  if (current_ && inputs_finite && dec.allow_target_motion) {
    const auto step = surgeon_.step(in.tip, ts.tu.target, out.violation, out.force);
    out.step_kind = step.kind;
    out.dx = step.dx * dec.speed_scale;
  } else if (dec.state == SafetyState::Retreat && inputs_finite && last_outward_.squaredNorm() > 0.5) {
    out.dx = surgeon_.config().stride_max * last_outward_.normalized();
    out.step_kind = control::StepKind::constrained;
  } else {
    out.dx.setZero();
    out.step_kind = inputs_finite ? control::StepKind::finished : control::StepKind::invalid;
    if (!(current_ && inputs_finite)) out.step_kind = control::StepKind::invalid;
  }
  if (!finite(out.dx)) out.dx.setZero();
  // The command integrates the steps. Adding dx to the *reported* setpoint instead would lose all
  // but one step per command latency (the setpoint only moves once a command has arrived), i.e.
  // the arm would crawl at stride / latency. The lead over the setpoint is bounded, and the command
  // snaps back to the setpoint whenever the robot must not move.
  if (finite(in.setpoint)) {
    if (!have_command_ || dec.state == SafetyState::Stopped || !finite(command_)) {
      command_ = in.setpoint;
      have_command_ = true;
    }
    command_ += out.dx;
    const Vec3 lead = command_ - in.setpoint;
    if (lead.norm() > config_.max_command_lead) command_ = in.setpoint + lead * (config_.max_command_lead / lead.norm());
    out.command = command_;
  }
}

proximity::ProximityResult FrdacPipeline::query_tool(proximity::CapsuleQuery& query, const Vec3& tip, const Vec3& rcm,
                                                     double max_clearance, const Similarity3& dT,
                                                     bool& use_prediction) const noexcept {
  proximity::Capsule ctg;
  ctg.p0 = tip;
  const Vec3 back = rcm - tip;
  const double len = back.norm();
  ctg.p1 = len > 1e-9 ? Vec3(tip + back * (std::min(config_.ctg_length, len) / len)) : tip;
  ctg.radius = config_.ctg_radius;
  proximity::QueryOptions opt;
  opt.max_clearance = max_clearance;
  opt.v_pen_points_to = proximity::VPenPointsTo::Tissue;
  // Under the predicted correction dT (a similarity, scale s) the mesh is dT(mesh): query the
  // published mesh with dT^-1(capsule) (radius / s) and map the answer back (distances x s).
  proximity::Capsule qc = ctg;
  proximity::QueryOptions qopt = opt;
  if (use_prediction) {
    const Similarity3 inv = dT.inverse();
    qc.p0 = inv * ctg.p0;
    qc.p1 = inv * ctg.p1;
    qc.radius = ctg.radius / dT.s;
    qopt.max_clearance = opt.max_clearance / dT.s;
  }
  auto q = query.query(*dibs_, qc, qopt);
  if (use_prediction && q.snapshot_version != current_->dibs_version) {
    // The camera half has published the next mesh but not yet its state: the prediction of this
    // state does not apply to that mesh. Use the newer mesh as it is (consistent on its own).
    use_prediction = false;
    q = query.query(*dibs_, ctg, opt);
  }
  if (use_prediction && q.status == proximity::QueryStatus::Ok) {
    q.d_min *= dT.s;
    q.d_axis *= dT.s;
    q.p_axis = dT * q.p_axis;
    q.p_tool = dT * q.p_tool;
    q.p_tissue = dT * q.p_tissue;
    q.v_pen = dT.R * q.v_pen;
    q.direction = dT.R * q.direction;
  }
  return q;
}

}  // namespace frdac::pipeline
