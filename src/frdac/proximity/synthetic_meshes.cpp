/// @file synthetic_meshes.cpp
/// Procedural test and benchmark meshes (see header).

#include "frdac/proximity/synthetic_meshes.hpp"

#include <cmath>
#include <map>
#include <numbers>
#include <utility>

namespace frdac::proximity {
namespace {

// Ring grid: rings x segments vertices, quads split into two triangles, outward orientation
// checked against the ring centre.
void ring_grid(TriangleMesh& m, int segments, int rings, const std::vector<Vec3>& centres) {
  for (int r = 0; r + 1 < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const int s1 = (s + 1) % segments;
      const int a = r * segments + s, b = r * segments + s1, c = (r + 1) * segments + s1,
                d = (r + 1) * segments + s;
      m.triangles.emplace_back(a, b, c);
      m.triangles.emplace_back(a, c, d);
    }
  }
  // Orientation: the first triangle's normal must point away from its ring centre.
  const Tri& t = m.triangles.front();
  const Vec3 n = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
  if (n.dot(m.vertices[t[0]] - centres[0]) < 0.0)
    for (Tri& tr : m.triangles) std::swap(tr[1], tr[2]);
}

}  // namespace

TriangleMesh procedural_aorta(std::size_t target_triangles, int segments) {
  const double pi = std::numbers::pi;
  const double L_asc = 0.060, R_arch = 0.055, L_desc = 0.260;
  const double L = L_asc + pi * R_arch + L_desc;
  const int rings = std::max(2, static_cast<int>(std::lround(static_cast<double>(target_triangles) /
                                                             (2.0 * segments))) + 1);
  TriangleMesh m;
  std::vector<Vec3> centres;
  const Vec3 N = Vec3::UnitY();
  for (int r = 0; r < rings; ++r) {
    const double s = L * r / (rings - 1);
    Vec3 c, T;
    if (s <= L_asc) {
      c = Vec3(0, 0, s);
      T = Vec3::UnitZ();
    } else if (s <= L_asc + pi * R_arch) {
      const double phi = (s - L_asc) / R_arch;  // 0 .. pi over the top
      c = Vec3(R_arch - R_arch * std::cos(phi), 0, L_asc + R_arch * std::sin(phi));
      T = Vec3(std::sin(phi), 0, std::cos(phi));
    } else {
      c = Vec3(2 * R_arch, 0, L_asc - (s - L_asc - pi * R_arch));
      T = -Vec3::UnitZ();
    }
    const Vec3 B = T.cross(N);
    const double f = s / L;
    const double base = 0.014 - 0.004 * f + 0.006 * std::exp(-std::pow((f - 0.72) / 0.04, 2));
    centres.push_back(c);
    for (int k = 0; k < segments; ++k) {
      const double th = 2 * pi * k / segments;
      const double rad = base * (1.0 + 0.04 * std::cos(5 * th) + 0.02 * std::cos(11 * th));
      m.vertices.push_back(c + rad * (std::cos(th) * N + std::sin(th) * B));
    }
  }
  ring_grid(m, segments, rings, centres);
  return m;
}

TriangleMesh tube(double radius, double length, int segments, int rings) {
  TriangleMesh m;
  std::vector<Vec3> centres;
  for (int r = 0; r < rings; ++r) {
    const double z = length * r / (rings - 1);
    centres.emplace_back(0, 0, z);
    for (int k = 0; k < segments; ++k) {
      const double th = 2 * std::numbers::pi * k / segments;
      m.vertices.emplace_back(radius * std::cos(th), radius * std::sin(th), z);
    }
  }
  ring_grid(m, segments, rings, centres);
  return m;
}

TriangleMesh icosphere(int subdivisions, double radius) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> V = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& v : V) v.normalize();
  std::vector<Tri> F = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                        {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                        {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int it = 0; it < subdivisions; ++it) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto f = mid.find(key);
      if (f != mid.end()) return f->second;
      V.push_back((V[a] + V[b]).normalized());
      const int id = static_cast<int>(V.size()) - 1;
      mid.emplace(key, id);
      return id;
    };
    std::vector<Tri> G;
    G.reserve(F.size() * 4);
    for (const Tri& f : F) {
      const int ab = midpoint(f[0], f[1]), bc = midpoint(f[1], f[2]), ca = midpoint(f[2], f[0]);
      G.emplace_back(f[0], ab, ca);
      G.emplace_back(f[1], bc, ab);
      G.emplace_back(f[2], ca, bc);
      G.emplace_back(ab, bc, ca);
    }
    F.swap(G);
  }
  TriangleMesh m;
  for (auto& v : V) m.vertices.push_back(radius * v);
  m.triangles = F;
  return m;
}

}  // namespace frdac::proximity
