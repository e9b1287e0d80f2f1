#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "frdac/registration/robust_solver.hpp"
#include "synthetic.hpp"

using namespace frdac;
using namespace frdac::registration;
using namespace frdac::registration::testing;

namespace {

struct Problem {
  std::vector<Vec3> src, dst;
  std::vector<char> inlier;
  Similarity3 T;
};

// N points on the test surface; targets = T * src + noise (|e| <= beta); `outlier_ratio` of them
// replaced by uniform points in the targets' bounding box.
Problem make_problem(std::size_t N, double outlier_ratio, double s, double beta, std::uint64_t seed) {
  Rng rng(seed);
  Problem P;
  P.T.s = s;
  P.T.R = random_rotation(rng);
  P.T.t = 0.1 * random_unit(rng);
  const PointCloud pc = sample_surface(N, seed + 100);
  P.src = pc.points;
  std::normal_distribution<double> G(0, 1);
  std::uniform_real_distribution<double> U01(0, 1);
  Aabb box;
  for (const auto& p : P.src) {
    Vec3 e(G(rng), G(rng), G(rng));
    e *= beta * U01(rng) / std::max(1e-12, e.norm());  // bounded noise
    P.dst.push_back(P.T * p + e);
    box.extend(P.dst.back());
  }
  const std::size_t n_out = static_cast<std::size_t>(std::round(outlier_ratio * static_cast<double>(N)));
  P.inlier.assign(N, 1);
  std::vector<std::size_t> perm(N);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), rng);
  for (std::size_t k = 0; k < n_out; ++k) {
    const std::size_t i = perm[k];
    P.inlier[i] = 0;
    for (int a = 0; a < 3; ++a)
      P.dst[i](a) = box.min(a) + U01(rng) * (box.max(a) - box.min(a));
  }
  return P;
}

double rot_err_deg(const Mat3& A, const Mat3& B) { return rotation_angle(A.transpose() * B) * 180.0 / M_PI; }

}  // namespace

TEST(RobustSolver, KnownSimilarityWith95PercentOutliers) {
  const double beta = 0.002;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    Problem P = make_problem(1000, 0.95, 1.07, beta, seed);
    RobustSolverConfig cfg;
    cfg.noise_bound = beta;
    cfg.clique.time_budget_s = 5.0;
    const RegistrationResult r = solve_robust(P.src, P.dst, cfg);
    ASSERT_TRUE(r.ok()) << r.reason;
    EXPECT_LT(rot_err_deg(r.T_target_source.R, P.T.R), 1.5);
    EXPECT_LT((r.T_target_source.t - P.T.t).norm(), 3 * beta);
    EXPECT_LT(std::abs(r.scale - P.T.s) / P.T.s, 0.01);
    std::size_t tp = 0, fp = 0, n_in = 0;
    for (std::size_t i = 0; i < P.src.size(); ++i) n_in += P.inlier[i];
    for (int i : r.inliers) (P.inlier[static_cast<std::size_t>(i)] ? tp : fp)++;
    EXPECT_GE(static_cast<double>(tp), 0.9 * static_cast<double>(n_in));
    EXPECT_LE(fp, 2u);
  }
}

TEST(RobustSolver, EstimatedScaleModes) {
  for (double s : {0.5, 1.0, 2.5}) {
    Problem P = make_problem(200, 0.5, s, 0.001 * s, 11);
    RobustSolverConfig cfg;
    cfg.noise_bound = 0.001 * s;
    cfg.scale_min = 0.3;
    cfg.scale_max = 3.0;
    const RegistrationResult r = solve_robust(P.src, P.dst, cfg);
    ASSERT_TRUE(r.ok()) << "s=" << s << ": " << r.reason;
    EXPECT_NEAR(r.scale, s, 0.01 * s);
    EXPECT_LT(rot_err_deg(r.T_target_source.R, P.T.R), 1.0);
  }
}

