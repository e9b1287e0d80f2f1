#pragma once
/// @file config.hpp
/// The study configuration: every parameter of the paper's Sec. III-F plus the testbed's modelling
/// assumptions ([A]; [R] marks our reconstructions, docs/GLOSSARY.md), in one struct with defaults,
/// read from / written to YAML.
///
/// Contract:
///  - SI units inside (m, s, N, Hz), except angles, which are kept in the degrees the YAML gives
///    (`theta_deg`); the stage mapping converts them to radians. YAML keys carry their unit as a
///    suffix (`d_safe_m`).
///  - Each section struct declares its fields once: `visit_fields(section, v)` lists every field
///    with its YAML key, comment and valid range (or choices), and reading, YAML output and the range
///    checks are generated from that list; `==` is `= default`. Cross-field checks (r2 > r1, ...)
///    are written out in `validate`.
///  - `load_study_config` starts from `default_study_config()` and overrides the keys the file
///    gives. An unknown key throws `ConfigError` naming the key path (`ours.d_saf_m`); a value of the
///    wrong type or out of range throws naming key and value. A key given twice in one map (at any
///    depth) throws naming the key and both lines: YAML parsers keep the first silently. Only a
///    regular file is read (a directory, FIFO or device is refused). Nothing else throws.
///  - `save_yaml` writes every key (the effective config of a run), so `load(save(c)) == c`
///    exactly (doubles are written with shortest round-trip precision).
///  - Frame names: all lengths here are frame-free magnitudes; the pipeline applies them in the PSM
///    base frame R.

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace frdac::experiment {

/// Thrown by the loaders; the message names the file (or origin), the key and the value.
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The two compared FRDAC methods (paper Sec. III-D2: Exp_ours and Exp_Rydén).
enum class Method : std::uint8_t {
  Ours,   ///< mesh FRDAC: registration (FPFH + TEASER-style affine) + DIBS proximity
  Ryden,  ///< Rydén & Chizeck proxy on the downsampled point cloud
};
inline constexpr std::array<Method, 2> kAllMethods{Method::Ours, Method::Ryden};
/// "ours" / "ryden" (the names used in files and on the command line).
[[nodiscard]] std::string_view method_name(Method m);
/// Parses "ours" / "ryden"; nullopt otherwise.
[[nodiscard]] std::optional<Method> parse_method(std::string_view name);

/// How the virtual surgeon's constrained step Δx = S·F_AC / |S·F_AC| is given a length
/// (the paper normalises in unstated units; docs/control.md, 2).
enum class ConstrainedStep : std::uint8_t {
  Stride,             ///< stride_max · unit(S·F_AC)  (default [A])
  UnitMillimetre,     ///< 1 mm · unit(S·F_AC)  (the literal reading with mm units)
  ComplianceClipped,  ///< S·F_AC with S in m/N, clipped to stride_max
};
[[nodiscard]] std::string_view constrained_step_name(ConstrainedStep s);

// ------------------------------------------------------------------------------------------------
// Field descriptors of `visit_fields`: v(key, member, comment) for flags, free strings, lists and
// nested sections; v(key, member, comment, FieldRange) for numbers (each element of an array);
// v(key, member, comment, Choices) for a string restricted to names; v(key, member, comment,
// EnumNames<E>) for an enum spelled by names.

/// A numeric field's valid range: lo < v (lo_open) or lo <= v, and v <= hi.
struct FieldRange {
  double lo, hi;
  bool lo_open = false;
};
inline constexpr double kUnbounded = std::numeric_limits<double>::infinity();
inline constexpr FieldRange kPositive{0.0, kUnbounded, true};     ///< > 0
inline constexpr FieldRange kNonNegative{0.0, kUnbounded, false};  ///< >= 0
/// The names a string field may take.
struct Choices {
  std::vector<std::string_view> names;
};
/// The names of an enum field's values.
template <class E>
struct EnumNames {
  std::vector<std::pair<E, std::string_view>> names;
};

/// Registration (paper Sec. III-D2, III-F).
struct RegistrationConfig {
  int n_m = 8000;                     ///< camera cloud uniformly downsampled to N_m points [paper]
  int n_s = 8000;                     ///< model cloud uniformly downsampled to N_s points [paper]
  double fpfh_search_radius = 0.02;   ///< [m] FPFH feature search radius [paper]
  double fpfh_normal_radius = 0.06;   ///< [m] FPFH normal-estimation radius [paper]
  bool fpfh_first_round_only = true;  ///< features extracted once, correspondences reused [paper II-A]
  bool affine_refinement = false;     ///< 12-dof affine after the similarity (beyond the paper; off: the paper's
                                      ///< TEASER++ similarity, steadier frame to frame on a one-sided view) [R]
  bool nonrigid = false;              ///< BCPD++ field per frame after the tracker; the mesh and the reference follow it [R]
  /// true (beyond the paper): every frame's robust re-solve on the reused pairs is refined by dense
  /// similarity ICP on the whole visible surface; false: the robust solver's answer is the model (the paper).
  bool dense_refinement = true;
  bool operator==(const RegistrationConfig&) const = default;
};

/// Mesh FRDAC ("ours", paper Sec. II, III-F).
struct OursConfig {
  double dibs_stretch_factor = 1.2;  ///< [-] DIBS sphere stretch to absorb deformation [paper]
  double ctg_radius = 0.005;         ///< [m] radius of the cylindrical constrained tool geometry [paper]
  double ctg_length = 0.010;         ///< [m] CTG cylinder length along the shaft from the tip (not in the paper) [R]
  double d_safe = 0.010;             ///< [m] safety distance; violation when d_min <= d_safe [paper]
  double engage_margin = 0.0065;      ///< [m] the constraint engages at d_safe + margin, so the true clearance
                                     ///< stays >= d_safe under registration/calibration/tracking error [R]
  bool predict_motion = true;        ///< latency compensation: each tick uses the model predicted at its time (AR on the registrations) [R]
  /// The online error bound m(t) (pipeline/error_bound.hpp): the constraint engages at d_safe + the
  /// controller's give + m(t) in every scenario; false: the fixed engage_margin (deforming scenarios;
  /// the static trials then engage at d_safe, as in the paper) [R].
  bool error_bound = true;
  double error_bound_sigma = 3.0;    ///< coverage k of m = b_reg + k sqrt(sum sigma^2) [R]
  double robot_tip_rms = 0.0;        ///< [m] 3-D RMS of the arm's stated tip error; 0 = robot.bias_rms x noise_scale,
                                     ///< the simulated arm's documented bias [R]
  double error_bound_max = 0.015;    ///< [m] a larger m(t) is a fault: the supervisor holds, then stops [R]
  double residual_radius = 0.030;    ///< [m] camera points this close to the tool give the registration term [R]
  /// With the bound: the local refit, the model's clearance at the tool corrected by the frame's
  /// signed local offset (pipeline/error_bound.hpp) [R].
  bool local_correction = true;
  bool operator==(const OursConfig&) const = default;
};

/// Rydén & Chizeck proxy baseline (paper Sec. III-F, Table I).
struct RydenConfig {
  double r1 = 0.00499;          ///< [m] proxy radius r1 [paper]
  double r2 = 0.00501;          ///< [m] proxy radius r2 [paper]
  double r3 = 0.01;             ///< [m] proxy radius r3 [paper]
  double rf = 0.008;            ///< [m] forbidden-region sphere radius r_f [paper]
  double theta_deg = 1.0;       ///< [deg] proxy angle θ [paper]
  double stiffness = 600.0;     ///< [N/m] K [paper]
  double d_safe = 0.008;        ///< [m] safety distance [paper]: the threshold the metrics count against (the proxy keeps rf from every point)
  int cloud_points = 1000;      ///< downsampled tissue cloud size for the proxy [paper Table I]
  /// Proxy iterations per evaluation in the study's loop (a real-time cap; the proxy carries over to
  /// the next tick). The paper's evaluation is uncapped; see uncapped_sample_every.
  int max_iterations = 200;
  /// Every this many ticks of a Rydén run, the uncapped proxy (its own persistent state, the same
  /// HIP and cloud) is evaluated beside the loop and timed: the cost the paper's Rydén has (Table I,
  /// Fig. 12). It never drives the robot. 0 = never.
  int uncapped_sample_every = 10;
  bool operator==(const RydenConfig&) const = default;
};

/// Dissipative AC controller and hybrid force-position controller, shared by both methods
/// (paper Sec. III-C, III-F).
struct ControllerConfig {
  std::array<double, 3> compliance{1000.0, 1000.0, 1000.0};  ///< S = diag(s1,s2,s3), units unstated [paper]
  double sigma0 = 700.0;        ///< [N/m] friction stiffness Σ0 (0.7 N/mm) [paper]
  double sigma1 = 10.0;         ///< [N·s/m] viscous friction Σ1 (0.01 N·s/mm) [paper]
  double coulomb = 10.5;        ///< [N] Coulomb friction [paper]
  double transition = 0.002;    ///< [m] transition region [paper]
  double min_motion_angle_deg = 80.0;   ///< [deg] [paper]
  double max_motion_angle_deg = 110.0;  ///< [deg] [paper]
  bool operator==(const ControllerConfig&) const = default;
};

/// Virtual surgeon (paper Algorithm 1; what it leaves open: docs/control.md, 2).
struct SurgeonConfig {
  double stride_max = 0.002;                    ///< [m] max free step per iteration [A]
  ConstrainedStep constrained_step = ConstrainedStep::Stride;  ///< [A]
  bool reset_violation_each_iteration = true;   ///< Algorithm 1 never resets it; default resets [A]
  bool operator==(const SurgeonConfig&) const = default;
};

/// Depth camera (paper Sec. III-B; the rest [A], docs/sim.md "Depth camera").
struct CameraConfig {
  int width = 640;                 ///< [px] render resolution (sensor 1280 x 800; frame costs: docs/sim.md) [A]
  int height = 400;                ///< [px] [A]
  double hfov_deg = 65.0;          ///< [deg] horizontal field of view [A]
  double standoff = 0.55;          ///< [m] camera to phantom surface, paper: 0.5–0.6 m
  double latency = 0.060;          ///< [s] capture-to-delivery latency [A]
  double latency_jitter = 0.005;   ///< [s] ± uniform jitter [A]
  double sigma_z_500 = 0.00025;    ///< [m] axial noise SD at 0.5 m (scaled by noise_scale) [A]
  double min_range = 0.3;          ///< [m] [A]
  double max_range = 1.0;          ///< [m] [A]
  double flying_blend_probability = 0.5;  ///< a flying pixel (depth jump > 5 mm to a neighbour) is kept at a
                                          ///< blended depth with this probability, else dropped [A]
  bool operator==(const CameraConfig&) const = default;
};

/// Simulated PSM (docs/sim.md "PSM", all [A]).
struct RobotConfig {
  double latency = 0.010;     ///< [s] command delay
  double v_max = 0.050;       ///< [m/s] Cartesian rate limit
  double tau = 0.030;         ///< [s] first-order lag
  double bias_rms = 0.002;    ///< [m] smooth kinematic bias RMS (scaled by noise_scale)
  double jitter = 0.00005;    ///< [m] white tip jitter SD (scaled by noise_scale)
  bool operator==(const RobotConfig&) const = default;
};

/// Hand-eye calibration (paper Sec. III-D1).
struct CalibrationConfig {
  int pairs = 50;  ///< point pairs collected [paper]
  bool operator==(const CalibrationConfig&) const = default;
};

/// Loop timing (the multi-rate loop and the paper's single loop: docs/pipeline.md).
struct LoopConfig {
  double haptic_rate_hz = 1000.0;   ///< [Hz] constraint loop (query + controller + command)
  double camera_rate_hz = 10.0;     ///< [Hz] depth capture rate [paper]
  double world_dt = 0.001;          ///< [s] physics / world step
  /// true: Algorithm 1 as the paper ran it: one sequential loop per method whose iteration (register
  /// the newest cloud, evaluate, enforce, command one stride) lasts the method's iteration period
  /// below, in simulated time; false: the multi-rate design (camera-rate registration, haptic_rate_hz
  /// constraint loop, hand speed stride_max x camera_rate).
  bool paper_faithful_single_loop = false;
  double single_loop_period_ours = 0.023;   ///< [s] ours: registration 16 ms + AC evaluation 7 ms [paper Table I] (43.48 Hz)
  double single_loop_period_ryden = 0.028;  ///< [s] Rydén: AC evaluation 28 ms [paper Table I] (35.71 Hz)
  /// Non-empty: a study's summary.json whose measured `costs` set the two periods above (ours:
  /// registration + AC evaluation; Rydén: cloud preparation + uncapped AC evaluation), each rounded
  /// up to whole world steps. Resolved by `resolve_loop_periods` before the study runs.
  std::string single_loop_periods_from;
  /// The safety supervisor (hold / stop / retreat on stale, failed or implausible data; beyond the
  /// paper). false: every tick uses the newest model whatever its age (non-finite data still gives
  /// zero force and no motion).
  bool supervisor = true;
  bool operator==(const LoopConfig&) const = default;
};

/// One deformation level of the pump (paper Sec. III-E magnitudes; rates [A]).
struct DeformationLevelConfig {
  double magnitude = 0.0;    ///< [m] measured surface-distance range M the amplitude is calibrated to
  double frequency_hz = 1.0; ///< [Hz] pump rate
  bool operator==(const DeformationLevelConfig&) const = default;
};

/// Deformation model shared by the dynamic scenarios (docs/phantom.md, "Deformation").
struct DeformationConfig {
  std::string profile = "sine";  ///< sine | breathing | pump [A]
  DeformationLevelConfig slow{0.00243, 1.0};        ///< [paper 2.43 mm; rate A]
  DeformationLevelConfig fast{0.00364, 1.5};        ///< [paper 3.64 mm; rate A]
  DeformationLevelConfig super_fast{0.00480, 2.0};  ///< [paper 4.80 mm; rate A]
  /// How the mixed level moves slow -> fast -> super fast: "progress" (at a third and two thirds of
  /// the run's targets, so every run shows all three at any speed) or "time" (mixed_segment_s each).
  /// Either way the switch waits for the next rest phase of the profile, so the surface is continuous.
  std::string mixed_switch = "progress";
  double mixed_segment_s = 100.0;  ///< [s] mixed_switch: time: duration of the slow and the fast segment [A]
  bool operator==(const DeformationConfig&) const = default;
};

/// The phantom whose surface is protected.
struct PhantomConfig {
  std::string source = "procedural";  ///< "procedural" or a mesh file path (.ply/.stl/.obj)
  std::string unit = "m";             ///< unit of a mesh file: m | mm
  int triangles = 122806;             ///< AC mesh polygon count [paper Table I]
  bool operator==(const PhantomConfig&) const = default;
};

/// Haptic teleoperation scenarios (docs/teleop.md): the console mapping, the force rendering and
/// the simulated MTM and operator. Each field is declared once: `visit_fields` lists its YAML key,
/// unit comment and valid range, and parsing, YAML output and validation are generated from it.
struct TeleopStudyConfig {
  double scale = 0.2;              ///< PSM motion per MTM motion [A]
  double fade_time = 0.05;         ///< [s] the rendered force fades over this on a supervisor reaction [A]
  bool backstop = true;            ///< the PSM goal is clamped at the forbidden region [R]
  double mtm_mass = 0.2;           ///< [kg] effective mass at the handle [A]
  double mtm_damping = 1.0;        ///< [N s/m] physical damping at the handle [A]
  double mtm_force_limit = 5.0;    ///< [N] device force saturation [A]
  double reaction_delay = 0.15;    ///< [s] operator's visuomotor delay [A]
  double bandwidth = 2.0;          ///< [Hz] operator's voluntary-motion bandwidth [A]
  double hand_speed = 0.10;        ///< [m/s] operator's fastest intended hand motion [A]
  double arm_stiffness = 300.0;    ///< [N/m] hand endpoint stiffness [A]
  double arm_damping = 10.0;       ///< [N s/m] hand endpoint damping [A]
  double tremor_rms = 1.0e-4;      ///< [m] physiological tremor RMS per axis at the hand [A]
  double tremor_low = 8.0;         ///< [Hz] tremor band
  double tremor_high = 12.0;       ///< [Hz]
  int substeps = 10;               ///< device / arm integration steps per world step
  bool operator==(const TeleopStudyConfig&) const = default;
};

/// The field list of TeleopStudyConfig: v(key, member, comment, range) for numbers, v(key, member,
/// comment) for flags. `Config` is TeleopStudyConfig, const or not.
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, TeleopStudyConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("scale", c.scale, "PSM motion per MTM motion (dVRK: 0.2-0.5)", FieldRange{0.0, 1.0, true});
  v("fade_time_s", c.fade_time, "[s] the force fades over this when withdrawn", FieldRange{0.0, 2.0, true});
  v("backstop", c.backstop, "clamp the PSM goal at the forbidden region");
  v("mtm_mass_kg", c.mtm_mass, "[kg] MTM effective mass at the handle", FieldRange{0.0, 10.0, true});
  v("mtm_damping_ns_per_m", c.mtm_damping, "[N s/m] MTM physical damping", FieldRange{0.0, 100.0});
  v("mtm_force_limit_n", c.mtm_force_limit, "[N] MTM force saturation", FieldRange{0.0, 100.0, true});
  v("reaction_delay_s", c.reaction_delay, "[s] operator's visuomotor delay", FieldRange{0.0, 2.0});
  v("bandwidth_hz", c.bandwidth, "[Hz] operator's voluntary-motion bandwidth", FieldRange{0.0, 50.0, true});
  v("hand_speed_m_per_s", c.hand_speed, "[m/s] operator's fastest intended hand motion", FieldRange{0.0, 2.0, true});
  v("arm_stiffness_n_per_m", c.arm_stiffness, "[N/m] hand endpoint stiffness", FieldRange{0.0, 10000.0, true});
  v("arm_damping_ns_per_m", c.arm_damping, "[N s/m] hand endpoint damping", FieldRange{0.0, 1000.0});
  v("tremor_rms_m", c.tremor_rms, "[m] tremor RMS per axis at the hand", FieldRange{0.0, 0.01});
  v("tremor_low_hz", c.tremor_low, "[Hz] tremor band, low end", FieldRange{0.0, 100.0, true});
  v("tremor_high_hz", c.tremor_high, "[Hz] tremor band, high end", FieldRange{0.0, 100.0, true});
  v("substeps", c.substeps, "device / arm integration steps per world step", FieldRange{1.0, 1000.0});
}

