#pragma once
/// @file pipeline.hpp
/// The FRDAC pipeline: the paper's Algorithm 1 for both methods, split into a camera-rate half and
/// a haptic-rate half that share lock-free snapshots (beyond the paper: the paper runs both halves
/// in one 43 Hz loop; here the constraint runs at 1 kHz or more against the newest model).
///
///   camera half  (`on_camera_frame`, camera thread, ~10 Hz):
///     cloud_C -> uniform downsample to N_m -> RegistrationTracker (FPFH once, reuse, affine)
///     -> plausibility check -> T_psmbase_model = T_psmbase_camera * T_camera_model
///     -> ours: DIBS follows T_psmbase_model: by pose while it is a similarity (O(1), exact:
///        ProximityModel::update_pose), else the model mesh to R and the certified refit
///        (ProximityModel::update); both double-buffered
///     -> reference trajectory to R; Rydén: cloud to R, downsampled to 1,000 points
///     -> publish one immutable ModelState (atomic shared_ptr swap).
///   haptic half  (`tick`, haptic thread, 1 kHz):
///     newest ModelState -> target bookkeeping (VirtualSurgeon) -> AC evaluation
///     (ours: DIBS capsule query; Rydén: proxy) -> dissipative controller -> SafetySupervisor
///     -> virtual-surgeon step -> servo_cp goal = previous goal + dx (lead over setpoint_cp bounded).
///
/// Frames: the pipeline sees only the camera frame C and the PSM base frame R (origin at the RCM),
/// plus the *estimated* `T_psmbase_camera` from hand-eye calibration. Units SI.
///
/// Threading: `on_camera_frame` from one thread, `tick` from one (possibly other) thread. `tick`
/// takes no lock and allocates nothing, except the Rydén proxy's k-d tree rebuild on the first tick
/// that sees a new cloud (once per camera frame, 1,000 points). Nothing throws out of either call:
/// failures are statuses, and the supervisor turns them into safe outputs (hold, zero force).

#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "frdac/control/baseline_wiring.hpp"
#include "frdac/control/dissipative_controller.hpp"
#include "frdac/control/ryden_proxy.hpp"
#include "frdac/control/virtual_surgeon.hpp"
#include "frdac/core/transforms.hpp"
#include "frdac/core/types.hpp"
#include "frdac/nonrigid/bcpd.hpp"
#include "frdac/pipeline/error_bound.hpp"
#include "frdac/pipeline/method.hpp"
#include "frdac/pipeline/motion_predictor.hpp"
#include "frdac/pipeline/supervisor.hpp"
#include "frdac/pipeline/teleop_config.hpp"
#include "frdac/proximity/capsule_query.hpp"
#include "frdac/proximity/proximity_model.hpp"
#include "frdac/registration/spatial_grid.hpp"
#include "frdac/registration/tracker.hpp"
#include "frdac/teleop/force_render.hpp"
#include "frdac/teleop/teleop_map.hpp"

