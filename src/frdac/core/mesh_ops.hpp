#pragma once
/// @file mesh_ops.hpp
/// Mesh geometry and topology utilities: normals, area, topology checks, self-intersection.

#include <cstddef>
#include <cstdint>
#include <utility>
#include <string>
#include <vector>

#include "frdac/core/types.hpp"

namespace frdac {

/// Area-weighted vertex normals (sum of un-normalised face normals, i.e. weighted by 2x area),
/// normalised; vertices with no incident non-degenerate face get (0, 0, 0).
[[nodiscard]] std::vector<Vec3> area_weighted_vertex_normals(const TriangleMesh& mesh);

/// Unit face normals (zero vector for degenerate faces).
[[nodiscard]] std::vector<Vec3> face_normals(const TriangleMesh& mesh);

/// Total surface area [m^2].
[[nodiscard]] double surface_area(const TriangleMesh& mesh);

/// Signed enclosed volume [m^3] (divergence theorem). Positive for a closed outward-oriented mesh.
[[nodiscard]] double signed_volume(const TriangleMesh& mesh);

/// Topology report of a mesh.
struct TopologyReport {
  std::size_t boundary_edges = 0;        ///< edges with one incident face
  std::size_t non_manifold_edges = 0;    ///< edges with more than two incident faces
  std::size_t inconsistent_edges = 0;    ///< interior edges whose two faces traverse it in the same direction
  std::size_t non_manifold_vertices = 0; ///< vertices whose incident faces form more than one fan
  std::size_t isolated_vertices = 0;     ///< vertices referenced by no face
  std::size_t degenerate_faces = 0;      ///< faces with a repeated index or zero area
  std::size_t duplicate_faces = 0;       ///< faces with the same vertex set as another
  long euler_characteristic = 0;         ///< V - E + F
  std::size_t components = 0;            ///< connected components (by shared edges)

  [[nodiscard]] bool watertight() const { return boundary_edges == 0 && non_manifold_edges == 0; }
  [[nodiscard]] bool edge_manifold() const { return non_manifold_edges == 0; }
  [[nodiscard]] bool vertex_manifold() const { return non_manifold_vertices == 0; }
  [[nodiscard]] bool consistently_oriented() const { return inconsistent_edges == 0; }
};
[[nodiscard]] TopologyReport analyze_topology(const TriangleMesh& mesh);

/// Number of pairs of non-adjacent triangles that intersect (exact up to double rounding; pairs
/// sharing a vertex are tested for intersection away from the shared vertex). Uses a uniform grid,
/// O(F) for well-spread meshes. `max_report` stops early once that many are found.
[[nodiscard]] std::size_t count_self_intersections(const TriangleMesh& mesh, std::size_t max_report = 1);
/// The intersecting pairs themselves (triangle indices, smaller first), in the order found; the
/// same test and `max_report` (0 = all) as `count_self_intersections`.
[[nodiscard]] std::vector<std::pair<std::uint32_t, std::uint32_t>> self_intersecting_pairs(const TriangleMesh& mesh,
                                                                                          std::size_t max_report = 1);

/// Merges vertices closer than `tolerance` [m] (e.g. the triangle soup of an STL file) and drops
/// faces that become degenerate. Keeps the first occurrence's position.
[[nodiscard]] TriangleMesh merge_duplicate_vertices(const TriangleMesh& soup, double tolerance = 0.0);

/// Returns the mesh's vertices as a cloud (with normals if the mesh has them).
[[nodiscard]] PointCloud vertices_as_cloud(const TriangleMesh& mesh);

/// `count` points drawn uniformly on the surface (a triangle with probability proportional to its
/// area, then uniform barycentrics), each with the vertex normals interpolated at it (area-weighted
/// vertex normals when the mesh has none), unit. Deterministic in `seed`.
/// Why: an STL/OBJ mesh registered as a cloud needs samples where the surface is, not where the
/// mesher put vertices. Throws std::invalid_argument for an invalid mesh or a zero total area.
[[nodiscard]] PointCloud sample_surface(const TriangleMesh& mesh, std::size_t count, std::uint64_t seed = 1);

}  // namespace frdac
