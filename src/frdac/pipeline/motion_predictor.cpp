#include "frdac/pipeline/motion_predictor.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <vector>

namespace frdac::pipeline {
namespace {

/// The similarity that maps the four points `a` onto `b` (least squares, with scale; frdac::umeyama
/// allocates nothing). Identity when degenerate.
Similarity3 fit_similarity(const std::array<Vec3, 4>& a, const std::array<Vec3, 4>& b) {
  Similarity3 T;
  if (!umeyama(a.data(), b.data(), a.size(), true, T) || !T.R.allFinite() || !T.t.allFinite()) return Similarity3::identity();
  return T;
}

}  // namespace

std::string validate(const MotionPredictorConfig& c) {
  if (!(c.max_horizon_frames > 0.0 && c.max_horizon_frames <= 2.0)) return "max_horizon_frames must be in (0, 2]";
  if (!(c.max_correction > 0.0) || !std::isfinite(c.max_correction)) return "max_correction must be finite and > 0";
  if (!(c.ridge >= 0.0) || !std::isfinite(c.ridge)) return "ridge must be finite and >= 0";
  if (c.order < 1 || c.order > 8) return "order must be in [1, 8]";
  if (c.history < 4 || c.min_history < 1) return "history must be >= 4 and min_history >= 1";
  return {};
}

std::array<Vec3, 4> MotionPredictor::control_points_of(const std::vector<Vec3>& points) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo, c = Vec3::Zero();
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    c += p;
  }
  if (points.empty()) return {Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  c /= static_cast<double>(points.size());
  const Vec3 half = (0.5 * (hi - lo)).cwiseMax(Vec3::Constant(1e-3));
  return {c, c + Vec3(half.x(), 0, 0), c + Vec3(0, half.y(), 0), c + Vec3(0, 0, half.z())};
}

MotionPredictor::MotionPredictor(const MotionPredictorConfig& config, const std::array<Vec3, 4>& control_points_model)
    : config_(config), q_(control_points_model) {
  config_.order = std::clamp(config_.order, 1, 8);
  config_.history = std::max<std::size_t>(config_.history, static_cast<std::size_t>(config_.order) + 3);
  config_.min_history = std::clamp<std::size_t>(config_.min_history, static_cast<std::size_t>(config_.order) + 3,
                                                config_.history);
}

