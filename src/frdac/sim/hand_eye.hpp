#pragma once
/// @file hand_eye.hpp
/// Camera-to-robot (hand-eye) calibration from 3-D point pairs (docs/sim.md, "Hand-eye calibration";
/// paper Sec. III-D1: T_cr from two 3D-printed spheres and 50 point pairs, after Hwang et al. 2020).
///
///  - `estimate_hand_eye`: closed-form Kabsch/Umeyama without scale (frdac::umeyama), optionally
///    refined by Gauss-Newton on SE(3) (R <- exp(w) R, t <- t + v) over the same squared residuals
///    (Hwang's released code refines mean squared residual over rotation + translation) or a Huber
///    loss (IRLS) that down-weights outlying pairs. For plain least squares the refinement converges
///    to the closed-form optimum (it only polishes rounding); it matters for the robust loss.
///  - `simulate_hand_eye_calibration`: the full simulated procedure: the PSM visits N poses, the
///    simulated camera renders the two fiducial spheres on the shaft, the sphere centres are fitted
///    from the rendered cloud points (algebraic + known-radius Gauss-Newton), the tip is extrapolated
///    along the line of the centres and paired with the tip the robot reports (bias + jitter).

#include <cstdint>
#include <type_traits>
#include <string>
#include <vector>

#include "frdac/core/config_fields.hpp"
#include "frdac/core/transforms.hpp"
#include "frdac/sim/depth_camera.hpp"
#include "frdac/sim/psm.hpp"
#include "frdac/sim/scene.hpp"
#include "frdac/sim/sphere_fit.hpp"
#include "frdac/sim/tool.hpp"

namespace frdac::sim {

struct HandEyeConfig {
  enum class Refine { None, LeastSquares, Huber };
  Refine refine = Refine::LeastSquares;
  int max_iterations = 20;          ///< Gauss-Newton iterations
  double huber_delta = 0.002;       ///< [m] Huber threshold (Refine::Huber)
  double collinear_tolerance = 1e-3;///< pairs whose 2nd/1st singular value of the spread is below this are collinear
  bool operator==(const HandEyeConfig&) const = default;
};

struct HandEyeResult {
  enum class Status { Ok, TooFewPairs, SizeMismatch, NonFinite, Collinear };
  Status status = Status::TooFewPairs;
  std::string reason;
  Rigid3 T_psmbase_camera = Rigid3::Identity();   ///< refined estimate (or closed form if Refine::None)
  Rigid3 T_closed_form = Rigid3::Identity();      ///< Kabsch/Umeyama solution
  std::vector<double> residuals;                  ///< |T p_camera - p_psmbase| per pair [m]
  double rms_residual = 0.0;                      ///< FRE [m]
  double max_residual = 0.0;                      ///< [m]
  std::size_t pairs = 0;
  int iterations = 0;
  [[nodiscard]] bool ok() const { return status == Status::Ok; }
};
[[nodiscard]] const char* to_string(HandEyeResult::Status s);

/// Estimates T_psmbase_camera with p_psmbase ~ T * p_camera from paired points (same order).
[[nodiscard]] HandEyeResult estimate_hand_eye(const std::vector<Vec3>& points_camera,
                                              const std::vector<Vec3>& points_psmbase,
                                              const HandEyeConfig& config = {});

/// Error of an estimate T_est (camera -> R) against the truth, via the error transform
/// E = T_est * T_true^-1 (maps a point's true R coordinates to where the estimate puts it).
struct TransformError {
  double rotation = 0.0;       ///< geodesic angle of E (= of R_true^T R_est) [rad]
  double translation = 0.0;    ///< |E.t| [m]: displacement of the point at the R origin (the RCM, next to the workspace)
  double camera_origin = 0.0;  ///< |t_est - t_true| [m]: displacement of the camera centre; ~0.55 m lever arm on the rotation error
};
[[nodiscard]] TransformError transform_error(const Rigid3& T_est, const Rigid3& T_true);

/// The simulated calibration procedure.
struct CalibrationConfig {
  int pairs = 50;                       ///< robot poses (paper: 50 point pairs)
  std::uint64_t seed = 1;               ///< pose sampling; camera and PSM use their own config seeds
  FiducialConfig fiducials;
  double tip_distance_min = 0.090;      ///< tip distance from the RCM [m]
  double tip_distance_max = 0.200;      ///< [m]
  double cone_half_angle_deg = 40.0;    ///< tip directions within this angle of -z_R (pitch limit 53 deg)
  double settle_timeout = 5.0;          ///< [s] max simulated time per pose to settle
  int camera_width = 1280;              ///< calibration renders at the sensor resolution
  int camera_height = 800;
  SphereFitConfig sphere_fit{0.0, 10, 40};   ///< known radii are filled in per sphere
  /// Erode each fiducial's pixel blob by one pixel before the sphere fit: a fiducial point is used
  /// only when its four neighbour pixels are points of the same fiducial. This is the usual guard
  /// against mixed ("flying") pixels on a blob's rim, which the camera blends toward the background.
  bool erode_fiducial_blobs = true;
  HandEyeConfig estimator;
  bool operator==(const CalibrationConfig&) const = default;
};

/// The calibration's parameters (core/config_fields.hpp), as the study's `calibration` section
/// reads them (the pose seed is set per placement).
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, CalibrationConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("pairs", c.pairs, "hand-eye point pairs", FieldRange{3.0, kUnbounded});
}

struct CalibrationPose {
  Vec3 tip_psmbase_true = Vec3::Zero();      ///< ground truth [m]
  Vec3 tip_psmbase_reported = Vec3::Zero();  ///< measured_cp at capture [m]
  Vec3 tip_camera = Vec3::Zero();            ///< extrapolated from the fitted centres [m]
  std::size_t points_near = 0, points_far = 0;
  double centre_error_near = 0.0, centre_error_far = 0.0;   ///< fitted vs true centre [m]
  bool used = false;
  std::string rejection;                     ///< why the pose gave no pair (empty when used)
};

struct CalibrationReport {
  HandEyeResult estimate;
  std::vector<CalibrationPose> poses;
  std::size_t rejected = 0;
  Rigid3 T_psmbase_camera_true = Rigid3::Identity();
  TransformError error;                 ///< estimate vs truth
  double tre_roi = 0.0;                 ///< |T_est p - T_true p| at the scene ROI [m]
  double mean_tip_error_camera = 0.0;   ///< mean |tip_camera - true tip in C| [m]
  double mean_centre_error = 0.0;       ///< mean fitted-centre error over both spheres [m]
  double wall_ms = 0.0;
};

/// Runs the simulated procedure. `camera` and `psm` carry the noise models (their resolution is
/// overridden by the calibration's). Never throws for bad data: failures are in `estimate.status`
/// and the per-pose `rejection` strings. Throws std::invalid_argument for an invalid camera/PSM config.
[[nodiscard]] CalibrationReport simulate_hand_eye_calibration(const SceneConfig& scene, CameraConfig camera,
                                                              const PsmConfig& psm, const CalibrationConfig& config);

}  // namespace frdac::sim
