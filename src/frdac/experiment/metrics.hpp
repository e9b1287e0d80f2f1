#pragma once
/// @file metrics.hpp
/// Per-tick log records, per-run metrics and the study summary, as the paper defines them
/// (Sec. IV, Tables I–III; where it is ambiguous: docs/experiment.md, "Paper ambiguities handled
/// here"). File layout, CSV columns and metric definitions: docs/experiment.md.
///
/// Contract:
///  - SI units inside (m, s, N). Files: per-tick CSV in SI (column names carry the unit:
///    `_m`, `_s`, `_us`, `_ms`, `_n`); JSON summaries in mm / ms / s / Hz (keys carry the unit).
///  - Frames: `tip_R`, `target_R`, `force_R` are in the PSM base frame R (the frame the pipeline
///    commands in). The metrics are frame-invariant distances.
///  - The caller (pipeline) supplies what only it can know per tick: the method's own d_phantom
///    (ours: DIBS d_min; Rydén: tip to nearest downsampled cloud point), the true-surface clearance,
///    the timings. d_traj is computed here from tip and target, so its definition lives in one place.
///  - `RunLog::add` does not allocate while the reserved capacity lasts (reserve at construction);
///    nothing here locks, logs or throws on the per-tick path. File writers throw `MetricsError`
///    naming the file; NaN means "not measured on this tick" and is written as `nan` (CSV) / null (JSON).

#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "frdac/core/types.hpp"
#include "frdac/experiment/config.hpp"
#include "frdac/experiment/statistics.hpp"

