// Tests of the Rydén proxy baseline; the IDs in the test names (docs/control.md, "Tests"):
//  T1 free space; T2/T3 resting offset and force on a dense plane; T4 forbidden-region offset and
//  the FR = plain(r + r_f) identity; T5 no pop-through; T6 lateral tracking; T7 convex sphere;
//  T8 gaps; T9 streaming surface; T10 termination and bounds; T11 rigid-motion invariance;
//  T12 determinism; T13 outlier (characterisation); T14 noise and chattering (regression bounds);
//  T15 Mode B; T16 wiring to the shared controller. Plus bad input and the k-d tree vs brute force.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "frdac/control/baseline_wiring.hpp"
#include "frdac/control/ryden_proxy.hpp"
#include "frdac/core/rng.hpp"
#include "frdac/core/transforms.hpp"

namespace frdac::control {
namespace {

constexpr double mm = 1e-3;
constexpr double kDeg = std::numbers::pi / 180.0;

std::vector<Vec3> grid_plane(int n, double h, double z = 0.0, double x_min = -1e9, double x_max = 1e9) {
  std::vector<Vec3> p;
  const double half = 0.5 * (n - 1) * h;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = -half + i * h;
      if (x < x_min - 1e-12 || x > x_max + 1e-12) continue;
      p.emplace_back(x, -half + j * h, z);
    }
  return p;
}
std::vector<Vec3> dense_plane(double z = 0.0) { return grid_plane(101, 1.0 * mm, z); }

std::vector<Vec3> fibonacci_sphere(std::size_t n, double radius) {
  std::vector<Vec3> p;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (std::size_t i = 0; i < n; ++i) {
    const double y = 1.0 - 2.0 * (static_cast<double>(i) + 0.5) / static_cast<double>(n);
    const double r = std::sqrt(1.0 - y * y);
    const double th = golden * static_cast<double>(i);
    p.emplace_back(radius * r * std::cos(th), radius * y, radius * r * std::sin(th));
  }
  return p;
}

RydenConfig plain() {
  RydenConfig c;
  c.rf = 0.0;
  return c;
}

double angle(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

/// Descends the HIP from z = +20 mm to z_end at 1 mm per evaluation at (x, y); returns the last result.
ProxyResult descend(RydenProxy& rp, double x, double y, double z_end = -3.0 * mm, double z_start = 20.0 * mm) {
  ProxyResult r;
  for (double z = z_start; z >= z_end - 1e-12; z -= 1.0 * mm) {
    r = rp.evaluate(Vec3(x, y, z));
    EXPECT_LE(r.iterations, rp.config().max_iterations);
  }
  return r;
}

const std::vector<std::pair<double, double>> kCellOffsets = {
    {0.0, 0.0}, {0.5 * mm, 0.5 * mm}, {0.25 * mm, 0.0}, {0.1 * mm, 0.4 * mm}, {0.5 * mm, 0.0}};

TEST(Ryden, DefaultsAreThePapersValues) {
  const RydenConfig c;
  EXPECT_DOUBLE_EQ(c.r1, 0.00499);
  EXPECT_DOUBLE_EQ(c.r2, 0.00501);
  EXPECT_DOUBLE_EQ(c.r3, 0.010);
  EXPECT_DOUBLE_EQ(c.rf, 0.008);
  EXPECT_NEAR(c.theta, 1.0 * kDeg, 1e-15);
  EXPECT_DOUBLE_EQ(c.stiffness, 600.0);
  EXPECT_NEAR(c.standoff(), 0.013, 1e-15);
  EXPECT_EQ(RydenConfig::realtime().max_iterations, 200u);
  RydenConfig bad;
  bad.r1 = bad.r2;
  EXPECT_THROW(RydenProxy{bad}, std::invalid_argument);
}

TEST(Ryden, T1_FreeSpace) {
  RydenProxy empty;
  const auto r = empty.evaluate(Vec3(0.01, 0.02, 0.03));
  EXPECT_EQ(r.status, ProxyStatus::converged_free);
  EXPECT_EQ(r.state, ProxyState::free);
  EXPECT_TRUE(r.flags & proxy_flags::kEmptyCloud);
  EXPECT_EQ(r.proxy, r.hip);
  EXPECT_EQ(r.force, Vec3::Zero());
  EXPECT_FALSE(r.violation);
  EXPECT_LE(r.iterations, 2u);
  RydenProxy far;
  far.set_cloud(dense_plane());
  (void)far.evaluate(Vec3(0.0, 0.0, 0.2));
  const auto f = far.evaluate(Vec3(0.01, 0.0, 0.1));
  EXPECT_EQ(f.status, ProxyStatus::converged_free);
  EXPECT_LE((f.proxy - f.hip).norm(), 1e-7);
  EXPECT_FALSE(f.violation);
  EXPECT_EQ(f.v_pen, Vec3::Zero());
  EXPECT_LE(f.iterations, 2u);
}

TEST(Ryden, T2_T3_RestingOffsetAndForceOnADensePlane) {
  for (const auto& [x, y] : kCellOffsets) {
    RydenProxy rp(plain());
    rp.set_cloud(dense_plane());
    const auto r = descend(rp, x, y);
    EXPECT_TRUE(r.converged());
    EXPECT_EQ(r.status, ProxyStatus::converged_contact);
    EXPECT_EQ(r.state, ProxyState::contact);
    EXPECT_GE(r.proxy.z(), std::sqrt(4.99 * 4.99 - 0.5) * mm - 1e-9);
    EXPECT_LE(r.proxy.z(), 5.01 * mm + 1e-9);
    // T3
    EXPECT_LE(angle(r.force, Vec3::UnitZ()), 1.5 * kDeg);
    EXPECT_NEAR(r.force.norm(), 600.0 * (r.proxy.z() - r.hip.z()), 0.01 * r.force.norm());
    EXPECT_NEAR(r.force.norm(), 4.8, 0.1);
    EXPECT_LE(angle(r.v_pen, Vec3::UnitZ()), 1.5 * kDeg);
    EXPECT_TRUE(r.violation);
  }
}

TEST(Ryden, T4_ForbiddenRegionOffsetAndIdentity) {
  for (const auto& [x, y] : kCellOffsets) {
    RydenProxy fr;  // rf = 8 mm
    fr.set_cloud(dense_plane());
    const auto r = descend(fr, x, y, -3.0 * mm, 30.0 * mm);
    EXPECT_EQ(r.status, ProxyStatus::converged_contact);
    EXPECT_GE(r.proxy.z(), std::sqrt(12.99 * 12.99 - 0.5) * mm - 1e-9);
    EXPECT_LE(r.proxy.z(), 13.01 * mm + 1e-9);
    // FR(rf; r1, r2, r3) == plain(r1 + rf, r2 + rf, r3 + rf)
    RydenConfig eq = plain();
    eq.r1 += 0.008;
    eq.r2 += 0.008;
    eq.r3 += 0.008;
    RydenProxy pl(eq);
    pl.set_cloud(dense_plane());
    const auto q = descend(pl, x, y, -3.0 * mm, 30.0 * mm);
    EXPECT_NEAR((q.proxy - r.proxy).norm(), 0.0, 1e-12);
    EXPECT_EQ(q.iterations, r.iterations);
  }
}

TEST(Ryden, T5_NoPopThrough) {
  RydenProxy rp(plain());
  rp.set_cloud(dense_plane());
  const auto rest = descend(rp, 0.0, 0.0);
  ASSERT_EQ(rest.status, ProxyStatus::converged_contact);
  const auto r = rp.evaluate(Vec3(5.0 * mm, 0.0, -60.0 * mm));
  EXPECT_TRUE(r.converged());
  EXPECT_GE(r.proxy.z(), 4.93 * mm);
}

TEST(Ryden, T6_LateralTracking) {
  RydenProxy rp(plain());
  rp.set_cloud(dense_plane());
  (void)descend(rp, 0.0, 0.0, -2.0 * mm);
  for (int k = 1; k <= 40; ++k) {
    const Vec3 hip(0.5 * mm * k, 0.0, -2.0 * mm);
    const auto r = rp.evaluate(hip);
    ASSERT_TRUE(r.converged()) << k;
    EXPECT_LE(std::abs(r.proxy.x() - hip.x()), (r.proxy.z() - hip.z()) * std::tan(1.5 * kDeg)) << k;
    EXPECT_GE(r.proxy.z(), std::sqrt(4.99 * 4.99 - 0.5) * mm - 1e-9);
    EXPECT_LE(r.proxy.z(), 5.01 * mm + 1e-9);
    EXPECT_LE(r.iterations, 5u) << k;
  }
}

TEST(Ryden, T7_ConvexSphereStandOff) {
  const double R = 30.0 * mm;
  for (const double rf : {0.0, 0.008}) {
    RydenConfig cfg;
    cfg.rf = rf;
    RydenProxy rp(cfg);
    rp.set_cloud(fibonacci_sphere(12000, R));
    for (const Vec3& dir : {Vec3(0.3, 0.5, 0.8).normalized(), Vec3(-1.0, 0.2, 0.1).normalized()}) {
      rp.reset();
      ProxyResult r;
      for (double rad = R + rf + 15.0 * mm; rad >= 28.0 * mm - 1e-12; rad -= 1.0 * mm) r = rp.evaluate(rad * dir);
      EXPECT_TRUE(r.converged());
      EXPECT_GE(r.proxy.norm(), R + rf + 4.99 * mm - 0.05 * mm) << rf;
      EXPECT_LE(r.proxy.norm(), R + rf + 5.01 * mm + 1e-9) << rf;
      EXPECT_LE(angle(r.force, r.proxy), 1.5 * kDeg) << "radial force";
    }
  }
}

/// Two dense half-planes whose edge rows sit at x = -w/2 and x = +w/2; the HIP at z = -3 mm is
/// dragged from x = -30 mm to +30 mm in 0.5 mm steps. Returns min z_p and the last result.
std::pair<double, ProxyResult> drag_over_gap(double w, double rf) {
  std::vector<Vec3> cloud;
  const double h = 1.0 * mm;
  for (int i = 0; i <= 50; ++i)
    for (int j = -50; j <= 50; ++j) {
      cloud.emplace_back(-0.5 * w - i * h, j * h, 0.0);
      cloud.emplace_back(0.5 * w + i * h, j * h, 0.0);
    }
  RydenConfig cfg;
  cfg.rf = rf;
  RydenProxy rp(cfg);
  rp.set_cloud(cloud);
  (void)descend(rp, -30.0 * mm, 0.0, -3.0 * mm, 30.0 * mm);
  double min_z = 1.0;
  ProxyResult r;
  for (double x = -30.0 * mm; x <= 30.0 * mm + 1e-12; x += 0.5 * mm) {
    r = rp.evaluate(Vec3(x, 0.0, -3.0 * mm));
    min_z = std::min(min_z, r.proxy.z());
  }
  return {min_z, r};
}

TEST(Ryden, T8_Gaps) {
  {
    const auto [min_z, last] = drag_over_gap(6.0 * mm, 0.0);
    EXPECT_GE(min_z, std::sqrt(25.0 - 9.0) * mm - 0.05 * mm);
    EXPECT_EQ(last.state, ProxyState::contact);
    EXPECT_GT(last.proxy.x(), 20.0 * mm);
  }
  {
    const auto [min_z, last] = drag_over_gap(14.0 * mm, 0.0);
    EXPECT_LT(min_z, 0.0) << "characterisation: a 14 mm gap swallows the plain proxy";
  }
  {
    const auto [min_z, last] = drag_over_gap(14.0 * mm, 0.008);
    EXPECT_GE(min_z, std::sqrt(169.0 - 49.0) * mm - 0.05 * mm);
  }
}

TEST(Ryden, T9_StreamingSurface) {
  {
    RydenProxy rp(plain());
    bool touched = false;
    for (double zp = -40.0 * mm; zp <= 10.0 * mm + 1e-12; zp += 1.0 * mm) {
      rp.set_cloud(dense_plane(zp));
      const auto r = rp.evaluate(Vec3(0.0, 0.0, -20.0 * mm));
      ASSERT_TRUE(r.converged());
      if (r.violation) {
        touched = true;
        EXPECT_GE(r.proxy.z() - zp, std::sqrt(4.99 * 4.99 - 0.5) * mm - 1e-9);
        EXPECT_LE(r.proxy.z() - zp, 5.01 * mm + 1e-9);
      }
    }
    EXPECT_TRUE(touched);
  }
  {  // 6 mm per frame > r_c: the documented pop-through
    RydenProxy rp(plain());
    bool behind = false;
    for (double zp = -40.0 * mm; zp <= 20.0 * mm + 1e-12; zp += 6.0 * mm) {
      rp.set_cloud(dense_plane(zp));
      const auto r = rp.evaluate(Vec3(0.0, 0.0, -20.0 * mm));
      if (r.proxy.z() < zp) behind = true;
    }
    EXPECT_TRUE(behind);
  }
}

TEST(Ryden, T10_TerminationAndBounds) {
  RydenProxy rp(plain());
  rp.set_cloud(dense_plane());
  for (const auto& [x, y] : kCellOffsets) {
    rp.reset();
    for (double z = 20.0 * mm; z >= -3.0 * mm - 1e-12; z -= 1.0 * mm) {
      const auto r = rp.evaluate(Vec3(x, y, z));
      ASSERT_TRUE(r.converged());
      ASSERT_LE(r.iterations, 5u);
    }
  }
  // Oblique approach from 10 mm of clearance at 30-60 deg from the normal.
  for (double a_deg : {30.0, 40.0, 50.0, 60.0}) {
    rp.reset();
    const Vec3 start(0.0, 0.0, 15.0 * mm);  // clearance 10 mm (r_c = 5 mm)
    (void)rp.evaluate(start);
    const double a = a_deg * kDeg;
    const double len = (15.0 + 2.0) * mm / std::cos(a);
    const auto r = rp.evaluate(start + len * Vec3(std::sin(a), 0.0, -std::cos(a)));
    EXPECT_TRUE(r.converged()) << a_deg;
    EXPECT_LE(r.iterations, 50u) << a_deg;
  }
  // A tiny cap is honoured and reported.
  RydenConfig capped = plain();
  capped.max_iterations = 3;
  RydenProxy cp(capped);
  cp.set_cloud(dense_plane());
  (void)cp.evaluate(Vec3(0.0, 0.0, 15.0 * mm));
  const auto r = cp.evaluate(Vec3(20.0 * mm, 0.0, -2.0 * mm));
  EXPECT_EQ(r.status, ProxyStatus::capped);
  EXPECT_EQ(r.iterations, 3u);
}

TEST(Ryden, T11_RigidMotionInvariance) {
  Rng rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto cloud = dense_plane();
  for (int trial = 0; trial < 5; ++trial) {
    Rigid3 T = Rigid3::Identity();
    T.linear() = Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
    T.translation() = 0.1 * Vec3(u(rng), u(rng), u(rng));
    std::vector<Vec3> moved;
    for (const auto& p : cloud) moved.push_back(T * p);
    RydenProxy a(plain()), b(plain());
    a.set_cloud(cloud);
    b.set_cloud(moved);
    const double x = 0.3 * mm * (u(rng) + 1.0), y = 0.3 * mm * (u(rng) + 1.0);
    for (double z = 20.0 * mm; z >= -3.0 * mm - 1e-12; z -= 1.0 * mm) {
      const auto ra = a.evaluate(Vec3(x, y, z));
      const auto rb = b.evaluate(T * Vec3(x, y, z));
      ASSERT_NEAR((T * ra.proxy - rb.proxy).norm(), 0.0, 1e-9);
      ASSERT_NEAR((T.linear() * ra.force - rb.force).norm(), 0.0, 1e-6);
    }
  }
}

TEST(Ryden, T12_Determinism) {
  auto run = [] {
    RydenProxy rp;
    Rng rng(12);
    std::normal_distribution<double> g(0.0, 0.5 * mm);
    std::vector<ProxyResult> out;
    for (int frame = 0; frame < 5; ++frame) {
      auto cloud = grid_plane(32, 3.2 * mm);
      for (auto& p : cloud) p.z() += g(rng);
      rp.set_cloud(cloud);
      for (int k = 0; k < 20; ++k) out.push_back(rp.evaluate(Vec3(0.3 * mm * k, 0.0, 5.0 * mm)));
    }
    return out;
  };
  const auto a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].proxy, b[i].proxy);
    ASSERT_EQ(a[i].iterations, b[i].iterations);
    ASSERT_EQ(a[i].status, b[i].status);
  }
}

