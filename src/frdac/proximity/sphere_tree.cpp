/// @file sphere_tree.cpp
/// DIBS hierarchy build and per-frame refits (docs/proximity.md).

#include "frdac/proximity/sphere_tree.hpp"

#include <Eigen/LU>
#include "frdac/core/simd.hpp"

#if FRDAC_SIMD_X86
#include <immintrin.h>
#endif
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace frdac::proximity {
namespace {

inline Sphere leaf_pass(const std::int32_t* ids, const Vec3* P, TriBlock8* blk, LeafSlab* slab = nullptr);

struct Builder {
  const std::vector<Vec3>& V;
  const std::vector<Tri>& T;
  SphereTopology& topo;
  std::vector<Vec3> centroid;
  std::vector<double> rC;       // certified radius at the build pose, per node
  std::vector<Vec3> cC;         // centre used by the certified rule at the build pose
  std::vector<int> tri_count;   // triangles in each node's subtree

  // Top-down median split; emits nodes in depth-first order.
  void split(int lo, int hi, int depth) {
    const int idx = static_cast<int>(topo.nodes.size());
    topo.nodes.emplace_back();
    topo.nodes[idx].depth = depth;
    topo.max_depth = std::max(topo.max_depth, depth);
    const int count = hi - lo;
    tri_count.push_back(count);
    const int B = topo.config.leaf_size;
    if (count <= B) {
      topo.nodes[idx].leaf = static_cast<int>(topo.leaf_node.size());
      topo.leaf_node.push_back(idx);
      topo.leaf_first.push_back(lo);
      return;
    }
    Aabb box;
    for (int i = lo; i < hi; ++i) box.extend(centroid[topo.tri_order[i]]);
    int axis = 0;
    const Vec3 ext = box.extent();
    if (ext[1] > ext[axis]) axis = 1;
    if (ext[2] > ext[axis]) axis = 2;
    // Left gets a multiple of B when possible, so most leaves are full SIMD blocks.
    int nleft = ((count + 2 * B - 1) / (2 * B)) * B;
    if (nleft >= count) nleft = count / 2;
    const int mid = lo + nleft;
    std::nth_element(topo.tri_order.begin() + lo, topo.tri_order.begin() + mid, topo.tri_order.begin() + hi,
                     [&](int a, int b) {
                       const double ca = centroid[a][axis], cb = centroid[b][axis];
                       return ca < cb || (ca == cb && a < b);
                     });
    split(lo, mid, depth + 1);
    topo.nodes[idx].right = static_cast<int>(topo.nodes.size());
    split(mid, hi, depth + 1);
  }

  static Sphere merge(const Sphere& s1, const Sphere& s2) {
    const Vec3 c1(s1.c[0], s1.c[1], s1.c[2]), c2(s2.c[0], s2.c[1], s2.c[2]);
    const double d = (c2 - c1).norm();
    if (d + s2.r <= s1.r) return s1;
    if (d + s1.r <= s2.r) return s2;
    const double R = 0.5 * (d + s1.r + s2.r);
    const Vec3 c = d > 0.0 ? Vec3(c1 + ((R - s1.r) / d) * (c2 - c1)) : c1;
    return {{c[0], c[1], c[2]}, R};
  }

  // Bottom-up: returns the sorted distinct vertex ids of the subtree; fills anchors and ratios.
  std::vector<int> finish(int idx, std::vector<Sphere>& spheres) {
    SphereNode& node = topo.nodes[idx];
    std::vector<int> verts;
    if (node.is_leaf()) {
      const int lo = topo.leaf_first[node.leaf];
      const int hi = node.leaf + 1 < static_cast<int>(topo.leaf_first.size())
                         ? topo.leaf_first[node.leaf + 1]
                         : static_cast<int>(topo.tri_order.size());
      for (int i = lo; i < hi; ++i)
        for (int k = 0; k < 3; ++k) verts.push_back(T[topo.tri_order[i]][k]);
      std::sort(verts.begin(), verts.end());
      verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
      spheres[idx] = leaf_pass(&topo.leaf_lane_verts[24 * static_cast<std::size_t>(node.leaf)], V.data(), nullptr);
      leaf_verts_tmp[node.leaf] = verts;
      return verts;
    }
    const int l = idx + 1, r = node.right;
    std::vector<int> vl = finish(l, spheres);
    std::vector<int> vr = finish(r, spheres);
    verts.resize(vl.size() + vr.size());
    verts.erase(std::set_union(vl.begin(), vl.end(), vr.begin(), vr.end(), verts.begin()), verts.end());
    vl.clear(); vl.shrink_to_fit(); vr.clear(); vr.shrink_to_fit();

    // Ritter's approximate minimum ball, then the exact radius about its centre.
    Vec3 p = V[verts[0]];
    auto farthest = [&](const Vec3& from) {
      int best = verts[0];
      double bd = -1.0;
      for (int v : verts) {
        const double d = (V[v] - from).squaredNorm();
        if (d > bd) { bd = d; best = v; }
      }
      return best;
    };
    const int q = farthest(p);
    const int q2 = farthest(V[q]);
    Vec3 c0 = 0.5 * (V[q] + V[q2]);
    double rad = 0.5 * (V[q] - V[q2]).norm();
    for (int v : verts) {
      const double d = (V[v] - c0).norm();
      if (d > rad) {
        const double nr = 0.5 * (rad + d);
        c0 += ((nr - rad) / d) * (V[v] - c0);
        rad = nr;
      }
    }
    double r0 = 0.0;
    for (int v : verts) r0 = std::max(r0, (V[v] - c0).squaredNorm());
    r0 = std::sqrt(r0);

    // Anchors: a farthest from c0, b farthest from a, c farthest from line ab.
    const int a = farthest(c0);
    const int b = farthest(V[a]);
    const Vec3 ab = V[b] - V[a];
    const double abn2 = ab.squaredNorm();
    int c = a;
    double cd = -1.0;
    for (int v : verts) {
      const Vec3 w = V[v] - V[a];
      const double d = abn2 > 0.0 ? (w - (w.dot(ab) / abn2) * ab).squaredNorm() : w.squaredNorm();
      if (d > cd) { cd = d; c = v; }
    }
    const Vec3 e1 = V[b] - V[a], e2 = V[c] - V[a];
    const Vec3 m = e1.cross(e2);
    const double L0 = std::sqrt(std::max({e1.squaredNorm(), e2.squaredNorm(), (e2 - e1).squaredNorm()}));
    const double mn = m.norm();
    const Sphere& sl = spheres[l];
    const Sphere& sr = spheres[r];
    bool anchored = a != b && b != c && a != c && L0 > 0.0 && mn >= topo.config.min_anchor_area * L0 * L0;
    Vec3 coef = Vec3::Zero();
    if (anchored) {
      const Vec3 nu = m / std::sqrt(mn);
      Mat3 M;
      M.col(0) = e1; M.col(1) = e2; M.col(2) = nu;
      coef = M.fullPivLu().solve(c0 - V[a]);
      anchored = coef.allFinite();
    }
    if (anchored) {
      node.anchor[0] = a; node.anchor[1] = b; node.anchor[2] = c;
      node.alpha = coef[0]; node.beta = coef[1]; node.gamma = coef[2];
      node.rho_I = r0 / L0;
      // Certified rule at the build pose, with the centre the anchors give.
      Sphere s;
      implicit_sphere(node, V.data(), topo.config.stretch_factor, 0.0, s);
      const Vec3 cc(s.c[0], s.c[1], s.c[2]);
      const double rc = std::max((cc - Vec3(sl.c[0], sl.c[1], sl.c[2])).norm() + sl.r,
                                 (cc - Vec3(sr.c[0], sr.c[1], sr.c[2])).norm() + sr.r);
      node.rho_C = rc / L0;
      spheres[idx] = {{cc[0], cc[1], cc[2]}, rc};
    } else {
      node.anchor[0] = node.anchor[1] = node.anchor[2] = -1;
      spheres[idx] = merge(sl, sr);
    }
    return verts;
  }
  std::vector<std::vector<int>> leaf_verts_tmp;
};

}  // namespace

namespace {
[[gnu::always_inline]] inline bool implicit_sphere_impl(const SphereNode& node, const Vec3* P, double s,
                                                       double degenerate_area, Sphere& out) {
  const Vec3& a = P[node.anchor[0]];
  const Vec3 e1 = P[node.anchor[1]] - a, e2 = P[node.anchor[2]] - a;
  const Vec3 m = e1.cross(e2);
  const double L2 = std::max({e1.squaredNorm(), e2.squaredNorm(), (e2 - e1).squaredNorm()});
  const double mn = std::sqrt(m.squaredNorm());
  if (!(mn >= degenerate_area * L2) || !(mn > 0.0)) return false;
  const Vec3 nu = m * (1.0 / std::sqrt(mn));
  const Vec3 c = a + node.alpha * e1 + node.beta * e2 + node.gamma * nu;
  out = {{c[0], c[1], c[2]}, s * node.rho_I * std::sqrt(L2)};
  return true;
}
}  // namespace

bool implicit_sphere(const SphereNode& node, const Vec3* P, double s, double degenerate_area, Sphere& out) {
  return implicit_sphere_impl(node, P, s, degenerate_area, out);
}

namespace {
// Gathers the leaf's 8 lanes x 3 vertices, computes the exact leaf sphere (box centre, farthest
// vertex) and optionally the float block relative to the centre. Fixed-size loops (vectorised).
#if FRDAC_SIMD_X86
FRDAC_TARGET_AVX2 inline double hsum(__m256d v) {
  const __m128d a = _mm_add_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd(v, 1));
  return _mm_cvtsd_f64(_mm_add_sd(a, _mm_unpackhi_pd(a, a)));
}
FRDAC_TARGET_AVX2 inline double hmax(__m256d v) {
  const __m128d a = _mm_max_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd(v, 1));
  return _mm_cvtsd_f64(_mm_max_sd(a, _mm_unpackhi_pd(a, a)));
}
FRDAC_TARGET_AVX2 inline double hmin(__m256d v) {
  const __m128d a = _mm_min_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd(v, 1));
  return _mm_cvtsd_f64(_mm_min_sd(a, _mm_unpackhi_pd(a, a)));
}
// AVX2 version of the leaf pass: 18 gathers, everything else 4-wide double.
FRDAC_TARGET_AVX2 Sphere leaf_pass_avx2(const std::int32_t* ids, const Vec3* P, TriBlock8* blk, LeafSlab* slab) {
  const double* base = P->data();
  __m256d X[3][2], Y[3][2], Z[3][2];
  for (int k = 0; k < 3; ++k)
    for (int h = 0; h < 2; ++h) {
      const int o = 12 * h + k;
      const __m128i id = _mm_mullo_epi32(_mm_set_epi32(ids[o + 9], ids[o + 6], ids[o + 3], ids[o]), _mm_set1_epi32(3));
      const __m256d all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
      X[k][h] = _mm256_mask_i32gather_pd(_mm256_setzero_pd(), base, id, all, 8);
      Y[k][h] = _mm256_mask_i32gather_pd(_mm256_setzero_pd(), base + 1, id, all, 8);
      Z[k][h] = _mm256_mask_i32gather_pd(_mm256_setzero_pd(), base + 2, id, all, 8);
    }
  __m256d sx = _mm256_setzero_pd(), sy = sx, sz = sx;
  for (int k = 0; k < 3; ++k)
    for (int h = 0; h < 2; ++h) {
      sx = _mm256_add_pd(sx, X[k][h]);
      sy = _mm256_add_pd(sy, Y[k][h]);
      sz = _mm256_add_pd(sz, Z[k][h]);
    }
  const double c[3] = {hsum(sx) * (1.0 / 24.0), hsum(sy) * (1.0 / 24.0), hsum(sz) * (1.0 / 24.0)};
  const __m256d cx = _mm256_set1_pd(c[0]), cy = _mm256_set1_pd(c[1]), cz = _mm256_set1_pd(c[2]);
  __m256d r2 = _mm256_setzero_pd();
  for (int k = 0; k < 3; ++k)
    for (int h = 0; h < 2; ++h) {
      X[k][h] = _mm256_sub_pd(X[k][h], cx);  // from here on relative to the centre
      Y[k][h] = _mm256_sub_pd(Y[k][h], cy);
      Z[k][h] = _mm256_sub_pd(Z[k][h], cz);
      const __m256d d2 = _mm256_fmadd_pd(X[k][h], X[k][h], _mm256_fmadd_pd(Y[k][h], Y[k][h], _mm256_mul_pd(Z[k][h], Z[k][h])));
      r2 = _mm256_max_pd(r2, d2);
    }
  const double radius = std::sqrt(hmax(r2));
  if (slab) {
    __m256d nx = _mm256_setzero_pd(), ny = nx, nz = nx;
    for (int h = 0; h < 2; ++h) {
      const __m256d ux = _mm256_sub_pd(X[1][h], X[0][h]), uy = _mm256_sub_pd(Y[1][h], Y[0][h]), uz = _mm256_sub_pd(Z[1][h], Z[0][h]);
      const __m256d vx = _mm256_sub_pd(X[2][h], X[0][h]), vy = _mm256_sub_pd(Y[2][h], Y[0][h]), vz = _mm256_sub_pd(Z[2][h], Z[0][h]);
      nx = _mm256_add_pd(nx, _mm256_fmsub_pd(uy, vz, _mm256_mul_pd(uz, vy)));
      ny = _mm256_add_pd(ny, _mm256_fmsub_pd(uz, vx, _mm256_mul_pd(ux, vz)));
      nz = _mm256_add_pd(nz, _mm256_fmsub_pd(ux, vy, _mm256_mul_pd(uy, vx)));
    }
    double n[3] = {hsum(nx), hsum(ny), hsum(nz)};
    const double nn = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (nn > 0.0) {
      n[0] /= nn; n[1] /= nn; n[2] /= nn;
    } else {
      n[0] = n[1] = n[2] = 0.0;
    }
    const __m256d bx = _mm256_set1_pd(n[0]), by = _mm256_set1_pd(n[1]), bz = _mm256_set1_pd(n[2]);
    __m256d lo = _mm256_setzero_pd(), hi = lo;
    for (int k = 0; k < 3; ++k)
      for (int h = 0; h < 2; ++h) {
        const __m256d d = _mm256_fmadd_pd(bx, X[k][h], _mm256_fmadd_pd(by, Y[k][h], _mm256_mul_pd(bz, Z[k][h])));
        lo = _mm256_min_pd(lo, d);
        hi = _mm256_max_pd(hi, d);
      }
    const double pad = 1e-12 * radius;
    *slab = {{n[0], n[1], n[2]}, hmin(lo) - pad, hmax(hi) + pad};
  }
  if (blk) {
    for (int k = 0; k < 3; ++k) {
      _mm256_store_ps(blk->v[3 * k + 0], _mm256_set_m128(_mm256_cvtpd_ps(X[k][1]), _mm256_cvtpd_ps(X[k][0])));
      _mm256_store_ps(blk->v[3 * k + 1], _mm256_set_m128(_mm256_cvtpd_ps(Y[k][1]), _mm256_cvtpd_ps(Y[k][0])));
      _mm256_store_ps(blk->v[3 * k + 2], _mm256_set_m128(_mm256_cvtpd_ps(Z[k][1]), _mm256_cvtpd_ps(Z[k][0])));
    }
  }
  return {{c[0], c[1], c[2]}, radius};
}
#endif
inline Sphere leaf_pass_portable(const std::int32_t* ids, const Vec3* P, TriBlock8* blk, LeafSlab* slab) {
  alignas(32) double rows[9][8];
  for (int lane = 0; lane < 8; ++lane)
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = P[ids[3 * lane + k]];
      rows[3 * k + 0][lane] = p[0];
      rows[3 * k + 1][lane] = p[1];
      rows[3 * k + 2][lane] = p[2];
    }
  // Centre: mean of the 24 lane vertices (an affine combination, so it follows any similarity
  // exactly and the leaf kappa stays 1 under rigid motion and uniform scale).
  double c[3];
  for (int d = 0; d < 3; ++d) {
    double sum = 0.0;
    for (int k = 0; k < 3; ++k)
      for (int lane = 0; lane < 8; ++lane) sum += rows[3 * k + d][lane];
    c[d] = sum * (1.0 / 24.0);
  }
  double r2 = 0.0;
  for (int k = 0; k < 3; ++k)
    for (int lane = 0; lane < 8; ++lane) {
      const double dx = rows[3 * k][lane] - c[0], dy = rows[3 * k + 1][lane] - c[1], dz = rows[3 * k + 2][lane] - c[2];
      r2 = std::max(r2, dx * dx + dy * dy + dz * dz);
    }
  const double radius = std::sqrt(r2);
  if (slab) {
    double nx = 0, ny = 0, nz = 0;
    for (int lane = 0; lane < 8; ++lane) {
      const double ux = rows[3][lane] - rows[0][lane], uy = rows[4][lane] - rows[1][lane], uz = rows[5][lane] - rows[2][lane];
      const double vx = rows[6][lane] - rows[0][lane], vy = rows[7][lane] - rows[1][lane], vz = rows[8][lane] - rows[2][lane];
      nx += uy * vz - uz * vy;
      ny += uz * vx - ux * vz;
      nz += ux * vy - uy * vx;
    }
    const double nn = std::sqrt(nx * nx + ny * ny + nz * nz);
    if (nn > 0.0) {
      nx /= nn; ny /= nn; nz /= nn;
    } else {
      nx = ny = nz = 0.0;
    }
    double lo = 0.0, hi = 0.0;
    for (int k = 0; k < 3; ++k)
      for (int lane = 0; lane < 8; ++lane) {
        const double h = nx * (rows[3 * k][lane] - c[0]) + ny * (rows[3 * k + 1][lane] - c[1]) +
                         nz * (rows[3 * k + 2][lane] - c[2]);
        lo = std::min(lo, h);
        hi = std::max(hi, h);
      }
    const double pad = 1e-12 * radius;  // rounding of the dot products
    *slab = {{nx, ny, nz}, lo - pad, hi + pad};
  }
  if (blk)
    for (int r = 0; r < 9; ++r)
      for (int lane = 0; lane < 8; ++lane) blk->v[r][lane] = static_cast<float>(rows[r][lane] - c[r % 3]);
  return {{c[0], c[1], c[2]}, radius};
}

