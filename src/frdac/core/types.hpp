#pragma once
/// @file types.hpp
/// Core value types of frdac: triangle meshes and point clouds.
///
/// Contract for every type here:
///  - SI units (metres, seconds). Files in millimetres are converted once at load time
///    (see io.hpp, `LengthUnit`).
///  - Coordinates are double precision; a mesh or cloud carries no frame itself, the frame is in the
///    name of the variable that holds it (`mesh_model`, `cloud_camera`, ...).
///  - Nothing here validates on construction; use `validate()` at the boundary where data enters.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace frdac {

using Vec3 = Eigen::Vector3d;   ///< a point or direction, metres
using Vec3f = Eigen::Vector3f;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Tri = Eigen::Vector3i;    ///< three vertex indices, counter-clockwise seen from outside

/// Indexed triangle mesh with fixed topology. Triangles are oriented (counter-clockwise when seen
/// from the side the normal points to). Vertex correspondence is kept by every deformation.
struct TriangleMesh {
  std::vector<Vec3> vertices;          ///< [m]
  std::vector<Tri> triangles;          ///< indices into `vertices`
  std::vector<Vec3> vertex_normals;    ///< optional, unit, same size as vertices when present
  std::vector<std::uint8_t> labels;    ///< optional per-vertex region label (phantom::Region)

  [[nodiscard]] std::size_t num_vertices() const { return vertices.size(); }
  [[nodiscard]] std::size_t num_triangles() const { return triangles.size(); }
  [[nodiscard]] bool empty() const { return vertices.empty() || triangles.empty(); }
};

/// Unorganized point cloud, optionally with normals, stamped with its capture time.
struct PointCloud {
  std::vector<Vec3> points;            ///< [m]
  std::vector<Vec3> normals;           ///< optional, unit, same size as points when present
  double stamp = 0.0;                  ///< capture time [s] (simulated or wall clock)

  [[nodiscard]] std::size_t size() const { return points.size(); }
  [[nodiscard]] bool empty() const { return points.empty(); }
  [[nodiscard]] bool has_normals() const { return !normals.empty() && normals.size() == points.size(); }
};

/// Axis-aligned bounding box.
struct Aabb {
  Vec3 min = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 max = Vec3::Constant(-std::numeric_limits<double>::infinity());
  void extend(const Vec3& p) { min = min.cwiseMin(p); max = max.cwiseMax(p); }
  [[nodiscard]] Vec3 extent() const { return (max - min).cwiseMax(0.0); }
  [[nodiscard]] double diagonal() const { return extent().norm(); }
  [[nodiscard]] bool valid() const { return (min.array() <= max.array()).all(); }
};

/// True when every coordinate of every point is finite.
[[nodiscard]] bool all_finite(const std::vector<Vec3>& points);

/// Bounding box of a set of points (invalid box for an empty set).
[[nodiscard]] Aabb bounding_box(const std::vector<Vec3>& points);

/// Checks a mesh at a data boundary: non-empty, finite vertices, indices in range, no triangle that
/// repeats a vertex index. Returns an empty string when valid, otherwise a one-line reason.
[[nodiscard]] std::string validate(const TriangleMesh& mesh);

/// Checks a cloud at a data boundary: finite points (and normals if present). Empty is allowed
/// here (callers decide); returns an empty string when valid, otherwise a one-line reason.
[[nodiscard]] std::string validate(const PointCloud& cloud);

}  // namespace frdac