// The field lists of the other sections (see "Field descriptors" above). `Config` is the section,
// const or not.

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, PhantomConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("source", c.source, "procedural | mesh path");
  v("unit", c.unit, "unit of a mesh file: m | mm", Choices{{"m", "mm"}});
  v("triangles", c.triangles, "AC mesh polygons");
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, DeformationLevelConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("magnitude_m", c.magnitude, "[m] measured surface-distance range", kNonNegative);
  v("frequency_hz", c.frequency_hz, "[Hz] pump rate", kPositive);
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, DeformationConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("profile", c.profile, "sine | breathing | pump", Choices{{"sine", "breathing", "pump"}});
  v("slow", c.slow, "");
  v("fast", c.fast, "");
  v("super-fast", c.super_fast, "");
  v("mixed_switch", c.mixed_switch, "progress (thirds of the targets) | time (mixed_segment_s)",
    Choices{{"progress", "time"}});
  v("mixed_segment_s", c.mixed_segment_s, "[s] mixed_switch: time: per slow / fast segment", kPositive);
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, RegistrationConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("n_m", c.n_m, "camera cloud downsample count", kPositive);
  v("n_s", c.n_s, "model cloud downsample count", kPositive);
  v("fpfh_search_radius_m", c.fpfh_search_radius, "[m]", kPositive);
  v("fpfh_normal_radius_m", c.fpfh_normal_radius, "[m]", kPositive);
  v("fpfh_first_round_only", c.fpfh_first_round_only, "reuse correspondences");
  v("affine_refinement", c.affine_refinement, "12-dof affine after the similarity (beyond the paper)");
  v("nonrigid", c.nonrigid, "BCPD++ non-rigid field per frame (beyond the paper)");
  v("dense_refinement", c.dense_refinement, "dense similarity ICP after each frame's robust solve (beyond the paper)");
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, OursConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("dibs_stretch_factor", c.dibs_stretch_factor, "", FieldRange{1.0, kUnbounded});
  v("ctg_radius_m", c.ctg_radius, "[m]", kPositive);
  v("ctg_length_m", c.ctg_length, "[m]", kNonNegative);
  v("engage_margin_m", c.engage_margin, "[m] engage at d_safe + margin (true clearance >= d_safe)", kNonNegative);
  v("predict_motion", c.predict_motion, "latency compensation: each tick uses the model predicted at its time");
  v("error_bound", c.error_bound, "engage at d_safe + m(t), the online error bound; false = engage_margin_m");
  v("error_bound_sigma", c.error_bound_sigma, "coverage k (sigmas)", kPositive);
  v("robot_tip_rms_m", c.robot_tip_rms, "[m] robot tip error RMS; 0 = robot.bias_rms_m x noise_scale", kNonNegative);
  v("error_bound_max_m", c.error_bound_max, "[m] larger: supervisor holds, then stops", kPositive);
  v("residual_radius_m", c.residual_radius, "[m] camera points near the tool for the registration term", kPositive);
  v("local_correction", c.local_correction, "correct the clearance at the tool by the local offset");
  v("d_safe_m", c.d_safe, "[m]", kPositive);
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, RydenConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("r1_m", c.r1, "[m]", kPositive);
  v("r2_m", c.r2, "[m]");  // > r1_m (validate)
  v("r3_m", c.r3, "[m]");  // > r2_m (validate)
  v("rf_m", c.rf, "[m]", kPositive);
  v("theta_deg", c.theta_deg, "[deg]", FieldRange{0.0, 90.0});
  v("stiffness_n_per_m", c.stiffness, "[N/m]", kPositive);
  v("d_safe_m", c.d_safe, "[m]", kPositive);
  v("cloud_points", c.cloud_points, "downsampled cloud size", kPositive);
  v("max_iterations", c.max_iterations, "proxy iterations per evaluation in the loop (real-time cap)", kPositive);
  v("uncapped_sample_every", c.uncapped_sample_every, "ticks between timed uncapped evaluations; 0 = never",
    kNonNegative);
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, ControllerConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("compliance", c.compliance, "S = diag(s1, s2, s3)", kPositive);
  v("sigma0_n_per_m", c.sigma0, "[N/m]", kNonNegative);
  v("sigma1_ns_per_m", c.sigma1, "[N s/m]", kNonNegative);
  v("coulomb_n", c.coulomb, "[N]", kNonNegative);
  v("transition_m", c.transition, "[m]", kPositive);
  v("min_motion_angle_deg", c.min_motion_angle_deg, "[deg]", FieldRange{0.0, 180.0});
  v("max_motion_angle_deg", c.max_motion_angle_deg, "[deg]", FieldRange{0.0, 180.0});  // > min (validate)
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, SurgeonConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("stride_max_m", c.stride_max, "[m]", kPositive);
  v("constrained_step", c.constrained_step, "stride | unit-mm | compliance-clipped",
    EnumNames<ConstrainedStep>{{{ConstrainedStep::Stride, "stride"},
                                {ConstrainedStep::UnitMillimetre, "unit-mm"},
                                {ConstrainedStep::ComplianceClipped, "compliance-clipped"}}});
  v("reset_violation_each_iteration", c.reset_violation_each_iteration, "");
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, CameraConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("width_px", c.width, "[px]", FieldRange{16.0, 8192.0});  // beyond any depth sensor
  v("height_px", c.height, "[px]", FieldRange{16.0, 8192.0});
  v("hfov_deg", c.hfov_deg, "[deg]", FieldRange{1.0, 179.0});
  v("standoff_m", c.standoff, "[m]", kPositive);
  v("latency_s", c.latency, "[s]", kNonNegative);
  v("latency_jitter_s", c.latency_jitter, "[s]", kNonNegative);
  v("sigma_z_500_m", c.sigma_z_500, "[m]", kNonNegative);
  v("min_range_m", c.min_range, "[m]", kPositive);
  v("max_range_m", c.max_range, "[m]");  // > min_range_m (validate)
  v("flying_blend_probability", c.flying_blend_probability,
    "a flying pixel (depth jump > 5 mm) is kept at a blended depth with this probability, else dropped",
    FieldRange{0.0, 1.0});
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, RobotConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("latency_s", c.latency, "[s]", kNonNegative);
  v("v_max_m_per_s", c.v_max, "[m/s]", kPositive);
  v("tau_s", c.tau, "[s]", kNonNegative);
  v("bias_rms_m", c.bias_rms, "[m]", kNonNegative);
  v("jitter_m", c.jitter, "[m]", kNonNegative);
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, CalibrationConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("pairs", c.pairs, "hand-eye point pairs", FieldRange{3.0, kUnbounded});
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, LoopConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("haptic_rate_hz", c.haptic_rate_hz, "[Hz]", FieldRange{1.0, 100000.0});  // haptics run at 1-10 kHz
  v("camera_rate_hz", c.camera_rate_hz, "[Hz]", kPositive);
  v("world_dt_s", c.world_dt, "[s]", kPositive);
  v("paper_faithful_single_loop", c.paper_faithful_single_loop, "");
  v("single_loop_period_ours_s", c.single_loop_period_ours, "[s]", kPositive);
  v("single_loop_period_ryden_s", c.single_loop_period_ryden, "[s]", kPositive);
  v("single_loop_periods_from", c.single_loop_periods_from,
    "summary.json whose measured costs set the periods; empty = as above");
  v("supervisor", c.supervisor, "safety supervisor (hold / stop / retreat; beyond the paper)");
}