TEST(RobustSolver, KnownScaleModeReturnsExactlyTheKnownScale) {
  Problem P = make_problem(200, 0.6, 1.0, 0.001, 12);
  RobustSolverConfig cfg;
  cfg.noise_bound = 0.001;
  cfg.estimate_scale = false;
  const RegistrationResult r = solve_robust(P.src, P.dst, cfg);
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_EQ(r.scale, 1.0);
  EXPECT_EQ(r.T_target_source.s, 1.0);
  EXPECT_LT(rot_err_deg(r.T_target_source.R, P.T.R), 0.5);
  // Known scale != 1 (e.g. a unit change): data at s = 2.5, given 2.5.
  Problem Q = make_problem(200, 0.5, 2.5, 0.001, 13);
  cfg.known_scale = 2.5;
  const RegistrationResult r2 = solve_robust(Q.src, Q.dst, cfg);
  ASSERT_TRUE(r2.ok()) << r2.reason;
  EXPECT_EQ(r2.scale, 2.5);
  EXPECT_LT((r2.T_target_source.t - Q.T.t).norm(), 0.003);
}

TEST(RobustSolver, PriorExcludingTheTrueScaleIsInvalidNotWrong) {
  Problem P = make_problem(200, 0.3, 2.0, 0.001, 14);
  RobustSolverConfig cfg;
  cfg.noise_bound = 0.001;
  cfg.min_inliers = 10;
  const RegistrationResult r = solve_robust(P.src, P.dst, cfg);  // prior [0.8, 1.25]
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(r.reason.empty());
}

TEST(ConsensusPeaks, FindsANarrowSpikeOnABroadBackground) {
  // 20,000 broad background intervals whose centres are log-normal around 1 (as the ratios of
  // random point pairs' distances: smooth, no steps), and 300 intervals around 1.7: the raw
  // consensus is highest in the background's bulk near 1, the peak over the background is the spike.
  Rng rng(5);
  std::normal_distribution<double> u(0.0, 0.5);
  std::uniform_real_distribution<double> w(0.02, 0.1), e(-0.01, 0.01);
  std::vector<double> x, hw;
  for (int k = 0; k < 20000; ++k) {
    x.push_back(std::exp(u(rng)));
    hw.push_back(w(rng) * x.back());
  }
  for (int k = 0; k < 300; ++k) {
    x.push_back(1.7 * (1.0 + e(rng)));
    hw.push_back(0.03 * 1.7);
  }
  const std::vector<double> peaks = consensus_peaks(x, hw, 0.25, 4.0, 3, 0.0025, 0.03, 0.24);
  ASSERT_FALSE(peaks.empty());
  EXPECT_NEAR(peaks.front(), 1.7, 0.02);
  EXPECT_LE(peaks.size(), 3u);
  EXPECT_TRUE(consensus_peaks({}, {}, 0.25, 4.0, 3).empty());
  EXPECT_TRUE(consensus_peaks(x, hw, 0.25, 4.0, 0).empty());
  EXPECT_TRUE(consensus_peaks(x, hw, -1.0, 4.0, 3).empty());  // the log grid needs lo > 0
}

TEST(RobustSolver, ScaleHypothesesDoNotChangeAnEasyProblem) {
  std::vector<Vec3> a, b;
  Similarity3 T;
  T.s = 1.3;
  T.R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  T.t = Vec3(0.1, -0.2, 0.3);
  Rng rng(9);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (int i = 0; i < 200; ++i) {
    a.emplace_back(u(rng), u(rng), u(rng));
    b.push_back(T * a.back());
  }
  for (int i = 0; i < 100; ++i) b[static_cast<std::size_t>(i)] = Vec3(u(rng), u(rng), u(rng)) * 3.0;  // 50 %
  RobustSolverConfig with, without;
  with.noise_bound = without.noise_bound = 0.001;
  with.scale_min = without.scale_min = 0.5;
  with.scale_max = without.scale_max = 2.0;
  without.scale_hypotheses = 0;
  const RegistrationResult r1 = solve_robust(a, b, with), r0 = solve_robust(a, b, without);
  ASSERT_TRUE(r1.ok() && r0.ok());
  EXPECT_EQ(r1.inliers, r0.inliers);
  EXPECT_EQ(r1.T_target_source.s, r0.T_target_source.s);  // the vote's clique is the largest: kept
  EXPECT_NEAR(r1.scale, 1.3, 1e-9);
}

