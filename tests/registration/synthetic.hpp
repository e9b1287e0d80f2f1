#pragma once
// Synthetic test geometry for the registration tests: a bent ellipsoid with Gaussian bumps (no
// symmetry), sampled with normals; random similarities; partial views.
#include <cmath>
#include <random>
#include <vector>

#include "frdac/core/rng.hpp"
#include "frdac/core/transforms.hpp"
#include "frdac/core/types.hpp"

namespace frdac::registration::testing {

inline Vec3 surface_point(double u, double v) {
  // u in [0, 2pi) around, v in (0, pi) along.
  const double a = 0.15, b = 0.08, c = 0.055;
  Vec3 p(a * std::cos(v), b * std::sin(v) * std::cos(u), c * std::sin(v) * std::sin(u));
  const Vec3 n0 = Vec3(p.x() / (a * a), p.y() / (b * b), p.z() / (c * c)).normalized();
  const double bumps[6][4] = {{0.5, 1.0, 0.012, 0.35}, {2.0, 2.0, 0.010, 0.3},  {3.5, 0.7, 0.014, 0.4},
                              {4.8, 2.4, 0.009, 0.3},  {1.2, 2.6, 0.011, 0.35}, {5.6, 1.5, 0.013, 0.3}};
  double h = 0;
  for (const auto& bm : bumps) {
    const double du = std::remainder(u - bm[0], 2 * M_PI), dv = v - bm[1];
    h += bm[2] * std::exp(-(du * du + dv * dv) / (bm[3] * bm[3]));
  }
  p += h * n0;
  // bend around z and twist
  const double bend = 0.8 * p.x();
  p.y() += 0.5 * p.x() * p.x() / 0.15;
  const double ct = std::cos(bend), st = std::sin(bend);
  const double y = ct * p.y() - st * p.z(), z = st * p.y() + ct * p.z();
  p.y() = y;
  p.z() = z;
  return p;
}

/// n random points (with outward normals) on the surface.
inline PointCloud sample_surface(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  std::uniform_real_distribution<double> U(0.0, 2 * M_PI), V(0.0, 1.0);
  PointCloud pc;
  while (pc.points.size() < n) {
    const double u = U(rng);
    const double v = std::acos(1.0 - 2.0 * V(rng));  // area-ish uniform along the ellipsoid
    if (v < 0.05 || v > M_PI - 0.05) continue;
    const double e = 1e-5;
    const Vec3 p = surface_point(u, v);
    const Vec3 pu = (surface_point(u + e, v) - surface_point(u - e, v)) / (2 * e);
    const Vec3 pv = (surface_point(u, v + e) - surface_point(u, v - e)) / (2 * e);
    const Vec3 nrm = pv.cross(pu).normalized();  // outward (checked on the undeformed ellipsoid)
    pc.points.push_back(p);
    pc.normals.push_back(nrm);
  }
  return pc;
}

inline Mat3 random_rotation(Rng& rng, double max_angle = M_PI) {
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> A(0, max_angle);
  const Vec3 axis = Vec3(N(rng), N(rng), N(rng)).normalized();
  return Eigen::AngleAxisd(A(rng), axis).toRotationMatrix();
}

inline Vec3 random_unit(Rng& rng) {
  std::normal_distribution<double> N(0, 1);
  return Vec3(N(rng), N(rng), N(rng)).normalized();
}

}  // namespace frdac::registration::testing
