#include "frdac/study/runner.hpp"
#include "frdac/study/config_mapping.hpp"
#include "frdac/study/world.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <deque>
#include <filesystem>
#include <cstdlib>
#include <fstream>
#include <fmt/format.h>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "frdac/core/downsample.hpp"
#include "frdac/core/io.hpp"
#include "frdac/core/mesh_ops.hpp"
#include "frdac/core/rng.hpp"
#include "frdac/core/timer.hpp"
#include "frdac/experiment/deviations.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/measure.hpp"
#include "frdac/phantom/phantom.hpp"
#include "frdac/pipeline/pipeline.hpp"
#include "frdac/proximity/capsule_query.hpp"
#include "frdac/proximity/proximity_model.hpp"
#include "frdac/sim/depth_camera.hpp"
#include "frdac/sim/mtm.hpp"
#include "frdac/sim/psm.hpp"
#include "frdac/teleop/force_render.hpp"
#include "frdac/teleop/teleop_map.hpp"

namespace frdac::study {


namespace {
using experiment::Method;
using namespace mapping;

experiment::TickState tick_state(const pipeline::TickOutput& o) {
  switch (o.safety) {
    case pipeline::SafetyState::Stopped: return experiment::TickState::Stopped;
    case pipeline::SafetyState::Holding: return experiment::TickState::Holding;
    default: break;
  }
  return o.violation ? experiment::TickState::Constrained : experiment::TickState::Free;
}

std::uint8_t level_code(phantom::Level l) {
  switch (l) {
    case phantom::Level::Slow: return 1;
    case phantom::Level::Fast: return 2;
    case phantom::Level::SuperFast: return 3;
    default: return 0;
  }
}

/// Injected garbage: a cloud of uniform noise in front of the camera (registration must fail).
PointCloud garbage_cloud(std::size_t n, std::uint64_t seed, double stamp) {
  Rng rng(seed);
  std::uniform_real_distribution<double> u(-0.15, 0.15), z(0.45, 0.65);
  PointCloud c;
  c.stamp = stamp;
  c.points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) c.points.emplace_back(u(rng), u(rng), z(rng));
  return c;
}

}  // namespace

StudyAssets prepare_assets(const experiment::StudyConfig& config, const Progress& progress) {
  StudyAssets a;
  Stopwatch sw;
  if (config.phantom.source == "procedural") {
    if (progress) progress(fmt::format("phantom: generating {} triangles", config.phantom.procedural.triangles));
    a.phantom = phantom::generate_phantom(config.phantom.procedural);
  } else {
    if (progress) progress("phantom: loading " + config.phantom.source);
    a.phantom = read_mesh(config.phantom.source, parse_length_unit(config.phantom.unit));
    if (a.phantom.vertex_normals.size() != a.phantom.vertices.size())
      a.phantom.vertex_normals = area_weighted_vertex_normals(a.phantom);
  }
  if (auto r = validate(a.phantom); !r.empty()) throw std::runtime_error("phantom: " + r);
  a.phantom_ms = sw.elapsed_ms();
  // Registration model cloud: N_s vertices spread uniformly over the surface (farthest point).
  a.model_cloud = mapping::model_cloud(config, a.phantom);
  int k = 0;
  for (auto* setup : {&a.ref1, &a.ref2}) {
    ++k;
    setup->scene = sim::SceneConfig::for_reference(k, config.camera.standoff);
    setup->reference = sim::make_reference_trajectory(a.phantom, k == 1 ? sim::TrajectoryConfig::ref1()
                                                                        : sim::TrajectoryConfig::ref2());
    // Hand-eye calibration of this placement, once per study, at the study's noise level.
    if (progress) progress(fmt::format("hand-eye calibration (ref{} placement): {} poses", k, config.calibration.pairs));
    sw.reset();
    sim::CalibrationConfig cal = config.calibration;
    cal.seed = derive_seed(config.seed, 0xCA1 + 16 * k);
    setup->calibration = sim::simulate_hand_eye_calibration(
        setup->scene, camera_config(config, derive_seed(config.seed, 0xCA2 + 16 * k)),
        psm_config(config, derive_seed(config.seed, 0xCA3 + 16 * k)), cal);
    a.calibration_ms += sw.elapsed_ms();
    if (!setup->calibration.estimate.ok())
      throw std::runtime_error("hand-eye calibration failed: " + setup->calibration.estimate.reason);
    if (progress)
      progress(fmt::format("hand-eye calibration (ref{}): rotation error {:.3f} deg, translation error {:.3f} mm, FRE {:.3f} mm",
                           k, setup->calibration.error.rotation * 180.0 / M_PI, setup->calibration.error.translation * 1e3,
                           setup->calibration.estimate.rms_residual * 1e3));
  }
  return a;
}

