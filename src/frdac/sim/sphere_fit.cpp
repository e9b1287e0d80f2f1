#include "frdac/sim/sphere_fit.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace frdac::sim {

const char* to_string(SphereFitResult::Status s) {
  switch (s) {
    case SphereFitResult::Status::Ok: return "ok";
    case SphereFitResult::Status::TooFewPoints: return "too_few_points";
    case SphereFitResult::Status::Degenerate: return "degenerate";
    case SphereFitResult::Status::NonFinite: return "non_finite";
  }
  return "unknown";
}

SphereFitResult fit_sphere(const std::vector<Vec3>& pts, const SphereFitConfig& cfg) {
  SphereFitResult res;
  res.points = pts.size();
  const std::size_t min_pts = std::max<std::size_t>(cfg.min_points, 4);
  if (pts.size() < min_pts) {
    res.status = SphereFitResult::Status::TooFewPoints;
    res.reason = "sphere fit needs at least " + std::to_string(min_pts) + " points, got " + std::to_string(pts.size());
    return res;
  }
  if (!all_finite(pts)) {
    res.status = SphereFitResult::Status::NonFinite;
    res.reason = "non-finite point";
    return res;
  }
  // Centre the data for conditioning.
  Vec3 mean = Vec3::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  double scale = 0.0;
  for (const auto& p : pts) scale += (p - mean).squaredNorm();
  scale = std::sqrt(scale / static_cast<double>(pts.size()));
  if (!(scale > 0.0)) {
    res.status = SphereFitResult::Status::Degenerate;
    res.reason = "all points coincide";
    return res;
  }
  Eigen::Matrix4d AtA = Eigen::Matrix4d::Zero();
  Eigen::Vector4d Atb = Eigen::Vector4d::Zero();
  for (const auto& p0 : pts) {
    const Vec3 p = (p0 - mean) / scale;
    const Eigen::Vector4d a(2.0 * p.x(), 2.0 * p.y(), 2.0 * p.z(), 1.0);
    AtA += a * a.transpose();
    Atb += a * p.squaredNorm();
  }
  Eigen::JacobiSVD<Eigen::Matrix4d> svd(AtA, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const auto& sv = svd.singularValues();
  if (!(sv(3) > 1e-9 * sv(0))) {
    res.status = SphereFitResult::Status::Degenerate;
    res.reason = "points are coplanar or collinear: the algebraic sphere fit is rank deficient";
    return res;
  }
  const Eigen::Vector4d x = svd.solve(Atb);
  Vec3 c = x.head<3>();
  const double r2 = x(3) + c.squaredNorm();
  double r = r2 > 0.0 ? scale * std::sqrt(r2) : 0.0;
  c *= scale;
  const bool fixed = cfg.known_radius > 0.0;
  if (fixed) r = cfg.known_radius;
  // Gauss-Newton on sum (|p - c| - r)^2.
  for (int it = 0; it < cfg.iterations; ++it) {
    Eigen::Matrix4d JtJ = Eigen::Matrix4d::Zero();
    Eigen::Vector4d Jtr = Eigen::Vector4d::Zero();
    for (const auto& p0 : pts) {
      const Vec3 d = (p0 - mean) - c;
      const double dn = d.norm();
      if (!(dn > 0.0)) continue;
      const double resid = dn - r;
      Eigen::Vector4d J;
      J.head<3>() = -d / dn;
      J(3) = -1.0;
      JtJ += J * J.transpose();
      Jtr += J * resid;
    }
    Eigen::Vector4d delta = Eigen::Vector4d::Zero();
    if (fixed) {
      delta.head<3>() = JtJ.topLeftCorner<3, 3>().ldlt().solve(-Jtr.head<3>());
    } else {
      delta = JtJ.ldlt().solve(-Jtr);
    }
    if (!delta.allFinite()) {
      res.status = SphereFitResult::Status::Degenerate;
      res.reason = "Gauss-Newton step is not finite";
      return res;
    }
    c += delta.head<3>();
    if (!fixed) r += delta(3);
    res.iterations = it + 1;
    if (delta.norm() < 1e-13) break;
  }
  double ss = 0.0;
  for (const auto& p0 : pts) {
    const double e = ((p0 - mean) - c).norm() - r;
    ss += e * e;
  }
  res.centre = c + mean;
  res.radius = r;
  res.rms = std::sqrt(ss / static_cast<double>(pts.size()));
  res.status = SphereFitResult::Status::Ok;
  return res;
}

}  // namespace frdac::sim