namespace frdac::pipeline {


/// Bounds a registration must satisfy to be used (else `RegistrationImplausible`).
struct PlausibilityConfig {
  double min_singular = 0.80;       ///< smallest singular value of the model->camera linear part
  double max_singular = 1.25;       ///< largest
  double max_jump = 0.015;          ///< [m] largest move of the model centroid between good frames
};

/// Non-rigid AC generation (beyond the paper, which uses the affine; its Sec. II-A compares BCPD++
/// offline): after the tracker, BCPD++ warm-started from the tracked transform registers a subset of
/// the model cloud onto the camera cloud; the AC mesh and the reference follow the displacement
/// field (each vertex: inverse-distance weights of its `neighbours` nearest registered model points,
/// fixed at start-up), and DIBS takes the general certified refit. A failed or implausible BCPD++
/// keeps the tracked transform for that frame (reported in FrameReport::nonrigid_reason).
struct NonrigidConfig {
  bool enabled = false;
  nonrigid::BcppConfig bcpp{};             ///< the study maps nonrigid::phantom_bcpp_config()
  std::size_t source_points = 2000;        ///< model-cloud points registered (BCPD++ samples these further)
  std::size_t target_points = 2000;        ///< camera points registered
  int neighbours = 4;                      ///< registered model points per mesh vertex (weights 1 / d^2)
  double max_displacement = 0.010;         ///< [m] a larger displacement vs the tracked transform is implausible
};

struct PipelineConfig {
  Method method = Method::Ours;
  // AC generation [paper III-F]
  std::size_t camera_points = 8000;   ///< N_m: camera cloud downsampled to this (uniform)
  registration::TrackerConfig registration;
  PlausibilityConfig plausibility;
  NonrigidConfig nonrigid;            ///< off by default (the paper's similarity/affine AC generation)
  /// Ours, similarity models: each tick uses the model predicted at the tick's time from the recent
  /// registrations (latency compensation, motion_predictor.hpp); off = the newest model as it was
  /// captured (the paper).
  MotionPredictorConfig prediction;
  // AC evaluation (ours)
  proximity::ModelConfig dibs;        ///< stretch factor 1.2, certified refit by default
  double ctg_radius = 0.005;          ///< [m] CTG cylinder radius [paper III-F]
  double ctg_length = 0.030;          ///< [m] CTG length from the tip back along the shaft (not in the paper) [R]
  double query_margin = 0.020;        ///< [m] cut-off = d_safe + margin (beyond it no force can arise)
  bool rebuild_on_stretch = true;     ///< rebuild the sphere tree when the refit recommends it
  bool dibs_pose_update = true;       ///< similarity registrations move DIBS by pose (O(1), exact) instead of a refit
  // AC evaluation (Rydén)
  control::RydenConfig ryden = control::RydenConfig::realtime();
  std::size_t ryden_cloud_points = 1000;  ///< [paper Table I]
  /// Rydén, cost measurement (> 0): every this many ticks a second, uncapped proxy (its own
  /// persistent state, `ryden_uncapped.max_iterations`) is evaluated on the same HIP and cloud and
  /// timed into TickOutput::ac_eval_uncapped_s. It never changes the output; its time is not in
  /// tick_cost_s; its k-d tree is rebuilt beside the loop's on each new cloud. 0 = off.
  std::size_t ryden_uncapped_every = 0;
  /// Fill TickOutput::d_reference_curve every tick (the study's tip-to-curve metric); off in the
  /// real-time loops, where nothing reads it.
  bool measure_reference_curve = false;
  /// The uncapped proxy's iteration limit (its other parameters are `ryden`'s): the reproduction default.
  std::size_t ryden_uncapped_max_iterations = control::RydenConfig{}.max_iterations;
  // AC enforcement (both methods share it) [paper III-C, III-F]
  control::DissipativeConfig controller;
  control::VirtualSurgeonConfig surgeon;  ///< epsilon; `stride_max` is overwritten from surgeon_speed
  double surgeon_speed = 0.020;       ///< [m/s] virtual surgeon's longest step per second (stride per tick = speed * period) [A]
  double tick_period = 1e-3;          ///< [s] haptic period
  double max_command_lead = 0.003;    ///< [m] the commanded position may lead the robot's setpoint by at most this
  SupervisorConfig supervisor;
  /// Ours: the online error bound m(t) (error_bound.hpp). On: the constraint engages at
  /// controller.d_safe + m(t), and an m(t) above bound.max_bound is a data fault for the supervisor.
  ErrorBoundConfig bound;
  /// Teleoperation from an MTM (off: the virtual surgeon drives, the paper's study).
  TeleopConfig teleop;

