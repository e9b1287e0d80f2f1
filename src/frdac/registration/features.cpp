#include "frdac/registration/features.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include <nanoflann.hpp>

#if defined(__x86_64__) || defined(_M_X64)
#include <immintrin.h>
#endif

#include "frdac/core/rng.hpp"
#include "frdac/core/simd.hpp"
#include "frdac/core/timer.hpp"
#include "frdac/registration/spatial_grid.hpp"

namespace frdac::registration {

namespace {

constexpr double kPi = 3.14159265358979323846;

bool finite_points(const std::vector<Vec3>& p) {
  for (const auto& x : p)
    if (!x.allFinite()) return false;
  return true;
}

// The bin of x on 11 equal bins of [lo, hi] (clamped).
inline int feature_bin(double x, double lo, double hi) {
  const int b = static_cast<int>(std::floor(11.0 * (x - lo) / (hi - lo)));
  return std::clamp(b, 0, 10);
}

// The interior bin boundaries of f1 = atan2(y, x): theta_k = -pi + k 2 pi / 11, k = 1..10.
struct AngleBoundaries {
  double c[11], s[11];
  AngleBoundaries() {
    for (int k = 1; k <= 10; ++k) {
      c[k] = std::cos(-kPi + 2.0 * kPi * k / 11.0);
      s[k] = std::sin(-kPi + 2.0 * kPi * k / 11.0);
    }
  }
};

// feature_bin(atan2(y, x), -pi, pi) without atan2 (a quarter of the features' time): in the half
// plane of atan2's sign, phi >= theta_k iff cross(boundary_k, (x, y)) > 0. A direction within 1e-9
// (relative) of a boundary, or (0, 0), takes the atan2 formula itself, so the bin is always the
// atan2 formula's (its rounding moves an angle by ~1e-16).
const AngleBoundaries kB;
inline int angle_bin(double y, double x) {
  const double tol = 1e-9 * (std::abs(x) + std::abs(y));
  if (!(tol > 0.0)) return feature_bin(std::atan2(y, x), -kPi, kPi);
  const bool upper = !std::signbit(y);  // atan2 in [0, pi] (y = +0 included), else [-pi, 0)
  const int k0 = upper ? 6 : 1;
  // Branch-free: phi >= theta_k holds for a prefix of the half plane's five boundaries, so the bin
  // is the count of positive crosses.
  int b = upper ? 5 : 0;
  bool near = false;
  for (int k = k0; k < k0 + 5; ++k) {
    const double cr = kB.c[k] * y - kB.s[k] * x;
    near |= std::abs(cr) <= tol;
    b += cr > 0.0 ? 1 : 0;
  }
  if (near) return feature_bin(std::atan2(y, x), -kPi, kPi);
  return b;
}

// Bins the pair feature of (ps, ns) -> (pt, nt) into the 33-bin SPFH `h` with weight `inc`.
// Convention (as documented for Open3D/PCL): the source is the point whose normal makes the smaller
// angle with the connecting line; u = n_s, v = unit(d x u), w = u x v;
// f1 = atan2(w.n_t, u.n_t) in [-pi, pi], f2 = v.n_t, f3 = u.d/|d| in [-1, 1].
inline bool add_pair(const Vec3& p1, const Vec3& n1, const Vec3& p2, const Vec3& n2, double inc, double* h) {
  Vec3 d = p2 - p1;
  const double D = d.norm();
  if (D <= 0.0) return false;
  const double a1 = n1.dot(d) / D, a2 = n2.dot(d) / D;
  const Vec3* u = &n1;
  const Vec3* nt = &n2;
  double f3;
  if (std::abs(a1) < std::abs(a2)) {  // acos|a1| > acos|a2|: swap roles
    u = &n2;
    nt = &n1;
    d = -d;
    f3 = -a2;
  } else {
    f3 = a1;
  }
  Vec3 v = d.cross(*u);
  const double vn = v.norm();
  double f2 = 0.0;
  int b1 = feature_bin(0.0, -kPi, kPi);  // f1 = 0
  if (vn > 0.0) {
    v /= vn;
    const Vec3 w = u->cross(v);
    f2 = v.dot(*nt);
    b1 = angle_bin(w.dot(*nt), u->dot(*nt));
  }
  h[b1] += inc;
  h[11 + feature_bin(f2, -1.0, 1.0)] += inc;
  h[22 + feature_bin(f3, -1.0, 1.0)] += inc;
  return true;
}


#if FRDAC_SIMD_X86
// add_pair on four neighbours at a time (AVX2 without FMA): the same operations in the same order
// as add_pair's Eigen expressions (dots and squared norms as (x + y) + z, Eigen's order; the
// scalar cross product), so every lane gives add_pair's bins; a lane near an angle boundary takes
// the atan2 formula, as angle_bin does.
struct Lanes {
  __m256d x, y, z;
};
[[gnu::target("avx2")]] inline __m256d dot3(const Lanes& a, const Lanes& b) {
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(a.x, b.x), _mm256_mul_pd(a.y, b.y)), _mm256_mul_pd(a.z, b.z));
}
[[gnu::target("avx2")]] inline Lanes cross3(const Lanes& a, const Lanes& b) {
  return {_mm256_sub_pd(_mm256_mul_pd(a.y, b.z), _mm256_mul_pd(a.z, b.y)),
          _mm256_sub_pd(_mm256_mul_pd(a.z, b.x), _mm256_mul_pd(a.x, b.z)),
          _mm256_sub_pd(_mm256_mul_pd(a.x, b.y), _mm256_mul_pd(a.y, b.x))};
}
[[gnu::target("avx2")]] inline Lanes blend3(const Lanes& a, const Lanes& b, __m256d m) {  // m ? b : a
  return {_mm256_blendv_pd(a.x, b.x, m), _mm256_blendv_pd(a.y, b.y, m), _mm256_blendv_pd(a.z, b.z, m)};
}
/// feature_bin(x, lo, hi) on four lanes (x finite).
[[gnu::target("avx2")]] inline __m128i feature_bin4(__m256d x, double lo, double hi) {
  const __m256d v = _mm256_div_pd(_mm256_mul_pd(_mm256_set1_pd(11.0), _mm256_sub_pd(x, _mm256_set1_pd(lo))),
                                  _mm256_set1_pd(hi - lo));
  const __m128i b = _mm256_cvttpd_epi32(_mm256_round_pd(v, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
  return _mm_min_epi32(_mm_max_epi32(b, _mm_setzero_si128()), _mm_set1_epi32(10));
}
[[gnu::target("avx2")]] void add_pairs_avx2(const Vec3& p1, const Vec3& n1, const Vec3* sp, const Vec3* sn,
                                            const int* nb, std::size_t cnt, double inc, double* h) {
  const __m256d zero = _mm256_setzero_pd(), sign = _mm256_set1_pd(-0.0);
  const Lanes P1{_mm256_set1_pd(p1.x()), _mm256_set1_pd(p1.y()), _mm256_set1_pd(p1.z())};
  const Lanes N1{_mm256_set1_pd(n1.x()), _mm256_set1_pd(n1.y()), _mm256_set1_pd(n1.z())};
  std::size_t t = 0;
  for (; t + 4 <= cnt; t += 4) {
    const Vec3 *q[4], *m[4];
    for (int l = 0; l < 4; ++l) {
      q[l] = &sp[static_cast<std::size_t>(nb[t + static_cast<std::size_t>(l)])];
      m[l] = &sn[static_cast<std::size_t>(nb[t + static_cast<std::size_t>(l)])];
    }
    const Lanes P2{_mm256_setr_pd(q[0]->x(), q[1]->x(), q[2]->x(), q[3]->x()),
                   _mm256_setr_pd(q[0]->y(), q[1]->y(), q[2]->y(), q[3]->y()),
                   _mm256_setr_pd(q[0]->z(), q[1]->z(), q[2]->z(), q[3]->z())};
    const Lanes N2{_mm256_setr_pd(m[0]->x(), m[1]->x(), m[2]->x(), m[3]->x()),
                   _mm256_setr_pd(m[0]->y(), m[1]->y(), m[2]->y(), m[3]->y()),
                   _mm256_setr_pd(m[0]->z(), m[1]->z(), m[2]->z(), m[3]->z())};
    Lanes d{_mm256_sub_pd(P2.x, P1.x), _mm256_sub_pd(P2.y, P1.y), _mm256_sub_pd(P2.z, P1.z)};
    const __m256d D = _mm256_sqrt_pd(dot3(d, d));
    const __m256d pair_ok = _mm256_cmp_pd(D, zero, _CMP_GT_OQ);
    const __m256d a1 = _mm256_div_pd(dot3(N1, d), D), a2 = _mm256_div_pd(dot3(N2, d), D);
    const __m256d swap = _mm256_cmp_pd(_mm256_andnot_pd(sign, a1), _mm256_andnot_pd(sign, a2), _CMP_LT_OQ);
    const Lanes u = blend3(N1, N2, swap), nt = blend3(N2, N1, swap);
    d = blend3(d, Lanes{_mm256_xor_pd(d.x, sign), _mm256_xor_pd(d.y, sign), _mm256_xor_pd(d.z, sign)}, swap);
    const __m256d f3 = _mm256_blendv_pd(a1, _mm256_xor_pd(a2, sign), swap);
    Lanes v = cross3(d, u);
    const __m256d vn = _mm256_sqrt_pd(dot3(v, v));
    const __m256d v_ok = _mm256_cmp_pd(vn, zero, _CMP_GT_OQ);
    v = {_mm256_div_pd(v.x, vn), _mm256_div_pd(v.y, vn), _mm256_div_pd(v.z, vn)};
    const Lanes w = cross3(u, v);
    const __m256d f2 = _mm256_and_pd(dot3(v, nt), v_ok);  // 0 where vn = 0
    const __m256d y = dot3(w, nt), x = dot3(u, nt);
    // angle_bin, lane by lane in its half plane
    const __m256d upper = _mm256_castsi256_pd(_mm256_cmpeq_epi64(  // sign bit clear (a bit test: -0 == +0)
        _mm256_castpd_si256(_mm256_and_pd(y, sign)), _mm256_setzero_si256()));
    const __m256d tol = _mm256_mul_pd(_mm256_set1_pd(1e-9), _mm256_add_pd(_mm256_andnot_pd(sign, x), _mm256_andnot_pd(sign, y)));
    __m256d near = _mm256_cmp_pd(tol, zero, _CMP_NGT_UQ);  // !(tol > 0)
    __m256d count = _mm256_blendv_pd(zero, _mm256_set1_pd(5.0), upper);
    for (int j = 0; j < 5; ++j) {
      const __m256d c = _mm256_blendv_pd(_mm256_set1_pd(kB.c[1 + j]), _mm256_set1_pd(kB.c[6 + j]), upper);
      const __m256d sn_ = _mm256_blendv_pd(_mm256_set1_pd(kB.s[1 + j]), _mm256_set1_pd(kB.s[6 + j]), upper);
      const __m256d cr = _mm256_sub_pd(_mm256_mul_pd(c, y), _mm256_mul_pd(sn_, x));
      near = _mm256_or_pd(near, _mm256_cmp_pd(_mm256_andnot_pd(sign, cr), tol, _CMP_LE_OQ));
      count = _mm256_add_pd(count, _mm256_and_pd(_mm256_cmp_pd(cr, zero, _CMP_GT_OQ), _mm256_set1_pd(1.0)));
    }
    // vn = 0: f1 = 0, whose bin is feature_bin(0, -pi, pi)
    count = _mm256_blendv_pd(_mm256_set1_pd(static_cast<double>(feature_bin(0.0, -kPi, kPi))), count, v_ok);
    near = _mm256_and_pd(near, v_ok);
    alignas(16) int b1[4], b2[4], b3[4];
    _mm_store_si128(reinterpret_cast<__m128i*>(b1), _mm256_cvttpd_epi32(count));
    _mm_store_si128(reinterpret_cast<__m128i*>(b2), feature_bin4(f2, -1.0, 1.0));
    _mm_store_si128(reinterpret_cast<__m128i*>(b3), feature_bin4(_mm256_and_pd(f3, pair_ok), -1.0, 1.0));
    const int ok_bits = _mm256_movemask_pd(pair_ok), near_bits = _mm256_movemask_pd(near);
    alignas(32) double ys[4], xs[4];
    if (near_bits) {
      _mm256_store_pd(ys, y);
      _mm256_store_pd(xs, x);
    }
    for (int l = 0; l < 4; ++l) {
      if (!(ok_bits >> l & 1)) continue;
      const int a = (near_bits >> l & 1) ? feature_bin(std::atan2(ys[l], xs[l]), -kPi, kPi) : b1[l];
      h[a] += inc;
      h[11 + b2[l]] += inc;
      h[22 + b3[l]] += inc;
    }
  }
  for (; t < cnt; ++t)
    add_pair(p1, n1, sp[static_cast<std::size_t>(nb[t])], sn[static_cast<std::size_t>(nb[t])], inc, h);
}
#endif

/// add_pair of (p1, n1) with every listed neighbour, into h.
void add_pairs(const Vec3& p1, const Vec3& n1, const Vec3* sp, const Vec3* sn, const int* nb, std::size_t cnt,
               double inc, double* h) {
#if FRDAC_SIMD_X86
  if (simd::avx2()) return add_pairs_avx2(p1, n1, sp, sn, nb, cnt, inc, h);
#endif
  for (std::size_t t = 0; t < cnt; ++t)
    add_pair(p1, n1, sp[static_cast<std::size_t>(nb[t])], sn[static_cast<std::size_t>(nb[t])], inc, h);
}

}  // namespace

namespace detail {
int fpfh_angle_bin(double y, double x) { return angle_bin(y, x); }
int fpfh_angle_bin_atan2(double y, double x) { return feature_bin(std::atan2(y, x), -kPi, kPi); }
}  // namespace detail

std::vector<int> grid_subsample(const std::vector<Vec3>& points, double spacing) {
  std::vector<int> out;
  if (points.empty()) return out;
  if (!(spacing > 0.0)) {
    out.resize(points.size());
    std::iota(out.begin(), out.end(), 0);
    return out;
  }
  Vec3 lo = points[0];
  for (const auto& p : points) lo = lo.cwiseMin(p);
  // Sort (cell key, distance to cell centre, index); keep the first per cell.
  struct Key {
    std::int64_t cell;
    double d2;
    int idx;
  };
  std::vector<Key> keys(points.size());
  const double inv = 1.0 / spacing;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d c = (points[i] - lo) * inv;
    const std::int64_t x = static_cast<std::int64_t>(std::floor(c.x()));
    const std::int64_t y = static_cast<std::int64_t>(std::floor(c.y()));
    const std::int64_t z = static_cast<std::int64_t>(std::floor(c.z()));
    const Vec3 centre(x + 0.5, y + 0.5, z + 0.5);
    keys[i] = {(x * 2097152 + y) * 2097152 + z, (c - centre).squaredNorm(), static_cast<int>(i)};
  }
  std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
    if (a.cell != b.cell) return a.cell < b.cell;
    if (a.d2 != b.d2) return a.d2 < b.d2;
    return a.idx < b.idx;
  });
  for (std::size_t k = 0; k < keys.size(); ++k)
    if (k == 0 || keys[k].cell != keys[k - 1].cell) out.push_back(keys[k].idx);
  std::sort(out.begin(), out.end());
  return out;
}