namespace frdac::experiment {

struct MetricsError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline constexpr double kNotMeasured = std::numeric_limits<double>::quiet_NaN();

/// What the constraint loop did on a tick (written by name in the CSV `state` column).
enum class TickState : std::uint8_t {
  Free = 0,         ///< no violation: free step towards the target
  Constrained = 1,  ///< violation detected: step from S·F_AC
  Holding = 2,      ///< supervisor: holding the last good model (stale/failed update)
  Stopped = 3,      ///< supervisor: robot stopped
};
[[nodiscard]] std::string_view tick_state_name(TickState s);

/// One control iteration = one point P_i of the actual tip trajectory (paper n_points).
struct TickRecord {
  double t_s = 0.0;                        ///< [s] run clock since run start (simulated, or wall in real-time mode)
  double wall_s = kNotMeasured;            ///< [s] wall clock since run start
  int target_index = 0;                    ///< 0-based index i of the current target on the reference
  Vec3 tip_R = Vec3::Zero();               ///< [m] reported tip P_tip (from joint values) in R
  Vec3 target_R = Vec3::Zero();            ///< [m] current target Q_i = P_tar on the updated reference in R
  double d_phantom_m = kNotMeasured;       ///< [m] method's own distance (ours: DIBS d_min; Rydén: tip-to-cloud)
  double d_traj_polyline_m = kNotMeasured; ///< [m] tip to the closed polygon of the updated reference (the curve the
                                           ///< method tracked this tick); JSON `d_traj_curve_mm`
  double clearance_true_m = kNotMeasured;  ///< [m] signed distance true tool -> true deformed surface (< 0 inside)
  bool violation = false;                  ///< the method's own violation flag (ours d_min <= d_safe; Rydén HIP != proxy)
  double ac_eval_s = kNotMeasured;         ///< [s] CPU time of this tick's AC evaluation (proximity query / proxy update)
  double registration_s = kNotMeasured;    ///< [s] registration time of the model first used on this tick, else NaN
  double update_latency_s = kNotMeasured;  ///< [s] frame arrival -> first tick using its model (on that tick), else NaN
  double tick_cost_s = kNotMeasured;       ///< [s] wall time of the whole tick (query + controller + command)
  Vec3 force_R = Vec3::Zero();             ///< [N] F_AC in R (zero when free)
  TickState state = TickState::Free;
  std::uint8_t level = 0;                  ///< deformation level: 0 static, 1 slow, 2 fast, 3 super-fast
  double deform_s = kNotMeasured;          ///< deformation phase s(t) in [0, 1] (ground truth)
  std::uint8_t region = 255;               ///< phantom::Region of the true surface point nearest the tool, 255 unknown
  /// [m] the method's own clearance of the tool, comparable with clearance_true_m: ours the DIBS
  /// capsule-to-model d_min (the query cut-off when nothing was in range); Rydén the tip's distance
  /// to the nearest cloud point minus the CTG radius (the clearance its proxy acts on).
  double model_clearance_m = kNotMeasured;
  double ac_eval_uncapped_s = kNotMeasured;  ///< [s] Rydén: a sampled uncapped proxy evaluation (NaN elsewhere)
  std::uint32_t proxy_iterations = 0;        ///< Rydén: iterations of the loop's (capped) evaluation
  std::uint32_t proxy_iterations_uncapped = 0;  ///< Rydén: iterations of the sampled uncapped evaluation
  double cloud_prep_s = kNotMeasured;        ///< [s] Rydén: downsample + k-d tree of the cloud first used on this tick
  /// [m] ours: the margin the constraint engaged with beyond d_safe on this tick: the online error
  /// bound m(t), or the fixed engage margin; and the bound's terms (1-D sigmas, NaN when fixed).
  double margin_m = kNotMeasured;
  double margin_registration_bias_m = kNotMeasured, margin_registration_m = kNotMeasured;
  double margin_calibration_m = kNotMeasured, margin_motion_m = kNotMeasured, margin_robot_m = kNotMeasured;
  double margin_give_m = kNotMeasured;  ///< the controller's give: engaged at d_safe + give + margin_m (bound only)
  double local_offset_m = kNotMeasured;  ///< the local refit o_k, already in model_clearance_m (bound only)
  /// Teleoperation (NaN otherwise): the fade gain of the force for the hand, that force [N] in the
  /// MTM frame, and the energy delivered to the operator at the MTM port so far [J].
  double force_gain = kNotMeasured;
  Vec3 force_mtm = Vec3::Constant(kNotMeasured);
  double mtm_port_energy_J = kNotMeasured;
};

/// Ticks count towards the model error at the tool while the true clearance is below this [m].
inline constexpr double kModelErrorWindow = 0.030;
/// The name of a TickRecord::level code ("static", "slow", "fast", "super-fast"; "unknown" else).
[[nodiscard]] std::string_view level_code_name(std::uint8_t level);

/// Fixed facts of a run, set by the caller before it starts.
struct RunInfo {
  std::string scenario;                 ///< scenario name (static, dynamic-slow, ...)
  Method method = Method::Ours;
  int run = 1;                          ///< 1-based run number within the scenario
  std::uint64_t seed = 0;
  double d_safe = 0.010;                ///< [m] d_safe the method used (violations_true_surface counts below it)
  int n_full = 72;                      ///< reference points
  double epsilon = 0.008;               ///< [m] target-reached radius
  std::string clock = "simulated";      ///< "simulated" | "wall": what t_s measures
  std::string loop_mode = "multi-rate"; ///< "multi-rate" | "single-loop"
  double fpfh_s = kNotMeasured;         ///< [s] first-round FPFH extraction time, camera side (ours only)
  double fpfh_model_s = kNotMeasured;   ///< [s] model-side FPFH, once before the run (ours only, offline)
  std::size_t proxy_max_iterations = 0;           ///< Rydén: the loop's cap
  std::size_t proxy_max_iterations_uncapped = 0;  ///< Rydén: the sampled uncapped evaluation's limit
  std::size_t ac_model_size = 0;        ///< AC evaluation size: mesh polygons (ours) / cloud points (Rydén)
  std::size_t registration_source = 0;  ///< registration size (source points), 0 = none
  std::size_t registration_target = 0;  ///< registration size (target points), 0 = none
  /// [m] the method's engagement reach as a true clearance of the tool capsule: ours d_safe (+ the
  /// engagement margin when the tissue deforms); Rydén r_f + r2 - CTG radius (its proxy is free
  /// beyond r_f + r2 of every cloud point, measured from the tip, and the tip is at least the capsule
  /// radius farther from the surface than the capsule): 8 + 5.01 - 5 = 8.01 mm. The count is against
  /// the measured tip, the truth uses the true tip: the 3 mm slack also absorbs the robot's tip bias
  /// (1.5 mm RMS) and the calibration. NaN = not known (no false-constraint count).
  double engage_clearance = kNotMeasured;
};

/// A constrained tick is counted as a *false constraint* when the true clearance exceeds the
/// method's engagement reach by more than this [m]: the surface the method reacted to was not the
/// tissue (Rydén: a cloud point off the surface, the paper's Fig. 9; ours: model error).
inline constexpr double kFalseConstraintSlack = 0.003;

enum class Termination : std::uint8_t {
  Completed = 0,  ///< the last target was reached
  Timeout = 1,    ///< the run hit StudyConfig::timeout
  Stopped = 2,    ///< the supervisor stopped the robot
  Error = 3,      ///< the run could not proceed (reason says why)
};
[[nodiscard]] std::string_view termination_name(Termination t);

/// What a teleoperated run measured at the MTM (docs/teleop.md). Energies in J, positive = delivered
/// to the operator.
struct TeleopRunStats {
  bool teleop = false;                  ///< the run was teleoperated (the fields below are meaningful)
  double mtm_port_max_prefix_energy = kNotMeasured;  ///< max over prefixes of the port's net energy (<= 0: passive)
  double mtm_port_net_energy = kNotMeasured;         ///< rendered force's work on the hand less the device damping
  double operator_work_against_constraint = kNotMeasured;  ///< -sum F_mtm . dx_mtm
  double servo_cf_rate_hz = kNotMeasured;            ///< force commands per second of run time
  std::size_t servo_cf_commands = 0;
  std::size_t backstop_ticks = 0;       ///< ticks whose PSM goal the backstop moved
  double max_force_mtm = 0.0;           ///< [N] largest force sent to the hand
  double damping_bound_ratio = kNotMeasured;  ///< device damping / the sufficient bound s^2 (sigma0 T + 2 sigma1)
};

/// How the run ended (set by the caller once).
struct RunEnd {
  Termination termination = Termination::Error;
  std::string reason;             ///< one line; empty for Completed
  double run_time_s = 0.0;        ///< [s] run clock at the end (paper Tables II–III "run time")
  double wall_time_s = 0.0;       ///< [s] wall time of the whole run
  int targets_reached = 0;        ///< targets reached (<= n_full)
  int targets_reached_blocked = 0;  ///< of those, counted by the surgeon's blocked rule (reach_when_blocked)
  /// Measured constraint-loop rate [Hz] when the log is decimated (e.g. one record per surgeon step
  /// while the haptic loop runs at 1 kHz); NaN = compute from the logged tick stamps.
  double haptic_rate_hz = kNotMeasured;
  std::size_t haptic_ticks = 0;   ///< constraint-loop iterations run (0 = the logged ticks)
  TeleopRunStats teleop;
};

/// The metrics of one phase of a run: `approach` (home pose until the first target is reached:
/// ticks with target_index 0) or `tracking` (the rest, target_index >= 1).
struct PhaseMetrics {
  std::size_t n_points = 0;        ///< ticks in the phase
  double start_s = 0.0;            ///< [s] run clock at the phase start
  double run_time_s = 0.0;         ///< [s] phase duration (tracking: until the run ended)
  Description d_traj, d_traj_curve, d_phantom, clearance_true;  ///< [m]
  std::size_t ticks_below_d_safe_true = 0;
  [[nodiscard]] nlohmann::json to_json() const;
};

/// Per-run metrics (SI). Built by RunLog::metrics(); written by to_json in mm / ms.
struct RunMetrics {
  RunInfo info;
  RunEnd end;
  bool completed = false;
  std::size_t n_points = 0;        ///< ticks logged = points on the actual tip trajectory
  Description d_traj;              ///< [m] |P_i - Q_i| per tick (paper: mean = d_traj)
  Description d_traj_polyline;     ///< [m] tip to the closed updated reference polygon (variant; n = 0 if not supplied)
  Description d_phantom;           ///< [m] method's own distance (paper d_phantom = mean)
  Description clearance_true;      ///< [m] signed true clearance
  std::size_t violations_true_surface = 0;  ///< ticks with clearance_true < d_safe
  double below_d_safe_duration_s = 0.0;     ///< [s] summed tick intervals with clearance_true < d_safe
  std::size_t penetration_ticks = 0;        ///< ticks with clearance_true < 0
  double penetration_duration_s = 0.0;      ///< [s]
  std::size_t constrained_ticks = 0;        ///< ticks whose own violation flag was set
  std::size_t false_constraint_ticks = 0;   ///< constrained with clearance_true > engage_clearance + kFalseConstraintSlack
  std::size_t holding_ticks = 0;            ///< supervisor holding ticks
  std::size_t stopped_ticks = 0;            ///< supervisor stopped ticks
  Description ac_eval;             ///< [s] AC evaluation time per tick
  Description registration;        ///< [s] registration time per model update
  Description update_latency;      ///< [s] frame arrival -> constraint use
  Description tick_interval;       ///< [s] successive t_s differences (jitter = sd, p99)
  Description tick_cost;           ///< [s] wall time per tick
  /// paper Table I: 1 / (mean registration + mean AC evaluation), each method charged what it does:
  /// ours registration + DIBS; Rydén no registration (its runs register only to move the reference,
  /// the virtual surgeon's harness) + the uncapped proxy when sampled, else the capped one; 0 if neither
  double frequency_hz = 0.0;
  double haptic_rate_hz = 0.0;     ///< RunEnd::haptic_rate_hz if given, else (n - 1) / (t_last - t_first) on the run clock
  double time_per_point_s = 0.0;   ///< run_time / n_points (paper: ~2.2 s ours, ~2.7 s Rydén on hardware)
  PhaseMetrics approach, tracking;
  bool reached_first_target = false;  ///< tracking is non-empty
  /// [m] |model_clearance - clearance_true| over the ticks with clearance_true < kModelErrorWindow:
  /// how far the constraint's own picture of the tool's clearance can be trusted.
  Description model_error;
  Description ac_eval_uncapped;    ///< [s] Rydén: sampled uncapped evaluations
  Description cloud_prep;          ///< [s] Rydén: per new cloud
  Description proxy_iterations, proxy_iterations_uncapped;
  std::vector<std::string> levels_seen;  ///< level names in order of first appearance in the ticks
  /// Rydén: 1 / mean capped AC evaluation (the study loop's evaluation); ours: = frequency_hz.
  double frequency_capped_hz = 0.0;
  /// Ours: of the ticks within kModelErrorWindow of the true surface with a margin, those whose
  /// model error |model_clearance - clearance_true| exceeded the margin (the bound missed), and all.
  std::size_t margin_miss_ticks = 0, margin_ticks = 0;
  Description margin;              ///< [m] margin_m over the run

