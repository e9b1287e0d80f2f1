#pragma once
/// @file sphere_tree.hpp
/// DIBS sphere hierarchy, our reconstruction [R]: docs/proximity.md, "DIBS as reconstructed here".
///
/// Static part (`SphereTopology`): built once per topology (or on a rebuild) from one pose. Binary
/// tree in depth-first order (left child of internal node i is i + 1, the right child index is
/// stored), median split on the longest axis of the centroid box, leaves of <= `leaf_size` (<= 8)
/// triangles stored contiguously. Internal nodes carry three anchor vertices and the anchor-frame
/// coefficients of their sphere:
///   e1 = b - a, e2 = c - a, m = e1 x e2, nu = m / sqrt|m|, centre = a + alpha e1 + beta e2 + gamma nu,
///   L = max(|e1|, |e2|, |e2 - e1|), implicit radius r_I = s rho_I L, certified build ratio rho_C.
/// Per-frame part: what a refit computes from the current vertex positions.
///
/// Refit groups (our addition, measured in docs/BENCHMARKS.md): the maximal subtrees of at most
/// `group_triangles` triangles whose parent has more are the *groups*. A per-frame refit
/// (`refit_upper`) computes only the group roots and the nodes above them: a group root's sphere is
/// exact, centred at its anchor centre (mode C) and reaching its farthest vertex, from one pass over
/// the group's distinct vertices (phantom, 122,806 triangles, 512 per group: 0.59 vertex reads per
/// triangle instead of 3 for the 24 lane vertices of every 8-triangle leaf, and 511 of the 15,350
/// internal nodes). The nodes inside a group (exact too: anchor centre, farthest subtree vertex;
/// mode C adds a slab), the leaves' float copies and slabs are completed on demand, entry by entry
/// (`complete_leaf`, `exact_inside_sphere`; ProximityModel's Snapshot), by the first query that
/// needs them. `complete_group` computes a whole group's entries with the same functions, and
/// `refit_spheres` does both for every group (the eager refit: tests, the mode-I monitor, the
/// affine-map method).
///
/// Guarantees (tested): every triangle is in exactly one leaf; leaf spheres are exact (they
/// contain their vertices, hence their triangles); in mode C every node sphere contains its whole
/// subtree for any vertex positions; implicit spheres follow any similarity exactly (centre
/// lambda Q c + t, radius lambda r). Units: metres.

#include <cstdint>
#include <memory>
#include <vector>

#include "frdac/core/types.hpp"
#include "frdac/proximity/segment_triangle.hpp"

