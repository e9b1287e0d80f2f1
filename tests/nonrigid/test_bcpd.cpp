// Tests of BCPD / BCPD++ (src/frdac/nonrigid/bcpd.hpp) on synthetic tubes with known smooth,
// non-affine deformations (synthetic.hpp). No timings are asserted.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "frdac/nonrigid/bcpd.hpp"
#include "synthetic.hpp"

using namespace frdac;
using namespace frdac::nonrigid;
using namespace frdac::nonrigid::testing;

namespace {

struct Case {
  std::vector<Vec3> src, nrm, gt, target;
  Affine3 motion;
};

constexpr double kNoiseSd = 0.0003;                 // [m] per axis
constexpr double kNoiseMean = 1.5957691 * kNoiseSd; // E|e| of a 3-D Gaussian: 2 sqrt(2/pi) sd

/// Source: tube; ground truth: deformed tube, moved rigidly; target: ground truth + noise.
Case make_case(std::size_t n, double noise_sd, std::uint64_t seed) {
  Case c;
  tube(n, seed, c.src, c.nrm);
  c.motion = rigid_motion(0.08, Vec3(0.3, 1.0, 0.2), Vec3(0.01, -0.005, 0.008));
  const std::vector<Vec3> d = deform(c.src, c.nrm);
  c.gt.resize(n);
  for (std::size_t i = 0; i < n; ++i) c.gt[i] = c.motion * d[i];
  c.target = c.gt;
  add_noise(c.target, noise_sd, seed + 100);
  return c;
}

BcpdConfig base_config() {
  BcpdConfig c;
  c.beta = 1.0;
  c.lambda = 2.0;
  return c;
}
BcpdConfig full_config() {
  BcpdConfig c = base_config();
  c.nystrom_samples = 0;  // exact G (eigendecomposition of all M points)
  c.rank = 0;
  c.kdtree = false;       // dense P
  return c;
}

}  // namespace

TEST(Bcpd, Digamma) {
  EXPECT_NEAR(digamma(1.0), -0.5772156649015329, 1e-12);
  EXPECT_NEAR(digamma(0.5), -1.9635100260214235, 1e-12);
  EXPECT_NEAR(digamma(10.0), 2.251752589066721, 1e-12);
  EXPECT_NEAR(digamma(3.7) - digamma(2.7), 1.0 / 2.7, 1e-12);
  EXPECT_TRUE(std::isnan(digamma(0.0)));
}

// Full BCPD (exact kernel, dense P) recovers a smooth non-rigid deformation plus a rigid motion
// within the noise, and far better than the best affine map could.
TEST(Bcpd, RecoversSmoothNonRigidDeformationWithinNoise) {
  const Case c = make_case(600, kNoiseSd, 7);
  const double affine_err = mean_error(transform_points(best_affine(c.src, c.gt), c.src), c.gt);
  const BcpdResult r = register_bcpd(c.src, c.target, full_config());
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_EQ(r.status, BcpdStatus::Ok);
  const double err = mean_error(r.deformed, c.gt);
  std::printf("full: err %.3f mm, best affine %.3f mm, noise %.3f mm, iters %d, rank %zu\n", 1e3 * err,
              1e3 * affine_err, 1e3 * kNoiseMean, r.iterations, r.rank);
  EXPECT_LT(err, kNoiseMean);
  EXPECT_LT(err, 0.25 * affine_err);
  // (s, R, t) and v are not separately identifiable with a soft prior (a smooth v can carry part
  // of a scaling); only T(y) is asserted here. The similarity part is checked in SimilarityMode.
  // the field reproduces the registered points
  const std::vector<Vec3> again = r.field.apply(c.src);
  EXPECT_LT(mean_error(again, r.deformed), 1e-9);
}

// Near-rigid mode (lambda large): a pure similarity (s = 1.1, 23 deg) is recovered by (s, R, t).
TEST(Bcpd, SimilarityMode) {
  std::vector<Vec3> src, nrm;
  tube(400, 11, src, nrm);
  Affine3 T = rigid_motion(0.4, Vec3(0.2, -1.0, 0.5), Vec3(0.02, 0.01, -0.01));
  T.linear() *= 1.1;
  std::vector<Vec3> target = transform_points(T, src);
  add_noise(target, kNoiseSd, 12);
  BcpdConfig cfg = base_config();
  cfg.lambda = 1e8;
  const BcpdResult r = register_bcpd(src, target, cfg);
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_NEAR(r.T_similarity.s, 1.1, 0.005);
  EXPECT_LT((r.T_similarity.R - T.linear() / 1.1).norm(), 0.01);
  EXPECT_LT((r.T_similarity.t - T.translation()).norm(), 0.5e-3);
  EXPECT_LT(mean_error(r.deformed, transform_points(T, src)), kNoiseMean);
}

