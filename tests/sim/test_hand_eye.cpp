#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "frdac/sim/hand_eye.hpp"
#include "frdac/sim/primitives.hpp"

using namespace frdac;
using namespace frdac::sim;

namespace {
Rigid3 random_rigid(std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Rigid3 T = Rigid3::Identity();
  T.linear() = Eigen::AngleAxisd(std::abs(g(rng)) + 0.2, Vec3(g(rng), g(rng), g(rng)).normalized()).toRotationMatrix();
  T.translation() = Vec3(g(rng), g(rng), g(rng)) * 0.3;
  return T;
}
std::vector<Vec3> sphere_cap(const Vec3& c, double r, int n, double max_polar, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> pts;
  for (int i = 0; i < n; ++i) {
    const double cz = 1.0 - u(rng) * (1.0 - std::cos(max_polar));
    const double ph = 2 * M_PI * u(rng), s = std::sqrt(1 - cz * cz);
    pts.push_back(c + r * Vec3(s * std::cos(ph), s * std::sin(ph), -cz));
  }
  return pts;
}
}  // namespace

TEST(SphereFit, ExactAndNoisyCaps) {
  std::mt19937_64 rng(1);
  const Vec3 c(0.01, -0.02, 0.5);
  // Exact points on a hemisphere: exact centre and radius (free and known radius).
  const auto pts = sphere_cap(c, 0.012, 400, M_PI / 2, rng);
  const auto free = fit_sphere(pts);
  ASSERT_TRUE(free.ok());
  EXPECT_LT((free.centre - c).norm(), 1e-12);
  EXPECT_NEAR(free.radius, 0.012, 1e-12);
  const auto known = fit_sphere(pts, {0.012, 10, 30});
  ASSERT_TRUE(known.ok());
  EXPECT_LT((known.centre - c).norm(), 1e-12);
  // Noisy 60-degree cap: the known radius pins the centre far better along the view axis.
  std::normal_distribution<double> g(0.0, 0.0002);
  double err_free = 0, err_known = 0;
  for (int trial = 0; trial < 20; ++trial) {
    auto noisy = sphere_cap(c, 0.010, 300, M_PI / 3, rng);
    for (auto& p : noisy) p += Vec3(g(rng), g(rng), g(rng));
    err_free += (fit_sphere(noisy).centre - c).norm();
    err_known += (fit_sphere(noisy, {0.010, 10, 30}).centre - c).norm();
  }
  EXPECT_LT(err_known, err_free);
  EXPECT_LT(err_known / 20, 0.0001);
  // Bad input.
  EXPECT_EQ(fit_sphere(std::vector<Vec3>(pts.begin(), pts.begin() + 10)).status, SphereFitResult::Status::TooFewPoints);
  std::vector<Vec3> flat;
  for (int i = 0; i < 100; ++i) flat.emplace_back(0.001 * (i % 10), 0.001 * (i / 10), 0.5);
  EXPECT_EQ(fit_sphere(flat).status, SphereFitResult::Status::Degenerate);
}

TEST(HandEye, ClosedFormIsExactAndRefinementKeepsTheOptimum) {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Rigid3 T = random_rigid(rng);
    std::vector<Vec3> pc, pr;
    for (int i = 0; i < 20; ++i) {
      pc.push_back(Vec3(g(rng), g(rng), g(rng)) * 0.05 + Vec3(0, 0, 0.5));
      pr.push_back(T * pc.back());
    }
    const auto r = estimate_hand_eye(pc, pr);
    ASSERT_TRUE(r.ok());
    EXPECT_LT(transform_error(r.T_psmbase_camera, T).rotation, 1e-9);
    EXPECT_LT(transform_error(r.T_psmbase_camera, T).camera_origin, 1e-9);
    EXPECT_LT(r.rms_residual, 1e-9);
    // With noise: the refinement (same cost) converges to the closed-form optimum.
    for (auto& p : pr) p += Vec3(g(rng), g(rng), g(rng)) * 0.001;
    const auto n = estimate_hand_eye(pc, pr);
    ASSERT_TRUE(n.ok());
    EXPECT_LT(transform_error(n.T_psmbase_camera, n.T_closed_form).rotation, 1e-9);
    EXPECT_LT(transform_error(n.T_psmbase_camera, n.T_closed_form).camera_origin, 1e-9);
  }
}