namespace {

/// Why compute_fpfh cannot run on this input, or empty.
std::string fpfh_input_reason(const std::vector<Vec3>& points, const std::vector<Vec3>* reference_normals,
                              const FeatureConfig& cfg) {
  if (points.empty()) return "empty cloud";
  if (!finite_points(points)) return "non-finite point coordinates";
  if (reference_normals && reference_normals->size() != points.size()) return "reference normals size differs from points";
  if (!(cfg.normal_radius > 0.0) || !(cfg.feature_radius > 0.0)) return "radii must be > 0";
  return {};
}

/// The PCA normal (smallest eigenvector of the covariance) of the surface points within `radius` of
/// p, unoriented; false with fewer than 3 neighbours or a degenerate result.
bool pca_normal(const SpatialGrid& grid, const std::vector<Vec3>& sp, const Vec3& p, double radius, Vec3& n) {
  Vec3 sum = Vec3::Zero();
  Mat3 sxx = Mat3::Zero();
  int k = 0;
  grid.for_each_in_radius(p, radius, [&](int i, double) {
    const Vec3 x = sp[static_cast<std::size_t>(i)] - p;  // local coordinates for conditioning
    sum += x;
    sxx.noalias() += x * x.transpose();
    ++k;
  });
  if (k < 3) return false;
  const Vec3 mean = sum / k;
  const Mat3 cov = sxx / k - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Mat3> es;
  es.compute(cov);
  n = es.eigenvectors().col(0);
  if (!n.allFinite() || n.norm() < 0.5) return false;
  n.normalize();
  return true;
}

/// Each of the three 11-bin blocks of an FPFH scaled to sum to 100 (an empty block stays 0).
void normalise_blocks(double* acc) {
  for (int blk = 0; blk < 3; ++blk) {
    double sum = 0.0;
    for (int b = 0; b < 11; ++b) sum += acc[blk * 11 + b];
    const double sc = sum > 0.0 ? 100.0 / sum : 0.0;
    for (int b = 0; b < 11; ++b) acc[blk * 11 + b] *= sc;
  }
}

/// The surface points' normals from the query points' (every point is a query point with
/// FeaturePoints::All; else the queries are the surface points).
void surface_normals(bool all, const std::vector<int>& surf, const std::vector<Vec3>& qn, const std::vector<char>& qn_ok,
                     std::vector<Vec3>& sn, std::vector<char>& sn_ok) {
  const std::size_t ns = surf.size();
  if (!all) {
    sn = qn;
    sn_ok = qn_ok;
    return;
  }
  sn.assign(ns, Vec3::Zero());
  sn_ok.assign(ns, 0);
  for (std::size_t k = 0; k < ns; ++k) {
    sn[k] = qn[static_cast<std::size_t>(surf[k])];
    sn_ok[k] = qn_ok[static_cast<std::size_t>(surf[k])];
  }
}

/// The feature neighbourhood of a point: the surface points within the feature radius (not the
/// point itself), with usable normals, on the same side when configured; and its SPFH.
struct Neighbourhood {
  const SpatialGrid& grid;
  const std::vector<Vec3>& sp;
  const std::vector<Vec3>& sn;
  const std::vector<char>& sn_ok;
  const FeatureConfig& cfg;
  double rf;
  std::vector<int>& nb;
  std::vector<double>& nbd2;

