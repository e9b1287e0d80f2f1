#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "frdac/sim/circle_fit.hpp"
#include "frdac/sim/primitives.hpp"
#include "frdac/sim/psm.hpp"
#include "frdac/sim/scene.hpp"
#include "frdac/sim/trajectory.hpp"
#ifdef FRDAC_SIM_HAVE_PHANTOM
#include "frdac/phantom/phantom.hpp"
#endif

using namespace frdac;
using namespace frdac::sim;

TEST(CircleFit, PackageTestVectors) {
  // The circle-fitting-3d package's own test cases (from its test suite).
  const auto a = fit_circle_3d({Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(-1, 0, 0)});
  ASSERT_TRUE(a.ok());
  EXPECT_LT(a.centre.norm(), 1e-12);
  EXPECT_NEAR(a.radius, 1.0, 1e-12);
  EXPECT_NEAR(std::abs(a.normal.z()), 1.0, 1e-12);
  const auto b = fit_circle_3d({Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)});
  ASSERT_TRUE(b.ok());
  EXPECT_LT((b.centre - Vec3::Constant(1.0 / 3.0)).norm(), 1e-12);
  EXPECT_NEAR(b.radius, std::sqrt(2.0 / 3.0), 1e-12);
  const auto c = fit_circle_3d({Vec3(2, 0, 0), Vec3(-2, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0)});
  ASSERT_TRUE(c.ok());
  EXPECT_LT(c.centre.norm(), 1e-12);
  EXPECT_NEAR(c.radius, std::sqrt(2.5), 1e-12);
  // Basis: u from the 1st to the 2nd projected point, v = n x u, orthonormal.
  EXPECT_LT((a.u - Vec3(-1, 1, 0).normalized()).norm(), 1e-12);
  EXPECT_NEAR(a.u.dot(a.v), 0.0, 1e-15);
  EXPECT_LT((a.normal.cross(a.u) - a.v).norm(), 1e-15);
}

TEST(CircleFit, ExactAndNoisy3dCircle) {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 2 * M_PI);
  const Vec3 C(0.01, -0.02, 0.05), n = Vec3(0.3, -0.8, 0.5).normalized();
  const Vec3 e1 = any_perpendicular(n), e2 = n.cross(e1);
  for (double sigma : {0.0, 0.0001}) {
    std::vector<Vec3> pts;
    for (int i = 0; i < 200; ++i) {
      const double t = u(rng);
      pts.push_back(C + 0.030 * (std::cos(t) * e1 + std::sin(t) * e2) + sigma * Vec3(g(rng), g(rng), g(rng)));
    }
    const auto f = fit_circle_3d(pts);
    ASSERT_TRUE(f.ok());
    const double tol = sigma == 0.0 ? 1e-12 : 0.0001;
    EXPECT_NEAR(f.radius, 0.030, tol);
    EXPECT_LT((f.centre - C).norm(), tol);
    EXPECT_NEAR(std::abs(f.normal.dot(n)), 1.0, sigma == 0.0 ? 1e-12 : 1e-3);
    EXPECT_NEAR(f.rms, sigma * std::sqrt(2.0), sigma == 0 ? 1e-12 : 0.3 * sigma);
  }
}

TEST(CircleFit, SamplingAndBadInput) {
  const auto f = fit_circle_3d({Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(-1, 0, 0), Vec3(1, 0, 0)});   // duplicate removed
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f.points, 3u);
  const auto pts = sample_circle(f, 72, 0.5);
  ASSERT_EQ(pts.size(), 72u);
  std::set<std::pair<long, long>> distinct;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    EXPECT_NEAR((pts[k] - f.centre).dot(f.normal), 0.5, 1e-12);
    EXPECT_NEAR((pts[k] - f.centre - 0.5 * f.normal).norm(), 1.0, 1e-12);
    EXPECT_NEAR((pts[(k + 1) % 72] - pts[k]).norm(), 2.0 * std::sin(M_PI / 72), 1e-12);
    distinct.insert({std::lround(pts[k].x() * 1e6), std::lround(pts[k].y() * 1e6)});
  }
  EXPECT_EQ(distinct.size(), 72u);
  const auto rep = sample_circle(f, 72, 0.0, true);
  EXPECT_LT((rep.front() - rep.back()).norm(), 1e-12);   // linspace variant repeats the first point
  EXPECT_EQ(fit_circle_3d({Vec3(1, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)}).status, CircleFit3::Status::TooFewPoints);
  EXPECT_EQ(fit_circle_3d({Vec3(0, 0, 0), Vec3(1, 1, 1), Vec3(2, 2, 2), Vec3(3, 3, 3)}).status, CircleFit3::Status::Collinear);
  EXPECT_EQ(fit_circle_3d({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, std::nan(""), 0)}).status, CircleFit3::Status::NonFinite);
}

namespace {
// A labelled plane at y = 0 facing -y (the camera side), four regions by quadrant.
TriangleMesh labelled_plane() {
  auto m = make_plane(Vec3::Zero(), -Vec3::UnitY(), 0.06, 60);
  m.labels.resize(m.vertices.size());
  for (std::size_t i = 0; i < m.vertices.size(); ++i)
    m.labels[i] = static_cast<std::uint8_t>((m.vertices[i].x() > 0 ? 1 : 0) + (m.vertices[i].z() > 0 ? 2 : 0));
  return m;
}

void check_offsets(const ReferenceTrajectory& t, double d_n) {
  ASSERT_TRUE(t.ok()) << t.reason;
  ASSERT_EQ(t.points_model.size(), 72u);
  for (std::size_t k = 0; k < t.points_model.size(); ++k) {
    const Vec3 d = t.points_model[k] - t.circle.centre;
    EXPECT_NEAR(d.dot(t.circle.normal), d_n, 1e-12);   // offset from the fitted plane
    EXPECT_NEAR((d - d_n * t.circle.normal).norm(), t.circle.radius, 1e-12);
    EXPECT_GT((t.points_model[(k + 1) % 72] - t.points_model[k]).norm(), 1e-4);   // distinct
  }
}
}  // namespace