  [[nodiscard]] nlohmann::json to_json() const;
};

/// RunInfo for run `run` (1-based) of `scenario` with `method`: name, seed (run_seed), effective
/// d_safe, n_full, epsilon and loop mode from the config. Timing/size fields are left for the caller.
[[nodiscard]] RunInfo make_run_info(const StudyConfig& config, const ScenarioConfig& scenario, Method method, int run);

/// 1/(registration + mean AC evaluation) [Hz], the paper's Table I frequency; 0 when both are 0.
[[nodiscard]] double paper_frequency_hz(double mean_registration_s, double mean_ac_eval_s);

/// Distance [m] from p to the closed polygon through `ref` (segment ref[k] -> ref[k+1], last -> first).
/// Brute force O(n); 0 points -> +inf, 1 point -> point distance.
[[nodiscard]] double distance_to_closed_polyline(const Vec3& p, std::span<const Vec3> ref);
/// Distance [m] from p to the nearest point of `cloud` (brute force; the Rydén d_phantom definition,
/// for tests and reference; the pipeline may use a k-d tree). Empty -> +inf.
[[nodiscard]] double nearest_point_distance(const Vec3& p, std::span<const Vec3> cloud);

/// Accumulates the ticks of one run and turns them into metrics and files.
class RunLog {
 public:
  /// `reserve_ticks`: expected number of ticks (e.g. timeout * rate), preallocated.
  explicit RunLog(RunInfo info, std::size_t reserve_ticks = 0);