inline Sphere leaf_pass(const std::int32_t* ids, const Vec3* P, TriBlock8* blk, LeafSlab* slab) {
#if FRDAC_SIMD_X86
  if (simd::avx2()) return leaf_pass_avx2(ids, P, blk, slab);
#endif
  return leaf_pass_portable(ids, P, blk, slab);
}
}  // namespace

Sphere leaf_sphere(const SphereTopology& topo, std::size_t leaf, const Vec3* P) {
  return leaf_pass(&topo.leaf_lane_verts[24 * leaf], P, nullptr);
}

namespace {

/// Refit groups: maximal subtrees of <= group_triangles triangles (every leaf is in one), with
/// their sorted unique vertex lists padded to whole blocks of 4; `tri_count` per node.
void build_refit_groups(SphereTopology& t, const std::vector<int>& tri_count) {
  SphereTopology* topo = &t;
  const SphereTreeConfig& config = t.config;
  const int N = static_cast<int>(topo->nodes.size());
  std::vector<int> node_end(N);
  for (int i = N - 1; i >= 0; --i) node_end[i] = topo->nodes[i].is_leaf() ? i + 1 : node_end[topo->nodes[i].right];
  topo->node_group.assign(N, -1);
  topo->group_vert_first.assign(1, 0);
  for (int j = 0; j < N;) {
    if (tri_count[static_cast<std::size_t>(j)] > config.group_triangles) {
      ++j;
      continue;
    }
    const int g = static_cast<int>(topo->groups.size());
    SphereTopology::Group grp{j, node_end[j], -1, -1, 0};
    std::vector<int> verts;
    for (int k = j; k < node_end[j]; ++k) {
      topo->node_group[k] = g;
      const int leaf = topo->nodes[k].leaf;
      if (leaf < 0) continue;
      if (grp.leaf_begin < 0) grp.leaf_begin = leaf;
      grp.leaf_end = leaf + 1;
      verts.insert(verts.end(), topo->leaf_verts.begin() + topo->leaf_vert_first[leaf],
                   topo->leaf_verts.begin() + topo->leaf_vert_first[leaf + 1]);
    }
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    grp.vert_count = static_cast<int>(verts.size());
    while (verts.size() % 4 != 0) verts.push_back(verts.front());
    topo->group_verts.insert(topo->group_verts.end(), verts.begin(), verts.end());
    topo->group_vert_first.push_back(static_cast<std::int32_t>(topo->group_verts.size()));
    topo->groups.push_back(grp);
    j = node_end[j];
  }
  for (int i = N - 1; i >= 0; --i)
    if (topo->node_group[i] < 0) topo->upper.push_back(i);  // internal: every leaf is in a group
}

/// Certification lists of the upper nodes: descendants `certify_depth` levels down, stopping at
/// group roots (group roots and the nodes inside groups get exact radii, no list).
void build_certification_lists(SphereTopology& t) {
  SphereTopology* topo = &t;
  const SphereTreeConfig& config = t.config;
  topo->cert_first.assign(1, 0);
  for (std::size_t i = 0; i < topo->nodes.size(); ++i) {
    const SphereNode& n = topo->nodes[i];
    if (!n.is_leaf() && topo->node_group[i] < 0) {
      const std::size_t first = topo->cert_ids.size();
      std::vector<std::pair<int, int>> stack = {{static_cast<int>(i) + 1, 1}, {n.right, 1}};
      while (!stack.empty()) {
        const auto [j, d] = stack.back();
        stack.pop_back();
        const SphereNode& nj = topo->nodes[j];
        if (d >= config.certify_depth || nj.is_leaf() || topo->node_group[j] >= 0) {
          topo->cert_ids.push_back(j);
        } else {
          stack.push_back({j + 1, d + 1});
          stack.push_back({nj.right, d + 1});
        }
      }
      while ((topo->cert_ids.size() - first) % 4 != 0) topo->cert_ids.push_back(topo->cert_ids[first]);
    }
    topo->cert_first.push_back(static_cast<std::int32_t>(topo->cert_ids.size()));
  }
}

}  // namespace

