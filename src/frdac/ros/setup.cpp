#include "frdac/ros/setup.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

#include "frdac/core/downsample.hpp"
#include "frdac/core/io.hpp"
#include "frdac/core/mesh_ops.hpp"
#include "frdac/core/rng.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/phantom.hpp"
#include "frdac/sim/trajectory.hpp"
#include "frdac/study/config_mapping.hpp"

namespace frdac::ros1 {

namespace {

experiment::StudyConfig load_config(const std::string& path) {
  try {
    return path.empty() ? experiment::default_study_config() : experiment::load_study_config(path);
  } catch (const std::exception& e) {
    throw std::runtime_error("study_config '" + path + "': " + e.what());
  }
}

const experiment::ScenarioConfig& scenario_of(const experiment::StudyConfig& c, const std::string& name) {
  const auto* sc = experiment::find_scenario(c, name);
  if (!sc) {
    std::string known;
    for (const auto& s : c.scenarios) known += (known.empty() ? "" : ", ") + s.name;
    throw std::runtime_error(fmt::format("scenario '{}' is not in the study config (known: {})", name, known));
  }
  return *sc;
}

}  // namespace

NodeSetup make_node_setup(const NodeSetupSpec& spec) {
  NodeSetup s;
  s.study = load_config(spec.study_config);
  const auto& sc = scenario_of(s.study, spec.scenario);
  const auto method = experiment::parse_method(spec.method);
  if (!method) throw std::runtime_error("method '" + spec.method + "' (expected ours or ryden)");
  if (!(spec.haptic_rate_hz >= 100.0 && spec.haptic_rate_hz <= 10000.0))
    throw std::runtime_error(fmt::format("rate_hz {} outside [100, 10000]", spec.haptic_rate_hz));
  s.study.loop.haptic_rate_hz = spec.haptic_rate_hz;
  s.study.loop.paper_faithful_single_loop = false;  // the node is the multi-rate design: its own timer ticks
  s.pipeline = study::mapping::pipeline_config(s.study, sc, *method);
  s.pipeline.ryden_uncapped_every = 0;  // the uncapped cost sampler is for the simulated study only
  s.d_safe_m = experiment::effective_d_safe(s.study, sc, *method);
  if (spec.d_safe_m) s.pipeline.controller.d_safe = *spec.d_safe_m;
  if (spec.epsilon_m) s.pipeline.surgeon.epsilon = *spec.epsilon_m;
  if (spec.surgeon_speed_mps) s.pipeline.surgeon_speed = *spec.surgeon_speed_mps;
  if (auto r = s.pipeline.validate(); !r.empty()) throw std::runtime_error("pipeline parameters: " + r);

  // The model: what the surgeon pre-scanned, in its own frame (the study's phantom at rest).
  LengthUnit unit;
  try {
    unit = parse_length_unit(spec.model_units);
  } catch (const std::exception& e) {
    throw std::runtime_error("model_units '" + spec.model_units + "': " + e.what());
  }
  if (spec.model_mesh == "procedural") {
    s.inputs.mesh_model = phantom::generate_phantom(s.study.phantom.procedural);
  } else {
    try {
      s.inputs.mesh_model = read_mesh(spec.model_mesh, unit);
    } catch (const std::exception& e) {
      throw std::runtime_error("model_mesh '" + spec.model_mesh + "': " + e.what());
    }
    if (s.inputs.mesh_model.vertex_normals.size() != s.inputs.mesh_model.vertices.size())
      s.inputs.mesh_model.vertex_normals = area_weighted_vertex_normals(s.inputs.mesh_model);
  }
  if (auto r = validate(s.inputs.mesh_model); !r.empty()) throw std::runtime_error("model_mesh '" + spec.model_mesh + "': " + r);
  // Registration model cloud: N_s vertices spread over the surface, as frdac::study does.
  s.inputs.cloud_model = downsample_farthest(vertices_as_cloud(s.inputs.mesh_model), static_cast<std::size_t>(s.study.registration.n_s));

  if (spec.reference == "scenario") {
    const auto ref = sim::make_reference_trajectory(s.inputs.mesh_model, study::mapping::trajectory_config(s.study, sc));
    if (!ref.ok()) throw std::runtime_error("reference 'scenario': " + ref.reason);
    s.inputs.reference_model = ref.points_model;
  } else {
    s.inputs.reference_model = read_reference_csv(spec.reference, unit == LengthUnit::Millimetre ? 1e-3 : 1.0);
  }
  return s;
}

SimWorld make_sim_world(const std::string& study_config, const std::string& scenario, int run) {
  SimWorld w;
  w.study = load_config(study_config);
  const auto& sc = scenario_of(w.study, scenario);
  w.scenario_name = sc.name;
  if (run < 1) throw std::runtime_error(fmt::format("run {} (must be >= 1)", run));
  w.run = run;
  w.seed = experiment::run_seed(w.study, sc, run);
  w.scene = sim::SceneConfig::for_reference(sc.reference == "ref2" ? 2 : 1, w.study.camera.standoff);
  w.psm = study::mapping::psm_config(w.study, derive_seed(w.seed, 2));
  w.home_tip_psmbase = w.scene.T_world_psmbase.inverse() * w.scene.home_tip_world;
  w.d_safe_m = experiment::effective_d_safe(w.study, sc, experiment::Method::Ours);
  return w;
}

TruthMonitor::TruthMonitor(std::shared_ptr<const phantom::Deformation> deformation, double ctg_radius,
                           double ctg_length, double d_safe, double tolerance)
    : deform_(std::move(deformation)), truth_(deform_->rest()), radius_(ctg_radius), length_(ctg_length),
      d_safe_(d_safe), tol_(tolerance) {
  w_max_ = deform_->weights().empty() ? 0.0 : *std::max_element(deform_->weights().begin(), deform_->weights().end());
}

double TruthMonitor::clearance(double t, const Vec3& tip_W, const Vec3& rcm_W) {
  if (!tip_W.allFinite() || !rcm_W.allFinite() || !std::isfinite(t)) return std::numeric_limits<double>::quiet_NaN();
  proximity::Capsule ctg;
  ctg.p0 = tip_W;
  const Vec3 back = rcm_W - tip_W;
  ctg.p1 = tip_W + back * (std::min(length_, back.norm()) / std::max(back.norm(), 1e-12));
  ctg.radius = radius_;
  const double c_now = deform_->scale_at(t);
  auto res = query_.query(truth_, ctg);
  const double drift = std::abs(c_now - scale_) * w_max_;
  const bool ambiguous = res.d_min - drift < d_safe_ && res.d_min + drift >= d_safe_;
  if (drift > 0.0 && (drift > tol_ || ambiguous)) {
    vertices_ = deform_->vertices_at_scale(c_now);
    truth_.update(vertices_);
    scale_ = c_now;
    res = query_.query(truth_, ctg);
    ++refreshes_;
  }
  return res.status == proximity::QueryStatus::Ok ? res.d_min : std::numeric_limits<double>::quiet_NaN();
}

std::vector<Vec3> read_reference_csv(const std::string& path, double scale) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("reference trajectory: cannot open " + path);
  std::vector<Vec3> pts;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    for (char& c : line)
      if (c == ',' || c == ';' || c == '\t') c = ' ';
    std::istringstream ss(line);
    std::vector<double> v;
    double x;
    while (ss >> x) v.push_back(x);
    const bool numeric = ss.eof();
    if (!numeric || (v.size() != 3 && v.size() != 4)) {
      if (pts.empty() && n == 1 && !numeric) continue;  // a header line
      throw std::runtime_error(fmt::format("reference trajectory {}: line {} is not 'x,y,z' or 'index,x,y,z'", path, n));
    }
    const std::size_t o = v.size() - 3;
    const Vec3 p = Vec3(v[o], v[o + 1], v[o + 2]) * scale;
    if (!p.allFinite()) throw std::runtime_error(fmt::format("reference trajectory {}: line {} is not finite", path, n));
    pts.push_back(p);
  }
  if (pts.size() < 2) throw std::runtime_error("reference trajectory " + path + ": fewer than 2 points");
  return pts;
}

}  // namespace frdac::ros1