TEST(Ryden, T13_OutlierCharacterisation) {
  auto cloud = dense_plane();
  cloud.emplace_back(0.0, 0.0, 3.0 * mm);
  RydenProxy rp(plain());
  rp.set_cloud(cloud);
  const auto r = descend(rp, 2.0 * mm, 0.0);
  EXPECT_TRUE(r.converged());
  EXPECT_NEAR((r.proxy - Vec3(0.0, 0.0, 3.0 * mm)).norm(), 5.0 * mm, 0.02 * mm);
  EXPECT_NEAR(r.proxy.z(), 7.6 * mm, 0.2 * mm);
}

TEST(Ryden, T14_NoiseAndChatteringOnAnFrdacDensityGrid) {
  // Characterisation with regression bounds, not a strict pass/fail: on the FRDAC-density
  // grid (h = 3.2 mm) whole rows of points enter and leave the normal ball together, the normal
  // jumps by several degrees and a 1 deg rest tolerance produces limit cycles that run to the cap;
  // a more tolerant angle caps less, and a dense 1 mm grid does not cap.
  auto run = [](double theta, double sigma, int n, double h) {
    RydenConfig cfg = plain();
    cfg.theta = theta;
    cfg.max_iterations = 2000;  // reduced cap keeps the test fast; the cycles are the same
    RydenProxy rp(cfg);
    Rng rng(14);
    std::normal_distribution<double> g(0.0, 1.0);
    std::size_t capped = 0, max_it = 0;
    std::vector<Vec3> cloud;
    for (int k = 0; k < 330; ++k) {
      if (k % 33 == 0) {
        cloud = grid_plane(n, h);
        for (auto& p : cloud) p.z() += sigma * g(rng);
        rp.set_cloud(cloud);
      }
      if (k == 0)  // approach from above: the proxy starts on the free side
        for (double z = 20.0 * mm; z > -2.0 * mm; z -= 1.0 * mm) (void)rp.evaluate(Vec3(-20.0 * mm, 0.7 * mm, z));
      const auto r = rp.evaluate(Vec3(-20.0 * mm + 0.1 * mm * k, 0.7 * mm, -2.0 * mm));
      capped += r.status == ProxyStatus::capped;
      max_it = std::max(max_it, r.iterations);
      EXPECT_LE(r.iterations, cfg.max_iterations);
      EXPECT_TRUE(r.proxy.allFinite());
    }
    return std::make_pair(capped, max_it);
  };
  const auto [capped1, it1] = run(1.0 * kDeg, 0.0, 32, 3.2 * mm);
  const auto [capped5, it5] = run(5.0 * kDeg, 0.0, 32, 3.2 * mm);
  const auto [capped_dense, it_dense] = run(1.0 * kDeg, 0.0, 101, 1.0 * mm);
  const auto [capped1n, it1n] = run(1.0 * kDeg, 0.5 * mm, 32, 3.2 * mm);
  const auto [capped5n, it5n] = run(5.0 * kDeg, 0.5 * mm, 32, 3.2 * mm);
  EXPECT_GT(capped1, 0u);
  EXPECT_LT(capped5, capped1);
  EXPECT_EQ(capped_dense, 0u);
  EXPECT_LE(it_dense, 30u);
  EXPECT_LE(capped5n, capped1n);
  RecordProperty("capped_h3.2_theta1", static_cast<int>(capped1));
  RecordProperty("capped_h3.2_theta5", static_cast<int>(capped5));
  RecordProperty("capped_h3.2_theta1_sigma0.5", static_cast<int>(capped1n));
  RecordProperty("capped_h3.2_theta5_sigma0.5", static_cast<int>(capped5n));
  std::printf("T14 capped/330: h3.2 theta1 %zu, theta5 %zu; sigma 0.5 mm: theta1 %zu, theta5 %zu; h1 theta1 %zu (max it %zu)\n",
              capped1, capped5, capped1n, capped5n, capped_dense, it_dense);
  (void)it1; (void)it5; (void)it1n; (void)it5n;
}