std::shared_ptr<const Prediction> MotionPredictor::push(double t_capture, const Affine3& T) {
  auto pred = std::make_shared<Prediction>();
  pred->max_correction_ = config_.max_correction;
  pred->max_h_ = config_.max_horizon_frames;
  pred->t0_ = t_capture;
  Sample s{t_capture, {}};
  for (int i = 0; i < 4; ++i) s.x[static_cast<std::size_t>(i)] = T * q_[static_cast<std::size_t>(i)];
  bool finite = std::isfinite(t_capture);
  for (const auto& x : s.x) finite = finite && x.allFinite();
  if (!finite || (!history_.empty() && !(t_capture > history_.back().t))) {
    history_.clear();
    if (finite) history_.push_back(s);
    return pred;
  }
  history_.push_back(s);
  while (history_.size() > config_.history) history_.pop_front();
  std::size_t n = history_.size();
  if (!config_.enabled || n < config_.min_history) return pred;
  // Uniform sampling (an AR model is in samples): every interval within 25 % of the newest one.
  // Scanning from the newest backwards, everything before the last irregular interval (a camera gap,
  // a dropped frame) is forgotten at once, so the prediction resumes min_history frames after a gap.
  const double dt_ref = history_[n - 1].t - history_[n - 2].t;
  for (std::size_t k = n - 1; k >= 1; --k) {
    const double h = history_[k].t - history_[k - 1].t;
    if (!(std::abs(h - dt_ref) <= 0.25 * dt_ref)) {
      history_.erase(history_.begin(), history_.begin() + static_cast<std::ptrdiff_t>(k));  // keep the uniform tail
      if (history_.size() < config_.min_history) return pred;
      break;
    }
  }
  const std::size_t kept = history_.size();
  if (kept < config_.min_history) return pred;
  const double dt = (history_.back().t - history_.front().t) / static_cast<double>(kept - 1);
  // Pooled AR(p) over the 12 mean-removed coordinate series.
  n = kept;
  const int p = config_.order;
  std::array<double, 12> mu{};
  for (const auto& h : history_)
    for (int i = 0; i < 4; ++i)
      for (int d = 0; d < 3; ++d) mu[static_cast<std::size_t>(3 * i + d)] += h.x[static_cast<std::size_t>(i)][d];
  for (auto& m : mu) m /= static_cast<double>(n);
  auto val = [&](std::size_t k, int series) {
    return history_[k].x[static_cast<std::size_t>(series / 3)][series % 3] - mu[static_cast<std::size_t>(series)];
  };
  Eigen::MatrixXd AtA = Eigen::MatrixXd::Zero(p, p);
  Eigen::VectorXd Atb = Eigen::VectorXd::Zero(p);
  Eigen::VectorXd row(p);
  for (int series = 0; series < 12; ++series)
    for (std::size_t k = static_cast<std::size_t>(p); k < n; ++k) {
      for (int i = 0; i < p; ++i) row(i) = val(k - 1 - static_cast<std::size_t>(i), series);
      AtA += row * row.transpose();
      Atb += row * val(k, series);
    }
  const double tr = AtA.trace();
  if (!(tr > 0.0)) return pred;  // no motion at all: nothing to predict (identity is right)
  AtA.diagonal().array() += config_.ridge * tr / p;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(AtA);
  if (ldlt.info() != Eigen::Success) return pred;
  const Eigen::VectorXd a = ldlt.solve(Atb);
  if (!a.allFinite()) return pred;
  // Two steps ahead for every series.
  std::vector<double> ext(static_cast<std::size_t>(p) + 2);
  for (int series = 0; series < 12; ++series) {
    for (int i = 0; i < p; ++i) ext[static_cast<std::size_t>(i)] = val(n - static_cast<std::size_t>(p) + static_cast<std::size_t>(i), series);
    for (int step = 0; step < 2; ++step) {
      double v = 0.0;
      for (int i = 0; i < p; ++i) v += a(i) * ext[static_cast<std::size_t>(p + step - 1 - i)];
      ext[static_cast<std::size_t>(p + step)] = v;
    }
    const auto pt = static_cast<std::size_t>(series / 3);
    const int d = series % 3;
    const double m = mu[static_cast<std::size_t>(series)];
    pred->x0_[pt][d] = history_.back().x[pt][d];
    pred->x1_[pt][d] = ext[static_cast<std::size_t>(p)] + m;
    pred->x2_[pt][d] = ext[static_cast<std::size_t>(p + 1)] + m;
  }
  for (std::size_t i = 0; i < 4; ++i)
    if (!pred->x1_[i].allFinite() || !pred->x2_[i].allFinite()) return pred;
  pred->dt_ = dt;
  pred->ok_ = true;
  return pred;
}

Similarity3 Prediction::correction(double t, bool* active, bool* limited) const {
  if (active) *active = false;
  if (limited) *limited = false;
  if (!ok_ || !std::isfinite(t)) return Similarity3::identity();
  // Up to max_h frames ahead: predicted; from max_h to 2 max_h (a late frame, a gap) the correction
  // at max_h fades linearly to none; beyond: the model as captured, the measured data. No step.
  const double h_raw = (t - t0_) / dt_;
  if (!(h_raw < 2.0 * max_h_)) return Similarity3::identity();
  const double h = std::clamp(h_raw, 0.0, max_h_);
  double fade = h_raw > max_h_ ? (2.0 * max_h_ - h_raw) / max_h_ : 1.0;
  // Quadratic Lagrange basis through h = 0, 1, 2.
  const double l0 = 0.5 * (h - 1.0) * (h - 2.0), l1 = -h * (h - 2.0), l2 = 0.5 * h * (h - 1.0);
  std::array<Vec3, 4> x;
  double largest = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    x[i] = l0 * x0_[i] + l1 * x1_[i] + l2 * x2_[i];
    largest = std::max(largest, (x[i] - x0_[i]).norm());
  }
  if (!std::isfinite(largest)) return Similarity3::identity();
  // A larger predicted move than max_correction is scaled down to it (never refused at once: the AC
  // surface must not step between ticks).
  if (fade * largest > max_correction_) {
    fade = max_correction_ / largest;
    if (limited) *limited = true;
  }
  for (std::size_t i = 0; i < 4; ++i) x[i] = x0_[i] + fade * (x[i] - x0_[i]);
  if (active) *active = true;
  return fit_similarity(x0_, x);
}

}  // namespace frdac::pipeline