// Another instance without noise, exact kernel: near-exact recovery.
TEST(Bcpd, NoiseFreeRecoveryIsTight) {
  const Case c = make_case(500, 0.0, 21);
  const BcpdResult r = register_bcpd(c.src, c.target, full_config());
  ASSERT_TRUE(r.ok()) << r.reason;
  const double err = mean_error(r.deformed, c.gt);
  std::printf("noise-free: err %.4f mm\n", 1e3 * err);
  EXPECT_LT(err, 0.25e-3);
}

// The accelerations: Nyström G + KD-tree-truncated P within 10 % of the full version's error;
// BCPD++ (downsampling to 75 % + GP interpolation) within the noise and within 1.5x of the full.
TEST(Bcpd, AcceleratedVersionsMatchFull) {
  const Case c = make_case(600, kNoiseSd, 7);
  const BcpdResult full = register_bcpd(c.src, c.target, full_config());
  ASSERT_TRUE(full.ok()) << full.reason;
  BcpdConfig acc = base_config();  // Nyström (150 samples, rank 70) + KD-tree
  const BcpdResult fast = register_bcpd(c.src, c.target, acc);
  ASSERT_TRUE(fast.ok()) << fast.reason;
  EXPECT_TRUE(fast.used_kdtree);
  EXPECT_EQ(fast.rank, 70u);
  const double e_full = mean_error(full.deformed, c.gt), e_fast = mean_error(fast.deformed, c.gt);
  BcppConfig pp;
  pp.bcpd = acc;
  pp.source_samples = pp.target_samples = 450;
  const BcpdResult down = register_bcpd_pp(c.src, c.target, pp);
  ASSERT_TRUE(down.ok()) << down.reason;
  ASSERT_EQ(down.deformed.size(), c.src.size());
  EXPECT_EQ(down.source_used, 450u);
  const double e_pp = mean_error(down.deformed, c.gt);
  std::printf("full %.4f mm, nystrom+kdtree %.4f mm, bcpd++ %.4f mm (noise %.3f)\n", 1e3 * e_full, 1e3 * e_fast,
              1e3 * e_pp, 1e3 * kNoiseMean);
  EXPECT_LT(e_fast, 1.10 * e_full);
  EXPECT_LT(e_pp, kNoiseMean);
  EXPECT_LT(e_pp, 1.5 * e_full);
}

// Warm start: the target is the deformed tube under a large affine map (30 deg, anisotropic
// scale); a cold start with gamma = 1 is not asked to find it, the warm start with the true
// affine must reach the same accuracy as the plain case.
TEST(Bcpd, WarmStartFromAffine) {
  Case c = make_case(500, kNoiseSd, 9);
  Affine3 A = Affine3::Identity();
  A.linear() = Eigen::AngleAxisd(0.5, Vec3(1, 0, 0)).toRotationMatrix() * Vec3(1.1, 0.95, 1.05).asDiagonal();
  A.translation() = Vec3(0.05, 0.02, -0.03);
  for (Vec3& p : c.gt) p = A * p;
  for (Vec3& p : c.target) p = A * p;
  BcpdConfig cfg = base_config();
  cfg.gamma = 0.1;
  const Affine3 init = A * c.motion;
  const BcpdResult r = register_bcpd(c.src, c.target, cfg, init);
  ASSERT_TRUE(r.ok()) << r.reason;
  const double err = mean_error(r.deformed, c.gt);
  std::printf("warm start: err %.3f mm\n", 1e3 * err);
  EXPECT_LT(err, kNoiseMean);
  EXPECT_TRUE(r.field.initial().isApprox(init));
}

// Outliers: 20 % uniform clutter in the target bounding box, omega = 0.2.
TEST(Bcpd, ToleratesUniformOutliers) {
  Case c = make_case(500, kNoiseSd, 5);
  Rng rng(77);
  std::uniform_real_distribution<double> U(-0.09, 0.09);
  for (int k = 0; k < 100; ++k) c.target.push_back(c.motion * Vec3(U(rng), U(rng) * 0.4, U(rng)));
  BcpdConfig cfg = base_config();
  cfg.omega = 0.2;
  const BcpdResult r = register_bcpd(c.src, c.target, cfg);
  ASSERT_TRUE(r.ok()) << r.reason;
  const double err = mean_error(r.deformed, c.gt);
  std::printf("outliers: err %.3f mm\n", 1e3 * err);
  EXPECT_LT(err, 2.0 * kNoiseMean);
}

TEST(Bcpd, FiniteKappaRuns) {
  const Case c = make_case(400, kNoiseSd, 3);
  BcpdConfig cfg = base_config();
  cfg.kappa = 1.0;
  const BcpdResult r = register_bcpd(c.src, c.target, cfg);
  ASSERT_TRUE(r.ok()) << r.reason;
  EXPECT_LT(mean_error(r.deformed, c.gt), 2.0 * kNoiseMean);
}

