// Tests of the dissipative energy-redirection controller; the IDs in the test names
// (docs/control.md, "Tests"): C1 zero force outside d_safe; C2 normal approach to a plane
// (F = sigma0 s + sigma1 u exactly); C3 Coulomb ceiling; C4 release without a damping spike;
// C5 motion gate; C6 tangential sliding at constant depth; C7 the force fades continuously across
// the transition region; C8 the force never points towards the anatomy; C12 Dupont's alpha_m and
// the 1-D elasto-plastic model; C13 deadband; C14 bad input and the tool exactly on the surface;
// C15 units and the paper's values; C17 equality with an independent Nearlab-rule implementation;
// C18 the v_pen sign convention is only a convention; I2 a breathing sphere against a static tool.
// Passivity (C9-C11) and the closed loop (C16) are in test_passivity.cpp.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include <Eigen/Geometry>

#include "frdac/control/dissipative_controller.hpp"
#include "frdac/control/dupont.hpp"
#include "frdac/control/units.hpp"
#include "frdac/core/rng.hpp"

namespace frdac::control {
namespace {

using namespace dissipative_flags;
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Input with the internal axis n (tool -> anatomy) for the default PenAxis::tool convention.
DissipativeInput input(double d_min, const Vec3& n, const Vec3& v_mov, const Vec3& dx, double T = 1e-3) {
  DissipativeInput in;
  in.d_min = d_min;
  in.v_pen = -n;  // Eq. (3): tissue -> tool
  in.v_mov = v_mov;
  in.dx = dx;
  in.period = T;
  return in;
}

/// Rotates n by `phi` towards a perpendicular direction.
Vec3 at_angle(const Vec3& n, double phi) {
  const Vec3 t = n.unitOrthogonal();
  return std::cos(phi) * n + std::sin(phi) * t;
}

/// Loads the element with `s` metres of inward motion at penetration p (many small steps).
void load(DissipativeController& c, const Vec3& n, double p, double s, std::size_t steps = 100) {
  const double d = c.config().d_safe - p;
  for (std::size_t i = 0; i < steps; ++i) (void)c.update(input(d, n, n, n * (s / static_cast<double>(steps))));
}

TEST(Dissipative, DefaultsAreThePapersValuesInSI) {  // C15 (values)
  const DissipativeConfig c;
  EXPECT_DOUBLE_EQ(c.sigma0, units::n_per_mm_to_n_per_m(0.7));
  EXPECT_DOUBLE_EQ(c.sigma1, units::ns_per_mm_to_ns_per_m(0.01));
  EXPECT_DOUBLE_EQ(c.coulomb_force, 10.5);
  EXPECT_DOUBLE_EQ(c.transition, units::mm_to_m(2.0));
  EXPECT_NEAR(c.phi_min, units::deg_to_rad(80.0), 1e-15);
  EXPECT_NEAR(c.phi_max, units::deg_to_rad(110.0), 1e-15);
  EXPECT_DOUBLE_EQ(c.d_safe, 0.010);
  EXPECT_NEAR(c.z_ss(), 0.015, 1e-15);
  EXPECT_TRUE(validate(c).empty());
}

TEST(Dissipative, UnitConversionsRoundTrip) {  // C15
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  for (int i = 0; i < 1000; ++i) {
    const double v = u(rng);
    EXPECT_NEAR(units::m_to_mm(units::mm_to_m(v)), v, 1e-12 * std::abs(v) + 1e-15);
    EXPECT_NEAR(units::n_per_m_to_n_per_mm(units::n_per_mm_to_n_per_m(v)), v, 1e-12 * std::abs(v) + 1e-15);
    EXPECT_NEAR(units::ns_per_m_to_ns_per_mm(units::ns_per_mm_to_ns_per_m(v)), v, 1e-12 * std::abs(v) + 1e-15);
    EXPECT_NEAR(units::rad_to_deg(units::deg_to_rad(v)), v, 1e-12 * std::abs(v) + 1e-15);
  }
  EXPECT_DOUBLE_EQ(units::n_per_mm_to_n_per_m(0.7), 700.0);
  EXPECT_DOUBLE_EQ(units::ns_per_mm_to_ns_per_m(0.01), 10.0);
}

TEST(Dissipative, InvalidConfigIsRejectedAtConstruction) {
  DissipativeConfig c;
  c.sigma0 = 0.0;
  EXPECT_FALSE(validate(c).empty());
  EXPECT_THROW(DissipativeController{c}, std::invalid_argument);
  c = {};
  c.phi_min = c.phi_max;
  EXPECT_THROW(DissipativeController{c}, std::invalid_argument);
  c = {};
  c.theta_f = 0.5 * kPi;
  EXPECT_THROW(DissipativeController{c}, std::invalid_argument);
  c = {};
  c.breakaway_ratio = 0.0;
  EXPECT_THROW(DissipativeController{c}, std::invalid_argument);
}

TEST(Dissipative, C1_ZeroForceOutsideDsafe) {
  DissipativeController c;
  Rng rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::uniform_real_distribution<double> d(0.0, 0.2);
  const Vec3 n = Vec3::UnitZ() * -1.0;
  for (int i = 0; i < 10000; ++i) {
    if (i % 100 == 0) load(c, n, 0.005, 0.004, 10);  // stored energy, then leave the region
    const Vec3 dx = 0.003 * Vec3(u(rng), u(rng), u(rng));
    const Vec3 axis = Vec3(u(rng), u(rng), u(rng));
    const auto out = c.update(input(c.config().d_safe + d(rng), axis.normalized(), Vec3(u(rng), u(rng), u(rng)), dx));
    ASSERT_TRUE(out.ok());
    ASSERT_EQ(out.regime, Regime::off);
    ASSERT_EQ(out.force, Vec3::Zero());
    ASSERT_EQ(out.z, Vec3::Zero());
    ASSERT_EQ(c.z(), Vec3::Zero());
    ASSERT_GE(out.dissipation, 0.0);
  }
  // Exactly at d_safe counts as outside (p = 0); no surface in range too.
  load(c, n, 0.005, 0.004, 10);
  EXPECT_EQ(c.update(input(c.config().d_safe, n, n, n * 1e-4)).force, Vec3::Zero());
  load(c, n, 0.005, 0.004, 10);
  DissipativeInput none;
  none.none_in_range = true;
  const auto out = c.update(none);
  EXPECT_TRUE(out.ok());
  EXPECT_EQ(out.regime, Regime::off);
  EXPECT_EQ(out.force, Vec3::Zero());
}

TEST(Dissipative, C2_NormalApproachToAPlane) {
  DissipativeController c;
  const Vec3 n = Vec3(1.0, -2.0, 0.5).normalized();  // tool -> anatomy
  const double speed = 0.01;                          // [m/s]
  const double T = 1e-3;
  const double step = speed * T;
  const double d_safe = c.config().d_safe;
  double s = 0.0;
  int active = 0;
  for (int k = -20; k <= 800; ++k) {  // p goes from -0.2 mm to +8 mm
    const double d = d_safe - static_cast<double>(k) * step;
    const auto out = c.update(input(d, n, n, n * step, T));
    ASSERT_TRUE(out.ok());
    if (d_safe - d <= 0.0) {
      ASSERT_EQ(out.force, Vec3::Zero());
      continue;
    }
    s += step;
    ++active;
    ASSERT_LE(s, out.ceiling);  // never clamped in this test
    const double expected = c.config().sigma0 * s + c.config().sigma1 * speed;
    ASSERT_NEAR(out.force.norm(), expected, 1e-9) << "k=" << k;
    ASSERT_NEAR((out.force + expected * n).norm(), 0.0, 1e-9) << "force must point along -n";
    ASSERT_EQ(out.regime, Regime::elastic);
  }
  EXPECT_EQ(active, 800);
}

TEST(Dissipative, C3_CoulombCeiling) {
  DissipativeConfig cfg;
  cfg.d_safe = 0.050;
  DissipativeController c(cfg);
  const Vec3 n = -Vec3::UnitY();
  const double step = 1e-5;
  double s = 0.0;
  bool saturated = false;
  for (int k = 1; k <= 4000; ++k) {  // 40 mm of inward motion
    const double p = static_cast<double>(k) * step;
    const auto out = c.update(input(cfg.d_safe - p, n, n, n * step));
    s += step;
    const double elastic = cfg.sigma0 * out.z.norm();
    ASSERT_LE(elastic, cfg.coulomb_force * (1.0 + 1e-12));
    ASSERT_LE(out.damping_force.norm(), cfg.coulomb_force * (1.0 + 1e-12));
    if (s >= cfg.z_ss() + 2 * step) {
      saturated = true;
      ASSERT_NEAR(elastic, cfg.coulomb_force, 1e-9);
      ASSERT_EQ(out.regime, Regime::slip);
      ASSERT_NEAR(out.force.norm(), cfg.coulomb_force, 1e-9);  // no further growth, no damping in slip
    }
  }
  EXPECT_TRUE(saturated);
}

TEST(Dissipative, C4_ReleaseWithoutDampingSpike) {
  DissipativeController c;
  const Vec3 n = Vec3::UnitX();
  load(c, n, 0.005, 0.005);
  ASSERT_NEAR(c.z().norm(), 0.005, 1e-12);
  const auto out = c.update(input(0.005, n, -n, -n * 1e-4));  // phi = 180 deg, moving out
  EXPECT_EQ(out.regime, Regime::released);
  EXPECT_EQ(out.z, Vec3::Zero());
  EXPECT_EQ(out.force, Vec3::Zero());
  EXPECT_EQ(out.damping_force, Vec3::Zero());
  // All the stored energy is dissipated in that tick (D = sigma0 z.(a - z) + sigma0/2 |z - z_prev|^2 with z = 0).
  EXPECT_NEAR(out.dissipation, 0.5 * 700.0 * 0.005 * 0.005, 1e-9);
  // A raw finite difference of v_act would have given sigma1 |z| / T = 50 N here.
}

TEST(Dissipative, C5_MotionGate) {
  const DissipativeController probe;
  EXPECT_DOUBLE_EQ(probe.gate(79.0 * kDeg), 1.0);
  EXPECT_NEAR(probe.gate(95.0 * kDeg), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(probe.gate(111.0 * kDeg), 0.0);
  double prev = 1.0;
  for (int i = 0; i <= 18000; ++i) {  // continuous and monotone on [0, 180] deg
    const double w = probe.gate(i * 0.01 * kDeg);
    ASSERT_LE(w, prev + 1e-15);
    ASSERT_LE(prev - w, 0.01 * kDeg * kPi / (2.0 * 30.0 * kDeg) + 1e-12);  // |w'| <= pi / (2 (phi_max - phi_min))
    prev = w;
  }
  const double s0 = 0.005;
  for (double phi_deg : {0.0, 79.0, 85.0, 90.0, 95.0, 100.0, 105.0, 109.0, 111.0, 150.0, 180.0}) {
    DissipativeController c;
    const Vec3 n = Vec3(0.3, 0.4, -0.866).normalized();
    load(c, n, 0.004, s0);
    const auto out = c.update(input(c.config().d_safe - 0.004, n, at_angle(n, phi_deg * kDeg), Vec3::Zero()));
    const double expected = std::min(s0, c.gate(phi_deg * kDeg) * c.config().z_ss());
    EXPECT_NEAR(out.z.norm(), expected, 1e-12) << phi_deg;
    EXPECT_NEAR(out.gate, c.gate(phi_deg * kDeg), 1e-15);
  }
}

TEST(Dissipative, C6_TangentialSlidingAtConstantDepth) {
  DissipativeController c;
  const Vec3 n = -Vec3::UnitZ();
  const double p = 0.005;
  load(c, n, p, 0.005);
  const Vec3 t = Vec3::UnitX();
  const auto first = c.update(input(c.config().d_safe - p, n, t, t * 1e-4));
  for (int k = 0; k < 500; ++k) {
    const auto out = c.update(input(c.config().d_safe - p, n, t, t * 1e-4));
    ASSERT_NEAR(out.z.norm(), 0.005, 1e-12);
    ASSERT_NEAR((out.force - first.force).norm(), 0.0, 1e-12);
    ASSERT_NEAR(out.force.dot(t), 0.0, 1e-12);  // no tangential drag for theta_f = 0
    ASSERT_NEAR(out.force.norm(), 700.0 * 0.005, 1e-9);
  }
  // With a friction cone there is tangential drag, and |z| stays below the ceiling.
  DissipativeConfig cfg;
  cfg.theta_f = 0.4;
  DissipativeController cone(cfg);
  load(cone, n, p, 0.005);
  double drag = 0.0, normal = 0.0;
  for (int k = 0; k < 500; ++k) {
    const auto out = cone.update(input(cfg.d_safe - p, n, t, t * 1e-4));
    ASSERT_LE(out.z.norm(), out.ceiling * (1 + 1e-12));
    ASSERT_LE(out.force.dot(n), 1e-12);
    drag = -out.force.dot(t);
    normal = -out.force.dot(n);
  }
  EXPECT_GT(drag, 0.1);                                // opposes the motion
  EXPECT_NEAR(std::atan2(drag, normal), 0.4, 1e-6);    // on the cone boundary
  EXPECT_NEAR(cone.z().norm(), cone.gate(0.5 * kPi) * cfg.z_ss(), 1e-12);  // after 50 mm: at the ceiling w(90 deg) z_ss
}

TEST(Dissipative, C7_TransitionFadesContinuously) {
  DissipativeController c;
  const Vec3 n = Vec3::UnitY();
  load(c, n, 0.005, 0.005);
  double prev_force = c.update(input(c.config().d_safe - 0.005, n, n, Vec3::Zero())).force.norm();
  const double dp = 1e-6;
  for (double p = 0.005; p > -0.001; p -= dp) {
    const auto out = c.update(input(c.config().d_safe - p, n, n, Vec3::Zero()));
    const double f = out.force.norm();
    ASSERT_LE(std::abs(f - prev_force), 700.0 * (0.015 / 0.002) * dp * 1.0001 + 1e-12) << p;
    ASSERT_LE(f, prev_force + 1e-12);  // falls monotonically as the surface recedes
    if (p <= 0.0) { ASSERT_EQ(f, 0.0); }
    prev_force = f;
  }
  EXPECT_EQ(prev_force, 0.0);
}

TEST(Dissipative, C8_ForceNeverPointsTowardsTheAnatomy) {
  Rng rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int variant = 0; variant < 4; ++variant) {
    DissipativeConfig cfg;
    cfg.theta_f = variant % 2 ? 0.6 : 0.0;
    cfg.breakaway_ratio = variant / 2 ? 0.5 : 1.0;
    DissipativeController c(cfg);
    Vec3 n = Vec3(u(rng), u(rng), u(rng)).normalized();
    for (int k = 0; k < 20000; ++k) {
      n = (n + 0.2 * Vec3(u(rng), u(rng), u(rng))).normalized();
      const double d = cfg.d_safe + 0.012 * u(rng);
      const auto out = c.update(input(d, n, Vec3(u(rng), u(rng), u(rng)), 0.002 * Vec3(u(rng), u(rng), u(rng))));
      ASSERT_LE(out.force.dot(n), 1e-12);
      ASSERT_LE(out.damping_force.dot(n), 1e-12);
    }
  }
}

TEST(Dissipative, C12_DupontAlphaFunction) {
  const double z_ba = 0.010, z_max = 0.015;
  EXPECT_EQ(dupont_alpha_m(0.0, z_ba, z_max), 0.0);
  EXPECT_EQ(dupont_alpha_m(z_ba, z_ba, z_max), 0.0);
  EXPECT_EQ(dupont_alpha_m(z_max, z_ba, z_max), 1.0);
  EXPECT_EQ(dupont_alpha_m(0.02, z_ba, z_max), 1.0);
  EXPECT_NEAR(dupont_alpha_m(0.5 * (z_ba + z_max), z_ba, z_max), 0.5, 1e-15);
  double prev = 0.0, prev_slope = 0.0;
  const double h = 1e-7;
  for (double u = z_ba - 0.001; u <= z_max + 0.001; u += h) {
    const double a = dupont_alpha_m(u, z_ba, z_max);
    ASSERT_GE(a, prev - 1e-15);  // monotone
    const double slope = (a - prev) / h;
    ASSERT_LE(std::abs(slope - prev_slope), 1e-3 * 0.5 * kPi / (z_max - z_ba) + 1.0);  // C^1: no jump in slope
    prev = a;
    prev_slope = slope;
  }
  ElastoPlastic1d model;
  EXPECT_EQ(model.alpha(0.012, -1.0), 0.0);  // sign mismatch: elastic unloading
  EXPECT_GT(model.alpha(0.012, 1.0), 0.0);
  EXPECT_GT(model.alpha(-0.012, -1.0), 0.0);
}

TEST(Dissipative, C12_DupontNoDriftBelowBreakawayAndSteadySliding) {
  ElastoPlastic1dConfig cfg;
  cfg.sigma2 = 2.0;
  ElastoPlastic1d model(cfg);
  const double T = 1e-3;
  double x = 0.0;
  for (int k = 1; k <= 20000; ++k) {  // 8 mm amplitude < z_ba = 10 mm
    const double xn = 0.008 * std::sin(2 * kPi * 1.0 * k * T);
    (void)model.step(xn - x, T);
    x = xn;
    ASSERT_NEAR(model.anchor(), 0.0, 1e-12) << "the anchor must not drift below breakaway";
  }
  ElastoPlastic1d slide(cfg);
  const double v = 0.02;
  double f = 0.0;
  for (int k = 0; k < 50000; ++k) f = slide.step(v * T, T);  // 1 m of sliding: z -> z_ss exponentially
  EXPECT_NEAR(f, cfg.coulomb_force + cfg.sigma2 * v, 1e-9);
}

TEST(Dissipative, C13_DeadbandJitterNeverFlipsTheRegime) {
  DissipativeController c;
  const Vec3 n = -Vec3::UnitZ();
  load(c, n, 0.005, 0.004);
  Rng rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 5000; ++k) {
    // Tip sitting on its target: v_mov is noise, |target - tip| = 1e-7 m < the deadband.
    auto in = input(c.config().d_safe - 0.005, n, Vec3(u(rng), u(rng), u(rng)), 1e-7 * Vec3(u(rng), u(rng), u(rng)));
    in.target_distance = 1e-7;
    const auto out = c.update(in);
    ASSERT_EQ(out.regime, Regime::elastic);
    ASSERT_TRUE(out.flags & kGateHeld);
    ASSERT_DOUBLE_EQ(out.gate, 1.0);
    ASSERT_NEAR(out.z.norm(), 0.004, 1e-5);
  }
}

TEST(Dissipative, C14_BadInputGivesZeroForceAndAFlag) {
  const Vec3 n = Vec3::UnitZ();
  auto loaded = [&] {
    DissipativeController c;
    load(c, n, 0.005, 0.004);
    return c;
  };
  struct Case {
    const char* what;
    DissipativeInput in;
    std::uint32_t flag;
  };
  const double d = 0.005;
  std::vector<Case> cases;
  {
    auto in = input(kNaN, n, n, Vec3::Zero());
    cases.push_back({"d_min NaN", in, kBadDistance});
    in.d_min = kInf;
    cases.push_back({"d_min +inf", in, kBadDistance});
    in.d_min = -kInf;
    cases.push_back({"d_min -inf", in, kBadDistance});
  }
  cases.push_back({"zero v_pen away from the surface", input(d, Vec3::Zero(), n, Vec3::Zero()), kBadAxis});
  cases.push_back({"NaN v_pen", input(d, Vec3::Constant(kNaN), n, Vec3::Zero()), kBadAxis});
  cases.push_back({"zero v_mov", input(d, n, Vec3::Zero(), Vec3::Zero()), kBadMotion});
  cases.push_back({"NaN v_mov", input(d, n, Vec3::Constant(kNaN), Vec3::Zero()), kBadMotion});
  cases.push_back({"zero period", input(d, n, n, Vec3::Zero(), 0.0), kBadPeriod});
  cases.push_back({"negative period", input(d, n, n, Vec3::Zero(), -1e-3), kBadPeriod});
  cases.push_back({"NaN period", input(d, n, n, Vec3::Zero(), kNaN), kBadPeriod});
  cases.push_back({"NaN dx", input(d, n, n, Vec3(kNaN, 0, 0)), kBadDisplacement});
  cases.push_back({"inf dx", input(d, n, n, Vec3(0, kInf, 0)), kBadDisplacement});
  for (const auto& cs : cases) {
    DissipativeController c = loaded();
    const Vec3 z_before = c.z();
    DissipativeOutput out;
    EXPECT_NO_THROW(out = c.update(cs.in)) << cs.what;
    EXPECT_EQ(out.status, DissipativeStatus::bad_input) << cs.what;
    EXPECT_EQ(out.regime, Regime::error) << cs.what;
    EXPECT_TRUE(out.flags & cs.flag) << cs.what;
    EXPECT_EQ(out.force, Vec3::Zero()) << cs.what;
    EXPECT_TRUE(out.z.allFinite() && std::isfinite(out.dissipation) && std::isfinite(out.stored_energy)) << cs.what;
    EXPECT_EQ(c.z(), z_before) << cs.what << ": the state is held";
    // The next good tick continues normally.
    const auto next = c.update(input(c.config().d_safe - 0.005, n, n, Vec3::Zero()));
    EXPECT_TRUE(next.ok()) << cs.what;
    EXPECT_NEAR(next.force.norm(), 700.0 * 0.004, 1e-9) << cs.what;
  }
}

TEST(Dissipative, C14_ToolExactlyOnTheSurface) {
  const Vec3 n = Vec3::UnitZ();
  // With a history, the last valid axis is reused (C14 fallback) and flagged.
  DissipativeController c;
  load(c, n, 0.005, 0.004);
  const auto out = c.update(input(0.0, Vec3::Zero(), n, n * 1e-4));
  EXPECT_TRUE(out.ok());
  EXPECT_TRUE(out.flags & kAxisFallback);
  EXPECT_NEAR((out.axis - n).norm(), 0.0, 1e-15);
  EXPECT_LT(out.force.dot(n), 0.0);
  // NaN v_pen from 0/0 (the caller dividing the zero closest-pair vector by d_min = 0) as well.
  const auto nan_out = c.update(input(0.0, Vec3::Constant(kNaN), n, Vec3::Zero()));
  EXPECT_TRUE(nan_out.ok());
  EXPECT_TRUE(nan_out.flags & kAxisFallback);
  // Without a history there is no axis: zero force and kBadAxis.
  DissipativeController fresh;
  const auto none = fresh.update(input(0.0, Vec3::Zero(), n, n * 1e-4));
  EXPECT_FALSE(none.ok());
  EXPECT_TRUE(none.flags & kBadAxis);
  EXPECT_EQ(none.force, Vec3::Zero());
  // The literal reading (fallback disabled): zero force and a flag even with a history.
  DissipativeConfig literal;
  literal.use_last_axis_on_contact = false;
  DissipativeController strict(literal);
  load(strict, n, 0.005, 0.004);
  const auto s = strict.update(input(0.0, Vec3::Zero(), n, Vec3::Zero()));
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(s.flags & kBadAxis);
  EXPECT_EQ(s.force, Vec3::Zero());
}

TEST(Dissipative, DeadbandWithoutHistoryNeedsAValidVmov) {
  DissipativeController c;
  auto in = input(0.005, Vec3::UnitZ(), Vec3::Zero(), Vec3::Zero());
  in.target_distance = 0.0;
  EXPECT_FALSE(c.update(in).ok());  // no previous angle to hold
  in.v_mov = Vec3::UnitZ();
  EXPECT_TRUE(c.update(in).ok());
  in.v_mov = Vec3::Zero();
  const auto held = c.update(in);  // now the previous angle is held
  EXPECT_TRUE(held.ok());
  EXPECT_TRUE(held.flags & kGateHeld);
}

/// Independent implementation of the Nearlab "plastic with motion redirection" rule
/// (docs/control.md, 1): add the displacement; compare its angle with the (ramped) cone angle; inside, clamp
/// to the Coulomb length; outside, take the component along the penetration vector rotated towards
/// the state by the cone angle, clamped to [0, Coulomb length].
Vec3 nearlab_update(const Vec3& state, const Vec3& dx, const Vec3& pen, double cone, double max_len) {
  const Vec3 s = state + dx;
  const double sn = s.norm();
  if (sn == 0.0) return s;
  const double angle = std::acos(std::clamp(s.dot(pen) / sn, -1.0, 1.0));
  if (angle <= cone) return sn > max_len ? Vec3(s * (max_len / sn)) : s;
  const Vec3 axis = pen.cross(s);
  Vec3 boundary = pen;
  if (axis.norm() > 1e-300) boundary = Eigen::AngleAxisd(cone, axis.normalized()) * pen;
  const double comp = s.dot(boundary);
  if (comp <= 0.0) return Vec3::Zero();
  return std::min(comp, max_len) * boundary;
}

TEST(Dissipative, C17_MatchesTheNearlabRule) {
  DissipativeConfig cfg;
  cfg.theta_f = 0.4;
  cfg.motion_gate = false;
  cfg.ramp_ceiling = false;
  Rng rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int run = 0; run < 200; ++run) {
    DissipativeController c(cfg);
    Vec3 ref = Vec3::Zero();
    Vec3 n = Vec3(u(rng), u(rng), u(rng)).normalized();
    double d = cfg.d_safe - 0.001;
    for (int k = 0; k < 500; ++k) {
      n = (n + 0.1 * Vec3(u(rng), u(rng), u(rng))).normalized();
      d = std::clamp(d + 0.0005 * u(rng), 0.0, cfg.d_safe - 1e-6);  // stay inside: p in (0, d_safe]
      const Vec3 dx = 0.001 * Vec3(u(rng), u(rng), u(rng));
      const auto out = c.update(input(d, n, Vec3(u(rng), u(rng), u(rng)), dx));
      const double lambda = std::clamp((cfg.d_safe - d) / cfg.transition, 0.0, 1.0);
      ref = nearlab_update(ref, dx, n, 0.4 * lambda, cfg.z_ss());
      ASSERT_NEAR((out.z - ref).norm(), 0.0, 1e-12) << "run " << run << " tick " << k;
    }
  }
}

