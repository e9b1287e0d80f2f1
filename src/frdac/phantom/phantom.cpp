#include "frdac/phantom/phantom.hpp"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <queue>
#include <stdexcept>

#include "frdac/core/mesh_ops.hpp"
#include "frdac/phantom/anatomy.hpp"

namespace frdac::phantom {

namespace {

constexpr int kBlock = 4;  // fine cells per coarse cell (per axis)

// Surface nets over a block-sparse grid: the SDF is evaluated on a coarse grid of step H = 4h,
// and on the fine grid (step h) only inside coarse cells the surface can cross (1-Lipschitz test).
struct SurfaceNets {
  const AortaSdf& sdf;
  double h;
  Vec3 shift;  // [mm] grid offset (retries move it when the net comes out non-manifold)
  Vec3 origin;
  int nbx = 0, nby = 0, nbz = 0;
  std::vector<int> block_of;           // coarse cell -> active block id or -1
  std::vector<std::array<int, 3>> blocks;
  std::vector<float> values;           // per block (B+1)^3
  struct CellRecord {
    int base = 0;                      // first vertex of the cell
    std::array<std::int8_t, 12> comp{};  // patch of each local edge (-1: no crossing)
  };
  std::vector<int> cell_vertex;        // per block B^3: index into cell_records or -1
  std::vector<CellRecord> cell_records;
  std::vector<Vec3> vertices;
  std::vector<Tri> triangles;

  static constexpr int N1 = kBlock + 1;
  std::size_t coarse_id(int x, int y, int z) const {
    return static_cast<std::size_t>(x) + static_cast<std::size_t>(nbx) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(nby) * static_cast<std::size_t>(z));
  }
  Vec3 node_pos(int gx, int gy, int gz) const { return origin + h * Vec3(gx, gy, gz); }

  void run() {
    activate_blocks();
    sample_blocks();
    place_cell_vertices();
    emit_quads();
  }

  /// The coarse grid over the SDF's bounds; the blocks whose corner values come within reach of the
  /// surface are active.
  void activate_blocks() {
    const double H = kBlock * h;
    const Aabb& b = sdf.bounds();
    origin = b.min - Vec3::Constant(2.0 * H) + shift;
    const Vec3 ext = b.max + Vec3::Constant(2.0 * H) - origin;
    nbx = static_cast<int>(std::ceil(ext.x() / H));
    nby = static_cast<int>(std::ceil(ext.y() / H));
    nbz = static_cast<int>(std::ceil(ext.z() / H));
    // Coarse node values.
    const int cx = nbx + 1, cy = nby + 1, cz = nbz + 1;
    std::vector<float> coarse(static_cast<std::size_t>(cx) * static_cast<std::size_t>(cy) * static_cast<std::size_t>(cz));
    for (int z = 0; z < cz; ++z)
      for (int y = 0; y < cy; ++y)
        for (int x = 0; x < cx; ++x)
          coarse[static_cast<std::size_t>(x) + static_cast<std::size_t>(cx) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(cy) * static_cast<std::size_t>(z))] =
              static_cast<float>(sdf(node_pos(kBlock * x, kBlock * y, kBlock * z)));
    const double thresh = 1.1 * std::sqrt(3.0) * H;
    block_of.assign(static_cast<std::size_t>(nbx) * static_cast<std::size_t>(nby) * static_cast<std::size_t>(nbz), -1);
    for (int z = 0; z < nbz; ++z)
      for (int y = 0; y < nby; ++y)
        for (int x = 0; x < nbx; ++x) {
          bool active = false;
          for (int c = 0; c < 8 && !active; ++c) {
            const int xx = x + (c & 1), yy = y + ((c >> 1) & 1), zz = z + ((c >> 2) & 1);
            const float v = coarse[static_cast<std::size_t>(xx) + static_cast<std::size_t>(cx) * (static_cast<std::size_t>(yy) + static_cast<std::size_t>(cy) * static_cast<std::size_t>(zz))];
            active = std::abs(v) <= thresh;
          }
          if (active) {
            block_of[coarse_id(x, y, z)] = static_cast<int>(blocks.size());
            blocks.push_back({x, y, z});
          }
        }
  }

