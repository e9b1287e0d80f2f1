/// @file bind_proximity.cpp
/// `frdac.proximity`: the DIBS model (build, update, update_pose) and the capsule query, one at a
/// time (`query`, GIL held, warm-started like the pipeline's 1 kHz loop) or batched (`query_many`,
/// GIL released, one query object per call so threads may share a model).
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <limits>
#include <memory>

#include "arrays.hpp"
#include "bindings.hpp"
#include "frdac/proximity/capsule_query.hpp"
#include "frdac/proximity/proximity_model.hpp"

namespace frdac::python {
namespace {

using proximity::Capsule;
using proximity::CapsuleQuery;
using proximity::ProximityModel;
using proximity::ProximityResult;
using proximity::QueryOptions;
using proximity::QueryStatus;

const char* status_name(QueryStatus s) {
  switch (s) {
    case QueryStatus::Ok: return "ok";
    case QueryStatus::NoneInRange: return "none_in_range";
    case QueryStatus::EmptyModel: return "empty_model";
    case QueryStatus::InvalidInput: return "invalid_input";
  }
  return "unknown";
}

proximity::SphereMode parse_mode(const std::string& m) {
  if (m == "certified") return proximity::SphereMode::Certified;
  if (m == "implicit") return proximity::SphereMode::Implicit;
  if (m == "refit") return proximity::SphereMode::Refit;
  throw py::value_error("mode: expected certified|implicit|refit, got '" + m + "'");
}

QueryOptions options_of(double max_clearance) {
  if (std::isnan(max_clearance) || max_clearance <= 0.0)
    throw py::value_error("max_clearance must be > 0 (inf = no cut-off)");
  QueryOptions o;
  o.max_clearance = max_clearance;
  return o;
}

py::dict update_dict(const proximity::UpdateResult& r) {
  py::dict d;
  d["version"] = r.version;
  d["max_kappa"] = r.max_kappa;
  d["rebuild_recommended"] = r.rebuild_recommended;
  d["degenerate"] = r.degenerate;
  return d;
}

void raise_if_failed(const proximity::UpdateResult& r) {
  if (r.status != proximity::UpdateStatus::Ok)
    throw py::value_error(proximity::to_string(r.status) + (r.reason.empty() ? "" : ": " + r.reason));
}

/// K capsules from (K,3) endpoint arrays and a scalar or (K,) radius, validated.
std::vector<Capsule> capsules_of(const py::object& P0, const py::object& P1, const py::object& radius) {
  const std::vector<Vec3> a = to_points(P0, "P0");
  const std::vector<Vec3> b = to_points(P1, "P1");
  if (a.size() != b.size()) throw py::value_error("P0 and P1 must have the same number of rows");
  DoubleArray r = DoubleArray::ensure(radius);
  if (!r) throw py::value_error("radius: not convertible to float64");
  const bool scalar = r.ndim() == 0 || r.size() == 1;
  if (!scalar && (r.ndim() != 1 || static_cast<std::size_t>(r.shape(0)) != a.size()))
    throw py::value_error("radius: expected a scalar or shape (K,)");
  std::vector<Capsule> caps(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    const double rk = r.data()[scalar ? 0 : k];
    if (!std::isfinite(rk) || rk < 0.0) throw py::value_error("radius: row " + std::to_string(k) + " is not finite and >= 0");
    caps[k] = {a[k], b[k], rk};
  }
  return caps;
}

class PyModel {
 public:
  PyModel(const py::object& V, const py::object& F, const std::string& mode) {
    TriangleMesh mesh;
    mesh.vertices = to_points(V, "V");
    mesh.triangles = to_faces(F, mesh.vertices.size(), "F");
    num_vertices_ = mesh.vertices.size();
    num_triangles_ = mesh.triangles.size();
    proximity::ModelConfig c;
    c.mode = parse_mode(mode);
    py::gil_scoped_release release;
    model_ = std::make_unique<ProximityModel>(mesh, c);
  }

  py::dict update(const py::object& V) {
    std::vector<Vec3> v = to_points(V, "V");
    if (v.size() != num_vertices_)
      throw py::value_error("V: expected " + std::to_string(num_vertices_) + " vertices (the build mesh's), got " +
                            std::to_string(v.size()));
    proximity::UpdateResult r;
    {
      py::gil_scoped_release release;
      r = model_->update(v);
    }
    raise_if_failed(r);
    return update_dict(r);
  }

  py::dict update_pose(double s, const py::object& R, const py::object& t) {
    Similarity3 T;
    T.s = to_finite(s, "s");
    T.R = to_mat3(R, "R");
    T.t = to_point(t, "t");
    const proximity::UpdateResult r = model_->update_pose(T);
    raise_if_failed(r);
    return update_dict(r);
  }

