#include "frdac/experiment/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace frdac::experiment {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool all_finite(std::span<const double> x) {
  return std::all_of(x.begin(), x.end(), [](double v) { return std::isfinite(v); });
}

/// Continued fraction of I_x(a, b) (DLMF 8.17.22), evaluated with the modified Lentz method.
/// Converges fast for x < (a + 1) / (a + b + 2). Returns the value of 1 + d1/(1 + d2/(1 + ...)).
double beta_continued_fraction(double a, double b, double x) {
  constexpr double tiny = 1e-300;
  constexpr double eps = 1e-16;
  constexpr int max_terms = 200000;
  double f = 1.0;
  double c = f;
  double d = 0.0;
  for (int j = 1; j <= max_terms; ++j) {
    const int m = j / 2;
    double num = 0.0;
    if (j % 2 == 1) {  // d_{2m+1}
      num = -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0));
    } else {           // d_{2m}
      num = m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m));
    }
    d = 1.0 + num * d;
    if (std::fabs(d) < tiny) d = tiny;
    c = 1.0 + num / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = c * d;
    f *= delta;
    if (std::fabs(delta - 1.0) < eps) break;
  }
  return f;
}

/// I_x(a, b) with y = 1 - x supplied separately so that callers can pass it without cancellation.
double ibeta(double a, double b, double x, double y) {
  if (x <= 0.0) return 0.0;
  if (y <= 0.0) return 1.0;
  const double log_beta = std::lgamma(a) + std::lgamma(b) - std::lgamma(a + b);
  if (x < (a + 1.0) / (a + b + 2.0)) {
    const double front = std::exp(a * std::log(x) + b * std::log(y) - log_beta) / a;
    return front / beta_continued_fraction(a, b, x);
  }
  const double front = std::exp(b * std::log(y) + a * std::log(x) - log_beta) / b;
  return 1.0 - front / beta_continued_fraction(b, a, y);
}

TTestResult failed(TestStatus s, TTestResult r) {
  r.status = s;
  r.t = 0.0;
  r.df = 0.0;
  r.p = 1.0;
  return r;
}

}  // namespace

Description describe(std::span<const double> x) {
  Description d;
  std::vector<double> s;
  s.reserve(x.size());
  for (double v : x) {
    if (std::isfinite(v)) s.push_back(v); else ++d.n_non_finite;
  }
  d.n = s.size();
  if (s.empty()) return d;
  d.mean = mean(s);
  d.sd = sd(s);
  std::sort(s.begin(), s.end());
  d.min = s.front();
  d.max = s.back();
  d.median = quantile_sorted(s, 0.5);
  d.p25 = quantile_sorted(s, 0.25);
  d.p75 = quantile_sorted(s, 0.75);
  d.p95 = quantile_sorted(s, 0.95);
  d.p99 = quantile_sorted(s, 0.99);
  return d;
}

double regularized_incomplete_beta(double a, double b, double x) {
  if (!(a > 0.0) || !(b > 0.0) || !(x >= 0.0) || !(x <= 1.0) || !std::isfinite(a) || !std::isfinite(b)) {
    return kNaN;
  }
  return ibeta(a, b, x, 1.0 - x);
}

double student_t_two_sided_p(double t, double df) {
  if (!(df > 0.0) || std::isnan(t)) return 1.0;
  if (std::isinf(t)) return 0.0;
  if (std::isinf(df)) {  // normal limit
    return std::erfc(std::fabs(t) / std::sqrt(2.0));
  }
  const double t2 = t * t;
  const double x = df / (df + t2);
  const double y = t2 / (df + t2);  // 1 - x without cancellation
  const double p = ibeta(0.5 * df, 0.5, x, y);
  return std::clamp(p, 0.0, 1.0);
}

std::string_view to_string(TestStatus s) {
  switch (s) {
    case TestStatus::Ok: return "ok";
    case TestStatus::TooFewSamples: return "too_few_samples";
    case TestStatus::ZeroVariance: return "zero_variance";
    case TestStatus::NonFinite: return "non_finite";
    case TestStatus::SizeMismatch: return "size_mismatch";
  }
  return "unknown";
}

