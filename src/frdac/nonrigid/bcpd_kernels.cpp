/// @file bcpd_kernels.cpp
/// BCPD's dense kernels on both paths (see bcpd_kernels.hpp). The AVX2 functions carry
/// FRDAC_TARGET_AVX2 and run only when simd::avx2().
#include "frdac/nonrigid/bcpd_kernels.hpp"

#include <cmath>
#include <vector>

#include "frdac/core/simd.hpp"

#if FRDAC_SIMD_X86
#include <immintrin.h>
#endif

namespace frdac::nonrigid::kernels {
namespace {

// ---- portable path -----------------------------------------------------------------------------

void weighted_gram_portable(const double* Q, std::size_t M, std::size_t K, const double* w, double* A) {
  std::vector<double> t(M);
  for (std::size_t i = 0; i < K; ++i) {
    const double* qi = Q + i * M;
    for (std::size_t m = 0; m < M; ++m) t[m] = w[m] * qi[m];
    for (std::size_t j = i; j < K; ++j) {
      const double* qj = Q + j * M;
      double s0 = 0, s1 = 0, s2 = 0, s3 = 0;  // four chains: no loop-carried latency bound
      std::size_t m = 0;
      for (; m + 4 <= M; m += 4) {
        s0 += t[m] * qj[m];
        s1 += t[m + 1] * qj[m + 1];
        s2 += t[m + 2] * qj[m + 2];
        s3 += t[m + 3] * qj[m + 3];
      }
      for (; m < M; ++m) s0 += t[m] * qj[m];
      A[i + j * K] = A[j + i * K] = (s0 + s1) + (s2 + s3);
    }
  }
}

// Forward substitution of `B` rows at once (rows m0 .. m0 + B - 1), L given row-major in Lr.
template <int B>
void forward_rows_portable(const double* Lr, const double* Q, std::size_t M, std::size_t K, std::size_t m0,
                           double* z, double* sig) {
  double acc[B] = {};
  for (std::size_t k = 0; k < K; ++k) {
    double v[B];
    for (int b = 0; b < B; ++b) v[b] = Q[k * M + m0 + static_cast<std::size_t>(b)];
    const double* lk = Lr + k * K;
    for (std::size_t j = 0; j < k; ++j)
      for (int b = 0; b < B; ++b) v[b] -= lk[j] * z[j * B + static_cast<std::size_t>(b)];
    for (int b = 0; b < B; ++b) {
      v[b] /= lk[k];
      z[k * B + static_cast<std::size_t>(b)] = v[b];
      acc[b] += v[b] * v[b];
    }
  }
  for (int b = 0; b < B; ++b) sig[m0 + static_cast<std::size_t>(b)] = acc[b];
}

void inverse_quadratic_diagonal_portable(const double* Lr, const double* Q, std::size_t M, std::size_t K,
                                         double* sig) {
  std::vector<double> z(K * 8);
  std::size_t m = 0;
  for (; m + 8 <= M; m += 8) forward_rows_portable<8>(Lr, Q, M, K, m, z.data(), sig);
  for (; m < M; ++m) forward_rows_portable<1>(Lr, Q, M, K, m, z.data(), sig);
}

void gaussian_field_portable(const double* nx, const double* ny, const double* nz, const double* wx,
                             const double* wy, const double* wz, std::size_t L, const double q[3], double inv_2b2,
                             double out[3]) {
  double sx = 0, sy = 0, sz = 0;
  for (std::size_t l = 0; l < L; ++l) {
    const double dx = nx[l] - q[0], dy = ny[l] - q[1], dz = nz[l] - q[2];
    const double g = std::exp(-inv_2b2 * (dx * dx + dy * dy + dz * dz));
    sx += g * wx[l];
    sy += g * wy[l];
    sz += g * wz[l];
  }
  out[0] = sx;
  out[1] = sy;
  out[2] = sz;
}

// ---- AVX2 + FMA path ---------------------------------------------------------------------------
#if FRDAC_SIMD_X86

FRDAC_TARGET_AVX2 inline double hsum(__m256d v) {
  const __m128d a = _mm_add_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd(v, 1));
  return _mm_cvtsd_f64(_mm_add_sd(a, _mm_unpackhi_pd(a, a)));
}

// exp(x): x = n ln2 + r with |r| <= ln2 / 2 (Cody-Waite: ln2 split in a high part exact in 32
// bits and a low part), e^r by its Taylor series to degree 13 (truncation < 1e-17 relative on
// that interval), times 2^n built in the exponent field. x < -708.39 gives 0 (no subnormals),
// x > 709 gives +inf (so that n <= 1023), NaN propagates through r.
FRDAC_TARGET_AVX2 inline __m256d exp4(__m256d x) {
  const __m256d lo = _mm256_set1_pd(-708.39), hi = _mm256_set1_pd(709.0);
  const __m256d under = _mm256_cmp_pd(x, lo, _CMP_LT_OQ);
  const __m256d over = _mm256_cmp_pd(x, hi, _CMP_GT_OQ);
  const __m256d xc = _mm256_min_pd(_mm256_max_pd(x, lo), hi);  // NaN: max/min return the 2nd operand
  const __m256d xs = _mm256_blendv_pd(xc, x, _mm256_cmp_pd(x, x, _CMP_UNORD_Q));
  const __m256d n = _mm256_round_pd(_mm256_mul_pd(xs, _mm256_set1_pd(1.4426950408889634)),
                                    _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256d r = _mm256_fnmadd_pd(n, _mm256_set1_pd(0.693145751953125), xs);
  r = _mm256_fnmadd_pd(n, _mm256_set1_pd(1.4286068203094172321e-6), r);
  // Horner, 1/13! .. 1/1!, 1
  static constexpr double kInvFact[14] = {1.0,
                                          1.0,
                                          1.0 / 2,
                                          1.0 / 6,
                                          1.0 / 24,
                                          1.0 / 120,
                                          1.0 / 720,
                                          1.0 / 5040,
                                          1.0 / 40320,
                                          1.0 / 362880,
                                          1.0 / 3628800,
                                          1.0 / 39916800,
                                          1.0 / 479001600,
                                          1.0 / 6227020800.0};
  __m256d p = _mm256_set1_pd(kInvFact[13]);
  for (int k = 12; k >= 0; --k) p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(kInvFact[k]));
  // 2^n for n in [-1022, 1023]: (n + 1023) << 52. At x = -708.39, n = -1022.
  const __m128i ni = _mm256_cvtpd_epi32(n);
  const __m256i e = _mm256_slli_epi64(_mm256_add_epi64(_mm256_cvtepi32_epi64(ni), _mm256_set1_epi64x(1023)), 52);
  __m256d y = _mm256_mul_pd(p, _mm256_castsi256_pd(e));
  y = _mm256_blendv_pd(y, _mm256_setzero_pd(), under);
  y = _mm256_blendv_pd(y, _mm256_set1_pd(HUGE_VAL), over);
  return y;
}

FRDAC_TARGET_AVX2 void exp_inplace_avx2(double* x, std::size_t n) {
  std::size_t i = 0;
  for (; i + 4 <= n; i += 4) _mm256_storeu_pd(x + i, exp4(_mm256_loadu_pd(x + i)));
  if (i < n) {
    alignas(32) double tail[4] = {0, 0, 0, 0};
    for (std::size_t k = i; k < n; ++k) tail[k - i] = x[k];
    _mm256_store_pd(tail, exp4(_mm256_load_pd(tail)));
    for (std::size_t k = i; k < n; ++k) x[k] = tail[k - i];
  }
}

FRDAC_TARGET_AVX2 void weighted_gram_avx2(const double* Q, std::size_t M, std::size_t K, const double* w,
                                          double* A) {
  std::vector<double> t(M);
  for (std::size_t i = 0; i < K; ++i) {
    const double* qi = Q + i * M;
    for (std::size_t m = 0; m < M; ++m) t[m] = w[m] * qi[m];
    std::size_t j = i;
    for (; j + 4 <= K; j += 4) {  // four columns per pass over t
      const double *q0 = Q + j * M, *q1 = q0 + M, *q2 = q1 + M, *q3 = q2 + M;
      __m256d a0 = _mm256_setzero_pd(), a1 = a0, a2 = a0, a3 = a0;
      std::size_t m = 0;
      for (; m + 4 <= M; m += 4) {
        const __m256d tv = _mm256_loadu_pd(t.data() + m);
        a0 = _mm256_fmadd_pd(tv, _mm256_loadu_pd(q0 + m), a0);
        a1 = _mm256_fmadd_pd(tv, _mm256_loadu_pd(q1 + m), a1);
        a2 = _mm256_fmadd_pd(tv, _mm256_loadu_pd(q2 + m), a2);
        a3 = _mm256_fmadd_pd(tv, _mm256_loadu_pd(q3 + m), a3);
      }
      double s[4] = {hsum(a0), hsum(a1), hsum(a2), hsum(a3)};
      for (; m < M; ++m) {
        s[0] += t[m] * q0[m];
        s[1] += t[m] * q1[m];
        s[2] += t[m] * q2[m];
        s[3] += t[m] * q3[m];
      }
      for (std::size_t c = 0; c < 4; ++c) A[i + (j + c) * K] = A[(j + c) + i * K] = s[c];
    }
    for (; j < K; ++j) {
      const double* qj = Q + j * M;
      __m256d a0 = _mm256_setzero_pd();
      std::size_t m = 0;
      for (; m + 4 <= M; m += 4) a0 = _mm256_fmadd_pd(_mm256_loadu_pd(t.data() + m), _mm256_loadu_pd(qj + m), a0);
      double s = hsum(a0);
      for (; m < M; ++m) s += t[m] * qj[m];
      A[i + j * K] = A[j + i * K] = s;
    }
  }
}

// 16 rows at once: four independent 4-row chains hide the FMA latency of the substitution.
FRDAC_TARGET_AVX2 void inverse_quadratic_diagonal_avx2(const double* Lr, const double* Q, std::size_t M,
                                                       std::size_t K, double* sig) {
  std::vector<double> z(16 * K);  // z[16 k + 4 b + lane]: row m + 4 b + lane of L^{-1} q, entry k
  std::size_t m = 0;
  for (; m + 16 <= M; m += 16) {
    __m256d acc[4] = {_mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd(), _mm256_setzero_pd()};
    for (std::size_t k = 0; k < K; ++k) {
      const double* qk = Q + k * M + m;
      __m256d v0 = _mm256_loadu_pd(qk), v1 = _mm256_loadu_pd(qk + 4), v2 = _mm256_loadu_pd(qk + 8),
              v3 = _mm256_loadu_pd(qk + 12);
      const double* lk = Lr + k * K;
      for (std::size_t j = 0; j < k; ++j) {
        const __m256d l = _mm256_set1_pd(lk[j]);
        const double* zj = z.data() + 16 * j;
        v0 = _mm256_fnmadd_pd(l, _mm256_loadu_pd(zj), v0);
        v1 = _mm256_fnmadd_pd(l, _mm256_loadu_pd(zj + 4), v1);
        v2 = _mm256_fnmadd_pd(l, _mm256_loadu_pd(zj + 8), v2);
        v3 = _mm256_fnmadd_pd(l, _mm256_loadu_pd(zj + 12), v3);
      }
      const __m256d d = _mm256_set1_pd(lk[k]);
      v0 = _mm256_div_pd(v0, d);
      v1 = _mm256_div_pd(v1, d);
      v2 = _mm256_div_pd(v2, d);
      v3 = _mm256_div_pd(v3, d);
      double* zk = z.data() + 16 * k;
      _mm256_storeu_pd(zk, v0);
      _mm256_storeu_pd(zk + 4, v1);
      _mm256_storeu_pd(zk + 8, v2);
      _mm256_storeu_pd(zk + 12, v3);
      acc[0] = _mm256_fmadd_pd(v0, v0, acc[0]);
      acc[1] = _mm256_fmadd_pd(v1, v1, acc[1]);
      acc[2] = _mm256_fmadd_pd(v2, v2, acc[2]);
      acc[3] = _mm256_fmadd_pd(v3, v3, acc[3]);
    }
    for (int b = 0; b < 4; ++b) _mm256_storeu_pd(sig + m + 4 * static_cast<std::size_t>(b), acc[b]);
  }
  if (m < M) {  // the last < 16 rows on the portable code (same formulas)
    std::vector<double> zs(K);
    for (; m < M; ++m) forward_rows_portable<1>(Lr, Q, M, K, m, zs.data(), sig);
  }
}

FRDAC_TARGET_AVX2 void gaussian_field_avx2(const double* nx, const double* ny, const double* nz, const double* wx,
                                           const double* wy, const double* wz, std::size_t L, const double q[3],
                                           double inv_2b2, double out[3]) {
  const __m256d qx = _mm256_set1_pd(q[0]), qy = _mm256_set1_pd(q[1]), qz = _mm256_set1_pd(q[2]);
  const __m256d k = _mm256_set1_pd(-inv_2b2);
  __m256d sx = _mm256_setzero_pd(), sy = sx, sz = sx;
  std::size_t l = 0;
  for (; l + 4 <= L; l += 4) {
    const __m256d dx = _mm256_sub_pd(_mm256_loadu_pd(nx + l), qx);
    const __m256d dy = _mm256_sub_pd(_mm256_loadu_pd(ny + l), qy);
    const __m256d dz = _mm256_sub_pd(_mm256_loadu_pd(nz + l), qz);
    const __m256d d2 = _mm256_fmadd_pd(dx, dx, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dz, dz)));
    const __m256d g = exp4(_mm256_mul_pd(k, d2));
    sx = _mm256_fmadd_pd(g, _mm256_loadu_pd(wx + l), sx);
    sy = _mm256_fmadd_pd(g, _mm256_loadu_pd(wy + l), sy);
    sz = _mm256_fmadd_pd(g, _mm256_loadu_pd(wz + l), sz);
  }
  double r[3] = {hsum(sx), hsum(sy), hsum(sz)};
  for (; l < L; ++l) {
    const double dx = nx[l] - q[0], dy = ny[l] - q[1], dz = nz[l] - q[2];
    const double g = std::exp(-inv_2b2 * (dx * dx + dy * dy + dz * dz));
    r[0] += g * wx[l];
    r[1] += g * wy[l];
    r[2] += g * wz[l];
  }
  out[0] = r[0];
  out[1] = r[1];
  out[2] = r[2];
}
#endif

}  // namespace

