#pragma once
/// @file engine.hpp
/// The ROS nodes' view of frdac: three objects behind a C++17 interface with no ROS in it.
///
/// Why a firewall: Debian's ROS 1 message headers use std::allocator<void>::rebind, which C++20
/// removed, so every translation unit that includes a ROS message is compiled as C++17 (the
/// `frdac_ros` library and the nodes), while frdac itself is C++20 (std::atomic<std::shared_ptr>,
/// std::span). This header, the gate and the core geometry types are valid in both; everything
/// else of frdac is reached through these pimpl classes, compiled as C++20 in `frdac_ros_core`.
///
///  - `Constraint`  frdac_node's pipeline: loads the model/reference/parameters (setup.hpp), builds
///                  FrdacPipeline once T_psmbase_camera is known, then camera frames and ticks.
///  - `SimArm`      mock_psm's arm: frdac::sim::SimulatedPsm configured as frdac::study does.
///  - `SimScene`    sim_camera's world: phantom, deformation, depth camera, hand-eye calibration,
///                  frame schedule and the ground-truth clearance (TruthMonitor).
///  - `SimMaster`   mock_mtm's device and operator: frdac::sim's MTM and simulated operator as the
///                  study's teleoperation scenarios configure them, and the energy at the MTM port.
/// Constructors throw std::runtime_error with a message naming the parameter or file at fault
/// (start-up only); the per-frame and per-tick calls never throw.

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "frdac/core/transforms.hpp"
#include "frdac/core/types.hpp"

namespace frdac::ros1 {

/// What frdac_node is asked to load (its rosparams, see docs/ros.md).
struct NodeSetupSpec {
  std::string study_config;                ///< path of a study YAML; empty = built-in defaults
  std::string scenario = "dynamic-fast";   ///< which scenario's parameters (epsilon, d_safe, margin)
  std::string method = "ours";             ///< ours | ryden
  std::string model_mesh = "procedural";   ///< .ply/.stl/.obj (model frame) or "procedural" (the built-in phantom)
  std::string model_units = "m";           ///< m | mm (mesh and reference files)
  std::string reference = "scenario";      ///< CSV (model frame) or "scenario" (the study's reference circle on the model)
  double haptic_rate_hz = 1000.0;
  std::optional<double> d_safe_m;          ///< overrides of the engagement distance, epsilon, surgeon speed
  std::optional<double> epsilon_m;
  std::optional<double> surgeon_speed_mps;
};

/// One haptic tick's inputs, frame R (the PSM base frame), metres, pipeline seconds.
struct TickIn {
  double t = 0.0;
  Vec3 tip = Vec3::Zero();       ///< measured_cp
  Vec3 setpoint = Vec3::Zero();  ///< setpoint_cp (increments are computed from it)
  Vec3 rcm = Vec3::Zero();
  /// Teleoperation: the MTM handle position in the MTM frame [m] (NaN = unknown), whether the MTM
  /// is ENABLED with fresh data (MasterGate), and the clutch pedal.
  Vec3 mtm = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  bool mtm_ready = false;
  bool clutch = false;
};

/// One haptic tick's outputs (a C++17 mirror of pipeline::TickOutput).
struct TickOut {
  Vec3 command = Vec3::Zero();   ///< servo_cp goal [m]
  Vec3 force = Vec3::Zero();     ///< F_AC [N]
  double d_min = std::numeric_limits<double>::infinity();  ///< DIBS clearance [m] (inf: none in range)
  Vec3 p_tool = Vec3::Zero(), p_tissue = Vec3::Zero();     ///< closest pair [m]
  bool have_model = false, finished = false, violation = false;
  bool stopped = false;          ///< the supervisor says Stopped: do not command
  std::string safety = "nominal";  ///< supervisor state name
  /// When the supervisor changed state this tick: its newest event, "cause: detail" (why it holds,
  /// stops, retreats or resumes); empty otherwise (no allocation on the ticks in between).
  std::string safety_event;
  std::size_t target_index = 0;
  std::uint64_t model_version = 0;
  double tick_cost_s = 0.0;
  /// Ours with the error bound: m(t) and its calibration term (1-D sigma) this tick [m]; 0 when off.
  double error_bound_m = 0.0, margin_calibration_m = 0.0;
  /// Teleoperation: the force for the hand [N] in the MTM frame (zero when withdrawn), its fade gain,
  /// whether the backstop moved the PSM goal, and the hand position that puts the tool on the
  /// current target (what the surgeon's display shows; NaN before the mapping is anchored).
  Vec3 force_mtm = Vec3::Zero();
  double force_gain = 0.0;
  bool backstop_active = false;
  Vec3 target_mtm = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
};

/// One camera frame's outcome.
struct FrameOut {
  bool ok = false;
  std::string cause, reason;     ///< why the frame was not used (supervisor cause, one line)
  Affine3 T_psmbase_model = Affine3::Identity();
  double total_ms = 0.0;
};

/// Reads a reference trajectory: one point per line, "x,y,z" or "index,x,y,z" (the study's
/// reference.csv; commas, semicolons, tabs or spaces), metres
/// times `scale`; lines starting with '#' and a non-numeric header line are skipped. Throws
/// std::runtime_error naming the file and line on a malformed line or fewer than 2 points.
[[nodiscard]] std::vector<Vec3> read_reference_csv(const std::string& path, double scale = 1.0);

/// A lighter copy of `mesh` for display: vertex clustering on a uniform grid, coarsened until at
/// most `max_triangles` remain (degenerate triangles dropped). `mesh` itself when already small.
[[nodiscard]] TriangleMesh decimate_for_display(const TriangleMesh& mesh, std::size_t max_triangles);

/// The hand-eye calibration's point pairs (the tool tip as the robot reported it, in the robot base
/// frame R) and their RMS residual: the error bound's calibration term at the tool
/// (pipeline/error_bound.hpp, the target registration error). Without them the term takes its
/// fallback (1 mm).
struct CalibrationFiducials {
  std::vector<Vec3> points_R;
  double fre_m = std::numeric_limits<double>::quiet_NaN();
  [[nodiscard]] bool empty() const { return points_R.empty(); }
};
/// From a flat list x0 y0 z0 x1 ... [m] and the residual [m]: at least 4 finite points, a finite
/// residual >= 0; nullopt with the reason in `err` otherwise.
[[nodiscard]] std::optional<CalibrationFiducials> fiducials_from_list(const std::vector<double>& xyz, double fre_m,
                                                                      std::string* err);

class Constraint {
 public:
  /// Loads parameters, model and reference (see setup.hpp); throws std::runtime_error.
  explicit Constraint(const NodeSetupSpec& spec);
  ~Constraint();
  Constraint(const Constraint&) = delete;
  Constraint& operator=(const Constraint&) = delete;

