/// @file module.cpp
/// The `frdac._core` extension: one submodule per stage (io, phantom, proximity, registration,
/// control, study), re-exported by the pure-Python package `frdac` (python/frdac/).
///
/// Error contract (docs/python.md, "Errors"): frdac::IoError -> OSError; std::invalid_argument,
/// experiment::ConfigError and bad arrays -> ValueError; any other std::exception -> RuntimeError.
/// Every message is the C++ one.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <nlohmann/json.hpp>

#include "arrays.hpp"
#include "bindings.hpp"
#include "frdac/core/io.hpp"
#include "frdac/experiment/config.hpp"
#include "frdac/experiment/statistics.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/phantom.hpp"
#include "frdac/study/runner.hpp"

namespace py = pybind11;
using namespace frdac;
using namespace frdac::python;

namespace {

LengthUnit unit_of(const std::string& units) { return parse_length_unit(units); }

// --- io --------------------------------------------------------------------------------------------

void bind_io(py::module_& m) {
  m.doc() = "Mesh and point-cloud files (PLY, STL, OBJ; PLY, PCD), converted to metres.";
  m.def(
      "read_mesh",
      [](const std::string& path, const std::string& units) {
        TriangleMesh mesh = read_mesh(path, unit_of(units));
        return py::make_tuple(from_points(std::move(mesh.vertices)), from_faces(std::move(mesh.triangles)));
      },
      py::arg("path"), py::arg("units") = "m",
      "Reads a mesh (.ply/.stl/.obj). Returns (V, F): (N,3) float64 metres and (M,3) int32.\n"
      "`units` is the file's length unit, 'm' or 'mm'. Raises OSError for a missing, unreadable or\n"
      "malformed file, ValueError for an unknown unit.");
  m.def(
      "write_mesh",
      [](const std::string& path, const py::object& V, const py::object& F, bool binary, const std::string& units) {
        TriangleMesh mesh;
        mesh.vertices = to_points(V, "V");
        mesh.triangles = to_faces(F, mesh.vertices.size(), "F");
        write_mesh(path, mesh, binary ? Encoding::Binary : Encoding::Ascii, unit_of(units));
      },
      py::arg("path"), py::arg("V"), py::arg("F"), py::arg("binary") = true, py::arg("units") = "m",
      "Writes a mesh (.ply/.stl/.obj) atomically (a failed write keeps the old file). V in metres,\n"
      "written in `units`.");
  m.def(
      "read_cloud",
      [](const std::string& path, const std::string& units) {
        PointCloud c = read_cloud(path, unit_of(units));
        py::object normals = py::none();
        if (c.has_normals()) normals = from_points(std::move(c.normals));
        return py::make_tuple(from_points(std::move(c.points)), normals);
      },
      py::arg("path"), py::arg("units") = "m",
      "Reads a cloud (.ply/.pcd). Returns (P, N): (K,3) float64 metres and the (K,3) normals or None.");
  m.def(
      "write_cloud",
      [](const std::string& path, const py::object& P, const py::object& normals, bool binary,
         const std::string& units) {
        PointCloud c;
        c.points = to_points(P, "P");
        if (!normals.is_none()) {
          c.normals = to_points(normals, "normals");
          if (c.normals.size() != c.points.size()) throw py::value_error("normals: expected one per point");
        }
        write_cloud(path, c, binary ? Encoding::Binary : Encoding::Ascii, unit_of(units));
      },
      py::arg("path"), py::arg("P"), py::arg("normals") = py::none(), py::arg("binary") = true,
      py::arg("units") = "m", "Writes a cloud (.ply/.pcd) atomically, with normals when given.");
  m.def(
      "metres_per", [](const std::string& units) { return metres_per(unit_of(units)); }, py::arg("units"),
      "Metres per file unit: 'm' -> 1.0, 'mm' -> 0.001.");
}

// --- phantom ---------------------------------------------------------------------------------------

class PyDeformation {
 public:
  PyDeformation(const py::object& V, const py::object& F, const py::object& labels, const std::string& level,
                std::uint64_t seed, double amplitude, double frequency, const std::string& profile, double phase) {
    TriangleMesh rest;
    rest.vertices = to_points(V, "V", false);
    rest.triangles = to_faces(F, rest.vertices.size(), "F");
    rest.labels = to_labels(labels, rest.vertices.size(), "labels");
    phantom::DeformationConfig c;
    c.level = phantom::parse_level(level);
    c.profile = phantom::parse_profile(profile);
    c.amplitude = amplitude;
    c.frequency = frequency;
    c.phase = to_finite(phase, "phase");
    c.anatomy_seed = seed;
    if (!std::isfinite(amplitude) || !std::isfinite(frequency))
      throw py::value_error("amplitude and frequency must be finite (negative = the level's default)");
    def_ = std::make_unique<phantom::Deformation>(std::move(rest), c);
  }
  py::array_t<double> vertices_at(double t) const { return from_points(def_->vertices_at(to_finite(t, "t"))); }
  std::string level_at(double t) const { return phantom::level_name(def_->level_at(to_finite(t, "t"))); }
  double scale_at(double t) const { return def_->scale_at(to_finite(t, "t")); }
  double amplitude() const {
    const auto& c = def_->config();
    return c.amplitude >= 0.0 ? c.amplitude : phantom::nominal_amplitude(c.level);
  }
  py::array_t<double> weights() const {
    const auto& w = def_->weights();
    py::array_t<double> a(static_cast<py::ssize_t>(w.size()));
    std::copy(w.begin(), w.end(), a.mutable_data());
    return a;
  }

