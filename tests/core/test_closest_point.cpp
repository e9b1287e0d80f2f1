// Closest-point primitives against independent references on >= 1e5 random cases.
//
// The references below are written independently of closest_point.cpp:
//  - point-triangle: projection onto the plane with barycentrics from the 2x2 Gram system (Cramer),
//    accepted when inside, otherwise the minimum over the three edges (point-segment);
//  - segment-segment and segment-triangle: the squared distance from p(s) = p0 + s (p1 - p0) to a
//    convex set is convex in s, so dense sampling of s followed by golden-section refinement finds
//    the minimum value (an upper bound on the true minimum, tight to ~1e-8 in distance).
// Each case also checks the contract: finite, >= 0, |witness_a - witness_b|^2 == sq_distance, the
// witnesses on their primitives (parameters in [0,1], barycentrics >= 0 summing to 1).

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

#include "frdac/core/closest_point.hpp"
#include "frdac/core/rng.hpp"

namespace frdac {
namespace {

// ---------------------------------------------------------------- independent references
double ref_sq_point_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double L = d.squaredNorm();
  double t = L > 0.0 ? (p - a).dot(d) / L : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (p - (a + t * d)).squaredNorm();
}

double ref_sq_point_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 e0 = b - a, e1 = c - a, r = p - a;
  const double g00 = e0.dot(e0), g01 = e0.dot(e1), g11 = e1.dot(e1);
  const double det = g00 * g11 - g01 * g01;
  double best = std::min({ref_sq_point_segment(p, a, b), ref_sq_point_segment(p, b, c), ref_sq_point_segment(p, c, a)});
  if (det > 1e-20 * std::max(g00, g11) * std::max(g00, g11)) {
    const double r0 = e0.dot(r), r1 = e1.dot(r);
    const double v = (g11 * r0 - g01 * r1) / det, w = (g00 * r1 - g01 * r0) / det;
    if (v >= 0.0 && w >= 0.0 && v + w <= 1.0) best = std::min(best, (p - (a + v * e0 + w * e1)).squaredNorm());
  }
  return best;
}

/// Minimum over s in [0,1] of a convex function f: dense sampling, then golden-section refinement.
template <typename F>
double minimise_convex(F f, int samples = 48) {
  int ib = 0;
  double fb = f(0.0);
  for (int i = 1; i <= samples; ++i) {
    const double v = f(static_cast<double>(i) / samples);
    if (v < fb) fb = v, ib = i;
  }
  double lo = std::max(0, ib - 1) / static_cast<double>(samples);
  double hi = std::min(samples, ib + 1) / static_cast<double>(samples);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  for (int it = 0; it < 90 && hi - lo > 1e-15; ++it) {
    if (f1 <= f2) {
      hi = x2, x2 = x1, f2 = f1, x1 = hi - g * (hi - lo), f1 = f(x1);
    } else {
      lo = x1, x1 = x2, f1 = f2, x2 = lo + g * (hi - lo), f2 = f(x2);
    }
  }
  return std::min({fb, f1, f2, f(lo), f(hi)});
}

double ref_sq_segment_segment(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  return minimise_convex([&](double s) { return ref_sq_point_segment(p0 + s * (p1 - p0), q0, q1); });
}
double ref_sq_segment_triangle(const Vec3& p0, const Vec3& p1, const Vec3& a, const Vec3& b, const Vec3& c) {
  return minimise_convex([&](double s) { return ref_sq_point_triangle(p0 + s * (p1 - p0), a, b, c); });
}

// ---------------------------------------------------------------- random configurations
struct Gen {
  Rng rng;
  explicit Gen(std::uint64_t seed) : rng(seed) {}
  double uni(double lo = -1.0, double hi = 1.0) { return std::uniform_real_distribution<double>(lo, hi)(rng); }
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng); }
  Vec3 vec() { return {uni(), uni(), uni()}; }
  Vec3 unit() {
    Vec3 v;
    do v = vec();
    while (v.squaredNorm() < 1e-3 || v.squaredNorm() > 1.0);
    return v.normalized();
  }
  double scale() {  // exercise several magnitudes
    static constexpr double kScales[] = {1.0, 1.0, 1e-3, 0.05, 10.0, 1e3};
    return kScales[pick(6)];
  }
};

