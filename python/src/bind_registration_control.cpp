/// @file bind_registration_control.cpp
/// `frdac.registration` (one registration, the tracker) and `frdac.control` (the dissipative
/// controller with its energy ledger, the virtual surgeon).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <limits>
#include <memory>
#include <optional>

#include "arrays.hpp"
#include "bindings.hpp"
#include "frdac/control/dissipative_controller.hpp"
#include "frdac/control/virtual_surgeon.hpp"
#include "frdac/registration/pairwise.hpp"
#include "frdac/registration/tracker.hpp"

namespace frdac::python {
namespace {

PointCloud cloud_of(const py::object& P, const py::object& normals, const char* name) {
  PointCloud c;
  c.points = to_points(P, name, false);
  if (!normals.is_none()) {
    c.normals = to_points(normals, "normals");
    if (c.normals.size() != c.points.size()) throw py::value_error(std::string(name) + ": one normal per point expected");
  }
  return c;
}

py::array_t<double> matrix4(const Affine3& A) { return from_mat(A.matrix()); }

// --- registration ----------------------------------------------------------------------------------

class PyTracker {
 public:
  PyTracker(const py::object& model, const py::object& normals, bool reuse, bool affine, double noise_bound) {
    registration::TrackerConfig c;
    c.reuse_correspondences = reuse;
    c.refine_affine = affine;
    if (noise_bound > 0.0) c.solver.noise_bound = to_finite(noise_bound, "noise_bound");
    const PointCloud m = cloud_of(model, normals, "model");
    py::gil_scoped_release release;
    tracker_ = std::make_unique<registration::RegistrationTracker>(m, c);
  }
  py::dict update(const py::object& P) {
    const PointCloud cam = cloud_of(P, py::none(), "points");
    registration::TrackingResult r;
    {
      py::gil_scoped_release release;
      r = tracker_->update(cam);
    }
    py::dict d;
    d["status"] = registration::to_string(r.status);
    d["detail"] = registration::to_string(r.detail);
    d["reason"] = r.reason;
    d["T_camera_model"] = matrix4(r.T_camera_model);
    d["scale"] = r.S_camera_model.s;
    d["has_model"] = r.has_model;
    d["holding_last_good"] = r.holding_last_good;
    d["affine_applied"] = r.affine_applied;
    d["correspondences"] = r.correspondences;
    d["inliers"] = r.inliers;
    d["inlier_ratio"] = r.inlier_ratio;
    d["coverage"] = r.coverage;
    d["icp_rms_m"] = r.icp_rms;
    d["frame_ms"] = r.frame_ms;
    return d;
  }
  void reset() { tracker_->reset(); }
  void request_reextraction() { tracker_->request_reextraction(); }
  [[nodiscard]] double model_features_ms() const { return tracker_->model_features_ms(); }
  [[nodiscard]] std::size_t num_model_features() const { return tracker_->num_model_features(); }

