#pragma once
/// @file stats.hpp
/// The descriptive statistics every harness shares (study metrics, benchmarks, the real-time loop's
/// report): one definition of the mean, the sample SD and the percentile, so that a median means
/// the same number in every file and table.
///
/// Contract: percentiles interpolate linearly between order statistics (position q * (n - 1), q
/// clamped to [0, 1]: numpy's and R's default, type 7); an empty sample gives 0 (callers that need
/// to tell report n). SD is the sample SD (divisor n - 1), 0 when n < 2. Inputs are not checked for
/// NaN (the study's `describe` skips them, experiment/statistics.hpp). Nothing throws.

#include <span>
#include <vector>

namespace frdac {

/// Arithmetic mean; 0 for an empty span.
[[nodiscard]] double mean(std::span<const double> x);
/// Sample variance (divisor n - 1); 0 when n < 2.
[[nodiscard]] double variance(std::span<const double> x);
/// Sample standard deviation (divisor n - 1); 0 when n < 2.
[[nodiscard]] double sd(std::span<const double> x);
/// q-quantile of an already sorted sample (type 7, see above).
[[nodiscard]] double quantile_sorted(std::span<const double> sorted, double q);
/// q-quantile, q in [0, 1]: copies and sorts, O(n log n); not for per-tick use.
[[nodiscard]] double percentile(std::span<const double> x, double q);
/// Median (= percentile 0.5).
[[nodiscard]] double median(std::span<const double> x);

/// Least-squares line y = intercept + slope x, and its coefficient of determination r2 (1 when y
/// is constant and fitted exactly). `ok` is false (all fields 0) for fewer than 2 points, sizes that
/// differ, or x without spread.
struct LineFit {
  double intercept = 0.0, slope = 0.0, r2 = 0.0;
  bool ok = false;
};
[[nodiscard]] LineFit fit_line(std::span<const double> x, std::span<const double> y);

}  // namespace frdac