std::shared_ptr<const SphereTopology> build_sphere_topology(const std::vector<Vec3>& vertices,
                                                           const std::vector<Tri>& triangles,
                                                           const SphereTreeConfig& config) {
  if (config.leaf_size < 1 || config.leaf_size > 8)
    throw std::invalid_argument("build_sphere_topology: leaf_size must be in 1..8");
  if (config.certify_depth < 1 || config.certify_depth > 5)
    throw std::invalid_argument("build_sphere_topology: certify_depth must be in 1..5");
  if (!(config.stretch_factor >= 1.0))
    throw std::invalid_argument("build_sphere_topology: stretch_factor must be >= 1");
  if (config.group_triangles < config.leaf_size)
    throw std::invalid_argument("build_sphere_topology: group_triangles must be >= leaf_size");
  const auto nv = static_cast<int>(vertices.size());
  for (std::size_t t = 0; t < triangles.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (triangles[t][k] < 0 || triangles[t][k] >= nv)
        throw std::invalid_argument("build_sphere_topology: triangle " + std::to_string(t) +
                                    " has a vertex index out of range");
  auto topo = std::make_shared<SphereTopology>();
  topo->config = config;
  topo->triangles = triangles;
  topo->num_vertices = vertices.size();
  const auto m = static_cast<int>(triangles.size());
  if (m == 0) {
    topo->leaf_first.push_back(0);
    topo->leaf_vert_first.push_back(0);
    return topo;
  }
  Builder b{vertices, triangles, *topo, {}, {}, {}, {}, {}};
  b.centroid.resize(m);
  for (int t = 0; t < m; ++t)
    b.centroid[t] = (vertices[triangles[t][0]] + vertices[triangles[t][1]] + vertices[triangles[t][2]]) / 3.0;
  topo->tri_order.resize(m);
  for (int t = 0; t < m; ++t) topo->tri_order[t] = t;
  topo->nodes.reserve(static_cast<std::size_t>(2 * m / std::max(1, config.leaf_size / 2) + 2));
  b.split(0, m, 0);
  topo->leaf_first.push_back(m);
  topo->leaf_lane_verts.resize(24 * topo->num_leaves());
  for (std::size_t l = 0; l < topo->num_leaves(); ++l) {
    const int lo = topo->leaf_first[l], hi = topo->leaf_first[l + 1];
    for (int lane = 0; lane < 8; ++lane) {
      const Tri& t = triangles[topo->tri_order[lo + lane < hi ? lo + lane : lo]];
      for (int k = 0; k < 3; ++k) topo->leaf_lane_verts[24 * l + 3 * lane + k] = t[k];
    }
  }
  b.leaf_verts_tmp.resize(topo->num_leaves());
  std::vector<Sphere> spheres(topo->nodes.size());
  b.finish(0, spheres);
  topo->leaf_vert_first.push_back(0);
  for (auto& lv : b.leaf_verts_tmp) {
    topo->leaf_verts.insert(topo->leaf_verts.end(), lv.begin(), lv.end());
    topo->leaf_vert_first.push_back(static_cast<int>(topo->leaf_verts.size()));
  }
  for (int i = static_cast<int>(topo->nodes.size()) - 1; i >= 0; --i)
    if (!topo->nodes[i].is_leaf() && !topo->nodes[i].anchored()) topo->unanchored.push_back(i);
  build_refit_groups(*topo, b.tri_count);
  build_certification_lists(*topo);
  // rho_C: the certified rule at the build pose, so that kappa^C = 1 there.
  for (auto& n : topo->nodes) n.rho_C = 1.0;
  refit_spheres(*topo, vertices.data(), SphereMode::Certified, spheres);
  for (std::size_t i = 0; i < topo->nodes.size(); ++i) {
    SphereNode& n = topo->nodes[i];
    if (n.is_leaf() || !n.anchored()) continue;
    Sphere imp;
    if (implicit_sphere(n, vertices.data(), config.stretch_factor, 0.0, imp))
      n.rho_C = spheres[i].r / (imp.r / (config.stretch_factor * n.rho_I));  // r^C / L0
  }
  topo->links.resize(topo->nodes.size());
  for (std::size_t i = 0; i < topo->nodes.size(); ++i) topo->links[i] = {topo->nodes[i].right, topo->nodes[i].leaf};
  return topo;
}

namespace {

// max over the (padded) vertex list of |v - c|^2, 4 vertices per step; with Extent also the
// extent [lo, hi] of n.(v - c) (lo, hi start at the caller's values, 0 in practice: c is inside
// the node's hull only approximately, and a wider slab is still valid).
#if FRDAC_SIMD_X86
template <bool Extent>
FRDAC_TARGET_AVX2 double max_sq_dist_avx2(const std::int32_t* ids, int count, const Vec3* P, const double* c,
                                        const double* n, double* lo, double* hi) {
  const double* base = P->data();
  const __m256d cx = _mm256_set1_pd(c[0]), cy = _mm256_set1_pd(c[1]), cz = _mm256_set1_pd(c[2]);
  const __m128i three = _mm_set1_epi32(3);
  const __m256d zero = _mm256_setzero_pd(), all = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
  __m256d nx = zero, ny = zero, nz = zero;
  if constexpr (Extent) {
    nx = _mm256_set1_pd(n[0]);
    ny = _mm256_set1_pd(n[1]);
    nz = _mm256_set1_pd(n[2]);
  }
  __m256d best = zero, vlo = zero, vhi = zero;
  for (int k = 0; k < count; k += 4) {
    const __m128i id = _mm_mullo_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(ids + k)), three);
    const __m256d dx = _mm256_sub_pd(_mm256_mask_i32gather_pd(zero, base, id, all, 8), cx);
    const __m256d dy = _mm256_sub_pd(_mm256_mask_i32gather_pd(zero, base + 1, id, all, 8), cy);
    const __m256d dz = _mm256_sub_pd(_mm256_mask_i32gather_pd(zero, base + 2, id, all, 8), cz);
    best = _mm256_max_pd(best, _mm256_fmadd_pd(dx, dx, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dz, dz))));
    if constexpr (Extent) {
      const __m256d h = _mm256_fmadd_pd(nx, dx, _mm256_fmadd_pd(ny, dy, _mm256_mul_pd(nz, dz)));
      vlo = _mm256_min_pd(vlo, h);
      vhi = _mm256_max_pd(vhi, h);
    }
  }
  if constexpr (Extent) {
    *lo = std::min(*lo, hmin(vlo));
    *hi = std::max(*hi, hmax(vhi));
  }
  return hmax(best);
}
#endif