TEST(Ryden, T15_ModeB) {
  RydenConfig cfg;
  cfg.mode = ProxyMode::push_out;
  RydenProxy rp(cfg);
  rp.set_cloud(dense_plane());
  {
    const auto r = rp.evaluate(Vec3(0.0, 0.0, 2.0 * mm));
    EXPECT_EQ(r.status, ProxyStatus::converged_free);
    EXPECT_NEAR(r.proxy.z(), 13.0 * mm, 0.05 * mm);
    EXPECT_LE(angle(r.v_pen, Vec3::UnitZ()), 1e-6);
    EXPECT_LE(r.iterations, 3u);
    EXPECT_GE(r.iterations, 2u);
  }
  {
    const auto r = rp.evaluate(Vec3(0.0, 0.0, -2.0 * mm));
    EXPECT_EQ(r.status, ProxyStatus::converged_free);
    EXPECT_NEAR(r.proxy.z(), -13.0 * mm, 0.05 * mm);
    EXPECT_LE(angle(r.v_pen, -Vec3::UnitZ()), 1e-6) << "Mode B drives the tool further in below the tissue";
  }
  {
    const auto r = rp.evaluate(Vec3(0.0, 0.0, -14.0 * mm));
    EXPECT_EQ(r.status, ProxyStatus::converged_free);
    EXPECT_FALSE(r.violation);
    EXPECT_EQ(r.iterations, 1u);
  }
}

