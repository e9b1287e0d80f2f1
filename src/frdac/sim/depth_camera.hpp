#pragma once
/// @file depth_camera.hpp
/// Simulated structured-light depth camera (Revopoint-Acusense-like; docs/sim.md, "Depth camera";
/// its noise and dropout model are testbed assumptions [A]).
///
/// Contract:
///  - Ray casting (Embree 3) against the current tissue mesh, the instrument and optional exact
///    fiducial spheres, all given in the world frame W. The tissue's topology is set once; each new
///    frame only rewrites its vertex buffer and refits the BVH (RTC_BUILD_QUALITY_REFIT, dynamic scene).
///  - Output: an unorganized cloud in the camera optical frame C (z forward, x right, y down), metres,
///    stamped with the capture time. Each point also carries its pixel index and the object it came from.
///  - Pinhole: fx = fy = (W/2)/tan(HFOV/2), principal point at the image centre, pixel (col, row) has
///    its centre at (col + 0.5, row + 0.5); no distortion.
///  - Noise is defined in physical units and is independent of the render resolution (a decimated
///    render samples the same sensor): axial sigma_z(z, theta) = sigma_ref (z / z_ref)^2
///    (1 + k_theta theta^2 / (pi/2 - theta)^2) along the ray (depth changes by the drawn amount),
///    lateral sigma = (lat_px + lat_theta_px theta/(pi/2 - theta)) z / f_native in the image plane,
///    then depth quantisation. theta is the angle between the ray and the hit face's normal.
///  - Dropouts: depth outside [z_min, z_max]; grazing (keep prob 1 below 60 deg, linear to 0 at 80 deg);
///    random loss; projector shadow (a ray from the projector, offset by the baseline along +x_C, must
///    reach the point unoccluded); flying pixels (a 4-neighbour depth jump above a threshold): each is
///    either dropped or, with probability flying_blend_probability, kept as a mixed pixel at a depth
///    blended between its own and that neighbour's (such points float between the two
///    surfaces, e.g. beside the instrument's silhouette, and are labelled with the pixel's own
///    source and normal, as a segmentation of the instrument would miss them; the projector-shadow
///    test uses the pixel's own surface point, and a blended depth outside the range is dropped).
///    Optional outliers displace a point along its ray uniformly within +-outlier_range.
///  - Points on the instrument are dropped by default (emulated segmentation) or kept.
///  - Deterministic: frame k uses the stream derive_seed(seed, k); rows use sub-streams, so results
///    do not depend on anything but (seed, frame index, geometry, config).
///  - With all noise terms zero the points are exact: hits are re-intersected in double precision.
///  - Not thread-safe: one DepthCamera per thread. Embree builds use `build_threads` threads.

#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "frdac/core/transforms.hpp"
#include "frdac/core/config_fields.hpp"
#include "frdac/core/types.hpp"
#include "frdac/sim/tool.hpp"

