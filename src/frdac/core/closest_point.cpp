#include "frdac/core/closest_point.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

// Design notes
//  - point-triangle: Voronoi-region classification (vertex, edge, face regions) in the style of
//    Ericson, "Real-Time Collision Detection" (2005), section 5.1.5, written from the description.
//    Every division is guarded, the face region recomputes the barycentrics from cross products
//    (more accurate than the Lagrange-identity denominators for slivers) and falls back to the
//    three edges when rounding puts the projection outside. Zero-area triangles use the edges only.
//  - segment-segment: the squared distance is a convex quadratic on [0,1]^2; its minimum is either
//    the interior stationary point or on one of the four sides (each side is a point-segment
//    problem, solved exactly). We evaluate the interior candidate (when the segments are not
//    parallel) and the four sides and keep the best actual witness pair, so near-parallel rounding
//    can never produce a pair worse than an exact boundary solution.
//  - segment-triangle: the distance over (segment parameter, triangle point) is convex; the minimum
//    is a crossing (distance 0), or lies on the boundary of the product domain: an endpoint against
//    the triangle or the segment against one of the three edges.

namespace frdac {
namespace {

inline double clamp01(double x) { return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x); }

/// Parameter of the point of [p0, p0 + d] closest to p, with dd = d.d precomputed.
inline double segment_param(const Vec3& p, const Vec3& p0, const Vec3& d, double dd) {
  if (!(dd > 0.0)) return 0.0;
  return clamp01((p - p0).dot(d) / dd);
}

/// Normal n = ab x ac, |n|^2 and the squared longest edge of a triangle.
struct TriangleShape {
  Vec3 n;
  double nn;
  double l2;
  /// Zero area relative to its size: |n| <= 1e-15 L^2, flat to within rounding of its coordinates.
  [[nodiscard]] bool degenerate() const { return !(nn > 1e-30 * l2 * l2); }
  /// Thin enough that barycentrics from the face lose more than ~1e-12 relative accuracy.
  [[nodiscard]] bool thin() const { return nn < 1e-8 * l2 * l2; }
};
inline TriangleShape triangle_shape(const Vec3& ab, const Vec3& ac, const Vec3& bc) {
  TriangleShape t;
  t.n = ab.cross(ac);
  t.nn = t.n.squaredNorm();
  t.l2 = std::max({ab.squaredNorm(), ac.squaredNorm(), bc.squaredNorm()});
  return t;
}

/// Closest point on the three edges of (a, b, c) to p (used for degenerate triangles / fallback).
PointTriangleResult point_triangle_edges(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, bc = c - b, ca = a - c;
  const double tab = segment_param(p, a, ab, ab.squaredNorm());
  const double tbc = segment_param(p, b, bc, bc.squaredNorm());
  const double tca = segment_param(p, c, ca, ca.squaredNorm());
  const Vec3 x_ab = a + tab * ab, x_bc = b + tbc * bc, x_ca = c + tca * ca;
  const double d_ab = (p - x_ab).squaredNorm(), d_bc = (p - x_bc).squaredNorm(),
               d_ca = (p - x_ca).squaredNorm();
  if (d_ab <= d_bc && d_ab <= d_ca) return {x_ab, Vec3(1.0 - tab, tab, 0.0), d_ab};
  if (d_bc <= d_ca) return {x_bc, Vec3(0.0, 1.0 - tbc, tbc), d_bc};
  return {x_ca, Vec3(tca, 0.0, 1.0 - tca), d_ca};
}

inline PointTriangleResult make_pt(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, double u, double v,
                                   double w) {
  const Vec3 x = u * a + v * b + w * c;
  return {x, Vec3(u, v, w), (p - x).squaredNorm()};
}

}  // namespace

double closest_point_segment_param(const Vec3& p, const Vec3& p0, const Vec3& p1) {
  const Vec3 d = p1 - p0;
  return segment_param(p, p0, d, d.squaredNorm());
}

double distance_to_closed_polyline(const Vec3& p, std::span<const Vec3> ring) {
  if (ring.empty()) return std::numeric_limits<double>::infinity();
  if (ring.size() == 1) return (p - ring[0]).norm();
  double best2 = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < ring.size(); ++k) {
    const Vec3& a = ring[k];
    const Vec3& b = ring[(k + 1) % ring.size()];
    const double s = closest_point_segment_param(p, a, b);
    best2 = std::min(best2, (p - (a + s * (b - a))).squaredNorm());
  }
  return std::sqrt(best2);
}