namespace {

/// The simulated world of one run (world.hpp) and the system under test.
struct RunState {
  RunWorld world;
  std::unique_ptr<pipeline::FrdacPipeline> pipe;
  std::unique_ptr<sim::MtmDevice> mtm;  // teleoperation only
  std::unique_ptr<sim::SimulatedOperator> hand;
};

/// Builds the world (deformation, reference, camera, arm), the pipeline and, for a teleoperated
/// scenario, the master side. Empty on success, else the reason.
std::string build_run(const experiment::StudyConfig& config, const StudyAssets& assets, const RunSpec& spec,
                      RunState& w) {
  const auto& sc = *spec.scenario;
  try {
    w.world = make_run_world(config, sc, assets, spec.seed);
  } catch (const std::exception& e) {
    return e.what();
  }
  const StudyAssets::Setup& setup = *w.world.setup;

  pipeline::PipelineInputs inputs;
  inputs.mesh_model = assets.phantom;  // the pre-scanned model: the phantom at rest, model frame = W
  inputs.cloud_model = assets.model_cloud;
  inputs.reference_model = w.world.ref.points_model;
  setup.apply_calibration(inputs);
  try {
    auto pc = pipeline_config(config, sc, spec.method);
    pc.measure_reference_curve = true;  // the study's tip-to-curve metric (d_traj_polyline_m)
    // The console aligns the hand with the camera view: the MTM frame is the camera frame, as the
    // hand-eye calibration estimates it.
    pc.teleop.map.R_psm_mtm = setup.calibration.estimate.T_psmbase_camera.linear();
    w.pipe = std::make_unique<pipeline::FrdacPipeline>(pc, std::move(inputs));
  } catch (const std::exception& e) {
    return std::string("pipeline: ") + e.what();
  }
  if (sc.mode == "teleop") {
    try {
      std::tie(w.mtm, w.hand) = make_master_side(config, derive_seed(spec.seed, 5));
    } catch (const std::exception& e) {
      return std::string("teleop: ") + e.what();
    }
  }
  return {};
}

/// Ground truth clearance: certified DIBS on the true mesh, refreshed lazily (exact near d_safe).
class TruthClearance {
 public:
  TruthClearance(const TriangleMesh& rest, double w_max, double d_safe) : model_(rest), w_max_(w_max), d_safe_(d_safe) {}

  /// The true tool capsule (tip and RCM in W) against the true surface at deformation scale `c_now`.
  proximity::ProximityResult query(const Vec3& tip_W, const Vec3& rcm_W, const experiment::StudyConfig& config,
                                   const phantom::Deformation& deform, double c_now, RunOutcome& outcome) {
    proximity::Capsule ctg;
    ctg.p0 = tip_W;
    const Vec3 back = rcm_W - tip_W;
    ctg.p1 = tip_W + back * (std::min(config.ours.ctg_length, back.norm()) / std::max(back.norm(), 1e-12));
    ctg.radius = config.ours.ctg_radius;
    Stopwatch sw_truth;
    auto res = query_.query(model_, ctg);
    const double drift = std::abs(c_now - scale_) * w_max_;
    // Every vertex of the truth is within `drift` of the model queried, so the true clearance is
    // in [d - drift, d + drift]: refresh when that interval is wider than the tolerance or
    // straddles d_safe (the violation count is exact).
    const bool ambiguous = res.d_min - drift < d_safe_ && res.d_min + drift >= d_safe_;
    if (drift > 0.0 && (drift > kTolerance || ambiguous)) {
      const auto& w = deform.weights();
      const auto& n = deform.normals();
      const auto& x0 = deform.rest().vertices;
      vertices_.resize(x0.size());
      for (std::size_t i = 0; i < x0.size(); ++i) vertices_[i] = x0[i] + (c_now * w[i]) * n[i];
      model_.update(vertices_);
      scale_ = c_now;
      res = query_.query(model_, ctg);
      ++outcome.truth_refreshes;
    }
    outcome.truth_ms += sw_truth.elapsed_ms();
    return res;
  }

