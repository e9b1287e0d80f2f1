// The robust solver's pair kernels (pair_rows.hpp).
#include "frdac/registration/pair_rows.hpp"

#include <algorithm>
#include <cmath>

#if defined(__x86_64__) || defined(_M_X64)
#include <immintrin.h>
#endif

#include "frdac/core/simd.hpp"

namespace frdac::registration::detail {
namespace {

// Each kernel is compiled twice (baseline and AVX2 without FMA, so both round alike) and picked by
// simd::avx2().
struct PairCoords {
  const double *ax, *ay, *az, *bx, *by, *bz;
};
[[gnu::always_inline]] inline void pair_lengths_body(const PairCoords& c, std::size_t i, std::size_t n,
                                                     double* __restrict la, double* __restrict lb) {
  const double* __restrict ax = c.ax;
  const double* __restrict ay = c.ay;
  const double* __restrict az = c.az;
  const double* __restrict bx = c.bx;
  const double* __restrict by = c.by;
  const double* __restrict bz = c.bz;
  const double axi = ax[i], ayi = ay[i], azi = az[i], bxi = bx[i], byi = by[i], bzi = bz[i];
  for (std::size_t j = i + 1; j < n; ++j) {
    const double dx = ax[j] - axi, dy = ay[j] - ayi, dz = az[j] - azi;
    const double ex = bx[j] - bxi, ey = by[j] - byi, ez = bz[j] - bzi;
    la[j] = std::sqrt(dx * dx + (dy * dy + dz * dz));
    lb[j] = std::sqrt(ex * ex + (ey * ey + ez * ez));
  }
}
void pair_lengths_portable(const PairCoords& c, std::size_t i, std::size_t n, double* la, double* lb) {
  pair_lengths_body(c, i, n, la, lb);
}
/// Bits j - w0 of the word for columns [max(w0, i + 1), min(w0 + 64, n)): | lb_j - s la_j | <= bound.
[[gnu::always_inline]] inline std::uint64_t edge_word_body(const double* __restrict la, const double* __restrict lb,
                                                           std::size_t j0, std::size_t j1, std::size_t w0, double s,
                                                           double bound) {
  std::uint64_t word = 0;
  for (std::size_t j = j0; j < j1; ++j)
    word |= static_cast<std::uint64_t>(std::abs(lb[j] - s * la[j]) <= bound) << (j - w0);
  return word;
}
std::uint64_t edge_word_portable(const double* la, const double* lb, std::size_t j0, std::size_t j1, std::size_t w0,
                                 double s, double bound) {
  return edge_word_body(la, lb, j0, j1, w0, s, bound);
}
/// One pair's span on the scale grid (ScaleBins): the reference that the AVX2 kernel reproduces
/// operation by operation.
inline void bin_pair(double la, double lb, const ScaleBins& g, const BinningLog& ln, std::int32_t& first,
                     std::int32_t& end) {
  first = end = g.empty();
  if (la < 1e-9) return;
  const double inv = 1.0 / la;
  const double a = std::max((lb - g.pair_bound) * inv, g.lo), b = std::min((lb + g.pair_bound) * inv, g.hi);
  if (!(b >= a)) return;  // cannot be an inlier within the prior
  // Grid points k with a <= v_k <= b: k in [ceil(fa), floor(fb)]; fa, fb >= 0 up to rounding.
  const double fa = std::max((ln(a) - g.l0) * g.inv_step, 0.0), fb = (ln(b) - g.l0) * g.inv_step;
  if (!(fb >= 0.0)) return;
  // floor of a value in [0, bins] (no libm call on the baseline ISA, which has no roundsd)
  const auto ta = static_cast<double>(static_cast<std::int64_t>(fa));
  const auto tb = static_cast<double>(static_cast<std::int64_t>(fb));
  const double i0 = ta + (fa > ta ? 1.0 : 0.0);
  const auto bins = static_cast<double>(g.bins);
  if (tb < i0 || i0 >= bins) return;
  first = static_cast<std::int32_t>(i0);
  end = static_cast<std::int32_t>(std::min(tb + 1.0, bins));
}
void bin_row_portable(const double* la, const double* lb, std::size_t j0, std::size_t n, const ScaleBins& g,
                      const BinningLog& ln, std::int32_t* first, std::int32_t* end) {
  for (std::size_t j = j0; j < n; ++j) bin_pair(la[j], lb[j], g, ln, first[j], end[j]);
}
#if FRDAC_SIMD_X86
/// BinningLog on four lanes, operation by operation (no FMA): exponent and mantissa bits turned into
/// doubles exactly by the 2^52 trick, the table read by two gathers (any bits give an index in range).
[[gnu::target("avx2")]] inline __m256d binning_log_avx2(__m256d v, const double* t) {
  const __m256i u = _mm256_castpd_si256(v);
  const __m256i magic = _mm256_set1_epi64x(0x4330000000000000LL);  // the bits of 2^52
  const __m256d two52 = _mm256_set1_pd(0x1p52);
  const __m256i ebits = _mm256_and_si256(_mm256_srli_epi64(u, 52), _mm256_set1_epi64x(0x7ff));
  const __m256d e = _mm256_sub_pd(_mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(ebits, magic)), two52),
                                  _mm256_set1_pd(1023.0));
  const __m256i mant = _mm256_and_si256(u, _mm256_set1_epi64x((1LL << 52) - 1));
  const __m256i k = _mm256_srli_epi64(mant, 40);
  const __m256i low = _mm256_and_si256(mant, _mm256_set1_epi64x((1LL << 40) - 1));
  const __m256d f = _mm256_mul_pd(_mm256_sub_pd(_mm256_castsi256_pd(_mm256_or_si256(low, magic)), two52),
                                  _mm256_set1_pd(0x1p-40));
  const __m256d tk = _mm256_i64gather_pd(t, k, 8);
  const __m256d tk1 = _mm256_i64gather_pd(t + 1, k, 8);
  return _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(e, _mm256_set1_pd(0.69314718055994530942)), tk),
                       _mm256_mul_pd(f, _mm256_sub_pd(tk1, tk)));
}
/// bin_pair on four pairs at a time; the tail by bin_pair.
[[gnu::target("avx2")]] void bin_row_avx2(const double* la, const double* lb, std::size_t j0, std::size_t n,
                                          const ScaleBins& g, const BinningLog& ln, std::int32_t* first,
                                          std::int32_t* end) {
  const double* t = ln.table();
  const __m256d pb = _mm256_set1_pd(g.pair_bound), lo = _mm256_set1_pd(g.lo), hi = _mm256_set1_pd(g.hi);
  const __m256d l0 = _mm256_set1_pd(g.l0), inv_step = _mm256_set1_pd(g.inv_step);
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), min_len = _mm256_set1_pd(1e-9);
  const __m256d bins = _mm256_set1_pd(static_cast<double>(g.bins));
  const __m256d empty = _mm256_set1_pd(static_cast<double>(g.empty()));
  std::size_t j = j0;
  for (; j + 4 <= n; j += 4) {
    const __m256d a_len = _mm256_loadu_pd(la + j), b_len = _mm256_loadu_pd(lb + j);
    const __m256d inv = _mm256_div_pd(one, a_len);
    // max(x, lo) and min(x, hi) equal std::max / std::min on every lane that stays valid (no NaN).
    const __m256d a = _mm256_max_pd(_mm256_mul_pd(_mm256_sub_pd(b_len, pb), inv), lo);
    const __m256d b = _mm256_min_pd(_mm256_mul_pd(_mm256_add_pd(b_len, pb), inv), hi);
    __m256d ok = _mm256_and_pd(_mm256_cmp_pd(a_len, min_len, _CMP_GE_OQ), _mm256_cmp_pd(b, a, _CMP_GE_OQ));
    const __m256d fa = _mm256_max_pd(_mm256_mul_pd(_mm256_sub_pd(binning_log_avx2(a, t), l0), inv_step), zero);
    const __m256d fb = _mm256_mul_pd(_mm256_sub_pd(binning_log_avx2(b, t), l0), inv_step);
    ok = _mm256_and_pd(ok, _mm256_cmp_pd(fb, zero, _CMP_GE_OQ));
    const __m256d ta = _mm256_round_pd(fa, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
    const __m256d tb = _mm256_round_pd(fb, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
    const __m256d i0 = _mm256_add_pd(ta, _mm256_and_pd(_mm256_cmp_pd(fa, ta, _CMP_GT_OQ), one));
    ok = _mm256_and_pd(ok, _mm256_and_pd(_mm256_cmp_pd(tb, i0, _CMP_GE_OQ), _mm256_cmp_pd(i0, bins, _CMP_LT_OQ)));
    const __m256d e = _mm256_min_pd(_mm256_add_pd(tb, one), bins);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(first + j), _mm256_cvttpd_epi32(_mm256_blendv_pd(empty, i0, ok)));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(end + j), _mm256_cvttpd_epi32(_mm256_blendv_pd(empty, e, ok)));
  }
  bin_row_portable(la, lb, j, n, g, ln, first, end);
}
[[gnu::target("avx2")]] void pair_lengths_avx2(const PairCoords& c, std::size_t i, std::size_t n, double* la,
                                               double* lb) {
  pair_lengths_body(c, i, n, la, lb);
}
[[gnu::target("avx2")]] std::uint64_t edge_word_avx2(const double* la, const double* lb, std::size_t j0,
                                                     std::size_t j1, std::size_t w0, double s, double bound) {
  return edge_word_body(la, lb, j0, j1, w0, s, bound);
}
#endif