template <bool Extent>
inline double max_sq_dist_portable(const std::int32_t* ids, int count, const Vec3* P, const double* c,
                                           const double* n, double* lo, double* hi) {
  double best = 0.0;
  for (int k = 0; k < count; ++k) {
    const Vec3& p = P[ids[k]];
    const double dx = p[0] - c[0], dy = p[1] - c[1], dz = p[2] - c[2];
    best = std::max(best, dx * dx + dy * dy + dz * dz);
    if constexpr (Extent) {
      const double h = n[0] * dx + n[1] * dy + n[2] * dz;
      *lo = std::min(*lo, h);
      *hi = std::max(*hi, h);
    }
  }
  return best;
}

template <bool Extent>
inline double max_sq_dist_impl(const std::int32_t* ids, int count, const Vec3* P, const double* c,
                               const double* n, double* lo, double* hi) {
#if FRDAC_SIMD_X86
  if (simd::avx2()) return max_sq_dist_avx2<Extent>(ids, count, P, c, n, lo, hi);
#endif
  return max_sq_dist_portable<Extent>(ids, count, P, c, n, lo, hi);
}

inline double max_sq_dist(const std::int32_t* ids, int count, const Vec3* P, const double* c) {
  return max_sq_dist_impl<false>(ids, count, P, c, nullptr, nullptr, nullptr);
}