TEST(Ryden, T16_PaperFaithfulWiring) {
  RydenProxy rp;
  rp.set_cloud(dense_plane());
  const DissipativeConfig cc;
  const Vec3 v_mov(0.0, 0.0, -1.0);
  // Free: the controller gets nothing, releases, and the virtual surgeon takes the free step.
  const auto free = rp.evaluate(Vec3(0.0, 0.0, 30.0 * mm));
  ASSERT_FALSE(free.violation);
  const auto in_free = controller_input_from_proxy(free, cc, v_mov, 0.01, Vec3::Zero(), 1e-3);
  EXPECT_TRUE(in_free.none_in_range);
  DissipativeController ctl(cc);
  EXPECT_EQ(ctl.update(in_free).force, Vec3::Zero());
  // Violation: v_pen = unit(x_p - x_h) exactly, and the penetration is the proxy depth.
  const auto hit = rp.evaluate(Vec3(0.0, 0.0, 10.0 * mm));
  ASSERT_TRUE(hit.violation);
  const auto in_hit = controller_input_from_proxy(hit, cc, v_mov, 0.01, Vec3(0, 0, -1e-3), 1e-3);
  EXPECT_FALSE(in_hit.none_in_range);
  EXPECT_EQ(in_hit.v_pen, (hit.proxy - hit.hip).normalized());
  EXPECT_NEAR(cc.d_safe - in_hit.d_min, hit.depth, 1e-15);
  const auto out = ctl.update(in_hit);
  EXPECT_TRUE(out.ok());
  EXPECT_GT(out.force.dot(hit.v_pen), 0.0) << "the force pushes towards the proxy, out of the region";
  // The other controller convention gets the flipped vector.
  DissipativeConfig tissue = cc;
  tissue.v_pen_points_to = PenAxis::tissue;
  EXPECT_EQ(controller_input_from_proxy(hit, tissue, v_mov, 0.01, Vec3::Zero(), 1e-3).v_pen, -in_hit.v_pen);
}

