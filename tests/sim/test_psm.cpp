#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "frdac/sim/psm.hpp"

using namespace frdac;
using namespace frdac::sim;

namespace {
PsmConfig exact() {
  PsmConfig c;
  c.bias_rms = 0.0;
  c.jitter_sigma = 0.0;
  return c;
}
const Vec3 kStart(0.0, 0.0, -0.10);
}  // namespace

TEST(Psm, StrideLimitAndLatency) {
  PsmConfig c = exact();
  c.tau = 0.0;   // no lag: the tip is the setpoint
  SimulatedPsm psm(c, kStart);
  const Vec3 goal = kStart + Vec3(0.02, 0.0, 0.0);   // 20 mm at 50 mm/s -> 0.4 s
  ASSERT_EQ(psm.servo_cp(goal).status, SimulatedPsm::CommandStatus::Accepted);
  // Nothing moves before the latency has elapsed.
  for (int i = 0; i < 9; ++i) psm.tick();
  EXPECT_EQ(psm.setpoint_cp(), kStart);
  double max_step = 0.0;
  Vec3 prev = psm.setpoint_cp();
  for (int i = 0; i < 600; ++i) {
    psm.tick();
    max_step = std::max(max_step, (psm.setpoint_cp() - prev).norm());
    prev = psm.setpoint_cp();
  }
  EXPECT_LE(max_step, c.v_max * c.dt + 1e-15);
  EXPECT_NEAR(max_step, c.v_max * c.dt, 1e-12);
  EXPECT_LT((psm.setpoint_cp() - goal).norm(), 1e-15);
  // Time to arrive: latency + distance / v_max.
  SimulatedPsm p2(c, kStart);
  (void)p2.servo_cp(goal);
  int ticks = 0;
  while ((p2.setpoint_cp() - goal).norm() > 1e-12 && ticks < 10000) { p2.tick(); ++ticks; }
  EXPECT_GE(ticks, 409);
  EXPECT_LE(ticks, 410);
}

TEST(Psm, ServoReplacesTheLastCommand) {
  PsmConfig c = exact();
  c.tau = 0.0;
  SimulatedPsm psm(c, kStart);
  const Vec3 a = kStart + Vec3(0.03, 0, 0), b = kStart + Vec3(0, 0.01, 0);
  (void)psm.servo_cp(a);
  for (int i = 0; i < 100; ++i) psm.tick();   // moving towards a
  EXPECT_EQ(psm.goal(), a);
  (void)psm.servo_cp(b);
  for (int i = 0; i < 9; ++i) psm.tick();
  EXPECT_EQ(psm.goal(), a);                   // b still in flight (latency)
  psm.tick();
  EXPECT_EQ(psm.goal(), b);                   // b replaced a
  psm.advance_to(psm.time() + 2.0);
  EXPECT_LT((psm.true_tip() - b).norm(), 1e-12);
  // Several commands in flight: only the newest arrived one matters.
  for (int k = 0; k < 5; ++k) (void)psm.servo_cp(kStart + Vec3(0.001 * k, 0, 0));
  psm.advance_to(psm.time() + 2.0);
  EXPECT_LT((psm.true_tip() - (kStart + Vec3(0.004, 0, 0))).norm(), 1e-12);
}

TEST(Psm, FirstOrderLagStepResponse) {
  PsmConfig c = exact();
  c.v_max = 1e3;       // the stride limit never binds: the setpoint jumps
  c.latency = 0.0;
  SimulatedPsm psm(c, kStart);
  const Vec3 step(0.001, 0, 0);
  (void)psm.servo_cp(kStart + step);
  for (int i = 1; i <= 200; ++i) {
    psm.tick();
    const double expected = 1.0 - std::exp(-i * c.dt / c.tau);
    ASSERT_NEAR((psm.true_tip() - kStart).x() / step.x(), expected, 1e-12) << "tick " << i;
  }
  EXPECT_EQ(psm.setpoint_cp(), kStart + step);
  // 63 % after one time constant.
  SimulatedPsm p2(c, kStart);
  (void)p2.servo_cp(kStart + step);
  p2.advance_to(c.tau);
  EXPECT_NEAR((p2.true_tip() - kStart).x() / step.x(), 1.0 - std::exp(-1.0), 1e-9);
}