TEST(Dissipative, C18_SignConventionIsOnlyAConvention) {
  DissipativeConfig tool_cfg;
  tool_cfg.v_pen_points_to = PenAxis::tool;
  DissipativeConfig tissue_cfg;
  tissue_cfg.v_pen_points_to = PenAxis::tissue;
  DissipativeController a(tool_cfg), b(tissue_cfg);
  Rng rng(18);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Vec3 n = Vec3::UnitZ();
  for (int k = 0; k < 20000; ++k) {
    n = (n + 0.1 * Vec3(u(rng), u(rng), u(rng))).normalized();
    auto in = input(tool_cfg.d_safe + 0.01 * u(rng), n, Vec3(u(rng), u(rng), u(rng)), 0.001 * Vec3(u(rng), u(rng), u(rng)));
    const auto fa = a.update(in);
    in.v_pen = n;  // flipped v_pen for the other convention
    const auto fb = b.update(in);
    ASSERT_EQ(fa.force, fb.force);
    ASSERT_EQ(fa.z, fb.z);
  }
}

TEST(Dissipative, ProjectionIsTheEuclideanProjectionOntoConeAndBall) {
  // Compare the closed form with a brute-force minimiser over samples of the set.
  Rng rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 300; ++i) {
    const Vec3 axis = Vec3(u(rng), u(rng), u(rng)).normalized();
    const double theta = 0.7 * (u(rng) + 1.0) * 0.5;
    const double zeta = 0.5 + 0.5 * u(rng);
    const Vec3 a = Vec3(u(rng), u(rng), u(rng));
    const Vec3 p = DissipativeController::project(a, axis, theta, zeta);
    // p is in the set
    ASSERT_LE(p.norm(), zeta + 1e-12);
    if (p.norm() > 1e-12) { ASSERT_LE(std::acos(std::clamp(p.normalized().dot(axis), -1.0, 1.0)), theta + 1e-9); }
    // and no sampled point of the set is closer to a
    const Vec3 t1 = axis.unitOrthogonal();
    const Vec3 t2 = axis.cross(t1);
    const double best = (a - p).norm();
    for (int r = 0; r <= 20; ++r)
      for (int pa = 0; pa <= 20; ++pa)
        for (int az = 0; az < 36; ++az) {
          const double rr = zeta * r / 20.0, psi = theta * pa / 20.0, ph = 2 * kPi * az / 36.0;
          const Vec3 q = rr * (std::cos(psi) * axis + std::sin(psi) * (std::cos(ph) * t1 + std::sin(ph) * t2));
          ASSERT_GE((a - q).norm(), best - 1e-12);
        }
  }
}

