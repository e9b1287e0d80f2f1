// Tests of the core mesh_ops on hand-built meshes with known answers.
#include <gtest/gtest.h>

#include <cmath>

#include "frdac/core/mesh_ops.hpp"
#include "frdac_test/closed_mesh.hpp"

namespace {
using frdac::Tri;
using frdac::TriangleMesh;
using frdac::Vec3;

TriangleMesh tetrahedron(const Vec3& o = Vec3::Zero(), double s = 1.0) {
  TriangleMesh m;
  m.vertices = {o, o + Vec3(s, 0, 0), o + Vec3(0, s, 0), o + Vec3(0, 0, s)};
  // Outward (counter-clockwise seen from outside).
  m.triangles = {Tri(0, 2, 1), Tri(0, 1, 3), Tri(0, 3, 2), Tri(1, 2, 3)};
  return m;
}

TriangleMesh append(TriangleMesh a, const TriangleMesh& b) {
  const int off = static_cast<int>(a.vertices.size());
  a.vertices.insert(a.vertices.end(), b.vertices.begin(), b.vertices.end());
  for (const Tri& t : b.triangles) a.triangles.emplace_back(t[0] + off, t[1] + off, t[2] + off);
  return a;
}

// Unit cube without its top (z = 1) face: 10 triangles, outward.
TriangleMesh open_box() {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  m.triangles = {Tri(0, 2, 3), Tri(0, 3, 1),   // bottom z=0, normal -z
                 Tri(0, 1, 5), Tri(0, 5, 4),   // y=0, normal -y
                 Tri(2, 6, 7), Tri(2, 7, 3),   // y=1, normal +y
                 Tri(0, 4, 6), Tri(0, 6, 2),   // x=0, normal -x
                 Tri(1, 3, 7), Tri(1, 7, 5)};  // x=1, normal +x
  return m;
}
}  // namespace

TEST(MeshOps, TetrahedronIsClosedOrientedGenusZero) {
  const auto m = tetrahedron();
  const auto t = frdac::analyze_topology(m);
  frdac::mesh_checks::expect_closed_oriented_genus0(t);
  EXPECT_NEAR(frdac::signed_volume(m), 1.0 / 6.0, 1e-15);
  EXPECT_NEAR(frdac::surface_area(m), 1.5 + std::sqrt(3.0) / 2.0, 1e-14);
  EXPECT_EQ(frdac::count_self_intersections(m, 0), 0u);
}

TEST(MeshOps, NormalsPointOutward) {
  const auto m = tetrahedron();
  const auto fn = frdac::face_normals(m);
  EXPECT_TRUE(fn[0].isApprox(Vec3(0, 0, -1)));
  EXPECT_TRUE(fn[3].isApprox(Vec3(1, 1, 1).normalized()));
  const auto vn = frdac::area_weighted_vertex_normals(m);
  // Vertex 0: faces with normals -z, -y, -x, each of area 1/2.
  EXPECT_TRUE(vn[0].isApprox(Vec3(-1, -1, -1).normalized()));
  for (const auto& n : vn) EXPECT_NEAR(n.norm(), 1.0, 1e-12);
}

TEST(MeshOps, OpenBoxHasFourBoundaryEdges) {
  const auto m = open_box();
  const auto t = frdac::analyze_topology(m);
  EXPECT_EQ(t.boundary_edges, 4u);
  EXPECT_FALSE(t.watertight());
  EXPECT_TRUE(t.edge_manifold());
  EXPECT_TRUE(t.vertex_manifold());
  EXPECT_TRUE(t.consistently_oriented());
  EXPECT_EQ(t.euler_characteristic, 1);  // a disc
  EXPECT_NEAR(frdac::surface_area(m), 5.0, 1e-14);
}

TEST(MeshOps, FlippedFaceIsInconsistent) {
  auto m = tetrahedron();
  std::swap(m.triangles[3][1], m.triangles[3][2]);
  const auto t = frdac::analyze_topology(m);
  EXPECT_TRUE(t.watertight());
  EXPECT_EQ(t.inconsistent_edges, 3u);
  EXPECT_FALSE(t.consistently_oriented());
}

TEST(MeshOps, InwardTetrahedronHasNegativeVolume) {
  auto m = tetrahedron();
  for (auto& f : m.triangles) std::swap(f[1], f[2]);
  EXPECT_NEAR(frdac::signed_volume(m), -1.0 / 6.0, 1e-15);
  EXPECT_TRUE(frdac::analyze_topology(m).consistently_oriented());
}

TEST(MeshOps, BowTieVertexIsNonManifold) {
  // Two triangles that share only vertex 0.
  TriangleMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(-1, 0, 0), Vec3(-1, -1, 0)};
  m.triangles = {Tri(0, 1, 2), Tri(0, 3, 4)};
  const auto t = frdac::analyze_topology(m);
  EXPECT_EQ(t.non_manifold_vertices, 1u);
  EXPECT_TRUE(t.edge_manifold());
  EXPECT_EQ(t.components, 2u);
  EXPECT_EQ(frdac::count_self_intersections(m, 0), 0u);
}