/// The sections of StudyConfig in file order, each v(key, section, comment).
template <class Study, class Visitor>
void visit_sections(Study& c, Visitor&& v) {
  v("phantom", c.phantom, "");
  v("deformation", c.deformation, "");
  v("registration", c.registration, "");
  v("ours", c.ours, "");
  v("ryden", c.ryden, "");
  v("controller", c.controller, "");
  v("surgeon", c.surgeon, "");
  v("camera", c.camera, "");
  v("robot", c.robot, "");
  v("calibration", c.calibration, "");
  v("loop", c.loop, "");
  v("teleop", c.teleop, "teleoperation scenarios: mapping, rendering, simulated MTM and operator");
}

/// True for a section struct (one with a field list).
template <class T>
concept ConfigSection = requires(T& t) { visit_fields(t, [](const char*, auto&, const char*, auto&&...) {}); };

/// One experimental condition. Names used by the CLI and files: static, dynamic-slow,
/// dynamic-fast, dynamic-mixed and their teleoperated twins teleop-static, teleop-dynamic-slow,
/// teleop-dynamic-fast, teleop-dynamic-mixed (custom names allowed: lower-case letters, digits,
/// '-', '_').
struct ScenarioConfig {
  std::string name;
  /// Who moves the tool: "virtual-surgeon" (the paper's Algorithm 1) or "teleop" (a simulated
  /// operator on a simulated MTM, the constraint rendered on the hand; `StudyConfig::teleop`).
  std::string mode = "virtual-surgeon";
  std::string deformation = "static";  ///< static | slow | fast | super-fast | mixed
  std::string reference = "ref1";      ///< label of the reference trajectory (Ref1 static, Ref2 dynamic)
  double d_n = 0.01;       ///< [m] offset of the fitted circle along its normal [paper: 1 cm / 2 cm]
  int n_full = 72;         ///< reference points [paper]
  double epsilon = 0.008;  ///< [m] target-reached radius [paper: 8 mm static / 15 mm dynamic]
  /// The virtual surgeon also counts a target behind an engaged constraint as reached once its offset
  /// across the constraint's normal is below epsilon (control::VirtualSurgeonConfig::reach_when_blocked).
  /// On in the static scenario, whose Ref1 lies 10 mm off the tissue, inside the engaged distance;
  /// off in the dynamic ones, whose targets are reachable (Algorithm 1's rule alone) [R].
  bool reach_when_blocked = false;
  int runs = 0;            ///< runs per method; 0 = StudyConfig::runs_per_level [paper: static 1, dynamic 4]
  double d_safe_ours = 0.0;   ///< [m] override of ours.d_safe for this scenario; 0 = use ours.d_safe
  double d_safe_ryden = 0.0;  ///< [m] override of ryden.d_safe; 0 = use ryden.d_safe
  std::vector<std::uint64_t> seeds;  ///< explicit per-run seeds (size == runs); empty = derived from seed
  bool operator==(const ScenarioConfig&) const = default;
};