namespace frdac::sim {

/// Thrown for an invalid camera configuration (at construction only).
struct CameraError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

struct CameraConfig {
  // Intrinsics
  int width = 640;                    ///< render resolution [px]; 1280x800 is the sensor, 640x400 the experiment default
  int height = 400;                   ///< [px]
  double hfov_deg = 65.0;             ///< horizontal field of view [deg]
  int native_width = 1280;            ///< sensor width the noise is defined at [px]
  // Range
  double z_min = 0.30;                ///< [m] nearer depths are invalid
  double z_max = 1.00;                ///< [m] farther depths are invalid
  // Axial noise: sigma_ref at z_ref, quadratic in depth (= z^2 sigma_d / (f B) with f=1005 px, B=50 mm, sigma_d=0.05 px)
  double sigma_z_ref = 0.00025;       ///< [m] axial sigma at z_ref and theta = 0
  double z_ref = 0.50;                ///< [m]
  double k_theta = 0.5;               ///< angle term coefficient (Nguyen et al. 2012 style)
  // Lateral noise (native pixels, converted with z / f_native)
  double lateral_sigma_px = 0.8;      ///< [native px]
  double lateral_theta_px = 0.035;    ///< [native px] times theta/(pi/2 - theta)
  double quantisation = 0.0001;       ///< [m] depth step (0 = off)
  double translucency_bias = 0.0;     ///< [m] added along the ray (silicone option, 0.0002 suggested)
  // Dropouts
  double grazing_keep_deg = 60.0;     ///< keep probability 1 below this angle [deg]
  double grazing_drop_deg = 80.0;     ///< keep probability 0 above this angle [deg]
  double random_dropout = 0.01;       ///< probability of losing any valid pixel
  bool projector_shadow = true;       ///< drop points the projector cannot see
  double baseline = 0.050;            ///< camera-projector offset along +x_C [m]
  bool drop_flying_pixels = true;     ///< handle pixels with a 4-neighbour depth jump > flying_jump (false: keep them exact)
  double flying_jump = 0.005;         ///< [m]
  double flying_blend_probability = 0.5;  ///< probability that a flying pixel is kept at a blended depth
                                          ///< z + w (z_nb - z), w ~ U(0, 1), instead of dropped [A]
  double outlier_fraction = 0.0;      ///< probability that a kept point becomes an outlier
  double outlier_range = 0.020;       ///< [m] outliers move uniformly within +- this along the ray
  // Instrument
  bool keep_tool_points = false;      ///< keep points that hit the instrument (stress test)
  bool output_normals = false;        ///< fill cloud.normals with the hit face normals (camera frame, facing the camera)
  ToolGeometryConfig tool;            ///< rendering geometry of the instrument
  // Reproducibility and threads
  std::uint64_t seed = 1;             ///< base seed; frame k uses derive_seed(seed, k)
  int build_threads = 1;              ///< Embree BVH build threads (1 = deterministic single core)

  /// Focal length at the render resolution [px].
  [[nodiscard]] double focal_px() const;
  /// Focal length of the native sensor [px] (the noise model's reference).
  [[nodiscard]] double native_focal_px() const;
  /// Axial sigma [m] at depth z [m] and incidence angle theta [rad].
  [[nodiscard]] double sigma_axial(double z, double theta) const;
  /// Lateral sigma [m] at depth z and incidence angle theta.
  [[nodiscard]] double sigma_lateral(double z, double theta) const;
  /// Probability to keep a pixel at incidence angle theta [rad] (grazing dropout only).
  [[nodiscard]] double grazing_keep_probability(double theta) const;
  /// Empty when valid, otherwise the reason (zero/negative resolution, bad FOV, bad range, ...).
  [[nodiscard]] std::string validate() const;
  /// Multiplies every stochastic error term (axial, lateral, quantisation, translucency, outliers)
  /// by k >= 0; k = 0 gives exact geometry (dropouts are kept).
  void scale_noise(double k);
  bool operator==(const CameraConfig&) const = default;
};

/// The camera's parameters (core/config_fields.hpp), as the study's `camera` section reads them.
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, CameraConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("width_px", c.width, "[px]", FieldRange{16.0, 8192.0});  // beyond any depth sensor
  v("height_px", c.height, "[px]", FieldRange{16.0, 8192.0});
  v("hfov_deg", c.hfov_deg, "[deg]", FieldRange{1.0, 179.0});
  v("sigma_z_500_m", c.sigma_z_ref, "[m] axial noise SD at z_ref = 0.5 m", kNonNegative);
  v("min_range_m", c.z_min, "[m]", kPositive);
  v("max_range_m", c.z_max, "[m]");  // > min_range_m (validate)
  v("flying_blend_probability", c.flying_blend_probability,
    "a flying pixel (depth jump > 5 mm) is kept at a blended depth with this probability, else dropped",
    FieldRange{0.0, 1.0});
}

/// What a point of a frame hit.
enum class HitSource : std::uint8_t { Tissue = 0, Tool = 1, FiducialNear = 2, FiducialFar = 3 };

enum class CaptureStatus {
  Ok,           ///< at least one point
  NoHits,       ///< no ray hit anything that produces points (camera looking away, all dropped)
  NoGeometry,   ///< nothing to render (no tissue, tool or fiducials set)
};
[[nodiscard]] const char* to_string(CaptureStatus s);