namespace frdac::proximity {

/// How node spheres are kept valid when the mesh moves (docs/proximity.md, "Sphere modes").
enum class SphereMode : std::uint8_t {
  Certified,  ///< C (default): anchor centre, radius = max over children (|c - c_i| + r_i); exact always
  Implicit,   ///< I: spheres evaluated from the anchors during the query; exact only while kappa <= s
  Refit,      ///< R: plain refit, smallest sphere around the two child spheres (baseline, tests)
};

struct SphereTreeConfig {
  double stretch_factor = 1.2;  ///< s [-], the paper's DIBS value (Sec. III-F)
  int leaf_size = 8;            ///< B, triangles per leaf, 1..8 (8 = one SIMD block)
  double min_anchor_area = 0.1; ///< build guard: |m| >= this * L^2, else the node is unanchored
  double degenerate_area = 1e-3;///< run-time guard: |m| < this * L^2 marks the node degenerate
  int certify_depth = 3;        ///< mode C radius: max over descendants this many levels down (1 = children)
  int group_triangles = 512;     ///< refit-group size (>= leaf_size): see the file comment
};

/// Static (per-topology) node record, 64 bytes.
struct SphereNode {
  std::int32_t right = -1;       ///< internal: right child index; leaf: -1
  std::int32_t leaf = -1;        ///< leaf: index into the leaf tables; internal: -1
  std::int32_t anchor[3] = {-1, -1, -1};  ///< anchor vertex ids (a, b, c); -1 when unanchored
  std::int32_t depth = 0;
  double alpha = 0, beta = 0, gamma = 0;  ///< centre coefficients in the anchor frame
  double rho_I = 0;              ///< r0 / L0 (exact build radius ratio)
  double rho_C = 0;              ///< r0^C / L0 (certified build radius ratio)
  [[nodiscard]] bool is_leaf() const { return right < 0; }
  [[nodiscard]] bool anchored() const { return anchor[0] >= 0; }
};

/// A sphere (centre, radius) in metres.
struct Sphere {
  double c[3];
  double r;
};

/// Leaf slab: every vertex v of the leaf satisfies lo <= n . (v - c) <= hi, with c the leaf sphere
/// centre and n the unit mean normal of the leaf (n = 0 when undefined). The segment's distance to
/// the slab is a second, exact lower bound that is much tighter than the sphere for flat patches.
/// Nodes inside refit groups (mode C) have one too, along their anchor triangle's normal and
/// about their sphere centre (fewer node visits: docs/proximity.md); n = 0 (neutral,
/// the bound is 0) for every other node.
struct LeafSlab {
  double n[3];
  double lo, hi;
};

/// The static hierarchy of one mesh topology.
struct SphereTopology {
  SphereTreeConfig config;
  std::vector<Tri> triangles;            ///< the mesh's triangles (original order and ids)
  std::size_t num_vertices = 0;
  std::vector<SphereNode> nodes;         ///< depth-first
  /// The part of `nodes` a mode-C/R traversal reads (8 bytes instead of 64 per visit).
  struct Link {
    std::int32_t right, leaf;
    [[nodiscard]] bool is_leaf() const { return right < 0; }
  };
  std::vector<Link> links;
  std::vector<std::int32_t> leaf_node;   ///< leaf index -> node index
  std::vector<std::int32_t> leaf_first;  ///< leaf index -> first slot in `tri_order` (size leaves + 1)
  std::vector<std::int32_t> tri_order;   ///< leaf-contiguous triangle ids
  std::vector<std::int32_t> leaf_vert_first;  ///< CSR: leaf -> first in `leaf_verts` (size leaves + 1)
  std::vector<std::int32_t> leaf_verts;  ///< distinct vertices of each leaf
  std::vector<std::int32_t> leaf_lane_verts;  ///< [24 leaf + 3 lane + k]: vertex k of lane `lane` (pads = lane 0)
  std::vector<std::int32_t> unanchored;  ///< internal nodes without anchors, in decreasing index order
  /// CSR, per node: the descendants the mode-C radius of an upper node takes the max over
  /// (`certify_depth` levels down, or leaves / group roots), padded to a multiple of 4 with repeats
  /// (empty for leaves and for nodes at or below a group root, whose radii are exact).
  std::vector<std::int32_t> cert_first;  ///< size nodes + 1
  std::vector<std::int32_t> cert_ids;
  /// Refit groups (file comment). A group owns the node range [root, node_end) and the leaf range
  /// [leaf_begin, leaf_end); `vert_first`/`verts` (CSR over groups) hold its distinct vertices padded
  /// to a multiple of 4 with repeats of its first vertex (`vert_count` = the real count).
  struct Group {
    std::int32_t root, node_end, leaf_begin, leaf_end, vert_count;
  };
  std::vector<Group> groups;
  std::vector<std::int32_t> node_group;  ///< per node: its group when at or below a group root, else -1
  std::vector<std::int32_t> group_vert_first;  ///< size groups + 1
  std::vector<std::int32_t> group_verts;
  std::vector<std::int32_t> upper;       ///< internal nodes above the group roots, decreasing index
  int max_depth = 0;

