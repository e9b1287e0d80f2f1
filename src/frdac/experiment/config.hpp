#pragma once
/// @file config.hpp
/// The study configuration: every parameter of the paper's Sec. III-F plus the testbed's modelling
/// assumptions ([A]; [R] marks our reconstructions, docs/GLOSSARY.md), in one struct with defaults,
/// read from / written to YAML.
///
/// Contract:
///  - SI units inside (m, s, N, Hz, rad); the YAML gives angles in degrees (`theta_deg`), converted
///    on reading and writing. YAML keys carry their unit as a suffix (`d_safe_m`).
///  - Each parameter is declared once, in its stage's own struct: a section holds the stage's config
///    (sim::CameraConfig, sim::PsmConfig, control::RydenConfig, control::DissipativeConfig,
///    pipeline::ErrorBoundConfig, pipeline::TeleopConfig, pipeline::SupervisorConfig,
///    registration::TrackerConfig, sim::MtmDeviceConfig, sim::OperatorConfig, sim::CalibrationConfig,
///    phantom::PhantomConfig, phantom::DeformationConfig, control::VirtualSurgeonConfig)
///    and splices in its `visit_fields` (declared next to it, core/config_fields.hpp), beside the
///    study's own fields. Reading, YAML output and the range checks are generated from those lists;
///    `==` is `= default`. Cross-field checks (r2 > r1, ...) are written out in `validate`.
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

#include "frdac/control/dissipative_controller.hpp"
#include "frdac/control/ryden_proxy.hpp"
#include "frdac/control/virtual_surgeon.hpp"
#include "frdac/core/config_fields.hpp"
#include "frdac/pipeline/error_bound.hpp"
#include "frdac/pipeline/method.hpp"
#include "frdac/pipeline/supervisor.hpp"
#include "frdac/pipeline/teleop_config.hpp"
#include "frdac/registration/tracker.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/phantom.hpp"
#include "frdac/sim/depth_camera.hpp"
#include "frdac/sim/hand_eye.hpp"
#include "frdac/sim/mtm.hpp"
#include "frdac/sim/psm.hpp"