 private:
  std::unique_ptr<registration::RegistrationTracker> tracker_;
};

void bind_registration_impl(py::module_& m) {
  m.doc() = "AC generation: FPFH, the TEASER-style robust solve with scale, affine refinement, tracking.";
  m.def(
      "_register_json",
      [](const py::object& source, const py::object& target, const py::object& source_normals, bool scale,
         bool affine, bool correspondences, double voxel, double length_scale, double normal_radius,
         double fpfh_radius, double noise_bound, double scale_min, double scale_max, int model_views,
         const py::object& viewpoint, std::uint64_t seed) {
        registration::PairwiseConfig c;
        c.scale = scale;
        c.affine = affine;
        c.correspondences = correspondences;
        c.voxel = voxel;
        c.length_scale = length_scale;
        c.model_views = model_views;
        c.normal_radius = normal_radius;
        c.fpfh_radius = fpfh_radius;
        c.noise_bound = noise_bound;
        c.scale_min = scale_min;
        c.scale_max = scale_max;
        c.viewpoint = to_point(viewpoint, "viewpoint");
        c.seed = seed;
        if (const std::string why = registration::validate(c); !why.empty()) throw py::value_error(why);
        const PointCloud s = cloud_of(source, source_normals, "source");
        const PointCloud t = cloud_of(target, py::none(), "target");
        registration::PairwiseResult r;
        {
          py::gil_scoped_release release;
          r = registration::register_pair(s, t, c);
        }
        return registration::to_json(r, c);
      },
      py::arg("source"), py::arg("target"), py::arg("source_normals"), py::arg("scale"), py::arg("affine"),
      py::arg("correspondences"), py::arg("voxel"), py::arg("length_scale"), py::arg("normal_radius"), py::arg("fpfh_radius"), py::arg("noise_bound"),
      py::arg("scale_min"), py::arg("scale_max"), py::arg("model_views"), py::arg("viewpoint"), py::arg("seed"));

  py::class_<PyTracker>(m, "Tracker",
                        "Keeps a model registered to a stream of clouds: FPFH once, then the correspondences\n"
                        "reused frame by frame (the study's tracker, docs/registration.md).")
      .def(py::init<const py::object&, const py::object&, bool, bool, double>(), py::arg("model"),
           py::arg("normals") = py::none(), py::arg("reuse_correspondences") = true, py::arg("affine") = true,
           py::arg("noise_bound") = 0.0,
           "model (N,3) metres in the model frame, with optional (N,3) normals. reuse_correspondences\n"
           "false runs the global round on every frame. noise_bound [m] 0 = the study's.")
      .def("update", &PyTracker::update, py::arg("points"),
           "Registers one camera cloud (K,3). Returns a dict: status (initialized|tracked|\n"
           "re_extracted|failed), T_camera_model (4,4), scale, inliers, correspondences, coverage,\n"
           "icp_rms_m, frame_ms, reason. A failed frame keeps the last good model (holding_last_good).")
      .def("reset", &PyTracker::reset, "Forgets the model pose (the next update runs the global round).")
      .def("request_reextraction", &PyTracker::request_reextraction, "Re-extracts the features on the next frame.")
      .def_property_readonly("model_features_ms", &PyTracker::model_features_ms, "Wall time of the model features [ms] (once).")
      .def_property_readonly("num_model_features", &PyTracker::num_model_features, "Model feature points (all views).");
}

// --- control ---------------------------------------------------------------------------------------

const char* regime_name(control::Regime r) {
  switch (r) {
    case control::Regime::off: return "off";
    case control::Regime::elastic: return "elastic";
    case control::Regime::slip: return "slip";
    case control::Regime::released: return "released";
    case control::Regime::error: return "error";
  }
  return "unknown";
}

const char* step_kind_name(control::StepKind k) {
  switch (k) {
    case control::StepKind::free: return "free";
    case control::StepKind::constrained: return "constrained";
    case control::StepKind::constrained_fallback: return "constrained_fallback";
    case control::StepKind::finished: return "finished";
    case control::StepKind::invalid: return "invalid";
  }
  return "unknown";
}

class PyController {
 public:
  explicit PyController(const control::DissipativeConfig& c) : ctl_(c) {}

  control::DissipativeOutput step(const py::object& v_pen, const py::object& v_mov, const py::object& p_tip,
                                  double d_min, double target_distance, double period) {
    control::DissipativeInput in;
    if (std::isnan(d_min)) throw py::value_error("d_min must not be NaN (inf = nothing in range)");
    in.none_in_range = std::isinf(d_min) && d_min > 0.0;
    if (std::isinf(d_min) && d_min < 0.0) throw py::value_error("d_min must not be -inf");
    in.d_min = d_min;
    in.v_pen = to_point(v_pen, "v_pen");
    in.v_mov = to_point(v_mov, "v_mov");
    const Vec3 tip = to_point(p_tip, "p_tip");
    if (std::isnan(target_distance) || target_distance < 0.0) throw py::value_error("target_distance must be >= 0");
    in.target_distance = target_distance;
    in.period = to_finite(period, "period");
    if (in.period <= 0.0) throw py::value_error("period must be > 0");
    in.dx = prev_tip_ ? Vec3(tip - *prev_tip_) : Vec3::Zero();
    prev_tip_ = tip;
    return ctl_.update(in);
  }
  void reset() {
    ctl_.reset();
    prev_tip_.reset();
  }
  [[nodiscard]] const control::EnergyLedger& ledger() const { return ctl_.ledger(); }
  [[nodiscard]] py::array_t<double> z() const { return from_vec3(ctl_.z()); }

