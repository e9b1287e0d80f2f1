#pragma once
// The bunny correspondence problems of TEASER++'s protocol, shared by tests/registration/test_bunny.cpp
// and bench/registration (the Stanford bunny, bun_zipper_res3.ply, from FRDAC_SHARED_DATA_DIR):
// 1,000 source points, dst = s R src + t + noise (|noise| <= bound, 1 % of the scaled extent), a
// share of the pairs replaced by points uniform in a box twice the target's extent.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "frdac/core/io.hpp"
#include "frdac/core/rng.hpp"
#include "frdac/core/transforms.hpp"
#include "frdac/registration/pairwise.hpp"

namespace frdac::registration::testing {

struct BunnyCase {
  double outliers;
  bool scale;
  std::uint64_t seed;
};
/// gtest's name for a case (found by ADL).
inline void PrintTo(const BunnyCase& c, std::ostream* os) {
  *os << c.outliers * 100 << " % outliers, " << (c.scale ? "scale" : "rigid") << ", seed " << c.seed;
}

/// The bunny's vertices, or null when the data directory does not have it.
inline const std::vector<Vec3>* bunny_points(const std::string& data_dir) {
  static const std::vector<Vec3> pts = [&] {
    const std::string path = data_dir + "/bunny/bun_zipper_res3.ply";
    if (!std::filesystem::exists(path)) return std::vector<Vec3>{};
    return read_cloud(path).points;  // x, y, z; the confidence and intensity properties are ignored
  }();
  return pts.empty() ? nullptr : &pts;
}

struct BunnyProblem {
  std::vector<Vec3> src, dst;
  Similarity3 truth;
  double bound = 0.0, extent = 0.0;
};

inline BunnyProblem make_bunny_problem(const std::vector<Vec3>& bunny, const BunnyCase& c) {
  Rng rng(derive_seed(c.seed, 42));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::size_t> idx(bunny.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::shuffle(idx.begin(), idx.end(), rng);
  BunnyProblem p;
  p.extent = bounding_box(bunny).diagonal();
  p.truth.s = c.scale ? std::exp(std::log(2.0) * u(rng)) : 1.0;  // 0.5-2, log-uniform
  p.truth.R = Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
  p.truth.t = Vec3(u(rng), u(rng), u(rng));
  p.bound = 0.01 * p.extent * p.truth.s;  // 1 % of the (scaled) extent, as TEASER++'s examples
  Aabb box;
  for (std::size_t k = 0; k < 1000; ++k) {
    const Vec3& a = bunny[idx[k]];
    Vec3 n(u(rng), u(rng), u(rng));
    n *= p.bound / std::sqrt(3.0);  // |n| <= bound
    p.src.push_back(a);
    p.dst.push_back(p.truth * a + n);
    box.extend(p.dst.back());
  }
  const Vec3 lo = box.min - 0.5 * box.extent(), span = 2.0 * box.extent();
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (std::size_t k = 0; k < 1000; ++k)
    if (u01(rng) < c.outliers) p.dst[k] = lo + Vec3(u01(rng) * span.x(), u01(rng) * span.y(), u01(rng) * span.z());
  return p;
}

/// The correspondence-mode config the protocol uses: the problem's noise bound, a [0.25, 4] prior.
inline PairwiseConfig bunny_config(const BunnyProblem& p, bool scale) {
  PairwiseConfig c;
  c.correspondences = true;
  c.scale = scale;
  c.noise_bound = p.bound;
  c.scale_min = 0.25;
  c.scale_max = 4.0;
  return c;
}

}  // namespace frdac::registration::testing
