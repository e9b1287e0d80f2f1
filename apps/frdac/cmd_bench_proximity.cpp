/// `frdac bench proximity`: DIBS query vs brute force, CGAL, Embree, FCL and the affine-map
/// variant on the deforming phantom (or any mesh), single-threaded, JSON on stdout.
#include <filesystem>
#include <memory>

#include <unistd.h>

#include "command.hpp"
#include "frdac/core/simd.hpp"
#include "frdac/core/io.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/phantom.hpp"
#include "frdac/bench/proximity_bench.hpp"
#include "frdac/proximity/synthetic_meshes.hpp"

namespace {

struct Options {
  std::size_t triangles = 122806;
  std::uint64_t seed = 1;
  std::string mesh;
  std::string units = "m";
  int frames = 0;        // 0 = default for the size
  int fcl_frames = 4;
  bool no_libraries = false;
  bool json = true;
  std::string trace;
};

void add(frdac::cli::Parents& p) {
  auto* c = p.bench.add_subcommand("proximity",
                                   "DIBS capsule-mesh proximity query vs brute force, CGAL, Embree, FCL, affine map");
  auto o = std::make_shared<Options>();
  c->add_option("--triangles", o->triangles, "phantom triangle count (122806; 500000 for the DIBS-paper size)")->check(frdac::cli::in_range<std::size_t>(1000, frdac::cli::kMaxTriangles));
  c->add_option("--seed", o->seed, "seed of the tool path and phantom jitter")->check(frdac::cli::seed_range());
  c->add_option("--mesh", o->mesh, "benchmark this mesh file instead of the phantom (.stl/.ply/.obj)");
  c->add_option("--units", o->units, "units of --mesh: mm|m")->check(CLI::IsMember({"mm", "m"}));
  c->add_option("--frames", o->frames, "camera frames per method (default 60, 30 at >= 300k triangles)")->check(frdac::cli::in_range<int>(0, 100000));
  c->add_option("--fcl-frames", o->fcl_frames, "frames for FCL (its correct top-down refit is slow)")->check(frdac::cli::in_range<int>(0, 100000));
  c->add_flag("--no-libraries", o->no_libraries, "skip CGAL, Embree and FCL");
  c->add_option("--trace", o->trace, "write every timed query to this CSV (method,frame,query,query_us,...)");
  c->add_flag("--json", o->json, "JSON on stdout (always on; accepted for symmetry with the other benches)");
  c->callback([o] {
    using namespace frdac;
    TriangleMesh mesh;
    bench::ProximityBenchOptions bo;
    bo.seed = o->seed;
    bo.run_libraries = !o->no_libraries;
    bo.fcl_frames = o->fcl_frames;
    bo.trace_path = o->trace;
    if (!o->trace.empty() && !o->mesh.empty()) {  // the trace must never replace the input mesh
      std::error_code ec;
      const auto a = std::filesystem::weakly_canonical(o->trace, ec);
      const auto b = std::filesystem::weakly_canonical(o->mesh, ec);
      if (a == b) {
        cli::progress("bench proximity: --trace " + o->trace + " is the --mesh file; refusing to overwrite the input");
        throw CLI::RuntimeError(2);
      }
    }
    if (!o->trace.empty()) {  // fail before the benchmark runs, not after minutes of work
      const std::filesystem::path dir = std::filesystem::absolute(o->trace).parent_path();
      std::error_code ec;
      if (!std::filesystem::is_directory(dir, ec) || ::access(dir.c_str(), W_OK) != 0) {
        cli::progress("bench proximity: cannot write the trace file " + o->trace + ": " + dir.string() +
                      " is not a writable directory");
        throw CLI::RuntimeError(1);
      }
    }
    std::unique_ptr<phantom::Deformation> def;
    if (!o->mesh.empty()) {
      try {
        mesh = read_mesh(o->mesh, parse_length_unit(o->units));
      } catch (const std::exception& e) {
        cli::progress(std::string("bench proximity: ") + e.what());
        throw CLI::RuntimeError(1);
      }
      bo.mesh_name = o->mesh;
    } else {
      try {
        phantom::PhantomConfig pc;
        pc.triangles = o->triangles;
        pc.seed = o->seed;
        cli::progress("bench proximity: generating the phantom (" + std::to_string(o->triangles) + " triangles)");
        mesh = phantom::generate_phantom(pc);
        bo.mesh_name = "frdac phantom";
      } catch (const std::exception& e) {
        cli::progress(std::string("bench proximity: phantom generation failed (") + e.what() +
                      "), using the procedural benchmark aorta");
        mesh = proximity::procedural_aorta(o->triangles);
        bo.mesh_name = "procedural benchmark aorta (fallback)";
      }
    }
    if (mesh.triangles.empty()) {
      cli::progress("bench proximity: the mesh has no triangles");
      throw CLI::RuntimeError(1);
    }
    try {
      phantom::DeformationConfig dc;
      dc.level = phantom::Level::Fast;
      def = std::make_unique<phantom::Deformation>(mesh, dc);
      const phantom::Deformation* d = def.get();
      bo.deformation = [d](double t) { return d->vertices_at(t); };
      bo.deformation_name = "frdac::phantom::Deformation (fast level)";
    } catch (const std::exception& e) {
      cli::progress(std::string("bench proximity: phantom deformation unavailable (") + e.what() + "), built-in");
    }
    bo.frames = o->frames > 0 ? o->frames : (mesh.triangles.size() >= 300000 ? 30 : 60);
    nlohmann::json j;
    try {
      j = bench::run_proximity_benchmark(mesh, bo, cli::progress);
    } catch (const std::runtime_error& e) {
      cli::progress(std::string("bench proximity: ") + e.what());
      throw CLI::RuntimeError(1);
    }
    nlohmann::json out;
    out["machine"] = cli::machine_description();
    out["simd"] = simd::to_string(simd::active());  // the kernel path in use (core/simd.hpp)
    for (auto it = j.begin(); it != j.end(); ++it) out[it.key()] = it.value();
    cli::print_json(out);
  });
}

}  // namespace

FRDAC_REGISTER_COMMAND(add);
