/// `frdac trajectory`: the paper's reference trajectory Ref1 (static, d_n = 10 mm) or Ref2
/// (dynamic, d_n = 20 mm) on the phantom at rest, in the model frame (paper Sec. III-D1;
/// docs/sim.md, "Reference trajectories"). Optional CSV with the 72 points in metres.
#include <fmt/format.h>

#include <memory>
#include <numbers>

#include "command.hpp"
#include "frdac/core/io.hpp"
#include "frdac/phantom/phantom.hpp"
#include "frdac/phantom/regions.hpp"
#include "frdac/sim/trajectory.hpp"

namespace {

struct Options {
  int ref = 1;
  std::string out;
  std::size_t triangles = 122806;
  std::uint64_t seed = 0;
  bool seed_set = false;
};

void add(frdac::cli::Parents& p) {
  auto* c = p.root.add_subcommand("trajectory", "Reference trajectory Ref1/Ref2 on the phantom (model frame)");
  auto o = std::make_shared<Options>();
  c->add_option("--ref", o->ref, "1 (static, d_n = 10 mm) or 2 (dynamic, d_n = 20 mm)")->check(CLI::IsMember({1, 2}));
  c->add_option("--out", o->out, "CSV output: index,x,y,z in metres (model frame)");
  c->add_option("--triangles", o->triangles, "phantom triangle count (paper: 122806)")->check(frdac::cli::in_range<std::size_t>(1000, frdac::cli::kMaxTriangles));
  auto* s = c->add_option("--seed", o->seed, "vertex-selection jitter seed (default: the reference's own)")->check(frdac::cli::seed_range());
  c->callback([o, s] {
    using namespace frdac;
    using namespace frdac::sim;
    TrajectoryConfig cfg = o->ref == 1 ? TrajectoryConfig::ref1() : TrajectoryConfig::ref2();
    if (s->count() > 0) cfg.seed = o->seed;
    frdac::cli::progress("trajectory: generating the phantom (" + std::to_string(o->triangles) + " triangles)");
    phantom::PhantomConfig pc;
    pc.triangles = o->triangles;
    TriangleMesh mesh;
    try {
      mesh = phantom::generate_phantom(pc);
    } catch (const std::exception& e) {
      frdac::cli::progress(std::string("trajectory: ") + e.what());
      throw CLI::RuntimeError(1);
    }
    const ReferenceTrajectory t = make_reference_trajectory(mesh, cfg);
    if (!t.ok()) {
      frdac::cli::progress("trajectory: " + t.reason);
      frdac::cli::print_json({{"status", to_string(t.status)}, {"reason", t.reason}});
      throw CLI::RuntimeError(1);
    }
    frdac::cli::progress("trajectory: surface distances");
    const SurfaceDistance sd = surface_distance(t.points_model, mesh);
    if (!o->out.empty()) {
      std::string csv = "index,x,y,z\n";
      for (std::size_t k = 0; k < t.points_model.size(); ++k)
        csv += fmt::format("{},{},{},{}\n", k, t.points_model[k].x(), t.points_model[k].y(), t.points_model[k].z());
      try {
        frdac::write_file_atomic(o->out, csv);
      } catch (const std::exception& e) {
        frdac::cli::progress(std::string("trajectory: ") + e.what());
        throw CLI::RuntimeError(1);
      }
    }
    nlohmann::json regions = nlohmann::json::array();
    for (auto l : t.raw_labels) regions.push_back(std::string(phantom::region_name(static_cast<phantom::Region>(l))));
    const Vec3 c0 = t.circle.centre, n = t.circle.normal;
    nlohmann::json j;
    j["status"] = "ok";
    j["ref"] = o->ref;
    j["points"] = t.points_model.size();
    j["radius_mm"] = t.circle.radius * 1e3;
    j["normal"] = {n.x(), n.y(), n.z()};
    j["centre_mm"] = {c0.x() * 1e3, c0.y() * 1e3, c0.z() * 1e3};
    j["offset_mm"] = t.offset * 1e3;
    j["min_surface_distance_mm"] = sd.min * 1e3;
    j["mean_surface_distance_mm"] = sd.mean * 1e3;
    j["max_surface_distance_mm"] = sd.max * 1e3;
    j["n_raw"] = t.raw_points.size();
    j["raw_regions"] = regions;
    j["regions_covered"] = t.regions;
    j["fit_rms_mm"] = t.circle.rms * 1e3;
    j["min_signed_distance_mm"] = sd.min_signed * 1e3;
    j["points_inside_tissue"] = sd.inside;
    j["attempts"] = t.attempts;
    j["frame"] = "model (= world at rest), metres in the CSV";
    if (!o->out.empty()) j["out"] = o->out;
    frdac::cli::print_json(j);
  });
}

}  // namespace
FRDAC_REGISTER_COMMAND(add);
