#pragma once
/// @file error_bound.hpp
/// An online bound m(t) on how wrong the constraint's clearance can be at the tool, from what the
/// system can observe (never from a simulator's truth), so that the constraint engages at
/// d_safe + m(t) and keeps d_safe on the real tissue, not only on its model (beyond the paper).
///
/// Terms, each a 1-D error along the surface normal at the tool [m]:
///  - registration: the camera points within `residual_radius` of the tool, point-to-plane against
///    the registered model (nearest model-cloud point, its normal): their signed median o_k is the
///    local offset of the model at frame k. With `local_correction` the ticks use the model shifted by
///    o_k along its normal there (clearance - o_k), a local refit. The local one-frame-ahead error e_k
///    is the offset of frame k's points against the model the ticks used at t_k (frame k-1's, as
///    predicted to t_k, shifted by o_{k-1} when corrected): what the model in use missed by one frame
///    later. b_reg, added linearly, is the largest |e| (corrected; without the correction the largest
///    of |o| and |e|) over the frames of the last `residual_history_s` (a breathing cycle: the local
///    misfit follows the breath, so the current frame alone can be the best one); s_reg = 1.4826 MAD
///    (the spread of frame k's residuals);
///  - calibration: the hand-eye target registration error at the tool, TRE(p)^2 = FLE^2 / N
///    (1 + 1/3 sum_k d_k^2 / f_k^2) (Fitzpatrick, West & Maurer, IEEE TMI 1998), with
///    FLE^2 = FRE^2 N / (N - 2) from the calibration's residuals, d_k the distance of p from the
///    fiducials' principal axis k and f_k the fiducials' RMS distance from it; s_cal = TRE / sqrt(3);
///  - motion: with the motion prediction, the RMS of its recent one-frame-ahead errors; without,
///    the model's age times the tissue speed seen between the last two registrations;
///  - robot: the robot's tip error model, a configured 3-D RMS; s_rob = rms / sqrt(3).
/// m = b_reg + k sqrt(s_reg^2 + s_cal^2 + s_mot^2 + s_rob^2), k the configured coverage (3 sigma).
/// The constraint engages at d_safe + give + m: `give` is the depth the controller needs to reach
/// full force once engaged (the dissipative controller's transition region), during which the
/// surgeon can still press in, so it is not an error but belongs to the engagement distance.
///
/// Contract: every function is noexcept-safe on finite input and returns finite values; a missing
/// term (no calibration fiducials, too few points near the tool) takes its configured fallback.

#include <array>
#include <cstddef>
#include <deque>
#include <limits>
#include <utility>
#include <span>
#include <vector>

#include "frdac/core/types.hpp"
#include "frdac/core/config_fields.hpp"

namespace frdac::pipeline {

struct ErrorBoundConfig {
  bool enabled = false;               ///< false: the fixed engagement margin of the controller's d_safe
  double coverage_sigma = 3.0;        ///< k
  double robot_tip_rms = 0.002;       ///< [m] 3-D RMS of the robot's reported-tip error (as specified for the arm)
  double residual_radius = 0.030;     ///< [m] camera points this close to the tool count
  std::size_t residual_min_points = 20;  ///< fewer: the registration term takes the fallback
  double residual_history_s = 1.2;    ///< [s] b_reg is the largest local offset over this long (> one breath at 1 Hz)
  double residual_fallback = 0.002;   ///< [m] registration sigma without enough points near the tool
  double calibration_fallback = 0.001;  ///< [m] TRE without calibration fiducials (e.g. a hand-set T)
  double max_bound = 0.015;           ///< [m] a larger m(t) is a fault: the supervisor holds, then stops
  double give = 0.0;                  ///< [m] the controller's give, added to the engagement distance (not to m)
  /// Local refit: the model's clearance at the tool is corrected by the frame's signed local offset
  /// (the median point-to-plane residual near the tool, a translation of the model along its normal
  /// there); b_reg is then the local one-frame-ahead error of the corrected model (see the file comment).
  bool local_correction = true;
  bool operator==(const ErrorBoundConfig&) const = default;
};

/// The bound's parameters (core/config_fields.hpp), as the study's `ours` section reads them.
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, ErrorBoundConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("error_bound", c.enabled, "engage at d_safe + m(t), the online error bound; false = engage_margin_m");
  v("error_bound_sigma", c.coverage_sigma, "coverage k (sigmas)", kPositive);
  v("robot_tip_rms_m", c.robot_tip_rms, "[m] robot tip error RMS; 0 = robot.bias_rms_m x noise_scale", kNonNegative);
  v("error_bound_max_m", c.max_bound, "[m] larger: supervisor holds, then stops", kPositive);
  v("residual_radius_m", c.residual_radius, "[m] camera points near the tool for the registration term", kPositive);
  v("local_correction", c.local_correction, "correct the clearance at the tool by the local offset");
}

