// Statistics against textbook values and SciPy references.
//
// Textbook: Student's (1908) sleep data (Cushny & Peebles), as in R's `sleep` data set:
//   t.test(extra ~ group, data = sleep)                -> t = -1.8608, df = 17.776, p = 0.07939
//   t.test(extra ~ group, data = sleep, paired = TRUE) -> t = -4.0621, df = 9,      p = 0.002833
// More digits and the other references were computed once with Debian's python3-scipy 1.10.1
// (scipy.stats.ttest_ind(equal_var=False), ttest_rel, 2*t.sf(|t|, df), scipy.special.betainc).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "frdac/core/stats.hpp"
#include "frdac/experiment/statistics.hpp"

namespace fe = frdac::experiment;

namespace {

const std::vector<double> kSleep1{0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0};
const std::vector<double> kSleep2{1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4};

}  // namespace

TEST(Statistics, DescriptiveMatchesNumpy) {
  const std::vector<double> x{3, 1, 4, 1, 5, 9, 2, 6};
  EXPECT_DOUBLE_EQ(fe::mean(x), 31.0 / 8.0);
  // sample variance: sum (x - 3.875)^2 / 7 = 52.875 / 7
  EXPECT_NEAR(fe::variance(x), 52.875 / 7.0, 1e-12);
  EXPECT_NEAR(fe::percentile(x, 0.25), 1.75, 1e-12);  // numpy.percentile (linear)
  EXPECT_NEAR(fe::median(x), 3.5, 1e-12);
  EXPECT_NEAR(fe::percentile(x, 0.75), 5.25, 1e-12);
  EXPECT_NEAR(fe::percentile(x, 0.99), 8.79, 1e-12);
  const auto d = fe::describe(x);
  EXPECT_EQ(d.n, 8u);
  EXPECT_EQ(d.min, 1.0);
  EXPECT_EQ(d.max, 9.0);
  EXPECT_NEAR(d.p99, 8.79, 1e-12);
  EXPECT_NEAR(d.sd, std::sqrt(52.875 / 7.0), 1e-12);
}

TEST(Statistics, LineFitMatchesHandComputation) {
  // Hand-computed: slope = sxy / sxx = 9.7 / 5, intercept = 5 - 1.94 * 2.5, r2 = 1 - 0.082 / 18.9.
  const std::vector<double> x{1, 2, 3, 4}, y{2.1, 3.9, 6.2, 7.8};
  const frdac::LineFit f = frdac::fit_line(x, y);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.slope, 1.94, 1e-12);
  EXPECT_NEAR(f.intercept, 0.15, 1e-12);
  EXPECT_NEAR(f.r2, 1.0 - 0.082 / 18.9, 1e-12);
  const std::vector<double> one{1.0}, same{2, 2, 2}, three{1, 2, 3};
  EXPECT_FALSE(frdac::fit_line(one, one).ok);
  EXPECT_FALSE(frdac::fit_line(same, three).ok);  // no spread in x
  EXPECT_FALSE(frdac::fit_line(three, x).ok);     // sizes differ
  const frdac::LineFit flat = frdac::fit_line(three, same);
  EXPECT_TRUE(flat.ok);
  EXPECT_EQ(flat.slope, 0.0);
  EXPECT_EQ(flat.r2, 1.0);
}

TEST(Statistics, DescribeSkipsNonFiniteAndHandlesEmpty) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> x{1.0, nan, 3.0, std::numeric_limits<double>::infinity()};
  const auto d = fe::describe(x);
  EXPECT_EQ(d.n, 2u);
  EXPECT_EQ(d.n_non_finite, 2u);
  EXPECT_DOUBLE_EQ(d.mean, 2.0);
  const auto e = fe::describe(std::vector<double>{});
  EXPECT_EQ(e.n, 0u);
  EXPECT_EQ(e.mean, 0.0);
  EXPECT_EQ(fe::sd(std::vector<double>{5.0}), 0.0);
}

TEST(Statistics, IncompleteBetaMatchesScipy) {
  struct Case { double a, b, x, expected; };
  const Case cases[] = {
      {0.5, 0.5, 0.3, 0.3690101195655454},   {2, 3, 0.4, 0.5248},
      {5, 0.5, 0.9, 0.316642915020012},      {100, 0.5, 0.99, 0.15677586542443941},
      {0.5, 5, 0.01, 0.24284189089843752},   {10, 10, 0.5, 0.5},
      {2000, 0.5, 0.999, 0.04545975843786246},
  };
  for (const auto& c : cases) {
    EXPECT_NEAR(fe::regularized_incomplete_beta(c.a, c.b, c.x), c.expected, 1e-10)
        << "a=" << c.a << " b=" << c.b << " x=" << c.x;
  }
  EXPECT_EQ(fe::regularized_incomplete_beta(2, 3, 0.0), 0.0);
  EXPECT_EQ(fe::regularized_incomplete_beta(2, 3, 1.0), 1.0);
  EXPECT_TRUE(std::isnan(fe::regularized_incomplete_beta(-1, 3, 0.5)));
}

