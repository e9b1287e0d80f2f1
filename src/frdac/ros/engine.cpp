#include "frdac/ros/engine.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <tuple>
#include <unordered_map>

#include "frdac/core/rng.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/pipeline/pipeline.hpp"
#include "frdac/ros/setup.hpp"
#include "frdac/sim/depth_camera.hpp"
#include "frdac/sim/mtm.hpp"
#include "frdac/sim/psm.hpp"
#include "frdac/teleop/force_render.hpp"
#include "frdac/study/config_mapping.hpp"
#include "frdac/study/runner.hpp"
#include "frdac/study/world.hpp"

namespace frdac::ros1 {

TriangleMesh decimate_for_display(const TriangleMesh& mesh, std::size_t max_triangles) {
  if (mesh.num_triangles() <= max_triangles || mesh.vertices.empty()) return mesh;
  Aabb box;
  for (const auto& v : mesh.vertices) box.extend(v);
  const double diag = std::max(box.extent().norm(), 1e-9);
  double cell = diag / 512.0;
  TriangleMesh out;
  for (int attempt = 0; attempt < 24; ++attempt, cell *= 1.41421356237) {
    out = TriangleMesh{};
    std::unordered_map<std::uint64_t, int> index;
    std::vector<Vec3> sum;
    std::vector<int> count;
    std::vector<int> remap(mesh.vertices.size());
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      const Vec3 g = ((mesh.vertices[i] - box.min) / cell).array().floor();
      const std::uint64_t key = (static_cast<std::uint64_t>(g.x()) << 42) ^ (static_cast<std::uint64_t>(g.y()) << 21) ^
                                static_cast<std::uint64_t>(g.z());
      auto [it, fresh] = index.try_emplace(key, static_cast<int>(sum.size()));
      if (fresh) {
        sum.push_back(Vec3::Zero());
        count.push_back(0);
      }
      sum[static_cast<std::size_t>(it->second)] += mesh.vertices[i];
      ++count[static_cast<std::size_t>(it->second)];
      remap[i] = it->second;
    }
    for (std::size_t k = 0; k < sum.size(); ++k) out.vertices.push_back(sum[k] / count[k]);
    for (const auto& t : mesh.triangles) {
      const int a = remap[static_cast<std::size_t>(t[0])], b = remap[static_cast<std::size_t>(t[1])],
                c = remap[static_cast<std::size_t>(t[2])];
      if (a == b || b == c || a == c) continue;
      out.triangles.emplace_back(a, b, c);
    }
    if (out.num_triangles() <= max_triangles) break;
  }
  return out;
}

// ------------------------------------------------------------------------------------------------
// Constraint

struct Constraint::Impl {
  NodeSetup setup;
  std::unique_ptr<pipeline::FrdacPipeline> pipe;
  PointCloud cloud;  // camera thread scratch
  pipeline::SafetyState last_safety = pipeline::SafetyState::Nominal;  // haptic thread
};

Constraint::Constraint(const NodeSetupSpec& spec) : impl_(std::make_unique<Impl>()) { impl_->setup = make_node_setup(spec); }
Constraint::~Constraint() = default;

std::optional<CalibrationFiducials> fiducials_from_list(const std::vector<double>& xyz, double fre_m, std::string* err) {
  auto bad = [&](const std::string& why) -> std::optional<CalibrationFiducials> {
    if (err) *err = why;
    return std::nullopt;
  };
  if (xyz.size() % 3 != 0) return bad("fiducials: " + std::to_string(xyz.size()) + " numbers, not a multiple of 3");
  if (xyz.size() < 12) return bad("fiducials: fewer than 4 points");
  if (!(std::isfinite(fre_m) && fre_m >= 0.0)) return bad("fiducial residual: must be a finite number >= 0 [m]");
  CalibrationFiducials f;
  f.fre_m = fre_m;
  for (std::size_t i = 0; i < xyz.size(); i += 3) {
    const Vec3 p(xyz[i], xyz[i + 1], xyz[i + 2]);
    if (!p.allFinite()) return bad("fiducials: point " + std::to_string(i / 3) + " is not finite");
    f.points_R.push_back(p);
  }
  return f;
}

void Constraint::start(const Rigid3& T_psmbase_camera, const CalibrationFiducials& fiducials) {
  impl_->setup.inputs.T_psmbase_camera = T_psmbase_camera;
  impl_->setup.inputs.calibration_fiducials_R = fiducials.points_R;
  impl_->setup.inputs.calibration_fre = fiducials.fre_m;
  // The console aligns the hand with the camera view: the MTM frame is the camera frame.
  impl_->setup.pipeline.teleop.map.R_psm_mtm = T_psmbase_camera.linear();
  try {
    impl_->pipe = std::make_unique<pipeline::FrdacPipeline>(impl_->setup.pipeline, impl_->setup.inputs);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("pipeline: ") + e.what());
  }
}