/// The terms of one bound [m].
struct ErrorBoundTerms {
  double registration_bias = 0.0;    ///< b_reg
  double registration = 0.0;         ///< s_reg
  double calibration = 0.0;          ///< s_cal
  double motion = 0.0;               ///< s_mot
  double robot = 0.0;                ///< s_rob
  double total = 0.0;                ///< m
};

/// m from the terms (see the file comment); +inf when a term is NaN or infinite (an unknown error is
/// unbounded: the supervisor then holds).
[[nodiscard]] double combine(const ErrorBoundTerms& t, double coverage_sigma);

/// The hand-eye calibration's TRE field (point-based registration, Fitzpatrick et al. 1998).
class CalibrationTre {
 public:
  CalibrationTre() = default;
  /// `fiducials_R`: the calibration's point pairs in R; `fre`: their RMS residual [m]. Fewer than 4
  /// fiducials or a non-finite input: not available (tre() returns `fallback`).
  CalibrationTre(std::span<const Vec3> fiducials_R, double fre);
  [[nodiscard]] bool available() const { return ok_; }
  /// RMS 3-D TRE at p [m]; `fallback` when not available.
  [[nodiscard]] double tre(const Vec3& p, double fallback) const noexcept;

 private:
  bool ok_ = false;
  Vec3 centroid_ = Vec3::Zero();
  std::array<Vec3, 3> axes_{};
  std::array<double, 3> f2_{};   ///< RMS squared distance of the fiducials from each axis
  double fle2_over_n_ = 0.0;
};

/// Registration residual near the tool: point-to-plane distances [m] of the (R-frame) camera points
/// to the model, signed along the model normal. Returns {|median|, 1.4826 MAD, count}; count below
/// `min_points` is reported as is (the caller applies the fallback).
struct ResidualStats {
  double bias = 0.0, sigma = 0.0;
  double offset = 0.0;  ///< the signed median: > 0 when the camera sees the tissue outside the model
  std::size_t count = 0;
};
[[nodiscard]] ResidualStats robust_residual_stats(std::vector<double>& signed_residuals);

/// The registration term's camera-side state over the frames (see the file comment): the local
/// correction o_k and b_reg from each frame's residuals near the tool. Frames in capture order.
class LocalErrorTracker {
 public:
  explicit LocalErrorTracker(const ErrorBoundConfig& config = {}) : config_(config) {}

  struct Frame {
    ResidualStats residual;  ///< `now`, with bias = b_reg (the largest local error over the history)
    double offset = 0.0;     ///< [m] o_k to subtract from the model's clearance (0 without the correction
                             ///< or with fewer than residual_min_points near the tool)
    double horizon = 0.0;    ///< [s] how far ahead e_k was measured (0: not measured this frame)
  };
  /// `now`: frame k's residuals against its own model; `used`: against the model the ticks used at
  /// its capture time (null when there was none, e.g. the first frame).
  Frame push(double t_capture, const ResidualStats& now, const ResidualStats* used);
  void reset() noexcept;

 private:
  ErrorBoundConfig config_;
  std::deque<std::pair<double, double>> history_;  ///< (capture time, local error)
  double prev_offset_ = 0.0;  ///< o of the previous frame (applied by the ticks that used it)
  double prev_time_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace frdac::pipeline
