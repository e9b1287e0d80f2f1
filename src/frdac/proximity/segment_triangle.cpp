/// @file segment_triangle.cpp
/// Exact segment-triangle distance (double) and the 8-wide float prefilter (AVX2/FMA).
/// Written for frdac from the standard formulation: crossing test, closest points of
/// the two endpoints on the triangle (Voronoi-region classification), segment-segment closest
/// points against the three edges.

#include "frdac/proximity/segment_triangle.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "frdac/core/simd.hpp"

#if FRDAC_SIMD_X86
#include <immintrin.h>
#endif

namespace frdac::proximity {
namespace {

inline double clamp01(double x) { return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x); }

struct PointTri {
  Vec3 point;
  Vec3 bary;
  double d2;
};

// Closest point of p on a non-degenerate triangle (Voronoi regions of vertices, edges, face).
PointTri point_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return {a, {1, 0, 0}, ap.squaredNorm()};
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return {b, {0, 1, 0}, bp.squaredNorm()};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double v = d1 / (d1 - d3);
    const Vec3 q = a + v * ab;
    return {q, {1 - v, v, 0}, (p - q).squaredNorm()};
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return {c, {0, 0, 1}, cp.squaredNorm()};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double w = d2 / (d2 - d6);
    const Vec3 q = a + w * ac;
    return {q, {1 - w, 0, w}, (p - q).squaredNorm()};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    const Vec3 q = b + w * (c - b);
    return {q, {0, 1 - w, w}, (p - q).squaredNorm()};
  }
  const double inv = 1.0 / (va + vb + vc);
  const double v = vb * inv, w = vc * inv;
  const Vec3 q = a + v * ab + w * ac;
  return {q, {1 - v - w, v, w}, (p - q).squaredNorm()};
}

struct SegSeg {
  double s, t, d2;
};

// Closest points of p0 + s u and q0 + t v, s, t in [0, 1] (clamped solution, parallel fallback).
SegSeg segment_segment(const Vec3& p0, const Vec3& u, const Vec3& q0, const Vec3& v) {
  const Vec3 w = p0 - q0;
  const double a = u.squaredNorm(), e = v.squaredNorm(), b = u.dot(v), c = u.dot(w), f = v.dot(w);
  double s = 0.0, t = 0.0;
  if (a <= 0.0 && e <= 0.0) {
    s = t = 0.0;
  } else if (a <= 0.0) {
    t = clamp01(f / e);
  } else if (e <= 0.0) {
    s = clamp01(-c / a);
  } else {
    const double denom = a * e - b * b;
    s = denom > 1e-14 * a * e ? clamp01((b * f - c * e) / denom) : 0.0;
    t = (b * s + f) / e;
    if (t < 0.0) {
      t = 0.0;
      s = clamp01(-c / a);
    } else if (t > 1.0) {
      t = 1.0;
      s = clamp01((b - c) / a);
    }
  }
  return {s, t, (w + s * u - t * v).squaredNorm()};
}

}  // namespace