inline double max_sq_dist_extent(const std::int32_t* ids, int count, const Vec3* P, const double* c,
                                 const double* n, double& lo, double& hi) {
  return max_sq_dist_impl<true>(ids, count, P, c, n, &lo, &hi);
}

// Mean of the group's real vertices (the padding repeats the first one `pad` times).
inline void group_mean(const std::int32_t* ids, int padded, int real, const Vec3* P, double* c) {
  double sx = 0, sy = 0, sz = 0;
  for (int k = 0; k < padded; ++k) {
    const Vec3& p = P[ids[k]];
    sx += p[0]; sy += p[1]; sz += p[2];
  }
  const Vec3& f = P[ids[0]];
  const double pad = padded - real, inv = 1.0 / real;
  c[0] = (sx - pad * f[0]) * inv;
  c[1] = (sy - pad * f[1]) * inv;
  c[2] = (sz - pad * f[2]) * inv;
}


// Kappa and monitor bookkeeping of one anchored node with certified radius r about imp's centre.
inline void note_certified(const SphereNode& n, const Sphere& imp, double r, double s, RefitStats& st) {
  const double L = imp.r / (s * n.rho_I);
  st.max_kappa = std::max(st.max_kappa, r / (n.rho_C * L));
  if (r > imp.r) ++st.flagged;
}