TEST(ScalarTls, HandCases) {
  // Single measurement.
  {
    const auto r = scalar_tls({2.0}, {0.5});
    ASSERT_TRUE(r.valid);
    EXPECT_DOUBLE_EQ(r.estimate, 2.0);
    EXPECT_EQ(r.inliers.size(), 1u);
  }
  // Three agreeing, one outlier: the estimate is the weighted mean of the three.
  {
    const auto r = scalar_tls({1.0, 1.1, 0.9, 5.0}, {0.5, 0.5, 0.5, 0.5});
    ASSERT_TRUE(r.valid);
    EXPECT_NEAR(r.estimate, 1.0, 1e-12);
    EXPECT_EQ(r.inliers, (std::vector<int>{0, 1, 2}));
    EXPECT_NEAR(r.cost, 4.0 * (0.01 + 0.01) + 1.0, 1e-9);  // w = 1/0.25, plus cbar2 for the outlier
  }
  // Weights: a tight measurement dominates the weighted mean.
  {
    const auto r = scalar_tls({1.0, 1.2}, {0.1, 1.0});
    ASSERT_TRUE(r.valid);
    const double w1 = 100.0, w2 = 1.0;
    EXPECT_NEAR(r.estimate, (w1 * 1.0 + w2 * 1.2) / (w1 + w2), 1e-12);
  }
  // Closed intervals touching at one endpoint form one consensus set.
  {
    const auto r = scalar_tls({0.0, 2.0}, {1.0, 1.0});
    ASSERT_TRUE(r.valid);
    // Joint set {0,2}: mean 1, cost 1+1 = 2; single set: cost 0 + 1 = 1 -> the single set wins.
    EXPECT_NEAR(r.cost, 1.0, 1e-12);
  }
  // Two clusters, the larger wins.
  {
    const auto r = scalar_tls({1.0, 1.01, 0.99, 3.0, 3.01}, {0.1, 0.1, 0.1, 0.1, 0.1});
    EXPECT_NEAR(r.estimate, 1.0, 1e-9);
  }
  // Prior interval: only candidates inside are accepted.
  {
    const auto r = scalar_tls({1.0, 1.01, 0.99, 3.0, 3.01}, {0.1, 0.1, 0.1, 0.1, 0.1}, 1.0, 2.0, 4.0);
    ASSERT_TRUE(r.valid);
    EXPECT_NEAR(r.estimate, 3.005, 1e-9);
    const auto none = scalar_tls({1.0}, {0.1}, 1.0, 5.0, 6.0);
    EXPECT_FALSE(none.valid);
  }
  // Empty input / zero widths.
  EXPECT_FALSE(scalar_tls({}, {}).valid);
  EXPECT_FALSE(scalar_tls({1.0}, {0.0}).valid);
}