SegTriResult segment_triangle_exact(const Vec3& p0, const Vec3& p1, const Vec3& a, const Vec3& b,
                                    const Vec3& c) {
  const Vec3 u = p1 - p0;
  const Vec3 ab = b - a, ac = c - a, bc = c - b;
  const Vec3 n = ab.cross(ac);
  const double nn = n.squaredNorm();
  const double lmax2 = std::max({ab.squaredNorm(), ac.squaredNorm(), bc.squaredNorm()});
  const bool degenerate = !(nn > 1e-20 * lmax2 * lmax2);
  SegTriResult best;
  best.sq_distance = std::numeric_limits<double>::infinity();

  if (!degenerate) {
    // 1. Crossing test (plane straddle, then inside test of the crossing point).
    const double h0 = n.dot(p0 - a), h1 = n.dot(p1 - a);
    if (!((h0 > 0.0 && h1 > 0.0) || (h0 < 0.0 && h1 < 0.0)) && h0 != h1) {
      const double t = clamp01(h0 / (h0 - h1));
      const Vec3 x = p0 + t * u;
      const double bu = n.dot((b - x).cross(c - x)) / nn;
      const double bv = n.dot((c - x).cross(a - x)) / nn;
      const double bw = 1.0 - bu - bv;
      if (bu >= 0.0 && bv >= 0.0 && bw >= 0.0) {
        best.s = t;
        best.barycentric = Vec3(bu, bv, bw);
        best.on_triangle = bu * a + bv * b + bw * c;
        best.on_segment = best.on_triangle;
        best.sq_distance = 0.0;
        return best;
      }
    }
    // 2. Endpoints against the whole triangle.
    const PointTri q0 = point_triangle(p0, a, b, c);
    best = {p0, q0.point, q0.bary, 0.0, q0.d2};
    const PointTri q1 = point_triangle(p1, a, b, c);
    if (q1.d2 < best.sq_distance) best = {p1, q1.point, q1.bary, 1.0, q1.d2};
  }
  // 3. Segment against the three edges (the only candidates for a degenerate triangle).
  const Vec3* starts[3] = {&a, &b, &c};
  const Vec3 dirs[3] = {ab, bc, a - c};
  for (int k = 0; k < 3; ++k) {
    const SegSeg r = segment_segment(p0, u, *starts[k], dirs[k]);
    if (r.d2 < best.sq_distance) {
      best.s = r.s;
      best.on_segment = p0 + r.s * u;
      best.on_triangle = *starts[k] + r.t * dirs[k];
      Vec3 bary = Vec3::Zero();
      bary[k] = 1.0 - r.t;
      bary[(k + 1) % 3] = r.t;
      best.barycentric = bary;
      best.sq_distance = r.d2;
    }
  }
  if (best.s == 0.0) best.on_segment = p0;
  if (best.s == 1.0) best.on_segment = p1;
  best.sq_distance = (best.on_segment - best.on_triangle).squaredNorm();
  return best;
}

#if FRDAC_SIMD_X86
// The AVX2 + FMA kernel: every function carries FRDAC_TARGET_AVX2, so it is compiled for
// x86-64-v3 in any build and only runs when simd::avx2() says the CPU has it.
namespace {
struct F8 {
  __m256 v;
};
FRDAC_TARGET_AVX2 inline F8 operator+(F8 a, F8 b) { return {_mm256_add_ps(a.v, b.v)}; }
FRDAC_TARGET_AVX2 inline F8 operator-(F8 a, F8 b) { return {_mm256_sub_ps(a.v, b.v)}; }
FRDAC_TARGET_AVX2 inline F8 operator*(F8 a, F8 b) { return {_mm256_mul_ps(a.v, b.v)}; }
FRDAC_TARGET_AVX2 inline F8 fmadd(F8 a, F8 b, F8 c) { return {_mm256_fmadd_ps(a.v, b.v, c.v)}; }
FRDAC_TARGET_AVX2 inline F8 fnmadd(F8 a, F8 b, F8 c) { return {_mm256_fnmadd_ps(a.v, b.v, c.v)}; }
FRDAC_TARGET_AVX2 inline F8 splat(float x) { return {_mm256_set1_ps(x)}; }
FRDAC_TARGET_AVX2 inline F8 vmin(F8 a, F8 b) { return {_mm256_min_ps(a.v, b.v)}; }
FRDAC_TARGET_AVX2 inline F8 vmax(F8 a, F8 b) { return {_mm256_max_ps(a.v, b.v)}; }
FRDAC_TARGET_AVX2 inline F8 clamp01v(F8 x) { return vmin(vmax(x, splat(0.f)), splat(1.f)); }
FRDAC_TARGET_AVX2 inline F8 sel(F8 mask, F8 a, F8 b) { return {_mm256_blendv_ps(b.v, a.v, mask.v)}; }  // mask ? a : b
FRDAC_TARGET_AVX2 inline F8 ge(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GE_OQ)}; }
FRDAC_TARGET_AVX2 inline F8 gt(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_GT_OQ)}; }
FRDAC_TARGET_AVX2 inline F8 le(F8 a, F8 b) { return {_mm256_cmp_ps(a.v, b.v, _CMP_LE_OQ)}; }
FRDAC_TARGET_AVX2 inline F8 vand(F8 a, F8 b) { return {_mm256_and_ps(a.v, b.v)}; }
FRDAC_TARGET_AVX2 inline F8 div(F8 a, F8 b) { return {_mm256_div_ps(a.v, b.v)}; }
FRDAC_TARGET_AVX2 inline F8 inf0() { return {_mm256_set1_ps(std::numeric_limits<float>::infinity())}; }

