// D9 (docs/proximity.md, "Tests"): segment-triangle kernel, analytic cases and a dense-sampling
// cross-check; the float prefilter is conservative.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "frdac/proximity/segment_triangle.hpp"

using frdac::Vec3;
using namespace frdac::proximity;

namespace {
const Vec3 A(0, 0, 0), B(1, 0, 0), C(0, 1, 0);

// The float prefilter of segment p0-p1 (rounded to float) against the block, and the exact
// distance from the same float segment to each lane's triangle.
struct LaneDistances {
  double f[8], exact[8];
  bool nan[8];
};
LaneDistances float8_and_exact(const Vec3& p0, const Vec3& p1, const TriBlock8& blk) {
  const float f0[3] = {float(p0[0]), float(p0[1]), float(p0[2])}, f1[3] = {float(p1[0]), float(p1[1]), float(p1[2])};
  alignas(32) float out[8];
  segment_triangle_sq_float8(f0, f1, blk, out);
  LaneDistances r{};
  const Vec3 q0(f0[0], f0[1], f0[2]), q1(f1[0], f1[1], f1[2]);
  for (int l = 0; l < 8; ++l) {
    const Vec3 a(blk.v[0][l], blk.v[1][l], blk.v[2][l]), b(blk.v[3][l], blk.v[4][l], blk.v[5][l]),
        c(blk.v[6][l], blk.v[7][l], blk.v[8][l]);
    r.exact[l] = std::sqrt(segment_triangle_sq(q0, q1, a, b, c));
    r.nan[l] = std::isnan(out[l]);
    r.f[l] = std::sqrt(static_cast<double>(out[l]));
  }
  return r;
}

void expect_consistent(const SegTriResult& r, const Vec3& p0, const Vec3& p1, const Vec3& a, const Vec3& b,
                       const Vec3& c) {
  EXPECT_GE(r.s, 0.0);
  EXPECT_LE(r.s, 1.0);
  EXPECT_NEAR((r.on_segment - (p0 + r.s * (p1 - p0))).norm(), 0.0, 1e-12);
  EXPECT_GE(r.barycentric.minCoeff(), -1e-12);
  EXPECT_NEAR(r.barycentric.sum(), 1.0, 1e-12);
  const Vec3 q = r.barycentric[0] * a + r.barycentric[1] * b + r.barycentric[2] * c;
  EXPECT_NEAR((q - r.on_triangle).norm(), 0.0, 1e-12);
  EXPECT_NEAR((r.on_segment - r.on_triangle).squaredNorm(), r.sq_distance, 1e-14);
}
}  // namespace

TEST(SegTri, Crossing) {
  const Vec3 p0(0.2, 0.2, -1), p1(0.2, 0.2, 1);
  const auto r = segment_triangle_exact(p0, p1, A, B, C);
  EXPECT_EQ(r.sq_distance, 0.0);
  EXPECT_NEAR((r.on_triangle - Vec3(0.2, 0.2, 0)).norm(), 0, 1e-15);
  expect_consistent(r, p0, p1, A, B, C);
}

TEST(SegTri, ParallelAboveFace) {
  const Vec3 p0(0.1, 0.1, 0.5), p1(0.3, 0.2, 0.5);
  const auto r = segment_triangle_exact(p0, p1, A, B, C);
  EXPECT_NEAR(r.sq_distance, 0.25, 1e-15);
  expect_consistent(r, p0, p1, A, B, C);
}

TEST(SegTri, EndpointOverInterior) {
  const Vec3 p0(0.25, 0.25, 0.3), p1(0.25, 0.25, 2);
  const auto r = segment_triangle_exact(p0, p1, A, B, C);
  EXPECT_NEAR(r.sq_distance, 0.09, 1e-15);
  EXPECT_EQ(r.s, 0.0);
  expect_consistent(r, p0, p1, A, B, C);
}

TEST(SegTri, NearestToEdgeSkewAndVertex) {
  // skew to edge AB: segment along y at x = 0.5, z = 1, below y < 0
  const Vec3 p0(0.5, -1, 1), p1(0.5, -0.5, 1);
  auto r = segment_triangle_exact(p0, p1, A, B, C);
  EXPECT_NEAR(r.sq_distance, 0.25 + 1.0, 1e-14);
  expect_consistent(r, p0, p1, A, B, C);
  // skew crossing above edge AB
  const Vec3 q0(0.5, -1, 1), q1(0.5, 1, -1);  // passes y=0 at z=0 -> touches edge? x = 0.5, y=0, z=0 -> on AB
  r = segment_triangle_exact(q0, q1, A, B, C);
  EXPECT_NEAR(r.sq_distance, 0.0, 1e-15);
  // nearest to a vertex
  const Vec3 v0(-1, -1, 0.5), v1(-2, -1, 0.5);
  r = segment_triangle_exact(v0, v1, A, B, C);
  EXPECT_NEAR(r.sq_distance, 1 + 1 + 0.25, 1e-14);
  EXPECT_NEAR((r.on_triangle - A).norm(), 0, 1e-15);
}

