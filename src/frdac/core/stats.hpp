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

}  // namespace frdac
