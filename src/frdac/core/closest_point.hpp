#pragma once
/// @file closest_point.hpp
/// Exact closest-point primitives with witness points (double precision).
///
/// Contract (tested against dense sampling / brute force on >= 1e5 random cases):
///  - returned squared distance >= 0 and equals |p_a - p_b|^2 of the returned witnesses (to rounding);
///  - each witness lies on its primitive (parameters clamped to the primitive);
///  - degenerate inputs are handled: zero-length segments act as points, zero-area triangles as
///    their longest edge / a point. No NaN is produced for finite input.
///  - ties (parallel segments, a segment parallel to a face) return one valid minimiser.
///  - accuracy: exact up to rounding (~1e-15 of the coordinates' magnitude) for well-shaped
///    triangles; triangles with |ab x ac| <= 1e-15 L^2 (L = longest edge) are treated as their edges,
///    and for slivers the error is bounded by min(sliver height, ~1e-16 L^3 / |ab x ac|).
///  - no allocation, no exceptions: safe for per-tick use.

#include <Eigen/Geometry>  // cross(): declared by Eigen/Core but defined here (link error otherwise)

#include <span>

#include "frdac/core/types.hpp"

namespace frdac {

/// Closest point on triangle (a, b, c) to point p.
struct PointTriangleResult {
  Vec3 point;          ///< witness on the triangle
  Vec3 barycentric;    ///< (u, v, w) with point = u a + v b + w c, u + v + w = 1, all >= 0
  double sq_distance;  ///< |p - point|^2
};
[[nodiscard]] PointTriangleResult closest_point_triangle(const Vec3& p, const Vec3& a, const Vec3& b,
                                                         const Vec3& c);

/// Closest points between segments [p0, p1] and [q0, q1].
struct SegmentSegmentResult {
  Vec3 on_first;       ///< p0 + s (p1 - p0)
  Vec3 on_second;      ///< q0 + t (q1 - q0)
  double s, t;         ///< in [0, 1]
  double sq_distance;
};
[[nodiscard]] SegmentSegmentResult closest_segment_segment(const Vec3& p0, const Vec3& p1, const Vec3& q0,
                                                           const Vec3& q1);

/// Closest points between segment [p0, p1] and triangle (a, b, c). When the segment crosses the
/// triangle the distance is 0 and both witnesses are the crossing point.
struct SegmentTriangleResult {
  Vec3 on_segment;     ///< p0 + s (p1 - p0)
  Vec3 on_triangle;    ///< barycentric combination of a, b, c
  Vec3 barycentric;    ///< (u, v, w), u + v + w = 1, all >= 0
  double s;            ///< segment parameter in [0, 1]
  double sq_distance;
};
[[nodiscard]] SegmentTriangleResult closest_segment_triangle(const Vec3& p0, const Vec3& p1, const Vec3& a,
                                                             const Vec3& b, const Vec3& c);

/// Closest point on segment [p0, p1] to p; returns the parameter in [0, 1].
[[nodiscard]] double closest_point_segment_param(const Vec3& p, const Vec3& p0, const Vec3& p1);

/// Distance [m] from p to the closed polygon through `ring` (segments ring[k] -> ring[k+1] and
/// last -> first). O(n), no allocation. Empty -> +inf; one point -> the point distance.
[[nodiscard]] double distance_to_closed_polyline(const Vec3& p, std::span<const Vec3> ring);

}  // namespace frdac