  /// Empty when usable, otherwise a one-line reason.
  [[nodiscard]] std::string validate() const;
};

/// What the pipeline is given at start-up.
struct PipelineInputs {
  TriangleMesh mesh_model;            ///< pre-scanned tissue model, model frame (the AC mesh)
  PointCloud cloud_model;             ///< registration model cloud (N_s points, normals), model frame
  std::vector<Vec3> reference_model;  ///< reference trajectory (N_full points), model frame
  Rigid3 T_psmbase_camera = Rigid3::Identity();  ///< hand-eye estimate
  /// The hand-eye calibration's point pairs in R and their RMS residual (FRE) [m], for the error
  /// bound's calibration term; empty / NaN: the term takes its fallback.
  std::vector<Vec3> calibration_fiducials_R;
  double calibration_fre = std::numeric_limits<double>::quiet_NaN();
};

/// What one camera frame did (returned to the camera thread; also published to the haptic side).
struct FrameReport {
  bool ok = false;
  FaultCause cause = FaultCause::None;
  std::string reason;
  registration::TrackingResult registration;
  double t_capture = 0.0;             ///< [s] the cloud's stamp
  double t_delivered = 0.0;           ///< [s] pipeline clock when it arrived
  double registration_ms = 0.0;       ///< downsample + tracker [ms]
  double model_update_ms = 0.0;       ///< mesh transform + DIBS refit (+ rebuild) [ms]
  double total_ms = 0.0;              ///< whole call [ms]
  bool rebuilt = false;               ///< the sphere tree was rebuilt
  bool dibs_posed = false;            ///< DIBS followed the registration by pose (no refit)
  bool nonrigid_applied = false;      ///< the AC mesh and reference follow this frame's BCPD++ field
  std::string nonrigid_reason;        ///< why a requested non-rigid refinement was not applied (empty when applied)
  double nonrigid_ms = 0.0;           ///< BCPD++ [ms] (the field's application is in model_update_ms)
  double nonrigid_max_displacement = 0.0;  ///< [m] largest displacement vs the tracked transform
  std::uint64_t version = 0;          ///< ModelState version published (0 when not)
  Affine3 T_psmbase_model = Affine3::Identity();
};

/// Haptic tick input (frame R).
struct TickInput {
  double t = 0.0;                     ///< [s] pipeline clock
  Vec3 tip = Vec3::Zero();            ///< measured_cp [m]
  Vec3 setpoint = Vec3::Zero();       ///< setpoint_cp [m] (increments are computed from it, CRTK)
  Vec3 rcm = Vec3::Zero();            ///< RCM [m] (the origin of R for a PSM)
  /// Teleoperation only: the MTM handle position [m] in the MTM frame (non-finite = unknown: zero
  /// force, the PSM holds), the clutch pedal, and whether the MTM is enabled with fresh data (the
  /// gate; false: zero force, the PSM holds, the mapping re-anchors when it returns).
  Vec3 mtm = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  bool clutch = false;
  bool mtm_ready = true;
};

/// Haptic tick output (frame R).
struct TickOutput {
  Vec3 command = Vec3::Zero();        ///< servo_cp goal [m]: the integrated desired tip (previous command + dx)
  Vec3 dx = Vec3::Zero();             ///< commanded increment [m]
  Vec3 force = Vec3::Zero();          ///< F_AC [N]
  bool violation = false;             ///< Algorithm 1's flag (ours d_min <= d_safe; Rydén HIP != proxy)
  bool finished = false;              ///< the last target was reached
  bool have_model = false;            ///< a model has been published
  std::size_t target_index = 0;
  Vec3 target = Vec3::Zero();         ///< current target [m]
  bool reached_blocked = false;       ///< a target counted as reached by the surgeon's blocked rule this tick
  double d_min = std::numeric_limits<double>::infinity();      ///< ours: DIBS clearance [m]
  double d_phantom = std::numeric_limits<double>::quiet_NaN(); ///< the paper's per-method d_phantom [m]
  Vec3 p_tool = Vec3::Zero(), p_tissue = Vec3::Zero();         ///< closest pair (ours) / HIP, proxy (Rydén)
  double ac_eval_s = 0.0;             ///< [s] wall time of the AC evaluation
  double tick_cost_s = 0.0;           ///< [s] wall time of the whole tick
  SafetyState safety = SafetyState::Nominal;
  control::StepKind step_kind = control::StepKind::free;
  std::uint64_t model_version = 0;
  bool new_model = false;             ///< first tick using `model_version`
  bool predicted = false;             ///< ours: the AC and the reference used the motion prediction this tick
  double registration_ms = std::numeric_limits<double>::quiet_NaN();  ///< of the new model (when new_model)
  /// [m] tip to the closed polygon of the reference this tick tracked (the registered, or predicted,
  /// reference in R); NaN without a model or with measure_reference_curve off. Computed after
  /// tick_cost_s is taken.
  double d_reference_curve = std::numeric_limits<double>::quiet_NaN();
  /// Rydén: [s] time of the uncapped evaluation on a sampled tick (NaN otherwise), and its iterations.
  double ac_eval_uncapped_s = std::numeric_limits<double>::quiet_NaN();
  std::size_t proxy_iterations_uncapped = 0;
  /// Rydén: [s] k-d tree build of the cloud first used on this tick (NaN otherwise).
  double cloud_build_s = std::numeric_limits<double>::quiet_NaN();
  /// Ours with the error bound on: its terms and m(t) this tick [m] (all 0 when off); the
  /// constraint engaged at controller.d_safe + bound.total.
  ErrorBoundTerms bound;
  double local_offset = 0.0;          ///< [m] ours with the bound: o_k, the local refit, already subtracted from d_min / d_phantom
  double model_wall_age_s = std::numeric_limits<double>::quiet_NaN(); ///< wall time since the new model was published
  /// Teleoperation: the force for the hand [N] in the MTM frame (held until the next tick), the
  /// fade gain applied to it, the hand's goal mapped to R before the backstop, and whether the
  /// backstop moved the goal.
  Vec3 force_mtm = Vec3::Zero();
  double force_gain = 0.0;
  Vec3 goal_mapped = Vec3::Zero();
  bool backstop_active = false;
  std::size_t proxy_iterations = 0;   ///< Rydén
};

class FrdacPipeline {
 public:
  /// Validates and prepares everything (feature extraction of the model, sphere tree build).
  /// Throws std::invalid_argument at start-up for an invalid config or inputs.
  FrdacPipeline(const PipelineConfig& config, PipelineInputs inputs);
  ~FrdacPipeline();
  FrdacPipeline(const FrdacPipeline&) = delete;
  FrdacPipeline& operator=(const FrdacPipeline&) = delete;

