#include "frdac/core/mesh_ops.hpp"
#include "frdac/core/rng.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <random>
#include <stdexcept>
#include <unordered_map>

namespace frdac {

namespace {

Vec3 face_cross(const TriangleMesh& m, const Tri& t) {
  const Vec3& a = m.vertices[static_cast<std::size_t>(t[0])];
  const Vec3& b = m.vertices[static_cast<std::size_t>(t[1])];
  const Vec3& c = m.vertices[static_cast<std::size_t>(t[2])];
  return (b - a).cross(c - a);
}

// Union-find with path halving.
struct Dsu {
  std::vector<std::size_t> parent;
  explicit Dsu(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), std::size_t{0}); }
  std::size_t find(std::size_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  }
  void unite(std::size_t a, std::size_t b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// ---------------------------------------------------------------------------------------------
// Exact-up-to-rounding predicates for triangle-triangle intersection.

double orient3d(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return (b - a).cross(c - a).dot(d - a);
}

double orient2d(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

int sgn(double v) { return (v > 0.0) - (v < 0.0); }

bool on_segment_2d(const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r) {
  // r collinear with pq: is it within the box of pq?
  return std::min(p.x(), q.x()) <= r.x() && r.x() <= std::max(p.x(), q.x()) && std::min(p.y(), q.y()) <= r.y() &&
         r.y() <= std::max(p.y(), q.y());
}

bool segments_intersect_2d(const Eigen::Vector2d& p1, const Eigen::Vector2d& p2, const Eigen::Vector2d& q1,
                           const Eigen::Vector2d& q2) {
  const int d1 = sgn(orient2d(q1, q2, p1));
  const int d2 = sgn(orient2d(q1, q2, p2));
  const int d3 = sgn(orient2d(p1, p2, q1));
  const int d4 = sgn(orient2d(p1, p2, q2));
  if (d1 * d2 < 0 && d3 * d4 < 0) return true;
  if (d1 == 0 && on_segment_2d(q1, q2, p1)) return true;
  if (d2 == 0 && on_segment_2d(q1, q2, p2)) return true;
  if (d3 == 0 && on_segment_2d(p1, p2, q1)) return true;
  if (d4 == 0 && on_segment_2d(p1, p2, q2)) return true;
  return false;
}

bool point_in_triangle_2d(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                          const Eigen::Vector2d& c) {
  const int s1 = sgn(orient2d(a, b, p));
  const int s2 = sgn(orient2d(b, c, p));
  const int s3 = sgn(orient2d(c, a, p));
  const bool has_neg = s1 < 0 || s2 < 0 || s3 < 0;
  const bool has_pos = s1 > 0 || s2 > 0 || s3 > 0;
  return !(has_neg && has_pos);
}

// Closed segment pq vs closed triangle abc (touching counts).
bool segment_hits_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c) {
  const int sp = sgn(orient3d(a, b, c, p));
  const int sq = sgn(orient3d(a, b, c, q));
  if (sp == sq && sp != 0) return false;
  if (sp == 0 && sq == 0) {
    // Coplanar: project onto the dominant plane of the triangle normal.
    const Vec3 n = (b - a).cross(c - a);
    int drop = 0;
    if (std::abs(n.y()) > std::abs(n[drop])) drop = 1;
    if (std::abs(n.z()) > std::abs(n[drop])) drop = 2;
    const int i0 = (drop + 1) % 3;
    const int i1 = (drop + 2) % 3;
    auto pr = [&](const Vec3& v) { return Eigen::Vector2d(v[i0], v[i1]); };
    const auto P = pr(p), Q = pr(q), A = pr(a), B = pr(b), C = pr(c);
    if (point_in_triangle_2d(P, A, B, C) || point_in_triangle_2d(Q, A, B, C)) return true;
    return segments_intersect_2d(P, Q, A, B) || segments_intersect_2d(P, Q, B, C) ||
           segments_intersect_2d(P, Q, C, A);
  }
  // The segment crosses (or touches) the plane: the line pq must pass inside the triangle.
  const int s1 = sgn(orient3d(p, q, a, b));
  const int s2 = sgn(orient3d(p, q, b, c));
  const int s3 = sgn(orient3d(p, q, c, a));
  const bool has_neg = s1 < 0 || s2 < 0 || s3 < 0;
  const bool has_pos = s1 > 0 || s2 > 0 || s3 > 0;
  return !(has_neg && has_pos);
}

// Do triangles f and g (by vertex index) intersect other than in their shared vertices/edge?
bool triangles_intersect(const TriangleMesh& m, const Tri& f, const Tri& g) {
  auto P = [&](int i) -> const Vec3& { return m.vertices[static_cast<std::size_t>(i)]; };
  int shared = 0;
  std::array<int, 3> fi{-1, -1, -1};  // for each vertex of f, index in g or -1
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (f[i] == g[j]) {
        fi[static_cast<std::size_t>(i)] = j;
        ++shared;
      }
  if (shared == 3) return true;  // duplicate face
  if (shared == 0) {
    for (int i = 0; i < 3; ++i) {
      if (segment_hits_triangle(P(f[i]), P(f[(i + 1) % 3]), P(g[0]), P(g[1]), P(g[2]))) return true;
      if (segment_hits_triangle(P(g[i]), P(g[(i + 1) % 3]), P(f[0]), P(f[1]), P(f[2]))) return true;
    }
    return false;
  }
  if (shared == 1) {
    int i = 0;
    while (fi[static_cast<std::size_t>(i)] < 0) ++i;
    const int j = fi[static_cast<std::size_t>(i)];
    // Edges opposite the shared vertex.
    const Vec3& fa = P(f[(i + 1) % 3]);
    const Vec3& fb = P(f[(i + 2) % 3]);
    const Vec3& ga = P(g[(j + 1) % 3]);
    const Vec3& gb = P(g[(j + 2) % 3]);
    return segment_hits_triangle(fa, fb, P(g[0]), P(g[1]), P(g[2])) ||
           segment_hits_triangle(ga, gb, P(f[0]), P(f[1]), P(f[2]));
  }
  // shared == 2: only a coplanar fold-over (both third vertices on the same side) intersects.
  int fa = 0;
  while (fi[static_cast<std::size_t>(fa)] >= 0) ++fa;
  int gc = 0;
  while (g[gc] == f[0] || g[gc] == f[1] || g[gc] == f[2]) ++gc;
  const Vec3& u = P(f[(fa + 1) % 3]);
  const Vec3& v = P(f[(fa + 2) % 3]);
  const Vec3& a = P(f[fa]);
  const Vec3& b = P(g[gc]);
  if (orient3d(u, v, a, b) != 0.0) return false;
  const Vec3 ca = (v - u).cross(a - u);
  const Vec3 cb = (v - u).cross(b - u);
  return ca.dot(cb) > 0.0;
}

}  // namespace

std::vector<Vec3> face_normals(const TriangleMesh& mesh) {
  std::vector<Vec3> n(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Vec3 c = face_cross(mesh, mesh.triangles[f]);
    const double len = c.norm();
    n[f] = len > 0.0 ? Vec3(c / len) : Vec3::Zero();
  }
  return n;
}

std::vector<Vec3> area_weighted_vertex_normals(const TriangleMesh& mesh) {
  std::vector<Vec3> n(mesh.vertices.size(), Vec3::Zero());
  for (const Tri& t : mesh.triangles) {
    const Vec3 c = face_cross(mesh, t);
    for (int k = 0; k < 3; ++k) n[static_cast<std::size_t>(t[k])] += c;
  }
  for (auto& v : n) {
    const double len = v.norm();
    v = len > 0.0 ? Vec3(v / len) : Vec3::Zero();
  }
  return n;
}

double surface_area(const TriangleMesh& mesh) {
  double a = 0.0;
  for (const Tri& t : mesh.triangles) a += 0.5 * face_cross(mesh, t).norm();
  return a;
}

double signed_volume(const TriangleMesh& mesh) {
  double v = 0.0;
  for (const Tri& t : mesh.triangles) {
    const Vec3& a = mesh.vertices[static_cast<std::size_t>(t[0])];
    const Vec3& b = mesh.vertices[static_cast<std::size_t>(t[1])];
    const Vec3& c = mesh.vertices[static_cast<std::size_t>(t[2])];
    v += a.dot(b.cross(c));
  }
  return v / 6.0;
}

TopologyReport analyze_topology(const TriangleMesh& mesh) {
  TopologyReport r;
  const std::size_t nv = mesh.vertices.size();
  const std::size_t nf = mesh.triangles.size();

  // Directed half-edges keyed by the undirected edge.
  struct HalfEdge {
    std::uint64_t key;
    std::uint32_t face;
    bool forward;  // traversed from the smaller to the larger index
  };
  std::vector<HalfEdge> he;
  he.reserve(3 * nf);
  std::vector<char> used(nv, 0);
  for (std::size_t f = 0; f < nf; ++f) {
    const Tri& t = mesh.triangles[f];
    const bool repeated = t[0] == t[1] || t[1] == t[2] || t[0] == t[2];
    if (repeated || face_cross(mesh, t).squaredNorm() == 0.0) ++r.degenerate_faces;
    for (int k = 0; k < 3; ++k) {
      used[static_cast<std::size_t>(t[k])] = 1;
      const auto a = static_cast<std::uint32_t>(t[k]);
      const auto b = static_cast<std::uint32_t>(t[(k + 1) % 3]);
      if (a == b) continue;
      const std::uint32_t lo = std::min(a, b), hi = std::max(a, b);
      he.push_back({(static_cast<std::uint64_t>(lo) << 32) | hi, static_cast<std::uint32_t>(f), a < b});
    }
  }
  std::sort(he.begin(), he.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  });
  Dsu faces(nf);
  std::size_t edges = 0;
  // Walk the sorted half-edges group by group (one group per undirected edge).
  std::size_t group_start = 0;
  for (std::size_t i = 1; i <= he.size(); ++i) {
    if (i < he.size() && he[i].key == he[group_start].key) {
      faces.unite(he[group_start].face, he[i].face);
      continue;
    }
    if (he.empty()) break;
    const std::size_t count = i - group_start;
    ++edges;
    if (count == 1) ++r.boundary_edges;
    if (count > 2) ++r.non_manifold_edges;
    if (count == 2 && he[group_start].forward == he[group_start + 1].forward) ++r.inconsistent_edges;
    group_start = i;
  }
  for (std::size_t v = 0; v < nv; ++v)
    if (!used[v]) ++r.isolated_vertices;
  for (std::size_t f = 0; f < nf; ++f)
    if (faces.find(f) == f) ++r.components;
  r.euler_characteristic = static_cast<long>(nv) - static_cast<long>(edges) + static_cast<long>(nf);