  /// The fine SDF values of every active block.
  void sample_blocks() {
    values.resize(blocks.size() * N1 * N1 * N1);
    for (std::size_t bi = 0; bi < blocks.size(); ++bi) {
      const auto& bk = blocks[bi];
      float* v = &values[bi * N1 * N1 * N1];
      for (int z = 0; z < N1; ++z)
        for (int y = 0; y < N1; ++y)
          for (int x = 0; x < N1; ++x)
            v[x + N1 * (y + N1 * z)] = static_cast<float>(sdf(node_pos(kBlock * bk[0] + x, kBlock * bk[1] + y, kBlock * bk[2] + z)));
    }
  }

  /// The fine cell's edges as corner pairs (corner k = (k & 1, (k >> 1) & 1, (k >> 2) & 1)).
  static constexpr int kEdges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                                        {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
  /// The cell's faces as cyclic corner lists and the edges between consecutive corners.
  struct FaceTables {
    std::array<std::array<int, 4>, 6> corners{};
    std::array<std::array<int, 4>, 6> edges{};
  };
  static FaceTables face_tables() {
    auto edge_of = [](int c1, int c2) {
      for (int e = 0; e < 12; ++e)
        if ((kEdges[e][0] == c1 && kEdges[e][1] == c2) || (kEdges[e][0] == c2 && kEdges[e][1] == c1)) return e;
      return -1;
    };
    FaceTables t;
    auto& face_corners = t.corners;
    auto& face_edges = t.edges;
    for (int axis = 0, fi = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side, ++fi) {
        const int b1 = (axis + 1) % 3, b2 = (axis + 2) % 3;
        const std::array<std::array<int, 2>, 4> uv{{{0, 0}, {1, 0}, {1, 1}, {0, 1}}};
        for (int k = 0; k < 4; ++k) {
          int c = side << axis;
          c |= uv[static_cast<std::size_t>(k)][0] << b1;
          c |= uv[static_cast<std::size_t>(k)][1] << b2;
          face_corners[static_cast<std::size_t>(fi)][static_cast<std::size_t>(k)] = c;
        }
        for (int k = 0; k < 4; ++k)
          face_edges[static_cast<std::size_t>(fi)][static_cast<std::size_t>(k)] =
              edge_of(face_corners[static_cast<std::size_t>(fi)][static_cast<std::size_t>(k)],
                      face_corners[static_cast<std::size_t>(fi)][static_cast<std::size_t>((k + 1) % 4)]);
      }
    return t;
  }

  /// One vertex per surface patch of each sign-changing fine cell (usually one per cell): the
  /// patches are the cell's sign-changing edges grouped through its faces; an ambiguous face
  /// (diagonal corners of equal sign) is resolved with the asymptotic decider, identically for
  /// the two cells that share it, so the net stays manifold. Vertex = mean of the crossings.
  void place_cell_vertices() {
    cell_vertex.assign(blocks.size() * kBlock * kBlock * kBlock, -1);
    const FaceTables ft = face_tables();
    for (std::size_t bi = 0; bi < blocks.size(); ++bi)
      for (int z = 0; z < kBlock; ++z)
        for (int y = 0; y < kBlock; ++y)
          for (int x = 0; x < kBlock; ++x) {
            const int record = cell_patches(bi, x, y, z, ft);
            if (record >= 0)
              cell_vertex[bi * kBlock * kBlock * kBlock + static_cast<std::size_t>(x + kBlock * (y + kBlock * z))] = record;
          }
  }

  /// The patches and vertices of fine cell (x, y, z) of block bi; the index of its record, or -1
  /// when the surface does not cross it.
  int cell_patches(std::size_t bi, int x, int y, int z, const FaceTables& ft) {
    const auto& bk = blocks[bi];
    const float* v = &values[bi * N1 * N1 * N1];
    const auto& face_corners = ft.corners;
    const auto& face_edges = ft.edges;
    std::array<float, 8> c{};
    int inside = 0;
    for (int k = 0; k < 8; ++k) {
      c[static_cast<std::size_t>(k)] = v[(x + (k & 1)) + N1 * ((y + ((k >> 1) & 1)) + N1 * (z + ((k >> 2) & 1)))];
      inside += c[static_cast<std::size_t>(k)] < 0.0f;
    }
    if (inside == 0 || inside == 8) return -1;
    auto in = [&](int k) { return c[static_cast<std::size_t>(k)] < 0.0f; };
    std::array<int, 12> parent{};
    for (int e = 0; e < 12; ++e) parent[static_cast<std::size_t>(e)] = e;
    auto find = [&](int e) {
      while (parent[static_cast<std::size_t>(e)] != e) e = parent[static_cast<std::size_t>(e)];
      return e;
    };
    auto unite = [&](int a, int b2) {
      a = find(a);
      b2 = find(b2);
      if (a != b2) parent[static_cast<std::size_t>(std::max(a, b2))] = std::min(a, b2);
    };
    for (int fi = 0; fi < 6; ++fi) {
      const auto& fc = face_corners[static_cast<std::size_t>(fi)];
      const auto& fe = face_edges[static_cast<std::size_t>(fi)];
      std::array<int, 4> cross{};
      int n = 0;
      for (int k = 0; k < 4; ++k)
        if (in(fc[static_cast<std::size_t>(k)]) != in(fc[static_cast<std::size_t>((k + 1) % 4)]))
          cross[static_cast<std::size_t>(n++)] = k;
      if (n == 2) {
        unite(fe[static_cast<std::size_t>(cross[0])], fe[static_cast<std::size_t>(cross[1])]);
      } else if (n == 4) {
        const double a0 = c[static_cast<std::size_t>(fc[0])], a1 = c[static_cast<std::size_t>(fc[1])];
        const double a2 = c[static_cast<std::size_t>(fc[2])], a3 = c[static_cast<std::size_t>(fc[3])];
        const double saddle = (a0 * a2 - a1 * a3) / (a0 + a2 - a1 - a3);
        if ((saddle < 0.0) == (a0 < 0.0)) {
          // Corners 0 and 2 connected through the face: the curves cut off corners 1 and 3.
          unite(fe[0], fe[1]);
          unite(fe[2], fe[3]);
        } else {
          unite(fe[3], fe[0]);
          unite(fe[1], fe[2]);
        }
      }
    }
    const int record = static_cast<int>(cell_records.size());
    CellRecord rec;
    rec.comp.fill(-1);
    std::array<Vec3, 12> acc;
    acc.fill(Vec3::Zero());
    std::array<int, 12> cnt{};
    int ncomp = 0;
    std::array<int, 12> root_comp{};
    root_comp.fill(-1);
    for (int e = 0; e < 12; ++e) {
      const int c0 = kEdges[e][0], c1 = kEdges[e][1];
      if (in(c0) == in(c1)) continue;
      const int r = find(e);
      if (root_comp[static_cast<std::size_t>(r)] < 0) root_comp[static_cast<std::size_t>(r)] = ncomp++;
      const int comp = root_comp[static_cast<std::size_t>(r)];
      rec.comp[static_cast<std::size_t>(e)] = static_cast<std::int8_t>(comp);
      const double a = c[static_cast<std::size_t>(c0)], b2 = c[static_cast<std::size_t>(c1)];
      const double t = a / (a - b2);
      const Vec3 pa(c0 & 1, (c0 >> 1) & 1, (c0 >> 2) & 1);
      const Vec3 pb(c1 & 1, (c1 >> 1) & 1, (c1 >> 2) & 1);
      acc[static_cast<std::size_t>(comp)] += pa + t * (pb - pa);
      ++cnt[static_cast<std::size_t>(comp)];
    }
    rec.base = static_cast<int>(vertices.size());
    const Vec3 corner = node_pos(kBlock * bk[0] + x, kBlock * bk[1] + y, kBlock * bk[2] + z);
    for (int k = 0; k < ncomp; ++k)
      vertices.push_back(corner + h * acc[static_cast<std::size_t>(k)] / cnt[static_cast<std::size_t>(k)]);
    cell_records.push_back(rec);
    return record;
  }

  /// One quad per sign-changing fine edge, owned by the block holding its start node.
  void emit_quads() {
    auto vertex_of = [&](int gx, int gy, int gz, int local_edge) {
      const int bx = gx / kBlock, by = gy / kBlock, bz = gz / kBlock;
      const int b_id = block_of[coarse_id(bx, by, bz)];
      if (b_id < 0) throw std::logic_error("phantom: surface nets lost a cell (inactive block)");
      const int rid = cell_vertex[static_cast<std::size_t>(b_id) * kBlock * kBlock * kBlock +
                                  static_cast<std::size_t>((gx - kBlock * bx) + kBlock * ((gy - kBlock * by) + kBlock * (gz - kBlock * bz)))];
      if (rid < 0) throw std::logic_error("phantom: surface nets lost a cell vertex");
      const CellRecord& rec = cell_records[static_cast<std::size_t>(rid)];
      const int comp = rec.comp[static_cast<std::size_t>(local_edge)];
      if (comp < 0) throw std::logic_error("phantom: surface nets edge without a crossing");
      return rec.base + comp;
    };
    for (std::size_t bi = 0; bi < blocks.size(); ++bi) {
      const auto& bk = blocks[bi];
      const float* v = &values[bi * N1 * N1 * N1];
      for (int z = 0; z < kBlock; ++z)
        for (int y = 0; y < kBlock; ++y)
          for (int x = 0; x < kBlock; ++x) {
            const float v0 = v[x + N1 * (y + N1 * z)];
            const int gx = kBlock * bk[0] + x, gy = kBlock * bk[1] + y, gz = kBlock * bk[2] + z;
            for (int axis = 0; axis < 3; ++axis) {
              const int dx = axis == 0, dy = axis == 1, dz = axis == 2;
              const float v1 = v[(x + dx) + N1 * ((y + dy) + N1 * (z + dz))];
              if ((v0 < 0.0f) == (v1 < 0.0f)) continue;
              std::array<int, 4> q{};
              // The four cells around the edge, counter-clockwise about +axis.
              // Local edge index in a cell: x-edges 0..3 = y + 2z, y-edges 4..7 = 4 + x + 2z,
              // z-edges 8..11 = 8 + x + 2y (offsets of the edge inside the cell).
              if (axis == 0) {
                q = {vertex_of(gx, gy - 1, gz - 1, 3), vertex_of(gx, gy, gz - 1, 2), vertex_of(gx, gy, gz, 0), vertex_of(gx, gy - 1, gz, 1)};
              } else if (axis == 1) {
                q = {vertex_of(gx - 1, gy, gz - 1, 7), vertex_of(gx - 1, gy, gz, 5), vertex_of(gx, gy, gz, 4), vertex_of(gx, gy, gz - 1, 6)};
              } else {
                q = {vertex_of(gx - 1, gy - 1, gz, 11), vertex_of(gx, gy - 1, gz, 10), vertex_of(gx, gy, gz, 8), vertex_of(gx - 1, gy, gz, 9)};
              }
              if (!(v0 < 0.0f)) std::reverse(q.begin(), q.end());  // outside -> inside along +axis
              const auto& P = vertices;
              const auto s = [&](int a) -> const Vec3& { return P[static_cast<std::size_t>(q[static_cast<std::size_t>(a)])]; };
              if ((s(0) - s(2)).squaredNorm() <= (s(1) - s(3)).squaredNorm()) {
                triangles.emplace_back(q[0], q[1], q[2]);
                triangles.emplace_back(q[0], q[2], q[3]);
              } else {
                triangles.emplace_back(q[0], q[1], q[3]);
                triangles.emplace_back(q[1], q[2], q[3]);
              }
            }
          }
    }
    }
};

// Compressed vertex -> neighbour lists.
void vertex_neighbours(std::size_t nv, const std::vector<Tri>& tris, std::vector<std::size_t>& start, std::vector<int>& nb) {
  std::vector<std::vector<int>> tmp(nv);
  for (const Tri& t : tris)
    for (int k = 0; k < 3; ++k) {
      tmp[static_cast<std::size_t>(t[k])].push_back(t[(k + 1) % 3]);
      tmp[static_cast<std::size_t>(t[k])].push_back(t[(k + 2) % 3]);
    }
  start.assign(nv + 1, 0);
  nb.clear();
  for (std::size_t v = 0; v < nv; ++v) {
    auto& l = tmp[v];
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
    nb.insert(nb.end(), l.begin(), l.end());
    start[v + 1] = nb.size();
  }
}

void taubin(std::vector<Vec3>& P, const std::vector<Tri>& tris, int passes, double lambda, double mu) {
  std::vector<std::size_t> start;
  std::vector<int> nb;
  vertex_neighbours(P.size(), tris, start, nb);
  std::vector<Vec3> next(P.size());
  auto step = [&](double f) {
    for (std::size_t v = 0; v < P.size(); ++v) {
      const std::size_t b = start[v], e = start[v + 1];
      if (b == e) {
        next[v] = P[v];
        continue;
      }
      Vec3 c = Vec3::Zero();
      for (std::size_t i = b; i < e; ++i) c += P[static_cast<std::size_t>(nb[i])];
      c /= static_cast<double>(e - b);
      next[v] = P[v] + f * (c - P[v]);
    }
    P.swap(next);
  };
  for (int i = 0; i < passes; ++i) {
    step(lambda);
    step(mu);
  }
}

// Edge-collapse decimation to an exact face count on a closed manifold mesh.
class Decimator {
 public:
  Decimator(std::vector<Vec3> P, std::vector<Tri> F, const AortaSdf& sdf, double target_edge)
      : P_(std::move(P)), F_(std::move(F)), sdf_(sdf), target_edge_(target_edge) {
    face_alive_.assign(F_.size(), 1);
    vert_alive_.assign(P_.size(), 1);
    stamp_.assign(P_.size(), 0);
    vf_.resize(P_.size());
    for (std::size_t f = 0; f < F_.size(); ++f)
      for (int k = 0; k < 3; ++k) vf_[static_cast<std::size_t>(F_[f][k])].push_back(static_cast<int>(f));
    alive_faces_ = F_.size();
  }

