// Bad input: degenerate triangles, NaN vertices, zero-length segments, tool inside / through the
// surface, empty mesh, invalid capsules; sign conventions.
#include <gtest/gtest.h>

#include "frdac/proximity/capsule_query.hpp"
#include "frdac/proximity/synthetic_meshes.hpp"
#include "test_util.hpp"

using namespace frdac;
using namespace frdac::proximity;
using namespace frdac::proximity::testing;

namespace {
bool finite_result(const ProximityResult& r) {
  return std::isfinite(r.d_min) && r.p_tool.allFinite() && r.p_tissue.allFinite() && r.direction.allFinite() &&
         r.v_pen.allFinite();
}
}  // namespace

TEST(Robustness, CoordinatesAndScalesOutsideTheDocumentedRangeAreRefusedNotAnsweredWrongly) {
  // A vertex at 1e300 or a pose scale of 1e-300 would make a query answer "nothing in range" for
  // a triangle 1 m away (the kernels square distances), so such input is refused and the previous
  // snapshot answers.
  const auto mesh = icosphere(3, 0.05);
  ProximityModel model(mesh);
  const auto v0 = model.version();
  auto V = mesh.vertices;
  V[5][2] = 1e300;
  UpdateResult r = model.update(V);
  EXPECT_EQ(r.status, UpdateStatus::VertexOutOfRange);
  EXPECT_NE(r.reason.find("vertex 5"), std::string::npos);
  V[5][2] = kMaxCoordinate * 1.01;
  EXPECT_EQ(model.update(V).status, UpdateStatus::VertexOutOfRange);
  EXPECT_EQ(model.version(), v0);
  Similarity3 tiny;
  tiny.s = 1e-300;
  EXPECT_EQ(model.update_pose(tiny).status, UpdateStatus::InvalidPose);
  Similarity3 huge;
  huge.s = 1e300;
  EXPECT_EQ(model.update_pose(huge).status, UpdateStatus::InvalidPose);
  Similarity3 far;
  far.t = Vec3(0, 0, 1e6);
  EXPECT_EQ(model.update_pose(far).status, UpdateStatus::InvalidPose);
  EXPECT_EQ(model.version(), v0);
  CapsuleQuery q;
  const ProximityResult ok = q.query(model, Capsule{Vec3(1.0, 0, 0), Vec3(1.0, 0, 0), 0.0});  // 1 m away
  EXPECT_EQ(ok.status, QueryStatus::Ok);
  EXPECT_NEAR(ok.d_min, 0.95, 1e-3);
  EXPECT_EQ(q.query(model, Capsule{Vec3(1e300, 0, 0), Vec3(0, 0, 0), 0.0}).status, QueryStatus::InvalidInput);
  EXPECT_EQ(q.query(model, Capsule{Vec3(0.2, 0, 0), Vec3(0.3, 0, 0), 1e9}).status, QueryStatus::InvalidInput);
  // The edges of the range are accepted: a scale of 1e-3 and 1e3 and coordinates of 99 m.
  Similarity3 small;
  small.s = kMinPoseScale;
  EXPECT_EQ(model.update_pose(small).status, UpdateStatus::Ok);
  TriangleMesh far_mesh = mesh;
  for (auto& v : far_mesh.vertices) v += Vec3(99.0, 0, 0);
  EXPECT_NO_THROW(ProximityModel{far_mesh});
  TriangleMesh too_far = mesh;
  too_far.vertices[0] = Vec3(0, 1e300, 0);
  EXPECT_THROW(ProximityModel{too_far}, std::invalid_argument);
}

TEST(Robustness, NanVerticesRejectedAtUpdateAndPreviousKept) {
  const auto mesh = icosphere(3, 0.05);
  ProximityModel model(mesh);
  const auto v0 = model.version();
  auto V = mesh.vertices;
  V[17][1] = std::nan("");
  const UpdateResult r = model.update(V);
  EXPECT_EQ(r.status, UpdateStatus::NonFiniteVertex);
  EXPECT_FALSE(r.reason.empty());
  EXPECT_EQ(model.version(), v0);
  V.pop_back();
  EXPECT_EQ(model.update(V).status, UpdateStatus::WrongVertexCount);
  CapsuleQuery q;
  const ProximityResult res = q.query(model, Capsule{Vec3(0.1, 0, 0), Vec3(0.1, 0, 0), 0.0});
  EXPECT_EQ(res.status, QueryStatus::Ok);
  EXPECT_NEAR(res.d_min, 0.05, 1e-3);
  TriangleMesh bad = mesh;
  bad.vertices[3][0] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(ProximityModel{bad}, std::invalid_argument);
  bad = mesh;
  bad.triangles[0][1] = 100000;
  EXPECT_THROW(ProximityModel{bad}, std::invalid_argument);
}

TEST(Robustness, DegenerateTriangles) {
  TriangleMesh m = icosphere(2, 0.05);
  // add zero-area triangles: repeated index, collinear, and a point
  const int n = static_cast<int>(m.vertices.size());
  m.vertices.push_back(Vec3(0.2, 0, 0));
  m.vertices.push_back(Vec3(0.3, 0, 0));
  m.vertices.push_back(Vec3(0.4, 0, 0));
  m.triangles.emplace_back(n, n + 1, n + 2);
  m.triangles.emplace_back(n, n, n + 1);
  m.triangles.emplace_back(n + 2, n + 2, n + 2);
  ProximityModel model(m);
  CapsuleQuery q;
  std::mt19937_64 rng(4);
  for (int i = 0; i < 2000; ++i) {
    const Capsule c = random_capsule(rng, m, 0.3);
    const ProximityResult r = q.query(model, c);
    ASSERT_EQ(r.status, QueryStatus::Ok);
    ASSERT_TRUE(finite_result(r));
    const auto b = brute_force_query(m.vertices, m.triangles, std::span<const Capsule>(&c, 1));
    ASSERT_NEAR(r.d_min, b.d_min, 1e-12);
  }
  // a segment crossing the degenerate (line) triangle
  const ProximityResult r = q.query(model, Capsule{Vec3(0.25, -0.1, 0), Vec3(0.25, 0.1, 0), 0.001});
  EXPECT_NEAR(r.d_axis, 0.0, 1e-15);
  EXPECT_TRUE(finite_result(r));
}

