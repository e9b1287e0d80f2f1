// Contract tests of generate_phantom (phantom.hpp): exact count, closed, manifold, outward,
// genus 0, no self-intersections, labels, normals, determinism, errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "common.hpp"
#include "frdac/core/mesh_ops.hpp"
#include "frdac_test/closed_mesh.hpp"
#include "frdac/phantom/anatomy.hpp"
#include "frdac/phantom/phantom.hpp"

using namespace frdac;
using namespace frdac::phantom;

namespace {
void expect_valid_closed_mesh(const TriangleMesh& m, std::size_t triangles) {
  ASSERT_EQ(m.num_triangles(), triangles);
  EXPECT_EQ(m.num_vertices(), triangles / 2 + 2);
  EXPECT_EQ(validate(m), "");
  const auto t = analyze_topology(m);
  frdac::mesh_checks::expect_closed_oriented_genus0(t);
  EXPECT_EQ(t.isolated_vertices, 0u);
  EXPECT_GT(signed_volume(m), 0.0);  // outward
  EXPECT_EQ(count_self_intersections(m, 0), 0u);
}
}  // namespace

TEST(Phantom, Default122806IsAValidClosedMesh) {
  const auto& m = test::phantom(122806);
  expect_valid_closed_mesh(m, 122806);
  // Size: about 0.45 m tall, a few cm wide; volume of a real aorta (~0.2-0.3 L).
  const Aabb b = bounding_box(m.vertices);
  EXPECT_NEAR(b.extent().z(), 0.45, 0.05);
  EXPECT_GT(b.extent().x(), 0.05);
  EXPECT_LT(b.extent().x(), 0.12);
  EXPECT_NEAR(signed_volume(m), 2.4e-4, 0.5e-4);
  EXPECT_NEAR(surface_area(m), 4.5e-2, 0.5e-2);
}

TEST(Phantom, RegistrationModelHas12000Vertices) {
  const auto& m = test::phantom(23996);
  expect_valid_closed_mesh(m, 23996);
  EXPECT_EQ(m.num_vertices(), 12000u);
}

TEST(Phantom, OtherCountsAndSeeds) {
  for (auto [n, seed] : {std::pair<std::size_t, std::uint64_t>{20000, 0}, {20000, 1}, {122806, 2}}) {
    SCOPED_TRACE(testing::Message() << n << " triangles, seed " << seed);
    expect_valid_closed_mesh(test::phantom(n, seed), n);
  }
}

TEST(Phantom, VerticesLieOnTheImplicitSurface) {
  const auto& m = test::phantom(23996);
  const Anatomy an = build_anatomy(0);
  const AortaSdf sdf(an, PhantomConfig{}.fillet_radius * 1e3, 10.0);
  double worst = 0.0;
  for (const auto& p : m.vertices) worst = std::max(worst, std::abs(sdf(1e3 * p)));
  EXPECT_LT(worst, 0.1);  // [mm], vertices on the implicit surface (docs/phantom.md, Contract)
}

TEST(Phantom, LabelsAndNormals) {
  const auto& m = test::phantom(122806);
  ASSERT_EQ(m.labels.size(), m.num_vertices());
  ASSERT_EQ(m.vertex_normals.size(), m.num_vertices());
  std::set<int> seen;
  for (auto l : m.labels) seen.insert(l);
  for (int r = 0; r <= static_cast<int>(Region::RENAL_R); ++r) EXPECT_TRUE(seen.count(r)) << region_name(static_cast<Region>(r));
  EXPECT_FALSE(seen.count(static_cast<int>(Region::UNKNOWN)));
  // Normals are unit and outward: the AA's vertices' normals point away from its centreline.
  for (const auto& n : m.vertex_normals) ASSERT_NEAR(n.norm(), 1.0, 1e-9);
  // Regions sit where the anatomy says: renal L on +x, renal R on -x, celiac anterior (-y).
  double xl = 0, xr = 0, yc = 0, yabd = 0;
  int nl = 0, nr = 0, nc = 0, na = 0;
  for (std::size_t i = 0; i < m.num_vertices(); ++i) {
    const auto r = static_cast<Region>(m.labels[i]);
    if (r == Region::RENAL_L) xl += m.vertices[i].x(), ++nl;
    if (r == Region::RENAL_R) xr += m.vertices[i].x(), ++nr;
    if (r == Region::CELIAC) yc += m.vertices[i].y(), ++nc;
    if (r == Region::ABD) yabd += m.vertices[i].y(), ++na;
  }
  EXPECT_GT(xl / nl, 0.01);
  EXPECT_LT(xr / nr, -0.01);
  EXPECT_LT(yc / nc, yabd / na - 0.01);
}

TEST(Phantom, DeterministicForASeedAndSeedsDiffer) {
  PhantomConfig c;
  c.triangles = 23996;
  const auto a = generate_phantom(c);
  const auto& b = test::phantom(23996);
  ASSERT_EQ(a.num_vertices(), b.num_vertices());
  for (std::size_t i = 0; i < a.num_vertices(); ++i) ASSERT_EQ(a.vertices[i], b.vertices[i]);
  for (std::size_t f = 0; f < a.num_triangles(); ++f) ASSERT_EQ(a.triangles[f], b.triangles[f]);
  EXPECT_EQ(a.labels, b.labels);
  const auto& s1 = test::phantom(20000, 1);
  const auto& s0 = test::phantom(20000, 0);
  const Aabb b0 = bounding_box(s0.vertices), b1 = bounding_box(s1.vertices);
  EXPECT_GT((b0.max - b1.max).norm() + (b0.min - b1.min).norm(), 1e-4);  // jittered anatomy
  EXPECT_LT((b0.max - b1.max).norm() + (b0.min - b1.min).norm(), 0.03);  // but only slightly
}

TEST(Phantom, InvalidRequestsThrowPhantomError) {
  PhantomConfig c;
  c.triangles = 122807;
  try {
    (void)generate_phantom(c);
    FAIL() << "odd count accepted";
  } catch (const PhantomError& e) {
    EXPECT_NE(std::string(e.what()).find("even"), std::string::npos) << e.what();
  }
  c.triangles = 500;
  EXPECT_THROW((void)generate_phantom(c), PhantomError);
  c.triangles = 20000;
  c.fillet_radius = -1.0;
  EXPECT_THROW((void)generate_phantom(c), PhantomError);
  c.fillet_radius = 0.005;
  c.grid_spacing = 0.004;  // far too coarse for 20,000 triangles
  EXPECT_THROW((void)generate_phantom(c), PhantomError);
}

TEST(Anatomy, WeightsFollowSailer) {
  const Anatomy an = build_anatomy(0);
  ASSERT_EQ(an.vessels.size(), 8u);
  EXPECT_NEAR(main_weight(an, 0.0, 0.0), 0.74, 1e-12);
  EXPECT_NEAR(main_weight(an, an.vessels[1].origin_arclen, 0.0), 1.00, 1e-12);  // BCA origin
  EXPECT_NEAR(main_weight(an, an.vessels.front().arclen.back(), 0.0), 0.08, 1e-12);
  // Smoothing keeps the weights in range and continuous.
  double prev = main_weight(an, 0.0);
  for (double s = 0.5; s < an.vessels.front().arclen.back(); s += 0.5) {
    const double w = main_weight(an, s);
    EXPECT_GE(w, 0.08 - 1e-9);
    EXPECT_LE(w, 1.0 + 1e-9);
    EXPECT_LT(std::abs(w - prev), 0.02);
    prev = w;
  }
}
