#pragma once
/// @file motion_predictor.hpp
/// Latency compensation for the registered model (beyond the paper).
///
/// Why: at 10 Hz with ~60 ms capture-to-delivery latency, a frame is 60-160 ms old on the ticks that
/// use it; the breathing tissue moves up to ~2.7 mm in that time (fast level), which measured as the
/// largest part of the model's clearance error (docs/pipeline.md). Respiratory and pump motion is
/// quasi-periodic, so it is predictable from its own recent history (the approach of motion-
/// compensated beating-heart / respiratory active constraints, e.g. AR or Fourier predictors).
///
/// Method [R]: the registered similarity T_k (model -> R) of every frame moves four control points
/// of the model (its centroid and the centroid plus each half extent of its bounding box). Their 12
/// coordinates form 12 time series sampled at the capture times. One autoregressive model of order
/// p, x_k - mu = sum_i a_i (x_{k-i} - mu), pooled over the 12 mean-removed series of the last
/// `history` frames, is fitted by ridge-regularised least squares; it predicts two samples ahead, and a
/// quadratic through (x_k, x_k+1, x_k+2) gives every point at any time t in [t_k, t_k + 2 dt]. At a
/// tick, the similarity that maps the four points of T_k onto their predicted positions (Umeyama with
/// scale) is the correction dT, and the tick uses dT * T_k. AR(2) reproduces a pure sinusoid exactly;
/// the order 4 default also carries a second harmonic.
///
/// Guarantees: `push` never throws and publishes no prediction (`ok() == false`, correction =
/// identity) while the uniform history (intervals within 25 % of the newest) is shorter than
/// `min_history`, or when the fit is singular or not finite. `correction` never returns a NaN and never
/// steps: a predicted move above `max_correction` is scaled down to it, and beyond `max_horizon_frames`
/// the correction fades linearly to none at twice the horizon (a camera gap: the measured model). Frames: R (the PSM base). Units:
/// metres, seconds. `push` and `prediction` are for the camera thread; a `Prediction` is immutable and
/// can be read by the haptic thread (it allocates nothing when evaluated).

#include <array>
#include <cstddef>
#include <deque>
#include <memory>
#include <string>

#include "frdac/core/transforms.hpp"
#include "frdac/core/types.hpp"

namespace frdac::pipeline {

struct MotionPredictorConfig {
  bool enabled = false;
  std::size_t history = 30;        ///< frames in the fit (3 s at 10 Hz: 3-6 breaths of 1-2 Hz)
  std::size_t min_history = 12;    ///< fewer frames: no prediction
  int order = 4;                   ///< AR order p (2 = one sinusoid; 4 = plus a harmonic)
  double ridge = 1e-6;             ///< ridge on the normal equations, relative to their trace
  double max_correction = 0.008;   ///< [m] largest move of a control point from T_k (larger predictions are scaled down; super-fast: ~5 mm in 0.16 s)
  double max_horizon_frames = 2.0; ///< (0, 2]: predicted up to t_k + this x dt, then faded to none at twice this
};

/// Empty when usable, else the reason (history >= min_history >= order + 3 is enforced by clamping).
[[nodiscard]] std::string validate(const MotionPredictorConfig& config);

/// What the haptic side evaluates: the predicted correction dT(t) (R -> R) for the model of frame k.
class Prediction {
 public:
  /// dT at time t (pipeline clock); identity when not ok or beyond twice the horizon. `active`
  /// (optional): a correction applies at t; `limited`: the predicted move was scaled down to
  /// max_correction.
  [[nodiscard]] Similarity3 correction(double t, bool* active = nullptr, bool* limited = nullptr) const;
  [[nodiscard]] bool ok() const { return ok_; }
  [[nodiscard]] double t_capture() const { return t0_; }

 private:
  friend class MotionPredictor;
  bool ok_ = false;
  double t0_ = 0.0, dt_ = 0.1, max_h_ = 2.0, max_correction_ = 0.008;
  std::array<Vec3, 4> x0_{}, x1_{}, x2_{};  // control points at t0, t0 + dt, t0 + 2 dt (R)
};

class MotionPredictor {
 public:
  /// `control_points_model`: four non-coplanar model-frame points (see `control_points_of`).
  MotionPredictor(const MotionPredictorConfig& config, const std::array<Vec3, 4>& control_points_model);

  /// Adds the registered model of a frame captured at `t_capture` and returns the prediction to
  /// publish with it (ok() false when there is not enough uniform history yet).
  [[nodiscard]] std::shared_ptr<const Prediction> push(double t_capture, const Affine3& T_psmbase_model);
  /// Forgets the history (a registration that is not a similarity, a reset).
  void reset() { history_.clear(); }
  [[nodiscard]] std::size_t size() const { return history_.size(); }
  [[nodiscard]] const MotionPredictorConfig& config() const { return config_; }

  /// Centroid and centroid + half extent along x, y, z of the points' bounding box.
  [[nodiscard]] static std::array<Vec3, 4> control_points_of(const std::vector<Vec3>& points);

 private:
  struct Sample {
    double t;
    std::array<Vec3, 4> x;
  };
  MotionPredictorConfig config_;
  std::array<Vec3, 4> q_;
  std::deque<Sample> history_;
};

}  // namespace frdac::pipeline