/// The whole study.
struct StudyConfig {
  std::uint64_t seed = 1;     ///< base seed; per-run seeds are derived (run_seed) unless listed
  int runs_per_level = 12;    ///< runs per method of each scenario whose `runs` is 0 [paper: 4; 12 give the
                              ///< Welch tests of the checks their power]
  double timeout = 180.0;     ///< [s] simulated run timeout (a run ends when all targets are reached); the simulated arm is ~10x faster than the paper's hardware runs (4-10 min) [A]
  double noise_scale = 1.0;   ///< [-] multiplies every sensor/robot noise SD [A]
  std::vector<Method> methods{Method::Ours, Method::Ryden};
  std::vector<ScenarioConfig> scenarios;  ///< in run order; default: the four paper scenarios
  PhantomConfig phantom;
  DeformationConfig deformation;
  RegistrationConfig registration;
  OursConfig ours;
  RydenConfig ryden;
  ControllerConfig controller;
  SurgeonConfig surgeon;
  CameraConfig camera;
  RobotConfig robot;
  CalibrationConfig calibration;
  LoopConfig loop;
  TeleopStudyConfig teleop;
  /// Equality of every field (exact for doubles); used by the round-trip tests.
  bool operator==(const StudyConfig&) const = default;
};

/// The built-in scenario `name` (static, dynamic-slow, dynamic-fast, dynamic-mixed, and each with
/// the prefix "teleop-"), or nullopt.
[[nodiscard]] std::optional<ScenarioConfig> builtin_scenario(std::string_view name);
/// The paper's study: the four built-in scenarios, both methods, Sec. III-F parameters; then their
/// four teleoperated twins (beyond the paper).
[[nodiscard]] StudyConfig default_study_config();