  // Duplicate faces (same vertex set).
  std::vector<std::array<int, 3>> sorted(nf);
  for (std::size_t f = 0; f < nf; ++f) {
    sorted[f] = {mesh.triangles[f][0], mesh.triangles[f][1], mesh.triangles[f][2]};
    std::sort(sorted[f].begin(), sorted[f].end());
  }
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t f = 1; f < nf; ++f)
    if (sorted[f] == sorted[f - 1]) ++r.duplicate_faces;

  // Vertex manifoldness: the faces around a vertex must form a single fan (connected through
  // edges incident to the vertex).
  std::vector<std::size_t> start(nv + 1, 0);
  for (const Tri& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) ++start[static_cast<std::size_t>(t[k]) + 1];
  for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<std::uint32_t> vf(start[nv]);
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) vf[fill[static_cast<std::size_t>(mesh.triangles[f][k])]++] = static_cast<std::uint32_t>(f);
  }
  std::vector<std::pair<int, std::uint32_t>> spokes;  // (other vertex, local face index)
  std::vector<std::uint32_t> parent;
  for (std::size_t v = 0; v < nv; ++v) {
    const std::size_t b = start[v], e = start[v + 1];
    if (e - b <= 1) continue;
    spokes.clear();
    parent.resize(e - b);
    for (std::size_t k = b; k < e; ++k) {
      parent[k - b] = static_cast<std::uint32_t>(k - b);
      const Tri& t = mesh.triangles[vf[k]];
      for (int c = 0; c < 3; ++c)
        if (t[c] != static_cast<int>(v)) spokes.emplace_back(t[c], static_cast<std::uint32_t>(k - b));
    }
    std::sort(spokes.begin(), spokes.end());
    auto find = [&](std::uint32_t x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    for (std::size_t s = 1; s < spokes.size(); ++s)
      if (spokes[s].first == spokes[s - 1].first) {
        const auto ra = find(spokes[s].second), rb = find(spokes[s - 1].second);
        if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
      }
    std::size_t fans = 0;
    for (std::uint32_t k = 0; k < parent.size(); ++k)
      if (find(k) == k) ++fans;
    if (fans > 1) ++r.non_manifold_vertices;
  }
  return r;
}