 private:
  control::DissipativeController ctl_;
  std::optional<Vec3> prev_tip_;
};

std::unique_ptr<PyController> make_controller(double sigma0, double sigma1, double coulomb_force, double transition,
                                              double d_safe, double phi_min, double phi_max, bool motion_gate,
                                              double theta_f, double breakaway_ratio, const std::string& v_pen_points_to) {
  control::DissipativeConfig c;
  c.sigma0 = sigma0;
  c.sigma1 = sigma1;
  c.coulomb_force = coulomb_force;
  c.transition = transition;
  c.d_safe = d_safe;
  c.phi_min = phi_min;
  c.phi_max = phi_max;
  c.motion_gate = motion_gate;
  c.theta_f = theta_f;
  c.breakaway_ratio = breakaway_ratio;
  if (v_pen_points_to == "tool") c.v_pen_points_to = control::PenAxis::tool;
  else if (v_pen_points_to == "tissue") c.v_pen_points_to = control::PenAxis::tissue;
  else throw py::value_error("v_pen_points_to: expected tool|tissue");
  if (const std::string why = control::validate(c); !why.empty()) throw py::value_error(why);
  return std::make_unique<PyController>(c);
}

void bind_control_impl(py::module_& m) {
  m.doc() = "AC enforcement: the dissipative controller (passive by construction) and the virtual surgeon.";
  py::class_<control::EnergyLedger>(m, "EnergyLedger", "Energy bookkeeping of the controller's port [J].")
      .def_readonly("delivered", &control::EnergyLedger::delivered, "Sum of the energy given to the tool.")
      .def_readonly("max_prefix", &control::EnergyLedger::max_prefix,
                    "Max over prefixes of the delivered energy (<= 0: passive so far).")
      .def_readonly("dissipated", &control::EnergyLedger::dissipated, "Sum of the dissipation D_k >= 0.")
      .def_readonly("stored", &control::EnergyLedger::stored, "Energy stored in the element now, V_N.")
      .def_readonly("max_identity_residual", &control::EnergyLedger::max_identity_residual,
                    "Largest residual of the per-tick energy identity (a check of the bookkeeping).")
      .def("__repr__", [](const control::EnergyLedger& l) {
        return "EnergyLedger(delivered=" + std::to_string(l.delivered) + ", max_prefix=" + std::to_string(l.max_prefix) +
               ", dissipated=" + std::to_string(l.dissipated) + ", stored=" + std::to_string(l.stored) + ")";
      });
  py::class_<control::DissipativeOutput>(m, "ControllerOutput", "One tick of the dissipative controller.")
      .def_property_readonly("force", [](const control::DissipativeOutput& o) { return from_vec3(o.force); },
                             "F_AC [N], (3,).")
      .def_property_readonly("damping_force",
                             [](const control::DissipativeOutput& o) { return from_vec3(o.damping_force); },
                             "F_d [N], (3,): the guarded damping part of force.")
      .def_property_readonly("z", [](const control::DissipativeOutput& o) { return from_vec3(o.z); },
                             "Elastic displacement [m] after the tick.")
      .def_property_readonly("axis", [](const control::DissipativeOutput& o) { return from_vec3(o.axis); },
                             "Axis n used this tick, unit, tool -> anatomy (zero when off).")
      .def_property_readonly("regime", [](const control::DissipativeOutput& o) { return regime_name(o.regime); },
                             "off | elastic | slip | released | error")
      .def_readonly("flags", &control::DissipativeOutput::flags, "dissipative_flags bits (docs/control.md).")
      .def_readonly("penetration", &control::DissipativeOutput::penetration, "p = d_safe - d_min [m].")
      .def_readonly("ramp", &control::DissipativeOutput::lambda, "Depth ramp lambda in [0, 1].")
      .def_readonly("gate", &control::DissipativeOutput::gate, "Motion gate w in [0, 1].")
      .def_readonly("phi", &control::DissipativeOutput::phi, "Gate angle between v_mov and n [rad].")
      .def_readonly("ceiling", &control::DissipativeOutput::ceiling, "Elastic ceiling zeta [m].")
      .def_readonly("stored_energy", &control::DissipativeOutput::stored_energy, "V_k = 0.5 sigma0 |z|^2 [J].")
      .def_readonly("dissipation", &control::DissipativeOutput::dissipation, "D_k >= 0 this tick [J].")
      .def_readonly("delivered_energy", &control::DissipativeOutput::delivered_energy,
                    "E_k = F_AC . dx, the energy given to the tool this tick [J].");

  py::class_<PyController>(m, "DissipativeController",
                           "The paper's dissipative FRDAC controller (Eq. (3), docs/control.md). Passive: the\n"
                           "energy it delivers never exceeds what the port put in (see `ledger`).")
      .def(py::init(&make_controller), py::arg("sigma0") = 700.0, py::arg("sigma1") = 10.0,
           py::arg("coulomb_force") = 10.5, py::arg("transition") = 0.002, py::arg("d_safe") = 0.010,
           py::arg("phi_min") = 80.0 * std::numbers::pi / 180.0, py::arg("phi_max") = 110.0 * std::numbers::pi / 180.0,
           py::arg("motion_gate") = true, py::arg("theta_f") = 0.0, py::arg("breakaway_ratio") = 1.0,
           py::arg("v_pen_points_to") = "tool",
           "SI units; the defaults are the paper's (Sec. III-F). ValueError for an invalid set.")
      .def("step", &PyController::step, py::arg("v_pen"), py::arg("v_mov"), py::arg("p_tip"), py::arg("d_min"),
           py::arg("target_distance") = std::numeric_limits<double>::infinity(), py::arg("period") = 1e-3,
           "One tick: penetration direction v_pen (3,), intended motion v_mov (3,), tool point p_tip (3,)\n"
           "[m] (its change since the previous step is the port displacement), clearance d_min [m]\n"
           "(inf = nothing in range). Returns ControllerOutput.")
      .def("reset", &PyController::reset, "Releases the element and clears the ledger.")
      .def_property_readonly("ledger", &PyController::ledger, py::return_value_policy::copy,
                             "The energy ledger (a copy): passivity means ledger.max_prefix <= 0.")
      .def_property_readonly("z", &PyController::z, "Elastic displacement z [m], (3,).");

  py::class_<control::VirtualSurgeon>(m, "VirtualSurgeon",
                                      "The virtual surgeon of Algorithm 1: target bookkeeping and the hybrid\n"
                                      "force-position step.")
      .def(py::init([](double epsilon, double stride_max, double compliance, const std::string& step,
                       bool latch_violation, bool reach_when_blocked) {
             control::VirtualSurgeonConfig c;
             c.epsilon = epsilon;
             c.stride_max = stride_max;
             c.hybrid.compliance = Vec3::Constant(compliance);
             if (step == "stride") c.hybrid.constrained_step = control::ConstrainedStep::stride;
             else if (step == "unit_mm") c.hybrid.constrained_step = control::ConstrainedStep::unit_mm;
             else if (step == "compliance_clipped") c.hybrid.constrained_step = control::ConstrainedStep::compliance_clipped;
             else throw py::value_error("constrained_step: expected stride|unit_mm|compliance_clipped");
             c.latch_violation = latch_violation;
             c.reach_when_blocked = reach_when_blocked;
             if (const std::string why = control::validate(c); !why.empty()) throw py::value_error(why);
             return std::make_unique<control::VirtualSurgeon>(c);
           }),
           py::arg("epsilon") = 0.008, py::arg("stride_max") = 0.002, py::arg("compliance") = 1000.0,
           py::arg("constrained_step") = "stride", py::arg("latch_violation") = false,
           py::arg("reach_when_blocked") = false,
           "epsilon [m] target-advance radius (8 mm static, 15 mm dynamic), stride_max [m];\n"
           "reach_when_blocked: also reached behind an engaged constraint within epsilon across its normal.")
      .def(
          "update_target",
          [](control::VirtualSurgeon& s, const py::object& targets, const py::object& tip, const py::object& blocked) {
            const std::vector<Vec3> t = to_points(targets, "targets");
            std::optional<Vec3> n;
            if (!blocked.is_none()) n = to_point(blocked, "blocked");
            const control::TargetUpdate u = s.update_target(t, to_point(tip, "tip"), n ? &*n : nullptr);
            py::dict d;
            d["valid"] = u.valid;
            d["index"] = u.index;
            d["target"] = from_vec3(u.target);
            d["distance"] = u.distance;
            d["v_mov"] = from_vec3(u.v_mov);
            d["advanced"] = u.advanced;
            d["reached_blocked"] = u.reached_blocked;
            d["finished"] = u.finished;
            return d;
          },
          py::arg("targets"), py::arg("tip"), py::arg("blocked") = py::none(),
          "Advances the target index; returns the current target and v_mov. blocked: the engaged\n"
          "constraint's outward unit normal (3,), or None.")
      .def(
          "step",
          [](control::VirtualSurgeon& s, const py::object& tip, const py::object& target, bool violation,
             const py::object& f_ac) {
            const control::SurgeonStep st =
                s.step(to_point(tip, "tip"), to_point(target, "target"), violation, to_point(f_ac, "f_ac"));
            py::dict d;
            d["dx"] = from_vec3(st.dx);
            d["kind"] = step_kind_name(st.kind);
            d["violation"] = st.violation;
            return d;
          },
          py::arg("tip"), py::arg("target"), py::arg("violation"), py::arg("f_ac"),
          "The commanded step dx [m]: free towards the target, or along S F_AC under a violation.")
      .def("reset", &control::VirtualSurgeon::reset, "Starts a new run at target 0.")
      .def_property_readonly("index", &control::VirtualSurgeon::index, "Current target index (0-based).")
      .def_property_readonly("finished", &control::VirtualSurgeon::finished, "The last target has been reached.");
}

}  // namespace

void bind_registration(py::module_& m) { bind_registration_impl(m); }
void bind_control(py::module_& m) { bind_control_impl(m); }

}  // namespace frdac::python