PointTriangleResult closest_point_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, bc = c - b;
  const TriangleShape shape = triangle_shape(ab, ac, bc);
  if (shape.degenerate()) return point_triangle_edges(p, a, b, c);

  // Vertex region a.
  const Vec3 ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return {a, Vec3(1.0, 0.0, 0.0), ap.squaredNorm()};
  // Vertex region b.
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return {b, Vec3(0.0, 1.0, 0.0), bp.squaredNorm()};
  // Edge region ab.
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double den = d1 - d3;  // = |ab|^2 in exact arithmetic
    const double v = den > 0.0 ? clamp01(d1 / den) : 0.0;
    return make_pt(p, a, b, c, 1.0 - v, v, 0.0);
  }
  // Vertex region c.
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return {c, Vec3(0.0, 0.0, 1.0), cp.squaredNorm()};
  // Edge region ac.
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double den = d2 - d6;  // = |ac|^2
    const double w = den > 0.0 ? clamp01(d2 / den) : 0.0;
    return make_pt(p, a, b, c, 1.0 - w, 0.0, w);
  }
  // Edge region bc.
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double den = (d4 - d3) + (d5 - d6);  // = |bc|^2
    const double w = den > 0.0 ? clamp01((d4 - d3) / den) : 0.0;
    return make_pt(p, a, b, c, 0.0, 1.0 - w, w);
  }
  // Face region: project onto the plane, barycentrics from sub-triangle areas; the witness is the
  // barycentric combination so that it lies on the triangle by construction.
  const Vec3& n = shape.n;
  const double nn = shape.nn;
  const Vec3 x = p - n * (n.dot(ap) / nn);
  const double u = n.dot((b - x).cross(c - x)) / nn;
  const double v = n.dot((c - x).cross(a - x)) / nn;
  const double w = 1.0 - u - v;
  if (!(u >= 0.0 && v >= 0.0 && w >= 0.0)) return point_triangle_edges(p, a, b, c);
  PointTriangleResult face = make_pt(p, a, b, c, u, v, w);
  if (shape.thin()) {
    // Slivers: the barycentrics carry an error ~ eps L^2 / |n|; the edges are within the sliver's
    // height of the face, so keep whichever actual witness is closer.
    const PointTriangleResult edge = point_triangle_edges(p, a, b, c);
    if (edge.sq_distance < face.sq_distance) return edge;
  }
  return face;
}

SegmentSegmentResult closest_segment_segment(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  const Vec3 d1 = p1 - p0, d2 = q1 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm();

  SegmentSegmentResult best{};
  best.sq_distance = std::numeric_limits<double>::infinity();
  auto consider = [&](double s, double t) {
    const Vec3 x = p0 + s * d1, y = q0 + t * d2;
    const double dist = (x - y).squaredNorm();
    if (dist < best.sq_distance) best = {x, y, s, t, dist};
  };

  // Zero-length cases reduce to point-segment (exact).
  if (!(a > 0.0) && !(e > 0.0)) {
    best = {p0, q0, 0.0, 0.0, (p0 - q0).squaredNorm()};
    return best;
  }
  if (!(a > 0.0)) {
    consider(0.0, segment_param(p0, q0, d2, e));
    return best;
  }
  if (!(e > 0.0)) {
    consider(segment_param(q0, p0, d1, a), 0.0);
    return best;
  }

  // Interior stationary point (skip when the segments are parallel to within rounding).
  const Vec3 r = p0 - q0;
  const double b = d1.dot(d2), c = d1.dot(r), f = d2.dot(r);
  const double denom = a * e - b * b;  // = |d1 x d2|^2 >= 0
  if (denom > 1e-24 * a * e) {
    const double s_raw = (b * f - c * e) / denom;
    const double t_raw = (b * s_raw + f) / e;
    // Stationary point inside the square: the unique minimiser of the strictly convex quadratic.
    if (s_raw >= 0.0 && s_raw <= 1.0 && t_raw >= 0.0 && t_raw <= 1.0) {
      consider(s_raw, t_raw);
      return best;
    }
    double s = clamp01(s_raw);
    const double t = clamp01((b * s + f) / e);  // best t for this s
    s = clamp01((b * t - c) / a);               // best s for that t
    consider(s, t);
    if (best.sq_distance == 0.0) return best;
  }
  // The four sides of the parameter square, each an exact point-segment problem.
  consider(0.0, segment_param(p0, q0, d2, e));
  consider(1.0, segment_param(p1, q0, d2, e));
  consider(segment_param(q0, p0, d1, a), 0.0);
  consider(segment_param(q1, p0, d1, a), 1.0);
  return best;
}

