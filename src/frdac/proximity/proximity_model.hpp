#pragma once
/// @file proximity_model.hpp
/// The tissue model the DIBS query reads: a sphere hierarchy plus the current vertex positions,
/// published as immutable, versioned snapshots through a double buffer (test D12, docs/proximity.md "Tests").
///
/// Threading contract:
///  - any number of query threads call `acquire()` (through `CapsuleQuery`); readers take no lock,
///    they pin the current slot with an atomic counter and retry only if a swap happened between
///    reading the slot index and pinning it;
///  - one writer at a time calls `update()` / `update_pose()` / `rebuild()` (they serialise on a
///    writer mutex);
///    the writer fills the slot that is not published, waits until no reader still pins it, and
///    publishes it with one atomic store. A query therefore always sees one consistent mesh
///    (positions, spheres, leaf copies and topology of the same version).
///
/// Validation at the boundary: `update()` rejects a wrong vertex count, any non-finite coordinate
/// or one beyond +-kMaxCoordinate with a status and keeps the previous snapshot. Degenerate
/// triangles are accepted (the kernels handle them). Units: metres.
///
/// Geometric range: vertices, pose translations and capsules within +-kMaxCoordinate (100 m), pose
/// scales within [kMinPoseScale, kMaxPoseScale] (1e-3, 1e3). Why: the kernels square distances
/// (in float in the prefilter), so far beyond this they overflow or lose every digit and would
/// answer "nothing in range" for a triangle 1 m away; outside input is refused, never answered.
///
/// Two ways to follow the tissue:
///  - `update(vertices)`: any deformation; the mode's per-frame refit runs (`refit_upper`: the group
///    roots and the nodes above them, O(m) in the vertices read once; the rest is completed lazily,
///    entry by entry, by the queries that need it, see Snapshot and docs/proximity.md);
///  - `update_pose(T)`: the mesh is a similarity image x -> s R x + t of the *base* positions (those of
///    the last `update()`, the build or a `rebuild()`). This is DIBS's deformation invariance used
///    literally: spheres, slabs and the leaf copies are unchanged, the query maps the capsule into the
///    base frame (segment by T^-1, radius by 1/s), and maps distances (times s) and witnesses back.
///    Exact to rounding, O(1) per update (the first pose after a refit copies the base positions into
///    the second buffer and reruns the per-frame refit there once). This is what the pipeline uses while the registration is a similarity.

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "frdac/core/transforms.hpp"
#include "frdac/core/types.hpp"
#include "frdac/proximity/segment_triangle.hpp"
#include "frdac/proximity/sphere_tree.hpp"