TEST(Bcpd, Deterministic) {
  const Case c = make_case(400, kNoiseSd, 4);
  BcppConfig pp;
  pp.source_samples = pp.target_samples = 300;
  pp.bcpd = base_config();
  const BcpdResult a = register_bcpd_pp(c.src, c.target, pp), b = register_bcpd_pp(c.src, c.target, pp);
  ASSERT_TRUE(a.ok());
  ASSERT_EQ(a.deformed.size(), b.deformed.size());
  for (std::size_t i = 0; i < a.deformed.size(); ++i) EXPECT_EQ(a.deformed[i], b.deformed[i]);
}

TEST(Bcpd, BadInputs) {
  std::vector<Vec3> src, nrm;
  tube(100, 1, src, nrm);
  const std::vector<Vec3> empty;
  const std::vector<Vec3> two{Vec3(0, 0, 0), Vec3(1, 0, 0)};
  std::vector<Vec3> nan = src;
  nan[17].y() = std::numeric_limits<double>::quiet_NaN();
  std::vector<Vec3> inf = src;
  inf[3].x() = std::numeric_limits<double>::infinity();
  const std::vector<Vec3> same(50, Vec3(0.1, 0.2, 0.3));

  EXPECT_EQ(register_bcpd(empty, src).status, BcpdStatus::InvalidInput);
  EXPECT_EQ(register_bcpd(src, empty).status, BcpdStatus::InvalidInput);
  EXPECT_EQ(register_bcpd(two, src).status, BcpdStatus::TooFewPoints);
  EXPECT_EQ(register_bcpd(src, two).status, BcpdStatus::TooFewPoints);
  EXPECT_EQ(register_bcpd(nan, src).status, BcpdStatus::InvalidInput);
  EXPECT_EQ(register_bcpd(src, inf).status, BcpdStatus::InvalidInput);
  EXPECT_EQ(register_bcpd(src, same).status, BcpdStatus::InvalidInput);   // zero spread
  EXPECT_EQ(register_bcpd(same, src).status, BcpdStatus::InvalidInput);
  Affine3 sing = Affine3::Identity();
  sing.linear().setZero();
  EXPECT_EQ(register_bcpd(src, src, {}, sing).status, BcpdStatus::InvalidInput);
  Affine3 nan_t = Affine3::Identity();
  nan_t.translation().x() = std::nan("");
  EXPECT_EQ(register_bcpd_pp(src, src, {}, nan_t).status, BcpdStatus::InvalidInput);
  for (const auto& r : {register_bcpd(empty, src), register_bcpd(two, src), register_bcpd(nan, src)}) {
    EXPECT_FALSE(r.reason.empty());
    EXPECT_TRUE(r.deformed.empty());
    EXPECT_FALSE(r.ok());
  }
  // bad parameters
  BcpdConfig bad;
  bad.omega = 1.0;
  EXPECT_EQ(register_bcpd(src, src, bad).status, BcpdStatus::InvalidInput);
  bad = {};
  bad.beta = -1;
  EXPECT_FALSE(validate(bad).empty());
  bad = {};
  bad.lambda = std::nan("");
  EXPECT_FALSE(validate(bad).empty());
  bad = {};
  bad.max_iterations = 0;
  EXPECT_FALSE(validate(bad).empty());
  EXPECT_TRUE(validate(BcpdConfig{}).empty());

  // 10^6 points: plain BCPD rejects (above max_points) at once; BCPD++ downsamples and registers
  // a shifted copy (bounded: uniform pre-thinning, farthest-point sampling, interpolation).
  std::vector<Vec3> big, bn;
  tube(1'000'000, 2, big, bn);
  const BcpdResult rb = register_bcpd(big, src);
  EXPECT_EQ(rb.status, BcpdStatus::TooManyPoints);
  EXPECT_FALSE(rb.reason.empty());
  std::vector<Vec3> big_t = big;
  for (Vec3& p : big_t) p += Vec3(0.002, 0.0, 0.0);
  BcppConfig pp;
  pp.source_samples = pp.target_samples = 300;
  pp.bcpd = base_config();
  const BcpdResult rp = register_bcpd_pp(big, big_t, pp);
  ASSERT_TRUE(rp.ok()) << rp.reason;
  EXPECT_EQ(rp.deformed.size(), big.size());
  EXPECT_LT(mean_error(rp.deformed, big_t), 0.5e-3);
  BcppConfig small_limit = pp;
  small_limit.max_input_points = 500'000;
  EXPECT_EQ(register_bcpd_pp(big, big_t, small_limit).status, BcpdStatus::TooManyPoints);
}
