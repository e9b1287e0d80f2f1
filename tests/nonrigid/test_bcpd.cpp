// Tests of BCPD / BCPD++ (src/frdac/nonrigid/bcpd.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "frdac/core/timer.hpp"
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

/// Source: tube; ground truth: deformed tube, moved rigidly; target: ground truth + noise (sd).
Case make_case(std::size_t n, double noise_sd, std::uint64_t seed, double amp = 0.004) {
  Case c;
  tube(n, seed, c.src, c.nrm);
  c.motion = rigid_motion(0.08, Vec3(0.3, 1.0, 0.2), Vec3(0.01, -0.005, 0.008));
  const std::vector<Vec3> d = deform(c.src, c.nrm, amp);
  c.gt.resize(n);
  for (std::size_t i = 0; i < n; ++i) c.gt[i] = c.motion * d[i];
  c.target = c.gt;
  add_noise(c.target, noise_sd, seed + 100);
  return c;
}

BcpdConfig full_config() {
  BcpdConfig c;
  c.nystrom_samples = 0;  // exact G
  c.rank = 0;
  c.kdtree = false;       // dense P
  return c;
}

}  // namespace

TEST(Bcpd, Digamma) {
  EXPECT_NEAR(digamma(1.0), -0.5772156649015329, 1e-12);
  EXPECT_NEAR(digamma(0.5), -1.9635100260214235, 1e-12);
  EXPECT_NEAR(digamma(10.0), 2.251752589066721, 1e-12);
  EXPECT_TRUE(std::isnan(digamma(0.0)));
}

TEST(Bcpd, RecoversSmoothNonRigidDeformationWithinNoise) {
  const double sd = 0.0003;  // 0.3 mm per axis: mean |noise| = 1.6 sd = 0.48 mm
  const Case c = make_case(800, sd, 7);
  const double affine_err = mean_error(transform_points(best_affine(c.src, c.gt), c.src), c.gt);
  const BcpdResult r = register_bcpd(c.src, c.target, full_config());
  ASSERT_TRUE(r.ok()) << r.reason;
  const double err = mean_error(r.deformed, c.gt);
  std::printf("full: err %.3f mm, best affine %.3f mm, iters %d, rank %zu, %.1f ms\n", 1e3 * err, 1e3 * affine_err,
              r.iterations, r.rank, r.timings.total_ms);
  EXPECT_LT(err, 1.6 * sd);           // within the noise (mean noise magnitude)
  EXPECT_LT(err, 0.5 * affine_err);   // and far better than the best affine
}