TEST(SegTri, DegenerateTriangleAndPointSegment) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(2, 0, 0);  // collinear
  const Vec3 p0(0.5, 1, 0), p1(0.5, 2, 0);
  auto r = segment_triangle_exact(p0, p1, a, b, c);
  EXPECT_NEAR(r.sq_distance, 1.0, 1e-15);
  expect_consistent(r, p0, p1, a, b, c);
  r = segment_triangle_exact(p0, p1, a, a, a);  // all vertices equal
  EXPECT_NEAR(r.sq_distance, 0.25 + 1.0, 1e-15);
  const Vec3 pt(0.2, 0.3, 0.7);
  r = segment_triangle_exact(pt, pt, A, B, C);  // zero-length segment
  EXPECT_NEAR(r.sq_distance, 0.49, 1e-15);
  EXPECT_TRUE(std::isfinite(r.on_segment.norm()));
}

TEST(SegTri, RandomAgainstDenseSampling) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1), w(0, 1);
  for (int it = 0; it < 400; ++it) {
    const Vec3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    const Vec3 p0(u(rng), u(rng), u(rng)), p1(u(rng), u(rng), u(rng));
    const auto r = segment_triangle_exact(p0, p1, a, b, c);
    expect_consistent(r, p0, p1, a, b, c);
    // the exact result is a lower bound of every sampled pair, and close to the sampled minimum
    double best = 1e300;
    const int N = 40;
    for (int i = 0; i <= N; ++i) {
      const Vec3 p = p0 + (double(i) / N) * (p1 - p0);
      for (int j = 0; j <= N; ++j)
        for (int k = 0; j + k <= N; ++k) {
          const Vec3 q = a + (double(j) / N) * (b - a) + (double(k) / N) * (c - a);
          best = std::min(best, (p - q).norm());
        }
    }
    const double d = std::sqrt(r.sq_distance);
    EXPECT_LE(d, best + 1e-12);
    EXPECT_GE(d, best - 0.12);  // sampling resolution (coarse but independent)
  }
}

TEST(SegTri, Float8PrefilterTracksExact) {
  std::mt19937_64 rng(9);
  int loose = 0, tight_total = 0;
  std::uniform_real_distribution<double> u(-1, 1);
  for (int it = 0; it < 2000; ++it) {
    TriBlock8 blk;
    Vec3 tri[8][3];
    for (int l = 0; l < 8; ++l)
      for (int k = 0; k < 3; ++k) {
        tri[l][k] = Vec3(u(rng), u(rng), u(rng)) * 0.01;
        if (it % 5 == 0 && k == 2) tri[l][k] = tri[l][1];  // degenerate lanes
        for (int d = 0; d < 3; ++d) blk.v[3 * k + d][l] = static_cast<float>(tri[l][k][d]);
      }
    Vec3 p0 = Vec3(u(rng), u(rng), u(rng)) * 0.03, p1 = p0 + Vec3(u(rng), u(rng), u(rng)) * 0.03;
    if (it % 3 == 1) {  // nearly parallel to an edge of lane 0, slightly skewed (the ill-conditioned case)
      const Vec3 a = tri[0][0], b = tri[0][1];
      const Vec3 d = (b - a).normalized();
      const Vec3 off = 1e-4 * Vec3(u(rng), u(rng), u(rng)) + 1e-3 * u(rng) * d.unitOrthogonal();
      p0 = a - 0.5 * (b - a) + off;
      p1 = b + 0.7 * (b - a) + off + 1e-3 * std::abs(u(rng)) * (b - a).norm() * Vec3(u(rng), u(rng), u(rng));
    }
    const LaneDistances ld = float8_and_exact(p0, p1, blk);
    for (int l = 0; l < 8; ++l) {
      const double d = ld.exact[l], df = ld.f[l];
      const Vec3 a(blk.v[0][l], blk.v[1][l], blk.v[2][l]), b(blk.v[3][l], blk.v[4][l], blk.v[5][l]),
          c(blk.v[6][l], blk.v[7][l], blk.v[8][l]);
      // conservative: never above the exact distance by more than the query's margin, and tight
      // (within the margin) unless the lane is a near-parallel case that returns a lower bound
      EXPECT_LE(df, d + 1e-5 * 0.07 + 1e-9) << "lane " << l << " it " << it;
      EXPECT_GE(df, 0.0);
      if (it % 3 != 1) {
        const double emax = std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()});
        ++tight_total;
        if (df < d - 0.5 * emax - 1e-6) ++loose;  // ill-conditioned slivers: allowed, but rare
      }
    }
  }
  EXPECT_LE(loose, tight_total / 200) << loose << " loose lanes of " << tight_total;
}