TEST(Dissipative, I2_BreathingSphereWithAStaticTool) {
  // Analytic sphere of radius R(t) at the origin; the tool sits still at |x| = 19 mm.
  const Vec3 tool(0.0, 0.0, 0.019);
  const Vec3 n = -Vec3::UnitZ();  // tool -> anatomy
  auto run = [&](bool relative) {
    DissipativeConfig cfg;
    cfg.relative_motion = relative;
    DissipativeController c(cfg);
    double r_prev = 0.010;
    double max_force = 0.0;
    for (int k = 1; k <= 2000; ++k) {  // 1 Hz breathing, 3 mm amplitude
      const double r = 0.010 + 0.003 * (0.5 - 0.5 * std::cos(2 * kPi * k * 1e-3));
      auto in = input(tool.z() - r, n, n, Vec3::Zero());
      in.dx_surface = (r - r_prev) * Vec3::UnitZ();
      r_prev = r;
      max_force = std::max(max_force, c.update(in).force.norm());
    }
    return max_force;
  };
  EXPECT_EQ(run(false), 0.0) << "passive: a static tool gets no force from approaching tissue";
  EXPECT_GT(run(true), 0.5) << "relative-motion mode reacts to the tissue approach";
}

TEST(Dissipative, EnergyLedgerMatchesTheOutputs) {
  DissipativeController c;
  Rng rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double delivered = 0.0, dissipated = 0.0, max_prefix = -kInf;
  Vec3 n = Vec3::UnitX();
  for (int k = 0; k < 5000; ++k) {
    n = (n + 0.05 * Vec3(u(rng), u(rng), u(rng))).normalized();
    const auto out = c.update(input(0.01 + 0.008 * u(rng), n, Vec3(u(rng), u(rng), u(rng)), 0.001 * Vec3(u(rng), u(rng), u(rng))));
    delivered += out.delivered_energy;
    dissipated += out.dissipation;
    max_prefix = std::max(max_prefix, delivered);
    ASSERT_NEAR(out.delivered_energy, out.force.dot(out.dx_port), 1e-18);
    ASSERT_NEAR(out.stored_energy, 0.5 * 700.0 * out.z.squaredNorm(), 1e-18);
  }
  EXPECT_DOUBLE_EQ(c.ledger().delivered, delivered);
  EXPECT_DOUBLE_EQ(c.ledger().dissipated, dissipated);
  EXPECT_DOUBLE_EQ(c.ledger().max_prefix, max_prefix);
  EXPECT_EQ(c.ledger().ticks, 5000u);
  EXPECT_LE(c.ledger().max_identity_residual, 1e-12);
  EXPECT_LE(c.ledger().max_prefix, 1e-12);
  c.reset();
  EXPECT_EQ(c.ledger().ticks, 0u);
  EXPECT_EQ(c.z(), Vec3::Zero());
}

}  // namespace
}  // namespace frdac::control