 private:
  static constexpr double kTolerance = 2.5e-4;  // [m] largest error of a logged clearance away from d_safe
  proximity::ProximityModel model_;
  proximity::CapsuleQuery query_;
  double scale_ = 0.0;
  double w_max_, d_safe_;
  std::vector<Vec3> vertices_;
};

/// Books one registered (or failed) frame into the run's outcome.
void account_frame(const pipeline::FrameReport& rep, double t, RunOutcome& outcome) {
  outcome.registration_ms += rep.total_ms;
  outcome.nonrigid_ms += rep.nonrigid_ms;
  outcome.nonrigid_max_displacement = std::max(outcome.nonrigid_max_displacement, rep.nonrigid_max_displacement);
  if (rep.nonrigid_applied) ++outcome.frames_nonrigid;
  if (!rep.nonrigid_reason.empty() && outcome.nonrigid_rejections.size() < 20)
    outcome.nonrigid_rejections.push_back(fmt::format("{:.3f}: {}", t, rep.nonrigid_reason));
  if (rep.ok) {
    ++outcome.frames_registered;
  } else {
    ++outcome.frames_failed;
    if (outcome.frame_failures.size() < 50)
      outcome.frame_failures.push_back(fmt::format("{:.3f}: {}: {} [tracker: {}]", t, pipeline::to_string(rep.cause),
                                                   rep.reason, registration::to_string(rep.registration.status)));
  }
}

/// What a tick record needs beyond the tick's own output.
struct TickContext {
  double t = 0.0, wall_s = 0.0;
  double last_model_update_ms = 0.0, last_frame_ms = 0.0, last_delivery = 0.0;
  double mtm_port_energy = experiment::kNotMeasured;  // teleoperation: delivered up to this tick
  bool teleoperated = false;
};

/// The per-tick CSV row of one tick (experiment/metrics.hpp, `TickRecord`).
experiment::TickRecord tick_record(const experiment::StudyConfig& config, const RunSpec& spec,
                                   const experiment::RunInfo& info, const StudyAssets& assets,
                                   const pipeline::FrdacPipeline& pipe, const phantom::Deformation& deform,
                                   const pipeline::TickInput& in, const pipeline::TickOutput& out,
                                   const proximity::ProximityResult& truth, const TickContext& c) {
  experiment::TickRecord rec;
  rec.t_s = c.t;
  rec.wall_s = c.wall_s;
  rec.target_index = static_cast<int>(out.target_index);
  rec.tip_R = in.tip;
  rec.target_R = out.target;
  rec.d_phantom_m = std::isfinite(out.d_phantom) ? out.d_phantom : experiment::kNotMeasured;
  rec.d_traj_polyline_m = out.d_reference_curve;
  if (std::isfinite(out.d_phantom))
    rec.model_clearance_m = spec.method == Method::Ours ? out.d_phantom : out.d_phantom - config.ours.ctg_radius;
  rec.ac_eval_uncapped_s = out.ac_eval_uncapped_s;
  if (spec.method == Method::Ours) {
    if (pipe.config().bound.enabled) {
      rec.margin_m = out.bound.total;
      rec.margin_registration_bias_m = out.bound.registration_bias;
      rec.margin_registration_m = out.bound.registration;
      rec.margin_calibration_m = out.bound.calibration;
      rec.margin_motion_m = out.bound.motion;
      rec.margin_robot_m = out.bound.robot;
      rec.margin_give_m = pipe.config().bound.give;
      rec.local_offset_m = out.local_offset;
    } else {
      const double fixed = experiment::engage_distance(config, *spec.scenario, Method::Ours) - info.d_safe;  // the fixed margin
      rec.margin_m = fixed > 0.0 ? fixed : experiment::kNotMeasured;  // none in force: nothing to cover
    }
  }
  if (c.teleoperated) {
    rec.force_gain = out.force_gain;
    rec.force_mtm = out.force_mtm;
    rec.mtm_port_energy_J = c.mtm_port_energy;
  }
  rec.proxy_iterations = static_cast<std::uint32_t>(out.proxy_iterations);
  rec.proxy_iterations_uncapped = static_cast<std::uint32_t>(out.proxy_iterations_uncapped);
  if (std::isfinite(out.cloud_build_s)) rec.cloud_prep_s = c.last_model_update_ms * 1e-3 + out.cloud_build_s;
  rec.clearance_true_m = truth.status == proximity::QueryStatus::Ok ? truth.d_min : experiment::kNotMeasured;
  rec.violation = out.violation;
  rec.ac_eval_s = out.have_model ? out.ac_eval_s : experiment::kNotMeasured;
  if (out.new_model) {
    rec.registration_s = out.registration_ms * 1e-3;
    rec.update_latency_s = c.last_frame_ms * 1e-3 + (c.t - c.last_delivery);
  }
  rec.tick_cost_s = out.tick_cost_s;
  rec.force_R = out.force;
  rec.state = tick_state(out);
  rec.level = level_code(deform.level_at(c.t));
  rec.deform_s = deform.profile_at(c.t);
  if (truth.triangle >= 0 && !assets.phantom.labels.empty())
    rec.region = assets.phantom.labels[static_cast<std::size_t>(assets.phantom.triangles[truth.triangle][0])];
  return rec;
}

/// The teleoperation statistics of a finished run (energy at the MTM port, command rate, damping).
experiment::TeleopRunStats finish_teleop_stats(experiment::TeleopRunStats t, const teleop::PortEnergyMeter& port,
                                               const experiment::StudyConfig& config,
                                               const pipeline::FrdacPipeline& pipe, double run_time_s,
                                               double haptic_period) {
  const auto& e = port.energy();
  t.teleop = true;
  t.mtm_port_max_prefix_energy = e.max_prefix;
  t.mtm_port_net_energy = e.net;
  t.operator_work_against_constraint = e.operator_work_against;
  t.servo_cf_rate_hz = run_time_s > 0.0 ? static_cast<double>(t.servo_cf_commands) / run_time_s
                                        : experiment::kNotMeasured;
  const auto& ctl = pipe.config().controller;
  t.damping_bound_ratio =
      config.teleop.mtm.damping / teleop::passive_damping_bound(config.teleop.console.map.scale, ctl.sigma0, ctl.sigma1, haptic_period);
  return t;
}

/// One run's loop in simulated time: camera exposures, deliveries to the camera half, haptic ticks
/// against the truth, the master side (teleoperation), the arm. Holds the loop's state.
class RunLoop {
 public:
  RunLoop(const experiment::StudyConfig& config, const StudyAssets& assets, const RunSpec& spec,
          const RunOptions& options, RunState& state, experiment::RunInfo& info, experiment::RunLog& log,
          RunOutcome& outcome, const Stopwatch& wall, double timeout)
      : config_(config), assets_(assets), spec_(spec), options_(options), w_(state), info_(info), log_(log),
        outcome_(outcome), wall_(wall), scene_(assets.setup(spec.scenario->reference).scene),
        truth_(assets.phantom, state.world.w_max, info.d_safe) {
    ctx_.teleoperated = w_.mtm != nullptr;
    // Mixed by progress: fast from a third of the targets on, super fast from two thirds.
    const auto& dc = w_.world.tissue.deform->config();
    mixed_by_progress_ = dc.level == phantom::Level::Mixed && dc.mixed_segment_s == 0.0;
    end_.termination = experiment::Termination::Timeout;
    end_.reason = fmt::format("timeout after {:.0f} s", timeout);
  }