struct V3 {
  F8 x, y, z;
};
FRDAC_TARGET_AVX2 inline V3 operator-(const V3& a, const V3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
FRDAC_TARGET_AVX2 inline F8 dot(const V3& a, const V3& b) { return fmadd(a.x, b.x, fmadd(a.y, b.y, a.z * b.z)); }
FRDAC_TARGET_AVX2 inline V3 cross(const V3& a, const V3& b) {
  return {fnmadd(a.z, b.y, a.y * b.z), fnmadd(a.x, b.z, a.z * b.x), fnmadd(a.y, b.x, a.x * b.y)};
}
FRDAC_TARGET_AVX2 inline V3 neg(const V3& a) { return {splat(0.f) - a.x, splat(0.f) - a.y, splat(0.f) - a.z}; }
// |w + s u - t v|^2
FRDAC_TARGET_AVX2 inline F8 residual2(const V3& w, F8 s, const V3& u, F8 t, const V3& v) {
  const F8 x = fnmadd(t, v.x, fmadd(s, u.x, w.x));
  const F8 y = fnmadd(t, v.y, fmadd(s, u.y, w.y));
  const F8 z = fnmadd(t, v.z, fmadd(s, u.z, w.z));
  return dot({x, y, z}, {x, y, z});
}
// Segment (P0 + s U, s in [0, 1]) against the edge w + t v: the clamped two-parameter solution (it
// covers the endpoint-to-edge and vertex-to-segment cases too). Within ~6 deg of parallel the float
// solution is ill-conditioned, so the term is replaced by a safe lower bound there: dist(S, edge) >=
// dist(S, midpoint) - |edge| / 2 (a looser candidate, decided by the exact kernel).
FRDAC_TARGET_AVX2 inline F8 segment_edge(const V3& w, const V3& v, const V3& U, F8 uu, F8 inv_uu, bool point) {
  const F8 tiny = splat(1e-30f);
  const F8 e = dot(v, v), b = dot(U, v), c = dot(U, w), f = dot(v, w);
  const F8 e_safe = vmax(e, tiny);
  const F8 denom = fnmadd(b, b, uu * e);
  // a zero-length segment is a point: its clamped solution (s = 0, t = the projection) is exact
  const F8 ok = point ? F8{_mm256_castsi256_ps(_mm256_set1_epi32(-1))} : gt(denom, splat(1e-2f) * uu * e);
  const F8 s0 = sel(ok, clamp01v(div(fnmadd(c, e, b * f), vmax(denom, tiny))), splat(0.f));
  const F8 t = clamp01v(div(fmadd(b, s0, f), e_safe));
  const F8 s = clamp01v(fnmadd(splat(1.f), c, b * t) * inv_uu);
  const F8 d2 = residual2(w, s, U, t, v);
  if (_mm256_movemask_ps(ok.v) == 0xFF) return d2;  // no lane near parallel (the usual case)
  // the edge's midpoint relative to P0: M - P0 = v / 2 - w (w = P0 - the edge's start)
  const F8 half = splat(0.5f);
  const V3 m{fmadd(half, v.x, splat(0.f) - w.x), fmadd(half, v.y, splat(0.f) - w.y),
             fmadd(half, v.z, splat(0.f) - w.z)};
  const F8 tm = clamp01v(dot(m, U) * inv_uu);  // midpoint against the segment
  const F8 mx = fnmadd(tm, U.x, m.x), my = fnmadd(tm, U.y, m.y), mz = fnmadd(tm, U.z, m.z);
  const F8 dm = {_mm256_sqrt_ps(dot({mx, my, mz}, {mx, my, mz}).v)};
  const F8 lbp = vmax(dm - half * F8{_mm256_sqrt_ps(e.v)}, splat(0.f));
  return sel(ok, d2, vmin(d2, lbp * lbp));
}

FRDAC_TARGET_AVX2 void sq_float8_avx2(const float p0[3], const float p1[3], const TriBlock8& blk, float out[8],
                                       float cutoff2) {
  const V3 A{{_mm256_load_ps(blk.v[0])}, {_mm256_load_ps(blk.v[1])}, {_mm256_load_ps(blk.v[2])}};
  const V3 B{{_mm256_load_ps(blk.v[3])}, {_mm256_load_ps(blk.v[4])}, {_mm256_load_ps(blk.v[5])}};
  const V3 C{{_mm256_load_ps(blk.v[6])}, {_mm256_load_ps(blk.v[7])}, {_mm256_load_ps(blk.v[8])}};
  const V3 P0{splat(p0[0]), splat(p0[1]), splat(p0[2])};
  const V3 U{splat(p1[0] - p0[0]), splat(p1[1] - p0[1]), splat(p1[2] - p0[2])};
  const float uu_s = (p1[0] - p0[0]) * (p1[0] - p0[0]) + (p1[1] - p0[1]) * (p1[1] - p0[1]) +
                     (p1[2] - p0[2]) * (p1[2] - p0[2]);
  const F8 tiny = splat(1e-30f);
  const F8 uu = splat(uu_s);
  const F8 inv_uu = splat(1.f / std::max(uu_s, 1e-30f));  // one scalar division
  const bool point = !(uu_s > 0.f);

  // Early out on the triangles' bounding spheres (centroid, farthest vertex).
  if (cutoff2 < std::numeric_limits<float>::infinity()) {
    const F8 third = splat(1.f / 3.f);
    const V3 G{(A.x + B.x + C.x) * third, (A.y + B.y + C.y) * third, (A.z + B.z + C.z) * third};
    const V3 ga = A - G, gb = B - G, gc = C - G;
    const F8 rt = {_mm256_sqrt_ps(vmax(dot(ga, ga), vmax(dot(gb, gb), dot(gc, gc))).v)};
    const V3 w = G - P0;
    const F8 t = clamp01v(dot(w, U) * inv_uu);
    const F8 dx = fnmadd(t, U.x, w.x), dy = fnmadd(t, U.y, w.y), dz = fnmadd(t, U.z, w.z);
    const F8 dc = {_mm256_sqrt_ps(dot({dx, dy, dz}, {dx, dy, dz}).v)};
    const F8 lb = dc - rt * splat(1.0001f);
    const F8 lb2 = vmax(lb, splat(0.f)) * vmax(lb, splat(0.f));
    // all lanes: lb >= 0 and lb^2 >= cutoff2 (NaN compares false, so NaN lanes do not skip)
    const F8 far = vand(ge(lb, splat(0.f)), ge(lb2, splat(cutoff2)));
    if (_mm256_movemask_ps(far.v) == 0xFF) {
      _mm256_storeu_ps(out, inf0().v);
      return;
    }
  }
  const V3 e0 = B - A, e1 = C - A, e2 = C - B;
  const V3 n = cross(e0, e1);
  const F8 nn = dot(n, n);
  const F8 nondeg = gt(nn, tiny);
  const V3 w0 = P0 - A;
  const V3 w1{w0.x + U.x, w0.y + U.y, w0.z + U.z};
  const F8 h0 = dot(n, w0), h1 = dot(n, w1);
  // Edge functions (invariant along n): >= 0 inside.
  const V3 m0 = cross(n, e0), m1 = cross(n, e2), m2 = cross(n, neg(e1));
  const V3 w0b = w0 - e0, w0c = w0 - e1, w1b = w1 - e0, w1c = w1 - e1;
  const F8 g00 = dot(m0, w0), g01 = dot(m1, w0b), g02 = dot(m2, w0c);
  const F8 g10 = dot(m0, w1), g11 = dot(m1, w1b), g12 = dot(m2, w1c);
  const F8 tol = splat(-1e-4f) * nn;  // conservative: a point slightly outside counts as inside
  const F8 in0 = vand(nondeg, vand(ge(g00, tol), vand(ge(g01, tol), ge(g02, tol))));
  const F8 in1 = vand(nondeg, vand(ge(g10, tol), vand(ge(g11, tol), ge(g12, tol))));
  const F8 inf = splat(std::numeric_limits<float>::infinity());
  const F8 inv_nn = div(splat(1.f), vmax(nn, tiny));
  F8 best = sel(in0, h0 * h0 * inv_nn, inf);
  best = vmin(best, sel(in1, h1 * h1 * inv_nn, inf));
  // Crossing: endpoints on both sides (or on) the plane and the crossing point inside.
  {
    const F8 straddle = vand(nondeg, le(h0 * h1, splat(0.f)));
    const F8 dh = h0 - h1;
    const F8 dh_safe = sel(gt(vmax(dh, splat(0.f) - dh), tiny), dh, splat(1.f));
    const F8 t = clamp01v(div(h0, dh_safe));
    const F8 gx0 = fmadd(t, g10 - g00, g00), gx1 = fmadd(t, g11 - g01, g01), gx2 = fmadd(t, g12 - g02, g02);
    const F8 cross_in = vand(straddle, vand(ge(gx0, tol), vand(ge(gx1, tol), ge(gx2, tol))));
    best = sel(cross_in, splat(0.f), best);
  }
  // Segment against each edge (segment_edge).
  best = vmin(best, segment_edge(w0, e0, U, uu, inv_uu, point));
  best = vmin(best, segment_edge(w0, e1, U, uu, inv_uu, point));
  best = vmin(best, segment_edge(w0b, e2, U, uu, inv_uu, point));
  _mm256_storeu_ps(out, best.v);
}
}  // namespace
#endif

namespace {
// The portable path: the exact kernel per lane (exact, so within any prefilter bound).
void sq_float8_portable(const float p0[3], const float p1[3], const TriBlock8& blk, float out[8]) {
  const Vec3 q0(p0[0], p0[1], p0[2]), q1(p1[0], p1[1], p1[2]);
  for (int l = 0; l < 8; ++l) {
    const Vec3 a(blk.v[0][l], blk.v[1][l], blk.v[2][l]);
    const Vec3 b(blk.v[3][l], blk.v[4][l], blk.v[5][l]);
    const Vec3 c(blk.v[6][l], blk.v[7][l], blk.v[8][l]);
    out[l] = static_cast<float>(segment_triangle_sq(q0, q1, a, b, c));
  }
}
}  // namespace

void segment_triangle_sq_float8(const float p0[3], const float p1[3], const TriBlock8& blk, float out[8],
                                float cutoff2) {
#if FRDAC_SIMD_X86
  if (simd::avx2()) return sq_float8_avx2(p0, p1, blk, out, cutoff2);
#endif
  (void)cutoff2;
  sq_float8_portable(p0, p1, blk, out);
}

}  // namespace frdac::proximity
