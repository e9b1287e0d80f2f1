#pragma once
/// @file measure.hpp
/// The paper's deformation measurement (Sec. III-E; docs/phantom.md), reconstructed [A]:
/// a camera captures the pulsating surface at `rate` (10 Hz) for `duration`; for each frame k,
///   D(t_k) = mean over the observed points at t_k of the nearest-neighbour distance to the
///            observed points of the reference (rest, s = 0) surface,
/// and the magnitude is M = max_k D(t_k) - min_k D(t_k).
///
/// Observation: until the simulated depth camera is plugged in (`MeasureConfig::observe`), the
/// observed points are the mesh vertices visible from a pinhole camera `camera_distance` in
/// front of the phantom's anterior face, looking along `view_direction` (+y: the camera is on
/// the anterior, -y, side): a vertex is visible when its normal faces the camera and it is not
/// behind the z-buffer of the rasterised triangles (within `depth_tolerance`). The camera pose is
/// fixed from the rest mesh's bounding box. No noise: this is the geometric magnitude.
///
/// Frames with the same displacement scale (the same phase) give the same D and are computed
/// once (scales are quantised to 0.1 nm).

#include <functional>
#include <vector>

#include "frdac/core/types.hpp"
#include "frdac/phantom/deformation.hpp"

namespace frdac::phantom {

struct MeasureConfig {
  double rate = 10.0;             ///< [Hz] camera frame rate
  double duration = 10.0;         ///< [s] capture window (frames at start + k / rate, k < rate * duration)
  double start = 0.0;             ///< [s] time of the first frame
  Vec3 view_direction{0.0, 1.0, 0.0};  ///< camera optical axis in the mesh frame (+y: anterior view)
  double camera_distance = 0.55;  ///< [m] from the near face of the rest bounding box
  double pixel_size = 0.0005;     ///< [m] pixel footprint at camera_distance
  double depth_tolerance = 0.001; ///< [m] z-buffer tolerance of the visibility test
  /// Optional observation model (e.g. the simulated depth camera): returns the observed points of
  /// a mesh. Empty = the built-in visible-vertex model above.
  std::function<std::vector<Vec3>(const TriangleMesh& mesh)> observe;
};

struct DeformationMeasurement {
  double range = 0.0;               ///< [m] M = max_k D - min_k D over the sampled frames
  double true_peak_to_peak = 0.0;   ///< [m] the same measure over continuous time (D at the scale extremes)
  double min_mean = 0.0, max_mean = 0.0;  ///< [m] min_k D, max_k D
  double max_displacement = 0.0;    ///< [m] largest |vertex displacement| over the frames
  std::size_t frames = 0;
  std::size_t distinct_states = 0;  ///< distinct displacement scales evaluated
  std::size_t reference_points = 0; ///< observed points of the rest surface
  std::vector<double> series;       ///< [m] D(t_k) per frame
};

/// Measures the deformation range of a deforming mesh. Throws std::invalid_argument for a bad
/// config (rate, duration <= 0, or an empty reference observation).
[[nodiscard]] DeformationMeasurement measure_deformation_range(const Deformation& deformation,
                                                               const MeasureConfig& config = {});

/// The built-in observation: vertices of `mesh` visible from the camera of `config`, where the
/// camera pose is taken from `reference_box` (the rest mesh's bounding box).
[[nodiscard]] std::vector<Vec3> visible_vertices(const TriangleMesh& mesh, const Aabb& reference_box,
                                                 const MeasureConfig& config = {});

/// Finds A_level [m] by bisection such that the measured range of `level` (its frequency and the
/// given profile) equals `target_range` [m] within `tolerance` [m] of amplitude.
[[nodiscard]] double calibrate_amplitude(const TriangleMesh& rest, Level level, double target_range,
                                         const MeasureConfig& config = {}, Profile profile = Profile::Sine,
                                         double tolerance = 1e-7);

}  // namespace frdac::phantom