  /// Camera exposures due by t: geometry and tool frozen at t_k.
  void capture(double t) {
    while (w_.world.schedule.capture_time(next_frame_) <= t + 1e-12) {
      const double tk = w_.world.schedule.capture_time(next_frame_);
      sim::DepthCamera& camera = *w_.world.tissue.camera;
      camera.update_tissue(w_.world.tissue.deform->vertices_at(tk));
      camera.set_tool(sim::ToolPose{scene_.rcm_world(), scene_.T_world_psmbase * w_.world.psm->true_tip()});
      Pending p;
      Stopwatch sw_cam;
      camera.capture(tk, static_cast<std::uint64_t>(next_frame_), p.frame);
      outcome_.camera_ms += sw_cam.elapsed_ms();
      p.delivery = w_.world.schedule.delivery_time(next_frame_);
      ++outcome_.frames_captured;
      if (!inside(tk, options_.faults.camera_blackout_from, options_.faults.camera_blackout_to))
        pending_.push_back(std::move(p));
      ++next_frame_;
    }
  }

  /// Delivery. Multi-rate: register at the delivery tick; the model is used from the next haptic
  /// tick. Single loop: registration is the first step of a loop iteration (Algorithm 1), so clouds
  /// delivered since the last iteration are registered at the start of the next one, newest last.
  void deliver(double t, std::int64_t step, bool iteration_step) {
    const bool single_loop = config_.loop.paper_faithful_single_loop;
    while (!pending_.empty() && pending_.front().delivery <= t + 1e-12 && (!single_loop || iteration_step)) {
      PointCloud& cloud = pending_.front().frame.cloud;
      const double tk = cloud.stamp;
      if (inside(tk, options_.faults.registration_garbage_from, options_.faults.registration_garbage_to))
        cloud = garbage_cloud(cloud.size(), derive_seed(spec_.seed, 77 + static_cast<std::uint64_t>(step)), tk);
      if (inside(tk, options_.faults.nan_cloud_from, options_.faults.nan_cloud_to))
        for (auto& p : cloud.points) p = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
      const auto rep = w_.pipe->on_camera_frame(cloud, t);
      account_frame(rep, t, outcome_);
      if (spec_.method == Method::Ours && !first_frame_features_ && rep.registration.timings.features_ms > 0.0) {
        // The initial round's camera-side FPFH (the paper's "FPFH extraction time, initial round only").
        first_frame_features_ = true;
        info_.fpfh_s = rep.registration.timings.features_ms * 1e-3;
        log_.set_info(info_);
      }
      ctx_.last_delivery = t;
      ctx_.last_frame_ms = rep.total_ms;
      ctx_.last_model_update_ms = rep.model_update_ms;
      pending_.pop_front();
    }
  }