// Certified radius about c: max over node i's certification list (descendants `certify_depth`
// levels down, leaves or group roots) of |c - c_j| + r_j. Every listed sphere already contains its
// subtree, so the result contains node i's. Sphere is 4 doubles (cx, cy, cz, r): four descendants
// are loaded and transposed at once (the lists are padded to a multiple of 4).
#if FRDAC_SIMD_X86
FRDAC_TARGET_AVX2 double certified_radius_avx2(const std::int32_t* desc, int count, const Sphere* S,
                                            const double* c) {
  const __m256d qx = _mm256_set1_pd(c[0]), qy = _mm256_set1_pd(c[1]), qz = _mm256_set1_pd(c[2]);
  __m256d best = _mm256_setzero_pd();
  for (int k = 0; k < count; k += 4) {
    const __m256d s0 = _mm256_loadu_pd(S[desc[k]].c), s1 = _mm256_loadu_pd(S[desc[k + 1]].c);
    const __m256d s2 = _mm256_loadu_pd(S[desc[k + 2]].c), s3 = _mm256_loadu_pd(S[desc[k + 3]].c);
    const __m256d t0 = _mm256_unpacklo_pd(s0, s1), t1 = _mm256_unpackhi_pd(s0, s1);
    const __m256d t2 = _mm256_unpacklo_pd(s2, s3), t3 = _mm256_unpackhi_pd(s2, s3);
    const __m256d x = _mm256_permute2f128_pd(t0, t2, 0x20), y = _mm256_permute2f128_pd(t1, t3, 0x20);
    const __m256d z = _mm256_permute2f128_pd(t0, t2, 0x31), r = _mm256_permute2f128_pd(t1, t3, 0x31);
    const __m256d dx = _mm256_sub_pd(qx, x), dy = _mm256_sub_pd(qy, y), dz = _mm256_sub_pd(qz, z);
    const __m256d d2 = _mm256_fmadd_pd(dx, dx, _mm256_fmadd_pd(dy, dy, _mm256_mul_pd(dz, dz)));
    best = _mm256_max_pd(best, _mm256_add_pd(_mm256_sqrt_pd(d2), r));
  }
  return hmax(best);
}
#endif

