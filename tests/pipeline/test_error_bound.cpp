// The online error bound's terms on constructed cases (pipeline/error_bound.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "frdac/pipeline/error_bound.hpp"

using namespace frdac;
using namespace frdac::pipeline;

TEST(ErrorBound, CalibrationTreFollowsTheFiducialFormula) {
  // Eight fiducials at the corners of a cube of half-edge a: every principal axis has f^2 = 2 a^2,
  // so TRE^2(p) = FRE^2 / (N - 2) (1 + (1/3) sum_k d_k^2 / (2 a^2)) (Fitzpatrick, West & Maurer 1998).
  const double a = 0.02, fre = 0.0015;
  std::vector<Vec3> f;
  for (int i = 0; i < 8; ++i) f.emplace_back((i & 1 ? a : -a), (i & 2 ? a : -a), (i & 4 ? a : -a));
  const Vec3 c(0.1, -0.05, 0.2);
  for (auto& p : f) p += c;
  const CalibrationTre tre(f, fre);
  ASSERT_TRUE(tre.available());
  const double at_centroid = fre / std::sqrt(6.0);
  EXPECT_NEAR(tre.tre(c, -1.0), at_centroid, 1e-12);
  // 50 mm off along x: d_x = 0, d_y = d_z = 50 mm.
  const double d = 0.05;
  const double expected = std::sqrt(fre * fre / 6.0 * (1.0 + (2.0 * d * d / (2.0 * a * a)) / 3.0));
  EXPECT_NEAR(tre.tre(c + Vec3(d, 0, 0), -1.0), expected, 1e-12);
  // A known calibration perturbation (the fiducial residual doubles) doubles the term everywhere.
  const CalibrationTre worse(f, 2.0 * fre);
  EXPECT_NEAR(worse.tre(c + Vec3(0.03, 0.01, -0.02), -1.0), 2.0 * tre.tre(c + Vec3(0.03, 0.01, -0.02), -1.0), 1e-12);
  // ... and raises the bound by the propagated amount.
  ErrorBoundTerms t;
  t.robot = 0.001;
  t.calibration = tre.tre(c, -1.0) / std::sqrt(3.0);
  const double m1 = combine(t, 3.0);
  t.calibration *= 2.0;
  const double m2 = combine(t, 3.0);
  EXPECT_NEAR(m2, 3.0 * std::sqrt(0.001 * 0.001 + 4.0 * at_centroid * at_centroid / 3.0), 1e-12);
  EXPECT_GT(m2, m1);
  // Too few, collinear or non-finite fiducials: no field, the fallback.
  EXPECT_FALSE(CalibrationTre(std::vector<Vec3>(f.begin(), f.begin() + 3), fre).available());
  std::vector<Vec3> line{{0, 0, 0}, {0.01, 0, 0}, {0.02, 0, 0}, {0.03, 0, 0}, {0.04, 0, 0}};
  EXPECT_FALSE(CalibrationTre(line, fre).available());
  EXPECT_EQ(CalibrationTre(line, fre).tre(c, 0.0042), 0.0042);
  EXPECT_FALSE(CalibrationTre(f, std::nan("")).available());
}

TEST(ErrorBound, CombineAddsTheRegistrationOffsetAndTheSigmasInQuadrature) {
  ErrorBoundTerms t;
  t.registration_bias = -0.0005;  // its size counts, whichever side
  t.registration = 0.0003;
  t.calibration = 0.0004;
  t.motion = 0.0012;
  t.robot = 0.0009;
  const double s = std::sqrt(0.3 * 0.3 + 0.4 * 0.4 + 1.2 * 1.2 + 0.9 * 0.9) * 1e-3;
  EXPECT_NEAR(combine(t, 3.0), 0.0005 + 3.0 * s, 1e-15);
  EXPECT_NEAR(combine(t, 2.0), 0.0005 + 2.0 * s, 1e-15);
  EXPECT_EQ(combine(ErrorBoundTerms{}, 3.0), 0.0);
  t.motion = std::numeric_limits<double>::infinity();
  EXPECT_EQ(combine(t, 3.0), std::numeric_limits<double>::infinity()) << "an unknown error is unbounded, never 0";
  t.motion = std::nan("");
  EXPECT_EQ(combine(t, 3.0), std::numeric_limits<double>::infinity());
}

