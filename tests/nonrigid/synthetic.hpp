#pragma once
// Synthetic shapes and smooth non-rigid deformations for the non-rigid tests (seeded).
#include <cmath>
#include <random>
#include <vector>

#include "frdac/core/rng.hpp"
#include "frdac/core/transforms.hpp"
#include "frdac/core/types.hpp"

namespace frdac::nonrigid::testing {

/// Points on a closed, capped tube (radius r, length len along z) with outward normals.
inline void tube(std::size_t n, std::uint64_t seed, std::vector<Vec3>& p, std::vector<Vec3>& nrm, double r = 0.02,
                 double len = 0.15) {
  Rng rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  p.clear();
  nrm.clear();
  const double side = 2 * M_PI * r * len, cap = M_PI * r * r;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = U(rng) * (side + 2 * cap);
    const double th = 2 * M_PI * U(rng);
    if (a < side) {
      p.emplace_back(r * std::cos(th), r * std::sin(th), len * (U(rng) - 0.5));
      nrm.emplace_back(std::cos(th), std::sin(th), 0.0);
    } else {
      const double rr = r * std::sqrt(U(rng));
      const double z = a < side + cap ? 0.5 * len : -0.5 * len;
      p.emplace_back(rr * std::cos(th), rr * std::sin(th), z);
      nrm.emplace_back(0.0, 0.0, z > 0 ? 1.0 : -1.0);
    }
  }
}

/// A smooth, clearly non-affine deformation [m]: two Gaussian bumps along the normal (amplitude
/// `amp`, width 25 mm) and a quadratic bend of the tube axis (`bend` at the ends).
inline std::vector<Vec3> deform(const std::vector<Vec3>& p, const std::vector<Vec3>& nrm, double amp = 0.004,
                                double bend = 0.004) {
  std::vector<Vec3> q(p.size());
  const Vec3 c1(0.02, 0.0, 0.03), c2(-0.02, 0.0, -0.04);
  const double w2 = 2 * 0.025 * 0.025;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double b = amp * (std::exp(-(p[i] - c1).squaredNorm() / w2) - 0.8 * std::exp(-(p[i] - c2).squaredNorm() / w2));
    const double zz = p[i].z() / 0.075;
    q[i] = p[i] + b * nrm[i] + Vec3(bend * zz * zz, 0.0, 0.0);
  }
  return q;
}

inline void add_noise(std::vector<Vec3>& p, double sd, std::uint64_t seed) {
  Rng rng(seed);
  std::normal_distribution<double> G(0.0, sd);
  for (Vec3& x : p) x += Vec3(G(rng), G(rng), G(rng));
}

inline double mean_error(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]).norm();
  return s / static_cast<double>(a.size());
}

/// Least-squares affine a -> b (the best any affine method can do with known correspondences).
inline Affine3 best_affine(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  Eigen::MatrixXd A(static_cast<Eigen::Index>(a.size()), 4), B(static_cast<Eigen::Index>(a.size()), 3);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    A.row(k) << a[i].x(), a[i].y(), a[i].z(), 1.0;
    B.row(k) = b[i].transpose();
  }
  const Eigen::MatrixXd X = A.colPivHouseholderQr().solve(B);  // 4 x 3
  Affine3 T = Affine3::Identity();
  T.linear() = X.topRows(3).transpose();
  T.translation() = X.row(3).transpose();
  return T;
}

inline Affine3 rigid_motion(double angle, const Vec3& axis, const Vec3& t) {
  Affine3 T = Affine3::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

}  // namespace frdac::nonrigid::testing
