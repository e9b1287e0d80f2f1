#pragma once
/// @file capsule_query.hpp
/// DIBS proximity query: tool capsule(s) against the deforming tissue mesh (docs/proximity.md, "Query").
///
/// Contract (all lengths in metres, all points in the model's frame):
///  - Tool: one or more capsules {axis segment [p0, p1], radius R >= 0}; a zero-length segment is a
///    sphere. The paper's cylindrical CTG is modelled by its capsule (conservative near the caps).
///  - d_axis = min over the capsules k and all triangles of the exact segment-triangle distance,
///    *minus nothing*; clearance d_min = min_k (d_axis,k - R_k): the distance from the tool surface
///    to the tissue, negative when the capsule overlaps the surface. The minimising capsule is
///    `segment`; ties resolve to the first capsule, then the first triangle found.
///  - p_axis on the axis segment (parameter `segment_param` in [0, 1]), p_tissue on triangle
///    `triangle` with barycentrics (u, v, w) >= 0, sum 1; |p_axis - p_tissue| = d_axis;
///    p_tool = p_axis + R direction (the paper's <P*_tool, P*_tissue>).
///  - direction: unit vector tool -> anatomy, (p_tissue - p_axis) / d_axis when d_axis > 0.
///    When the axis touches or crosses the surface (d_axis == 0, flag kIntersect): the previous
///    valid direction kept by this query object; else the triangle normal n oriented so that
///    n . (p_tissue - x_prev) > 0, x_prev = the previous p_axis of this object; else the inward
///    normal -n of the counter-clockwise triangle (the mesh is outward-oriented).
///  - v_pen: unit, = direction when `v_pen_points_to == Tissue` (Algorithm 1, tool -> tissue), or
///    -direction when `Tool` (Eq. (3), tissue -> tool). The controller picks the convention.
///  - Cut-off: with `max_clearance` finite, the search is limited to d_min < max_clearance; when no
///    triangle qualifies the status is NoneInRange (iff the brute-force d_min >= max_clearance) and
///    the geometric fields are not meaningful. Otherwise the result equals the unbounded query.
///  - Warm start: the previous tick's triangle seeds the bound; the result is identical with and
///    without it (same minimum distance; the witness may differ only among exact ties).
///  - Exactness: node bounds are conservative spheres (mode C always; mode I while kappa <= s);
///    leaves are filtered in float with a relative margin and every candidate is decided by the
///    exact double-precision kernel, so d_axis equals brute force to rounding.
///  - No allocation, no lock, no wait, no exception on the query path; non-finite or
///    negative-radius input returns InvalidInput with d_min = +inf, never NaN.
///  - The first query of a snapshot that needs a lazy entry (a leaf's float copy and slab, a
///    sphere and slab inside a refit group) completes it in the snapshot (proximity_model.hpp,
///    Snapshot): once per entry and version, usually already done by the update's
///    carry-over; an entry another reader is completing is computed privately, never waited for.

#include <cstdint>
#include <limits>
#include <span>

#include "frdac/core/types.hpp"
#include "frdac/proximity/proximity_model.hpp"

namespace frdac::proximity {

/// A tool piece: axis segment and radius [m].
struct Capsule {
  Vec3 p0 = Vec3::Zero();
  Vec3 p1 = Vec3::Zero();
  double radius = 0.0;
};

enum class VPenPointsTo : std::uint8_t { Tissue, Tool };

struct QueryOptions {
  double max_clearance = std::numeric_limits<double>::infinity();  ///< cut-off on d_min [m]
  bool warm_start = true;           ///< seed the bound with the previous tick's triangle
  VPenPointsTo v_pen_points_to = VPenPointsTo::Tissue;
};

enum class QueryStatus : std::uint8_t {
  Ok,
  NoneInRange,   ///< no triangle with d_min < max_clearance
  EmptyModel,    ///< the model has no triangles
  InvalidInput,  ///< non-finite point or radius, beyond +-kMaxCoordinate, or no capsule
};

/// Flag bits of ProximityResult::flags.
enum QueryFlag : std::uint32_t {
  kNoneInRange = 1u << 0,
  kIntersect = 1u << 1,       ///< d_axis == 0: the axis touches or crosses the surface
  kOverlap = 1u << 2,         ///< d_min < 0: the capsule overlaps the surface
  kWarmStartHit = 1u << 3,    ///< the warm-start triangle was the final answer
  kFallbackNormal = 1u << 4,  ///< direction came from a fallback (see contract)
};

struct ProximityResult {
  QueryStatus status = QueryStatus::EmptyModel;
  std::uint32_t flags = 0;
  double d_min = std::numeric_limits<double>::infinity();   ///< clearance tool surface -> tissue [m]
  double d_axis = std::numeric_limits<double>::infinity();  ///< axis segment -> tissue [m]
  Vec3 p_tool = Vec3::Zero();      ///< closest point on the tool surface
  Vec3 p_tissue = Vec3::Zero();    ///< closest point on the tissue
  Vec3 p_axis = Vec3::Zero();      ///< closest point on the tool axis
  Vec3 direction = Vec3::Zero();   ///< unit, tool -> anatomy
  Vec3 v_pen = Vec3::Zero();       ///< unit, per QueryOptions::v_pen_points_to
  Vec3 barycentric = Vec3::Zero(); ///< of p_tissue on `triangle`
  std::int32_t triangle = -1;      ///< original triangle id
  std::int32_t segment = -1;       ///< index of the minimising capsule
  double segment_param = 0.0;      ///< p_axis = p0 + t (p1 - p0)
  std::uint64_t snapshot_version = 0;
  std::uint32_t nodes_visited = 0;
  std::uint32_t leaves_visited = 0;
  std::uint32_t exact_tests = 0;   ///< exact double segment-triangle evaluations
  std::uint32_t entries_completed = 0;  ///< lazy snapshot entries this query completed (Snapshot)
};

/// Reusable query object: holds the warm-start state and a fixed traversal stack. Not thread-safe
/// itself (one per query thread); many objects may query one model concurrently.
class CapsuleQuery {
 public:
  CapsuleQuery() = default;

  /// Queries the current snapshot of `model` with one or more capsules (shared bound).
  ProximityResult query(const ProximityModel& model, std::span<const Capsule> capsules,
                        const QueryOptions& options = {});
  ProximityResult query(const ProximityModel& model, const Capsule& capsule, const QueryOptions& options = {}) {
    return query(model, std::span<const Capsule>(&capsule, 1), options);
  }
  /// Same, on a snapshot the caller already pinned.
  ProximityResult query(const Snapshot& snapshot, std::span<const Capsule> capsules,
                        const QueryOptions& options = {});

  /// Forgets the warm-start triangle and the previous direction.
  void reset();

 private:
  std::int32_t warm_triangle_ = -1;
  bool have_direction_ = false;
  Vec3 last_direction_ = Vec3::Zero();
  bool have_prev_axis_ = false;
  Vec3 prev_axis_ = Vec3::Zero();
};

/// Reference: exhaustive exact query over every triangle (same contract, no cut-off/warm start).
ProximityResult brute_force_query(const std::vector<Vec3>& vertices, const std::vector<Tri>& triangles,
                                  std::span<const Capsule> capsules);

}  // namespace frdac::proximity