  /// Camera half: registers one cloud (camera frame C) delivered at pipeline time `t_delivered`.
  FrameReport on_camera_frame(const PointCloud& cloud_camera, double t_delivered) noexcept;

  /// Haptic half: one constraint tick.
  TickOutput tick(const TickInput& in) noexcept;

  /// Starts a new run: target 0, controller and proxy released, supervisor reset at t0.
  void reset(double t0);

  /// The next tick restarts the integrated servo_cp goal from the robot's setpoint instead of
  /// continuing the previous one (the target, the controller and the supervisor are kept). Call it
  /// from the haptic thread when the robot was not commanded for a while (disabled, stale data,
  /// restarted), so the first command after the pause is not up to `max_command_lead` away.
  /// Teleoperation: the mapping re-anchors at the next tick and the force for the hand is cut to
  /// zero (the element released), so nothing the hand did during the pause reaches the tool or the hand.
  void resync_command() noexcept;

  [[nodiscard]] const PipelineConfig& config() const { return config_; }
  [[nodiscard]] const SafetySupervisor& supervisor() const { return supervisor_; }
  [[nodiscard]] const control::DissipativeController& controller() const { return controller_; }
  [[nodiscard]] const PipelineInputs& inputs() const { return inputs_; }
  [[nodiscard]] double model_features_ms() const;
  /// The newest published reference trajectory in R (empty before the first model). Not for the tick path.
  [[nodiscard]] std::vector<Vec3> reference_R() const;
  /// Teleoperation: the console mapping in force (its anchors move on clutch and re-engage); null
  /// when teleoperation is off. Haptic thread.
  [[nodiscard]] const teleop::TeleopMap* teleop_map() const;
  /// The newest published T_psmbase_model (identity before the first model).
  [[nodiscard]] Affine3 T_psmbase_model() const;

