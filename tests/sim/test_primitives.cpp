#include <gtest/gtest.h>

#include "frdac/core/mesh_ops.hpp"
#include "frdac/sim/primitives.hpp"
#include "frdac/sim/scene.hpp"
#include "frdac/sim/tool.hpp"

using namespace frdac;
using namespace frdac::sim;

TEST(Primitives, ClosedMeshesAreOutwardAndWatertight) {
  const Mat3 axes = Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  for (const TriangleMesh& m : {make_icosphere(Vec3(0.1, 0.2, 0.3), 0.01, 3),
                                make_cylinder(Vec3(0, 0, 0), Vec3(0.01, 0.02, 0.1), 0.004, 24),
                                make_box(Vec3(1, 1, 1), axes, Vec3(0.01, 0.02, 0.03))}) {
    EXPECT_TRUE(validate(m).empty());
    const auto topo = analyze_topology(m);
    EXPECT_TRUE(topo.watertight());
    EXPECT_TRUE(topo.consistently_oriented());
    EXPECT_EQ(topo.euler_characteristic, 2);
    EXPECT_GT(signed_volume(m), 0.0);
  }
  // Box volume is exact.
  EXPECT_NEAR(signed_volume(make_box(Vec3::Zero(), axes, Vec3(0.01, 0.02, 0.03))), 8 * 0.01 * 0.02 * 0.03, 1e-15);
  // Icosphere vertices lie on the sphere; volume approaches 4/3 pi r^3 from below.
  const auto s = make_icosphere(Vec3::Zero(), 1.0, 4);
  for (const auto& v : s.vertices) EXPECT_NEAR(v.norm(), 1.0, 1e-12);
  EXPECT_NEAR(signed_volume(s), 4.0 / 3.0 * M_PI, 0.02);
  EXPECT_LT(signed_volume(s), 4.0 / 3.0 * M_PI);
}

TEST(Primitives, PlaneFacesItsNormal) {
  const Vec3 n = Vec3(0.2, -0.3, 1.0).normalized();
  const auto p = make_plane(Vec3(0, 0, 0.5), n, 0.1, 4);
  EXPECT_EQ(p.num_triangles(), 32u);
  for (const auto& fn : face_normals(p)) EXPECT_NEAR(fn.dot(n), 1.0, 1e-12);
}

TEST(Tool, MeshAndFiducialsFollowTheShaft) {
  const ToolPose pose{Vec3(0.0, 0.0, 0.2), Vec3(0.01, 0.02, 0.05)};
  const auto m = make_tool_mesh(pose);
  EXPECT_TRUE(validate(m).empty());
  EXPECT_GT(signed_volume(m), 0.0);
  // Same counts for any pose (the renderer keeps its buffers).
  const auto m2 = make_tool_mesh(ToolPose{Vec3(1, 2, 3), Vec3(1.1, 2, 3)});
  EXPECT_EQ(m.num_vertices(), m2.num_vertices());
  EXPECT_EQ(m.num_triangles(), m2.num_triangles());
  const auto fs = fiducial_spheres(pose);
  const Vec3 u = pose.axis_to_rcm();
  EXPECT_NEAR((fs[0].centre - pose.tip).norm(), 0.030, 1e-12);
  EXPECT_NEAR((fs[1].centre - pose.tip).norm(), 0.080, 1e-12);
  EXPECT_NEAR((fs[1].centre - pose.tip).normalized().dot(u), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(fs[0].radius, 0.010);
  EXPECT_DOUBLE_EQ(fs[1].radius, 0.012);
  EXPECT_LT((tip_from_fiducials(fs[0].centre, fs[1].centre) - pose.tip).norm(), 1e-12);
}

TEST(Scene, DefaultSceneMatchesTheDocumentedLayout) {
  const auto s = SceneConfig::default_scene();
  const Mat3 R = s.T_world_camera.linear();
  EXPECT_NEAR((R.transpose() * R - Mat3::Identity()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  // Camera looks +y (posterior), from the anterior side, 500-600 mm from the ROI wall.
  EXPECT_NEAR(R.col(2).dot(Vec3::UnitY()), 1.0, 1e-12);
  const double standoff = s.roi_world.y() - s.T_world_camera.translation().y();
  EXPECT_GE(standoff, 0.500);
  EXPECT_LE(standoff, 0.600);
  // RCM 100-150 mm from the ROI on the anterior side; -z_R points towards the ROI.
  const Vec3 rcm = s.rcm_world();
  EXPECT_GE((rcm - s.roi_world).norm(), 0.100);
  EXPECT_LE((rcm - s.roi_world).norm(), 0.150);
  EXPECT_LT(rcm.y(), s.roi_world.y());
  const Vec3 zr = s.T_world_psmbase.linear().col(2);
  EXPECT_NEAR((-zr).dot((s.roi_world - rcm).normalized()), 1.0, 1e-12);
  // Hand-eye truth composes.
  const Vec3 p(0.01, 0.02, 0.5);
  EXPECT_LT((s.T_psmbase_camera() * p - s.T_world_psmbase.inverse() * (s.T_world_camera * p)).norm(), 1e-15);
  EXPECT_THROW((void)look_at_camera(Vec3::Zero(), Vec3::Zero(), Vec3::UnitX()), std::invalid_argument);
}