  py::dict rebuild() {
    proximity::UpdateResult r;
    {
      py::gil_scoped_release release;
      r = model_->rebuild();
    }
    raise_if_failed(r);
    return update_dict(r);
  }

  ProximityResult query(const py::object& p0, const py::object& p1, double radius, double max_clearance) {
    const Capsule c{to_point(p0, "p0"), to_point(p1, "p1"), to_finite(radius, "radius", true)};
    return query_.query(*model_, c, options_of(max_clearance));
  }

  py::object query_many(const py::object& P0, const py::object& P1, const py::object& radius, double max_clearance,
                        bool return_points) {
    const std::vector<Capsule> caps = capsules_of(P0, P1, radius);
    const QueryOptions opt = options_of(max_clearance);
    const auto k = static_cast<py::ssize_t>(caps.size());
    py::array_t<double> d(k);
    std::vector<Vec3> tool, tissue;
    if (return_points) {
      tool.resize(caps.size());
      tissue.resize(caps.size());
    }
    double* out = d.mutable_data();
    {
      py::gil_scoped_release release;
      CapsuleQuery q;  // per call: concurrent calls on one model never share warm-start state
      for (std::size_t i = 0; i < caps.size(); ++i) {
        const ProximityResult r = q.query(*model_, caps[i], opt);
        out[i] = r.status == QueryStatus::Ok ? r.d_min : std::numeric_limits<double>::infinity();
        if (return_points) {
          tool[i] = r.p_tool;
          tissue[i] = r.p_tissue;
        }
      }
    }
    if (!return_points) return d;
    return py::make_tuple(d, from_points(std::move(tool)), from_points(std::move(tissue)));
  }

  /// For the overhead benchmark: seconds per capsule of the plain C++ loop (no Python in it),
  /// best of `repeats` passes over the batch.
  double cpp_loop_seconds(const py::object& P0, const py::object& P1, const py::object& radius, int repeats) {
    if (repeats < 1) throw py::value_error("repeats must be >= 1");
    const std::vector<Capsule> caps = capsules_of(P0, P1, radius);
    if (caps.empty()) throw py::value_error("no capsules");
    py::gil_scoped_release release;
    double best = std::numeric_limits<double>::infinity();
    double sink = 0.0;
    for (int rep = 0; rep < repeats; ++rep) {
      CapsuleQuery q;
      const auto t0 = std::chrono::steady_clock::now();
      for (const Capsule& c : caps) sink += q.query(*model_, c).d_min;
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      best = std::min(best, s / static_cast<double>(caps.size()));
    }
    volatile double keep = sink;  // the answers are used, so the loop is not optimised away
    (void)keep;
    return best;
  }

  void reset_warm_start() { query_.reset(); }
  [[nodiscard]] std::uint64_t version() const { return model_->version(); }
  [[nodiscard]] std::size_t num_vertices() const { return num_vertices_; }
  [[nodiscard]] std::size_t num_triangles() const { return num_triangles_; }