  /// Builds the pipeline (features, sphere tree) with the hand-eye transform and, when given, the
  /// calibration's fiducials; throws on failure.
  void start(const Rigid3& T_psmbase_camera, const CalibrationFiducials& fiducials = {});
  /// Camera half: a cloud in the camera frame, captured at `t_capture`, delivered at `t` (pipeline s).
  FrameOut on_cloud(const std::vector<Vec3>& points_camera, double t_capture, double t) noexcept;
  /// Haptic half.
  TickOut tick(const TickIn& in) noexcept;
  /// The next tick restarts the servo_cp goal from the setpoint (after a pause in commanding).
  void resync_command() noexcept;
  /// Starts the run at pipeline time t0 (target 0).
  void reset(double t0);

  [[nodiscard]] const TriangleMesh& model_mesh() const;
  [[nodiscard]] double ctg_radius() const;
  [[nodiscard]] double ctg_length() const;
  [[nodiscard]] double engage_distance() const;   ///< [m] the controller's d_safe (incl. any margin)
  /// The scenario is teleoperated (the MTM drives the PSM; TickIn::mtm is used).
  [[nodiscard]] bool teleop() const;
  [[nodiscard]] double model_features_ms() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The simulated arm of one scenario and run (frdac::study's PSM config and home pose).
class SimArm {
 public:
  SimArm(const std::string& study_config, const std::string& scenario, int run);
  ~SimArm();
  SimArm(const SimArm&) = delete;
  SimArm& operator=(const SimArm&) = delete;
  /// A servo goal (replaces the previous one after the latency); false when refused.
  bool servo_cp(const Vec3& goal) noexcept;
  void tick() noexcept;
  [[nodiscard]] double dt() const;
  [[nodiscard]] Vec3 setpoint_cp() const;
  [[nodiscard]] Vec3 measured_cp() const;
  [[nodiscard]] Vec3 true_tip() const;
  [[nodiscard]] Vec3 home() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The simulated scene of one scenario and run: camera frames and ground truth.
class SimScene {
 public:
  /// Builds the study's assets (phantom, both placements' calibrations) and this run's world.
  SimScene(const std::string& study_config, const std::string& scenario, int run);
  ~SimScene();
  SimScene(const SimScene&) = delete;
  SimScene& operator=(const SimScene&) = delete;

  [[nodiscard]] Rigid3 T_psmbase_camera_estimate() const;  ///< the hand-eye result the node gets
  [[nodiscard]] CalibrationFiducials calibration_fiducials() const;  ///< its point pairs and residual
  [[nodiscard]] double calibration_rotation_error_deg() const;
  [[nodiscard]] double calibration_translation_error_mm() const;
  [[nodiscard]] Vec3 home_tip_psmbase() const;
  [[nodiscard]] double d_safe() const;            ///< the scenario's safety distance [m]
  [[nodiscard]] std::string scenario() const;
  [[nodiscard]] std::uint64_t seed() const;
  /// Frame k's exposure and delivery times [world s] (the study's schedule: rate, latency, jitter).
  [[nodiscard]] double capture_time(std::int64_t k) const;
  [[nodiscard]] double delivery_time(std::int64_t k) const;
  /// Renders frame k at its capture time with the tool at `tip_psmbase` (occluding); points in C.
  /// Returns the number of points (0 when nothing was seen).
  std::size_t render(std::int64_t k, const Vec3& tip_psmbase, std::vector<Vec3>& points_camera) noexcept;
  /// True clearance [m] of the tool capsule at world time t to the true deformed surface; NaN on failure.
  double true_clearance(double t, const Vec3& tip_psmbase) noexcept;
  [[nodiscard]] std::size_t truth_refreshes() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The simulated MTM and its operator (frame M), configured as frdac::study's teleoperation
/// scenarios (the study config's `teleop:` section); the operator's tremor is seeded from the run.
class SimMaster {
 public:
  SimMaster(const std::string& study_config, const std::string& scenario, int run);
  ~SimMaster();
  SimMaster(const SimMaster&) = delete;
  SimMaster& operator=(const SimMaster&) = delete;
  /// One world step of dt at time t: the operator aims at `target_mtm` (NaN: holds its aim), the
  /// device moves under the hand and `force` [N] (held over the step, saturated by the device).
  void step(double t, const Vec3& target_mtm, const Vec3& force) noexcept;
  [[nodiscard]] double dt() const;
  [[nodiscard]] Vec3 position() const;
  /// The energy delivered to the operator at the port so far [J], and its max over prefixes.
  [[nodiscard]] double port_energy() const;
  [[nodiscard]] double port_max_prefix_energy() const;
  [[nodiscard]] double operator_work_against() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace frdac::ros1