namespace frdac::proximity {

struct ModelConfig {
  SphereTreeConfig tree;                    ///< stretch factor, leaf size, anchor guards
  SphereMode mode = SphereMode::Certified;  ///< how spheres follow the deformation
  bool monitor_implicit = false;            ///< mode I: also run the mode-C pass to count violations
  /// Temporal coherence of the lazy entries: `update()` completes, before publishing, the entries
  /// the queries used in the version it replaces (the tool is still there), in up to this many
  /// refit groups, so the first query of a frame does not pay for them. 0 = everything on demand.
  int carry_over_groups = 256;
};

/// The accepted geometric range (see the file comment). A surgical scene spans < 2 m; a mesh in mm
/// read as metres (~1e2-1e3) is refused with a hint instead of being answered with lost precision.
inline constexpr double kMaxCoordinate = 100.0;  ///< [m] per coordinate
inline constexpr double kMinPoseScale = 1e-3;
inline constexpr double kMaxPoseScale = 1e3;

enum class UpdateStatus : std::uint8_t {
  Ok,
  WrongVertexCount,   ///< vertex count differs from the topology's; previous snapshot kept
  NonFiniteVertex,    ///< NaN/inf coordinate; previous snapshot kept
  VertexOutOfRange,   ///< a coordinate beyond +-kMaxCoordinate; previous snapshot kept
  InvalidPose,        ///< update_pose: non-finite, scale outside [kMinPoseScale, kMaxPoseScale],
                      ///< |t| beyond kMaxCoordinate, or R not a rotation; previous kept
};

[[nodiscard]] std::string to_string(UpdateStatus s);

/// Outcome of one model update.
struct UpdateResult {
  UpdateStatus status = UpdateStatus::Ok;
  std::uint64_t version = 0;     ///< version now published (unchanged on failure)
  /// mode C: largest certified stretch ratio kappa^C over the group roots, the nodes above them
  /// and the nodes this update's carry-over completed (every node in mode I's monitor)
  double max_kappa = 0.0;
  std::size_t degenerate = 0;    ///< anchored nodes with a degenerate anchor triangle (same nodes)
  std::size_t flagged = 0;       ///< nodes whose implicit sphere may miss a vertex (monitor)
  /// mode C: the same two statistics over the nodes inside groups that queries completed in the
  /// version published before this one (one frame late; a node no query needed is not covered,
  /// and its sphere is exact whatever its stretch). update_pose reports them for the current
  /// version's nodes completed so far.
  double queried_max_kappa = 0.0;
  std::size_t queried_degenerate = 0;
  /// mode C: max_kappa or queried_max_kappa > s, or degenerate nodes (docs/proximity.md, rebuild
  /// policy); mode I: also a monitor flag
  bool rebuild_recommended = false;
  std::string reason;            ///< one line when status != Ok
};

/// What a query needs of one leaf: its sphere, float copy and slab (either the snapshot's own
/// entries or, when another reader is completing them right now, the caller's scratch copy).
struct LeafView {
  const Sphere* sphere;
  const TriBlock8* block;
  const LeafSlab* slab;
};
/// What a query needs of one internal node: its sphere and slab (neutral, n = 0, outside groups).
struct NodeView {
  const Sphere* sphere;
  const LeafSlab* slab;
};
struct NodeScratch {
  Sphere sphere;
  LeafSlab slab;
};
/// Caller-provided storage for an entry computed privately (never touched on the fast path).
struct LeafScratch {
  Sphere sphere;
  TriBlock8 block;
  LeafSlab slab;
};

/// One model version. Obtained through `ProximityModel::acquire()`.
///
/// What `update()` publishes is immutable: positions, topology, pose and the spheres of the group
/// roots and of the nodes above them (sphere_tree.hpp, "Refit groups"). The other per-frame
/// entries, each leaf's float copy and slab and, in modes C and R, the sphere (mode C: and slab) of
/// each node strictly inside a group (and the sphere of each leaf that is not a group root), are *lazy*: completed once per
/// version by the first query that needs that entry. The lazy entries are exactly those of the
/// eager refit (`complete_group`), bit for bit.
///
/// Each lazy entry has an atomic one-byte stamp: (epoch << 2) | code, where `epoch` changes whenever the
/// slot's geometry does (so no per-frame reset of the stamps) and code 0 = being completed by one
/// reader, 1 = complete and used by a query, 2 = completed by `update()` from the previous
/// version's used entries and not used yet; any other epoch = not yet. The reader that moves a
/// stamp to "being completed" writes the entry and then publishes it (release); a reader that
/// finds an entry being completed computes it privately into its scratch and does not wait. An
/// entry's parent is expanded before the entry is read, so a query needs only the entries along
/// its own path (measured in docs/proximity.md, "The per-frame update").
struct Snapshot {
  std::shared_ptr<const SphereTopology> topology;
  std::vector<Vec3> positions;          ///< base vertices [m]; the current mesh is `pose` applied to them
  mutable std::vector<Sphere> spheres;  ///< per-node spheres of this version (see SphereMode)
  mutable std::vector<TriBlock8> blocks;  ///< leaf-contiguous float copies of the leaf triangles
  mutable std::vector<LeafSlab> slabs;  ///< per-leaf normal slabs (second lower bound)
  mutable std::vector<LeafSlab> node_slabs;  ///< per node: mode-C inside-group slabs, neutral elsewhere
  using Stamp = std::uint8_t;           ///< one byte per node: the stamps add ~1 % to the bytes a query reads
  mutable std::vector<std::atomic<Stamp>> stamps;  ///< per node, see above (internal: sphere; leaf: all three)
  mutable std::vector<std::atomic<std::uint8_t>> group_used;  ///< per refit group: a query used a lazy entry in it
  Stamp epoch = 1;                      ///< lazy epoch of this slot's geometry, 1..63 (stamps zeroed on wrap)
  /// mode C: max kappa^C (the bits of a non-negative double, which order as the doubles do) and
  /// the degenerate count over the inside nodes completed by queries (not by update)
  mutable std::atomic<std::uint64_t> queried_kappa_bits{0};
  mutable std::atomic<std::uint32_t> queried_degenerate{0};
  SphereMode mode = SphereMode::Certified;
  std::uint64_t version = 0;
  double max_kappa = 0.0;
  Similarity3 pose;                     ///< current mesh = pose(base); identity after update()/rebuild()
  bool posed = false;                   ///< pose differs from the identity (queries map through it)
  std::uint64_t geometry_id = 0;        ///< which base geometry the slot holds (private bookkeeping)