  /// Appends one tick. No allocation while size() < capacity(); never throws except std::bad_alloc.
  void add(const TickRecord& tick) { ticks_.push_back(tick); }
  /// Records how the run ended (call once, after the last tick).
  void finish(const RunEnd& end) { end_ = end; finished_ = true; }

  [[nodiscard]] const RunInfo& info() const { return info_; }
  /// Replaces the run's facts (e.g. timings known only once the run has started).
  void set_info(RunInfo info) { info_ = std::move(info); }
  [[nodiscard]] const RunEnd& end() const { return end_; }
  [[nodiscard]] bool finished() const { return finished_; }
  [[nodiscard]] const std::vector<TickRecord>& ticks() const { return ticks_; }
  [[nodiscard]] std::size_t size() const { return ticks_.size(); }
  [[nodiscard]] std::size_t capacity() const { return ticks_.capacity(); }

  /// Per-tick d_traj = |tip_R - target_R| [m].
  [[nodiscard]] std::vector<double> d_traj_samples() const;
  /// Per-tick d_phantom [m] (NaN ticks dropped).
  [[nodiscard]] std::vector<double> d_phantom_samples() const;

  /// All per-run metrics. A log without finish() is treated as Termination::Error "not finished".
  [[nodiscard]] RunMetrics metrics() const;