TEST(Ryden, BadCloudsAndBadHip) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  RydenProxy rp;
  auto cloud = dense_plane();
  cloud[17] = Vec3(nan, 0.0, 0.0);
  cloud[42] = Vec3(0.0, std::numeric_limits<double>::infinity(), 0.0);
  const auto info = rp.set_cloud(cloud);
  EXPECT_EQ(info.points_in, cloud.size());
  EXPECT_EQ(info.dropped, 2u);
  EXPECT_EQ(info.points_used, cloud.size() - 2);
  EXPECT_TRUE(descend(rp, 0.0, 0.0).converged());
  // An all-NaN cloud is an empty cloud: free, no force, flagged.
  std::vector<Vec3> all_nan(100, Vec3::Constant(nan));
  EXPECT_EQ(rp.set_cloud(all_nan).points_used, 0u);
  const auto r = rp.evaluate(Vec3(0.0, 0.0, 1.0 * mm));
  EXPECT_TRUE(r.flags & proxy_flags::kEmptyCloud);
  EXPECT_FALSE(r.violation);
  EXPECT_EQ(r.force, Vec3::Zero());
  EXPECT_TRUE(r.proxy.allFinite());
  // Empty span.
  rp.set_cloud(std::span<const Vec3>{});
  EXPECT_EQ(rp.evaluate(Vec3::Zero()).force, Vec3::Zero());
  // NaN HIP: nothing changes, flagged, no NaN out.
  rp.set_cloud(dense_plane());
  (void)descend(rp, 0.0, 0.0);
  const Vec3 before = rp.proxy();
  const auto bad = rp.evaluate(Vec3(nan, 0.0, 0.0));
  EXPECT_EQ(bad.status, ProxyStatus::bad_input);
  EXPECT_TRUE(bad.flags & proxy_flags::kBadHip);
  EXPECT_FALSE(bad.violation);
  EXPECT_EQ(bad.force, Vec3::Zero());
  EXPECT_EQ(rp.proxy(), before);
  EXPECT_TRUE(bad.proxy.allFinite() && bad.hip.allFinite());
}

TEST(Ryden, NearestPointDistanceMatchesBruteForce) {
  Rng rng(9);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  auto cloud = fibonacci_sphere(2000, 0.03);
  RydenProxy rp;
  rp.set_cloud(cloud);
  for (int i = 0; i < 500; ++i) {
    const Vec3 x(u(rng), u(rng), u(rng));
    double best = 1e9;
    for (const auto& p : cloud) best = std::min(best, (x - p).norm());
    ASSERT_NEAR(rp.nearest_point_distance(x), best, 1e-15);
    const auto q = rp.query(x);
    ASSERT_NEAR(q.clearance, best - rp.config().rf, 1e-15);
    // normal = normalised sum of unit vectors over delta_i < r3, by brute force
    Vec3 sum = Vec3::Zero();
    for (const auto& p : cloud)
      if ((x - p).norm() - rp.config().rf < rp.config().r3) sum += (x - p).normalized();
    if (sum.norm() > 1e-9) { ASSERT_NEAR((q.normal - sum.normalized()).norm(), 0.0, 1e-9); }
  }
}

}  // namespace
}  // namespace frdac::control