TEST(ErrorBound, ResidualStatsAreRobustToOutliers) {
  // The model sits 1.2 mm off the surface near the tool; 0.25 mm camera noise; 15 % flying pixels.
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.00025);
  std::uniform_real_distribution<double> fly(-0.01, 0.01);
  std::vector<double> r;
  for (int i = 0; i < 400; ++i) r.push_back(i % 7 == 0 ? fly(rng) : 0.0012 + noise(rng));
  const auto s = robust_residual_stats(r);
  EXPECT_EQ(s.count, 400u);
  EXPECT_NEAR(s.bias, 0.0012, 0.0001);
  EXPECT_NEAR(s.sigma, 0.00025, 0.0001);
  std::vector<double> none;
  EXPECT_EQ(robust_residual_stats(none).count, 0u);
  std::vector<double> neg{-0.002, -0.002, -0.0021};
  EXPECT_NEAR(robust_residual_stats(neg).bias, 0.002, 1e-15);  // the size of the offset
}

namespace {
ResidualStats stats(double offset, std::size_t count = 100, double sigma = 0.0003) {
  ResidualStats s;
  s.offset = offset;
  s.bias = std::abs(offset);
  s.sigma = sigma;
  s.count = count;
  return s;
}
LocalErrorTracker::Frame push(LocalErrorTracker& tr, double t, const ResidualStats& now, const ResidualStats& used) {
  return tr.push(t, now, &used);
}
}  // namespace

// The local refit and b_reg on a hand-made frame sequence: the correction is this frame's signed
// offset; b_reg is the largest one-frame-ahead error of the corrected model over the history.
TEST(ErrorBound, LocalErrorTrackerCorrectsByTheOffsetAndBoundsItsOneFrameAheadError) {
  ErrorBoundConfig c;  // local_correction on, 1.2 s history, 20 points minimum
  LocalErrorTracker tr(c);
  // Frame 0: no model was in use yet; o = +1.0 mm is applied, b_reg falls back to |o|.
  auto f = tr.push(0.0, stats(0.0010), nullptr);
  EXPECT_DOUBLE_EQ(f.offset, 0.0010);
  EXPECT_DOUBLE_EQ(f.residual.bias, 0.0010);
  EXPECT_EQ(f.horizon, 0.0);
  // Frame 1 (0.1 s later): against the model in use (which had o = 1.0 mm applied) the points sit
  // 1.4 mm out, so the corrected model missed by 0.4 mm one frame ahead.
  f = push(tr, 0.1, stats(0.0002), stats(0.0014));
  EXPECT_DOUBLE_EQ(f.offset, 0.0002);
  EXPECT_NEAR(f.horizon, 0.1, 1e-15);
  EXPECT_NEAR(f.residual.bias, 0.0010, 1e-15) << "the history still holds frame 0's 1.0 mm";
  // Frame 2: missed by -1.5 mm (the tissue moved away): b_reg is its size.
  f = push(tr, 0.2, stats(-0.0001), stats(-0.0013));
  EXPECT_NEAR(f.residual.bias, 0.0015, 1e-15);
  // 1.3 s later the old frames have left the history: only the newest error counts.
  f = push(tr, 1.5, stats(0.0), stats(0.0003));
  EXPECT_NEAR(f.residual.bias, 0.0004, 1e-15);  // 0.3 mm - (-0.1 mm applied)
  EXPECT_NEAR(f.horizon, 1.3, 1e-12);
  // Too few points near the tool: no correction, and no ahead error from a thin sample.
  f = push(tr, 1.6, stats(0.0020, 5), stats(0.0030, 5));
  EXPECT_EQ(f.offset, 0.0);
  EXPECT_EQ(f.horizon, 0.0);
  EXPECT_NEAR(f.residual.bias, 0.0004, 1e-15);
  tr.reset();
  EXPECT_DOUBLE_EQ(tr.push(2.0, stats(0.0007), nullptr).residual.bias, 0.0007);
}

TEST(ErrorBound, LocalErrorTrackerWithoutTheCorrectionBoundsTheOffsetAndTheAheadError) {
  ErrorBoundConfig c;
  c.local_correction = false;
  LocalErrorTracker tr(c);
  auto f = tr.push(0.0, stats(-0.0012), nullptr);
  EXPECT_EQ(f.offset, 0.0) << "nothing is corrected";
  EXPECT_DOUBLE_EQ(f.residual.bias, 0.0012);
  f = push(tr, 0.1, stats(0.0003), stats(0.0021));  // the uncorrected model missed by 2.1 mm
  EXPECT_DOUBLE_EQ(f.residual.bias, 0.0021);
  EXPECT_DOUBLE_EQ(f.residual.sigma, 0.0003) << "the spread is this frame's";
}
