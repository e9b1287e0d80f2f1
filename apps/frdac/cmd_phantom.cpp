/// `frdac phantom`: generates the procedural aorta phantom (docs/phantom.md), optionally deformed,
/// checks its contract and writes it (.ply/.stl/.obj, metres).
#include <cmath>
#include <memory>

#include "command.hpp"
#include "phantom_options.hpp"
#include "frdac/core/io.hpp"
#include "frdac/core/mesh_ops.hpp"
#include "frdac/core/timer.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/phantom.hpp"

namespace {

struct Options {
  std::size_t triangles = 122806;
  std::uint64_t seed = 0;
  std::string level = "static";
  std::string profile = "sine";
  double time = -1.0;
  double fillet = 0.005;
  std::string out;
  bool ascii = false;
  bool no_check = false;
};

[[noreturn]] void fail(const std::string& why) {
  frdac::cli::progress(why.rfind("phantom: ", 0) == 0 ? why : "phantom: " + why);
  throw CLI::RuntimeError(1);
}

void add(frdac::cli::Parents& p) {
  auto* c = p.root.add_subcommand("phantom", "Generate the procedural aorta phantom (exact triangle count), optionally deformed");
  auto o = std::make_shared<Options>();
  c->add_option("--triangles", o->triangles, "exact triangle count, even, >= 1000 (paper 122806; 23996 = 12,000 vertices)")->check(frdac::cli::in_range<std::size_t>(1000, frdac::cli::kMaxTriangles));
  c->add_option("--seed", o->seed, "anatomy jitter seed (0 = nominal anatomy)")->check(frdac::cli::seed_range());
  c->add_option("--level", o->level, "deformation: static|slow|fast|super-fast|mixed|inspiration|expiration");
  c->add_option("--profile", o->profile, "time profile of the dynamic levels: sine|breathing|pump");
  c->add_option("--time", o->time, "time [s] of the deformed state (default: the first peak of the level)")->check(frdac::cli::in_range<double>(0.0, 10000000.0));
  c->add_option("--fillet", o->fillet, "smooth-min blend at the branch origins [m]")->check(frdac::cli::in_range<double>(0.0, 0.05));
  c->add_option("--out", o->out, "output mesh (.ply/.stl/.obj, metres; PLY carries the region labels)");
  c->add_flag("--ascii", o->ascii, "write ASCII PLY/STL instead of binary");
  c->add_flag("--no-check", o->no_check, "skip the self-intersection check");
  c->callback([o] {
    using namespace frdac;
    cli::PhantomRun run = cli::generate_phantom_for("phantom", o->level, o->profile, o->seed, o->triangles, o->fillet, fail);
    const phantom::DeformationConfig dc = run.deformation;
    const double gen_ms = run.generate_ms;
    TriangleMesh mesh = std::move(run.rest);
    double t = o->time;
    double scale = 0.0;
    if (dc.level != phantom::Level::Static) {
      const phantom::Deformation def(mesh, dc);
      if (t < 0.0) {
        const double f = phantom::nominal_frequency(def.level_at(0.0));
        t = f > 0.0 ? 0.5 / f : 0.0;  // first peak of the sine profile (other profiles: pass --time)
      }
      scale = def.scale_at(t);
      mesh = def.mesh_at(t);
      frdac::cli::progress("phantom: deformed to " + phantom::level_name(dc.level) + " at t = " + std::to_string(t) + " s");
    }
    Stopwatch chk;
    const TopologyReport topo = analyze_topology(mesh);
    const double volume = signed_volume(mesh);
    long long self_intersections = -1;
    if (!o->no_check) {
      frdac::cli::progress("phantom: checking self-intersections");
      self_intersections = static_cast<long long>(count_self_intersections(mesh, 0));
    }
    const double check_ms = chk.elapsed_ms();
    if (!o->out.empty()) {
      try {
        write_mesh(o->out, mesh, o->ascii ? Encoding::Ascii : Encoding::Binary);
      } catch (const std::exception& e) {
        fail(e.what());
      }
      frdac::cli::progress("phantom: wrote " + o->out);
    }
    const Aabb box = bounding_box(mesh.vertices);
    nlohmann::json j;
    j["triangles"] = mesh.num_triangles();
    j["vertices"] = mesh.num_vertices();
    // "watertight" = a closed, edge-manifold surface that does not pass through itself; it is
    // unknown (null) when the self-intersection check was skipped. closed_manifold is the topology alone.
    j["closed_manifold"] = topo.watertight();
    if (self_intersections >= 0) j["watertight"] = topo.watertight() && self_intersections == 0;
    else j["watertight"] = nullptr;
    j["edge_manifold"] = topo.edge_manifold();
    j["vertex_manifold"] = topo.vertex_manifold();
    j["oriented_outward"] = topo.consistently_oriented() && volume > 0.0;
    j["euler_characteristic"] = topo.euler_characteristic;
    j["components"] = topo.components;
    if (self_intersections >= 0) j["self_intersections"] = self_intersections;
    else j["self_intersections"] = nullptr;
    j["bbox_m"] = {{box.min.x(), box.min.y(), box.min.z()}, {box.max.x(), box.max.y(), box.max.z()}};
    j["volume_m3"] = volume;
    j["area_m2"] = surface_area(mesh);
    j["seed"] = o->seed;
    j["level"] = phantom::level_name(dc.level);
    j["time_s"] = dc.level == phantom::Level::Static ? 0.0 : t;
    j["displacement_scale_mm"] = 1e3 * scale;
    j["generation_ms"] = gen_ms;
    j["check_ms"] = check_ms;
    j["out"] = o->out.empty() ? nlohmann::json(nullptr) : nlohmann::json(o->out);
    frdac::cli::print_json(j);
  });
}

}  // namespace

FRDAC_REGISTER_COMMAND(add);