  /// One haptic tick (single loop: the rest of the iteration), logged against the truth. True when
  /// the run ends (completed, or stopped for more than 5 s).
  bool tick(double t) {
    pipeline::FrdacPipeline& pipe = *w_.pipe;
    sim::MtmDevice* mtm = w_.mtm.get();
    pipeline::TickInput in;
    in.t = t;
    in.tip = w_.world.psm->measured_cp();
    if (inside(t, options_.faults.nan_tip_from, options_.faults.nan_tip_to))
      in.tip = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    in.setpoint = w_.world.psm->setpoint_cp();
    in.rcm = Vec3::Zero();
    if (mtm) {
      in.mtm = mtm->position();
      in.clutch = inside(t, options_.faults.clutch_from, options_.faults.clutch_to);
      in.mtm_ready = !inside(t, options_.faults.mtm_not_ready_from, options_.faults.mtm_not_ready_to);
    }
    const auto out = pipe.tick(in);
    if (mtm) {
      force_mtm_ = out.force_mtm;
      ++tstats_.servo_cf_commands;
      if (out.backstop_active) ++tstats_.backstop_ticks;
      tstats_.max_force_mtm = std::max(tstats_.max_force_mtm, out.force_mtm.norm());
      // The operator aims the hand where the mapping puts the tool on the target they see.
      const teleop::TeleopMap* map = pipe.teleop_map();
      intent_ = out.have_model && map && map->anchored() ? map->mtm_for(out.target) : mtm->position();
    }
    outcome_.tick_ms += out.tick_cost_s * 1e3;
    if (out.safety != pipeline::SafetyState::Stopped && out.command.allFinite()) w_.world.psm->servo_cp(out.command);

    // Truth: the true tool capsule against the true surface at t.
    const auto res = truth_.query(scene_.T_world_psmbase * w_.world.psm->true_tip(), scene_.rcm_world(), config_,
                                  *w_.world.tissue.deform, w_.world.tissue.deform->scale_at(t), outcome_);
    ctx_.t = t;
    ctx_.wall_s = wall_.elapsed_s();
    if (mtm) ctx_.mtm_port_energy = port_.energy().net;  // delivered up to this tick's sample
    if (out.have_model)  // n_points: iterations of the constraint loop with a model
      log_.add(tick_record(config_, spec_, info_, assets_, pipe, *w_.world.tissue.deform, in, out, res, ctx_));
    targets_reached_ = static_cast<int>(out.target_index) + (out.finished ? 1 : 0);
    if (out.reached_blocked) ++targets_reached_blocked_;
    if (mixed_by_progress_) {
      const int n_full = spec_.scenario->n_full;
      if (3 * targets_reached_ >= 2 * n_full) (void)w_.world.tissue.deform->request_level(phantom::Level::SuperFast, t);
      else if (3 * targets_reached_ >= n_full) (void)w_.world.tissue.deform->request_level(phantom::Level::Fast, t);
    }
    if (out.finished) {
      end_.termination = experiment::Termination::Completed;
      end_.reason.clear();
      return true;
    }
    if (out.safety == pipeline::SafetyState::Stopped) {
      if (stopped_since_ < 0) stopped_since_ = t;
      if (t - stopped_since_ > 5.0) {
        end_.termination = experiment::Termination::Stopped;
        end_.reason = "the supervisor stopped the robot for more than 5 s";
        return true;
      }
    } else {
      stopped_since_ = -1.0;
    }
    return false;
  }

  /// The hand and the MTM over one world step, with the force of the last tick held (teleoperation).
  void step_master(double t, double dt) {
    if (!w_.mtm) return;
    w_.hand->set_intent(t, intent_);
    const auto st = sim::hold_interval(*w_.mtm, *w_.hand, t, force_mtm_, dt, config_.teleop.substeps);
    port_.add(st.render_applied, st.dx, st.dissipation);
  }

  /// The run's end record at simulated time `run_time_s`.
  experiment::RunEnd finish(double run_time_s, double haptic_period) {
    end_.run_time_s = run_time_s;
    if (w_.mtm) end_.teleop = finish_teleop_stats(tstats_, port_, config_, *w_.pipe, end_.run_time_s, haptic_period);
    end_.wall_time_s = wall_.elapsed_s();
    end_.targets_reached = targets_reached_;
    end_.targets_reached_blocked = targets_reached_blocked_;
    return end_;
  }

 private:
  static bool inside(double t, double a, double b) { return a >= 0 && t >= a && t < b; }
  struct Pending {
    sim::CameraFrame frame;
    double delivery = 0.0;
  };
  const experiment::StudyConfig& config_;
  const StudyAssets& assets_;
  const RunSpec& spec_;
  const RunOptions& options_;
  RunState& w_;
  experiment::RunInfo& info_;
  experiment::RunLog& log_;
  RunOutcome& outcome_;
  const Stopwatch& wall_;
  const sim::SceneConfig& scene_;
  TruthClearance truth_;
  std::deque<Pending> pending_;
  std::int64_t next_frame_ = 0;
  TickContext ctx_;
  bool mixed_by_progress_ = false, first_frame_features_ = false;
  int targets_reached_ = 0, targets_reached_blocked_ = 0;
  double stopped_since_ = -1.0;
  experiment::RunEnd end_;
  // Teleoperation: the energy at the MTM port (frame M), the force held on the hand, the operator's aim.
  teleop::PortEnergyMeter port_;
  experiment::TeleopRunStats tstats_;
  Vec3 force_mtm_ = Vec3::Zero(), intent_ = Vec3::Zero();
};

}  // namespace

