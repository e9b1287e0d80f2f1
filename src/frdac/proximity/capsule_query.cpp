/// @file capsule_query.cpp
/// Depth-first DIBS traversal with nearest-child-first order, shared bound across capsules,
/// warm start, float leaf prefilter and exact double confirmation.

#include "frdac/proximity/capsule_query.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace frdac::proximity {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Record {
  bool found = false;
  double d_axis = kInf;
  double clearance = kInf;
  int tri = -1;
  int seg = -1;
  SegTriResult st;
};

struct SegCtx {
  Vec3 p0, p1, u;
  double uu, inv_uu;
  double radius;
  int index;
};

inline double sphere_lb(const SegCtx& s, const double* c, double r) {
  const double wx = c[0] - s.p0[0], wy = c[1] - s.p0[1], wz = c[2] - s.p0[2];
  double t = (wx * s.u[0] + wy * s.u[1] + wz * s.u[2]) * s.inv_uu;
  t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
  const double dx = wx - t * s.u[0], dy = wy - t * s.u[1], dz = wz - t * s.u[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz) - r;
}

// Distance from the segment to the leaf slab lo <= n.(x - c) <= hi (0 when they overlap).
inline double slab_lb(const SegCtx& s, const double* c, const LeafSlab& sl) {
  const double h0 = sl.n[0] * (s.p0[0] - c[0]) + sl.n[1] * (s.p0[1] - c[1]) + sl.n[2] * (s.p0[2] - c[2]);
  const double h1 = sl.n[0] * (s.p1[0] - c[0]) + sl.n[1] * (s.p1[1] - c[1]) + sl.n[2] * (s.p1[2] - c[2]);
  if (h0 > sl.hi && h1 > sl.hi) return std::min(h0, h1) - sl.hi;
  if (h0 < sl.lo && h1 < sl.lo) return sl.lo - std::max(h0, h1);
  return 0.0;
}

bool finite3(const Vec3& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }
/// Finite and within the model's geometric range (kMaxCoordinate).
bool in_range3(const Vec3& v) { return finite3(v) && v.cwiseAbs().maxCoeff() <= kMaxCoordinate; }

/// The segment of capsule k in the traversal's frame (the base frame of a posed snapshot).
inline SegCtx seg_context(const Capsule& c, std::size_t k, bool posed, const Similarity3& to_base) {
  SegCtx s;
  s.p0 = posed ? Vec3(to_base * c.p0) : c.p0;
  s.p1 = posed ? Vec3(to_base * c.p1) : c.p1;
  s.u = s.p1 - s.p0;
  s.uu = s.u.squaredNorm();
  s.inv_uu = s.uu > 0.0 ? 1.0 / s.uu : 0.0;
  s.radius = posed ? c.radius * to_base.s : c.radius;
  s.index = static_cast<int>(k);
  return s;
}

/// A node on the traversal stack with its lower bound.
struct Entry {
  int node;
  double lb;
};

/// Lower bound of node j: sphere, then slab when the sphere does not prune; -inf when the node has
/// no valid sphere. Lazy entries (leaf sphere, slab, float copy; a group node's sphere) are read
/// through the snapshot, which completes them on first use (never waits).
[[gnu::always_inline]] inline double node_lower_bound(const Snapshot& S, const SphereTopology& topo, bool implicit, const Vec3* P,
                               double stretch, double deg_area, LeafScratch& scratch, NodeScratch& node_scratch,
                               std::uint32_t& entries_completed, const SegCtx& s, int j, double best_axis) {
  if (topo.links[j].is_leaf()) {
    const LeafView v = S.leaf(j, scratch, &entries_completed);
    const double lb = sphere_lb(s, v.sphere->c, v.sphere->r);
    return lb >= best_axis ? lb : std::max(lb, slab_lb(s, v.sphere->c, *v.slab));
  }
  const SphereNode* n = implicit ? &topo.nodes[j] : nullptr;  // mode I reads the anchors
  if (!n || !n->anchored()) {
    const NodeView v = S.node(j, node_scratch, &entries_completed);
    const double lb = sphere_lb(s, v.sphere->c, v.sphere->r);
    return lb >= best_axis ? lb : std::max(lb, slab_lb(s, v.sphere->c, *v.slab));
  }
  Sphere sp;
  return implicit_sphere(*n, P, stretch, deg_area, sp) ? sphere_lb(s, sp.c, sp.r) : -kInf;
}