void weighted_gram(const double* Q, std::size_t M, std::size_t K, const double* w, double* A) {
#if FRDAC_SIMD_X86
  if (simd::avx2()) return weighted_gram_avx2(Q, M, K, w, A);
#endif
  weighted_gram_portable(Q, M, K, w, A);
}

void inverse_quadratic_diagonal(const double* L, const double* Q, std::size_t M, std::size_t K, double* sig) {
  std::vector<double> Lr(K * K);  // row-major copy: the substitution reads rows of L
  for (std::size_t r = 0; r < K; ++r)
    for (std::size_t c = 0; c <= r; ++c) Lr[r * K + c] = L[r + c * K];
#if FRDAC_SIMD_X86
  if (simd::avx2()) return inverse_quadratic_diagonal_avx2(Lr.data(), Q, M, K, sig);
#endif
  inverse_quadratic_diagonal_portable(Lr.data(), Q, M, K, sig);
}

void gaussian_field(const double* nx, const double* ny, const double* nz, const double* wx, const double* wy,
                    const double* wz, std::size_t L, const double q[3], double inv_2b2, double out[3]) {
#if FRDAC_SIMD_X86
  if (simd::avx2()) return gaussian_field_avx2(nx, ny, nz, wx, wy, wz, L, q, inv_2b2, out);
#endif
  gaussian_field_portable(nx, ny, nz, wx, wy, wz, L, q, inv_2b2, out);
}

void exp_inplace(double* x, std::size_t n) {
#if FRDAC_SIMD_X86
  if (simd::avx2()) return exp_inplace_avx2(x, n);
#endif
  for (std::size_t i = 0; i < n; ++i) x[i] = std::exp(x[i]);
}

}  // namespace frdac::nonrigid::kernels
