#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "frdac/core/downsample.hpp"
#include "frdac/core/rng.hpp"
#include "frdac/core/simd.hpp"

namespace frdac {
namespace {

PointCloud random_cloud(std::size_t n, std::uint64_t seed, bool normals) {
  Rng rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PointCloud c;
  c.stamp = 1.25;
  for (std::size_t i = 0; i < n; ++i) {
    c.points.emplace_back(u(rng), u(rng), u(rng));
    if (normals) c.normals.push_back(Vec3(u(rng), u(rng), u(rng)).normalized());
  }
  return c;
}

TEST(Downsample, UniformIndicesExactCountSortedDistinct) {
  for (std::size_t size : {0u, 1u, 2u, 7u, 100u, 1000u, 12345u, 30001u}) {
    for (std::size_t n : {0u, 1u, 2u, 3u, 50u, 999u, 1000u, 1001u, 12000u, 40000u}) {
      const auto idx = uniform_indices(size, n);
      ASSERT_EQ(idx.size(), std::min(size, n)) << size << " " << n;
      for (std::size_t k = 0; k < idx.size(); ++k) {
        ASSERT_LT(idx[k], size);
        if (k) {
          ASSERT_LT(idx[k - 1], idx[k]);
        }
      }
      EXPECT_EQ(idx, uniform_indices(size, n));  // deterministic
    }
  }
}

TEST(Downsample, UniformIndicesEvenlySpread) {
  const std::size_t size = 100000, n = 12000;
  const auto idx = uniform_indices(size, n);
  const double stride = static_cast<double>(size) / n;
  for (std::size_t k = 1; k < idx.size(); ++k) {
    const double gap = static_cast<double>(idx[k] - idx[k - 1]);
    EXPECT_GE(gap, std::floor(stride));
    EXPECT_LE(gap, std::ceil(stride));
  }
  // First and last gaps are half a stride (bin centres), so the selection is symmetric.
  EXPECT_NEAR(static_cast<double>(idx.front()), stride / 2, 1.0);
  EXPECT_NEAR(static_cast<double>(size - 1 - idx.back()), stride / 2, 1.0);
  // Identity when n >= size.
  const auto all = uniform_indices(10, 10);
  for (std::size_t k = 0; k < 10; ++k) EXPECT_EQ(all[k], k);
}

TEST(Downsample, FarthestPointExactCountDistinctDeterministic) {
  const PointCloud c = random_cloud(3000, 7, false);
  for (std::size_t n : {0u, 1u, 2u, 100u, 2999u, 3000u, 5000u}) {
    const auto idx = farthest_point_indices(c.points, n, 5);
    ASSERT_EQ(idx.size(), std::min<std::size_t>(n, 3000));
    if (!idx.empty()) {
      EXPECT_EQ(idx.front(), 5u);
    }
    EXPECT_EQ(std::set<std::size_t>(idx.begin(), idx.end()).size(), idx.size());
    EXPECT_EQ(idx, farthest_point_indices(c.points, n, 5));
  }
  EXPECT_THROW((void)farthest_point_indices(c.points, 10, 3000), std::out_of_range);
}

TEST(Downsample, FarthestPointIsSpatiallySpread) {
  // The farthest point sampling covering radius is within a factor 2 of optimal; compare with
  // the uniform-index subset of the same size: FPS must cover at least as well.
  const PointCloud c = random_cloud(4000, 11, false);
  auto covering = [&](const std::vector<std::size_t>& idx) {
    double worst = 0.0;
    for (const auto& p : c.points) {
      double best = 1e300;
      for (const std::size_t i : idx) best = std::min(best, (p - c.points[i]).squaredNorm());
      worst = std::max(worst, best);
    }
    return std::sqrt(worst);
  };
  const double fps = covering(farthest_point_indices(c.points, 200, 0));
  const double uni = covering(uniform_indices(c.size(), 200));
  EXPECT_LT(fps, uni);
  // The second pick is the point farthest from the first.
  const auto idx = farthest_point_indices(c.points, 2, 0);
  double far = 0.0;
  for (const auto& p : c.points) far = std::max(far, (p - c.points[0]).norm());
  EXPECT_DOUBLE_EQ((c.points[idx[1]] - c.points[0]).norm(), far);
}

TEST(Downsample, DuplicatesStillGiveExactCount) {
  PointCloud c;
  for (int i = 0; i < 50; ++i) c.points.emplace_back(0, 0, 0);
  for (int i = 0; i < 50; ++i) c.points.emplace_back(1, 0, 0);
  const auto idx = farthest_point_indices(c.points, 80, 0);
  ASSERT_EQ(idx.size(), 80u);
  EXPECT_EQ(idx[1], 50u);
  EXPECT_EQ(std::set<std::size_t>(idx.begin(), idx.end()).size(), 80u);
}

TEST(Downsample, CloudsKeepNormalsAndStamp) {
  const PointCloud c = random_cloud(10000, 3, true);
  for (const PointCloud& d : {downsample_uniform(c, 1234), downsample_farthest(c, 1234)}) {
    ASSERT_EQ(d.size(), 1234u);
    ASSERT_TRUE(d.has_normals());
    EXPECT_EQ(d.stamp, c.stamp);
  }
  const PointCloud u = downsample_uniform(c, 1234);
  const auto idx = uniform_indices(c.size(), 1234);
  for (std::size_t k = 0; k < idx.size(); ++k) {
    EXPECT_EQ(u.points[k], c.points[idx[k]]);
    EXPECT_EQ(u.normals[k], c.normals[idx[k]]);
  }
  EXPECT_EQ(downsample_uniform(c, 20000).size(), 10000u);
  const PointCloud no_normals = random_cloud(100, 4, false);
  EXPECT_FALSE(downsample_uniform(no_normals, 10).has_normals());
  EXPECT_THROW((void)select(c, {0, 10000}), std::out_of_range);
}

// The farthest-point step has a portable and an AVX2 path (core/simd.hpp): both select exactly
// the same points, in the same order, with duplicates, ties and sizes that are not multiples of 4.
TEST(Downsample, FarthestPointIsTheSameOnBothKernelPaths) {
  if (simd::cpu_best() != simd::Isa::Avx2) GTEST_SKIP() << "this CPU has only the portable path";
  const simd::Isa saved = simd::active();
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int> grid(0, 20);  // coarse grid: many equal distances (ties)
  for (std::size_t size : {1u, 3u, 4u, 5u, 257u, 2003u}) {
    std::vector<Vec3> pts;
    for (std::size_t i = 0; i < size; ++i) pts.emplace_back(0.01 * grid(rng), 0.01 * grid(rng), 0.01 * grid(rng));
    if (size > 4) pts[size - 1] = pts[1];  // an exact duplicate
    for (std::size_t n : {std::size_t{1}, size / 3 + 1, size}) {
      ASSERT_TRUE(simd::set_active(simd::Isa::Portable));
      const auto a = farthest_point_indices(pts, n, size / 2);
      ASSERT_TRUE(simd::set_active(simd::Isa::Avx2));
      const auto b = farthest_point_indices(pts, n, size / 2);
      EXPECT_EQ(a, b) << "size " << size << " n " << n;
      EXPECT_EQ(a.size(), std::min(n, size));
    }
  }
  simd::set_active(saved);
}

}  // namespace
}  // namespace frdac