TEST(HandEye, HuberRefinementResistsAnOutlierPair) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  const Rigid3 T = random_rigid(rng);
  std::vector<Vec3> pc, pr;
  for (int i = 0; i < 50; ++i) {
    pc.push_back(Vec3(g(rng), g(rng), g(rng)) * 0.05 + Vec3(0, 0, 0.5));
    pr.push_back(T * pc.back() + Vec3(g(rng), g(rng), g(rng)) * 0.0003);
  }
  pr[7] += Vec3(0.03, -0.02, 0.02);   // one grossly wrong pair
  HandEyeConfig lsq, hub;
  hub.refine = HandEyeConfig::Refine::Huber;
  const auto a = estimate_hand_eye(pc, pr, lsq), b = estimate_hand_eye(pc, pr, hub);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_LT(transform_error(b.T_psmbase_camera, T).rotation, 0.5 * transform_error(a.T_psmbase_camera, T).rotation);
}

TEST(HandEye, BadInputGivesStatus) {
  const std::vector<Vec3> two = {Vec3(0, 0, 0), Vec3(1, 0, 0)};
  EXPECT_EQ(estimate_hand_eye(two, two).status, HandEyeResult::Status::TooFewPairs);
  EXPECT_EQ(estimate_hand_eye({}, {}).status, HandEyeResult::Status::TooFewPairs);
  std::vector<Vec3> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(0.01 * i, 0.02 * i, 0.5 + 0.001 * i);
  const auto r = estimate_hand_eye(line, line);
  EXPECT_EQ(r.status, HandEyeResult::Status::Collinear);
  EXPECT_FALSE(r.reason.empty());
  std::vector<Vec3> three = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  EXPECT_EQ(estimate_hand_eye(three, two).status, HandEyeResult::Status::SizeMismatch);
  auto nanv = three;
  nanv[1].y() = std::nan("");
  EXPECT_EQ(estimate_hand_eye(nanv, three).status, HandEyeResult::Status::NonFinite);
  EXPECT_TRUE(estimate_hand_eye(three, three).ok());   // 3 non-collinear pairs suffice
}

// The simulated procedure: default noise recovers the truth within 0.5 deg / 1 mm over seeds.
TEST(HandEyeCalibration, DefaultNoiseRecoversTheTruthOverSeeds) {
  const SceneConfig scene = SceneConfig::default_scene();
  for (std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    CameraConfig cam;
    cam.seed = derive_seed(seed, 1);
    PsmConfig psm;
    psm.seed = derive_seed(seed, 2);
    CalibrationConfig cc;
    cc.seed = seed;
    const auto rep = simulate_hand_eye_calibration(scene, cam, psm, cc);
    ASSERT_TRUE(rep.estimate.ok()) << rep.estimate.reason;
    EXPECT_EQ(rep.estimate.pairs, 50u);
    EXPECT_LT(rep.error.rotation * 180.0 / M_PI, 0.5) << "seed " << seed;
    EXPECT_LT(rep.error.translation, 0.001) << "seed " << seed;
    EXPECT_LT(rep.tre_roi, 0.001) << "seed " << seed;
    // Camera side: sphere centres fitted from the cloud to ~0.1 mm (below the 0.1-0.3 mm assumed
    // for a real camera, docs/sim.md).
    EXPECT_LT(rep.mean_centre_error, 0.0003);
    EXPECT_GT(rep.mean_centre_error, 0.0);
    // FRE is dominated by the robot bias (1.5 mm RMS): same order.
    EXPECT_GT(rep.estimate.rms_residual, 0.0005);
    EXPECT_LT(rep.estimate.rms_residual, 0.003);
  }
}

