#include "frdac/sim/primitives.hpp"

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <utility>

namespace frdac::sim {

Vec3 any_perpendicular(const Vec3& axis) {
  const Vec3 a = axis.normalized();
  // Cross with the coordinate axis least aligned with `a`.
  Vec3 e = Vec3::UnitX();
  if (std::abs(a.y()) < std::abs(a.x()) && std::abs(a.y()) <= std::abs(a.z())) e = Vec3::UnitY();
  else if (std::abs(a.z()) < std::abs(a.x())) e = Vec3::UnitZ();
  return a.cross(e).normalized();
}

TriangleMesh make_plane(const Vec3& centre, const Vec3& normal, double half_size, int n) {
  TriangleMesh m;
  if (n < 1) n = 1;
  const Vec3 nz = normal.normalized();
  const Vec3 ex = any_perpendicular(nz);
  const Vec3 ey = nz.cross(ex);   // (ex, ey, nz) right-handed => CCW seen from +nz
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double s = -half_size + 2.0 * half_size * i / n;
      const double t = -half_size + 2.0 * half_size * j / n;
      m.vertices.push_back(centre + s * ex + t * ey);
      m.vertex_normals.push_back(nz);
    }
  auto id = [n](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.emplace_back(id(i, j), id(i + 1, j), id(i + 1, j + 1));
      m.triangles.emplace_back(id(i, j), id(i + 1, j + 1), id(i, j + 1));
    }
  return m;
}

TriangleMesh make_icosphere(const Vec3& centre, double radius, int subdivisions) {
  const double phi = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, phi, 0}, {1, phi, 0}, {-1, -phi, 0}, {1, -phi, 0},
                         {0, -1, phi}, {0, 1, phi}, {0, -1, -phi}, {0, 1, -phi},
                         {phi, 0, -1}, {phi, 0, 1}, {-phi, 0, -1}, {-phi, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<Tri> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                        {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                        {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                        {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      const int id = static_cast<int>(v.size()) - 1;
      mid.emplace(key, id);
      return id;
    };
    std::vector<Tri> g;
    g.reserve(f.size() * 4);
    for (const Tri& t : f) {
      const int a = midpoint(t[0], t[1]), b = midpoint(t[1], t[2]), c = midpoint(t[2], t[0]);
      g.emplace_back(t[0], a, c);
      g.emplace_back(t[1], b, a);
      g.emplace_back(t[2], c, b);
      g.emplace_back(a, b, c);
    }
    f = std::move(g);
  }
  TriangleMesh m;
  m.triangles = std::move(f);
  m.vertices.reserve(v.size());
  for (const auto& p : v) {
    m.vertices.push_back(centre + radius * p);
    m.vertex_normals.push_back(p);
  }
  return m;
}

TriangleMesh make_cylinder(const Vec3& a, const Vec3& b, double radius, int segments) {
  TriangleMesh m;
  if (segments < 3) segments = 3;
  const Vec3 axis = (b - a).normalized();
  const Vec3 e1 = any_perpendicular(axis);
  const Vec3 e2 = axis.cross(e1);
  for (int k = 0; k < segments; ++k) {
    const double th = 2.0 * std::numbers::pi * k / segments;
    const Vec3 r = radius * (std::cos(th) * e1 + std::sin(th) * e2);
    m.vertices.push_back(a + r);
    m.vertices.push_back(b + r);
  }
  m.vertices.push_back(a);
  m.vertices.push_back(b);
  const int ca = 2 * segments, cb = 2 * segments + 1;
  for (int k = 0; k < segments; ++k) {
    const int k2 = (k + 1) % segments;
    const int a0 = 2 * k, b0 = 2 * k + 1, a1 = 2 * k2, b1 = 2 * k2 + 1;
    m.triangles.emplace_back(a0, a1, b1);   // side, outward
    m.triangles.emplace_back(a0, b1, b0);
    m.triangles.emplace_back(ca, a1, a0);   // cap at a (normal -axis)
    m.triangles.emplace_back(cb, b0, b1);   // cap at b (normal +axis)
  }
  return m;
}

TriangleMesh make_box(const Vec3& centre, const Mat3& axes, const Vec3& h) {
  TriangleMesh m;
  for (int k = 0; k < 8; ++k) {
    const double sx = (k & 1) ? 1.0 : -1.0, sy = (k & 2) ? 1.0 : -1.0, sz = (k & 4) ? 1.0 : -1.0;
    m.vertices.push_back(centre + axes.col(0) * (sx * h.x()) + axes.col(1) * (sy * h.y()) + axes.col(2) * (sz * h.z()));
  }
  // Faces as quads (CCW seen from outside for a right-handed `axes`).
  const std::array<std::array<int, 4>, 6> q = {{{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                                {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}}};
  const bool flip = axes.determinant() < 0.0;
  for (const auto& f : q) {
    if (!flip) {
      m.triangles.emplace_back(f[0], f[1], f[2]);
      m.triangles.emplace_back(f[0], f[2], f[3]);
    } else {
      m.triangles.emplace_back(f[0], f[2], f[1]);
      m.triangles.emplace_back(f[0], f[3], f[2]);
    }
  }
  return m;
}

void append_mesh(TriangleMesh& dst, const TriangleMesh& src) {
  const int off = static_cast<int>(dst.vertices.size());
  const bool normals = (dst.vertices.empty() || !dst.vertex_normals.empty()) && !src.vertex_normals.empty();
  const bool labels = (dst.vertices.empty() || !dst.labels.empty()) && !src.labels.empty();
  dst.vertices.insert(dst.vertices.end(), src.vertices.begin(), src.vertices.end());
  for (const Tri& t : src.triangles) dst.triangles.emplace_back(t.array() + off);
  if (normals) dst.vertex_normals.insert(dst.vertex_normals.end(), src.vertex_normals.begin(), src.vertex_normals.end());
  else dst.vertex_normals.clear();
  if (labels) dst.labels.insert(dst.labels.end(), src.labels.begin(), src.labels.end());
  else dst.labels.clear();
}

}  // namespace frdac::sim