  void gather(const Vec3& p, const Vec3& n) {
    nb.clear();
    nbd2.clear();
    grid.for_each_in_radius(p, rf, [&](int i, double d2) {
      if (d2 <= 0.0) return;
      const auto u = static_cast<std::size_t>(i);
      if (!sn_ok[u]) return;
      if (cfg.same_side_neighbours && sn[u].dot(n) <= 0.0) return;
      nb.push_back(i);
      nbd2.push_back(d2);
    });
  }
  /// The SPFH of (p, n) over the gathered neighbours into h (added); false with too few of them.
  bool spfh(const Vec3& p, const Vec3& n, double* h) const {
    if (nb.size() < cfg.min_neighbours) return false;
    const double inc = 100.0 / static_cast<double>(nb.size());
    add_pairs(p, n, sp.data(), sn.data(), nb.data(), nb.size(), inc, h);
    return true;
  }
};

/// The SPFH of every surface point with a usable normal, and its neighbour lists (CSR: nb_off,
/// nb_all, nbd2_all) for the FPFH pass.
void surface_spfh(Neighbourhood& nbh, std::vector<double>& spfh, std::vector<char>& spfh_ok,
                  std::vector<std::uint32_t>& nb_off, std::vector<int>& nb_all, std::vector<float>& nbd2_all) {
  const std::size_t ns = nbh.sp.size();
  for (std::size_t k = 0; k < ns; ++k) {
    nb_off[k] = static_cast<std::uint32_t>(nb_all.size());
    if (!nbh.sn_ok[k]) continue;
    nbh.gather(nbh.sp[k], nbh.sn[k]);
    spfh_ok[k] = nbh.spfh(nbh.sp[k], nbh.sn[k], &spfh[k * kFpfhDim]) ? 1 : 0;
    nb_all.insert(nb_all.end(), nbh.nb.begin(), nbh.nb.end());
    for (double d : nbh.nbd2) nbd2_all.push_back(static_cast<float>(d));
  }
  nb_off[ns] = static_cast<std::uint32_t>(nb_all.size());
}

/// The 1/d^2-weighted sum of the neighbours' SPFHs, each block normalised to 100, into acc.
void weighted_neighbour_sum(const int* nbp, const float* dp, std::size_t cnt, const std::vector<double>& spfh,
                            const std::vector<char>& spfh_ok, double* acc) {
  std::fill_n(acc, kFpfhDim, 0.0);
  for (std::size_t t = 0; t < cnt; ++t) {
    const auto u = static_cast<std::size_t>(nbp[t]);
    if (!spfh_ok[u]) continue;
    const double w = 1.0 / static_cast<double>(dp[t]);
    const double* h = &spfh[u * kFpfhDim];
    for (int b = 0; b < kFpfhDim; ++b) acc[b] += w * h[b];
  }
  normalise_blocks(acc);
}

}  // namespace