/// Every capsule finite and in range, and max_clearance not NaN.
inline bool valid_capsules(std::span<const Capsule> capsules, const QueryOptions& options) {
  if (capsules.empty() || std::isnan(options.max_clearance)) return false;
  for (const Capsule& c : capsules)
    if (!in_range3(c.p0) || !in_range3(c.p1) || !std::isfinite(c.radius) || c.radius < 0.0 || c.radius > kMaxCoordinate)
      return false;
  return true;
}

/// One leaf: the float8 prefilter of its (up to 8) triangles against the segment, relative to the
/// leaf sphere's centre, then each candidate below best_axis (+ a float margin), nearest first,
/// to the exact test `exact(tri)` (which lowers best_axis).
template <class Exact>
[[gnu::always_inline]] inline void leaf_candidates(const SegCtx& s, const Sphere& ls, const TriBlock8& block, int lo, int hi,
                            const std::vector<int>& tri_order, double& best_axis, Exact&& exact) {
  const double q0[3] = {s.p0[0] - ls.c[0], s.p0[1] - ls.c[1], s.p0[2] - ls.c[2]};
  const double q1[3] = {s.p1[0] - ls.c[0], s.p1[1] - ls.c[1], s.p1[2] - ls.c[2]};
  const float f0[3] = {static_cast<float>(q0[0]), static_cast<float>(q0[1]), static_cast<float>(q0[2])};
  const float f1[3] = {static_cast<float>(q1[0]), static_cast<float>(q1[1]), static_cast<float>(q1[2])};
  const int cnt = hi - lo;
  const double mag = std::max(std::sqrt(q0[0] * q0[0] + q0[1] * q0[1] + q0[2] * q0[2]),
                              std::sqrt(q1[0] * q1[0] + q1[1] * q1[1] + q1[2] * q1[2])) + ls.r;
  const double margin = 1e-5 * mag + 1e-12;
  alignas(32) float d2f[8];
  {
    const double thr0 = best_axis + margin;
    const float cut2 = std::isfinite(thr0) ? static_cast<float>(thr0 * thr0) : std::numeric_limits<float>::infinity();
    segment_triangle_sq_float8(f0, f1, block, d2f, cut2);
  }
  for (;;) {
    const double thr = best_axis + margin;
    const double thr2 = thr * thr;
    int pick = -1;
    float pd = 0.f;
    for (int l = 0; l < cnt; ++l) {
      const float d = d2f[l];
      if (!(static_cast<double>(d) >= thr2)) {  // NaN lanes are candidates too
        if (pick < 0 || !(d >= pd)) { pick = l; pd = d; }
      }
    }
    if (pick < 0) break;
    d2f[pick] = std::numeric_limits<float>::infinity();
    exact(tri_order[static_cast<std::size_t>(lo + pick)], best_axis);
  }
}

/// The query's memory across calls (CapsuleQuery's members), for fill_result.
struct WarmRefs {
  int& triangle;
  Vec3& last_direction;
  bool& have_direction;
  Vec3& prev_axis;
  bool& have_prev_axis;
};