SegmentTriangleResult closest_segment_triangle(const Vec3& p0, const Vec3& p1, const Vec3& a, const Vec3& b,
                                               const Vec3& c) {
  const Vec3 d = p1 - p0;
  const double dd = d.squaredNorm();
  if (!(dd > 0.0)) {
    const PointTriangleResult r = closest_point_triangle(p0, a, b, c);
    return {p0, r.point, r.barycentric, 0.0, r.sq_distance};
  }

  const Vec3 ab = b - a, ac = c - a, bc = c - b;
  const TriangleShape shape = triangle_shape(ab, ac, bc);
  const bool degenerate = shape.degenerate();

  SegmentTriangleResult best{};
  best.sq_distance = std::numeric_limits<double>::infinity();
  bool crossed_plane = false;
  if (!degenerate) {
    // Crossing test restricted to the segment: endpoints on opposite sides (or on) the plane.
    const Vec3& n = shape.n;
    const double nn = shape.nn;
    const double h0 = n.dot(p0 - a), h1 = n.dot(p1 - a);
    crossed_plane = (h0 <= 0.0 && h1 >= 0.0) || (h0 >= 0.0 && h1 <= 0.0);
    if (crossed_plane) {
      const double dh = h0 - h1;
      if (dh != 0.0) {  // dh == 0 means the segment lies in the plane: handled by the boundary cases
        const double s = clamp01(h0 / dh);
        const Vec3 x = p0 + s * d;
        const double u = n.dot((b - x).cross(c - x)) / nn;
        const double v = n.dot((c - x).cross(a - x)) / nn;
        const double w = 1.0 - u - v;
        if (u >= 0.0 && v >= 0.0 && w >= 0.0) {
          const Vec3 y = u * a + v * b + w * c;
          if (!shape.thin()) return {x, y, Vec3(u, v, w), s, 0.0};
          // Sliver: the barycentrics are only accurate to ~eps L^2/|n|; keep the actual gap and
          // let the boundary candidates below compete.
          best = {x, y, Vec3(u, v, w), s, (x - y).squaredNorm()};
        }
      }
    }
  }

  if (!degenerate) {
    const PointTriangleResult r0 = closest_point_triangle(p0, a, b, c);
    if (r0.sq_distance < best.sq_distance) best = {p0, r0.point, r0.barycentric, 0.0, r0.sq_distance};
    const PointTriangleResult r1 = closest_point_triangle(p1, a, b, c);
    if (r1.sq_distance < best.sq_distance) best = {p1, r1.point, r1.barycentric, 1.0, r1.sq_distance};
    // Both endpoints project strictly inside the face and the segment does not cross it: the whole
    // segment projects inside (convexity) and its distance to the plane is linear, so an endpoint
    // is the minimiser and no edge can be closer.
    if (!shape.thin() && r0.barycentric.minCoeff() > 0.0 && r1.barycentric.minCoeff() > 0.0 &&
        best.sq_distance > 0.0 && !crossed_plane)
      return best;
  }
  // Segment against the three edges (for a degenerate triangle these are the whole triangle).
  const SegmentSegmentResult eab = closest_segment_segment(p0, p1, a, b);
  if (eab.sq_distance < best.sq_distance)
    best = {eab.on_first, eab.on_second, Vec3(1.0 - eab.t, eab.t, 0.0), eab.s, eab.sq_distance};
  const SegmentSegmentResult ebc = closest_segment_segment(p0, p1, b, c);
  if (ebc.sq_distance < best.sq_distance)
    best = {ebc.on_first, ebc.on_second, Vec3(0.0, 1.0 - ebc.t, ebc.t), ebc.s, ebc.sq_distance};
  const SegmentSegmentResult eca = closest_segment_segment(p0, p1, c, a);
  if (eca.sq_distance < best.sq_distance)
    best = {eca.on_first, eca.on_second, Vec3(eca.t, 0.0, 1.0 - eca.t), eca.s, eca.sq_distance};
  return best;
}

}  // namespace frdac