TEST(HandEyeCalibration, ZeroNoiseIsExact) {
  CameraConfig cam;
  cam.scale_noise(0.0);
  PsmConfig psm;
  psm.scale_noise(0.0);
  CalibrationConfig cc;
  cc.pairs = 20;
  cc.camera_width = 640;
  cc.camera_height = 400;
  const auto rep = simulate_hand_eye_calibration(SceneConfig::default_scene(), cam, psm, cc);
  ASSERT_TRUE(rep.estimate.ok());
  EXPECT_LT(rep.error.rotation, 1e-9);
  EXPECT_LT(rep.error.translation, 1e-9);
  EXPECT_LT(rep.error.camera_origin, 1e-9);
  EXPECT_LT(rep.estimate.rms_residual, 1e-9);
  EXPECT_LT(rep.mean_centre_error, 1e-9);
  // The exactness comes from eroding the fiducial blobs: the camera keeps mixed pixels on the
  // spheres' rims (here every flying pixel the projector lights), and fitting those moves the centres.
  cam.flying_blend_probability = 1.0;
  const auto eroded = simulate_hand_eye_calibration(SceneConfig::default_scene(), cam, psm, cc);
  ASSERT_TRUE(eroded.estimate.ok());
  EXPECT_LT(eroded.mean_centre_error, 1e-9);
  cc.erode_fiducial_blobs = false;
  const auto raw = simulate_hand_eye_calibration(SceneConfig::default_scene(), cam, psm, cc);
  EXPECT_GT(raw.mean_centre_error, 1e-6);
}

TEST(HandEyeCalibration, DegradesGracefullyWithNoise) {
  const SceneConfig scene = SceneConfig::default_scene();
  std::vector<double> rot, fre, tre;
  for (double k : {0.25, 1.0, 2.0, 4.0}) {
    double r = 0, f = 0, t = 0;
    for (std::uint64_t seed : {11u, 12u}) {
      CameraConfig cam;
      cam.seed = derive_seed(seed, 1);
      cam.scale_noise(k);
      PsmConfig psm;
      psm.seed = derive_seed(seed, 2);
      psm.scale_noise(k);
      CalibrationConfig cc;
      cc.seed = seed;
      cc.camera_width = 640;
      cc.camera_height = 400;
      const auto rep = simulate_hand_eye_calibration(scene, cam, psm, cc);
      ASSERT_TRUE(rep.estimate.ok()) << "k = " << k;
      r += rep.error.rotation;
      f += rep.estimate.rms_residual;
      t += rep.tre_roi;
    }
    rot.push_back(r / 2);
    fre.push_back(f / 2);
    tre.push_back(t / 2);
  }
  for (std::size_t i = 1; i < rot.size(); ++i) {
    EXPECT_GT(fre[i], fre[i - 1]);
    EXPECT_GT(rot[i], rot[i - 1]);
    // Graceful: roughly proportional to the noise scale, no blow-up (ratio of scales 2-4x).
    EXPECT_LT(fre[i] / fre[i - 1], 4.5);
    EXPECT_LT(rot[i] / rot[i - 1], 8.0);
  }
  EXPECT_LT(rot.back() * 180 / M_PI, 3.0);
  EXPECT_LT(tre.back(), 0.005);
}

TEST(HandEyeCalibration, TooFewVisiblePointsIsReported) {
  // A camera that cannot see the workspace: every pose is rejected with a reason.
  SceneConfig scene = SceneConfig::default_scene();
  scene.T_world_camera.linear() = scene.T_world_camera.linear() * Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();
  CalibrationConfig cc;
  cc.pairs = 5;
  cc.camera_width = 320;
  cc.camera_height = 200;
  const auto rep = simulate_hand_eye_calibration(scene, CameraConfig{}, PsmConfig{}, cc);
  EXPECT_EQ(rep.estimate.status, HandEyeResult::Status::TooFewPairs);
  EXPECT_EQ(rep.rejected, 5u);
  for (const auto& p : rep.poses) EXPECT_NE(p.rejection.find("too_few_points"), std::string::npos) << p.rejection;
  // Fewer than 3 requested pairs.
  cc.pairs = 2;
  EXPECT_EQ(simulate_hand_eye_calibration(SceneConfig::default_scene(), CameraConfig{}, PsmConfig{}, cc).estimate.status,
            HandEyeResult::Status::TooFewPairs);
}
