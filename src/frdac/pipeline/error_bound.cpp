#include "frdac/pipeline/error_bound.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>

namespace frdac::pipeline {

double combine(const ErrorBoundTerms& t, double k) {
  const double s2 = t.registration * t.registration + t.calibration * t.calibration + t.motion * t.motion +
                    t.robot * t.robot;
  const double m = std::abs(t.registration_bias) + k * std::sqrt(s2);
  return std::isnan(m) ? std::numeric_limits<double>::infinity() : m;  // unknown is unbounded, never 0
}

CalibrationTre::CalibrationTre(std::span<const Vec3> fiducials_R, double fre) {
  const std::size_t n = fiducials_R.size();
  if (n < 4 || !std::isfinite(fre) || fre < 0.0) return;
  Vec3 c = Vec3::Zero();
  for (const auto& p : fiducials_R) {
    if (!p.allFinite()) return;
    c += p;
  }
  c /= static_cast<double>(n);
  Mat3 cov = Mat3::Zero();
  for (const auto& p : fiducials_R) cov += (p - c) * (p - c).transpose();
  Eigen::SelfAdjointEigenSolver<Mat3> eig(cov);
  const double spread = cov.trace() / static_cast<double>(n);  // mean squared distance from the centroid
  if (eig.info() != Eigen::Success) return;
  for (int k = 0; k < 3; ++k) {
    axes_[static_cast<std::size_t>(k)] = eig.eigenvectors().col(k).normalized();
    double f2 = 0.0;
    for (const auto& p : fiducials_R) {
      const Vec3 d = p - c;
      f2 += d.squaredNorm() - std::pow(d.dot(axes_[static_cast<std::size_t>(k)]), 2);
    }
    f2_[static_cast<std::size_t>(k)] = f2 / static_cast<double>(n);
    if (!(f2_[static_cast<std::size_t>(k)] > 1e-9 * spread)) return;  // collinear fiducials: no TRE field
  }
  const double nn = static_cast<double>(n);
  fle2_over_n_ = fre * fre * nn / (nn - 2.0) / nn;
  centroid_ = c;
  ok_ = true;
}

double CalibrationTre::tre(const Vec3& p, double fallback) const noexcept {
  if (!ok_ || !p.allFinite()) return fallback;
  const Vec3 d = p - centroid_;
  double sum = 0.0;
  for (std::size_t k = 0; k < 3; ++k) sum += (d.squaredNorm() - std::pow(d.dot(axes_[k]), 2)) / f2_[k];
  return std::sqrt(fle2_over_n_ * (1.0 + sum / 3.0));
}

ResidualStats robust_residual_stats(std::vector<double>& r) {
  ResidualStats s;
  s.count = r.size();
  if (r.empty()) return s;
  auto median_of = [](std::vector<double>& v) {
    const std::size_t h = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h), v.end());
    double m = v[h];
    if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h)));
    return m;
  };
  const double med = median_of(r);
  for (auto& x : r) x = std::abs(x - med);
  s.offset = med;
  s.bias = std::abs(med);
  s.sigma = 1.4826 * median_of(r);
  return s;
}

LocalErrorTracker::Frame LocalErrorTracker::push(double t_capture, const ResidualStats& now, const ResidualStats* used) {
  const auto& b = config_;
  Frame f;
  f.residual = now;
  const bool enough = now.count >= b.residual_min_points;
  // e_k: this frame's points against the model the ticks used at its capture time (with its correction).
  double ahead = std::numeric_limits<double>::quiet_NaN();
  if (used && used->count >= b.residual_min_points && std::isfinite(used->offset)) {
    ahead = used->offset - (b.local_correction ? prev_offset_ : 0.0);
    if (t_capture > prev_time_) f.horizon = t_capture - prev_time_;
  }
  f.offset = b.local_correction && enough && std::isfinite(now.offset) ? now.offset : 0.0;
  double err = std::numeric_limits<double>::quiet_NaN();
  if (b.local_correction) err = std::isfinite(ahead) ? std::abs(ahead) : (enough ? now.bias : err);
  else if (enough) err = std::max(now.bias, std::isfinite(ahead) ? std::abs(ahead) : 0.0);
  // The largest local error over the last breath bounds the one the coming ticks will see.
  if (std::isfinite(err)) history_.emplace_back(t_capture, err);
  while (!history_.empty() && history_.front().first < t_capture - b.residual_history_s) history_.pop_front();
  f.residual.bias = 0.0;
  for (const auto& [t_frame, e] : history_) f.residual.bias = std::max(f.residual.bias, e);
  prev_offset_ = f.offset;
  prev_time_ = t_capture;
  return f;
}

void LocalErrorTracker::reset() noexcept {
  history_.clear();
  prev_offset_ = 0.0;
  prev_time_ = std::numeric_limits<double>::quiet_NaN();
}

}  // namespace frdac::pipeline