TEST(Statistics, StudentTTwoSidedPMatchesScipy) {
  struct Case { double t, df, p; };
  const Case cases[] = {
      {2.0, 5, 0.10193947882985828},     {0.5, 1, 0.7048327646991336},
      {3.0, 2.5, 0.07257609554903183},   {1.96, 1e6, 0.04999606758526978},
      {10.0, 3, 0.0021283990584141494},  {0.0, 7, 1.0},
      {-2.5, 30.7, 0.017977441859362998}, {0.01, 100, 0.9920412102344285},
  };
  for (const auto& c : cases) {
    EXPECT_NEAR(fe::student_t_two_sided_p(c.t, c.df), c.p, 1e-9) << "t=" << c.t << " df=" << c.df;
  }
  // Tiny p: relative accuracy.
  const double tiny = fe::student_t_two_sided_p(25.0, 4000.0);
  EXPECT_NEAR(tiny / 2.6997000688688705e-128, 1.0, 1e-6);
  EXPECT_EQ(fe::student_t_two_sided_p(std::numeric_limits<double>::infinity(), 3), 0.0);
  EXPECT_EQ(fe::student_t_two_sided_p(1.0, 0.0), 1.0);
}

TEST(Statistics, WelchSleepDataMatchesTextbook) {
  const auto r = fe::welch_t_test(kSleep1, kSleep2);
  ASSERT_TRUE(r.ok()) << fe::to_string(r.status);
  EXPECT_NEAR(r.t, -1.8608134674868526, 1e-9);
  EXPECT_NEAR(r.df, 17.776473516178495, 1e-9);
  EXPECT_NEAR(r.p, 0.07939414018735823, 1e-9);
  EXPECT_NEAR(r.t, -1.8608, 5e-5);  // as printed by R
  EXPECT_NEAR(r.df, 17.776, 5e-4);
  EXPECT_NEAR(r.p, 0.07939, 5e-6);
  EXPECT_EQ(r.n1, 10u);
  EXPECT_NEAR(r.mean1, 0.75, 1e-12);
  EXPECT_NEAR(r.mean2, 2.33, 1e-12);
  // Swapping the samples flips t and keeps df, p.
  const auto s = fe::welch_t_test(kSleep2, kSleep1);
  EXPECT_NEAR(s.t, -r.t, 1e-12);
  EXPECT_NEAR(s.p, r.p, 1e-12);
}

TEST(Statistics, PairedSleepDataMatchesTextbook) {
  const auto r = fe::paired_t_test(kSleep1, kSleep2);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.t, -4.062127683382037, 1e-9);
  EXPECT_EQ(r.df, 9.0);
  EXPECT_NEAR(r.p, 0.00283289019738427, 1e-9);
  EXPECT_EQ(fe::significance_label(r.p), "p<<0.05");
}

TEST(Statistics, WelchLargeSamplesMatchScipy) {
  // The per-tick single-trial test of the static scenario works on thousands of samples.
  std::vector<double> a(2000), b(2000);
  for (int i = 0; i < 2000; ++i) {
    a[static_cast<std::size_t>(i)] = 0.010 + 0.002 * std::sin(0.37 * i);
    b[static_cast<std::size_t>(i)] = 0.0102 + 0.003 * std::cos(0.11 * i);
  }
  const auto r = fe::welch_t_test(a, b);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.t, -3.47991030363858, 1e-7);
  EXPECT_NEAR(r.p, 0.0005077373539350332, 1e-9);
}

TEST(Statistics, WelchOneZeroVarianceSampleUsesOtherDf) {
  const std::vector<double> x{1, 2, 3, 4, 5};
  const std::vector<double> y{2, 2, 2, 2, 2};
  const auto r = fe::welch_t_test(x, y);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.t, 1.414213562373095, 1e-12);
  EXPECT_NEAR(r.df, 4.0, 1e-12);  // all variance from x: df = n1 - 1
  EXPECT_NEAR(r.p, 0.23019964108049873, 1e-9);
}