std::size_t count_self_intersections(const TriangleMesh& mesh, std::size_t max_report) {
  return self_intersecting_pairs(mesh, max_report).size();
}

std::vector<std::pair<std::uint32_t, std::uint32_t>> self_intersecting_pairs(const TriangleMesh& mesh,
                                                                            std::size_t max_report) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> found;
  const std::size_t nf = mesh.triangles.size();
  if (nf < 2) return found;
  std::vector<Aabb> boxes(nf);
  double mean_extent = 0.0;
  Aabb all;
  for (std::size_t f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) boxes[f].extend(mesh.vertices[static_cast<std::size_t>(mesh.triangles[f][k])]);
    mean_extent += boxes[f].extent().maxCoeff();
    all.extend(boxes[f].min);
    all.extend(boxes[f].max);
  }
  mean_extent /= static_cast<double>(nf);
  const Vec3 ext = all.extent();
  double cell = std::max(2.0 * mean_extent, 1e-12);
  // Keep the grid to a sane number of cells.
  while ((ext / cell).array().ceil().prod() > 8.0 * static_cast<double>(nf) + 64.0) cell *= 1.5;
  std::array<int, 3> dims{};
  for (int k = 0; k < 3; ++k) dims[static_cast<std::size_t>(k)] = static_cast<int>(std::floor(ext[k] / cell)) + 1;
  using Cell = std::array<int, 3>;
  auto cell_of = [&](const Vec3& p) {
    Cell c{};
    for (int k = 0; k < 3; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      c[kk] = std::clamp(static_cast<int>(std::floor((p[k] - all.min[k]) / cell)), 0, dims[kk] - 1);
    }
    return c;
  };
  auto cell_id = [&](const Cell& c) {
    return static_cast<std::size_t>(c[0]) +
           static_cast<std::size_t>(dims[0]) * (static_cast<std::size_t>(c[1]) + static_cast<std::size_t>(dims[1]) * static_cast<std::size_t>(c[2]));
  };
  // Bucket triangles (counting sort into CSR).
  std::vector<std::pair<std::size_t, std::uint32_t>> entries;
  entries.reserve(2 * nf);
  for (std::size_t f = 0; f < nf; ++f) {
    const auto lo = cell_of(boxes[f].min), hi = cell_of(boxes[f].max);
    for (int z = lo[2]; z <= hi[2]; ++z)
      for (int y = lo[1]; y <= hi[1]; ++y)
        for (int x = lo[0]; x <= hi[0]; ++x)
          entries.emplace_back(cell_id(Cell{x, y, z}), static_cast<std::uint32_t>(f));
  }
  std::sort(entries.begin(), entries.end());
  for (std::size_t i = 0; i < entries.size();) {
    std::size_t j = i;
    while (j < entries.size() && entries[j].first == entries[i].first) ++j;
    const std::size_t cid = entries[i].first;
    for (std::size_t a = i; a < j; ++a) {
      const std::uint32_t fa = entries[a].second;
      for (std::size_t b = a + 1; b < j; ++b) {
        const std::uint32_t fb = entries[b].second;
        const Aabb& A = boxes[fa];
        const Aabb& B = boxes[fb];
        if ((A.max.array() < B.min.array()).any() || (B.max.array() < A.min.array()).any()) continue;
        // Test each pair once: in the cell holding the min corner of the boxes' overlap.
        if (cell_id(cell_of(A.min.cwiseMax(B.min))) != cid) continue;
        if (triangles_intersect(mesh, mesh.triangles[fa], mesh.triangles[fb])) {
          found.emplace_back(std::min(fa, fb), std::max(fa, fb));
          if (max_report > 0 && found.size() >= max_report) return found;
        }
      }
    }
    i = j;
  }
  return found;
}

