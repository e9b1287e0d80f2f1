// MotionPredictor: AR latency compensation of the registered similarity (motion_predictor.hpp).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "frdac/pipeline/motion_predictor.hpp"

using namespace frdac;
using namespace frdac::pipeline;

namespace {

const std::vector<Vec3> kModel = {Vec3(-0.05, -0.03, -0.02), Vec3(0.06, 0.02, 0.03), Vec3(0.0, 0.04, -0.03),
                                  Vec3(0.02, -0.04, 0.04)};

/// Breathing-like similarity: translation ~1.6 mm amplitude at f Hz (the fast level's 3.64 mm range
/// is 1.8 mm) plus a 0.3 mm second harmonic, rotation 0.3 deg and scale 0.3 % in phase.
Affine3 motion(double t, double f) {
  const double ph = 2.0 * M_PI * f * t;
  const double a = std::sin(ph), b = std::sin(2.0 * ph + 0.4);
  Affine3 T = Affine3::Identity();
  T.linear() = (1.0 + 0.003 * a) * Eigen::AngleAxisd(0.3 * M_PI / 180.0 * a, Vec3(0.2, 0.9, 0.3).normalized()).toRotationMatrix();
  T.translation() = Vec3(0.30, -0.10, 0.05) + Vec3(0.0012 * a + 0.0003 * b, 0.0008 * a, -0.0009 * a + 0.0002 * b);
  return T;
}

/// Worst error at the model points of the corrected model vs the true motion at t.
double error_at(const Prediction& p, const Affine3& T_k, double t, double f) {
  const Similarity3 dT = p.correction(t);
  double worst = 0.0;
  for (const auto& q : kModel) worst = std::max(worst, (dT * (T_k * q) - motion(t, f) * q).norm());
  return worst;
}

}  // namespace

TEST(MotionPredictor, PredictsPeriodicSimilarityMotionAcrossTheLatencyWindow) {
  MotionPredictorConfig cfg;
  cfg.enabled = true;
  for (const double f : {1.0, 1.5, 2.0}) {
    MotionPredictor mp(cfg, MotionPredictor::control_points_of(kModel));
    std::shared_ptr<const Prediction> p;
    double t_k = 0.0;
    for (int k = 0; k < 40; ++k) {
      t_k = 0.1 * k;
      p = mp.push(t_k, motion(t_k, f));
    }
    ASSERT_TRUE(p->ok()) << f;
    const Affine3 T_k = motion(t_k, f);
    for (const double h : {0.06, 0.11, 0.16}) {
      double stale = 0.0;
      for (const auto& q : kModel) stale = std::max(stale, (T_k * q - motion(t_k + h, f) * q).norm());
      const double e = error_at(*p, T_k, t_k + h, f);
      EXPECT_LT(e, 0.4 * stale + 5e-5) << "f " << f << " h " << h << ": predicted " << e << " vs stale " << stale;
    }
  }
}

TEST(MotionPredictor, NoisyRegistrationsStillBeatTheStaleModel) {
  MotionPredictorConfig cfg;
  cfg.enabled = true;
  MotionPredictor mp(cfg, MotionPredictor::control_points_of(kModel));
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.0003);  // 0.3 mm registration noise
  double sum_pred = 0.0, sum_stale = 0.0;
  int count = 0;
  for (int k = 0; k < 120; ++k) {
    const double t_k = 0.1 * k;
    Affine3 noisy = motion(t_k, 1.5);
    noisy.translation() += Vec3(n(rng), n(rng), n(rng));
    const auto p = mp.push(t_k, noisy);
    if (!p->ok()) continue;
    for (const double h : {0.06, 0.11, 0.16}) {
      const Similarity3 dT = p->correction(t_k + h);
      for (const auto& q : kModel) {
        sum_pred += (dT * (noisy * q) - motion(t_k + h, 1.5) * q).norm();
        sum_stale += (noisy * q - motion(t_k + h, 1.5) * q).norm();
        ++count;
      }
    }
  }
  ASSERT_GT(count, 500);
  EXPECT_LT(sum_pred, 0.7 * sum_stale) << "mean predicted " << 1e3 * sum_pred / count << " mm vs stale "
                                       << 1e3 * sum_stale / count << " mm";
}