TEST(Robustness, ZeroLengthSegmentIsAPointQuery) {
  const auto mesh = icosphere(4, 0.05);
  ProximityModel model(mesh);
  CapsuleQuery q;
  const Vec3 p(0.0, 0.0, 0.08);
  const ProximityResult r = q.query(model, Capsule{p, p, 0.005});
  ASSERT_EQ(r.status, QueryStatus::Ok);
  EXPECT_NEAR(r.d_axis, 0.03, 2e-4);  // tessellated sphere
  EXPECT_NEAR(r.d_min, r.d_axis - 0.005, 1e-15);
  EXPECT_NEAR(r.direction.dot(Vec3(0, 0, -1)), 1.0, 1e-3);  // tool -> anatomy
}

TEST(Robustness, ToolThroughAndInsideTheSurface) {
  const auto mesh = icosphere(4, 0.05);
  ProximityModel model(mesh);
  CapsuleQuery q;
  // approach from outside, then cross the surface: direction stays the last valid one
  const ProximityResult a = q.query(model, Capsule{Vec3(0, 0, 0.06), Vec3(0, 0, 0.09), 0.005});
  ASSERT_EQ(a.status, QueryStatus::Ok);
  EXPECT_GT(a.d_min, 0.0);
  const ProximityResult b = q.query(model, Capsule{Vec3(0, 0, 0.04), Vec3(0, 0, 0.07), 0.005});
  ASSERT_EQ(b.status, QueryStatus::Ok);
  EXPECT_EQ(b.d_axis, 0.0);
  EXPECT_TRUE(b.flags & kIntersect);
  EXPECT_TRUE(b.flags & kOverlap);
  EXPECT_LT(b.d_min, 0.0);
  EXPECT_NEAR(b.d_min, -0.005, 1e-15);
  EXPECT_TRUE(finite_result(b));
  EXPECT_NEAR((b.direction - a.direction).norm(), 0.0, 1e-15);
  // a fresh query object falls back to the inward triangle normal
  CapsuleQuery fresh;
  const ProximityResult c = fresh.query(model, Capsule{Vec3(0, 0, 0.04), Vec3(0, 0, 0.07), 0.005});
  EXPECT_TRUE(c.flags & kFallbackNormal);
  EXPECT_NEAR(c.direction.norm(), 1.0, 1e-12);
  EXPECT_LT(c.direction[2], 0.0);
  // fully inside the closed surface, overlapping by its radius
  CapsuleQuery q2;
  const ProximityResult d = q2.query(model, Capsule{Vec3(0, 0, 0.04), Vec3(0, 0, 0.045), 0.006});
  EXPECT_TRUE(finite_result(d));
  EXPECT_TRUE(d.flags & kOverlap);
  EXPECT_NEAR(d.direction.norm(), 1.0, 1e-12);
}

TEST(Robustness, EmptyMeshAndInvalidCapsules) {
  TriangleMesh empty;
  ProximityModel model(empty);
  CapsuleQuery q;
  const ProximityResult r = q.query(model, Capsule{Vec3(0, 0, 0), Vec3(1, 0, 0), 0.1});
  EXPECT_EQ(r.status, QueryStatus::EmptyModel);
  EXPECT_FALSE(std::isnan(r.d_min));
  EXPECT_EQ(model.update({}).status, UpdateStatus::Ok);
  const auto mesh = icosphere(2);
  ProximityModel m2(mesh);
  EXPECT_EQ(q.query(m2, Capsule{Vec3(std::nan(""), 0, 0), Vec3(0, 0, 0), 0.1}).status, QueryStatus::InvalidInput);
  EXPECT_EQ(q.query(m2, Capsule{Vec3(0, 0, 0), Vec3(0, 0, 0), -1.0}).status, QueryStatus::InvalidInput);
  EXPECT_EQ(q.query(m2, std::span<const Capsule>()).status, QueryStatus::InvalidInput);
  const ProximityResult bad = q.query(m2, Capsule{Vec3(0, 0, 0), Vec3(0, 0, 0), std::nan("")});
  EXPECT_EQ(bad.status, QueryStatus::InvalidInput);
  EXPECT_FALSE(std::isnan(bad.d_min));
}

TEST(Robustness, VPenConvention) {
  const auto mesh = icosphere(3, 0.05);
  ProximityModel model(mesh);
  CapsuleQuery q;
  const Capsule c{Vec3(0.07, 0.01, 0), Vec3(0.09, 0.0, 0.01), 0.005};
  QueryOptions to_tissue, to_tool;
  to_tool.v_pen_points_to = VPenPointsTo::Tool;
  const ProximityResult a = q.query(model, c, to_tissue);
  const ProximityResult b = q.query(model, c, to_tool);
  EXPECT_NEAR((a.v_pen - a.direction).norm(), 0.0, 1e-15);
  EXPECT_NEAR((b.v_pen + b.direction).norm(), 0.0, 1e-15);
  EXPECT_NEAR((a.direction - (a.p_tissue - a.p_axis).normalized()).norm(), 0.0, 1e-12);
  EXPECT_LT(a.direction[0], 0.0);  // towards the sphere
}
