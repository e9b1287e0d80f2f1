#pragma once
/// @file statistics.hpp
/// Descriptive statistics and the two t-tests the paper's figures use (docs/experiment.md, "Statistics").
///
/// Contract:
///  - Inputs are spans of doubles; non-finite values are rejected (status, never NaN out), except
///    in `describe`, which skips them and counts them.
///  - SD is the sample standard deviation (divisor n - 1); percentiles interpolate linearly between
///    order statistics (position q * (n - 1), the default of numpy and R type 7).
///  - Two-sided p-values come from the regularised incomplete beta function, implemented here with
///    a modified-Lentz continued fraction (DLMF 8.17.22); accurate to ~1e-12 absolute for
///    df in [0.5, 1e7] (tested against textbook and SciPy values to 1e-6 or better).
///  - No function throws; results carry a `TestStatus` and every numeric field stays finite except
///    `t`, which is +/-infinity for two zero-variance samples with different means (p = 0).

#include <cstddef>
#include <span>
#include <string_view>

#include "frdac/core/stats.hpp"

namespace frdac::experiment {

/// Summary of a sample. For n == 0 every field is 0 and `n == 0` tells the caller.
struct Description {
  std::size_t n = 0;            ///< finite values used
  std::size_t n_non_finite = 0; ///< NaN / Inf values skipped
  double mean = 0.0;
  double sd = 0.0;              ///< sample SD (n - 1); 0 when n < 2
  double min = 0.0;
  double max = 0.0;
  double median = 0.0;
  double p25 = 0.0;
  double p75 = 0.0;
  double p95 = 0.0;
  double p99 = 0.0;
};

/// The shared descriptive statistics (core/stats.hpp: mean, sample SD, type-7 percentile).
using frdac::mean;
using frdac::median;
using frdac::percentile;
using frdac::sd;
using frdac::variance;
/// All of the above in one pass over a sorted copy; non-finite values are skipped and counted.
[[nodiscard]] Description describe(std::span<const double> x);

/// Regularised incomplete beta I_x(a, b) for a, b > 0, x in [0, 1]. Returns NaN for arguments
/// outside that domain (the only NaN-returning function here; the tests below never pass them).
[[nodiscard]] double regularized_incomplete_beta(double a, double b, double x);

/// Two-sided p-value of Student's t with `df` > 0 degrees of freedom: I_{df/(df+t^2)}(df/2, 1/2).
/// t = +/-inf gives 0; df <= 0 or NaN gives 1 (no evidence) -- callers check their status first.
[[nodiscard]] double student_t_two_sided_p(double t, double df);

enum class TestStatus {
  Ok,              ///< t, df, p computed normally
  TooFewSamples,   ///< a sample has n < 2 (paired: fewer than 2 pairs); t = 0, df = 0, p = 1
  ZeroVariance,    ///< the pooled standard error is 0: equal means -> t = 0, p = 1; else t = +/-inf, p = 0
  NonFinite,       ///< an input was NaN/Inf; t = 0, df = 0, p = 1
  SizeMismatch,    ///< paired test with samples of different length; t = 0, df = 0, p = 1
};
[[nodiscard]] std::string_view to_string(TestStatus s);

/// Result of a two-sample test, sample 1 minus sample 2.
struct TTestResult {
  TestStatus status = TestStatus::TooFewSamples;
  double t = 0.0;      ///< t statistic (sign: mean1 - mean2)
  double df = 0.0;     ///< degrees of freedom (Welch–Satterthwaite, or n - 1 for paired)
  double p = 1.0;      ///< two-sided p-value
  std::size_t n1 = 0, n2 = 0;
  double mean1 = 0.0, mean2 = 0.0;
  double sd1 = 0.0, sd2 = 0.0;  ///< sample SDs (paired: sd1 is the SD of the differences)
  double se = 0.0;              ///< standard error of the mean difference (0 unless Ok or ZeroVariance)
  [[nodiscard]] bool ok() const { return status == TestStatus::Ok; }
};

/// Welch's unequal-variance two-sample t-test:
/// t = (m1 - m2) / sqrt(s1^2/n1 + s2^2/n2),
/// df = (s1^2/n1 + s2^2/n2)^2 / ((s1^2/n1)^2/(n1-1) + (s2^2/n2)^2/(n2-1)).
[[nodiscard]] TTestResult welch_t_test(std::span<const double> a, std::span<const double> b);

/// Paired t-test on d_i = a_i - b_i: t = mean(d) / (sd(d)/sqrt(n)), df = n - 1.
[[nodiscard]] TTestResult paired_t_test(std::span<const double> a, std::span<const double> b);

/// Critical value t* with P(|T| > t*) = alpha for Student's t with `df` > 0 degrees of freedom
/// (bisection on student_t_two_sided_p to 1e-10 relative); NaN for df <= 0 or alpha outside (0, 1).
[[nodiscard]] double student_t_critical(double df, double alpha = 0.05);

/// Two-sided confidence interval of the mean difference (sample 1 - sample 2) of a test result:
/// diff +/- t*(df) se. {NaN, NaN} unless the status is Ok (ZeroVariance: the degenerate {diff, diff}).
struct Interval {
  double lo = 0.0, hi = 0.0;
};
[[nodiscard]] Interval mean_difference_ci(const TTestResult& r, double level = 0.95);

/// How a test result stands against a claimed direction of the difference (sample 1 - sample 2):
/// reproduced = p < alpha with the claimed sign; contradicted = p < alpha with the other sign;
/// not_reproduced = not significant; untestable = the test could not be run (too few samples, ...).
enum class CheckStatus { Reproduced, NotReproduced, Contradicted, Untestable };
[[nodiscard]] std::string_view to_string(CheckStatus s);
/// `claimed_sign`: -1 when the claim is "sample 1 < sample 2", +1 for "sample 1 > sample 2".
[[nodiscard]] CheckStatus check_status(const TTestResult& r, int claimed_sign, double alpha = 0.05);

/// The paper's notation (Fig. 6 caption): "p<<0.05" when p < 0.005, "p<0.05", else "n.s.".
[[nodiscard]] std::string_view significance_label(double p);

}  // namespace frdac::experiment