// A large vote (the sort switches to the stable radix sort above 4,096 events) finds the same
// optimum as an independent O(K^2) enumeration of every consensus set at every interval end.
TEST(ScalarTls, LargeVoteEqualsTheExhaustiveEnumeration) {
  Rng rng(5);
  std::uniform_real_distribution<double> U(0.3, 3.0), W(0.005, 0.05);
  std::normal_distribution<double> G(0.0, 0.004);
  const std::size_t K = 3000;
  std::vector<double> x(K), hw(K);
  for (std::size_t k = 0; k < K; ++k) {
    x[k] = k % 10 == 0 ? 1.3 + G(rng) : U(rng);  // 10 % inliers at 1.3 over a uniform background
    hw[k] = W(rng);
  }
  const auto r = scalar_tls(x, hw, 1.0, 0.5, 2.0);
  ASSERT_TRUE(r.valid);
  double best = std::numeric_limits<double>::infinity();
  auto consider = [&](auto in) {  // the cost of the set {k : in(k)} at its weighted mean
    double sw = 0, swx = 0;
    std::size_t n = 0;
    for (std::size_t k = 0; k < K; ++k)
      if (in(k)) {
        const double w = 1.0 / (hw[k] * hw[k]);
        sw += w;
        swx += w * x[k];
        ++n;
      }
    if (n == 0) return;
    const double m = swx / sw;
    if (m < 0.5 || m > 2.0) return;
    double ss = 0;
    for (std::size_t k = 0; k < K; ++k)
      if (in(k)) ss += (x[k] - m) * (x[k] - m) / (hw[k] * hw[k]);
    best = std::min(best, ss + static_cast<double>(K - n));
  };
  for (std::size_t e = 0; e < K; ++e)
    for (const double v : {x[e] - hw[e], x[e] + hw[e]}) {
      consider([&](std::size_t k) { return x[k] - hw[k] <= v && v <= x[k] + hw[k]; });  // after the enters at v
      consider([&](std::size_t k) { return x[k] - hw[k] <= v && v < x[k] + hw[k]; });   // after the exits at v
    }
  EXPECT_NEAR(r.cost, best, 1e-9 * best);
  EXPECT_NEAR(r.estimate, 1.3, 0.002);
}

// Upstream TEASER++ (since its O(K log K) rewrite) scores a consensus set S by the unweighted
// squared residuals plus the sum of the outliers' alphas; the TEASER paper uses the normalised
// form implemented here. This documents a case where the two disagree.
TEST(ScalarTls, PaperCostDiffersFromUpstreamStyleCost) {
  const std::vector<double> x{0.0, 0.6, 10.0};
  const std::vector<double> hw{1.0, 1.0, 100.0};
  const auto r = scalar_tls(x, hw);
  ASSERT_TRUE(r.valid);
  // Paper: S = {0, 0.6, 10}: weights 1,1,1e-4 -> all three overlap around 0.3; cost small.
  // Upstream-style: the set {0, 0.6} with outlier alpha 100 would score 0.18 + 100; set {all}
  // scores sum of unweighted squares ~ 94 -> upstream picks the joint set with a mean pulled to ~0.3+.
  const double w0 = 1.0, w2 = 1e-4;
  const double mean_all = (w0 * 0.0 + w0 * 0.6 + w2 * 10.0) / (2 * w0 + w2);
  EXPECT_NEAR(r.estimate, mean_all, 1e-9);
  // Unweighted mean of the joint set differs materially.
  EXPECT_GT(std::abs(r.estimate - (0.0 + 0.6 + 10.0) / 3.0), 3.0);
}

TEST(GncTls, EqualsKabschWithoutOutliers) {
  Rng rng(21);
  const Mat3 R = random_rotation(rng);
  std::vector<Vec3> a, b;
  std::normal_distribution<double> G(0, 1);
  for (int k = 0; k < 50; ++k) {
    a.push_back(0.1 * Vec3(G(rng), G(rng), G(rng)));
    b.push_back(R * a.back() + 1e-4 * Vec3(G(rng), G(rng), G(rng)));
  }
  const RotationResult r = gnc_tls_rotation(a, b, 0.01);
  ASSERT_TRUE(r.valid);
  // Closed-form Kabsch (unit weights, no centring).
  Mat3 H = Mat3::Zero();
  for (std::size_t k = 0; k < a.size(); ++k) H += b[k] * a[k].transpose();
  Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  const Mat3 K = svd.matrixU() * D * svd.matrixV().transpose();
  EXPECT_LT((r.R - K).norm(), 1e-9);
  EXPECT_EQ(r.inliers.size(), a.size());
  EXPECT_NEAR(r.R.determinant(), 1.0, 1e-12);
}

