#include "frdac/core/types.hpp"

#include <fmt/format.h>

namespace frdac {

bool all_finite(const std::vector<Vec3>& points) {
  for (const auto& p : points)
    if (!p.allFinite()) return false;
  return true;
}

Aabb bounding_box(const std::vector<Vec3>& points) {
  Aabb box;
  for (const auto& p : points) box.extend(p);
  return box;
}

std::string validate(const TriangleMesh& mesh) {
  if (mesh.vertices.empty()) return "mesh has no vertices";
  if (mesh.triangles.empty()) return "mesh has no triangles";
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    if (!mesh.vertices[i].allFinite()) return fmt::format("vertex {} is not finite", i);
  const auto n = static_cast<long long>(mesh.vertices.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Tri& t = mesh.triangles[f];
    for (int k = 0; k < 3; ++k)
      if (t[k] < 0 || t[k] >= n) return fmt::format("triangle {} has vertex index {} out of range [0, {})", f, t[k], n);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return fmt::format("triangle {} repeats a vertex index", f);
  }
  if (!mesh.vertex_normals.empty() && mesh.vertex_normals.size() != mesh.vertices.size())
    return "vertex normal count differs from vertex count";
  if (!mesh.labels.empty() && mesh.labels.size() != mesh.vertices.size())
    return "label count differs from vertex count";
  return {};
}

std::string validate(const PointCloud& cloud) {
  for (std::size_t i = 0; i < cloud.points.size(); ++i)
    if (!cloud.points[i].allFinite()) return fmt::format("point {} is not finite", i);
  if (!cloud.normals.empty()) {
    if (cloud.normals.size() != cloud.points.size()) return "normal count differs from point count";
    for (std::size_t i = 0; i < cloud.normals.size(); ++i)
      if (!cloud.normals[i].allFinite()) return fmt::format("normal {} is not finite", i);
  }
  return {};
}

}  // namespace frdac