/// The result of a found closest pair: back to the current frame when posed, the direction (with
/// the fallbacks for an intersecting capsule), the tool point, v_pen; and the warm-start state.
void fill_result(const Snapshot& S, const Vec3* P, const std::vector<Tri>& T, const Capsule& cap, const Record& rec,
                 bool warm_used, const QueryOptions& options, ProximityResult& res, WarmRefs warm) {
  const bool posed = S.posed;
  res.status = QueryStatus::Ok;
  res.triangle = rec.tri;
  res.segment = rec.seg;
  res.segment_param = rec.st.s;
  res.p_axis = posed ? Vec3(S.pose * rec.st.on_segment) : rec.st.on_segment;
  res.p_tissue = posed ? Vec3(S.pose * rec.st.on_triangle) : rec.st.on_triangle;
  res.barycentric = rec.st.barycentric;
  res.d_axis = (res.p_tissue - res.p_axis).norm();
  res.d_min = res.d_axis - cap.radius;
  if (warm_used && rec.tri == warm.triangle) res.flags |= kWarmStartHit;
  if (res.d_min < 0.0) res.flags |= kOverlap;
  if (res.d_axis > 0.0) {
    res.direction = (res.p_tissue - res.p_axis) / res.d_axis;
  } else {
    res.flags |= kIntersect | kFallbackNormal;
    const Tri& t = T[rec.tri];
    Vec3 nrm = (P[t[1]] - P[t[0]]).cross(P[t[2]] - P[t[0]]);
    if (posed) nrm = S.pose.R * nrm;  // to the current frame (a rotation keeps the orientation)
    const double nn = nrm.norm();
    if (warm.have_direction) {
      res.direction = warm.last_direction;
    } else if (nn > 0.0) {
      nrm /= nn;
      if (warm.have_prev_axis) {
        const double side = nrm.dot(res.p_tissue - warm.prev_axis);
        res.direction = side >= 0.0 ? nrm : Vec3(-nrm);
      } else {
        res.direction = -nrm;
      }
    } else {
      res.direction = Vec3::UnitZ();
    }
  }
  res.p_tool = res.p_axis + cap.radius * res.direction;
  res.v_pen = options.v_pen_points_to == VPenPointsTo::Tissue ? res.direction : Vec3(-res.direction);
  warm.triangle = rec.tri;
  if (res.d_axis > 0.0) {
    warm.last_direction = res.direction;
    warm.have_direction = true;
  }
  warm.prev_axis = res.p_axis;
  warm.have_prev_axis = true;
}

}  // namespace

void CapsuleQuery::reset() {
  warm_triangle_ = -1;
  have_direction_ = false;
  have_prev_axis_ = false;
}

ProximityResult CapsuleQuery::query(const ProximityModel& model, std::span<const Capsule> capsules,
                                    const QueryOptions& options) {
  const SnapshotGuard g = model.acquire();
  return query(*g, capsules, options);
}