TEST(GncTls, RecoversRotationWith70PercentOutliers) {
  Rng rng(22);
  const Mat3 R = random_rotation(rng);
  std::vector<Vec3> a, b;
  std::normal_distribution<double> G(0, 1);
  for (int k = 0; k < 100; ++k) {
    a.push_back(0.1 * Vec3(G(rng), G(rng), G(rng)));
    b.push_back(k < 70 ? Vec3(0.1 * Vec3(G(rng), G(rng), G(rng))) : Vec3(R * a.back() + 1e-4 * random_unit(rng)));
  }
  const RotationResult r = gnc_tls_rotation(a, b, 0.002);
  ASSERT_TRUE(r.valid);
  EXPECT_LT(rotation_angle(r.R.transpose() * R) * 180 / M_PI, 0.2);
}

TEST(GncTls, PlanarInputGivesAProperRotation) {
  Rng rng(23);
  const Mat3 R = random_rotation(rng);
  std::vector<Vec3> a, b;
  std::uniform_real_distribution<double> U(-0.1, 0.1);
  for (int k = 0; k < 30; ++k) {
    a.emplace_back(U(rng), U(rng), 0.0);
    b.push_back(R * a.back());
  }
  const RotationResult r = gnc_tls_rotation(a, b, 0.001);
  EXPECT_NEAR(r.R.determinant(), 1.0, 1e-9);
  EXPECT_LT((r.R - R).norm(), 1e-6);
}

TEST(TlsTranslation, MatchesClosedFormOnInliers) {
  Rng rng(24);
  const Mat3 R = random_rotation(rng);
  const Vec3 t(0.1, -0.2, 0.3);
  std::vector<Vec3> a, b;
  std::normal_distribution<double> G(0, 1);
  for (int k = 0; k < 40; ++k) {
    a.push_back(0.1 * Vec3(G(rng), G(rng), G(rng)));
    b.push_back(1.1 * (R * a.back()) + t + 2e-4 * Vec3(G(rng), G(rng), G(rng)));
  }
  const TranslationResult tr = tls_translation(a, b, 1.1, R, 0.01);
  ASSERT_TRUE(tr.valid);
  Vec3 mean = Vec3::Zero();
  for (std::size_t k = 0; k < a.size(); ++k) mean += b[k] - 1.1 * (R * a[k]);
  mean /= static_cast<double>(a.size());
  EXPECT_LT((tr.t - mean).norm(), 1e-12);  // all inliers: TLS = the mean, component-wise
  EXPECT_EQ(tr.inliers.size(), a.size());
}