  void run(std::size_t target) {
    struct Level {
      double n_old, n_sdf, quality, max_edge;
    };
    static constexpr std::array<Level, 5> kLevels{{{0.80, 0.60, 0.30, 2.5},
                                                   {0.60, 0.40, 0.20, 3.5},
                                                   {0.40, 0.25, 0.10, 5.0},
                                                   {0.15, 0.10, 0.03, 8.0},
                                                   {0.00, 0.00, 0.005, 1e9}}};
    std::size_t level = 0;
    while (alive_faces_ > target) {
      fill_heap();
      const std::size_t before = alive_faces_;
      const Level& L = kLevels[level];
      while (alive_faces_ > target && !heap_.empty()) {
        const Item it = heap_.top();
        heap_.pop();
        const auto u = static_cast<std::size_t>(it.u), v = static_cast<std::size_t>(it.v);
        if (!vert_alive_[u] || !vert_alive_[v] || stamp_[u] != it.su || stamp_[v] != it.sv) continue;
        if (try_collapse(it.u, it.v, L.n_old, L.n_sdf, L.quality, L.max_edge * target_edge_)) push_edges(it.u);
      }
      if (alive_faces_ == before) {
        if (level + 1 >= kLevels.size())
          throw std::runtime_error(fmt::format("phantom: decimation stuck at {} faces (target {})", alive_faces_, target));
        ++level;
      }
    }
  }

