#pragma once
/// @file pair_rows.hpp
/// Internal to the robust solver (robust_solver.cpp): the pair lengths of the correspondence set row
/// by row, their edge bits at a scale, and a logarithm for binning. Why a file: the pair loops are
/// the solver's hot path and are compiled for two instruction sets (core/simd.hpp).
///
/// Contract: PairRows::row(i) fills la[j] = |a_j - a_i| and lb[j] = |b_j - b_i| for j in (i, n) as
/// sqrt(x^2 + (y^2 + z^2)), the same on both paths (AVX2 without FMA); Eigen's Vec3::norm() sums
/// (x^2 + y^2) + z^2, so a length may differ from it in the last bit;
/// edge_word gives bit j - w0 = (| lb_j - s la_j | <= bound) for the word at column w0; bin_row gives
/// each pair's span on the histogram vote's scale grid (ScaleBins), bit-identical on both paths.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "frdac/core/types.hpp"

namespace frdac::registration::detail {

class BinningLog;

/// The histogram vote's scale grid: points v_k = exp(l0 + k step), k in [0, bins), inside the prior
/// [lo, hi]; a pair (la, lb) spans the grid points in its scale interval
/// [(lb - pair_bound) / la, (lb + pair_bound) / la] clipped to the prior.
struct ScaleBins {
  double pair_bound = 0.0, lo = 0.0, hi = 0.0, l0 = 0.0, inv_step = 0.0;
  std::int32_t bins = 0;
  /// The first and end of a pair that spans no grid point (or has la < 1e-9): bins + 1.
  [[nodiscard]] std::int32_t empty() const { return bins + 1; }
};

/// Row-by-row pair lengths of (a, b).
class PairRows {
 public:
  PairRows(const std::vector<Vec3>& a, const std::vector<Vec3>& b);
  /// Fills la(), lb() for j in (i, n); entries <= i are stale.
  void row(std::size_t i);
  /// The edge bits of word w0 / 64 of row i at scale s (after row(i)).
  [[nodiscard]] std::uint64_t edge_word(std::size_t i, std::size_t w0, double s, double bound) const;
  /// After row(i), for j in (i, n): pair (i, j) spans grid points [first[j], end[j]) of `g`, with
  /// first < end <= bins; a pair that spans none gets first = end = g.empty(). Bin ends use `ln`.
  void bin_row(std::size_t i, const ScaleBins& g, const BinningLog& ln, std::int32_t* first,
               std::int32_t* end) const;
  [[nodiscard]] const double* la() const { return la_.data(); }
  [[nodiscard]] const double* lb() const { return lb_.data(); }

 private:
  std::size_t n_;
  [[maybe_unused]] bool avx2_;  // read only on x86-64
  std::vector<double> ax_, ay_, az_, bx_, by_, bz_, la_, lb_;
};

/// ln v for a positive normal v, to 1e-8 absolute: the histogram vote's bin index only (no libm
/// call per pair). v = m 2^e, m in [1, 2); ln m interpolated in a table of ln(1 + k / 4096).
class BinningLog {
 public:
  BinningLog();
  [[nodiscard]] double operator()(double v) const {
    const auto u = std::bit_cast<std::uint64_t>(v);
    const int e = static_cast<int>((u >> 52) & 0x7ff) - 1023;
    const std::uint64_t mant = u & ((std::uint64_t{1} << 52) - 1);
    const auto k = static_cast<std::size_t>(mant >> 40);
    const double f = static_cast<double>(mant & ((std::uint64_t{1} << 40) - 1)) * 0x1p-40;
    return static_cast<double>(e) * 0.69314718055994530942 + t_[k] + f * (t_[k + 1] - t_[k]);
  }
  /// ln(1 + k / 4096) for k in [0, 4096].
  [[nodiscard]] const double* table() const { return t_.data(); }

 private:
  static constexpr std::size_t kSize = 4096;
  std::vector<double> t_;
};

}  // namespace frdac::registration::detail
