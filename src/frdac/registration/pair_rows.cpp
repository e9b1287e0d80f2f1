// The robust solver's pair kernels (pair_rows.hpp).
#include "frdac/registration/pair_rows.hpp"

#include <algorithm>
#include <cmath>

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
#if FRDAC_SIMD_X86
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

BinningLog::BinningLog() : t_(kSize + 1) {
  for (std::size_t k = 0; k <= kSize; ++k) t_[k] = std::log1p(static_cast<double>(k) / kSize);
}

}  // namespace frdac::registration::detail