FrameOut Constraint::on_cloud(const std::vector<Vec3>& points_camera, double t_capture, double t) noexcept {
  FrameOut f;
  if (!impl_->pipe) {
    f.cause = "not_started";
    return f;
  }
  impl_->cloud.points = points_camera;
  impl_->cloud.normals.clear();
  impl_->cloud.stamp = t_capture;
  const auto rep = impl_->pipe->on_camera_frame(impl_->cloud, t);
  f.ok = rep.ok;
  f.cause = pipeline::to_string(rep.cause);
  f.reason = rep.reason;
  f.T_psmbase_model = rep.T_psmbase_model;
  f.total_ms = rep.total_ms;
  return f;
}

TickOut Constraint::tick(const TickIn& in) noexcept {
  TickOut o;
  if (!impl_->pipe) {
    o.command = in.setpoint;
    o.stopped = true;
    o.safety = "not_started";
    return o;
  }
  pipeline::TickInput pi;
  pi.t = in.t;
  pi.tip = in.tip;
  pi.setpoint = in.setpoint;
  pi.rcm = in.rcm;
  pi.mtm = in.mtm;
  pi.mtm_ready = in.mtm_ready;
  pi.clutch = in.clutch;
  const auto r = impl_->pipe->tick(pi);
  o.force_mtm = r.force_mtm;
  o.force_gain = r.force_gain;
  o.backstop_active = r.backstop_active;
  if (const auto* map = impl_->pipe->teleop_map(); map && map->anchored() && r.have_model)
    o.target_mtm = map->mtm_for(r.target);
  o.command = r.command;
  o.force = r.force;
  o.d_min = r.d_min;
  o.error_bound_m = r.bound.total;
  o.margin_calibration_m = r.bound.calibration;
  o.p_tool = r.p_tool;
  o.p_tissue = r.p_tissue;
  o.have_model = r.have_model;
  o.finished = r.finished;
  o.violation = r.violation;
  o.stopped = r.safety == pipeline::SafetyState::Stopped;
  o.safety = pipeline::to_string(r.safety);
  if (r.safety != impl_->last_safety) {
    impl_->last_safety = r.safety;
    if (const auto& ev = impl_->pipe->supervisor().events(); !ev.empty())
      o.safety_event = std::string(pipeline::to_string(ev.back().cause)) + ": " + ev.back().detail;
  }
  o.target_index = r.target_index;
  o.model_version = r.model_version;
  o.tick_cost_s = r.tick_cost_s;
  return o;
}

void Constraint::resync_command() noexcept {
  if (impl_->pipe) impl_->pipe->resync_command();
}
void Constraint::reset(double t0) {
  if (impl_->pipe) impl_->pipe->reset(t0);
  impl_->last_safety = pipeline::SafetyState::Nominal;
}
const TriangleMesh& Constraint::model_mesh() const { return impl_->setup.inputs.mesh_model; }
double Constraint::ctg_radius() const { return impl_->setup.pipeline.ctg_radius; }
double Constraint::ctg_length() const { return impl_->setup.pipeline.ctg_length; }
double Constraint::engage_distance() const { return impl_->setup.pipeline.controller.d_safe; }
bool Constraint::teleop() const { return impl_->setup.pipeline.teleop.enabled; }
double Constraint::model_features_ms() const { return impl_->pipe ? impl_->pipe->model_features_ms() : 0.0; }

// ------------------------------------------------------------------------------------------------
// SimArm

struct SimArm::Impl {
  SimWorld world;
  std::unique_ptr<sim::SimulatedPsm> psm;
};

SimArm::SimArm(const std::string& study_config, const std::string& scenario, int run) : impl_(std::make_unique<Impl>()) {
  impl_->world = make_sim_world(study_config, scenario, run);
  impl_->psm = std::make_unique<sim::SimulatedPsm>(impl_->world.psm, impl_->world.home_tip_psmbase);
}
SimArm::~SimArm() = default;
bool SimArm::servo_cp(const Vec3& goal) noexcept {
  return impl_->psm->servo_cp(goal).status == sim::SimulatedPsm::CommandStatus::Accepted;
}
void SimArm::tick() noexcept { impl_->psm->tick(); }
double SimArm::dt() const { return impl_->world.psm.dt; }
Vec3 SimArm::setpoint_cp() const { return impl_->psm->setpoint_cp(); }
Vec3 SimArm::measured_cp() const { return impl_->psm->measured_cp(); }
Vec3 SimArm::true_tip() const { return impl_->psm->true_tip(); }
Vec3 SimArm::home() const { return impl_->world.home_tip_psmbase; }

// ------------------------------------------------------------------------------------------------
// SimScene

struct SimScene::Impl {
  SimWorld world;
  std::unique_ptr<study::StudyAssets> assets;
  study::RunWorld run;  // the study's world of this run (its arm is mock_psm's, not used here)
  std::unique_ptr<TruthMonitor> truth;
  sim::CameraFrame frame;
};

