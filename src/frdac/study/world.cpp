#include "frdac/study/world.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "frdac/core/rng.hpp"
#include "frdac/study/config_mapping.hpp"

namespace frdac::study {

SimulatedTissue make_simulated_tissue(const TriangleMesh& phantom, const phantom::DeformationConfig& deformation,
                                      const sim::CameraConfig& camera, const Rigid3& T_world_camera) {
  SimulatedTissue t;
  try {
    t.deform = std::make_shared<phantom::Deformation>(phantom, deformation);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("deformation: ") + e.what());
  }
  try {
    t.camera = std::make_unique<sim::DepthCamera>(camera, T_world_camera);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("camera: ") + e.what());
  }
  if (auto r = t.camera->set_tissue(phantom); !r.empty()) throw std::runtime_error("camera: " + r);
  return t;
}

RunWorld make_run_world(const experiment::StudyConfig& config, const experiment::ScenarioConfig& sc,
                        const StudyAssets& assets, std::uint64_t run_seed, const WorldOptions& options) {
  RunWorld w;
  w.setup = &assets.setup(sc.reference);
  const sim::SceneConfig& scene = w.setup->scene;
  experiment::StudyConfig world_config = config;
  if (options.mixed_by_clock) world_config.deformation.mixed_switch = "time";
  phantom::DeformationConfig dc;
  try {
    dc = mapping::deformation_config(world_config, sc, assets.phantom);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("deformation: ") + e.what());
  }
  // The reference is checked before the camera is built (the camera is the expensive part).
  w.ref = sim::make_reference_trajectory(assets.phantom, mapping::trajectory_config(config, sc));
  if (!w.ref.ok()) throw std::runtime_error("reference trajectory: " + w.ref.reason);
  w.tissue = make_simulated_tissue(assets.phantom, dc, mapping::camera_config(config, derive_seed(run_seed, 1)),
                                   scene.T_world_camera);
  const auto& weights = w.tissue.deform->weights();
  w.w_max = weights.empty() ? 0.0 : *std::max_element(weights.begin(), weights.end());
  w.schedule.period = 1.0 / config.loop.camera_rate_hz;
  w.schedule.latency = config.camera.latency;
  w.schedule.jitter = config.camera.latency_jitter;
  w.schedule.seed = derive_seed(run_seed, 3);
  if (auto r = w.schedule.validate(); !r.empty()) throw std::runtime_error("camera schedule: " + r);
  sim::PsmConfig psm = mapping::psm_config(config, derive_seed(run_seed, 2));
  if (options.psm_dt > 0.0) psm.dt = options.psm_dt;
  w.home_tip_psmbase = scene.T_world_psmbase.inverse() * scene.home_tip_world;
  w.psm = std::make_unique<sim::SimulatedPsm>(psm, w.home_tip_psmbase);
  return w;
}

}  // namespace frdac::study