  void output(std::vector<Vec3>& P, std::vector<Tri>& F) const {
    std::vector<int> remap(P_.size(), -1);
    P.clear();
    F.clear();
    for (std::size_t f = 0; f < F_.size(); ++f) {
      if (!face_alive_[f]) continue;
      Tri t;
      for (int k = 0; k < 3; ++k) {
        const auto v = static_cast<std::size_t>(F_[f][k]);
        if (remap[v] < 0) {
          remap[v] = static_cast<int>(P.size());
          P.push_back(P_[v]);
        }
        t[k] = remap[v];
      }
      F.push_back(t);
    }
  }

 private:
  struct Item {
    double cost;
    int u, v;
    unsigned su, sv;
    bool operator>(const Item& o) const {
      if (cost != o.cost) return cost > o.cost;
      if (u != o.u) return u > o.u;
      return v > o.v;
    }
  };

  void push(int u, int v) {
    if (u > v) std::swap(u, v);
    const double c = (P_[static_cast<std::size_t>(u)] - P_[static_cast<std::size_t>(v)]).squaredNorm();
    heap_.push({c, u, v, stamp_[static_cast<std::size_t>(u)], stamp_[static_cast<std::size_t>(v)]});
  }
  void fill_heap() {
    heap_ = {};
    for (std::size_t f = 0; f < F_.size(); ++f) {
      if (!face_alive_[f]) continue;
      for (int k = 0; k < 3; ++k)
        if (F_[f][k] < F_[f][(k + 1) % 3]) push(F_[f][k], F_[f][(k + 1) % 3]);
    }
  }
  void neighbours(int u, std::vector<int>& out) const {
    out.clear();
    for (int f : vf_[static_cast<std::size_t>(u)])
      for (int k = 0; k < 3; ++k)
        if (F_[static_cast<std::size_t>(f)][k] != u) out.push_back(F_[static_cast<std::size_t>(f)][k]);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }
  void push_edges(int u) {
    neighbours(u, nu_);
    for (int w : nu_) push(u, w);
  }