 private:
  struct ModelState;
  struct FrameEvent;
  /// Hands a model state the tick no longer uses to the camera half, which frees it (so the tick
  /// never frees the vectors of a state). Haptic thread only.
  void retire(std::shared_ptr<const ModelState> old) noexcept;
  /// Frees the retired states (camera thread, at the start of each frame).
  void drain_retired() noexcept;
  /// BCPD++ from the tracked transform; fills nr_displacement_ and returns true when usable.
  bool refine_nonrigid(const PointCloud& cloud_ds, const Affine3& T_camera_model, FrameReport& rep);
  /// Camera half: publishes this frame's outcome for the supervisor (`rep`'s cause and reason).
  void publish_event(const FrameReport& rep, bool ok);
  /// Camera half: why the registered model is implausible (non-finite, reflection, singular values,
  /// a jump of its centroid), or empty.
  [[nodiscard]] std::string implausible_reason(const Affine3& T_camera_model, const Affine3& T_psmbase_model) const;
  /// Camera half, ours with the bound: the model the ticks used at `t_capture` (the previous one,
  /// predicted); taken before the predictor learns this frame.
  [[nodiscard]] std::optional<Affine3> model_used_at(double t_capture) const;
  /// Camera half, ours: the AC mesh in R and the DIBS refit (by pose for a similarity), the motion
  /// prediction and the bound's camera-side terms, into `state`. False (with `rep`'s reason) when
  /// DIBS rejects the model.
  bool update_ours_model(const PointCloud& cloud_ds, double t_capture, const Affine3& T_psmbase_model,
                         const std::optional<Affine3>& T_used_now, bool nonrigid, ModelState& state, FrameReport& rep);
  /// The non-rigid displacement (camera frame field mapped to R) of item i, from its neighbours `idx`
  /// with weights `w` (K per item).
  [[nodiscard]] Vec3 displaced(const std::vector<std::int32_t>& idx, const std::vector<double>& w, std::size_t i) const;
  /// Error bound, camera side: the tissue's speed and the prediction's recent error (into `state`).
  void measure_motion(double t_capture, const Affine3& T_psmbase_model, ModelState& state);
  /// Error bound, camera side: the camera points near the newest tool tip against the model.
  ResidualStats residual_near_tool(const PointCloud& cloud_ds, const Affine3& T_psmbase_model);
  /// Error bound, haptic side: the terms and m(t) at this tick (no allocation).
  [[nodiscard]] ErrorBoundTerms error_bound(const TickInput& in, bool predicted) const noexcept;
  /// Camera half, ours with the bound: o_k, s_reg and b_reg of this frame (error_bound.hpp).
  void local_error(const PointCloud& cloud_ds, const Affine3& T_psmbase_model, const std::optional<Affine3>& T_used_now,
                   double t_capture, ModelState& state);

  PipelineConfig config_;
  PipelineInputs inputs_;
  std::unique_ptr<registration::RegistrationTracker> tracker_;
  std::unique_ptr<proximity::ProximityModel> dibs_;
  std::atomic<std::shared_ptr<const ModelState>> state_;
  std::atomic<std::shared_ptr<const FrameEvent>> event_;
  std::uint64_t next_version_ = 1;
  std::uint64_t next_event_ = 1;
  bool have_good_ = false;
  Vec3 last_centroid_R_ = Vec3::Zero();
  Vec3 model_centroid_ = Vec3::Zero();
  std::vector<Vec3> scratch_vertices_;
  bool dibs_base_is_model_ = true;    ///< DIBS base positions are the model-frame mesh (pose updates valid)
  /// Non-rigid: the registered model subset (model frame) and, per mesh vertex / reference point,
  /// `neighbours` indices into it with normalised weights (row-major, neighbours per row).
  struct NonrigidBinding {
    std::vector<Vec3> source;
    std::vector<std::int32_t> mesh_idx, ref_idx;
    std::vector<double> mesh_w, ref_w;
  } nr_;
  std::vector<Vec3> nr_displacement_;  ///< per registered point, camera frame [m]
  std::unique_ptr<MotionPredictor> predictor_;  ///< camera side (prediction.enabled)
  // Error bound (ours, bound.enabled): calibration TRE field; the model cloud in the model frame for
  // the residual near the tool; the newest tool tip (written by tick, read by the camera half: a
  // torn read only mixes two tips 1 ms apart); the camera side's motion history.
  CalibrationTre tre_;
  registration::SpatialGrid model_grid_;
  std::atomic<double> tool_x_{std::numeric_limits<double>::quiet_NaN()}, tool_y_{0.0}, tool_z_{0.0};
  std::array<Vec3, 4> control_points_{};
  std::array<Vec3, 4> prev_cps_R_{};
  double prev_capture_ = std::numeric_limits<double>::quiet_NaN();
  std::shared_ptr<const Prediction> prev_prediction_;
  std::deque<double> prediction_errors_;
  std::vector<double> residual_scratch_;
  LocalErrorTracker local_errors_;           ///< o_k and b_reg over the frames
  std::optional<Affine3> prev_model_;        ///< T_psmbase_model of the previous ours model
  std::vector<Vec3> predicted_reference_;        ///< haptic side scratch: the reference under the prediction