inline double certified_radius_portable(const std::int32_t* desc, int count, const Sphere* S, const double* c) {
  double r = 0.0;
  for (int k = 0; k < count; ++k) {
    const Sphere& sj = S[desc[k]];
    const double dx = c[0] - sj.c[0], dy = c[1] - sj.c[1], dz = c[2] - sj.c[2];
    r = std::max(r, std::sqrt(dx * dx + dy * dy + dz * dz) + sj.r);
  }
  return r;
}

inline double certified_radius(const SphereTopology& topo, const Sphere* S, const double* c, int i) {
  static_assert(sizeof(Sphere) == 4 * sizeof(double));
  const std::int32_t* desc = topo.cert_ids.data() + topo.cert_first[i];
  const int count = topo.cert_first[i + 1] - topo.cert_first[i];
#if FRDAC_SIMD_X86
  if (simd::avx2()) return certified_radius_avx2(desc, count, S, c);
#endif
  return certified_radius_portable(desc, count, S, c);
}

}  // namespace

RefitStats refit_upper(const SphereTopology& topo, const Vec3* P, SphereMode mode, std::vector<Sphere>& S) {
  RefitStats st;
  S.resize(topo.nodes.size());
  const double s = topo.config.stretch_factor, deg = topo.config.degenerate_area;
  const std::int32_t* lane_ids = topo.leaf_lane_verts.data();
  if (mode == SphereMode::Implicit) {
    for (std::size_t l = 0; l < topo.num_leaves(); ++l) S[topo.leaf_node[l]] = leaf_pass(lane_ids + 24 * l, P, nullptr);
    // Unanchored nodes get the plain-refit sphere of their children's (possibly implicit) spheres.
    auto child = [&](int j) {
      const SphereNode& n = topo.nodes[j];
      Sphere x;
      if (n.is_leaf() || !n.anchored()) return S[j];
      if (!implicit_sphere(n, P, s, deg, x)) x = {{0, 0, 0}, 1e300};
      return x;
    };
    for (int i : topo.unanchored) S[i] = Builder::merge(child(i + 1), child(topo.nodes[i].right));
    return st;
  }
  // Mode C: the implicit spheres (anchor centres) of the group roots and upper nodes first, in one
  // independent loop (their square roots overlap; in the sweeps below they would be serialised).
  // S[i] holds them until node i is refit; r < 0 marks a degenerate anchor triangle.
  const bool certified = mode == SphereMode::Certified;
  if (certified) {
    auto prime = [&](int i) {
      const SphereNode& n = topo.nodes[i];
      if (n.is_leaf() || !n.anchored()) return;
      if (!implicit_sphere_impl(n, P, s, deg, S[i])) S[i].r = -1.0;
    };
    for (const auto& grp : topo.groups) prime(grp.root);
    for (int i : topo.upper) prime(i);
  }
  // Group roots: exact spheres from one pass over the group's distinct vertices.
  for (std::size_t g = 0; g < topo.groups.size(); ++g) {
    const SphereTopology::Group& grp = topo.groups[g];
    const SphereNode& n = topo.nodes[grp.root];
    if (n.is_leaf()) {
      S[grp.root] = leaf_pass(lane_ids + 24 * static_cast<std::size_t>(n.leaf), P, nullptr);
      continue;
    }
    const std::int32_t* ids = topo.group_verts.data() + topo.group_vert_first[g];
    const int padded = topo.group_vert_first[g + 1] - topo.group_vert_first[g];
    const Sphere imp = S[grp.root];
    const bool centred = certified && n.anchored() && imp.r >= 0.0;
    if (certified && n.anchored() && !centred) ++st.degenerate;
    double c[3];
    if (centred) {
      c[0] = imp.c[0]; c[1] = imp.c[1]; c[2] = imp.c[2];
    } else {
      group_mean(ids, padded, grp.vert_count, P, c);
    }
    const double r = std::sqrt(max_sq_dist(ids, padded, P, c));
    S[grp.root] = {{c[0], c[1], c[2]}, r};
    if (centred) note_certified(n, imp, r, s, st);
  }
  // Nodes above the groups.
  for (int i : topo.upper) {
    const SphereNode& n = topo.nodes[i];
    if (mode == SphereMode::Refit || !n.anchored()) {
      S[i] = Builder::merge(S[i + 1], S[n.right]);
      continue;
    }
    const Sphere imp = S[i];
    if (imp.r < 0.0) {
      ++st.degenerate;
      S[i] = Builder::merge(S[i + 1], S[n.right]);
      continue;
    }
    const double r = certified_radius(topo, S.data(), imp.c, i);
    S[i] = {{imp.c[0], imp.c[1], imp.c[2]}, r};
    note_certified(n, imp, r, s, st);
  }
  return st;
}