namespace frdac::experiment {

/// Thrown by the loaders; the message names the file (or origin), the key and the value.
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// The two compared methods (pipeline/method.hpp) and the virtual surgeon's step rule
/// (control/virtual_surgeon.hpp): one enum per concept, named here for the study's code.
using pipeline::kAllMethods;
using pipeline::Method;
using pipeline::method_name;
using pipeline::parse_method;
using control::ConstrainedStep;
using control::constrained_step_name;

// The field lists (`visit_fields`) use the vocabulary of core/config_fields.hpp. A section that is
// a stage's own config (or splices one in) takes that stage's field list, declared next to the
// stage's struct: a parameter added there is read, written, range-checked and compared here with
// no further code.

/// Registration (paper Sec. III-D2, III-F).
struct RegistrationConfig {
  int n_m = 8000;                     ///< camera cloud uniformly downsampled to N_m points [paper]
  int n_s = 8000;                     ///< model cloud uniformly downsampled to N_s points [paper]
  double fpfh_search_radius = 0.02;   ///< [m] FPFH feature search radius [paper]
  double fpfh_normal_radius = 0.06;   ///< [m] FPFH normal-estimation radius [paper]
  bool nonrigid = false;              ///< BCPD++ field per frame after the tracker; the mesh and the reference follow it [R]
  /// The tracker's parameters (registration/tracker.hpp): features once and correspondences reused
  /// [paper II-A]; dense similarity ICP on every frame's re-solve (beyond the paper); the study's
  /// choice: no affine refinement (the paper's TEASER++ similarity, steadier frame to frame on a
  /// one-sided view) [R]. Its feature radii are set from the two above.
  registration::TrackerConfig tracker = [] {
    registration::TrackerConfig t;
    t.refine_affine = false;
    return t;
  }();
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
  /// The online error bound m(t) (pipeline/error_bound.hpp, its parameters and field list): the
  /// constraint engages at d_safe + the controller's give + m(t) in every scenario; bound.enabled
  /// false: the fixed engage_margin (deforming scenarios; the static trials then engage at d_safe, as
  /// in the paper) [R]. The study's choices: the bound on, and robot_tip_rms 0 = robot.bias_rms x
  /// noise_scale (the simulated arm's documented bias); the rest are the stage's defaults.
  pipeline::ErrorBoundConfig bound = [] {
    pipeline::ErrorBoundConfig b;
    b.enabled = true;
    b.robot_tip_rms = 0.0;
    return b;
  }();
  bool operator==(const OursConfig&) const = default;
};

/// Rydén & Chizeck proxy baseline (paper Sec. III-F, Table I).
struct RydenConfig {
  /// The proxy's own parameters (control/ryden_proxy.hpp) [paper]; the loop caps its iterations per
  /// evaluation (the proxy carries over to the next tick): the stage's real-time preset (200). The
  /// paper's evaluation is uncapped; see uncapped_sample_every.
  control::RydenConfig proxy = control::RydenConfig::realtime();
  double d_safe = 0.008;        ///< [m] safety distance [paper]: the threshold the metrics count against (the proxy keeps rf from every point)
  int cloud_points = 1000;      ///< downsampled tissue cloud size for the proxy [paper Table I]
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
  /// The dissipative controller's parameters (control/dissipative_controller.hpp) [paper]; its
  /// d_safe is the study's engagement distance.
  control::DissipativeConfig dissipative;
  bool operator==(const ControllerConfig&) const = default;
};

/// Virtual surgeon (paper Algorithm 1; what it leaves open: docs/control.md, 2).
struct SurgeonConfig {
  /// The surgeon's parameters (control/virtual_surgeon.hpp): the longest step stride_max [A] (the
  /// study's hand speed is one stride per camera period, or per iteration of the single loop) and
  /// the constrained step's length rule [A].
  control::VirtualSurgeonConfig virtual_surgeon;
  bool reset_violation_each_iteration = true;   ///< Algorithm 1 never resets it; default resets [A]
  bool operator==(const SurgeonConfig&) const = default;
};

/// Depth camera (paper Sec. III-B; the rest [A], docs/sim.md "Depth camera").
struct CameraConfig {
  /// The sensor's parameters (sim/depth_camera.hpp: resolution, FOV, range, noise); its seed and
  /// noise scale are set per run.
  sim::CameraConfig sensor;
  double standoff = 0.55;          ///< [m] camera to phantom surface, paper: 0.5–0.6 m
  double latency = 0.060;          ///< [s] capture-to-delivery latency [A]
  double latency_jitter = 0.005;   ///< [s] ± uniform jitter [A]
  bool operator==(const CameraConfig&) const = default;
};

/// Simulated PSM (docs/sim.md "PSM", all [A]).
struct RobotConfig {
  /// The arm's parameters (sim/psm.hpp); its time step, tool radius, seed and noise scale are set
  /// per run. The study's choice: a 2 mm tip bias RMS (the arm's own default is 1.5 mm).
  sim::PsmConfig arm = [] {
    sim::PsmConfig a;
    a.bias_rms = 0.002;
    return a;
  }();
  bool operator==(const RobotConfig&) const = default;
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
  /// The safety supervisor (pipeline/supervisor.hpp: hold / stop / retreat on stale, failed or
  /// implausible data; beyond the paper). enabled false: every tick uses the newest model whatever
  /// its age (non-finite data still gives zero force and no motion).
  pipeline::SupervisorConfig supervisor;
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
  /// The model's parameters (phantom/deformation.hpp: the profile sine | breathing | pump [A], the
  /// time-driven mixed segment); level, frequency and amplitude come from the scenario and the levels below.
  phantom::DeformationConfig model;
  DeformationLevelConfig slow{0.00243, 1.0};        ///< [paper 2.43 mm; rate A]
  DeformationLevelConfig fast{0.00364, 1.5};        ///< [paper 3.64 mm; rate A]
  DeformationLevelConfig super_fast{0.00480, 2.0};  ///< [paper 4.80 mm; rate A]
  /// How the mixed level moves slow -> fast -> super fast: "progress" (at a third and two thirds of
  /// the run's targets, so every run shows all three at any speed) or "time" (model.mixed_segment_s
  /// each). Either way the switch waits for the next rest phase of the profile, so the surface is
  /// continuous.
  std::string mixed_switch = "progress";
  bool operator==(const DeformationConfig&) const = default;
};

/// The phantom whose surface is protected.
struct PhantomConfig {
  std::string source = "procedural";  ///< "procedural" or a mesh file path (.ply/.stl/.obj)
  std::string unit = "m";             ///< unit of a mesh file: m | mm
  /// The procedural phantom's parameters (phantom/phantom.hpp; triangles: the AC mesh polygon count
  /// [paper Table I]).
  phantom::PhantomConfig procedural;
  bool operator==(const PhantomConfig&) const = default;
};

/// Haptic teleoperation scenarios (docs/teleop.md): the console mapping and force rendering
/// (pipeline/teleop_config.hpp), the simulated MTM and operator (sim/mtm.hpp), each with its
/// stage's field list.
struct TeleopStudyConfig {
  pipeline::TeleopConfig console;  ///< `enabled` follows the scenario's mode
  sim::MtmDeviceConfig mtm;
  sim::OperatorConfig hand;        ///< its period and seed are set per run
  int substeps = 10;               ///< device / arm integration steps per world step
  bool operator==(const TeleopStudyConfig&) const = default;
};

/// The field list of TeleopStudyConfig: v(key, member, comment, range) for numbers, v(key, member,
/// comment) for flags. `Config` is TeleopStudyConfig, const or not.
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, TeleopStudyConfig>
void visit_fields(Config& c, Visitor&& v) {
  visit_fields(c.console, v);
  visit_fields(c.mtm, v);
  visit_fields(c.hand, v);
  v("substeps", c.substeps, "device / arm integration steps per world step", FieldRange{1.0, 1000.0});
}

// The field lists of the other sections (see "Field descriptors" above). `Config` is the section,
// const or not.

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, PhantomConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("source", c.source, "procedural | mesh path");
  v("unit", c.unit, "unit of a mesh file: m | mm", Choices{{"m", "mm"}});
  visit_fields(c.procedural, v);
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
  visit_fields(c.model, v);
  v("slow", c.slow, "");
  v("fast", c.fast, "");
  v("super-fast", c.super_fast, "");
  v("mixed_switch", c.mixed_switch, "progress (thirds of the targets) | time (mixed_segment_s)",
    Choices{{"progress", "time"}});
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, RegistrationConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("n_m", c.n_m, "camera cloud downsample count", kPositive);
  v("n_s", c.n_s, "model cloud downsample count", kPositive);
  v("fpfh_search_radius_m", c.fpfh_search_radius, "[m]", kPositive);
  v("fpfh_normal_radius_m", c.fpfh_normal_radius, "[m]", kPositive);
  visit_fields(c.tracker, v);
  v("nonrigid", c.nonrigid, "BCPD++ non-rigid field per frame (beyond the paper)");
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, OursConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("dibs_stretch_factor", c.dibs_stretch_factor, "", FieldRange{1.0, kUnbounded});
  v("ctg_radius_m", c.ctg_radius, "[m]", kPositive);
  v("ctg_length_m", c.ctg_length, "[m]", kNonNegative);
  v("engage_margin_m", c.engage_margin, "[m] engage at d_safe + margin (true clearance >= d_safe)", kNonNegative);
  v("predict_motion", c.predict_motion, "latency compensation: each tick uses the model predicted at its time");
  visit_fields(c.bound, v);
  v("d_safe_m", c.d_safe, "[m]", kPositive);
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, RydenConfig>
void visit_fields(Config& c, Visitor&& v) {
  visit_fields(c.proxy, v);
  v("d_safe_m", c.d_safe, "[m]", kPositive);
  v("cloud_points", c.cloud_points, "downsampled cloud size", kPositive);
  v("uncapped_sample_every", c.uncapped_sample_every, "ticks between timed uncapped evaluations; 0 = never",
    kNonNegative);
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, ControllerConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("compliance", c.compliance, "S = diag(s1, s2, s3)", kPositive);
  visit_fields(c.dissipative, v);
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, SurgeonConfig>
void visit_fields(Config& c, Visitor&& v) {
  visit_fields(c.virtual_surgeon, v);
  v("reset_violation_each_iteration", c.reset_violation_each_iteration, "");
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, CameraConfig>
void visit_fields(Config& c, Visitor&& v) {
  visit_fields(c.sensor, v);
  v("standoff_m", c.standoff, "[m]", kPositive);
  v("latency_s", c.latency, "[s]", kNonNegative);
  v("latency_jitter_s", c.latency_jitter, "[s]", kNonNegative);
}

template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, RobotConfig>
void visit_fields(Config& c, Visitor&& v) {
  visit_fields(c.arm, v);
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
  visit_fields(c.supervisor, v);
}

/// The top-level keys of StudyConfig as a field list (`TopLevelFields<const StudyConfig>{c}` for
/// reading it); the scenarios and the sections follow in the file.
template <class Study>
struct TopLevelFields {
  Study& c;
};
template <class Study, class Visitor>
void visit_fields(TopLevelFields<Study> t, Visitor&& v) {
  v("seed", t.c.seed, "base seed; per-run seeds derived from it");
  v("runs_per_level", t.c.runs_per_level, "runs per method for scenarios with runs: 0", FieldRange{1.0, kUnbounded});
  v("timeout_s", t.c.timeout, "[s] simulated run timeout", kPositive);
  v("noise_scale", t.c.noise_scale, "multiplies every noise SD", kNonNegative);
  v("methods", t.c.methods, "ours | ryden");  // at least one, none twice (validate)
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

/// The field list of a scenario (a map under `scenarios.<name>`; its name and the `base` key of a
/// custom scenario are read and written by hand).
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, ScenarioConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("mode", c.mode, "virtual-surgeon | teleop", Choices{{"virtual-surgeon", "teleop"}});
  v("deformation", c.deformation, "static | slow | fast | super-fast | mixed",
    Choices{{"static", "slow", "fast", "super-fast", "mixed"}});
  v("reference", c.reference, "reference trajectory label", Choices{{"ref1", "ref2"}});
  v("d_n_m", c.d_n, "[m] circle offset along its normal", kNonNegative);
  v("n_full", c.n_full, "reference points", FieldRange{3.0, kUnbounded});
  v("epsilon_m", c.epsilon, "[m] target reached when |P_tar - P_tip| < epsilon", kPositive);
  v("reach_when_blocked", c.reach_when_blocked, "also reached behind an engaged constraint within epsilon across its normal");
  v("runs", c.runs, "runs per method; 0 = runs_per_level", kNonNegative);
  v("d_safe_ours_m", c.d_safe_ours, "[m] 0 = ours.d_safe_m", kNonNegative);
  v("d_safe_ryden_m", c.d_safe_ryden, "[m] 0 = ryden.d_safe_m", kNonNegative);
  v("seeds", c.seeds, "explicit per-run seeds; [] = derived");  // one per run (validate)
}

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
  sim::CalibrationConfig calibration;  ///< hand-eye calibration (sim/hand_eye.hpp; pairs [paper Sec. III-D1])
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
/// `ours.bound.enabled` the pipeline adds the online bound m(t) on top of it, and without it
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