// The float prefilter on the inputs where only the segment-edge terms remain: a zero-length
// segment, point triangles (A = B = C) and exactly collinear triangles, next to ordinary lanes.
// Conservative (never above the exact distance beyond the query's margin) and, away from
// near-parallel edges, tight.
TEST(SegTri, Float8PrefilterDegenerateInputs) {
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-1, 1);
  int checked = 0;
  for (int it = 0; it < 500; ++it) {
    TriBlock8 blk;
    Vec3 tri[8][3];
    for (int l = 0; l < 8; ++l) {
      const Vec3 a = Vec3(u(rng), u(rng), u(rng)) * 0.01;
      const Vec3 d = Vec3(std::round(4 * u(rng)), std::round(4 * u(rng)), std::round(4 * u(rng))) * 0.0025;
      switch (l % 4) {
        case 0: tri[l][0] = tri[l][1] = tri[l][2] = a; break;              // a point
        case 1: tri[l][0] = a; tri[l][1] = a + d; tri[l][2] = a + 2.0 * d; break;  // collinear (exact in float: d is a multiple of 1/400)
        case 2: tri[l][0] = a; tri[l][1] = a; tri[l][2] = a + d; break;    // two equal vertices
        default:
          for (int k = 0; k < 3; ++k) tri[l][k] = Vec3(u(rng), u(rng), u(rng)) * 0.01;
      }
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) blk.v[3 * k + c][l] = static_cast<float>(tri[l][k][c]);
    }
    const Vec3 p0 = Vec3(u(rng), u(rng), u(rng)) * 0.03;
    const Vec3 p1 = it % 2 == 0 ? p0 : Vec3(p0 + Vec3(u(rng), u(rng), u(rng)) * 0.03);  // zero length every other time
    const LaneDistances ld = float8_and_exact(p0, p1, blk);
    for (int l = 0; l < 8; ++l) {
      ASSERT_FALSE(ld.nan[l]) << "lane " << l << " it " << it;
      const double d = ld.exact[l], df = ld.f[l];
      ASSERT_LE(df, d + 1e-5 * 0.07 + 1e-9) << "lane " << l << " it " << it;
      if (it % 2 == 0 && (l % 4 == 0 || l % 4 == 3)) {  // a point against a point or a proper triangle
        EXPECT_NEAR(df, d, 1e-6) << "a point has no near-parallel edge: lane " << l << " it " << it;
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 4000);
}

// A segment nearly parallel to an edge whose closest point to the triangle is on that edge: the
// float kernel's near-parallel fallback must stay a lower bound (it once used the midpoint mirrored
// through the edge's start, and answered 1.51 mm for 1.27 mm here; found by the kernel-path test).
TEST(SegTri, Float8NearParallelFallbackIsALowerBound) {
  const Vec3 a(0.00221704761, -0.000511940743, 0.00110696314), b(-6.77090065e-05, 0.00105621608, -0.00227031577),
      c(-0.0021493386, -0.000544275332, 0.00116335251);
  const float p0[3] = {-0.00718700932f, -0.00234661647f, 0.00048919901f};
  const float p1[3] = {0.000879714964f, -0.00170447049f, 0.000667179818f};
  TriBlock8 blk;
  for (int l = 0; l < 8; ++l)
    for (int d = 0; d < 3; ++d) {
      blk.v[d][l] = static_cast<float>(a[d]);
      blk.v[3 + d][l] = static_cast<float>(b[d]);
      blk.v[6 + d][l] = static_cast<float>(c[d]);
    }
  float out[8];
  segment_triangle_sq_float8(p0, p1, blk, out);
  const Vec3 q0(p0[0], p0[1], p0[2]), q1(p1[0], p1[1], p1[2]);
  const Vec3 af(blk.v[0][0], blk.v[1][0], blk.v[2][0]), bf(blk.v[3][0], blk.v[4][0], blk.v[5][0]),
      cf(blk.v[6][0], blk.v[7][0], blk.v[8][0]);
  const double exact = std::sqrt(segment_triangle_sq(q0, q1, af, bf, cf));
  EXPECT_NEAR(exact, 0.0012679, 1e-6);
  for (int l = 0; l < 8; ++l) EXPECT_LE(std::sqrt(double(out[l])), exact + 1e-5 * 0.07 + 1e-9) << "lane " << l;
}