 private:
  std::unique_ptr<phantom::Deformation> def_;
};

void bind_phantom(py::module_& m) {
  m.doc() = "The in-silico aorta phantom and its respiratory deformation.";
  m.def(
      "generate",
      [](std::size_t triangles, std::uint64_t seed, bool labels) -> py::object {
        phantom::PhantomConfig c;
        c.triangles = triangles;
        c.seed = seed;
        TriangleMesh mesh;
        {
          py::gil_scoped_release release;
          mesh = phantom::generate_phantom(c);
        }
        py::array_t<double> V = from_points(std::move(mesh.vertices));
        py::array_t<std::int32_t> F = from_faces(std::move(mesh.triangles));
        if (labels) return py::make_tuple(V, F, from_labels(std::move(mesh.labels)));
        return py::make_tuple(V, F);
      },
      py::arg("triangles") = 122806, py::arg("seed") = 0, py::arg("labels") = false,
      "Generates the aorta phantom at rest with exactly `triangles` triangles (even, 1,000 to 2e7).\n"
      "`seed` jitters the anatomy (0 = nominal). Returns (V, F) in metres, or (V, F, labels) with the\n"
      "per-vertex region labels when `labels` is true (the deformation's weights need them). The same\n"
      "mesh as `frdac phantom --triangles T --seed S`. Raises ValueError for an invalid count.");
  py::class_<PyDeformation>(m, "Deformation",
                            "The respiratory deformation of a rest mesh (docs/phantom.md): vertices_at(t).")
      .def(py::init<const py::object&, const py::object&, const py::object&, const std::string&, std::uint64_t, double,
                    double, const std::string&, double>(),
           py::arg("V"), py::arg("F"), py::arg("labels") = py::none(), py::arg("level") = "slow", py::arg("seed") = 0,
           py::arg("amplitude") = -1.0, py::arg("frequency") = -1.0, py::arg("profile") = "sine",
           py::arg("phase") = 0.0,
           "Rest mesh (V, F[, labels]) and the level: static|slow|fast|super-fast|mixed|inspiration|\n"
           "expiration. `seed` is the anatomy seed the phantom was generated with (labelled meshes).\n"
           "amplitude [m] and frequency [Hz] < 0 take the level's calibrated values; profile is\n"
           "sine|breathing|pump.")
      .def("vertices_at", &PyDeformation::vertices_at, py::arg("t"),
           "Vertex positions [m] at time t [s], (N,3) float64, the rest mesh's order.")
      .def("level_at", &PyDeformation::level_at, py::arg("t"), "The level active at t (differs only for mixed).")
      .def("scale_at", &PyDeformation::scale_at, py::arg("t"), "The displacement scale c(t) in [0, 1].")
      .def_property_readonly("amplitude", &PyDeformation::amplitude, "The amplitude A [m] in use.")
      .def_property_readonly("weights", &PyDeformation::weights, "Per-vertex displacement weights, (N,).");
}

// --- study -----------------------------------------------------------------------------------------

void bind_study(py::module_& m) {
  m.doc() = "The in-silico study: run it from YAML and get summary.json as a dict (frdac.study.run).";
  m.def(
      "_run_yaml",
      [](const std::string& yaml_text, const std::string& origin, const std::string& out, int jobs, bool force) {
        const experiment::StudyConfig cfg = experiment::parse_study_config(yaml_text, origin);
        if (const std::string why = experiment::validate(cfg); !why.empty())
          throw experiment::ConfigError(origin + ": " + why);
        if (jobs < 1) throw py::value_error("jobs must be >= 1");
        nlohmann::json summary;
        {
          py::gil_scoped_release release;
          summary = study::run_study(cfg, out, jobs, {}, force);
        }
        return summary.dump();
      },
      py::arg("yaml_text"), py::arg("origin"), py::arg("out"), py::arg("jobs"), py::arg("force"));
  m.def(
      "_validate_yaml",
      [](const std::string& yaml_text, const std::string& origin) {
        const experiment::StudyConfig cfg = experiment::parse_study_config(yaml_text, origin);
        if (const std::string why = experiment::validate(cfg); !why.empty())
          throw experiment::ConfigError(origin + ": " + why);
        return experiment::to_yaml(cfg);
      },
      py::arg("yaml_text"), py::arg("origin"));
  m.def(
      "default_config_yaml", [] { return experiment::to_yaml(experiment::default_study_config()); },
      "The default study config (every key) as YAML text.");
  m.def(
      "welch_t_test",
      [](const std::vector<double>& a, const std::vector<double>& b) {
        const experiment::TTestResult r = experiment::welch_t_test(a, b);
        const experiment::Interval ci = experiment::mean_difference_ci(r);
        py::dict d;
        d["status"] = std::string(experiment::to_string(r.status));
        d["t"] = r.t;
        d["df"] = r.df;
        d["p"] = r.p;
        d["mean1"] = r.mean1;
        d["mean2"] = r.mean2;
        d["ci95"] = py::make_tuple(ci.lo, ci.hi);
        d["label"] = std::string(experiment::significance_label(r.p));
        return d;
      },
      py::arg("a"), py::arg("b"),
      "The study's Welch t-test of a - b (two-sided): {status, t, df, p, mean1, mean2, ci95, label},\n"
      "label in the paper's notation (p<<0.05, p<0.05, n.s.).");
  m.def(
      "read_config_text", [](const std::string& path) { return experiment::read_config_text(path); },
      py::arg("path"), "The text of a YAML config file (ValueError for a missing or special file).");
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "frdac: forbidden-region dynamic active constraints (C++ core).";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const IoError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    } catch (const experiment::ConfigError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  py::module_ io = m.def_submodule("io");
  bind_io(io);
  py::module_ ph = m.def_submodule("phantom");
  bind_phantom(ph);
  py::module_ px = m.def_submodule("proximity");
  bind_proximity(px);
  py::module_ rg = m.def_submodule("registration");
  bind_registration(rg);
  py::module_ ct = m.def_submodule("control");
  bind_control(ct);
  py::module_ st = m.def_submodule("study");
  bind_study(st);
  m.attr("__version__") = FRDAC_VERSION;
}
