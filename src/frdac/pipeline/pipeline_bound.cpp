/// @file pipeline_bound.cpp
/// The camera half's inputs of the online error bound (error_bound.hpp) and the bound of one tick:
/// the tissue motion between frames, the residuals near the tool, the local refit and b_reg.
#include <algorithm>
#include <cmath>
#include <limits>

#include "frdac/pipeline/model_state.hpp"
#include "frdac/pipeline/pipeline.hpp"

namespace frdac::pipeline {

void FrdacPipeline::measure_motion(double t_capture, const Affine3& T, ModelState& state) {
  std::array<Vec3, 4> cps;
  for (std::size_t j = 0; j < 4; ++j) cps[j] = T * control_points_[j];
  const double dt = t_capture - prev_capture_;
  if (std::isfinite(dt) && dt > 1e-6) {
    double speed = 0.0, err = 0.0;
    bool predicted = false;
    Similarity3 dT;
    if (prev_prediction_ && prev_prediction_->ok()) dT = prev_prediction_->correction(t_capture, &predicted);
    for (std::size_t j = 0; j < 4; ++j) {
      speed = std::max(speed, (cps[j] - prev_cps_R_[j]).norm() / dt);
      if (predicted) err = std::max(err, (dT * prev_cps_R_[j] - cps[j]).norm());
    }
    state.motion_speed = speed;
    if (predicted) {
      prediction_errors_.push_back(err);
      while (prediction_errors_.size() > 10) prediction_errors_.pop_front();
    }
  }
  if (!prediction_errors_.empty() && prev_prediction_) {
    double s2 = 0.0;
    for (double e : prediction_errors_) s2 += e * e;
    state.prediction_error_rms = std::sqrt(s2 / static_cast<double>(prediction_errors_.size()));
  }
  prev_cps_R_ = cps;
  prev_capture_ = t_capture;
}

ResidualStats FrdacPipeline::residual_near_tool(const PointCloud& cloud_ds, const Affine3& T_psmbase_model) {
  const Vec3 tool(tool_x_.load(std::memory_order_relaxed), tool_y_.load(std::memory_order_relaxed),
                  tool_z_.load(std::memory_order_relaxed));
  residual_scratch_.clear();
  if (!tool.allFinite()) return {};
  const Affine3 T_model_psmbase = T_psmbase_model.inverse();
  const double det = T_psmbase_model.linear().determinant();
  const double s = det > 0.0 ? std::cbrt(det) : 1.0;
  const double r2 = config_.bound.residual_radius * config_.bound.residual_radius;
  const auto& P = inputs_.cloud_model.points;
  const auto& N = inputs_.cloud_model.normals;
  for (const auto& p : cloud_ds.points) {
    const Vec3 pR = inputs_.T_psmbase_camera * p;
    if ((pR - tool).squaredNorm() > r2) continue;
    const Vec3 pm = T_model_psmbase * pR;
    const int i = model_grid_.nearest(pm, 0.010 / s);
    if (i < 0) continue;  // no model surface within 10 mm: not this model's tissue (tool, clutter)
    residual_scratch_.push_back(s * N[static_cast<std::size_t>(i)].dot(pm - P[static_cast<std::size_t>(i)]));
  }
  return robust_residual_stats(residual_scratch_);
}

void FrdacPipeline::local_error(const PointCloud& cloud_ds, const Affine3& T_psmbase_model,
                                const std::optional<Affine3>& T_used_now, double t_capture, ModelState& state) {
  const ResidualStats now = residual_near_tool(cloud_ds, T_psmbase_model);
  std::optional<ResidualStats> used;
  if (T_used_now) used = residual_near_tool(cloud_ds, *T_used_now);
  const auto f = local_errors_.push(t_capture, now, used ? &*used : nullptr);
  state.residual = f.residual;
  state.local_offset = f.offset;
  state.ahead_horizon = f.horizon;
  prev_model_ = T_psmbase_model;
}

ErrorBoundTerms FrdacPipeline::error_bound(const TickInput& in, bool predicted) const noexcept {
  const auto& b = config_.bound;
  ErrorBoundTerms t;
  const double inv_sqrt3 = 1.0 / std::sqrt(3.0);
  // The offset is the largest over the last breath (also when the tool hides the tissue now); the
  // spread needs enough points of this frame.
  // The local error grows with the model's age: scaled to this tick's horizon when it is longer than
  // the one it was measured at (the newest model is used until the next one is published).
  const double age = std::max(0.0, in.t - current_->t_capture);
  const double h = current_->ahead_horizon;
  t.registration_bias = current_->residual.bias * (h > 0.0 && age > h ? age / h : 1.0);
  t.registration = current_->residual.count >= b.residual_min_points ? current_->residual.sigma : b.residual_fallback;
  t.calibration = tre_.tre(in.tip, b.calibration_fallback) * inv_sqrt3;
  t.motion = predicted && std::isfinite(current_->prediction_error_rms) ? current_->prediction_error_rms
                                                                          : current_->motion_speed * age;
  t.robot = b.robot_tip_rms * inv_sqrt3;
  t.total = combine(t, b.coverage_sigma);
  return t;
}

}  // namespace frdac::pipeline
