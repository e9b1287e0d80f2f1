#pragma once
/// @file trajectory.hpp
/// Reference trajectories Ref1 / Ref2 (paper Sec. III-D1; docs/sim.md, "Reference trajectories").
///
/// Recipe: emulate the "manually selected N_raw vertices on different anatomical regions":
/// an ideal ring is laid over the tissue as seen from `view_direction` (the camera/robot side);
/// for each of N_raw angles the mesh vertex facing the viewer whose projection is closest to the
/// (jittered) ring point is picked. The picked vertices must cover at least `min_regions` distinct
/// region labels. A circle is fitted exactly as circle-fitting-3d does (circle_fit.hpp), its normal
/// is oriented away from the tissue (along the mean outward normal of the picked vertices), and
/// N_full = 72 points are sampled at th_k = 2 pi k / 72, offset by d_n along that normal.
/// Everything is in the model frame (= world frame W of the phantom at rest); the pipeline re-maps
/// the points with the registration every iteration. Deterministic for a seed.

#include <cstdint>
#include <string>
#include <vector>

#include "frdac/core/types.hpp"
#include "frdac/sim/circle_fit.hpp"

namespace frdac::sim {

struct TrajectoryConfig {
  Vec3 ring_centre = Vec3(0.005, 0.0, 0.045);  ///< ideal ring centre (model frame) [m]; depth along the view is ignored
  Vec3 view_direction = Vec3::UnitY();         ///< from the viewer towards the tissue (camera looks +y)
  Vec3 ring_reference = Vec3::UnitZ();         ///< in-plane direction of ring angle 0
  double ring_radius = 0.035;                  ///< [m]
  int n_raw = 12;                              ///< selected vertices (the paper does not give N_raw) [A]
  double selection_jitter = 0.0015;            ///< [m] in-plane Gaussian jitter of the ring points ("manual" picking)
  double max_facing_angle_deg = 60.0;          ///< only vertices whose normal is within this of -view
  double offset = 0.010;                       ///< d_n [m] (Ref1 10 mm, Ref2 20 mm)
  int n_full = 72;                             ///< sampled points
  bool repeat_first = false;                   ///< linspace(0, 2 pi, n) sampling (last = first)
  int min_regions = 3;                         ///< distinct region labels required among the picks
  double min_clearance = 0.002;                ///< [m] every point must be outside the tissue by at least this
  int max_attempts = 24;                       ///< re-picks (new jitter, ring radius +-10 %, +-20 %, ...) before giving up
  std::uint64_t seed = 1;

  /// Ref1 (static experiments): d_n = 10 mm, 20 mm ring over the ascending aorta and the arch
  /// (fitted radius 15 mm), placed so that every point is >= 7.5 mm (0.75 d_n) outside the tissue:
  /// a tool held at d_safe can come within epsilon (8 mm) of every target. (A ring over the
  /// abdominal aorta comes within 3 mm of the tissue; a scan of ring centres and radii found none
  /// there that clears 0.75 d_n. docs/sim.md, "Reference trajectories".)
  [[nodiscard]] static TrajectoryConfig ref1();
  /// Ref2 (dynamic experiments): d_n = 20 mm, 30 mm ring over the arch and its branches, where the
  /// respiratory weights are largest (mean weight of the picks 0.91), placed so that every point is
  /// >= 15 mm (0.75 d_n) outside the tissue at rest: the tool held at the engagement distance can
  /// then come within epsilon (15 mm) of every target. (A 45 mm ring over AA / arch / DTA fits a
  /// plane oblique to the arch, so some points come within 3-6 mm of the tissue and those targets
  /// are unreachable from the engagement distance; a scan of ring centres and radii chose this one,
  /// see docs/sim.md, "Reference trajectories".)
  [[nodiscard]] static TrajectoryConfig ref2();
};

struct ReferenceTrajectory {
  enum class Status { Ok, BadConfig, NoCandidates, TooFewRegions, FitFailed, TooCloseToTissue };
  Status status = Status::BadConfig;
  std::string reason;
  std::vector<Vec3> points_model;              ///< N_full points [m]
  CircleFit3 circle;                           ///< fitted circle, normal oriented away from the tissue
  double offset = 0.0;                         ///< d_n [m]
  std::vector<std::size_t> raw_vertices;       ///< picked vertex indices
  std::vector<Vec3> raw_points;                ///< their positions [m]
  std::vector<std::uint8_t> raw_labels;        ///< their region labels (255 if the mesh has none)
  std::size_t regions = 0;                     ///< distinct labels among the picks
  int attempts = 0;                            ///< picks tried until the clearance held (1 = first)
  double ring_radius = 0.0;                    ///< ideal ring radius of the accepted attempt [m]
  double min_signed_distance = 0.0;            ///< [m] min signed distance of the points to the tissue (> 0 outside)
  [[nodiscard]] bool ok() const { return status == Status::Ok; }
};
[[nodiscard]] const char* to_string(ReferenceTrajectory::Status s);

/// Builds a reference trajectory on `mesh_model` (uses its vertex normals, or area-weighted ones
/// if absent, and its labels). Like a person checking the result in a viewer, it rejects a circle
/// that enters the tissue or comes closer than `min_clearance` and re-picks deterministically
/// (attempt a uses seed derive_seed(seed, a) and the ring radius scaled by 1, 0.9, 1.1, 0.8, 1.2, ...).
[[nodiscard]] ReferenceTrajectory make_reference_trajectory(const TriangleMesh& mesh_model, const TrajectoryConfig& config);

/// Distances from points to a mesh surface (exact closest points, brute force with box culling).
/// The sign is that of (p - q) . n(q), n interpolated from the vertex normals at the closest point q:
/// positive outside an outward-oriented mesh (reliable for smooth meshes, points not on the surface).
struct SurfaceDistance {
  double min = 0.0, mean = 0.0, max = 0.0;     ///< unsigned [m]
  double min_signed = 0.0;                     ///< [m] (< 0: some point is inside)
  std::size_t inside = 0;                      ///< points with negative signed distance
  std::vector<double> per_point;               ///< unsigned [m]
  std::vector<double> signed_per_point;        ///< [m]
};
[[nodiscard]] SurfaceDistance surface_distance(const std::vector<Vec3>& points, const TriangleMesh& mesh);

}  // namespace frdac::sim