  // haptic side (touched only by tick/reset)
  proximity::CapsuleQuery query_;
  control::DissipativeController controller_;
  control::RydenProxy proxy_;
  std::unique_ptr<control::RydenProxy> uncapped_;  ///< cost measurement only (ryden_uncapped_every > 0)
  std::size_t ticks_ = 0;
  control::VirtualSurgeon surgeon_;
  SafetySupervisor supervisor_;
  std::shared_ptr<const ModelState> current_;
  /// Single-producer (tick) single-consumer (camera half) ring of retired model states.
  struct RetiredRing {
    static constexpr std::size_t kSlots = 8;
    std::array<std::shared_ptr<const ModelState>, kSlots> slot;
    std::atomic<std::size_t> head{0}, tail{0};
  } retired_;
  std::uint64_t seen_event_ = 0;
  bool have_prev_tip_ = false;
  Vec3 prev_tip_ = Vec3::Zero();
  Vec3 last_outward_ = Vec3::Zero();
  bool blocked_ = false;             // the constraint was engaged on the previous tick, along blocked_normal_
  Vec3 blocked_normal_ = Vec3::Zero();  // its outward unit normal (the virtual surgeon's blocked rule)
  bool have_command_ = false;
  Vec3 command_ = Vec3::Zero();  // the virtual surgeon's integrated desired tip (see tick)
  // Teleoperation (haptic side).
  struct TeleopState;
  std::unique_ptr<TeleopState> teleop_;
  /// Teleoperation, before the AC: the mapping (engage, clutch, gate) and the hand's motion in R.
  void teleop_begin(const TickInput& in, bool inputs_finite, Vec3& dx, Vec3& v_mov, double& distance) noexcept;
  /// Teleoperation, after the supervisor: the faded force for the hand and the backstopped PSM goal.
  /// `force_ok`: this tick computed the constraint force from valid data.
  void teleop_finish(const TickInput& in, bool inputs_finite, bool force_ok, const SafetyDecision& dec, double engage,
                     TickOutput& out) noexcept;
  // One tick, in its stages (pipeline.cpp). TickState carries the values the stages share.
  struct TickState;
  /// 1. The newest frame event to the supervisor, the newest model to this tick.
  void adopt_newest(TickOutput& out, double& measurement_s) noexcept;
  /// 2. Target bookkeeping on the re-mapped (predicted) reference, Algorithm 1.
  void update_target(const TickInput& in, TickState& ts, TickOutput& out) noexcept;
  /// 3. AC evaluation, ours: the DIBS clearance less the local offset, against d_safe + give + m(t).
  void evaluate_ours(const TickInput& in, TickState& ts, TickOutput& out) noexcept;
  /// 3. AC evaluation, Rydén: the proxy on the cloud (and the timed uncapped sample beside it).
  void evaluate_ryden(const TickInput& in, TickState& ts, TickOutput& out, bool sample_uncapped,
                      double& measurement_s) noexcept;
  /// 6. The virtual surgeon's step under the supervisor's decision, integrated into the command.
  void surgeon_command(const TickInput& in, const SafetyDecision& dec, const TickState& ts, bool inputs_finite,
                       TickOutput& out) noexcept;
  /// Ours: the DIBS query of the tool capsule at `tip` (towards `rcm`), under the prediction dT when
  /// `use_prediction` (cleared when the snapshot moved on). Haptic thread.
  proximity::ProximityResult query_tool(proximity::CapsuleQuery& query, const Vec3& tip, const Vec3& rcm,
                                        double max_clearance, const Similarity3& dT, bool& use_prediction) const noexcept;
};

}  // namespace frdac::pipeline