  [[nodiscard]] std::size_t num_leaves() const { return leaf_node.size(); }
  [[nodiscard]] bool empty() const { return nodes.empty(); }
};

/// Builds the hierarchy from the given pose (median split, then anchors bottom-up). Triangle
/// indices must be in range (throws std::invalid_argument otherwise). An empty triangle list gives
/// an empty topology. O(m log m).
[[nodiscard]] std::shared_ptr<const SphereTopology> build_sphere_topology(
    const std::vector<Vec3>& vertices, const std::vector<Tri>& triangles, const SphereTreeConfig& config);

/// Implicit sphere of an anchored node at the given positions (anchor frame above). Returns false and
/// leaves `out` untouched when the anchor triangle is degenerate (|m| < degenerate_area L^2).
bool implicit_sphere(const SphereNode& node, const Vec3* positions, double stretch_factor,
                     double degenerate_area, Sphere& out);

/// Exact leaf sphere: mean of the leaf's lane vertices (similarity-covariant), radius to the farthest.
Sphere leaf_sphere(const SphereTopology& topo, std::size_t leaf, const Vec3* positions);

/// Statistics of a refit.
struct RefitStats {
  double max_kappa = 0.0;        ///< mode C: max kappa^C = r / (rho_C L) over anchored nodes; else 0
  std::size_t degenerate = 0;    ///< anchored nodes whose anchor triangle is degenerate now
  std::size_t flagged = 0;       ///< nodes whose certified radius exceeds the implicit one (monitor)
};

/// The eager refit: recomputes per-frame spheres into `spheres` (size = nodes) for the given mode:
///  - Certified/Refit: every node; returns kappa and monitor counts over every anchored node;
///  - Implicit: leaves and unanchored internal nodes only (the rest is evaluated in the query).
/// When `blocks` / `slabs` are non-null (size = leaves), the leaf-contiguous float copies of the
/// leaf triangles (relative to the leaf centre) and the leaf slabs are refreshed too; `node_slabs`
/// (size = nodes) gets the slabs of the mode-C nodes inside groups (neutral, n = 0, elsewhere).
/// Equals `refit_upper` followed by `complete_group` for every group.
RefitStats refit_spheres(const SphereTopology& topo, const Vec3* positions, SphereMode mode,
                         std::vector<Sphere>& spheres, std::vector<TriBlock8>* blocks = nullptr,
                         std::vector<LeafSlab>* slabs = nullptr, std::vector<LeafSlab>* node_slabs = nullptr);

/// The per-frame part of the lazy refit (what `ProximityModel::update` runs): the spheres of the
/// group roots and of every node above them (Certified/Refit), or of every leaf and unanchored
/// node (Implicit). Spheres inside groups are left as they were. O(distinct vertices of the groups
/// + internal nodes above them).
RefitStats refit_upper(const SphereTopology& topo, const Vec3* positions, SphereMode mode,
                       std::vector<Sphere>& spheres);

/// Completes group `g` after `refit_upper` with the same positions and mode: the spheres of the
/// nodes strictly inside it (Certified/Refit; mode C: anchor centre and the exact radius to the
/// farthest vertex of the node's subtree, so
/// every node still contains its subtree and r^C > r^I whenever the implicit sphere misses a
/// vertex), and the float copies and slabs of its leaves (all modes). Writes only the entries of
/// group g (`spheres` inside it, `blocks`/`slabs` of its leaves: sized by the caller), so groups
/// can be completed concurrently by different threads.
/// `stats` (optional): adds the mode-C kappa, monitor and degenerate counts of the group's inside
/// nodes (the eager refit reports every node this way; the lazy path's update reports the group
/// roots and the nodes above them only).
void complete_group(const SphereTopology& topo, const Vec3* positions, SphereMode mode, std::size_t g,
                    Sphere* spheres, TriBlock8* blocks, LeafSlab* slabs, RefitStats* stats = nullptr,
                    LeafSlab* node_slabs = nullptr);

/// One entry of `complete_group` at a time (what `Snapshot` completes on demand); the results are
/// bit for bit those of `complete_group`.
///  - `complete_leaf`: leaf `leaf`'s float copy and slab (either may be null); returns its sphere.
///  - `exact_inside_sphere`, mode C, internal node i inside a group: when i is anchored and its
///    anchor triangle is not degenerate, sets `out` to the anchor-centred sphere reaching its
///    farthest subtree vertex and `slab` (optional) to the node's slab along the anchor
///    triangle's unit normal (every subtree vertex v has lo <= n.(v - c) <= hi), and returns true
///    (adding kappa and the monitor count to `stats`); otherwise returns false (a degenerate node
///    counted, `slab` neutral: n = 0) and the node's sphere is the `merge_spheres` of its
///    children's, as in mode R.
Sphere complete_leaf(const SphereTopology& topo, const Vec3* positions, std::size_t leaf, TriBlock8* block,
                     LeafSlab* slab);
bool exact_inside_sphere(const SphereTopology& topo, const Vec3* positions, int i, Sphere& out, LeafSlab* slab,
                         RefitStats* stats);
/// The smallest sphere containing both (the plain refit rule).
Sphere merge_spheres(const Sphere& a, const Sphere& b);

}  // namespace frdac::proximity