SimScene::SimScene(const std::string& study_config, const std::string& scenario, int run) : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.world = make_sim_world(study_config, scenario, run);
  m.assets = std::make_unique<study::StudyAssets>(study::prepare_assets(m.world.study));
  // The simulated camera node does not see the run's progress, so a progress-driven mixed level
  // switches by the clock here (deformation.mixed_segment_s).
  m.run = study::make_run_world(m.world.study, m.world.scenario(), *m.assets, m.world.seed, {.mixed_by_clock = true});
  m.truth = std::make_unique<TruthMonitor>(m.run.tissue.deform, m.world.study.ours.ctg_radius, m.world.study.ours.ctg_length,
                                           m.world.d_safe_m);
}
SimScene::~SimScene() = default;

Rigid3 SimScene::T_psmbase_camera_estimate() const { return impl_->run.setup->calibration.estimate.T_psmbase_camera; }
CalibrationFiducials SimScene::calibration_fiducials() const {
  pipeline::PipelineInputs in;  // the same as the in-process study's
  impl_->run.setup->apply_calibration(in);
  return {std::move(in.calibration_fiducials_R), in.calibration_fre};
}
double SimScene::calibration_rotation_error_deg() const { return impl_->run.setup->calibration.error.rotation * 180.0 / M_PI; }
double SimScene::calibration_translation_error_mm() const { return impl_->run.setup->calibration.error.translation * 1e3; }
Vec3 SimScene::home_tip_psmbase() const { return impl_->world.home_tip_psmbase; }
double SimScene::d_safe() const { return impl_->world.d_safe_m; }
std::string SimScene::scenario() const { return impl_->world.scenario_name; }
std::uint64_t SimScene::seed() const { return impl_->world.seed; }
double SimScene::capture_time(std::int64_t k) const { return impl_->run.schedule.capture_time(k); }
double SimScene::delivery_time(std::int64_t k) const { return impl_->run.schedule.delivery_time(k); }
std::size_t SimScene::truth_refreshes() const { return impl_->truth->refreshes(); }

std::size_t SimScene::render(std::int64_t k, const Vec3& tip_psmbase, std::vector<Vec3>& points_camera) noexcept {
  auto& m = *impl_;
  const double tk = m.run.schedule.capture_time(k);
  try {
    sim::DepthCamera& camera = *m.run.tissue.camera;
    camera.update_tissue(m.run.tissue.deform->vertices_at(tk));
    camera.set_tool(sim::ToolPose{m.world.scene.rcm_world(), m.world.scene.T_world_psmbase * tip_psmbase});
    camera.capture(tk, static_cast<std::uint64_t>(k), m.frame);
  } catch (...) {
    points_camera.clear();
    return 0;
  }
  points_camera = m.frame.cloud.points;
  return points_camera.size();
}

double SimScene::true_clearance(double t, const Vec3& tip_psmbase) noexcept {
  try {
    return impl_->truth->clearance(t, impl_->world.scene.T_world_psmbase * tip_psmbase, impl_->world.scene.rcm_world());
  } catch (...) {
    return std::numeric_limits<double>::quiet_NaN();
  }
}

// ------------------------------------------------------------------------------------------------
// SimMaster

struct SimMaster::Impl {
  SimWorld world;
  std::unique_ptr<sim::MtmDevice> mtm;
  std::unique_ptr<sim::SimulatedOperator> hand;
  teleop::PortEnergyMeter port;
  Vec3 aim = Vec3::Zero();
};

SimMaster::SimMaster(const std::string& study_config, const std::string& scenario, int run)
    : impl_(std::make_unique<Impl>()) {
  impl_->world = make_sim_world(study_config, scenario, run);
  try {
    std::tie(impl_->mtm, impl_->hand) = study::mapping::make_master_side(impl_->world.study, derive_seed(impl_->world.seed, 5));
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("teleop: ") + e.what());
  }
}
SimMaster::~SimMaster() = default;

void SimMaster::step(double t, const Vec3& target_mtm, const Vec3& force) noexcept {
  Impl& m = *impl_;
  if (target_mtm.allFinite()) m.aim = target_mtm;
  m.hand->set_intent(t, m.aim);
  const auto st = sim::hold_interval(*m.mtm, *m.hand, t, force.allFinite() ? force : Vec3::Zero(),
                                     m.world.study.loop.world_dt, m.world.study.teleop.substeps);
  m.port.add(st.render_applied, st.dx, st.dissipation);
}
double SimMaster::dt() const { return impl_->world.study.loop.world_dt; }
Vec3 SimMaster::position() const { return impl_->mtm->position(); }
double SimMaster::port_energy() const { return impl_->port.energy().net; }
double SimMaster::port_max_prefix_energy() const { return impl_->port.energy().max_prefix; }
double SimMaster::operator_work_against() const { return impl_->port.energy().operator_work_against; }

}  // namespace frdac::ros1