 private:
  std::unique_ptr<ProximityModel> model_;
  CapsuleQuery query_;
  std::size_t num_vertices_ = 0, num_triangles_ = 0;
};

}  // namespace

void bind_proximity(py::module_& m) {
  m.doc() = "DIBS: the tool capsule against the deforming tissue mesh (docs/proximity.md).";
  py::class_<ProximityResult>(m, "QueryResult", "One capsule query's answer (lengths in metres, the model's frame).")
      .def_property_readonly("status", [](const ProximityResult& r) { return status_name(r.status); },
                             "ok | none_in_range | empty_model | invalid_input")
      .def_readonly("d_min", &ProximityResult::d_min, "Clearance from the capsule surface to the mesh [m] (< 0: overlap).")
      .def_readonly("d_axis", &ProximityResult::d_axis, "Distance from the capsule axis to the mesh [m].")
      .def_property_readonly("point_tool", [](const ProximityResult& r) { return from_vec3(r.p_tool); },
                             "Closest point on the capsule surface, (3,).")
      .def_property_readonly("point_tissue", [](const ProximityResult& r) { return from_vec3(r.p_tissue); },
                             "Closest point on the mesh, (3,).")
      .def_property_readonly("point_axis", [](const ProximityResult& r) { return from_vec3(r.p_axis); },
                             "Closest point on the capsule axis, (3,).")
      .def_property_readonly("direction", [](const ProximityResult& r) { return from_vec3(r.direction); },
                             "Unit vector tool -> tissue, (3,).")
      .def_property_readonly("barycentric", [](const ProximityResult& r) { return from_vec3(r.barycentric); },
                             "Barycentric coordinates of point_tissue on `triangle`, (3,).")
      .def_readonly("triangle", &ProximityResult::triangle, "Index of the closest triangle (-1 when none).")
      .def_readonly("segment_param", &ProximityResult::segment_param, "point_axis = p0 + t (p1 - p0).")
      .def_readonly("flags", &ProximityResult::flags, "QueryFlag bits (docs/proximity.md).")
      .def_readonly("snapshot_version", &ProximityResult::snapshot_version, "Model version the query read.")
      .def_readonly("nodes_visited", &ProximityResult::nodes_visited, "Tree nodes the traversal visited.")
      .def_readonly("exact_tests", &ProximityResult::exact_tests, "Exact double-precision segment-triangle tests.")
      .def("__repr__", [](const ProximityResult& r) {
        return std::string("QueryResult(status=") + status_name(r.status) + ", d_min=" + std::to_string(r.d_min) +
               ", triangle=" + std::to_string(r.triangle) + ")";
      });

  py::class_<PyModel>(m, "Model",
                      "A deforming tissue mesh prepared for DIBS queries: build once per topology, then\n"
                      "update(V) per frame or update_pose(s, R, t) for a similarity of the base mesh.")
      .def(py::init<const py::object&, const py::object&, const std::string&>(), py::arg("V"), py::arg("F"),
           py::arg("mode") = "certified",
           "V (N,3) float64 metres, F (M,3) integer. mode: certified (exact always, the default) |\n"
           "implicit | refit. Raises ValueError for non-finite vertices, bad indices or coordinates\n"
           "beyond +-100 m.")
      .def("update", &PyModel::update, py::arg("V"),
           "Publishes new vertex positions (same count and order). Returns {version, max_kappa,\n"
           "rebuild_recommended, degenerate}; ValueError (the model unchanged) on invalid input.")
      .def("update_pose", &PyModel::update_pose, py::arg("s"), py::arg("R"), py::arg("t"),
           "Publishes 'mesh = s R base + t' (the base = the last update or the build). R must be a\n"
           "rotation, s in [1e-3, 1e3]; ValueError otherwise (the model unchanged).")
      .def("rebuild", &PyModel::rebuild, "Rebuilds the hierarchy from the current base positions.")
      .def("query", &PyModel::query, py::arg("p0"), py::arg("p1"), py::arg("radius"),
           py::arg("max_clearance") = std::numeric_limits<double>::infinity(),
           "Queries the capsule {segment [p0, p1], radius} against the current mesh. Warm-started\n"
           "from this model's previous query (the answer does not depend on it). Returns QueryResult.")
      .def("query_many", &PyModel::query_many, py::arg("P0"), py::arg("P1"), py::arg("radius"),
           py::arg("max_clearance") = std::numeric_limits<double>::infinity(), py::arg("return_points") = false,
           "Queries K capsules: P0, P1 (K,3), radius a scalar or (K,). Releases the GIL. Returns d_min\n"
           "(K,) float64 (inf where nothing lies within max_clearance), or (d_min, point_tool (K,3),\n"
           "point_tissue (K,3)) with return_points.")
      .def("reset_warm_start", &PyModel::reset_warm_start, "Forgets query()'s warm-start state.")
      .def("_cpp_loop_seconds", &PyModel::cpp_loop_seconds, py::arg("P0"), py::arg("P1"), py::arg("radius"),
           py::arg("repeats") = 3)
      .def_property_readonly("version", &PyModel::version, "Published model version.")
      .def_property_readonly("num_vertices", &PyModel::num_vertices, "Vertex count of the build mesh.")
      .def_property_readonly("num_triangles", &PyModel::num_triangles, "Triangle count of the build mesh.");

  m.def(
      "brute_force",
      [](const py::object& V, const py::object& F, const py::object& p0, const py::object& p1, double radius) {
        const std::vector<Vec3> v = to_points(V, "V");
        const std::vector<Tri> f = to_faces(F, v.size(), "F");
        const Capsule c{to_point(p0, "p0"), to_point(p1, "p1"), to_finite(radius, "radius", true)};
        py::gil_scoped_release release;
        return proximity::brute_force_query(v, f, std::span<const Capsule>(&c, 1));
      },
      py::arg("V"), py::arg("F"), py::arg("p0"), py::arg("p1"), py::arg("radius"),
      "Reference: the exhaustive exact query over every triangle (same contract as Model.query).");
}

}  // namespace frdac::python