RunOutcome run_one(const experiment::StudyConfig& config, const StudyAssets& assets, const RunSpec& spec,
                   const RunOptions& options) {
  if (!spec.scenario) throw std::invalid_argument("run_one: no scenario");
  const auto& sc = *spec.scenario;
  RunOutcome outcome;
  Stopwatch wall;

  experiment::RunInfo info = experiment::make_run_info(config, sc, spec.method, spec.run);
  info.seed = spec.seed;  // the RunSpec's seed (equal to run_seed unless the caller chose another)
  info.ac_model_size = spec.method == Method::Ours ? assets.phantom.num_triangles()
                                                   : static_cast<std::size_t>(config.ryden.cloud_points);
  if (spec.method == Method::Ours) info.registration_source = assets.model_cloud.size();
  const double timeout = options.max_sim_time > 0 ? options.max_sim_time : config.timeout;
  const double dt = config.loop.world_dt;
  const double haptic_period = experiment::loop_period(config, spec.method);
  auto log = std::make_unique<experiment::RunLog>(
      info, static_cast<std::size_t>(std::min(timeout, 120.0) / haptic_period) + 16);

  // ---- The world (truths) and the system under test.
  RunState state;
  if (std::string why = build_run(config, assets, spec, state); !why.empty()) {
    experiment::RunEnd end;
    end.termination = experiment::Termination::Error;
    end.reason = why;
    end.wall_time_s = wall.elapsed_s();
    log->finish(end);
    outcome.log = std::move(log);
    return outcome;
  }
  pipeline::FrdacPipeline& pipe = *state.pipe;
  outcome.fpfh_ms = pipe.model_features_ms();
  if (spec.method == Method::Ours) {
    info.fpfh_model_s = outcome.fpfh_ms * 1e-3;
  } else {
    info.proxy_max_iterations = pipe.config().ryden.max_iterations;
    info.proxy_max_iterations_uncapped =
        pipe.config().ryden_uncapped_every > 0 ? pipe.config().ryden_uncapped_max_iterations : 0;
  }
  log->set_info(info);

  // ---- The loop in simulated time.
  RunLoop loop(config, assets, spec, options, state, info, *log, outcome, wall, timeout);
  const std::int64_t ticks_per_haptic = std::max<std::int64_t>(1, std::llround(haptic_period / dt));
  pipe.reset(0.0);
  std::int64_t step = 0;
  for (;; ++step) {
    const double t = static_cast<double>(step) * dt;
    if (t > timeout) break;
    loop.capture(t);
    const bool iteration_step = step % ticks_per_haptic == 0;
    loop.deliver(t, step, iteration_step);
    if (iteration_step && loop.tick(t)) break;
    loop.step_master(t, dt);
    state.world.psm->tick();
  }
  log->finish(loop.finish(static_cast<double>(step) * dt, haptic_period));
  if (options.keep_safety_events)
    for (const auto& e : pipe.supervisor().events())
      outcome.safety_events.push_back(fmt::format("{:.3f} {} {}->{}: {}", e.t, pipeline::to_string(e.cause),
                                                  pipeline::to_string(e.from), pipeline::to_string(e.to), e.detail));
  outcome.log = std::move(log);
  return outcome;
}

namespace {

namespace fs = std::filesystem;

/// A directory that a study or an ablation wrote: summary.json, ablation.json, or runs/ beside
/// config.yaml (config.yaml alone is too common a name to prove anything).
bool holds_study(const fs::path& dir) {
  std::error_code ec;
  return fs::exists(dir / "summary.json", ec) || fs::exists(dir / "ablation.json", ec) ||
         (fs::is_directory(dir / "runs", ec) && fs::exists(dir / "config.yaml", ec));
}

/// A file or directory that a study, its report, scripts/study or an ablation writes into DIR.
bool is_study_output(const fs::path& entry) {
  static const std::set<std::string> kFiles = {"config.yaml", "summary.json", "study_extra.json", "phantom.ply",
                                               "index.html",  "report.json",  "report.log",       "ablation.json"};
  static const std::set<std::string> kDirs = {"runs", "tables", "paper-loop", "paper-loop-paper-periods", "ablation"};
  const std::string name = entry.filename().string();
  std::error_code ec;
  if (fs::is_directory(entry, ec)) return kDirs.count(name) > 0 || holds_study(entry);  // an ablation variant
  if (kFiles.count(name) > 0) return true;
  if (entry.extension() == ".png") return true;                                     // the report's figures
  return name.size() > 1 && name[0] == '.' && name.find(".tmp-") != std::string::npos;  // an interrupted write
}

}  // namespace