TEST(Statistics, EdgeCasesCarryStatusNotNaN) {
  const std::vector<double> one{1.0};
  const std::vector<double> three{1.0, 2.0, 3.0};
  auto r = fe::welch_t_test(one, three);
  EXPECT_EQ(r.status, fe::TestStatus::TooFewSamples);
  EXPECT_EQ(r.p, 1.0);
  EXPECT_EQ(r.t, 0.0);
  EXPECT_FALSE(std::isnan(r.df));

  r = fe::welch_t_test(std::vector<double>{}, std::vector<double>{});
  EXPECT_EQ(r.status, fe::TestStatus::TooFewSamples);

  const std::vector<double> c1{2.0, 2.0, 2.0};
  const std::vector<double> c2{2.0, 2.0};
  r = fe::welch_t_test(c1, c2);
  EXPECT_EQ(r.status, fe::TestStatus::ZeroVariance);
  EXPECT_EQ(r.t, 0.0);
  EXPECT_EQ(r.p, 1.0);
  EXPECT_EQ(r.df, 3.0);

  const std::vector<double> c3{5.0, 5.0};
  r = fe::welch_t_test(c1, c3);
  EXPECT_EQ(r.status, fe::TestStatus::ZeroVariance);
  EXPECT_TRUE(std::isinf(r.t) && r.t < 0.0);
  EXPECT_EQ(r.p, 0.0);

  const std::vector<double> bad{1.0, std::numeric_limits<double>::quiet_NaN(), 2.0};
  r = fe::welch_t_test(bad, three);
  EXPECT_EQ(r.status, fe::TestStatus::NonFinite);
  EXPECT_EQ(r.p, 1.0);

  r = fe::paired_t_test(three, std::vector<double>{1.0, 2.0});
  EXPECT_EQ(r.status, fe::TestStatus::SizeMismatch);
  r = fe::paired_t_test(three, three);
  EXPECT_EQ(r.status, fe::TestStatus::ZeroVariance);
  EXPECT_EQ(r.p, 1.0);
  r = fe::paired_t_test(one, one);
  EXPECT_EQ(r.status, fe::TestStatus::TooFewSamples);
}

TEST(Statistics, SignificanceLabelsFollowThePaper) {
  EXPECT_EQ(fe::significance_label(0.004), "p<<0.05");
  EXPECT_EQ(fe::significance_label(0.005), "p<0.05");
  EXPECT_EQ(fe::significance_label(0.049), "p<0.05");
  EXPECT_EQ(fe::significance_label(0.05), "n.s.");
  EXPECT_EQ(fe::significance_label(std::numeric_limits<double>::quiet_NaN()), "n/a");
}

TEST(Statistics, CriticalValuesIntervalsAndCheckStatus) {
  // Student t critical values (two-sided 5 %), textbook tables / scipy.stats.t.ppf(0.975, df).
  EXPECT_NEAR(fe::student_t_critical(1.0), 12.706204736, 1e-6);
  EXPECT_NEAR(fe::student_t_critical(10.0), 2.228138852, 1e-8);
  EXPECT_NEAR(fe::student_t_critical(30.0), 2.042272456, 1e-8);
  EXPECT_NEAR(fe::student_t_critical(1e7), 1.959964, 1e-5);
  EXPECT_NEAR(fe::student_t_critical(10.0, 0.01), 3.169272667, 1e-7);
  EXPECT_TRUE(std::isnan(fe::student_t_critical(0.0)));
  EXPECT_TRUE(std::isnan(fe::student_t_critical(5.0, 1.5)));
  // The interval is diff +/- t* se, and excludes 0 exactly when p < 0.05.
  const std::vector<double> a{1.0, 1.2, 0.9, 1.1, 1.0}, b{1.5, 1.6, 1.4, 1.7, 1.5};
  const auto r = fe::welch_t_test(a, b);
  ASSERT_TRUE(r.ok());
  const auto ci = fe::mean_difference_ci(r);
  const double half = fe::student_t_critical(r.df) * r.se;
  EXPECT_NEAR(ci.lo, r.mean1 - r.mean2 - half, 1e-12);
  EXPECT_NEAR(ci.hi, r.mean1 - r.mean2 + half, 1e-12);
  EXPECT_LT(ci.hi, 0.0);
  EXPECT_LT(r.p, 0.05);
  // The claim "a < b" is reproduced, "a > b" contradicted; noise alone is not reproduced.
  EXPECT_EQ(fe::check_status(r, -1), fe::CheckStatus::Reproduced);
  EXPECT_EQ(fe::check_status(r, +1), fe::CheckStatus::Contradicted);
  const std::vector<double> c{1.0, 1.3, 0.8, 1.2, 1.05};
  const auto n = fe::welch_t_test(a, c);
  EXPECT_GE(n.p, 0.05);
  EXPECT_EQ(fe::check_status(n, -1), fe::CheckStatus::NotReproduced);
  const auto nci = fe::mean_difference_ci(n);
  EXPECT_LT(nci.lo, 0.0);
  EXPECT_GT(nci.hi, 0.0);
  const std::vector<double> one{1.0};
  const auto u = fe::welch_t_test(one, b);
  EXPECT_EQ(fe::check_status(u, -1), fe::CheckStatus::Untestable);
  EXPECT_TRUE(std::isnan(fe::mean_difference_ci(u).lo));
  EXPECT_EQ(fe::to_string(fe::CheckStatus::NotReproduced), "not_reproduced");
  // The paired test has a standard error too.
  const auto pr = fe::paired_t_test(a, b);
  ASSERT_TRUE(pr.ok());
  EXPECT_GT(pr.se, 0.0);
  EXPECT_NEAR(pr.t, (pr.mean1 - pr.mean2) / pr.se, 1e-9);
}