FeatureSet compute_fpfh(const std::vector<Vec3>& points, const std::vector<Vec3>* reference_normals,
                        const FeatureConfig& cfg) {
  FeatureSet fs;
  if (std::string why = fpfh_input_reason(points, reference_normals, cfg); !why.empty()) {
    fs.reason = std::move(why);
    return fs;
  }
  Stopwatch sw;
  const std::vector<int> surf = grid_subsample(points, cfg.surface_spacing);
  const std::size_t ns = surf.size();
  std::vector<Vec3> sp(ns);
  for (std::size_t k = 0; k < ns; ++k) sp[k] = points[static_cast<std::size_t>(surf[k])];

  // Query points: the surface points or all points. surf_of_query[k] = surface index or -1.
  const bool all = cfg.points == FeaturePoints::All;
  const std::size_t nq = all ? points.size() : ns;
  std::vector<int> surf_of_query(nq, -1);
  if (all) {
    for (std::size_t k = 0; k < ns; ++k) surf_of_query[static_cast<std::size_t>(surf[k])] = static_cast<int>(k);
  } else {
    std::iota(surf_of_query.begin(), surf_of_query.end(), 0);
  }
  auto query_point = [&](std::size_t q) -> const Vec3& { return all ? points[q] : sp[q]; };
  auto query_input_index = [&](std::size_t q) -> int { return all ? static_cast<int>(q) : surf[q]; };

  // --- normals (PCA over surface neighbours within normal_radius) ---
  SpatialGrid grid_n;
  grid_n.build(sp, cfg.normal_radius);
  std::vector<Vec3> qn(nq, Vec3::Zero());
  std::vector<char> qn_ok(nq, 0);
  for (std::size_t q = 0; q < nq; ++q) {
    const Vec3& p = query_point(q);
    if (reference_normals && cfg.normals_from_reference) {
      const Vec3& r = (*reference_normals)[static_cast<std::size_t>(query_input_index(q))];
      if (r.allFinite() && r.norm() > 0.5) {
        qn[q] = r.normalized();
        qn_ok[q] = 1;
      }
      continue;
    }
    Vec3 n;
    if (!pca_normal(grid_n, sp, p, cfg.normal_radius, n)) continue;
    const int in = query_input_index(q);
    if (reference_normals) {
      const Vec3& r = (*reference_normals)[static_cast<std::size_t>(in)];
      if (n.dot(r) < 0) n = -n;
    } else if (n.dot(cfg.viewpoint - p) < 0) {
      n = -n;
    }
    qn[q] = n;
    qn_ok[q] = 1;
  }
  // Surface normals.
  std::vector<Vec3> sn;
  std::vector<char> sn_ok;
  surface_normals(all, surf, qn, qn_ok, sn, sn_ok);
  fs.normals_ms = sw.elapsed_ms();
  sw.reset();

  // --- SPFH of every surface point ---
  SpatialGrid grid_f;
  grid_f.build(sp, cfg.feature_radius / 2.0);
  const double rf = cfg.feature_radius;
  std::vector<double> spfh(ns * kFpfhDim, 0.0);
  std::vector<char> spfh_ok(ns, 0);
  std::vector<int> nb;
  std::vector<double> nbd2;
  std::vector<std::uint32_t> nb_off(ns + 1, 0);
  std::vector<int> nb_all;
  std::vector<float> nbd2_all;
  nb_all.reserve(ns * 64);
  nbd2_all.reserve(ns * 64);
  Neighbourhood nbh{grid_f, sp, sn, sn_ok, cfg, rf, nb, nbd2};
  surface_spfh(nbh, spfh, spfh_ok, nb_off, nb_all, nbd2_all);

  // --- FPFH of every query point: own SPFH + per-block-normalised 1/d^2-weighted sum of neighbours ---
  fs.indices.reserve(nq);
  fs.normals.reserve(nq);
  fs.data.reserve(nq * kFpfhDim);
  double own[kFpfhDim];
  double acc[kFpfhDim];
  for (std::size_t q = 0; q < nq; ++q) {
    if (!qn_ok[q]) continue;
    const Vec3& p = query_point(q);
    const int s = surf_of_query[q];
    const int* nbp;
    const float* dp;
    std::size_t cnt;
    std::vector<float> tmpd;
    if (s >= 0) {
      if (!spfh_ok[static_cast<std::size_t>(s)]) continue;
      const auto b = nb_off[static_cast<std::size_t>(s)], e = nb_off[static_cast<std::size_t>(s) + 1];
      nbp = nb_all.data() + b;
      dp = nbd2_all.data() + b;
      cnt = e - b;
      std::copy_n(&spfh[static_cast<std::size_t>(s) * kFpfhDim], kFpfhDim, own);
    } else {
      nbh.gather(p, qn[q]);
      std::fill_n(own, kFpfhDim, 0.0);
      if (!nbh.spfh(p, qn[q], own)) continue;
      tmpd.assign(nbd2.begin(), nbd2.end());
      nbp = nb.data();
      dp = tmpd.data();
      cnt = nb.size();
    }
    weighted_neighbour_sum(nbp, dp, cnt, spfh, spfh_ok, acc);
    fs.indices.push_back(query_input_index(q));
    fs.normals.push_back(qn[q]);
    for (int b = 0; b < kFpfhDim; ++b) fs.data.push_back(static_cast<float>(acc[b] + own[b]));
  }
  fs.fpfh_ms = sw.elapsed_ms();
  if (fs.indices.empty()) fs.reason = "no point has enough neighbours for a feature";
  return fs;
}