void prepare_study_dir(const std::string& out_dir, bool force) {
  const fs::path dir(out_dir);
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    fs::create_directories(dir, ec);
    if (ec) throw std::runtime_error(fmt::format("{}: cannot create the output directory: {}", out_dir, ec.message()));
    return;
  }
  if (!fs::is_directory(dir, ec)) throw std::runtime_error(out_dir + ": exists and is not a directory");
  if (fs::is_empty(dir, ec)) return;
  if (!force)
    throw std::runtime_error(out_dir + " is not empty: a study never mixes old and new results; choose an empty "
                             "--out, or pass --force to replace the results in it");
  if (!holds_study(dir))
    throw std::runtime_error(out_dir + " is not empty and holds no study (summary.json, ablation.json, or runs/ with "
                             "config.yaml): not clearing it, even with --force");
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!is_study_output(entry.path())) continue;  // not ours: kept
    fs::remove_all(entry.path(), ec);
    if (ec)
      throw std::runtime_error(fmt::format("{}: cannot remove the old {}: {}", out_dir, entry.path().filename().string(),
                                           ec.message()));
  }
}

namespace {

/// The phantom in frame R of a reference's placement (the report draws it next to the logged tips).
TriangleMesh phantom_in_R(const StudyAssets& assets, const std::string& reference) {
  TriangleMesh m = assets.phantom;
  const Rigid3 T_psmbase_world = assets.setup(reference).scene.T_world_psmbase.inverse();
  for (auto& v : m.vertices) v = T_psmbase_world * v;
  for (auto& n : m.vertex_normals) n = T_psmbase_world.linear() * n;
  return m;
}

/// Writes each scenario's reference CSV and phantom in R, and returns the work list in the config's
/// order (both methods of a run share its seed); `order` gets the scenario names.
std::vector<RunSpec> work_list(const experiment::StudyConfig& config, const StudyAssets& assets,
                               const std::string& out_dir, std::vector<std::string>& order) {
  namespace fs = std::filesystem;
  std::vector<RunSpec> specs;
  for (const auto& sc : config.scenarios) {
    order.push_back(sc.name);
    const auto ref = sim::make_reference_trajectory(assets.phantom, trajectory_config(config, sc));
    if (ref.ok()) {
      std::vector<Vec3> ref_R;
      const Rigid3 T_psmbase_world = assets.setup(sc.reference).scene.T_world_psmbase.inverse();
      for (const auto& p : ref.points_model) ref_R.push_back(T_psmbase_world * p);
      experiment::write_reference_csv(out_dir, sc.name, ref_R);
      write_mesh((fs::path(out_dir) / "runs" / sc.name / "phantom.ply").string(), phantom_in_R(assets, sc.reference));
    }
    const int runs = experiment::effective_runs(config, sc);
    for (int r = 1; r <= runs; ++r)
      for (const auto m : config.methods) specs.push_back({&sc, m, r, experiment::run_seed(config, sc, r)});
  }
  return specs;
}

/// A run's camera frames for study_extra.json.
nlohmann::json frames_json(const RunOutcome& o) {
  return {{"captured", o.frames_captured}, {"registered", o.frames_registered}, {"failed", o.frames_failed},
          {"failures", o.frame_failures}, {"nonrigid", o.frames_nonrigid},
          {"nonrigid_ms_mean", o.frames_registered ? o.nonrigid_ms / static_cast<double>(o.frames_registered) : 0.0},
          {"nonrigid_max_displacement_mm", o.nonrigid_max_displacement * 1e3},
          {"nonrigid_rejections", o.nonrigid_rejections}};
}

/// The progress line of a finished run.
std::string run_line(const experiment::StudyConfig& config, const RunSpec& s, const RunOutcome& o,
                     const experiment::RunMetrics& m, std::size_t k, std::size_t n) {
  const bool nr = config.registration.nonrigid && s.method == Method::Ours;
  return fmt::format("[{}/{}] {} {} run {}: {} in {:.1f} s simulated ({:.1f} s wall), {} targets, d_traj {:.2f} mm, "
                     "min true clearance {:.2f} mm, {} ticks below d_safe{}",
                     k, n, s.scenario->name, experiment::method_name(s.method), s.run,
                     experiment::termination_name(m.end.termination), m.end.run_time_s, m.end.wall_time_s,
                     m.end.targets_reached, m.d_traj.mean * 1e3, m.clearance_true.min * 1e3, m.violations_true_surface,
                     nr ? fmt::format(", non-rigid on {} of {} frames", o.frames_nonrigid, o.frames_registered) : "");
}

/// study_extra.json: calibration errors, the phantom, and per run the safety events and frames.
nlohmann::json study_extra(const StudyAssets& assets, nlohmann::json safety, nlohmann::json frames,
                           const std::vector<std::string>& errors) {
  nlohmann::json extra;
  for (const auto* setup : {&assets.ref1, &assets.ref2})
    extra["calibration"][setup == &assets.ref1 ? "ref1" : "ref2"] = {
        {"rotation_error_deg", setup->calibration.error.rotation * 180.0 / M_PI},
        {"translation_error_mm", setup->calibration.error.translation * 1e3},
        {"rms_residual_mm", setup->calibration.estimate.rms_residual * 1e3}};
  extra["phantom"] = {{"triangles", assets.phantom.num_triangles()}, {"vertices", assets.phantom.num_vertices()},
                      {"generation_ms", assets.phantom_ms}};
  extra["safety_events"] = std::move(safety);
  extra["frames"] = std::move(frames);
  extra["errors"] = errors;
  return extra;
}

}  // namespace