ProximityResult CapsuleQuery::query(const Snapshot& S, std::span<const Capsule> capsules,
                                    const QueryOptions& options) {
  ProximityResult res;
  res.snapshot_version = S.version;
  if (!valid_capsules(capsules, options)) {
    res.status = QueryStatus::InvalidInput;
    return res;
  }
  const SphereTopology* topo = S.topology.get();
  if (!topo || topo->empty()) {
    res.status = QueryStatus::EmptyModel;
    return res;
  }
  const Vec3* P = S.positions.data();
  const auto& T = topo->triangles;
  const bool implicit = S.mode == SphereMode::Implicit;
  const double stretch = topo->config.stretch_factor, deg_area = topo->config.degenerate_area;

  Record rec;
  double best_clear = options.max_clearance;

  auto try_triangle = [&](const SegCtx& s, int tri, double& best_axis) {
    const Tri& t = T[tri];
    const SegTriResult st = segment_triangle_exact(s.p0, s.p1, P[t[0]], P[t[1]], P[t[2]]);
    ++res.exact_tests;
    const double d = std::sqrt(st.sq_distance);
    if (d < best_axis) {
      best_axis = d;
      best_clear = d - s.radius;
      rec.found = true;
      rec.d_axis = d;
      rec.clearance = best_clear;
      rec.tri = tri;
      rec.seg = s.index;
      rec.st = st;
      return true;
    }
    return false;
  };

  // A posed snapshot (mesh = pose(base)): the traversal runs in the base frame on the capsule
  // mapped by pose^-1 (distances scale by 1/s); results are mapped back below.
  const bool posed = S.posed;
  const Similarity3 to_base = posed ? S.pose.inverse() : Similarity3::identity();
  if (posed) best_clear = options.max_clearance * to_base.s;

  SegCtx ctx[1];
  auto make_ctx = [&](std::size_t k) { return seg_context(capsules[k], k, posed, to_base); };

  // Warm start: the previous tick's closest triangle gives an immediate upper bound.
  bool warm_used = false;
  if (options.warm_start && warm_triangle_ >= 0 && warm_triangle_ < static_cast<int>(T.size())) {
    for (std::size_t k = 0; k < capsules.size(); ++k) {
      ctx[0] = make_ctx(k);
      double best_axis = best_clear + ctx[0].radius;
      if (try_triangle(ctx[0], warm_triangle_, best_axis)) warm_used = true;
    }
  }

  std::array<Entry, 256> stack;  // depth of a median-split tree is <= log2(m) + 1 << 128

  // Lazy entries (Snapshot): a leaf's sphere, slab and float copy and the sphere of a node inside
  // a refit group are read through the snapshot, which completes them on first use (or, when
  // another reader is completing one right now, computes it into the scratch: never waits).
  LeafScratch scratch;

  // Lower bound of node j: sphere, then slab when the sphere does not prune; -inf when the node
  // has no valid sphere.
  NodeScratch node_scratch;
  auto node_lb = [&](const SegCtx& s, int j, double best_axis) {
    return node_lower_bound(S, *topo, implicit, P, stretch, deg_area, scratch, node_scratch, res.entries_completed, s, j,
                            best_axis);
  };

  for (std::size_t k = 0; k < capsules.size(); ++k) {
    const SegCtx s = make_ctx(k);
    double best_axis = best_clear + s.radius;
    if (!(best_axis > 0.0)) continue;
    int top = 0;
    {
      const double lb = node_lb(s, 0, best_axis);
      if (lb < best_axis) stack[top++] = {0, lb};
    }
    while (top > 0) {
      const Entry e = stack[--top];
      if (e.lb >= best_axis) continue;
      ++res.nodes_visited;
      const SphereTopology::Link n = topo->links[e.node];
      if (n.is_leaf()) {
        ++res.leaves_visited;
        const LeafView view = S.leaf(e.node, scratch, &res.entries_completed);
        leaf_candidates(s, *view.sphere, *view.block, topo->leaf_first[n.leaf], topo->leaf_first[n.leaf + 1],
                        topo->tri_order, best_axis,
                        [&](int tri, double& ba) { try_triangle(s, tri, ba); });
        if (best_axis <= 0.0) break;
        continue;
      }
      const int a = e.node + 1, b = n.right;
      const double la = node_lb(s, a, best_axis);
      const double lb = node_lb(s, b, best_axis);
      if (la <= lb) {
        if (lb < best_axis) stack[top++] = {b, lb};
        if (la < best_axis) stack[top++] = {a, la};
      } else {
        if (la < best_axis) stack[top++] = {a, la};
        if (lb < best_axis) stack[top++] = {b, lb};
      }
    }
  }

  if (!rec.found) {
    res.status = QueryStatus::NoneInRange;
    res.flags |= kNoneInRange;
    return res;
  }
  fill_result(S, P, T, capsules[rec.seg], rec, warm_used, options, res,
              {warm_triangle_, last_direction_, have_direction_, prev_axis_, have_prev_axis_});
  return res;
}

ProximityResult brute_force_query(const std::vector<Vec3>& V, const std::vector<Tri>& T,
                                  std::span<const Capsule> capsules) {
  ProximityResult res;
  if (capsules.empty()) {
    res.status = QueryStatus::InvalidInput;
    return res;
  }
  if (T.empty()) {
    res.status = QueryStatus::EmptyModel;
    return res;
  }
  double best = kInf;
  for (std::size_t k = 0; k < capsules.size(); ++k) {
    const Capsule& c = capsules[k];
    for (std::size_t t = 0; t < T.size(); ++t) {
      const SegTriResult st = segment_triangle_exact(c.p0, c.p1, V[T[t][0]], V[T[t][1]], V[T[t][2]]);
      const double d = std::sqrt(st.sq_distance);
      if (d - c.radius < best) {
        best = d - c.radius;
        res.triangle = static_cast<int>(t);
        res.segment = static_cast<int>(k);
        res.segment_param = st.s;
        res.p_axis = st.on_segment;
        res.p_tissue = st.on_triangle;
        res.barycentric = st.barycentric;
        res.d_axis = d;
        res.d_min = d - c.radius;
      }
    }
  }
  res.status = QueryStatus::Ok;
  if (res.d_axis > 0.0) res.direction = (res.p_tissue - res.p_axis) / res.d_axis;
  res.p_tool = res.p_axis + capsules[res.segment].radius * res.direction;
  res.v_pen = res.direction;
  return res;
}

}  // namespace frdac::proximity
