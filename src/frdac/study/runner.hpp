#pragma once
/// @file runner.hpp
/// The in-silico study harness: builds the simulated world (procedural phantom + respiratory
/// deformation, depth camera, PSM, hand-eye calibration, reference trajectories), runs the FRDAC
/// pipeline against it for each scenario, run and method, and records the paper's metrics plus the
/// ground truth the paper could not measure (clearance of the true tool to the true surface at every
/// tick).
///
/// Time base (deterministic simulated-time mode, the default): the world advances in steps of
/// `loop.world_dt` (1 ms). Camera frame k is exposed at t_k = k / camera_rate (geometry and tool
/// frozen at t_k), delivered at t_k + latency (+ jitter), and registered at its delivery tick; the
/// new model is used from the next haptic tick. The haptic loop runs every 1 / haptic_rate s of
/// simulated time. Wall-clock costs are measured and logged, but never change what happens, so a
/// run is reproducible for a seed on any machine.
///
/// Frames: world W (the phantom, = the model frame at rest), camera C, PSM base R. The pipeline sees
/// only C, R and the *estimated* T_psmbase_camera; the metrics use the truths.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "frdac/core/types.hpp"
#include "frdac/experiment/config.hpp"
#include "frdac/experiment/metrics.hpp"
#include "frdac/pipeline/pipeline.hpp"
#include "frdac/sim/hand_eye.hpp"
#include "frdac/sim/scene.hpp"
#include "frdac/sim/trajectory.hpp"

namespace frdac::study {

using Progress = std::function<void(const std::string&)>;

/// Everything the study prepares once (expensive) and shares between runs (read-only).
struct StudyAssets {
  TriangleMesh phantom;                  ///< rest phantom, world frame W (= model frame), labels + normals
  PointCloud model_cloud;                ///< registration model cloud: N_s phantom vertices with normals
  /// Per reference trajectory (1, 2): the scene (the PSM is placed near its reference, the camera is
  /// the same), the trajectory (model frame) and the hand-eye calibration of that placement.
  struct Setup {
    sim::SceneConfig scene;              ///< truths: T_world_camera, T_world_psmbase
    sim::ReferenceTrajectory reference;  ///< model frame
    sim::CalibrationReport calibration;  ///< hand-eye: the estimate the pipeline uses
    /// The hand-eye estimate, its point pairs (the tip as the robot reported it, in R) and their
    /// residual, into the pipeline's inputs (T_psmbase_camera and the error bound's calibration term).
    void apply_calibration(pipeline::PipelineInputs& inputs) const {
      inputs.T_psmbase_camera = calibration.estimate.T_psmbase_camera;
      inputs.calibration_fiducials_R.clear();
      for (const auto& pose : calibration.poses)
        if (pose.used) inputs.calibration_fiducials_R.push_back(pose.tip_psmbase_reported);
      inputs.calibration_fre = calibration.estimate.rms_residual;
    }
  };
  Setup ref1, ref2;
  [[nodiscard]] const Setup& setup(const std::string& reference) const { return reference == "ref2" ? ref2 : ref1; }
  double phantom_ms = 0.0, calibration_ms = 0.0;
};

/// Builds the assets for a study config (phantom, model cloud, references, calibration).
/// Throws std::runtime_error with a clear message when the phantom cannot be made/loaded or the
/// calibration fails.
[[nodiscard]] StudyAssets prepare_assets(const experiment::StudyConfig& config, const Progress& progress = {});

/// One run to do.
struct RunSpec {
  const experiment::ScenarioConfig* scenario = nullptr;
  experiment::Method method = experiment::Method::Ours;
  int run = 1;                 ///< 1-based
  std::uint64_t seed = 1;      ///< run seed (the same for both methods)
};

/// Fault injection for tests of the supervisor (simulated time [s]).
struct FaultInjection {
  double camera_blackout_from = -1.0, camera_blackout_to = -1.0;  ///< frames captured in [from, to) are lost
  double registration_garbage_from = -1.0, registration_garbage_to = -1.0;  ///< clouds replaced by noise
  double nan_tip_from = -1.0, nan_tip_to = -1.0;                  ///< measured_cp reported as NaN
  double nan_cloud_from = -1.0, nan_cloud_to = -1.0;              ///< clouds full of NaN
  double clutch_from = -1.0, clutch_to = -1.0;                    ///< teleop: the clutch pedal pressed
  double mtm_not_ready_from = -1.0, mtm_not_ready_to = -1.0;      ///< teleop: the MTM not ENABLED / stale
};

struct RunOptions {
  double max_sim_time = -1.0;  ///< [s] overrides the config timeout when > 0
  FaultInjection faults;
  bool keep_safety_events = true;
};

/// What a run produced besides the log.
struct RunOutcome {
  std::unique_ptr<experiment::RunLog> log;
  std::vector<std::string> safety_events;  ///< "t cause from->to: detail"
  std::size_t frames_captured = 0, frames_registered = 0, frames_failed = 0;
  std::vector<std::string> frame_failures;  ///< "t: cause: reason" of the first failed frames (at most 50)
  /// registration.nonrigid: frames whose mesh followed the BCPD++ field, and why the others did not
  /// (first 20); BCPD++ wall time summed into `nonrigid_ms`.
  std::size_t frames_nonrigid = 0;
  std::vector<std::string> nonrigid_rejections;
  double nonrigid_ms = 0.0;
  double nonrigid_max_displacement = 0.0;  ///< [m] largest over the run
  double fpfh_ms = 0.0;
  // Wall-time breakdown of the run [ms] (the simulator's own costs included).
  double camera_ms = 0.0, registration_ms = 0.0, tick_ms = 0.0, truth_ms = 0.0;
  std::size_t truth_refreshes = 0;
};

/// Runs one scenario/method/run in deterministic simulated time. Never throws for data problems
/// (they end the run with Termination::Error and a reason); throws std::invalid_argument for an
/// invalid spec.
[[nodiscard]] RunOutcome run_one(const experiment::StudyConfig& config, const StudyAssets& assets,
                                 const RunSpec& spec, const RunOptions& options = {});

/// Makes `out_dir` ready for a new study and never mixes results: it is created when missing and
/// used when empty. A non-empty directory is refused (std::runtime_error) unless `force`. With
/// `force` it must hold a study or an ablation (summary.json, ablation.json, or runs/ beside
/// config.yaml), and only the files a study, its report and scripts/study write are removed
/// (config.yaml, summary.json, study_extra.json, phantom.ply, index.html, report.*, *.png, runs/,
/// tables/, the replay and ablation directories, ablation variants); anything else is kept, so
/// a mistyped --out never deletes unrelated files.
void prepare_study_dir(const std::string& out_dir, bool force);

/// Runs the whole study into `out_dir` (runs/..., summary.json, config.yaml, reference CSVs,
/// phantom.ply), using up to `jobs` worker threads (each run is single-threaded and deterministic).
/// The config is validated before anything is written; then `prepare_study_dir(out_dir, force)`.
/// Every file is written atomically. Returns the summary JSON; its `failures` lists every run
/// that could not proceed (termination error, an exception, or its files could not be written),
/// which the caller must treat as a failed study.
nlohmann::json run_study(const experiment::StudyConfig& config, const std::string& out_dir, int jobs,
                         const Progress& progress = {}, bool force = false);

}  // namespace frdac::study