TEST(MeshOps, TwoClosedTetrahedraSharingAVertexAreWatertightButNotVertexManifold) {
  auto a = tetrahedron();
  TriangleMesh b = tetrahedron(Vec3(0, 0, 0), -1.0);  // mirrored through the origin: inward
  for (auto& f : b.triangles) std::swap(f[1], f[2]);   // make it outward
  auto m = append(a, b);
  // Weld vertex 0 of b onto vertex 0 of a.
  for (std::size_t f = 4; f < m.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k)
      if (m.triangles[f][k] == 4) m.triangles[f][k] = 0;
  const auto t = frdac::analyze_topology(m);
  EXPECT_TRUE(t.watertight());
  EXPECT_EQ(t.non_manifold_vertices, 1u);
  EXPECT_EQ(t.isolated_vertices, 1u);  // the old vertex 4
  EXPECT_EQ(frdac::count_self_intersections(m, 0), 0u);
  EXPECT_GT(frdac::signed_volume(m), 0.0);
}

TEST(MeshOps, NonManifoldEdge) {
  TriangleMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1)};
  m.triangles = {Tri(0, 1, 2), Tri(1, 0, 3), Tri(0, 1, 4)};
  const auto t = frdac::analyze_topology(m);
  EXPECT_EQ(t.non_manifold_edges, 1u);
  EXPECT_FALSE(t.edge_manifold());
}

TEST(MeshOps, IntersectingTetrahedraAreDetected) {
  const auto m = append(tetrahedron(), tetrahedron(Vec3(0.2, 0.2, 0.2)));
  EXPECT_GT(frdac::count_self_intersections(m, 0), 0u);
  EXPECT_EQ(frdac::count_self_intersections(m, 1), 1u);  // early stop
  // Far apart: none.
  const auto far = append(tetrahedron(), tetrahedron(Vec3(5, 5, 5)));
  EXPECT_EQ(frdac::count_self_intersections(far, 0), 0u);
}

TEST(MeshOps, SharedVertexAndEdgeCases) {
  // Two triangles sharing vertex 0; the second pierces the first away from the shared vertex.
  TriangleMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0), Vec3(0.5, 0.5, -1), Vec3(0.5, 0.5, 1)};
  m.triangles = {Tri(0, 1, 2), Tri(0, 3, 4)};
  EXPECT_EQ(frdac::count_self_intersections(m, 0), 1u);
  // Sharing a vertex and only touching there: no intersection.
  m.vertices[3] = Vec3(-1, -1, -1);
  m.vertices[4] = Vec3(-1, -2, 1);
  EXPECT_EQ(frdac::count_self_intersections(m, 0), 0u);
  // Coplanar fold-over across a shared edge: an intersection.
  TriangleMesh f;
  f.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.3, 1, 0), Vec3(0.6, 0.8, 0)};
  f.triangles = {Tri(0, 1, 2), Tri(1, 0, 3)};
  EXPECT_EQ(frdac::count_self_intersections(f, 0), 1u);
  // Proper hinge (third vertices on opposite sides): none.
  f.vertices[3] = Vec3(0.5, -1, 0.2);
  EXPECT_EQ(frdac::count_self_intersections(f, 0), 0u);
  // Coplanar triangles sharing a vertex with overlapping sectors: an intersection.
  TriangleMesh c;
  c.vertices = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0), Vec3(2, 1, 0), Vec3(1, 2, 0)};
  c.triangles = {Tri(0, 1, 2), Tri(0, 3, 4)};
  EXPECT_EQ(frdac::count_self_intersections(c, 0), 1u);
}

TEST(MeshOps, MergeDuplicateVerticesWeldsASoup) {
  const auto tet = tetrahedron();
  TriangleMesh soup;
  for (const Tri& t : tet.triangles) {
    const int base = static_cast<int>(soup.vertices.size());
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(tet.vertices[static_cast<std::size_t>(t[k])]);
    soup.triangles.emplace_back(base, base + 1, base + 2);
  }
  EXPECT_FALSE(frdac::analyze_topology(soup).watertight());
  const auto welded = frdac::merge_duplicate_vertices(soup);
  EXPECT_EQ(welded.vertices.size(), 4u);
  EXPECT_TRUE(frdac::analyze_topology(welded).watertight());
  EXPECT_EQ(frdac::analyze_topology(welded).euler_characteristic, 2);
  // With a tolerance, near-duplicates merge too, and collapsed faces are dropped.
  auto noisy = soup;
  for (std::size_t i = 0; i < noisy.vertices.size(); ++i) noisy.vertices[i] += Vec3::Constant(1e-7 * static_cast<double>(i % 3));
  EXPECT_GT(frdac::merge_duplicate_vertices(noisy, 0.0).vertices.size(), 4u);
  EXPECT_EQ(frdac::merge_duplicate_vertices(noisy, 1e-6).vertices.size(), 4u);
  const auto collapsed = frdac::merge_duplicate_vertices(tet, 2.0);
  EXPECT_EQ(collapsed.vertices.size(), 1u);
  EXPECT_TRUE(collapsed.triangles.empty());
}

TEST(MeshOps, VerticesAsCloudKeepsNormals) {
  auto m = tetrahedron();
  auto c = frdac::vertices_as_cloud(m);
  EXPECT_EQ(c.size(), 4u);
  EXPECT_FALSE(c.has_normals());
  m.vertex_normals = frdac::area_weighted_vertex_normals(m);
  c = frdac::vertices_as_cloud(m);
  EXPECT_TRUE(c.has_normals());
}
