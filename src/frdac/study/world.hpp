#pragma once
/// @file world.hpp
/// The simulated world, built in one place for every consumer: the study runner, the real-time loop,
/// the ROS simulation nodes and the benchmarks. Why one builder: each part is seeded from the run
/// seed with its own stream (camera 1, arm 2, frame schedule 3), and a consumer that assembled the
/// parts by hand could silently differ from the study it is compared with.
///
/// Frames: world W (the phantom at rest = the model frame), camera C, PSM base R.

#include <cstdint>
#include <memory>

#include "frdac/core/types.hpp"
#include "frdac/experiment/config.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/sim/depth_camera.hpp"
#include "frdac/sim/psm.hpp"
#include "frdac/sim/trajectory.hpp"
#include "frdac/study/runner.hpp"

namespace frdac::study {

/// The deforming tissue and the depth camera that sees it.
struct SimulatedTissue {
  std::shared_ptr<phantom::Deformation> deform;  ///< the tissue's motion, W
  std::unique_ptr<sim::DepthCamera> camera;      ///< its tissue set to the phantom at rest (update_tissue per frame)
};

/// From any phantom, deformation and camera config (the benchmarks give their own). Throws
/// std::runtime_error naming the part at fault ("deformation: ...", "camera: ...").
[[nodiscard]] SimulatedTissue make_simulated_tissue(const TriangleMesh& phantom, const phantom::DeformationConfig& deformation,
                                                    const sim::CameraConfig& camera, const Rigid3& T_world_camera);

/// What differs between the consumers of one run's world.
struct WorldOptions {
  /// [s] > 0: the arm's tick (the real-time loop ticks it once per haptic tick); 0: the study's.
  double psm_dt = 0.0;
  /// A world that does not see the run's progress (the ROS camera node): a progress-driven mixed
  /// level switches by the clock instead (deformation.mixed_segment_s).
  bool mixed_by_clock = false;
};

/// One run's world: the placement of the scenario's reference, the tissue and camera, the
/// reference trajectory (model frame), the camera's frame schedule and the arm at its home pose.
struct RunWorld {
  const StudyAssets::Setup* setup = nullptr;  ///< scene (truths) and hand-eye calibration, in the assets
  SimulatedTissue tissue;
  double w_max = 0.0;                          ///< the largest deformation weight (truth refresh bound)
  sim::ReferenceTrajectory ref;
  sim::FrameSchedule schedule;
  std::unique_ptr<sim::SimulatedPsm> psm;
  Vec3 home_tip_psmbase = Vec3::Zero();        ///< R
  [[nodiscard]] const sim::SceneConfig& scene() const { return setup->scene; }
};

/// The world of the run with seed `run_seed` (experiment::run_seed) of scenario `sc`, from the
/// study's config and its prepared assets (which must outlive it). Throws std::runtime_error naming
/// the part at fault ("deformation: ...", "reference trajectory: ...", "camera: ...",
/// "camera schedule: ...").
[[nodiscard]] RunWorld make_run_world(const experiment::StudyConfig& config, const experiment::ScenarioConfig& sc,
                                      const StudyAssets& assets, std::uint64_t run_seed, const WorldOptions& options = {});

}  // namespace frdac::study