// ------------------------------------------------------------------------------------------------
// Matching

namespace {

struct FeatureAdaptor {
  const float* data = nullptr;
  std::size_t n = 0;
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return n; }
  [[nodiscard]] float kdtree_get_pt(std::size_t i, std::size_t d) const { return data[i * kFpfhDim + d]; }
  template <class BBOX>
  bool kdtree_get_bbox(BBOX&) const {
    return false;
  }
};
using FeatureTree =
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, FeatureAdaptor>, FeatureAdaptor, kFpfhDim,
                                        std::uint32_t>;

}  // namespace

struct FeatureMatcher::Impl {
  std::vector<float> data;
  std::vector<int> indices;
  FeatureAdaptor adaptor;
  std::unique_ptr<FeatureTree> tree;
};

FeatureMatcher::FeatureMatcher() = default;
FeatureMatcher::~FeatureMatcher() = default;
FeatureMatcher::FeatureMatcher(FeatureMatcher&&) noexcept = default;
FeatureMatcher& FeatureMatcher::operator=(FeatureMatcher&&) noexcept = default;

void FeatureMatcher::set_model(const FeatureSet& model) {
  impl_ = std::make_unique<Impl>();
  impl_->data = model.data;
  impl_->indices = model.indices;
  impl_->adaptor = {impl_->data.data(), impl_->indices.size()};
  if (!impl_->indices.empty())
    impl_->tree = std::make_unique<FeatureTree>(kFpfhDim, impl_->adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16));
}