TEST(ReferenceTrajectory, OffsetAwayFromTheTissueOnAPlane) {
  const auto mesh = labelled_plane();
  for (double d_n : {0.010, 0.020}) {
    TrajectoryConfig c;
    c.ring_centre = Vec3(0.0, 0.0, 0.0);
    c.ring_radius = 0.03;
    c.offset = d_n;
    const auto t = make_reference_trajectory(mesh, c);
    check_offsets(t, d_n);
    EXPECT_EQ(t.regions, 4u);
    EXPECT_NEAR(t.circle.normal.dot(-Vec3::UnitY()), 1.0, 1e-12);   // towards the camera, away from the tissue
    EXPECT_NEAR(t.circle.radius, 0.03, 0.002);
    const auto sd = surface_distance(t.points_model, mesh);
    EXPECT_NEAR(sd.min, d_n, 1e-12);
    EXPECT_NEAR(sd.mean, d_n, 1e-12);
    // Deterministic.
    const auto t2 = make_reference_trajectory(mesh, c);
    EXPECT_EQ(t.raw_vertices, t2.raw_vertices);
  }
  // Too few regions: the ring lies inside one quadrant.
  TrajectoryConfig c;
  c.ring_centre = Vec3(0.03, 0, 0.03);
  c.ring_radius = 0.01;
  const auto bad = make_reference_trajectory(mesh, c);
  EXPECT_EQ(bad.status, ReferenceTrajectory::Status::TooFewRegions);
  EXPECT_FALSE(bad.reason.empty());
  // A clearance the plane cannot give (d_n 10 mm < 15 mm) after every attempt.
  c = TrajectoryConfig{};
  c.ring_centre = Vec3::Zero();
  c.ring_radius = 0.03;
  c.min_clearance = 0.015;
  c.max_attempts = 3;
  const auto close = make_reference_trajectory(mesh, c);
  EXPECT_EQ(close.status, ReferenceTrajectory::Status::TooCloseToTissue);
  EXPECT_EQ(close.attempts, 3);
  // Nothing faces the viewer.
  c = TrajectoryConfig{};
  c.view_direction = -Vec3::UnitY();
  EXPECT_EQ(make_reference_trajectory(mesh, c).status, ReferenceTrajectory::Status::NoCandidates);
}

TEST(SurfaceDistance, MatchesAnalyticSphere) {
  const auto s = make_icosphere(Vec3::Zero(), 0.02, 3);
  const auto d = surface_distance({Vec3(0, 0, 0.05), Vec3(0.03, 0, 0)}, s);
  EXPECT_NEAR(d.per_point[0], 0.03, 2e-4);   // facets are inscribed: slightly farther
  EXPECT_NEAR(d.per_point[1], 0.01, 2e-4);
  EXPECT_DOUBLE_EQ(d.min, std::min(d.per_point[0], d.per_point[1]));
  EXPECT_EQ(d.inside, 0u);
  const auto in = surface_distance({Vec3(0, 0, 0.01), Vec3(0.0, 0.015, 0.0)}, s);
  EXPECT_EQ(in.inside, 2u);
  EXPECT_NEAR(in.signed_per_point[0], -0.01, 2e-4);
  EXPECT_NEAR(in.min_signed, -0.01, 2e-4);
}

TEST(ReferenceTrajectory, Ref1AndRef2OnThePhantom) {
#ifdef FRDAC_SIM_HAVE_PHANTOM
  phantom::PhantomConfig pc;
  pc.triangles = 40000;
  const auto mesh = phantom::generate_phantom(pc);
  for (int ref : {1, 2}) {
    const auto cfg = ref == 1 ? TrajectoryConfig::ref1() : TrajectoryConfig::ref2();
    const auto t = make_reference_trajectory(mesh, cfg);
    check_offsets(t, ref == 1 ? 0.010 : 0.020);
    EXPECT_GE(t.regions, 3u);
    EXPECT_GT(t.circle.normal.dot(-Vec3::UnitY()), 0.5);   // towards the camera/robot side
    const auto sd = surface_distance(t.points_model, mesh);
    EXPECT_EQ(sd.inside, 0u);                       // never inside the tissue
    EXPECT_GE(sd.min_signed, cfg.min_clearance);    // and clear of it
    EXPECT_GT(sd.mean, 0.5 * cfg.offset);
    EXPECT_LT(sd.mean, 3.0 * cfg.offset);
    // Every target is reachable by the PSM placed for this reference.
    const auto scene = SceneConfig::for_reference(ref);
    const PsmKinematics kin;
    for (const auto& p : t.points_model)
      EXPECT_EQ(kin.inverse(scene.T_world_psmbase.inverse() * p).status, PsmKinematics::Status::Ok);
  }
#else
  GTEST_SKIP() << "phantom library (generate_phantom) not available in this build";
#endif
}