TEST(RobustSolver, BadInputs) {
  RobustSolverConfig cfg;
  std::vector<Vec3> a, b;
  EXPECT_EQ(solve_robust(a, b, cfg).status, RegistrationStatus::TooFewCorrespondences);
  a = {Vec3(0, 0, 0)};
  b = {Vec3(1, 0, 0)};
  EXPECT_EQ(solve_robust(a, b, cfg).status, RegistrationStatus::TooFewCorrespondences);
  a.push_back(Vec3(0.1, 0, 0));
  b.push_back(Vec3(1.1, 0, 0));
  EXPECT_EQ(solve_robust(a, b, cfg).status, RegistrationStatus::TooFewCorrespondences);
  // N = 3, exact: valid.
  std::vector<Vec3> s3{Vec3(0, 0, 0), Vec3(0.1, 0, 0), Vec3(0, 0.1, 0)};
  std::vector<Vec3> d3;
  for (const auto& p : s3) d3.push_back(p + Vec3(0.2, 0.3, 0.4));
  const auto r3 = solve_robust(s3, d3, cfg);
  EXPECT_TRUE(r3.ok()) << r3.reason;
  EXPECT_LT((r3.T_target_source.t - Vec3(0.2, 0.3, 0.4)).norm(), 1e-9);
  // Collinear.
  std::vector<Vec3> sc, dc;
  for (int k = 0; k < 20; ++k) {
    sc.emplace_back(0.01 * k, 0, 0);
    dc.emplace_back(0.01 * k, 0.1, 0);
  }
  EXPECT_EQ(solve_robust(sc, dc, cfg).status, RegistrationStatus::Degenerate);
  // NaN.
  std::vector<Vec3> sn = s3, dn = d3;
  sn[1].y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solve_robust(sn, dn, cfg).status, RegistrationStatus::InvalidInput);
  dn = d3;
  dn[2].x() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(solve_robust(s3, dn, cfg).status, RegistrationStatus::InvalidInput);
  // Size mismatch and bad parameters.
  EXPECT_EQ(solve_robust(s3, std::vector<Vec3>(2), cfg).status, RegistrationStatus::InvalidInput);
  RobustSolverConfig bad = cfg;
  bad.noise_bound = 0.0;
  EXPECT_EQ(solve_robust(s3, d3, bad).status, RegistrationStatus::InvalidInput);
  bad = cfg;
  bad.scale_min = 2.0;
  bad.scale_max = 1.0;
  EXPECT_EQ(solve_robust(s3, d3, bad).status, RegistrationStatus::InvalidInput);
  // Duplicate source points (zero-length TIMs) are skipped, not divided by.
  Problem P = make_problem(100, 0.2, 1.0, 0.001, 30);
  P.src[5] = P.src[6];
  P.dst[5] = P.dst[6];
  const auto rd = solve_robust(P.src, P.dst, cfg);
  EXPECT_TRUE(rd.ok()) << rd.reason;
  // All outliers (random pairs): no consensus or a tiny set, never a crash.
  Problem Q = make_problem(100, 1.0, 1.0, 0.001, 31);
  RobustSolverConfig c2 = cfg;
  c2.noise_bound = 0.001;
  c2.min_inliers = 10;
  const auto rq = solve_robust(Q.src, Q.dst, c2);
  EXPECT_FALSE(rq.ok());
}

TEST(RobustSolver, LargeSetsUseTheHistogramVoteAndAreDeterministic) {
  Problem P = make_problem(400, 0.8, 1.0, 0.002, 40);
  RobustSolverConfig cfg;
  cfg.noise_bound = 0.002;
  cfg.max_scale_pairs = 20000;  // 79,800 pairs: the histogram vote
  const auto r1 = solve_robust(P.src, P.dst, cfg);
  const auto r2 = solve_robust(P.src, P.dst, cfg);
  ASSERT_TRUE(r1.ok()) << r1.reason;
  EXPECT_EQ(r1.inliers, r2.inliers);
  EXPECT_EQ(r1.T_target_source.R, r2.T_target_source.R);
  // The same answer as the TLS sweep over every pair, to the noise.
  RobustSolverConfig tls = cfg;
  tls.max_scale_pairs = 100000;
  const auto r3 = solve_robust(P.src, P.dst, tls);
  ASSERT_TRUE(r3.ok()) << r3.reason;
  EXPECT_NEAR(r1.scale, r3.scale, 0.005);
  EXPECT_LT(rot_err_deg(r1.T_target_source.R, r3.T_target_source.R), 0.2);
  EXPECT_LT(rot_err_deg(r1.T_target_source.R, P.T.R), 1.0);
  EXPECT_NEAR(r1.scale, P.T.s, 0.01);
  // A prior far from the truth: a failure status, not a wrong answer.
  RobustSolverConfig off = cfg;
  off.scale_min = 50.0;
  off.scale_max = 60.0;
  const auto r4 = solve_robust(P.src, P.dst, off);
  EXPECT_FALSE(r4.ok());
  EXPECT_FALSE(r4.reason.empty());
}