TEST(Psm, ReportedTipHasSmoothBiasAndJitter) {
  PsmConfig c;
  SimulatedPsm psm(c, kStart);
  psm.tick();
  const Vec3 e = psm.measured_cp() - psm.true_tip();
  EXPECT_GT(e.norm(), 0.0);
  // Bias RMS over the workspace ~ bias_rms.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  double ss = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) ss += psm.bias_at(Vec3(u(rng), u(rng), u(rng) - 0.15)).squaredNorm();
  EXPECT_NEAR(std::sqrt(ss / n), c.bias_rms, 0.35 * c.bias_rms);
  // Smooth: 1 mm apart the bias changes by far less than its magnitude.
  const Vec3 x(0.01, 0.02, -0.12);
  EXPECT_LT((psm.bias_at(x + Vec3(0.001, 0, 0)) - psm.bias_at(x)).norm(), 0.25 * c.bias_rms);
  // Jitter: the reported tip of a resting arm varies by ~jitter_sigma per axis.
  std::vector<double> xs;
  for (int i = 0; i < 4000; ++i) { psm.tick(); xs.push_back(psm.measured_cp().x()); }
  double m = 0, v = 0;
  for (double a : xs) m += a;
  m /= static_cast<double>(xs.size());
  for (double a : xs) v += (a - m) * (a - m);
  EXPECT_NEAR(std::sqrt(v / static_cast<double>(xs.size() - 1)), c.jitter_sigma, 0.1 * c.jitter_sigma);
  // Deterministic for a seed.
  SimulatedPsm a(c, kStart), b(c, kStart);
  for (int i = 0; i < 10; ++i) { a.tick(); b.tick(); }
  EXPECT_EQ(a.measured_cp(), b.measured_cp());
  // Tool segment: from the tip back to the RCM, radius 5 mm.
  const auto seg = psm.tool_segment();
  EXPECT_EQ(seg.tip, psm.true_tip());
  EXPECT_EQ(seg.back, Vec3::Zero());
  EXPECT_DOUBLE_EQ(seg.radius, 0.005);
}

TEST(Psm, KinematicsRoundTripAndRcmSafety) {
  const PsmKinematics k;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    PsmKinematics::Joints q{0.9 * k.q1_limit * u(rng), 0.9 * k.q2_limit * u(rng), 0.07 + 0.15 * (0.5 + 0.5 * u(rng))};
    const Vec3 p = k.forward(q);
    const auto ik = k.inverse(p);
    if (std::cos(q.q1) < 0.0) continue;   // IK returns the branch with the tip below the RCM plane
    ASSERT_EQ(ik.status, PsmKinematics::Status::Ok);
    ASSERT_LT((k.forward(ik.q) - p).norm(), 1e-9);
    ASSERT_NEAR(ik.q.q1, q.q1, 1e-9);
    ASSERT_NEAR(ik.q.q2, q.q2, 1e-9);
    ASSERT_NEAR(ik.q.q3, q.q3, 1e-9);
    ++checked;
  }
  EXPECT_GT(checked, 500);
  // Inside 45 mm of the RCM: refused, and the goal is not replaced.
  SimulatedPsm psm(exact(), kStart);
  const auto r = psm.servo_cp(Vec3(0, 0, -0.040));
  EXPECT_EQ(r.status, SimulatedPsm::CommandStatus::Refused);
  EXPECT_EQ(r.reason, PsmKinematics::Status::TooCloseToRcm);
  psm.advance_to(0.5);
  EXPECT_EQ(psm.goal(), kStart);
  // Beyond the pitch limit or the insertion range.
  EXPECT_EQ(psm.servo_cp(0.1 * Vec3(0, -std::sin(1.2), -std::cos(1.2))).reason, PsmKinematics::Status::JointLimit);
  EXPECT_EQ(psm.servo_cp(Vec3(0, 0, -0.30)).reason, PsmKinematics::Status::JointLimit);
  EXPECT_EQ(psm.servo_cp(Vec3(std::nan(""), 0, -0.1)).reason, PsmKinematics::Status::NonFinite);
  // Bad configuration.
  PsmConfig bad;
  bad.v_max = 0.0;
  EXPECT_THROW(SimulatedPsm(bad, kStart), std::invalid_argument);
}