  /// Writes the per-tick CSV (columns: kCsvColumns). Throws MetricsError.
  void write_csv(const std::string& path) const;
  /// Writes metrics().to_json() (pretty, 2-space indent). Throws MetricsError.
  void write_json(const std::string& path) const;
  /// Creates DIR/runs/<scenario>/<method>/ and writes run<k>.csv and run<k>.json there.
  void write_files(const std::string& study_dir) const;

 private:
  RunInfo info_;
  RunEnd end_;
  bool finished_ = false;
  std::vector<TickRecord> ticks_;
};

/// Per-tick CSV header, in column order (documented in docs/experiment.md).
[[nodiscard]] const std::vector<std::string_view>& csv_columns();

/// DIR/runs/<scenario>/<method>/run<k> (no extension).
[[nodiscard]] std::string run_file_stem(const std::string& study_dir, std::string_view scenario, Method method, int run);

/// Writes a reference trajectory (rest state, frame R) as CSV `index,x_m,y_m,z_m` to
/// DIR/runs/<scenario>/reference.csv (used by the report's 3-D figures). Throws MetricsError.
void write_reference_csv(const std::string& study_dir, std::string_view scenario, std::span<const Vec3> ref_R);

/// Aggregates runs per scenario and method and writes DIR/summary.json:
/// {"scenarios": {NAME: {"ours": {...}, "ryden": {...}, "p_value_d_traj": p, ...}}, ...}.
/// Welch t-test on d_traj per scenario: over per-run means when both methods have >= 2 runs, else
/// over the per-tick samples of the lowest-numbered run (the paper's static test "across a single
/// trial"). The result does not depend on the order runs are added in, so a runner can add each run
/// as soon as it finishes and free its RunLog.
class StudySummary {
 public:
  /// `scenario_order`: names in the order to report (others are appended in order of arrival).
  explicit StudySummary(std::vector<std::string> scenario_order = {});

  /// Adds a finished run (computes its metrics; keeps per-tick d_traj / d_phantom samples of the
  /// lowest-numbered run of each scenario and method for the single-trial test). Not thread-safe.
  void add(const RunLog& log);
  /// Adds precomputed metrics with the per-tick samples (empty spans allowed).
  void add(const RunMetrics& metrics, std::span<const double> d_traj_samples = {},
           std::span<const double> d_phantom_samples = {});

  [[nodiscard]] nlohmann::json to_json() const;
  /// Adds a top-level key to the summary (e.g. "deviations", "loop_periods"); replaces an earlier one.
  void set_extra(const std::string& key, nlohmann::json value) { extra_[key] = std::move(value); }
  /// Writes DIR/summary.json (creates DIR). Throws MetricsError.
  void write(const std::string& study_dir) const;

  /// Number of runs added.
  [[nodiscard]] std::size_t size() const { return runs_.size(); }

 private:
  struct Entry {
    RunMetrics metrics;
    std::vector<double> d_traj_ticks;     // only for the lowest-numbered run of a scenario/method
    std::vector<double> d_phantom_ticks;
    bool holds_samples = false;
  };
  std::vector<std::string> order_;
  std::vector<Entry> runs_;
  nlohmann::json extra_ = nlohmann::json::object();
};

}  // namespace frdac::experiment
