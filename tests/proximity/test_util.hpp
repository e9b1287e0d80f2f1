#pragma once
// Shared helpers of the proximity tests: random capsules, deformations, a minimal STL reader.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <tuple>
#include <random>
#include <sstream>
#include <string>

#include "frdac/proximity/capsule_query.hpp"

namespace frdac::proximity::testing {

using Vec4 = Eigen::Vector4d;

inline Vec3 rand_unit(std::mt19937_64& r) {
  std::normal_distribution<double> n;
  Vec3 v(n(r), n(r), n(r));
  return v.normalized();
}

// Random capsules around the mesh: near the surface, crossing it, inside, zero length, parallel
// to faces, through vertices and edges.
inline Capsule random_capsule(std::mt19937_64& r, const TriangleMesh& m, double scale) {
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_int_distribution<std::size_t> pv(0, m.vertices.size() - 1), pt(0, m.triangles.size() - 1);
  const int kind = static_cast<int>(u(r) * 8);
  const double rad = 0.05 * scale * u(r);
  const Tri& t = m.triangles[pt(r)];
  const Vec3 &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
  double w0 = u(r), w1 = u(r);
  if (w0 + w1 > 1) { w0 = 1 - w0; w1 = 1 - w1; }
  const Vec3 on = a + w0 * (b - a) + w1 * (c - a);
  const Vec3 n = (b - a).cross(c - a).normalized();
  const double len = scale * 0.3 * u(r);
  switch (kind) {
    case 0: {  // near the surface, random direction
      const Vec3 p = on + scale * 0.2 * u(r) * rand_unit(r);
      return {p, p + len * rand_unit(r), rad};
    }
    case 1: {  // crossing the surface
      const Vec3 d = rand_unit(r);
      return {on - 0.5 * len * d, on + 0.5 * len * d, rad};
    }
    case 2: {  // zero length
      const Vec3 p = on + scale * 0.1 * u(r) * rand_unit(r);
      return {p, p, rad};
    }
    case 3: {  // parallel to the face, above it
      const Vec3 d = (b - a).normalized();
      const Vec3 p = on + scale * 0.05 * u(r) * n;
      return {p, p + len * d, rad};
    }
    case 4: {  // through a vertex
      const Vec3 d = rand_unit(r);
      return {a - 0.3 * len * d, a + 0.7 * len * d, rad};
    }
    case 5: {  // along an edge, offset
      const Vec3 p = a + 1e-4 * scale * rand_unit(r);
      return {p, p + (b - a) * (1 + u(r)), rad};
    }
    case 6: {  // far away
      const Vec3 p = on + scale * (1 + u(r)) * rand_unit(r);
      return {p, p + len * rand_unit(r), rad};
    }
    default: {  // anywhere in the box
      const Vec3 p = m.vertices[pv(r)] + scale * 0.5 * Vec3(u(r) - 0.5, u(r) - 0.5, u(r) - 0.5);
      return {p, p + len * rand_unit(r), rad};
    }
  }
}

// Smooth random field plus per-vertex noise (arbitrary deformation for mode C).
inline std::vector<Vec3> deform(const std::vector<Vec3>& V, std::mt19937_64& r, double scale, double noise) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec3> out = V;
  for (int k = 0; k < 4; ++k) {
    const Vec3 ctr = V[static_cast<std::size_t>((u(r) + 1) * 0.5 * (V.size() - 1))];
    const Vec3 amp = 0.1 * scale * Vec3(u(r), u(r), u(r));
    const double sig = scale * (0.2 + 0.3 * (u(r) + 1));
    for (std::size_t i = 0; i < V.size(); ++i)
      out[i] += amp * std::exp(-(V[i] - ctr).squaredNorm() / (sig * sig));
  }
  for (auto& p : out) p += noise * scale * Vec3(u(r), u(r), u(r));
  return out;
}

inline double diameter(const std::vector<Vec3>& V) { return bounding_box(V).diagonal(); }

// Minimal binary/ASCII STL reader (test fixture only), vertices welded by exact position.
inline bool read_stl(const std::string& path, double scale, TriangleMesh& m) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return false;
  std::string all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::vector<Vec3> soup;
  if (all.size() >= 84) {
    std::uint32_t n;
    std::memcpy(&n, all.data() + 80, 4);
    if (84 + 50ull * n == all.size()) {
      for (std::uint32_t i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k) {
          float xyz[3];
          std::memcpy(xyz, all.data() + 84 + 50ull * i + 12 + 12 * k, 12);
          soup.emplace_back(xyz[0] * scale, xyz[1] * scale, xyz[2] * scale);
        }
    }
  }
  if (soup.empty()) {
    std::istringstream in(all);
    std::string w;
    while (in >> w)
      if (w == "vertex") {
        double x, y, z;
        in >> x >> y >> z;
        soup.emplace_back(x * scale, y * scale, z * scale);
      }
  }
  if (soup.size() < 3) return false;
  std::map<std::tuple<double, double, double>, int> id;
  for (std::size_t i = 0; i + 2 < soup.size(); i += 3) {
    Tri t;
    for (int k = 0; k < 3; ++k) {
      const auto key = std::make_tuple(soup[i + k][0], soup[i + k][1], soup[i + k][2]);
      auto it = id.find(key);
      if (it == id.end()) {
        it = id.emplace(key, static_cast<int>(m.vertices.size())).first;
        m.vertices.push_back(soup[i + k]);
      }
      t[k] = it->second;
    }
    m.triangles.push_back(t);
  }
  return true;
}

}  // namespace frdac::proximity::testing