/// Returns a triangle, possibly degenerate; `kind` names the configuration for failure messages.
void random_triangle(Gen& g, double sc, Vec3& a, Vec3& b, Vec3& c, int& kind) {
  kind = g.pick(8);
  a = sc * g.vec(), b = sc * g.vec(), c = sc * g.vec();
  switch (kind) {
    case 0: case 1: case 2: case 3: break;                  // generic
    case 4: c = a + g.uni(-2.0, 2.0) * (b - a); break;      // collinear (zero area)
    case 5: c = b; break;                                   // two coincident vertices
    case 6: b = a, c = a; break;                            // all three coincident
    case 7: c = a + g.uni(0.0, 1.0) * (b - a) + 1e-9 * sc * g.unit(); break;  // sliver
  }
}

void expect_on_triangle(const Vec3& x, const Vec3& bary, const Vec3& a, const Vec3& b, const Vec3& c, double sc,
                        const char* what) {
  EXPECT_TRUE(bary.allFinite()) << what;
  EXPECT_GE(bary.minCoeff(), 0.0) << what;
  EXPECT_NEAR(bary.sum(), 1.0, 1e-12) << what;
  EXPECT_LE((x - (bary[0] * a + bary[1] * b + bary[2] * c)).norm(), 1e-12 * sc) << what;
}

// ---------------------------------------------------------------- point-triangle
TEST(ClosestPoint, PointTriangleMatchesReference) {
  Gen g(derive_seed(42, 1));
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double sc = g.scale();
    Vec3 a, b, c;
    int kind;
    random_triangle(g, sc, a, b, c, kind);
    Vec3 p;
    switch (g.pick(6)) {
      case 0: { const Vec3 w = Vec3(g.uni(0, 1), g.uni(0, 1), g.uni(0, 1)); p = (w[0] * a + w[1] * b + w[2] * c) / w.sum(); break; }  // on
      case 1: p = a + g.uni(0, 1) * (b - a); break;                              // on an edge
      case 2: p = c; break;                                                      // at a vertex
      case 3: p = a + g.uni(-2, 2) * (b - a) + g.uni(-2, 2) * (c - a); break;    // in the plane
      default: p = 2.0 * sc * g.vec(); break;                                    // generic
    }
    const PointTriangleResult r = closest_point_triangle(p, a, b, c);
    SCOPED_TRACE(testing::Message() << "case " << i << " kind " << kind);
    ASSERT_TRUE(std::isfinite(r.sq_distance));
    ASSERT_GE(r.sq_distance, 0.0);
    expect_on_triangle(r.point, r.barycentric, a, b, c, sc, "point-triangle witness");
    EXPECT_NEAR((p - r.point).squaredNorm(), r.sq_distance, 1e-12 * sc * sc);
    const double ref = ref_sq_point_triangle(p, a, b, c);
    // Exact: never worse than the reference, and not better than the true minimum (reference is
    // exact up to rounding for non-degenerate triangles; slivers tolerate their own height).
    ASSERT_NEAR(std::sqrt(r.sq_distance), std::sqrt(ref), (kind == 7 ? 2e-9 : 1e-10) * sc) << p.transpose();
  }
}

TEST(ClosestPoint, PointTriangleNotBeatenBySamples) {
  Gen g(derive_seed(42, 2));
  for (int i = 0; i < 2000; ++i) {
    const Vec3 a = g.vec(), b = g.vec(), c = g.vec(), p = 2.0 * g.vec();
    const PointTriangleResult r = closest_point_triangle(p, a, b, c);
    for (int k = 0; k < 200; ++k) {
      double u = g.uni(0, 1), v = g.uni(0, 1);
      if (u + v > 1.0) u = 1.0 - u, v = 1.0 - v;
      const Vec3 x = a + u * (b - a) + v * (c - a);
      ASSERT_LE(r.sq_distance, (p - x).squaredNorm() + 1e-14);
    }
  }
}