TEST(MotionPredictor, RefusesWithoutEnoughUniformHistoryOrOnImplausibleMotion) {
  MotionPredictorConfig cfg;
  cfg.enabled = true;
  MotionPredictor mp(cfg, MotionPredictor::control_points_of(kModel));
  std::shared_ptr<const Prediction> p;
  for (int k = 0; k < 5; ++k) p = mp.push(0.1 * k, motion(0.1 * k, 1.0));
  EXPECT_FALSE(p->ok()) << "5 frames are below min_history";
  const Similarity3 id = p->correction(0.5);
  EXPECT_EQ(id.s, 1.0);
  EXPECT_TRUE(id.t.isZero());
  // A dropped-frame gap breaks the uniform sampling: the history restarts after it.
  for (int k = 5; k < 20; ++k) p = mp.push(0.1 * k, motion(0.1 * k, 1.0));
  EXPECT_TRUE(p->ok());
  p = mp.push(2.5, motion(2.5, 1.0));
  EXPECT_FALSE(p->ok());
  EXPECT_LE(mp.size(), 2u);
  // Non-finite input or time going backwards: forget, never predict from it.
  Affine3 bad = motion(2.6, 1.0);
  bad.translation().x() = std::nan("");
  EXPECT_FALSE(mp.push(2.6, bad)->ok());
  EXPECT_FALSE(mp.push(2.0, motion(2.0, 1.0))->ok());
  // A motion too large to trust (an accelerating ramp the AR extrapolates by more than 8 mm) is refused.
  MotionPredictor ramp(cfg, MotionPredictor::control_points_of(kModel));
  for (int k = 0; k < 30; ++k) {
    Affine3 T = Affine3::Identity();
    T.translation() = Vec3(0.05 * 0.1 * k * k * 0.1, 0.0, 0.0);  // accelerating
    p = ramp.push(0.1 * k, T);
  }
  ASSERT_TRUE(p->ok());
  bool active = false, limited = false;
  const Similarity3 r = p->correction(p->t_capture() + 0.19, &active, &limited);
  EXPECT_TRUE(active);
  EXPECT_TRUE(limited) << "scaled down to max_correction, not refused (no step in the AC surface)";
  const auto cps = MotionPredictor::control_points_of(kModel);
  Affine3 Tk = Affine3::Identity();
  Tk.translation() = Vec3(0.05 * 0.1 * 29 * 29 * 0.1, 0.0, 0.0);
  double largest = 0.0;
  for (const auto& q : cps) largest = std::max(largest, (r * (Tk * q) - Tk * q).norm());
  EXPECT_NEAR(largest, cfg.max_correction, 1e-9);
  bool near_limited = true;
  (void)p->correction(p->t_capture() + 0.001, &active, &near_limited);  // 1 ms ahead: a small correction
  EXPECT_FALSE(near_limited);
  // Past the horizon (a late frame, a gap) the correction fades linearly to none at twice it.
  MotionPredictor gap(cfg, MotionPredictor::control_points_of(kModel));
  for (int k = 0; k < 30; ++k) p = gap.push(0.1 * k, motion(0.1 * k, 1.0));
  ASSERT_TRUE(p->ok());
  const Affine3 T29 = motion(2.9, 1.0);
  auto moved = [&](const Similarity3& d) { return (d * (T29 * kModel[0]) - T29 * kModel[0]).norm(); };
  const double at_h = moved(p->correction(p->t_capture() + 0.2));
  EXPECT_GT(at_h, 1e-4);
  EXPECT_NEAR(moved(p->correction(p->t_capture() + 0.3)), 0.5 * at_h, 0.05 * at_h) << "half way to none";
  bool far_active = true;
  const Similarity3 none_far = p->correction(p->t_capture() + 0.45, &far_active);
  EXPECT_FALSE(far_active);
  EXPECT_TRUE(none_far.t.isZero());
  EXPECT_EQ(none_far.s, 1.0);
  // A long camera gap: the prediction resumes min_history frames after it, not a whole window later.
  for (int k = 0; k < 30; ++k) p = gap.push(10.0 + 0.1 * k, motion(10.0 + 0.1 * k, 1.0));
  EXPECT_TRUE(p->ok());
  MotionPredictor gap2(cfg, MotionPredictor::control_points_of(kModel));
  for (int k = 0; k < 30; ++k) (void)gap2.push(0.1 * k, motion(0.1 * k, 1.0));
  for (int k = 0; k < static_cast<int>(cfg.min_history); ++k) p = gap2.push(5.0 + 0.1 * k, motion(5.0 + 0.1 * k, 1.0));
  EXPECT_TRUE(p->ok()) << "after a 2 s gap, " << cfg.min_history << " regular frames suffice";
  // Disabled: never a prediction.
  MotionPredictorConfig off;
  MotionPredictor none(off, MotionPredictor::control_points_of(kModel));
  for (int k = 0; k < 30; ++k) p = none.push(0.1 * k, motion(0.1 * k, 1.0));
  EXPECT_FALSE(p->ok());
}
