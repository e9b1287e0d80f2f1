// The robust solver's pair kernels (registration/pair_rows.hpp): the AVX2 path gives exactly the
// portable path's answers, and the scale-grid spans are the grid points inside each pair's interval.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "frdac/core/simd.hpp"
#include "frdac/registration/pair_rows.hpp"
#include "frdac/registration/robust_solver.hpp"
#include "synthetic.hpp"

using namespace frdac;
using namespace frdac::registration;

namespace {

constexpr double kStep = 0.0025;

detail::ScaleBins grid_of(double lo, double hi, double pair_bound) {
  detail::ScaleBins g;
  g.pair_bound = pair_bound;
  g.lo = lo;
  g.hi = hi;
  g.l0 = std::log(lo);
  g.inv_step = 1.0 / kStep;
  g.bins = static_cast<std::int32_t>(std::ceil((std::log(hi) - g.l0) / kStep)) + 1;
  return g;
}

/// Random correspondences with some coincident and near-coincident points (la < 1e-9, la = 0).
void make_points(std::size_t n, std::uint64_t seed, std::vector<Vec3>& a, std::vector<Vec3>& b) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (std::size_t k = 0; k < n; ++k) {
    a.emplace_back(U(rng), U(rng), U(rng));
    b.emplace_back(1.7 * a.back() + 0.3 * Vec3(U(rng), U(rng), U(rng)));
  }
  a[5] = a[4];
  a[9] = a[8] + Vec3(1e-10, 0.0, 0.0);
  b[12] = b[11];
}

struct Spans {
  std::vector<std::vector<std::int32_t>> first, end;
};

Spans spans_on(simd::Isa isa, const std::vector<Vec3>& a, const std::vector<Vec3>& b, const detail::ScaleBins& g) {
  EXPECT_TRUE(simd::set_active(isa));
  detail::PairRows rows(a, b);
  const detail::BinningLog ln;
  Spans s;
  for (std::size_t i = 0; i < a.size(); ++i) {
    std::vector<std::int32_t> f(a.size(), -7), e(a.size(), -7);
    rows.row(i);
    rows.bin_row(i, g, ln, f.data(), e.data());
    s.first.push_back(f);
    s.end.push_back(e);
  }
  return s;
}

}  // namespace

TEST(PairRows, ScaleSpansAreTheGridPointsInsideEachInterval) {
  std::vector<Vec3> a, b;
  make_points(61, 3, a, b);
  const detail::ScaleBins g = grid_of(1.5, 1.9, 0.01);
  detail::PairRows rows(a, b);
  const detail::BinningLog ln;
  std::vector<std::int32_t> f(a.size()), e(a.size());
  std::size_t spanning = 0, empty = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    rows.row(i);
    rows.bin_row(i, g, ln, f.data(), e.data());
    for (std::size_t j = i + 1; j < a.size(); ++j) {
      const double la = (a[j] - a[i]).norm(), lb = (b[j] - b[i]).norm();
      // The reference: every grid point v_k = exp(l0 + k step) inside [lo', hi'] (libm), away from
      // the interval's ends by more than the binning logarithm's 1e-8.
      const double s0 = la < 1e-9 ? 0.0 : std::max((lb - g.pair_bound) / la, g.lo);
      const double s1 = la < 1e-9 ? -1.0 : std::min((lb + g.pair_bound) / la, g.hi);
      if (f[j] == g.empty()) {
        EXPECT_EQ(e[j], g.empty());
        ++empty;
      } else {
        ASSERT_LT(f[j], e[j]);
        ASSERT_LE(e[j], g.bins);
        ++spanning;
      }
      for (std::int32_t k = 0; k < g.bins; ++k) {
        const double lv = g.l0 + k * kStep;
        const bool in = f[j] <= k && k < e[j];
        const bool inside = s1 >= s0 && lv > std::log(s0) + 1e-7 && lv < std::log(s1) - 1e-7;
        const bool outside = s1 < s0 || lv < std::log(s0) - 1e-7 || lv > std::log(s1) + 1e-7;
        if (inside) {
          EXPECT_TRUE(in) << i << "," << j << "," << k;
        }
        if (outside) {
          EXPECT_FALSE(in) << i << "," << j << "," << k;
        }
      }
    }
  }
  EXPECT_GT(spanning, 100u);
  EXPECT_GT(empty, 100u);
}

TEST(PairRows, Avx2PathEqualsThePortablePathExactly) {
  if (simd::cpu_best() != simd::Isa::Avx2) GTEST_SKIP() << "this CPU has only the portable path";
  const simd::Isa saved = simd::active();
  std::vector<Vec3> a, b;
  make_points(203, 11, a, b);  // 203: rows of every length mod 4 (the AVX2 tail)
  for (const detail::ScaleBins& g : {grid_of(0.5, 3.0, 0.05), grid_of(0.1, 10.0, 0.002), grid_of(1.6, 1.8, 0.2)}) {
    const Spans p = spans_on(simd::Isa::Portable, a, b, g);
    const Spans v = spans_on(simd::Isa::Avx2, a, b, g);
    for (std::size_t i = 0; i < a.size(); ++i)
      for (std::size_t j = i + 1; j < a.size(); ++j) {
        ASSERT_EQ(p.first[i][j], v.first[i][j]) << i << "," << j;
        ASSERT_EQ(p.end[i][j], v.end[i][j]) << i << "," << j;
      }
  }
  // The whole histogram vote (above max_scale_pairs) gives the same solution on both paths.
  std::vector<Vec3> src, dst;
  make_points(700, 5, src, dst);
  const Similarity3 T{1.15, Mat3(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized())), Vec3(0.1, -0.2, 0.3)};
  for (std::size_t k = 0; k < 210; ++k) dst[k] = T * src[k];  // 30 % inliers
  RobustSolverConfig cfg;
  cfg.noise_bound = 0.002;
  cfg.max_scale_pairs = 20000;
  ASSERT_TRUE(simd::set_active(simd::Isa::Portable));
  const auto rp = solve_robust(src, dst, cfg);
  ASSERT_TRUE(simd::set_active(simd::Isa::Avx2));
  const auto rv = solve_robust(src, dst, cfg);
  simd::set_active(saved);
  ASSERT_TRUE(rp.ok()) << rp.reason;
  EXPECT_EQ(rp.inliers, rv.inliers);
  EXPECT_EQ(rp.scale, rv.scale);
  EXPECT_EQ(rp.T_target_source.R, rv.T_target_source.R);
  EXPECT_NEAR(rp.scale, 1.15, 0.01);
}