  enum class Entry : std::uint8_t { NotYet, Busy, Used, Carried };
  /// The stamp of this epoch with the given code (0 busy, 1 used, 2 carried).
  [[nodiscard]] Stamp stamp_of(unsigned code) const { return static_cast<Stamp>((unsigned{epoch} << 2) | code); }
  [[nodiscard]] Entry entry_state(int node) const;  ///< for tests and diagnostics
  /// Node j's per-frame data are lazy (see above).
  [[nodiscard]] bool lazy(int j) const {
    const SphereTopology& t = *topology;
    const int g = t.node_group[j];
    return g >= 0 && (t.nodes[j].is_leaf() || (mode != SphereMode::Implicit && t.groups[g].root != j));
  }
  /// Sphere and slab of internal node j, completing them when they are lazy and not yet complete
  /// (lock-free, never waits, never throws): the snapshot's entries or the scratch. `completed`
  /// (optional) counts the entries this call completed.
  [[nodiscard]] NodeView node(int j, NodeScratch& scratch, std::uint32_t* completed = nullptr) const {
    if (stamps[j].load(std::memory_order_acquire) == stamp_of(1)) return {&spheres[j], &node_slabs[j]};
    return node_slow(j, scratch, completed);
  }
  /// Sphere, float copy and slab of leaf node j, completed likewise.
  [[nodiscard]] LeafView leaf(int j, LeafScratch& scratch, std::uint32_t* completed = nullptr) const {
    if (stamps[j].load(std::memory_order_acquire) == stamp_of(1)) {
      const int l = topology->links[j].leaf;
      return {&spheres[j], &blocks[l], &slabs[l]};
    }
    return leaf_slow(j, scratch, completed);
  }

  [[nodiscard]] NodeView node_slow(int j, NodeScratch& scratch, std::uint32_t* completed) const;
  [[nodiscard]] LeafView leaf_slow(int j, LeafScratch& scratch, std::uint32_t* completed) const;
  /// Writer side (`update()`, unpublished slot, no readers): completes lazy entry j with code 2,
  /// adding its statistics to `stats`.
  void carry_entry(int j, RefitStats& stats);
};

class ProximityModel;

/// RAII pin of one snapshot; the snapshot cannot be overwritten while a guard holds it.
class SnapshotGuard {
 public:
  SnapshotGuard() = default;
  SnapshotGuard(const SnapshotGuard&) = delete;
  SnapshotGuard& operator=(const SnapshotGuard&) = delete;
  SnapshotGuard(SnapshotGuard&& o) noexcept : snap_(o.snap_), pin_(o.pin_) { o.snap_ = nullptr; o.pin_ = nullptr; }
  ~SnapshotGuard() { if (pin_) pin_->fetch_sub(1, std::memory_order_seq_cst); }
  [[nodiscard]] const Snapshot* operator->() const { return snap_; }
  [[nodiscard]] const Snapshot& operator*() const { return *snap_; }
  [[nodiscard]] const Snapshot* get() const { return snap_; }

 private:
  friend class ProximityModel;
  SnapshotGuard(const Snapshot* s, std::atomic<int>* pin) : snap_(s), pin_(pin) {}
  const Snapshot* snap_ = nullptr;
  std::atomic<int>* pin_ = nullptr;
};

/// Deforming tissue mesh prepared for DIBS queries (build once per topology, update per frame).
class ProximityModel {
 public:
  /// Builds the hierarchy at the given pose. Throws std::invalid_argument for out-of-range indices,
  /// a bad config, or non-finite vertices (start-up validation). An empty mesh is allowed: queries
  /// then return QueryStatus::EmptyModel.
  explicit ProximityModel(const TriangleMesh& mesh, const ModelConfig& config = {});

  /// Publishes new vertex positions (same count and order as the build mesh): refit per the mode,
  /// then an atomic swap. On invalid input returns the status and keeps the previous snapshot.
  UpdateResult update(const std::vector<Vec3>& vertices);
  /// The same with the new positions as the base and `T_current_base` as the pose, in one publish
  /// (no query ever sees the base without its pose). Pose rules as in update_pose.
  UpdateResult update(const std::vector<Vec3>& base_vertices, const Similarity3& T_current_base);

  /// Publishes "current mesh = T_current_base * base" (see the file comment). `T.R` must be a
  /// rotation (orthonormal to 1e-6, det +1) and `T.s` > 0 and finite; otherwise InvalidPose and the
  /// previous snapshot stays. The pose replaces the previous pose (it is not composed with it).
  UpdateResult update_pose(const Similarity3& T_current_base);

  /// Rebuilds the topology from the current base positions (the build, run again) and publishes it with
  /// the current pose. Safe to call from a background thread while queries run; after it every
  /// kappa is 1.
  UpdateResult rebuild();

  /// Pins and returns the current snapshot (lock-free).
  [[nodiscard]] SnapshotGuard acquire() const;

  [[nodiscard]] const ModelConfig& config() const { return config_; }
  [[nodiscard]] std::uint64_t version() const;

 private:
  struct Slot {
    Snapshot snap;
    mutable std::atomic<int> readers{0};
  };
  /// Fills the unpublished slot and publishes it. `refit_done`: the slot's spheres already hold
  /// `refit_upper` of its positions (update() runs it on the caller's array), with these stats.
  void fill_and_publish(std::shared_ptr<const SphereTopology> topo, const std::vector<Vec3>* vertices,
                        UpdateResult& res, const Similarity3& pose = Similarity3::identity(),
                        const RefitStats* refit_done = nullptr);

  ModelConfig config_;
  Slot slots_[2];
  std::atomic<int> current_{0};
  std::mutex writer_;
  std::uint64_t next_version_ = 1;
  std::uint64_t next_geometry_ = 1;
};

}  // namespace frdac::proximity
