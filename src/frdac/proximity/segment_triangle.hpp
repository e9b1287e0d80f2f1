#pragma once
/// @file segment_triangle.hpp
/// Leaf kernels of the DIBS query: the exact double-precision segment-triangle distance
/// with witness points, and an 8-wide single-precision prefilter used to choose which triangles of a
/// leaf get the exact test.
///
/// Contract of `segment_triangle_exact` (tested against dense sampling and analytic cases, D9):
///  - returns sq_distance >= 0 equal to |on_segment - on_triangle|^2 up to rounding;
///  - on_segment = p0 + s (p1 - p0) with s in [0, 1]; on_triangle = u a + v b + w c with
///    (u, v, w) >= 0, u + v + w = 1;
///  - when the segment crosses the triangle the distance is 0 and both witnesses are the crossing;
///  - degenerate input (p0 == p1, zero-area or repeated-vertex triangles) is handled: the segment
///    acts as a point, the triangle as its three edges. Finite input never yields NaN.
///
/// Contract of `segment_triangle_sq_float8`: for each of the 8 lanes, an approximation of the squared
/// distance computed in float on coordinates relative to a local origin. Its error is not bounded
/// analytically; callers add a relative margin and confirm with the exact kernel (the query tests
/// check the combination against brute force). NaN lanes must be treated as candidates.

#include <Eigen/Geometry>
#include <cstdint>
#include <limits>

#include "frdac/core/types.hpp"

namespace frdac::proximity {

/// Exact closest pair between a segment and a triangle (double precision).
struct SegTriResult {
  Vec3 on_segment = Vec3::Zero();   ///< closest point on the segment
  Vec3 on_triangle = Vec3::Zero();  ///< closest point on the triangle
  Vec3 barycentric = Vec3::Zero();  ///< (u, v, w) of on_triangle w.r.t. (a, b, c)
  double s = 0.0;        ///< segment parameter in [0, 1]
  double sq_distance = 0.0;
};

/// Exact segment [p0, p1] to triangle (a, b, c) distance with witnesses (see file contract).
[[nodiscard]] SegTriResult segment_triangle_exact(const Vec3& p0, const Vec3& p1, const Vec3& a,
                                                  const Vec3& b, const Vec3& c);

/// Squared distance only (same algorithm, no witnesses needed by the caller).
[[nodiscard]] inline double segment_triangle_sq(const Vec3& p0, const Vec3& p1, const Vec3& a,
                                                const Vec3& b, const Vec3& c) {
  return segment_triangle_exact(p0, p1, a, b, c).sq_distance;
}

/// Eight triangles in structure-of-arrays float layout, coordinates relative to a local origin
/// (the leaf centre). Lanes beyond the leaf's triangle count are padded copies of lane 0.
struct alignas(32) TriBlock8 {
  float v[9][8];  ///< rows: ax ay az bx by bz cx cy cz
};

/// Approximate squared distances of the segment [p0, p1] (relative to the same origin as the
/// block, in float) to the 8 triangles of `block`, written to out[8]. With `simd::avx2()` an
/// AVX2/FMA kernel; otherwise (the portable path) the exact kernel per lane, rounded to float.
/// Early out (AVX2 path): when every lane's bounding-sphere lower bound is >= sqrt(cutoff2), all
/// lanes are set to +inf without evaluating the full kernel (callers pass their threshold incl.
/// margin).
void segment_triangle_sq_float8(const float p0[3], const float p1[3], const TriBlock8& block,
                                float out[8], float cutoff2 = std::numeric_limits<float>::infinity());

}  // namespace frdac::proximity
