// Registration on public data this project did not make: the Stanford bunny (bun_zipper_res3.ply,
// the file TEASER++'s own tests use), under random similarity transforms (scale 0.5-2), bounded
// noise and 50-99 % outlier correspondences, as TEASER++'s tests do; ours against Open3D's RANSAC
// on the same correspondences in the same run (docs/registration.md, "frdac register").
// The data directory is FRDAC_SHARED_DATA_DIR (outside the repository): without it every case skips.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "frdac/core/io.hpp"
#include "frdac/core/rng.hpp"
#include "bunny_problem.hpp"
#include "frdac/registration/open3d_baselines.hpp"
#include "frdac/registration/pairwise.hpp"

namespace {

using namespace frdac;

using Case = frdac::registration::testing::BunnyCase;
using Problem = frdac::registration::testing::BunnyProblem;

struct Errors {
  bool ok = false;
  double rotation_deg = 180.0, translation_rel = 1e9, scale_rel = 1e9;
};

const std::vector<Vec3>* bunny() { return frdac::registration::testing::bunny_points(FRDAC_SHARED_DATA_DIR); }

Errors errors_of(const Problem& p, const Mat4& T) {
  Errors e;
  const Mat3 sR = T.topLeftCorner<3, 3>();
  const double s = std::cbrt(sR.determinant());
  if (!(s > 0.0) || !std::isfinite(s)) return e;
  e.ok = true;
  e.rotation_deg = rotation_angle((sR / s) * p.truth.R.transpose()) * 180.0 / std::numbers::pi;
  e.translation_rel = (T.topRightCorner<3, 1>() - p.truth.t).norm() / (p.extent * p.truth.s);
  e.scale_rel = std::abs(s / p.truth.s - 1.0);
  return e;
}

Errors ours(const Problem& p, bool scale, std::size_t* inliers = nullptr) {
  const registration::PairwiseConfig c = frdac::registration::testing::bunny_config(p, scale);
  PointCloud a, b;
  a.points = p.src;
  b.points = p.dst;
  const registration::PairwiseResult r = registration::register_pair(a, b, c);
  if (inliers) *inliers = r.inliers;
  if (!r.ok) return {};
  return errors_of(p, r.T_target_source.matrix());
}

Errors ransac(const Problem& p, bool scale) {
  registration::baselines::RansacParams rp;
  rp.max_correspondence_distance = p.bound;
  rp.with_scaling = scale;
  rp.mutual_filter = false;
  std::vector<std::pair<int, int>> pairs;
  for (int i = 0; i < static_cast<int>(p.src.size()); ++i) pairs.emplace_back(i, i);
  const auto r = registration::baselines::ransac_correspondences(p.src, p.dst, pairs, rp);
  if (!r.ok) return {};
  return errors_of(p, r.T_target_source);
}

class Bunny : public ::testing::TestWithParam<Case> {};

TEST_P(Bunny, RecoversTheSimilarityAndIsNoWorseThanOpen3DRansac) {
  const std::vector<Vec3>* b = bunny();
  if (!b) GTEST_SKIP() << "no " << FRDAC_SHARED_DATA_DIR << "/bunny/bun_zipper_res3.ply";
  const Case c = GetParam();
  const Problem p = frdac::registration::testing::make_bunny_problem(*b, c);
  std::size_t inliers = 0;
  const Errors e = ours(p, c.scale, &inliers);
  ASSERT_TRUE(e.ok) << "no registration at " << c.outliers * 100 << " % outliers";
  EXPECT_LE(e.rotation_deg, 1.0);
  EXPECT_LE(e.translation_rel, 0.01);
  EXPECT_LE(e.scale_rel, 0.01);
  if (!registration::baselines::open3d_available()) GTEST_SKIP() << "Open3D baselines not built: comparison skipped";
  registration::baselines::set_open3d_threads(1);
  const Errors o = ransac(p, c.scale);
  // "No worse": below RANSAC's error, or both below half the accuracy target (0.5 deg, 0.5 % of the
  // extent), where the difference is estimation noise (RANSAC is randomised: it wins some runs by a
  // few hundredths of a degree and fails others by 100 degrees).
  if (o.ok) {
    EXPECT_LE(e.rotation_deg, std::max(o.rotation_deg, 0.5)) << "RANSAC " << o.rotation_deg << " deg";
    EXPECT_LE(e.translation_rel, std::max(o.translation_rel, 0.005)) << "RANSAC " << o.translation_rel;
  }
  std::cout << "[bunny] outliers " << c.outliers << (c.scale ? " scale" : " rigid") << " seed " << c.seed
            << ": ours " << e.rotation_deg << " deg, " << e.translation_rel * 100 << " %, scale " << e.scale_rel * 100
            << " %, " << inliers << " inliers; RANSAC " << (o.ok ? std::to_string(o.rotation_deg) + " deg, " +
                                                                        std::to_string(o.translation_rel * 100) + " %"
                                                                  : std::string("failed"))
            << "\n";
}

std::vector<Case> cases() {
  std::vector<Case> v;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    for (double o : {0.5, 0.8, 0.9, 0.95}) v.push_back({o, true, seed});
    for (double o : {0.5, 0.9, 0.95, 0.99}) v.push_back({o, false, seed});
  }
  // Of 120 cases at 90 and 95 % with scale (seeds 1-60), the one whose true scale is not among the
  // five strongest histogram peaks (robust_solver.hpp, histogram_hypotheses).
  v.push_back({0.95, true, 44});
  return v;
}

std::string case_name(const ::testing::TestParamInfo<Case>& info) {
  return std::string(info.param.scale ? "Scale" : "Rigid") + "Outliers" +
         std::to_string(static_cast<int>(std::lround(info.param.outliers * 100))) + "Seed" +
         std::to_string(info.param.seed);
}

INSTANTIATE_TEST_SUITE_P(TeaserProtocol, Bunny, ::testing::ValuesIn(cases()), case_name);

TEST(BunnyInputs, BadCorrespondenceInputsAreStatusesNotCrashes) {
  registration::PairwiseConfig c;
  c.correspondences = true;
  c.noise_bound = 0.001;
  PointCloud a, b;
  a.points = {{0, 0, 0}, {1, 0, 0}};
  b.points = a.points;
  EXPECT_EQ(registration::register_pair(a, b, c).status, "too_few_correspondences");
  a.points = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};  // collinear
  b.points = a.points;
  EXPECT_EQ(registration::register_pair(a, b, c).status, "degenerate");
  b.points.pop_back();
  EXPECT_FALSE(registration::register_pair(a, b, c).ok);
  a.points[1].x() = std::nan("");
  b.points = a.points;
  EXPECT_EQ(registration::register_pair(a, b, c).status, "invalid_input");
  c.noise_bound = -1.0;
  EXPECT_THROW((void)registration::register_pair(a, b, c), std::invalid_argument);
}

}  // namespace
