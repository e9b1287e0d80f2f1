#include "frdac/sim/circle_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace frdac::sim {

const char* to_string(CircleFit3::Status s) {
  switch (s) {
    case CircleFit3::Status::Ok: return "ok";
    case CircleFit3::Status::TooFewPoints: return "too_few_points";
    case CircleFit3::Status::Collinear: return "collinear";
    case CircleFit3::Status::NonFinite: return "non_finite";
  }
  return "unknown";
}

CircleFit3 fit_circle_3d(const std::vector<Vec3>& input, double collinear_tolerance) {
  CircleFit3 res;
  if (!all_finite(input)) {
    res.status = CircleFit3::Status::NonFinite;
    res.reason = "non-finite point";
    return res;
  }
  // Remove exact duplicates, keeping the first occurrence and the input order.
  std::vector<Vec3> pts;
  pts.reserve(input.size());
  for (const auto& p : input)
    if (std::none_of(pts.begin(), pts.end(), [&](const Vec3& q) { return q == p; })) pts.push_back(p);
  res.points = pts.size();
  if (pts.size() < 3) {
    res.status = CircleFit3::Status::TooFewPoints;
    res.reason = "circle fit needs at least 3 distinct points, got " + std::to_string(pts.size());
    return res;
  }
  const auto n = static_cast<Eigen::Index>(pts.size());
  Vec3 centroid = Vec3::Zero();
  for (const auto& p : pts) centroid += p;
  centroid /= static_cast<double>(pts.size());
  Eigen::Matrix3Xd A(3, n);
  for (Eigen::Index i = 0; i < n; ++i) A.col(i) = pts[static_cast<std::size_t>(i)] - centroid;
  Eigen::JacobiSVD<Eigen::Matrix3Xd> svd(A, Eigen::ComputeFullU);
  const Vec3 sv = svd.singularValues();
  if (!(sv(1) > collinear_tolerance * sv(0))) {
    res.status = CircleFit3::Status::Collinear;
    res.reason = "points are collinear: no unique circle";
    return res;
  }
  const Vec3 normal = svd.matrixU().col(2).normalized();
  // Project onto the plane and mean-centre (the projections of centred points are centred).
  std::vector<Vec3> proj(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Vec3 a = pts[i] - centroid;
    proj[i] = a - a.dot(normal) * normal;
  }
  // u: from the 1st to the 2nd projected point (first distinct one if they coincide).
  Vec3 u = Vec3::Zero();
  for (std::size_t j = 1; j < proj.size() && !(u.norm() > 0.0); ++j) u = proj[j] - proj[0];
  u.normalize();
  const Vec3 v = u.cross(normal);   // package convention for the 2-D coordinates
  // Kasa: [2x 2y 1] (a b c)^T = x^2 + y^2.
  Eigen::MatrixX3d M(n, 3);
  Eigen::VectorXd b(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double x = proj[static_cast<std::size_t>(i)].dot(u), y = proj[static_cast<std::size_t>(i)].dot(v);
    M(i, 0) = 2.0 * x;
    M(i, 1) = 2.0 * y;
    M(i, 2) = 1.0;
    b(i) = x * x + y * y;
  }
  const Eigen::Vector3d abc = M.colPivHouseholderQr().solve(b);
  const double r2 = abc(2) + abc(0) * abc(0) + abc(1) * abc(1);
  res.centre = centroid + abc(0) * u + abc(1) * v;
  res.radius = std::sqrt(std::max(r2, 0.0));
  res.normal = normal;
  res.u = u;
  res.v = normal.cross(u);
  double ss = 0.0;
  for (const auto& p : pts) {
    const Vec3 d = p - res.centre;
    const double h = d.dot(normal);
    const double rho = (d - h * normal).norm();
    ss += h * h + (rho - res.radius) * (rho - res.radius);
  }
  res.rms = std::sqrt(ss / static_cast<double>(pts.size()));
  res.status = CircleFit3::Status::Ok;
  return res;
}

std::vector<Vec3> sample_circle(const CircleFit3& c, int n, double offset, bool repeat_first) {
  std::vector<Vec3> out;
  if (n <= 0) return out;
  out.reserve(static_cast<std::size_t>(n));
  const Vec3 centre = c.centre + offset * c.normal;
  for (int k = 0; k < n; ++k) {
    const double th = repeat_first ? (n > 1 ? 2.0 * std::numbers::pi * k / (n - 1) : 0.0)
                                   : 2.0 * std::numbers::pi * k / n;
    out.push_back(centre + c.radius * (std::cos(th) * c.u + std::sin(th) * c.v));
  }
  return out;
}

}  // namespace frdac::sim