TEST(ClosestPoint, PointTriangleKnownCases) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  auto r = closest_point_triangle(Vec3(0.25, 0.25, 2.0), a, b, c);
  EXPECT_NEAR(r.sq_distance, 4.0, 1e-15);
  EXPECT_NEAR((r.barycentric - Vec3(0.5, 0.25, 0.25)).norm(), 0.0, 1e-15);
  r = closest_point_triangle(Vec3(-1, -1, 0), a, b, c);  // vertex region a
  EXPECT_EQ(r.barycentric, Vec3(1, 0, 0));
  EXPECT_DOUBLE_EQ(r.sq_distance, 2.0);
  r = closest_point_triangle(Vec3(1, 1, 0), a, b, c);    // edge bc
  EXPECT_NEAR(r.sq_distance, 0.5, 1e-15);
  EXPECT_NEAR(r.barycentric[1], 0.5, 1e-15);
  r = closest_point_triangle(Vec3(2, 0, 0), a, a, a);    // point triangle
  EXPECT_DOUBLE_EQ(r.sq_distance, 4.0);
  EXPECT_NEAR(r.barycentric.sum(), 1.0, 0.0);
}

// ---------------------------------------------------------------- segment-segment
TEST(ClosestPoint, SegmentSegmentMatchesReference) {
  Gen g(derive_seed(42, 3));
  const int n = 50000;
  for (int i = 0; i < n; ++i) {
    const double sc = g.scale();
    Vec3 p0 = sc * g.vec(), p1 = sc * g.vec(), q0 = sc * g.vec(), q1 = sc * g.vec();
    const int kind = g.pick(12);
    switch (kind) {
      case 0: case 1: case 2: break;                                                        // generic
      case 3: { const Vec3 off = sc * g.vec(); const double k = g.uni(-2, 2); q0 = p0 + off; q1 = q0 + k * (p1 - p0); break; }  // parallel
      case 4: { const double u = g.uni(-1.5, 1.5), w = g.uni(-1.5, 1.5); q0 = p0 + u * (p1 - p0); q1 = p0 + w * (p1 - p0); break; }  // collinear
      case 5: q0 = p0 + g.uni(0, 1) * (p1 - p0); break;                                     // touching
      case 6: { const Vec3 x = p0 + g.uni(0, 1) * (p1 - p0); q1 = x + g.uni(0.1, 1) * (x - q0); break; }  // crossing
      case 7: q0 = p0, q1 = p1; break;                                                      // coincident
      case 8: p1 = p0; break;                                                               // zero-length first
      case 9: p1 = p0, q1 = q0; break;                                                      // both points
      case 10: case 11: {                                                                   // nearly parallel
        const double ang = std::pow(10.0, g.uni(-12.0, -3.0));
        q0 = p0 + 0.3 * sc * g.vec();
        q1 = q0 + g.uni(-2, 2) * (p1 - p0) + ang * (p1 - p0).norm() * g.unit();
        break;
      }
    }
    const SegmentSegmentResult r = closest_segment_segment(p0, p1, q0, q1);
    SCOPED_TRACE(testing::Message() << "case " << i << " kind " << kind);
    ASSERT_TRUE(std::isfinite(r.sq_distance) && std::isfinite(r.s) && std::isfinite(r.t));
    ASSERT_GE(r.sq_distance, 0.0);
    EXPECT_GE(r.s, 0.0); EXPECT_LE(r.s, 1.0); EXPECT_GE(r.t, 0.0); EXPECT_LE(r.t, 1.0);
    EXPECT_LE((r.on_first - (p0 + r.s * (p1 - p0))).norm(), 1e-12 * sc);
    EXPECT_LE((r.on_second - (q0 + r.t * (q1 - q0))).norm(), 1e-12 * sc);
    EXPECT_NEAR((r.on_first - r.on_second).squaredNorm(), r.sq_distance, 1e-12 * sc * sc);
    const double ref = ref_sq_segment_segment(p0, p1, q0, q1);
    EXPECT_LE(r.sq_distance, ref + 1e-13 * sc * sc);                     // never worse than the reference
    EXPECT_NEAR(std::sqrt(r.sq_distance), std::sqrt(ref), 1e-9 * sc);   // and agrees with it
    if (kind >= 5 && kind <= 7) {
      EXPECT_NEAR(std::sqrt(r.sq_distance), 0.0, 1e-7 * sc);
    }
  }
}