TriangleMesh merge_duplicate_vertices(const TriangleMesh& soup, double tolerance) {
  TriangleMesh out;
  const std::size_t nv = soup.vertices.size();
  std::vector<int> remap(nv, -1);
  const bool normals = soup.vertex_normals.size() == nv;
  const bool labels = soup.labels.size() == nv;
  auto keep = [&](std::size_t i) {
    remap[i] = static_cast<int>(out.vertices.size());
    out.vertices.push_back(soup.vertices[i]);
    if (normals) out.vertex_normals.push_back(soup.vertex_normals[i]);
    if (labels) out.labels.push_back(soup.labels[i]);
  };
  if (tolerance <= 0.0) {
    struct Hash {
      std::size_t operator()(const std::array<double, 3>& p) const {
        std::size_t h = 0;
        for (double c : p) {
          const double z = c == 0.0 ? 0.0 : c;  // -0 == +0
          std::uint64_t bits = 0;
          static_assert(sizeof(bits) == sizeof(z));
          std::memcpy(&bits, &z, sizeof(bits));
          h ^= std::hash<std::uint64_t>{}(bits) + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
        }
        return h;
      }
    };
    std::unordered_map<std::array<double, 3>, int, Hash> seen;
    seen.reserve(nv);
    for (std::size_t i = 0; i < nv; ++i) {
      const Vec3& p = soup.vertices[i];
      const std::array<double, 3> key{p.x() == 0.0 ? 0.0 : p.x(), p.y() == 0.0 ? 0.0 : p.y(), p.z() == 0.0 ? 0.0 : p.z()};
      auto it = seen.find(key);
      if (it != seen.end()) {
        remap[i] = it->second;
      } else {
        keep(i);
        seen.emplace(key, remap[i]);
      }
    }
  } else {
    // Grid of cell size = tolerance: candidates lie in the 27 neighbouring cells.
    struct KeyHash {
      std::size_t operator()(const std::array<long long, 3>& k) const {
        return static_cast<std::size_t>(k[0] * 73856093LL ^ k[1] * 19349663LL ^ k[2] * 83492791LL);
      }
    };
    std::unordered_map<std::array<long long, 3>, std::vector<int>, KeyHash> grid;
    grid.reserve(nv);
    const double tol2 = tolerance * tolerance;
    for (std::size_t i = 0; i < nv; ++i) {
      const Vec3& p = soup.vertices[i];
      const std::array<long long, 3> c{static_cast<long long>(std::floor(p.x() / tolerance)),
                                       static_cast<long long>(std::floor(p.y() / tolerance)),
                                       static_cast<long long>(std::floor(p.z() / tolerance))};
      int best = -1;
      for (long long dz = -1; dz <= 1 && best < 0; ++dz)
        for (long long dy = -1; dy <= 1 && best < 0; ++dy)
          for (long long dx = -1; dx <= 1 && best < 0; ++dx) {
            auto it = grid.find({c[0] + dx, c[1] + dy, c[2] + dz});
            if (it == grid.end()) continue;
            for (int o : it->second)
              if ((out.vertices[static_cast<std::size_t>(o)] - p).squaredNorm() <= tol2) {
                best = o;
                break;
              }
          }
      if (best >= 0) {
        remap[i] = best;
      } else {
        keep(i);
        grid[c].push_back(remap[i]);
      }
    }
  }
  out.triangles.reserve(soup.triangles.size());
  for (const Tri& t : soup.triangles) {
    const Tri r(remap[static_cast<std::size_t>(t[0])], remap[static_cast<std::size_t>(t[1])],
                remap[static_cast<std::size_t>(t[2])]);
    if (r[0] == r[1] || r[1] == r[2] || r[0] == r[2]) continue;
    out.triangles.push_back(r);
  }
  return out;
}