bool FeatureMatcher::has_model() const { return impl_ && impl_->tree; }

MatchResult FeatureMatcher::match(const FeatureSet& camera, const MatchConfig& cfg, const std::vector<Vec3>* model_points,
                                  const std::vector<Vec3>* camera_points) const {
  MatchResult res;
  Stopwatch sw;
  if (!has_model() || camera.size() == 0) return res;
  const std::size_t nc = camera.size();
  const bool need_second = cfg.ratio < 1.0 || true;  // the ratio is also the cap's ranking score
  struct Cand {
    std::uint32_t m;
    float d1, d2;
  };
  std::vector<Cand> fwd(nc);
  const std::size_t k = std::min<std::size_t>(need_second ? 2 : 1, impl_->indices.size());
  for (std::size_t j = 0; j < nc; ++j) {
    std::uint32_t idx[2] = {0, 0};
    float d[2] = {0.f, std::numeric_limits<float>::infinity()};
    nanoflann::KNNResultSet<float, std::uint32_t> rs(k);
    rs.init(idx, d);
    impl_->tree->findNeighbors(rs, camera.row(j), nanoflann::SearchParams(32, cfg.kd_eps));
    fwd[j] = {idx[0], d[0], k > 1 ? d[1] : std::numeric_limits<float>::infinity()};
  }
  std::vector<char> keep(nc, 1);
  if (cfg.mutual) {
    FeatureAdaptor cam{camera.data.data(), nc};
    FeatureTree ctree(kFpfhDim, cam, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    // Reverse query once per distinct model feature hit.
    std::vector<std::pair<std::uint32_t, std::uint32_t>> back;  // (model row, best camera row)
    std::vector<std::uint32_t> rows(nc);
    for (std::size_t j = 0; j < nc; ++j) rows[j] = fwd[j].m;
    std::vector<std::uint32_t> uniq = rows;
    std::sort(uniq.begin(), uniq.end());
    uniq.erase(std::unique(uniq.begin(), uniq.end()), uniq.end());
    std::vector<std::uint32_t> best_cam(uniq.size());
    for (std::size_t u = 0; u < uniq.size(); ++u) {
      std::uint32_t idx = 0;
      float d = 0.f;
      nanoflann::KNNResultSet<float, std::uint32_t> rs(1);
      rs.init(&idx, &d);
      ctree.findNeighbors(rs, impl_->data.data() + static_cast<std::size_t>(uniq[u]) * kFpfhDim,
                          nanoflann::SearchParams(32, cfg.kd_eps));
      best_cam[u] = idx;
    }
    for (std::size_t j = 0; j < nc; ++j) {
      const auto it = std::lower_bound(uniq.begin(), uniq.end(), rows[j]);
      if (best_cam[static_cast<std::size_t>(it - uniq.begin())] != j) keep[j] = 0;
    }
  }
  std::vector<Correspondence> c;
  c.reserve(nc);
  for (std::size_t j = 0; j < nc; ++j) {
    if (!keep[j]) continue;
    const float r = fwd[j].d2 > 0.f && std::isfinite(fwd[j].d2) ? std::sqrt(fwd[j].d1 / fwd[j].d2) : 1.0f;
    if (cfg.ratio < 1.0 && r >= cfg.ratio) continue;
    c.push_back({impl_->indices[fwd[j].m], camera.indices[j], r});
  }
  if (cfg.tuple_test && model_points && camera_points && c.size() >= 3) {
    Rng rng(derive_seed(cfg.seed, 11));
    std::uniform_int_distribution<std::size_t> pick(0, c.size() - 1);
    std::vector<char> acc(c.size(), 0);
    std::size_t accepted = 0;
    const std::size_t trials = cfg.tuple_trials_per_corr * c.size();
    const double tau = cfg.tuple_scale;
    auto ok = [&](const Correspondence& a, const Correspondence& b) {
      const double lm = ((*model_points)[static_cast<std::size_t>(a.source)] - (*model_points)[static_cast<std::size_t>(b.source)]).norm();
      const double lc = ((*camera_points)[static_cast<std::size_t>(a.target)] - (*camera_points)[static_cast<std::size_t>(b.target)]).norm();
      return lm > 0 && lc > 0 && lc / lm > tau && lc / lm < 1.0 / tau;
    };
    for (std::size_t t = 0; t < trials && accepted < 1000; ++t) {
      const std::size_t a = pick(rng), b = pick(rng), d = pick(rng);
      if (a == b || b == d || a == d) continue;
      if (ok(c[a], c[b]) && ok(c[b], c[d]) && ok(c[a], c[d])) {
        acc[a] = acc[b] = acc[d] = 1;
        ++accepted;
      }
    }
    std::vector<Correspondence> kept;
    for (std::size_t i = 0; i < c.size(); ++i)
      if (acc[i]) kept.push_back(c[i]);
    c.swap(kept);
  }
  std::stable_sort(c.begin(), c.end(), [](const Correspondence& a, const Correspondence& b) { return a.score < b.score; });
  res.mutual_count = c.size();
  if (cfg.max_correspondences > 0 && c.size() > cfg.max_correspondences) c.resize(cfg.max_correspondences);
  res.correspondences = std::move(c);
  res.ms = sw.elapsed_ms();
  return res;
}

}  // namespace frdac::registration