/// Row-by-row pair lengths of (a, b) (see pair_lengths_body).
}  // namespace

PairRows::PairRows(const std::vector<Vec3>& a, const std::vector<Vec3>& b) : n_(a.size()), avx2_(simd::avx2()) {
  for (auto* v : {&ax_, &ay_, &az_, &bx_, &by_, &bz_, &la_, &lb_}) v->resize(n_);
  for (std::size_t k = 0; k < n_; ++k) {
    ax_[k] = a[k].x(), ay_[k] = a[k].y(), az_[k] = a[k].z();
    bx_[k] = b[k].x(), by_[k] = b[k].y(), bz_[k] = b[k].z();
  }
}

void PairRows::row(std::size_t i) {
  const PairCoords c{ax_.data(), ay_.data(), az_.data(), bx_.data(), by_.data(), bz_.data()};
#if FRDAC_SIMD_X86
  if (avx2_) return pair_lengths_avx2(c, i, n_, la_.data(), lb_.data());
#endif
  pair_lengths_portable(c, i, n_, la_.data(), lb_.data());
}

std::uint64_t PairRows::edge_word(std::size_t i, std::size_t w0, double s, double bound) const {
  const std::size_t j0 = std::max(w0, i + 1), j1 = std::min(w0 + 64, n_);
#if FRDAC_SIMD_X86
  if (avx2_) return edge_word_avx2(la_.data(), lb_.data(), j0, j1, w0, s, bound);
#endif
  return edge_word_portable(la_.data(), lb_.data(), j0, j1, w0, s, bound);
}

void PairRows::bin_row(std::size_t i, const ScaleBins& g, const BinningLog& ln, std::int32_t* first,
                       std::int32_t* end) const {
#if FRDAC_SIMD_X86
  if (avx2_) return bin_row_avx2(la_.data(), lb_.data(), i + 1, n_, g, ln, first, end);
#endif
  bin_row_portable(la_.data(), lb_.data(), i + 1, n_, g, ln, first, end);
}

BinningLog::BinningLog() : t_(kSize + 1) {
  for (std::size_t k = 0; k <= kSize; ++k) t_[k] = std::log1p(static_cast<double>(k) / kSize);
}

}  // namespace frdac::registration::detail