PointCloud vertices_as_cloud(const TriangleMesh& mesh) {
  PointCloud c;
  c.points = mesh.vertices;
  if (mesh.vertex_normals.size() == mesh.vertices.size()) c.normals = mesh.vertex_normals;
  return c;
}

PointCloud sample_surface(const TriangleMesh& mesh, std::size_t count, std::uint64_t seed) {
  if (const std::string why = validate(mesh); !why.empty()) throw std::invalid_argument("sample_surface: " + why);
  const std::vector<Vec3>& V = mesh.vertices;
  std::vector<double> cum(mesh.triangles.size());
  double total = 0.0;
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Tri& t = mesh.triangles[f];
    total += 0.5 * (V[static_cast<std::size_t>(t[1])] - V[static_cast<std::size_t>(t[0])])
                       .cross(V[static_cast<std::size_t>(t[2])] - V[static_cast<std::size_t>(t[0])])
                       .norm();
    cum[f] = total;
  }
  if (!(total > 0.0) || !std::isfinite(total)) throw std::invalid_argument("sample_surface: the mesh has no area");
  const std::vector<Vec3> vn =
      mesh.vertex_normals.size() == V.size() ? mesh.vertex_normals : area_weighted_vertex_normals(mesh);
  Rng rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  PointCloud c;
  c.points.reserve(count);
  c.normals.reserve(count);
  for (std::size_t k = 0; k < count; ++k) {
    const double r = U(rng) * total;
    const auto f = static_cast<std::size_t>(std::lower_bound(cum.begin(), cum.end(), r) - cum.begin());
    const Tri& t = mesh.triangles[std::min(f, cum.size() - 1)];
    double u = U(rng), v = U(rng);
    if (u + v > 1.0) {  // fold the square onto the triangle: uniform barycentrics
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const auto i0 = static_cast<std::size_t>(t[0]), i1 = static_cast<std::size_t>(t[1]), i2 = static_cast<std::size_t>(t[2]);
    c.points.push_back((1 - u - v) * V[i0] + u * V[i1] + v * V[i2]);
    c.normals.push_back(((1 - u - v) * vn[i0] + u * vn[i1] + v * vn[i2]).normalized());
  }
  return c;
}

}  // namespace frdac