TEST(ClosestPoint, SegmentSegmentKnownCases) {
  // Skew perpendicular segments.
  auto r = closest_segment_segment(Vec3(-1, 0, 0), Vec3(1, 0, 0), Vec3(0, -1, 1), Vec3(0, 1, 1));
  EXPECT_NEAR(r.sq_distance, 1.0, 1e-15);
  EXPECT_NEAR(r.s, 0.5, 1e-15);
  EXPECT_NEAR(r.t, 0.5, 1e-15);
  // Parallel, overlapping: distance is the offset, witnesses any valid pair.
  r = closest_segment_segment(Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(1, 0.5, 0), Vec3(3, 0.5, 0));
  EXPECT_NEAR(r.sq_distance, 0.25, 1e-15);
  // Parallel, disjoint along the axis: endpoint to endpoint.
  r = closest_segment_segment(Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(3, 1, 0), Vec3(2, 1, 0));
  EXPECT_NEAR(r.sq_distance, 2.0, 1e-15);
  EXPECT_DOUBLE_EQ(r.s, 1.0);
  EXPECT_DOUBLE_EQ(r.t, 1.0);
}

// ---------------------------------------------------------------- segment-triangle
TEST(ClosestPoint, SegmentTriangleMatchesReference) {
  Gen g(derive_seed(42, 4));
  const int n = 50000;
  for (int i = 0; i < n; ++i) {
    const double sc = g.scale();
    Vec3 a, b, c;
    int tkind;
    random_triangle(g, sc, a, b, c, tkind);
    Vec3 p0 = 1.5 * sc * g.vec(), p1 = 1.5 * sc * g.vec();
    const Vec3 nrm = (b - a).cross(c - a);
    const Vec3 nhat = nrm.norm() > 0 ? Vec3(nrm.normalized()) : g.unit();
    const Vec3 inside = (a + b + c) / 3.0 + 0.3 * ((a - (a + b + c) / 3.0) * g.uni(0, 1));
    const int kind = g.pick(12);
    switch (kind) {
      case 0: case 1: case 2: break;                                                  // generic
      case 3: p0 = inside + g.uni(0.01, 1) * sc * nhat; p1 = inside - g.uni(0.01, 1) * sc * nhat; break;  // crossing
      case 4: p0 = inside; break;                                                      // touching by an endpoint
      case 5: { const Vec3 h = g.uni(-0.5, 0.5) * sc * nhat; p0 = a + h + 0.5 * sc * g.vec().cross(nhat); p1 = b + h; break; }  // parallel to the face
      case 6: p0 = a + g.uni(-1, 1) * (b - a) + g.uni(-1, 1) * (c - a); p1 = a + g.uni(-1, 2) * (b - a) + g.uni(-1, 2) * (c - a); break;  // in the plane
      case 7: p0 = a + g.uni(-0.5, 0.5) * (b - a); p1 = a + g.uni(0.5, 1.5) * (b - a); break;  // collinear with an edge
      case 8: p1 = p0; break;                                                          // zero-length segment
      case 9: p0 = a + 0.5 * (b - a) + g.uni(0, 0.2) * sc * nhat; p1 = p0 + sc * g.unit(); break;  // near an edge
      case 10: case 11: {  // both endpoints over the face, same side (endpoint fast path)
        auto interior = [&] {
          double u = g.uni(0, 1), v = g.uni(0, 1);
          if (u + v > 1.0) u = 1.0 - u, v = 1.0 - v;
          return Vec3(a + u * (b - a) + v * (c - a));
        };
        const double side = g.pick(2) ? 1.0 : -1.0;
        p0 = interior() + side * g.uni(0.0, 0.5) * sc * nhat;
        p1 = interior() + side * g.uni(0.0, 0.5) * sc * nhat;
        break;
      }
    }
    const SegmentTriangleResult r = closest_segment_triangle(p0, p1, a, b, c);
    SCOPED_TRACE(testing::Message() << "case " << i << " kind " << kind << " tkind " << tkind);
    ASSERT_TRUE(std::isfinite(r.sq_distance) && std::isfinite(r.s));
    ASSERT_GE(r.sq_distance, 0.0);
    EXPECT_GE(r.s, 0.0); EXPECT_LE(r.s, 1.0);
    EXPECT_LE((r.on_segment - (p0 + r.s * (p1 - p0))).norm(), 1e-12 * sc);
    expect_on_triangle(r.on_triangle, r.barycentric, a, b, c, sc, "segment-triangle witness");
    EXPECT_NEAR((r.on_segment - r.on_triangle).squaredNorm(), r.sq_distance, 1e-12 * sc * sc);
    const double ref = ref_sq_segment_triangle(p0, p1, a, b, c);
    EXPECT_LE(r.sq_distance, ref + 1e-13 * sc * sc);
    ASSERT_NEAR(std::sqrt(r.sq_distance), std::sqrt(ref), (tkind == 7 ? 2e-9 * sc : 0.0) + 1e-9 * sc);
    if ((kind == 3 || kind == 4) && tkind < 4) {
      EXPECT_NEAR(std::sqrt(r.sq_distance), 0.0, 1e-7 * sc);
    }
  }
}