/// Parses YAML text (see config/study.yaml for every key). `origin` names the source in errors.
/// Throws ConfigError.
[[nodiscard]] StudyConfig parse_study_config(const std::string& yaml_text,
                                             const std::string& origin = "<string>");
/// Reads and parses a YAML file. Throws ConfigError (missing/unreadable file included).
[[nodiscard]] StudyConfig load_study_config(const std::string& path);
/// The text of a config file (an empty file is an empty string); ConfigError for a missing,
/// unreadable or special file (directory, FIFO, device, socket).
[[nodiscard]] std::string read_config_text(const std::string& path);
/// Throws ConfigError when a map of the YAML text repeats a key (`origin:LINE: key 'k' is given
/// twice (first at line L)`), or on a syntax error. Used by every YAML loader of the study.
void check_unique_keys(const std::string& yaml_text, const std::string& origin);
/// Semantic checks of a whole config (ranges, duplicate scenario names, seeds size, ...). Empty
/// string when valid, else a one-line reason naming the key and value. Run after CLI overrides.
[[nodiscard]] std::string validate(const StudyConfig& config);

/// Every key, with unit comments, in the format parse_study_config reads.
[[nodiscard]] std::string to_yaml(const StudyConfig& config);
/// Writes to_yaml(config) to `path`. Throws ConfigError when the file cannot be written.
void save_yaml(const StudyConfig& config, const std::string& path);

