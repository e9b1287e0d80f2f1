// Surface sampling (mesh_ops.hpp, sample_surface): area-proportional, on the surface, deterministic.
#include <gtest/gtest.h>

#include <cmath>

#include "frdac/core/mesh_ops.hpp"

namespace {

using frdac::TriangleMesh;
using frdac::Vec3;

// Two triangles in z = 0: one of area 0.5 (x in [0, 1]) and one of area 4.5 (x in [2, 5]).
TriangleMesh two_triangles() {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {5, 0, 0}, {2, 3, 0}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  return m;
}

TEST(SampleSurface, PointsLieOnTheSurfaceInProportionToTheArea) {
  const frdac::PointCloud c = frdac::sample_surface(two_triangles(), 20000, 7);
  ASSERT_EQ(c.size(), 20000u);
  ASSERT_TRUE(c.has_normals());
  std::size_t on_large = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vec3& p = c.points[i];
    EXPECT_EQ(p.z(), 0.0);
    EXPECT_NEAR(c.normals[i].z(), 1.0, 1e-15);  // counter-clockwise seen from +z
    const bool large = p.x() >= 2.0;
    if (large) {
      ++on_large;
      EXPECT_LE((p.x() - 2.0) + p.y(), 3.0 + 1e-12);  // inside x + y <= 5 from (2, 0)
    } else {
      EXPECT_LE(p.x() + p.y(), 1.0 + 1e-12);
      EXPECT_GE(p.x(), 0.0);
      EXPECT_GE(p.y(), 0.0);
    }
  }
  // Expected share 4.5 / 5 = 0.9; binomial sd = sqrt(0.09 / 20000) = 0.0021.
  EXPECT_NEAR(static_cast<double>(on_large) / 20000.0, 0.9, 0.01);
}

TEST(SampleSurface, UniformWithinATriangle) {
  // The mean of uniform samples of a triangle is its centroid.
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.triangles = {{0, 1, 2}};
  const frdac::PointCloud c = frdac::sample_surface(m, 40000, 3);
  Vec3 mean = Vec3::Zero();
  for (const Vec3& p : c.points) mean += p;
  mean /= static_cast<double>(c.size());
  EXPECT_NEAR(mean.x(), 1.0 / 3.0, 0.005);
  EXPECT_NEAR(mean.y(), 1.0 / 3.0, 0.005);
}

TEST(SampleSurface, DeterministicInTheSeedAndRefusesBadMeshes) {
  const auto a = frdac::sample_surface(two_triangles(), 100, 5);
  const auto b = frdac::sample_surface(two_triangles(), 100, 5);
  const auto c = frdac::sample_surface(two_triangles(), 100, 6);
  EXPECT_EQ(a.points, b.points);
  EXPECT_NE(a.points, c.points);
  TriangleMesh flat;
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.triangles = {{0, 1, 2}};
  EXPECT_THROW((void)frdac::sample_surface(flat, 10), std::invalid_argument);
  TriangleMesh broken = two_triangles();
  broken.triangles[1][2] = 99;
  EXPECT_THROW((void)frdac::sample_surface(broken, 10), std::invalid_argument);
  EXPECT_TRUE(frdac::sample_surface(two_triangles(), 0).empty());
}

}  // namespace