TTestResult welch_t_test(std::span<const double> a, std::span<const double> b) {
  TTestResult r;
  r.n1 = a.size();
  r.n2 = b.size();
  if (!all_finite(a) || !all_finite(b)) return failed(TestStatus::NonFinite, r);
  r.mean1 = mean(a);
  r.mean2 = mean(b);
  r.sd1 = sd(a);
  r.sd2 = sd(b);
  if (r.n1 < 2 || r.n2 < 2) return failed(TestStatus::TooFewSamples, r);
  const double v1 = variance(a) / static_cast<double>(r.n1);
  const double v2 = variance(b) / static_cast<double>(r.n2);
  const double se2 = v1 + v2;
  const double diff = r.mean1 - r.mean2;
  r.se = std::sqrt(se2);
  if (!(se2 > 0.0)) {
    r.status = TestStatus::ZeroVariance;
    r.df = static_cast<double>(r.n1 + r.n2 - 2);
    if (diff == 0.0) {
      r.t = 0.0;
      r.p = 1.0;
    } else {
      r.t = std::copysign(kInf, diff);
      r.p = 0.0;
    }
    return r;
  }
  r.t = diff / std::sqrt(se2);
  const double den = v1 * v1 / static_cast<double>(r.n1 - 1) + v2 * v2 / static_cast<double>(r.n2 - 1);
  r.df = se2 * se2 / den;
  r.p = student_t_two_sided_p(r.t, r.df);
  r.status = TestStatus::Ok;
  return r;
}

double student_t_critical(double df, double alpha) {
  if (!(df > 0.0) || !(alpha > 0.0 && alpha < 1.0)) return std::numeric_limits<double>::quiet_NaN();
  // p(t) decreases monotonically from 1 at t = 0: bracket, then bisect.
  double lo = 0.0, hi = 1.0;
  while (student_t_two_sided_p(hi, df) > alpha && hi < 1e12) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-10 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (student_t_two_sided_p(mid, df) > alpha ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

Interval mean_difference_ci(const TTestResult& r, double level) {
  const double diff = r.mean1 - r.mean2;
  if (r.status == TestStatus::ZeroVariance) return {diff, diff};
  if (r.status != TestStatus::Ok || !(level > 0.0 && level < 1.0))
    return {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  const double half = student_t_critical(r.df, 1.0 - level) * r.se;
  return {diff - half, diff + half};
}

std::string_view to_string(CheckStatus s) {
  switch (s) {
    case CheckStatus::Reproduced: return "reproduced";
    case CheckStatus::NotReproduced: return "not_reproduced";
    case CheckStatus::Contradicted: return "contradicted";
    case CheckStatus::Untestable: return "untestable";
  }
  return "untestable";
}

CheckStatus check_status(const TTestResult& r, int claimed_sign, double alpha) {
  if (r.status != TestStatus::Ok && r.status != TestStatus::ZeroVariance) return CheckStatus::Untestable;
  const double diff = r.mean1 - r.mean2;
  if (!(r.p < alpha) || diff == 0.0) return CheckStatus::NotReproduced;
  return (diff < 0.0) == (claimed_sign < 0) ? CheckStatus::Reproduced : CheckStatus::Contradicted;
}

TTestResult paired_t_test(std::span<const double> a, std::span<const double> b) {
  TTestResult r;
  r.n1 = a.size();
  r.n2 = b.size();
  if (a.size() != b.size()) return failed(TestStatus::SizeMismatch, r);
  if (!all_finite(a) || !all_finite(b)) return failed(TestStatus::NonFinite, r);
  r.mean1 = mean(a);
  r.mean2 = mean(b);
  if (a.size() < 2) return failed(TestStatus::TooFewSamples, r);
  std::vector<double> d(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
  const double md = mean(d);
  const double sdd = sd(d);
  r.sd1 = sdd;
  r.sd2 = 0.0;
  r.df = static_cast<double>(d.size() - 1);
  if (!(sdd > 0.0)) {
    r.status = TestStatus::ZeroVariance;
    r.t = md == 0.0 ? 0.0 : std::copysign(kInf, md);
    r.p = md == 0.0 ? 1.0 : 0.0;
    return r;
  }
  r.se = sdd / std::sqrt(static_cast<double>(d.size()));
  r.t = md / r.se;
  r.p = student_t_two_sided_p(r.t, r.df);
  r.status = TestStatus::Ok;
  return r;
}

std::string_view significance_label(double p) {
  if (!(p >= 0.0)) return "n/a";
  if (p < 0.005) return "p<<0.05";
  if (p < 0.05) return "p<0.05";
  return "n.s.";
}

}  // namespace frdac::experiment
