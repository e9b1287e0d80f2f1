// The hybrid force-position controller and the virtual surgeon step of Algorithm 1
// (docs/control.md, 2): the target advances exactly within epsilon, the free step never exceeds
// stride_max, the constrained step follows the configured option.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "frdac/control/dissipative_controller.hpp"
#include "frdac/control/virtual_surgeon.hpp"
#include "frdac/core/rng.hpp"

namespace frdac::control {
namespace {

std::vector<Vec3> line_targets(std::size_t n, double spacing, double height) {
  std::vector<Vec3> t;
  for (std::size_t i = 0; i < n; ++i) t.emplace_back(spacing * static_cast<double>(i), 0.0, height);
  return t;
}

TEST(VirtualSurgeon, ExperimentPresets) {
  EXPECT_DOUBLE_EQ(VirtualSurgeonConfig::static_experiment().epsilon, 0.008);
  EXPECT_DOUBLE_EQ(VirtualSurgeonConfig::dynamic_experiment().epsilon, 0.015);
  const VirtualSurgeonConfig c;
  EXPECT_EQ(c.hybrid.compliance, Vec3::Constant(1000.0));
  VirtualSurgeonConfig bad;
  bad.stride_max = 0.0;
  EXPECT_THROW(VirtualSurgeon{bad}, std::invalid_argument);
}

TEST(VirtualSurgeon, AdvancesExactlyWhenWithinEpsilon) {
  VirtualSurgeon vs;
  const auto targets = line_targets(3, 0.05, 0.0);
  const double eps = vs.config().epsilon;
  // At exactly epsilon: no advance (strict <).
  auto u = vs.update_target(targets, Vec3(0.0, eps, 0.0));
  EXPECT_TRUE(u.valid);
  EXPECT_FALSE(u.advanced);
  EXPECT_EQ(u.index, 0u);
  // Just inside: advance by exactly one, even if the tip is also within epsilon of the next target.
  u = vs.update_target(targets, Vec3(0.0, eps * (1.0 - 1e-9), 0.0));
  EXPECT_TRUE(u.advanced);
  EXPECT_EQ(u.index, 1u);
  EXPECT_EQ(u.target, targets[1]);
  EXPECT_NEAR(u.distance, (targets[1] - Vec3(0.0, eps * (1.0 - 1e-9), 0.0)).norm(), 1e-15);
  EXPECT_NEAR(u.v_mov.norm(), 1.0, 1e-15);
  // Far away: nothing changes.
  u = vs.update_target(targets, Vec3(0.0, 0.0, 1.0));
  EXPECT_FALSE(u.advanced);
  EXPECT_EQ(u.index, 1u);
  // Reach the last target: the run ends, and later steps are zero.
  u = vs.update_target(targets, targets[1]);
  EXPECT_EQ(u.index, 2u);
  EXPECT_FALSE(u.finished);
  u = vs.update_target(targets, targets[2] + Vec3(0.001, 0, 0));
  EXPECT_TRUE(u.finished);
  EXPECT_FALSE(u.advanced);
  EXPECT_EQ(u.index, 2u);
  const auto s = vs.step(targets[2], targets[2] + Vec3(0.001, 0, 0), false, Vec3::Zero());
  EXPECT_EQ(s.kind, StepKind::finished);
  EXPECT_EQ(s.dx, Vec3::Zero());
  vs.reset();
  EXPECT_EQ(vs.index(), 0u);
  EXPECT_FALSE(vs.finished());
}

// reach_when_blocked: a target behind an engaged constraint (deeper along its outward normal n than
// the tip) counts as reached once its offset across n is below epsilon; nothing else changes.
TEST(VirtualSurgeon, ReachesATargetBehindTheConstraintOnlyWhenBlockedAndAcrossWithinEpsilon) {
  VirtualSurgeonConfig c;  // epsilon 8 mm
  c.reach_when_blocked = true;
  const std::vector<Vec3> targets{Vec3(0.0, 0.0, 0.0), Vec3(0.05, 0.0, 0.0)};
  const Vec3 n(0.0, 0.0, 1.0);  // the tissue lies below: outward is +z
  // The tip is held 12 mm above the target (farther than epsilon), 5 mm across.
  const Vec3 tip(0.005, 0.0, 0.012);
  {
    VirtualSurgeon vs(c);
    const auto u = vs.update_target(targets, tip);  // not blocked: Algorithm 1's radius only
    EXPECT_FALSE(u.advanced);
    EXPECT_FALSE(u.reached_blocked);
  }
  {
    VirtualSurgeon vs(c);
    const auto u = vs.update_target(targets, tip, &n);
    EXPECT_TRUE(u.advanced);
    EXPECT_TRUE(u.reached_blocked);
    EXPECT_EQ(u.index, 1u);
  }
  {  // 9 mm across: beyond epsilon, not reached
    VirtualSurgeon vs(c);
    EXPECT_FALSE(vs.update_target(targets, Vec3(0.009, 0.0, 0.012), &n).advanced);
  }
  {  // the target in front of the constraint (the tip below it): the rule does not apply
    VirtualSurgeon vs(c);
    const Vec3 up(0.0, 0.0, -1.0);
    EXPECT_FALSE(vs.update_target(targets, tip, &up).advanced);
  }
  {  // within epsilon by Algorithm 1's rule: reached, and not by the blocked rule
    VirtualSurgeon vs(c);
    const auto u = vs.update_target(targets, Vec3(0.0, 0.0, 0.005), &n);
    EXPECT_TRUE(u.advanced);
    EXPECT_FALSE(u.reached_blocked);
  }
  {  // a non-unit or non-finite normal is ignored
    VirtualSurgeon vs(c);
    const Vec3 half(0.0, 0.0, 0.5), bad(std::nan(""), 0.0, 1.0);
    EXPECT_FALSE(vs.update_target(targets, tip, &half).advanced);
    EXPECT_FALSE(vs.update_target(targets, tip, &bad).advanced);
  }
  {  // off (Algorithm 1 literally): the normal changes nothing
    VirtualSurgeon vs;
    EXPECT_FALSE(vs.update_target(targets, tip, &n).advanced);
  }
  {  // the last target reached by the rule ends the run
    VirtualSurgeon vs(c);
    const std::vector<Vec3> one{Vec3::Zero()};
    const auto u = vs.update_target(one, tip, &n);
    EXPECT_TRUE(u.finished);
    EXPECT_TRUE(u.reached_blocked);
  }
}

TEST(VirtualSurgeon, AdvanceIsOnePerIterationAlongTheTrajectory) {
  VirtualSurgeon vs;
  const auto targets = line_targets(72, 0.001, 0.0);  // 1 mm apart: many within epsilon at once
  std::size_t last = 0;
  for (int it = 0; it < 200; ++it) {
    const auto u = vs.update_target(targets, Vec3::Zero());
    ASSERT_LE(u.index, last + 1);
    last = u.index;
  }
  EXPECT_EQ(last, 8u);  // targets 0..7 are within 8 mm of the origin; target 8 is at exactly 8 mm
}

TEST(VirtualSurgeon, FreeStepNeverExceedsStrideMax) {
  VirtualSurgeon vs;
  Rng rng(4);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  for (int i = 0; i < 10000; ++i) {
    const Vec3 tip(u(rng), u(rng), u(rng));
    const Vec3 target = tip + (i % 3 == 0 ? 0.01 : 1.0) * Vec3(u(rng), u(rng), u(rng));
    const auto s = vs.step(tip, target, false, Vec3::Zero());
    ASSERT_EQ(s.kind, StepKind::free);
    const double dist = (target - tip).norm();
    ASSERT_NEAR(s.dx.norm(), std::min(dist, vs.config().stride_max), 1e-15);
    if (dist > 0) { ASSERT_NEAR(s.dx.normalized().dot((target - tip).normalized()), 1.0, 1e-12); }
  }
  EXPECT_EQ(vs.step(Vec3::Zero(), Vec3::Zero(), false, Vec3::Zero()).dx, Vec3::Zero());
}

TEST(VirtualSurgeon, ConstrainedStepFollowsTheConfiguredOption) {
  const Vec3 tip = Vec3::Zero(), target(0.1, 0.0, 0.0);
  const Vec3 f(0.0, 3.0, 4.0);
  {
    VirtualSurgeon vs;  // default: stride_max * unit(S F)
    const auto s = vs.step(tip, target, true, f);
    EXPECT_EQ(s.kind, StepKind::constrained);
    EXPECT_NEAR((s.dx - 0.002 * Vec3(0.0, 0.6, 0.8)).norm(), 0.0, 1e-15);
  }
  {
    VirtualSurgeonConfig c;
    c.hybrid.compliance = Vec3(1000.0, 1000.0, 250.0);  // anisotropic S changes the direction
    VirtualSurgeon vs(c);
    const auto s = vs.step(tip, target, true, f);
    EXPECT_NEAR((s.dx - 0.002 * Vec3(0.0, 3000.0, 1000.0).normalized()).norm(), 0.0, 1e-15);
  }
  {
    VirtualSurgeonConfig c;
    c.hybrid.constrained_step = ConstrainedStep::unit_mm;
    VirtualSurgeon vs(c);
    EXPECT_NEAR(vs.step(tip, target, true, f).dx.norm(), 0.001, 1e-15);
  }
  {
    VirtualSurgeonConfig c;
    c.hybrid.constrained_step = ConstrainedStep::compliance_clipped;
    VirtualSurgeon vs(c);
    EXPECT_NEAR(vs.step(tip, target, true, f).dx.norm(), 0.002, 1e-15);                   // 5 m -> clipped
    EXPECT_NEAR(vs.step(tip, target, true, 1e-4 * f).dx.norm(), 1e-3 * 1000.0 * 5e-4, 1e-15);  // 0.5 mm
  }
  {
    VirtualSurgeon vs;  // violation with a zero force: the free step instead
    const auto s = vs.step(tip, target, true, Vec3::Zero());
    EXPECT_EQ(s.kind, StepKind::constrained_fallback);
    EXPECT_NEAR((s.dx - Vec3(0.002, 0, 0)).norm(), 0.0, 1e-15);
  }
}

TEST(VirtualSurgeon, ViolationFlagIsResetEveryIterationUnlessLatched) {
  const Vec3 tip = Vec3::Zero(), target(0.1, 0.0, 0.0), f(0.0, 0.0, 1.0);
  VirtualSurgeon vs;
  EXPECT_EQ(vs.step(tip, target, true, f).kind, StepKind::constrained);
  EXPECT_EQ(vs.step(tip, target, false, f).kind, StepKind::free);
  VirtualSurgeonConfig literal;
  literal.latch_violation = true;  // Algorithm 1 read literally
  VirtualSurgeon lv(literal);
  EXPECT_EQ(lv.step(tip, target, false, f).kind, StepKind::free);
  EXPECT_EQ(lv.step(tip, target, true, f).kind, StepKind::constrained);
  const auto s = lv.step(tip, target, false, f);
  EXPECT_TRUE(s.violation);
  EXPECT_EQ(s.kind, StepKind::constrained);
}

TEST(VirtualSurgeon, BadInputGivesAZeroStep) {
  VirtualSurgeon vs;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(vs.update_target({}, Vec3::Zero()).valid);
  const auto targets = line_targets(3, 0.05, 0.0);
  EXPECT_FALSE(vs.update_target(targets, Vec3(nan, 0, 0)).valid);
  EXPECT_EQ(vs.index(), 0u);
  EXPECT_EQ(vs.step(Vec3(nan, 0, 0), Vec3::Zero(), false, Vec3::Zero()).kind, StepKind::invalid);
  EXPECT_EQ(vs.step(Vec3::Zero(), Vec3::Zero(), true, Vec3(nan, 0, 0)).kind, StepKind::invalid);
}

TEST(VirtualSurgeon, ClosedLoopOverAPlaneKeepsTheToolNearDsafe) {
  // Targets 5 mm above a plane (inside d_safe = 10 mm). The ideal robot executes each step exactly.
  // The constrained step pushes the tool out along F_AC, so it hovers around d_safe and still ends.
  VirtualSurgeon vs;
  DissipativeController ctl;
  const auto targets = line_targets(30, 0.01, 0.005);
  Vec3 tip(-0.02, 0.0, 0.03);
  Vec3 last_dx = Vec3::Zero();
  double min_height = 1.0;
  int iterations = 0;
  for (; iterations < 5000 && !vs.finished(); ++iterations) {
    const auto tgt = vs.update_target(targets, tip);
    ASSERT_TRUE(tgt.valid);
    DissipativeInput in;
    in.d_min = tip.z();                  // plane z = 0
    in.v_pen = Vec3::UnitZ();            // tissue -> tool (PenAxis::tool)
    in.v_mov = tgt.v_mov;
    in.target_distance = tgt.distance;
    in.dx = last_dx;
    in.period = 1.0 / 43.48;             // the paper's loop rate
    const auto out = ctl.update(in);
    ASSERT_TRUE(out.ok());
    const bool violation = tip.z() <= ctl.config().d_safe;
    const auto s = vs.step(tip, tgt.target, violation, out.force);
    if (s.kind == StepKind::constrained) {
      ASSERT_GT(s.dx.z(), 0.0);  // pushed away from the tissue
    }
    tip += s.dx;
    last_dx = s.dx;
    min_height = std::min(min_height, tip.z());
  }
  EXPECT_TRUE(vs.finished());
  EXPECT_GE(min_height, ctl.config().d_safe - 2.0 * vs.config().stride_max);
}

}  // namespace
}  // namespace frdac::control