/// One simulated depth frame.
struct CameraFrame {
  CaptureStatus status = CaptureStatus::NoGeometry;
  PointCloud cloud;                       ///< camera frame C [m]; cloud.stamp = capture time [s]
  std::vector<std::uint32_t> pixel;       ///< row * width + col of each point
  std::vector<HitSource> source;          ///< object each point came from
  std::uint64_t frame_index = 0;
  // Counters (pixels)
  std::size_t rays = 0;                   ///< width * height
  std::size_t hits = 0;                   ///< rays that hit any object
  std::size_t tool_hits = 0;              ///< rays whose first hit is the instrument
  std::size_t candidates = 0;             ///< hits that could give a point (tissue, fiducials, tool if kept)
  std::size_t dropped_range = 0, dropped_grazing = 0, dropped_random = 0, dropped_shadow = 0,
              dropped_flying = 0;
  std::size_t blended_flying = 0;         ///< flying pixels kept at a blended depth (mixed pixels; not counted as dropped)
  std::size_t outliers = 0;
  double render_ms = 0.0;                 ///< wall time of the capture call [ms]
  /// Fraction of candidate pixels that were dropped (range, grazing, random, shadow, flying).
  [[nodiscard]] double dropout_ratio() const {
    return candidates ? 1.0 - static_cast<double>(cloud.size()) / static_cast<double>(candidates) : 0.0;
  }
};

/// The simulated camera. Geometry is given in the world frame W; output is in C.
class DepthCamera {
 public:
  /// Throws CameraError when `config.validate()` fails or Embree cannot be initialised.
  DepthCamera(const CameraConfig& config, const Rigid3& T_world_camera);
  ~DepthCamera();
  DepthCamera(const DepthCamera&) = delete;
  DepthCamera& operator=(const DepthCamera&) = delete;
  DepthCamera(DepthCamera&&) noexcept;
  DepthCamera& operator=(DepthCamera&&) noexcept;

  /// Sets the tissue topology and positions (world frame). Returns an empty string or the reason
  /// the mesh was rejected (validate(mesh) failure).
  std::string set_tissue(const TriangleMesh& mesh_world);
  /// Replaces the tissue vertex positions (same count and order as set_tissue). Only the vertex
  /// buffer is rewritten; the next capture refits the BVH. Returns false on a count mismatch or
  /// non-finite input (the previous positions are kept).
  bool update_tissue(const std::vector<Vec3>& vertices_world);
  /// Removes the tissue from the scene.
  void clear_tissue();
  /// Sets (or with std::nullopt removes) the instrument, pose in the world frame.
  void set_tool(const std::optional<ToolPose>& tool_world);
  /// Sets the fiducial spheres (world frame): up to two, tagged FiducialNear / FiducialFar in order.
  void set_fiducials(const std::vector<Sphere>& spheres_world);

  /// Renders the current scene at capture time `t` [s] as frame `frame_index` (selects the noise
  /// stream). Reuses `out`'s storage.
  void capture(double t, std::uint64_t frame_index, CameraFrame& out);
  [[nodiscard]] CameraFrame capture(double t, std::uint64_t frame_index);

  [[nodiscard]] const CameraConfig& config() const;
  [[nodiscard]] const Rigid3& T_world_camera() const;
  void set_T_world_camera(const Rigid3& T_world_camera);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// 10 Hz frame timing with latency (docs/sim.md, "Depth camera"): frame k is exposed at
/// t_k = phase + k * period and delivered at t_k + latency + j_k with j_k uniform in [-jitter, jitter]
/// (seeded per frame). Requires jitter < period / 2 so deliveries stay in order.
struct FrameSchedule {
  double period = 0.100;     ///< [s]
  double phase = 0.0;        ///< [s] exposure time of frame 0
  double latency = 0.060;    ///< [s]
  double jitter = 0.005;     ///< [s]
  std::uint64_t seed = 1;

  [[nodiscard]] double capture_time(std::int64_t k) const { return phase + static_cast<double>(k) * period; }
  [[nodiscard]] double delivery_time(std::int64_t k) const;
  /// Index of the newest frame delivered at or before time t, or -1 if none yet.
  [[nodiscard]] std::int64_t latest_delivered(double t) const;
  /// Empty when valid, otherwise the reason.
  [[nodiscard]] std::string validate() const;
};

}  // namespace frdac::sim