TEST(ClosestPoint, SegmentTriangleKnownCases) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  // Crossing: both witnesses are the crossing point.
  auto r = closest_segment_triangle(Vec3(0.2, 0.2, 1), Vec3(0.2, 0.2, -3), a, b, c);
  EXPECT_EQ(r.sq_distance, 0.0);
  EXPECT_NEAR(r.s, 0.25, 1e-15);
  EXPECT_NEAR((r.on_segment - Vec3(0.2, 0.2, 0)).norm(), 0.0, 1e-15);
  EXPECT_NEAR((r.on_triangle - Vec3(0.2, 0.2, 0)).norm(), 0.0, 1e-15);
  // Segment above the face, parallel to it.
  r = closest_segment_triangle(Vec3(0.1, 0.1, 0.5), Vec3(0.3, 0.1, 0.5), a, b, c);
  EXPECT_NEAR(r.sq_distance, 0.25, 1e-15);
  // Passing beside the triangle: closest to edge bc.
  r = closest_segment_triangle(Vec3(1, 1, -1), Vec3(1, 1, 1), a, b, c);
  EXPECT_NEAR(r.sq_distance, 0.5, 1e-15);
  EXPECT_NEAR(r.s, 0.5, 1e-12);
  // Degenerate triangle (all on the x axis) and a segment crossing that line.
  r = closest_segment_triangle(Vec3(0.5, -1, 0), Vec3(0.5, 1, 0), a, b, Vec3(2, 0, 0));
  EXPECT_NEAR(r.sq_distance, 0.0, 1e-30);
  EXPECT_NEAR(r.barycentric.sum(), 1.0, 1e-15);
}

TEST(ClosestPoint, SegmentParam) {
  EXPECT_DOUBLE_EQ(closest_point_segment_param(Vec3(0.3, 5, 0), Vec3(0, 0, 0), Vec3(1, 0, 0)), 0.3);
  EXPECT_DOUBLE_EQ(closest_point_segment_param(Vec3(-2, 5, 0), Vec3(0, 0, 0), Vec3(1, 0, 0)), 0.0);
  EXPECT_DOUBLE_EQ(closest_point_segment_param(Vec3(7, 5, 0), Vec3(0, 0, 0), Vec3(1, 0, 0)), 1.0);
  EXPECT_DOUBLE_EQ(closest_point_segment_param(Vec3(7, 5, 0), Vec3(1, 1, 1), Vec3(1, 1, 1)), 0.0);
}

}  // namespace
}  // namespace frdac