/// Scenario by name, or nullptr.
[[nodiscard]] const ScenarioConfig* find_scenario(const StudyConfig& config, std::string_view name);
/// Runs per method for a scenario (resolves runs == 0 to runs_per_level).
[[nodiscard]] int effective_runs(const StudyConfig& config, const ScenarioConfig& scenario);
/// d_safe [m] a method uses in a scenario (scenario override, else the method's value).
/// [s] The constraint loop's period for a method: 1 / haptic_rate_hz in the multi-rate design, the
/// method's single-loop iteration period when `loop.paper_faithful_single_loop` is set.
[[nodiscard]] double loop_period(const StudyConfig& config, Method m);
[[nodiscard]] double effective_d_safe(const StudyConfig& config, const ScenarioConfig& scenario, Method m);
/// [m] The distance at which the method's controller engages: effective_d_safe; for ours with
/// `ours.error_bound` the pipeline adds the online bound m(t) on top of it, and without it
/// `ours.engage_margin` in a deforming scenario (the static trials then engage at d_safe).
[[nodiscard]] double engage_distance(const StudyConfig& config, const ScenarioConfig& scenario, Method m);
/// Seed of run `run` (1-based) of a scenario: the listed seed, else derive_seed(seed, hash(name), run).
/// The same for both methods, so each method sees the same phantom / noise realisation.
[[nodiscard]] std::uint64_t run_seed(const StudyConfig& config, const ScenarioConfig& scenario, int run);

/// Sets loop.single_loop_period_ours / _ryden from the `costs` of the summary.json named by
/// loop.single_loop_periods_from (no-op when it is empty), rounded up to whole multiples of
/// loop.world_dt. Returns a JSON-ready note of what it did. Throws ConfigError when the file is
/// missing, unreadable or lacks the costs.
struct LoopPeriods {
  std::string source = "config";  ///< "config" | "measured"
  std::string from;               ///< the summary.json used (measured)
  double ours_s = 0.0, ryden_s = 0.0;           ///< the periods in force [s]
  double ours_measured_s = 0.0, ryden_measured_s = 0.0;  ///< before rounding to world steps [s]
};
LoopPeriods resolve_loop_periods(StudyConfig& config);


}  // namespace frdac::experiment