Sphere complete_leaf(const SphereTopology& topo, const Vec3* P, std::size_t leaf, TriBlock8* block, LeafSlab* slab) {
  return leaf_pass(topo.leaf_lane_verts.data() + 24 * leaf, P, block, slab);
}

Sphere merge_spheres(const Sphere& a, const Sphere& b) { return Builder::merge(a, b); }

bool exact_inside_sphere(const SphereTopology& topo, const Vec3* P, int i, Sphere& out, LeafSlab* slab,
                         RefitStats* stats) {
  const SphereNode& n = topo.nodes[i];
  const double s = topo.config.stretch_factor;
  Sphere imp;
  if (!n.anchored() || !implicit_sphere_impl(n, P, s, topo.config.degenerate_area, imp)) {
    if (stats && n.anchored()) ++stats->degenerate;
    if (slab) *slab = {};
    return false;
  }
  // Exact radius about the anchor centre, and the extent along the anchor triangle's normal: the
  // node's leaves are contiguous, so are their distinct-vertex lists.
  int first = i, last = i;
  while (!topo.nodes[first].is_leaf()) first = first + 1;
  while (!topo.nodes[last].is_leaf()) last = topo.nodes[last].right;
  const int lo = topo.leaf_vert_first[topo.nodes[first].leaf], hi = topo.leaf_vert_first[topo.nodes[last].leaf + 1];
  const int bulk = (hi - lo) & ~3;
  const Vec3& a = P[n.anchor[0]];
  Vec3 m = (P[n.anchor[1]] - a).cross(P[n.anchor[2]] - a);
  m /= m.norm();  // > 0: the anchor triangle is not degenerate
  const double nrm[3] = {m[0], m[1], m[2]};
  double h_lo = 0.0, h_hi = 0.0;
  double m2 = max_sq_dist_extent(topo.leaf_verts.data() + lo, bulk, P, imp.c, nrm, h_lo, h_hi);
  for (int k = lo + bulk; k < hi; ++k) {
    const Vec3& p = P[topo.leaf_verts[k]];
    const double dx = p[0] - imp.c[0], dy = p[1] - imp.c[1], dz = p[2] - imp.c[2];
    m2 = std::max(m2, dx * dx + dy * dy + dz * dz);
    const double h = nrm[0] * dx + nrm[1] * dy + nrm[2] * dz;
    h_lo = std::min(h_lo, h);
    h_hi = std::max(h_hi, h);
  }
  const double r = std::sqrt(m2);
  out = {{imp.c[0], imp.c[1], imp.c[2]}, r};
  if (slab) {
    const double pad = 1e-12 * r;  // rounding of the dot products (as for the leaf slabs)
    *slab = {{nrm[0], nrm[1], nrm[2]}, h_lo - pad, h_hi + pad};
  }
  if (stats) note_certified(n, imp, r, s, *stats);
  return true;
}

void complete_group(const SphereTopology& topo, const Vec3* P, SphereMode mode, std::size_t g, Sphere* S,
                    TriBlock8* blocks, LeafSlab* slabs, RefitStats* stats, LeafSlab* node_slabs) {
  const SphereTopology::Group& grp = topo.groups[g];
  const bool own_spheres = mode != SphereMode::Implicit;  // mode I: leaf spheres are refit_upper's
  for (int l = grp.leaf_begin; l < grp.leaf_end; ++l) {
    const int node = topo.leaf_node[l];
    const Sphere sp = complete_leaf(topo, P, static_cast<std::size_t>(l), blocks ? blocks + l : nullptr,
                                    slabs ? slabs + l : nullptr);
    if (own_spheres && node != grp.root) S[node] = sp;
  }
  if (!own_spheres) return;
  for (int i = grp.node_end - 1; i > grp.root; --i) {
    const SphereNode& n = topo.nodes[i];
    if (n.is_leaf()) continue;
    RefitStats* st = mode == SphereMode::Certified ? stats : nullptr;
    LeafSlab* sl = node_slabs ? node_slabs + i : nullptr;
    if (mode == SphereMode::Refit || !exact_inside_sphere(topo, P, i, S[i], sl, st)) {
      S[i] = Builder::merge(S[i + 1], S[n.right]);
      if (sl) *sl = {};
    }
  }
}

RefitStats refit_spheres(const SphereTopology& topo, const Vec3* P, SphereMode mode, std::vector<Sphere>& S,
                         std::vector<TriBlock8>* blocks, std::vector<LeafSlab>* slabs,
                         std::vector<LeafSlab>* node_slabs) {
  RefitStats st = refit_upper(topo, P, mode, S);
  if (blocks) blocks->resize(topo.num_leaves());
  if (slabs) slabs->resize(topo.num_leaves());
  if (node_slabs) node_slabs->assign(topo.nodes.size(), LeafSlab{});
  if (mode == SphereMode::Implicit && !blocks && !slabs) return st;
  for (std::size_t g = 0; g < topo.groups.size(); ++g)
    complete_group(topo, P, mode, g, S.data(), blocks ? blocks->data() : nullptr, slabs ? slabs->data() : nullptr,
                   &st, node_slabs ? node_slabs->data() : nullptr);
  return st;
}

}  // namespace frdac::proximity
