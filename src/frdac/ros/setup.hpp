#pragma once
/// @file setup.hpp
/// Internal to frdac_ros_core (C++20; the nodes see engine.hpp). Start-up of the ROS nodes without ROS: which pipeline config, which model, which reference,
/// and (for the simulation nodes) which simulated world. Read once, from plain values the nodes
/// take from rosparam; everything here throws std::runtime_error with a message naming the
/// parameter or file at fault (start-up only, never on the control path).
///
/// The pipeline parameters are the study's (config/study.yaml format, units in the key names):
/// `study_config` (a YAML path, empty = built-in defaults) and `scenario` select the same
/// PipelineConfig that `frdac experiment` / frdac::study would use for that scenario and method,
/// so a ROS run and an in-process run of the same scenario run the same constraint.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "frdac/experiment/config.hpp"
#include "frdac/ros/engine.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/pipeline/pipeline.hpp"
#include "frdac/proximity/capsule_query.hpp"
#include "frdac/proximity/proximity_model.hpp"
#include "frdac/sim/psm.hpp"
#include "frdac/sim/scene.hpp"
#include "frdac/study/runner.hpp"

namespace frdac::ros1 {

struct NodeSetup {
  experiment::StudyConfig study;
  pipeline::PipelineConfig pipeline;
  pipeline::PipelineInputs inputs;     ///< T_psmbase_camera left to the caller (tf or parameter)
  double d_safe_m = 0.0;               ///< the scenario's safety distance (metrics), not the engagement distance
};
[[nodiscard]] NodeSetup make_node_setup(const NodeSetupSpec& spec);

/// The simulated world shared by mock_psm and sim_camera (and the tests): the study's scene,
/// seeds and configs for one scenario and run, so the ROS simulation and frdac::study run the same
/// phantom, noise realisations, PSM placement and calibration.
struct SimWorld {
  experiment::StudyConfig study;
  std::string scenario_name;
  int run = 1;
  std::uint64_t seed = 1;              ///< the run seed (experiment::run_seed)
  sim::SceneConfig scene;              ///< truths: T_world_camera, T_world_psmbase
  sim::PsmConfig psm;                  ///< the study's PSM config for this run
  Vec3 home_tip_psmbase = Vec3::Zero();
  double d_safe_m = 0.0;               ///< the scenario's safety distance (true-surface metric)
  /// The scenario (in `study`).
  [[nodiscard]] const experiment::ScenarioConfig& scenario() const { return *experiment::find_scenario(study, scenario_name); }
};
[[nodiscard]] SimWorld make_sim_world(const std::string& study_config, const std::string& scenario, int run);

/// True clearance of the tool capsule (CTG) to the true deformed surface, as frdac::study measures it
/// at every tick: a certified DIBS model of the truth, refreshed lazily so that every reported
/// clearance is within `tolerance` and the comparison with d_safe is exact. Not thread-safe.
class TruthMonitor {
 public:
  TruthMonitor(std::shared_ptr<const phantom::Deformation> deformation, double ctg_radius, double ctg_length,
               double d_safe, double tolerance = 2.5e-4);
  /// Clearance [m] at world time `t` of the capsule from `tip_world` towards `rcm_world`; NaN on failure.
  double clearance(double t, const Vec3& tip_world, const Vec3& rcm_world);
  [[nodiscard]] std::size_t refreshes() const { return refreshes_; }

 private:
  std::shared_ptr<const phantom::Deformation> deform_;
  proximity::ProximityModel truth_;
  proximity::CapsuleQuery query_;
  double radius_, length_, d_safe_, tol_, scale_ = 0.0, w_max_ = 0.0;
  std::vector<Vec3> vertices_;
  std::size_t refreshes_ = 0;
};

}  // namespace frdac::ros1