  static double quality(const Vec3& a, const Vec3& b, const Vec3& c) {
    const double area2 = (b - a).cross(c - a).norm();
    const double s = (b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm();
    return s > 0.0 ? 2.0 * std::sqrt(3.0) * area2 / s : 0.0;  // 1 for equilateral
  }

  bool try_collapse(int u, int v, double min_dot_old, double min_dot_sdf, double min_quality, double max_edge) {
    const auto su = static_cast<std::size_t>(u), sv = static_cast<std::size_t>(v);
    // The two faces of the edge and their opposite vertices.
    int shared = 0;
    for (int f : vf_[su]) {
      const Tri& t = F_[static_cast<std::size_t>(f)];
      if (t[0] == v || t[1] == v || t[2] == v) ++shared;
    }
    if (shared != 2) return false;
    // Link condition: the one-rings of u and v share exactly the two opposite vertices.
    neighbours(u, nu_);
    neighbours(v, nv_);
    std::size_t common = 0;
    for (std::size_t i = 0, j = 0; i < nu_.size() && j < nv_.size();) {
      if (nu_[i] < nv_[j]) ++i;
      else if (nv_[j] < nu_[i]) ++j;
      else {
        ++common;
        ++i;
        ++j;
      }
    }
    if (common != 2) return false;
    if (nu_.size() + nv_.size() - 4 < 3) return false;  // would leave a vertex of valence < 3
    const Vec3 p = sdf_.project(0.5 * (P_[su] + P_[sv]), 3);
    const double max_edge2 = max_edge * max_edge;
    for (int pass = 0; pass < 2; ++pass) {
      const auto& fl = vf_[pass == 0 ? su : sv];
      for (int f : fl) {
        const Tri& t = F_[static_cast<std::size_t>(f)];
        const bool has_u = t[0] == u || t[1] == u || t[2] == u;
        const bool has_v = t[0] == v || t[1] == v || t[2] == v;
        if (has_u && has_v) continue;  // removed
        std::array<Vec3, 3> q;
        for (int k = 0; k < 3; ++k) {
          const int w = t[k];
          q[static_cast<std::size_t>(k)] = (w == u || w == v) ? p : P_[static_cast<std::size_t>(w)];
        }
        const Vec3 n_old = (P_[static_cast<std::size_t>(t[1])] - P_[static_cast<std::size_t>(t[0])])
                               .cross(P_[static_cast<std::size_t>(t[2])] - P_[static_cast<std::size_t>(t[0])]);
        const Vec3 n_new = (q[1] - q[0]).cross(q[2] - q[0]);
        const double ln = n_new.norm(), lo = n_old.norm();
        if (ln <= 0.0 || lo <= 0.0) return false;
        if (n_new.dot(n_old) < min_dot_old * ln * lo) return false;
        if (quality(q[0], q[1], q[2]) < min_quality) return false;
        for (int k = 0; k < 3; ++k)
          if ((q[static_cast<std::size_t>(k)] - q[static_cast<std::size_t>((k + 1) % 3)]).squaredNorm() > max_edge2) return false;
        Vec3 g;
        sdf_.eval((q[0] + q[1] + q[2]) / 3.0, &g);
        const double lg = g.norm();
        if (lg <= 0.0 || n_new.dot(g) < min_dot_sdf * ln * lg) return false;
      }
    }
    // Apply.
    P_[su] = p;
    for (int f : vf_[sv]) {
      Tri& t = F_[static_cast<std::size_t>(f)];
      const bool has_u = t[0] == u || t[1] == u || t[2] == u;
      if (has_u) {
        face_alive_[static_cast<std::size_t>(f)] = 0;
        --alive_faces_;
        for (int k = 0; k < 3; ++k) {
          if (t[k] == v) continue;
          auto& l = vf_[static_cast<std::size_t>(t[k])];
          l.erase(std::find(l.begin(), l.end(), f));
        }
      } else {
        for (int k = 0; k < 3; ++k)
          if (t[k] == v) t[k] = u;
        vf_[su].push_back(f);
      }
    }
    vf_[sv].clear();
    vert_alive_[sv] = 0;
    ++stamp_[su];
    return true;
  }

  std::vector<Vec3> P_;
  std::vector<Tri> F_;
  const AortaSdf& sdf_;
  double target_edge_;
  std::vector<char> face_alive_, vert_alive_;
  std::vector<unsigned> stamp_;
  std::vector<std::vector<int>> vf_;
  std::size_t alive_faces_ = 0;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap_;
  std::vector<int> nu_, nv_;
};

double estimated_area_mm2(const Anatomy& an) {
  double a = 0.0;
  for (const auto& v : an.vessels)
    for (std::size_t i = 1; i < v.points.size(); ++i)
      a += 2.0 * 3.14159265358979 * 0.5 * (v.radii[i] + v.radii[i - 1]) * (v.arclen[i] - v.arclen[i - 1]);
  return a;
}

}  // namespace

TriangleMesh generate_phantom(const PhantomConfig& config) {
  const std::size_t F = config.triangles;
  if (F % 2 != 0)
    throw PhantomError(fmt::format("phantom: the triangle count must be even for a closed mesh (F = 2V - 4), got {}", F));
  if (F < 1000) throw PhantomError(fmt::format("phantom: the triangle count must be at least 1000, got {}", F));
  if (F > 20'000'000) throw PhantomError(fmt::format("phantom: the triangle count {} is above the supported 20,000,000", F));
  if (!(config.fillet_radius > 0.0) || config.fillet_radius > 0.05)
    throw PhantomError(fmt::format("phantom: fillet_radius must be in (0, 0.05] m, got {}", config.fillet_radius));

  const Anatomy anatomy = build_anatomy(config.seed);
  const double k_mm = config.fillet_radius * 1e3;
  const double area = estimated_area_mm2(anatomy);
  // Surface nets give ~3 A / h^2 triangles; aim at 1.35 F before decimation, h <= 1.2 mm.
  double h = config.grid_spacing > 0.0 ? config.grid_spacing * 1e3 : std::min(1.2, std::sqrt(3.0 * area / (1.35 * static_cast<double>(F))));
  std::vector<Vec3> P;
  std::vector<Tri> T;
  int shift_attempt = 0;
  for (int attempt = 0; attempt < 12; ++attempt) {
    const double band = 1.2 * std::sqrt(3.0) * kBlock * h + 1.0;
    const AortaSdf sdf(anatomy, k_mm, band);
    // Deterministic sequence of grid offsets (fractions of h) tried when an ambiguous cell face
    // makes the net non-manifold.
    const Vec3 shift = h * Vec3(std::fmod(0.377 * shift_attempt, 1.0), std::fmod(0.619 * shift_attempt, 1.0),
                                std::fmod(0.853 * shift_attempt, 1.0));
    SurfaceNets sn{sdf, h, shift, {}, 0, 0, 0, {}, {}, {}, {}, {}, {}, {}};
    sn.run();
    if (sn.triangles.size() < F + F / 10 + 64) {
      if (config.grid_spacing > 0.0)
        throw PhantomError(fmt::format("phantom: grid_spacing {} m gives only {} triangles before decimation, fewer than the {} requested",
                                       config.grid_spacing, sn.triangles.size(), F));
      h *= std::sqrt(static_cast<double>(sn.triangles.size()) / (1.35 * static_cast<double>(F)));
      continue;
    }
    P = std::move(sn.vertices);
    T = std::move(sn.triangles);
    {
      TriangleMesh net;
      net.vertices = P;
      net.triangles = T;
      const auto t0 = analyze_topology(net);
      if (!t0.watertight() || !t0.vertex_manifold() || t0.euler_characteristic != 2) {
        ++shift_attempt;
        continue;
      }
    }
    for (auto& p : P) p = sdf.project(p, 3);
    taubin(P, T, 3, 0.5, -0.53);
    for (auto& p : P) p = sdf.project(p, 3);
    TriangleMesh tmp;
    tmp.vertices = P;
    tmp.triangles = T;
    const double a_mesh = surface_area(tmp);
    const double target_edge = std::sqrt(4.0 * a_mesh / (std::sqrt(3.0) * static_cast<double>(F)));
    Decimator dec(std::move(P), std::move(T), sdf, target_edge);
    dec.run(F);
    dec.output(P, T);
    // Labels from the SDF's nearest vessel / region.
    TriangleMesh mesh;
    mesh.triangles = std::move(T);
    mesh.vertices.reserve(P.size());
    mesh.labels.reserve(P.size());
    for (const auto& p : P) {
      Region r = Region::UNKNOWN;
      sdf.eval(p, nullptr, nullptr, &r);
      mesh.labels.push_back(static_cast<std::uint8_t>(r));
      mesh.vertices.push_back(1e-3 * p);
    }
    mesh.vertex_normals = area_weighted_vertex_normals(mesh);
    const TopologyReport topo = analyze_topology(mesh);
    if (!topo.watertight() || !topo.vertex_manifold() || !topo.consistently_oriented() || topo.euler_characteristic != 2 ||
        mesh.triangles.size() != F)
      throw std::runtime_error(fmt::format(
          "phantom: internal error, generated mesh violates its contract (F={}, boundary={}, non-manifold edges={}, "
          "non-manifold vertices={}, inconsistent={}, euler={})",
          mesh.triangles.size(), topo.boundary_edges, topo.non_manifold_edges, topo.non_manifold_vertices,
          topo.inconsistent_edges, topo.euler_characteristic));
    return mesh;
  }
  throw std::runtime_error(fmt::format("phantom: could not reach {} triangles before decimation", F));
}

}  // namespace frdac::phantom