nlohmann::json run_study(const experiment::StudyConfig& study_config, const std::string& out_dir, int jobs,
                         const Progress& progress, bool force) {
  namespace fs = std::filesystem;
  experiment::StudyConfig config = study_config;
  const experiment::LoopPeriods periods = experiment::resolve_loop_periods(config);
  if (auto r = experiment::validate(config); !r.empty()) throw std::runtime_error("invalid configuration: " + r);
  prepare_study_dir(out_dir, force);
  experiment::save_yaml(config, (fs::path(out_dir) / "config.yaml").string());
  const StudyAssets assets = prepare_assets(config, progress);
  // The report draws the phantom next to tips and references logged in frame R, whose placement
  // depends on the reference: DIR/phantom.ply in the dynamic (Ref2) placement, and one per scenario.
  write_mesh((fs::path(out_dir) / "phantom.ply").string(), phantom_in_R(assets, "ref2"));
  std::vector<std::string> order;
  const std::vector<RunSpec> specs = work_list(config, assets, out_dir, order);

  experiment::StudySummary summary(order);
  summary.set_extra("deviations", experiment::deviations(config));
  if (config.loop.paper_faithful_single_loop)
    summary.set_extra("loop_periods", {{"source", periods.source},
                                       {"from", periods.from.empty() ? nlohmann::json(nullptr) : nlohmann::json(periods.from)},
                                       {"ours_s", periods.ours_s}, {"ryden_s", periods.ryden_s},
                                       {"ours_measured_s", periods.ours_measured_s},
                                       {"ryden_measured_s", periods.ryden_measured_s},
                                       {"world_dt_s", config.loop.world_dt}});
  std::mutex mu;
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  std::vector<std::string> errors;
  std::vector<std::string> run_errors(specs.size());  // why run i has no log
  std::vector<std::unique_ptr<experiment::RunLog>> logs(specs.size());
  nlohmann::json safety = nlohmann::json::object();
  nlohmann::json frames = nlohmann::json::object();
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= specs.size()) return;
      const auto& s = specs[i];
      RunOutcome o;
      try {
        o = run_one(config, assets, s);
        o.log->write_files(out_dir);  // a failed write (full disk) fails this run, never the process
      } catch (const std::exception& e) {
        std::lock_guard lk(mu);
        run_errors[i] = e.what();
        errors.push_back(fmt::format("{} {} run {}: {}", s.scenario->name, experiment::method_name(s.method), s.run, e.what()));
        continue;
      }
      const auto m = o.log->metrics();
      std::lock_guard lk(mu);
      logs[i] = std::move(o.log);
      const std::string key = fmt::format("{}/{}/run{}", s.scenario->name, experiment::method_name(s.method), s.run);
      safety[key] = o.safety_events;
      frames[key] = frames_json(o);
      const std::size_t k = ++done;
      if (progress) progress(run_line(config, s, o, m, k, specs.size()));
    }
  };
  const int n = std::max(1, jobs);
  std::vector<std::thread> pool;
  for (int j = 0; j < n; ++j) pool.emplace_back(worker);
  for (auto& th : pool) th.join();
  // Aggregate in the work-list order, whatever order the workers finished in (deterministic).
  nlohmann::json failures = nlohmann::json::array();  // runs that could not proceed: the study failed
  for (std::size_t i = 0; i < logs.size(); ++i) {
    const auto& l = logs[i];
    if (!l) {
      failures.push_back({{"scenario", specs[i].scenario->name}, {"method", std::string(experiment::method_name(specs[i].method))},
                          {"run", specs[i].run}, {"reason", run_errors[i].empty() ? std::string("the run threw") : run_errors[i]}});
      continue;
    }
    summary.add(*l);
    if (l->end().termination == experiment::Termination::Error)
      failures.push_back({{"scenario", l->info().scenario}, {"method", std::string(experiment::method_name(l->info().method))},
                          {"run", l->info().run}, {"reason", l->end().reason}});
  }
  summary.set_extra("failures", failures);
  summary.write(out_dir);
  nlohmann::json j = summary.to_json();
  write_file_atomic((fs::path(out_dir) / "study_extra.json").string(),
                    study_extra(assets, std::move(safety), std::move(frames), errors).dump(2) + "\n");
  return j;
}

}  // namespace frdac::study
