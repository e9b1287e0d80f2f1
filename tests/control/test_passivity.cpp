// Passivity tests of the dissipative controller; the IDs in the test names (docs/control.md,
// "Tests"): C9 no net energy delivered at any prefix, and the energy identity; C10 D_k >= 0;
// C11 F_d . dx <= 0; C8 (force never towards the anatomy) on the same random runs; C16 the
// closed-loop sampled-data check.

#include <gtest/gtest.h>

#include <cmath>

#include "frdac/control/dissipative_controller.hpp"
#include "frdac/control/passivity.hpp"

namespace frdac::control {
namespace {

TEST(Passivity, C9_C10_C11_TenThousandRandomRunsAtEveryPrefix) {
  const PassivityResult r = random_passivity_study(20251213, 10000);
  EXPECT_EQ(r.runs, 10000u);
  EXPECT_EQ(r.ticks, 10000u * 400u);
  // The excitation must actually load the element, or the test could not fail.
  EXPECT_GT(r.active_ticks, r.ticks / 4);
  EXPECT_GT(r.engaged_ticks, r.ticks / 8);
  EXPECT_GT(r.max_force, 5.0);
  EXPECT_TRUE(r.all_finite);
  EXPECT_LE(r.max_prefix_energy, 1e-12) << "C9: energy delivered at the worst prefix [J]";
  EXPECT_LE(r.max_identity_residual, 1e-12) << "C9: sigma0 z.dx = dV + D";
  EXPECT_GE(r.min_dissipation, -1e-15) << "C10: D_k >= 0 (Dupont variants included)";
  EXPECT_LE(r.max_damping_power, 1e-15) << "C11: F_d . dx <= 0";
  EXPECT_LE(r.max_force_into_tissue, 1e-12) << "C8: F_AC . n <= 0";
}

TEST(Passivity, HarnessIsDeterministic) {
  const PassivityResult a = random_passivity_study(7, 50);
  const PassivityResult b = random_passivity_study(7, 50);
  EXPECT_EQ(a.max_prefix_energy, b.max_prefix_energy);
  EXPECT_EQ(a.active_ticks, b.active_ticks);
  EXPECT_EQ(a.max_force, b.max_force);
}

/// C16: mass m, physical damping b, a user PD pulling towards a target inside the forbidden region;
/// the controller's force of tick k acts (zero-order hold) during tick k + 1.
struct ClosedLoopResult {
  double max_energy = 0.0;       // kinetic + user potential + stored [J]
  double initial_energy = 0.0;
  double final_speed = 0.0;      // max |v| over the last second [m/s]
  double final_spread = 0.0;     // position spread over the last second [m]
  Vec3 final_force = Vec3::Zero();
  Vec3 final_user_force = Vec3::Zero();
  double max_force = 0.0;
};

ClosedLoopResult closed_loop(const Vec3& target, double kp, double kd, double seconds = 10.0) {
  const double m = 0.5, b = 1.0, T = 1e-3;
  DissipativeController ctl;
  const Vec3 n = -Vec3::UnitZ();  // tissue surface z = 0 below the tool; n tool -> anatomy
  Vec3 x(0.0, 0.0, 0.03), v = Vec3::Zero(), f_ac = Vec3::Zero();
  ClosedLoopResult r;
  const double potential0 = 0.5 * kp * (x - target).squaredNorm();
  r.initial_energy = potential0;
  const auto steps = static_cast<int>(seconds / T);
  Vec3 lo = Vec3::Constant(1e9), hi = Vec3::Constant(-1e9);
  for (int k = 0; k < steps; ++k) {
    const Vec3 f_user = kp * (target - x) - kd * v;
    const Vec3 acc = (f_user + f_ac - b * v) / m;
    v += acc * T;  // semi-implicit Euler
    const Vec3 dx = v * T;
    x += dx;
    DissipativeInput in;
    in.d_min = x.z();
    in.v_pen = -n;
    in.v_mov = target - x;
    in.target_distance = (target - x).norm();
    in.dx = dx;
    in.period = T;
    const auto out = ctl.update(in);
    f_ac = out.force;
    const double e = 0.5 * m * v.squaredNorm() + 0.5 * kp * (x - target).squaredNorm() + out.stored_energy;
    r.max_energy = std::max(r.max_energy, e);
    r.max_force = std::max(r.max_force, f_ac.norm());
    if (k >= steps - 1000) {
      r.final_speed = std::max(r.final_speed, v.norm());
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
  }
  r.final_spread = (hi - lo).norm();
  r.final_force = f_ac;
  r.final_user_force = kp * (target - x);
  return r;
}

TEST(Passivity, C16_ClosedLoopSampledData) {
  // Straight in: the user pulls 20 mm into the tissue with 500 N/m (15 N at the boundary > F_c).
  for (const Vec3& target : {Vec3(0.0, 0.0, -0.020), Vec3(0.0, 0.0, 0.002), Vec3(0.03, -0.01, -0.01)}) {
    const auto r = closed_loop(target, 500.0, 5.0);
    EXPECT_LE(r.max_energy, r.initial_energy * (1.0 + 1e-9)) << "total energy bounded by the initial energy";
    EXPECT_LT(r.final_speed, 1e-6) << "no limit cycle";
    EXPECT_LT(r.final_spread, 1e-6) << "no limit cycle";
    EXPECT_LE(r.final_force.norm(), 10.5 + 1e-9) << "equilibrium force <= F_c";
    // At rest the controller balances the user's normal pull (the tangential part slips freely).
    EXPECT_NEAR(r.final_force.z() + r.final_user_force.z(), 0.0, 1e-3);
    EXPECT_LE(r.max_force, 2.0 * 10.5) << "F <= F_c + |F_d| <= 2 F_c";
  }
}

}  // namespace
}  // namespace frdac::control
