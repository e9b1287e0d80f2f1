/// `frdac bench proximity`: DIBS query vs brute force, CGAL, Embree, FCL and the affine-map
/// variant on the deforming phantom (or any mesh), single-threaded, JSON on stdout.
#include <filesystem>
#include <memory>

#include <unistd.h>

#include "command.hpp"
#include "frdac/core/simd.hpp"
#include "frdac/core/io.hpp"
#include "frdac/core/process.hpp"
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
  bool scaling = false;
  std::string out;  // --scaling: DIR/proximity_scaling.json and .png
  std::vector<std::size_t> sizes{30000, 122806, 500000, 1000000, 2000000};
};

/// Gives `c` the phantom's fast-level deformation (kept alive by the closure), or leaves the
/// benchmark's built-in one when the mesh cannot carry it.
void deformation_of(frdac::bench::ProximityScalingCase& c) {
  using namespace frdac;
  try {
    phantom::DeformationConfig dc;
    dc.level = phantom::Level::Fast;
    auto d = std::make_shared<const phantom::Deformation>(c.mesh, dc);
    c.deformation = [d](double t) { return d->vertices_at(t); };
    c.deformation_name = "frdac::phantom::Deformation (fast level)";
  } catch (const std::exception& e) {
    cli::progress(std::string("bench proximity: phantom deformation unavailable (") + e.what() + "), built-in");
  }
}

/// The phantom of `triangles` (seeded) with the fast level's deformation; the procedural benchmark
/// aorta if generation fails, with the built-in deformation if the phantom's is unavailable.
frdac::bench::ProximityScalingCase phantom_case(std::size_t triangles, std::uint64_t seed) {
  using namespace frdac;
  bench::ProximityScalingCase c;
  try {
    phantom::PhantomConfig pc;
    pc.triangles = triangles;
    pc.seed = seed;
    cli::progress("bench proximity: generating the phantom (" + std::to_string(triangles) + " triangles)");
    c.mesh = phantom::generate_phantom(pc);
    c.mesh_name = "frdac phantom";
  } catch (const std::exception& e) {
    cli::progress(std::string("bench proximity: phantom generation failed (") + e.what() +
                  "), using the procedural benchmark aorta");
    c.mesh = proximity::procedural_aorta(triangles);
    c.mesh_name = "procedural benchmark aorta (fallback)";
  }
  if (!c.mesh.triangles.empty()) deformation_of(c);
  return c;
}

/// --scaling --out DIR: the JSON (atomically), then its plot by scripts/plot_proximity_scaling.py
/// (Debian's /usr/bin/python3 + matplotlib); "figure" names the PNG or says why the plot failed.
/// False when the plot failed.
bool write_scaling(const std::string& dir, nlohmann::json& out) {
  using namespace frdac;
  const std::filesystem::path d(dir);
  const std::string json_path = (d / "proximity_scaling.json").string();
  const std::string png = (d / "proximity_scaling.png").string();
  try {
    std::filesystem::create_directories(d);
    std::filesystem::remove(png);  // a failed plot must not leave an older figure beside the new JSON
    write_file_atomic(json_path, out.dump(2) + "\n");
  } catch (const std::exception& e) {
    cli::progress(std::string("bench proximity --scaling: ") + e.what());
    throw CLI::RuntimeError(1);
  }
  const std::string script = std::string(FRDAC_SOURCE_DIR) + "/scripts/plot_proximity_scaling.py";
  const int rc = run_process({"/usr/bin/python3", script, json_path, png});
  out["json"] = json_path;
  out["figure"] = rc == 0 ? png : std::string("plot failed (exit ") + std::to_string(rc) + ")";
  return rc == 0;
}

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
  auto* scaling = c->add_flag("--scaling", o->scaling,
                              "the scaling curve: DIBS, CGAL and Embree on the phantom at each of --sizes, with fitted growth");
  c->add_option("--sizes", o->sizes, "triangle counts of --scaling (30000,122806,500000,1000000,2000000)")
      ->needs(scaling)
      ->delimiter(',')
      ->check(frdac::cli::in_range<std::size_t>(1000, frdac::cli::kMaxTriangles));
  c->add_option("--out", o->out,
                "with --scaling: also write DIR/proximity_scaling.json and its plot DIR/proximity_scaling.png")
      ->needs(scaling);
  c->add_flag("--json", o->json, "JSON on stdout (always on; accepted for symmetry with the other benches)");
  c->callback([o] {
    using namespace frdac;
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
    if (o->scaling) {
      if (!o->mesh.empty() || !o->trace.empty()) {
        cli::progress("bench proximity: --scaling runs the phantom at --sizes; it takes no --mesh or --trace");
        throw CLI::RuntimeError(2);
      }
      bo.frames = o->frames > 0 ? o->frames : 30;
      bo.methods = {"dibs_certified", "cgal_aabb", "embree"};
      nlohmann::json j;
      try {
        j = bench::run_proximity_scaling(o->sizes, bo, [&](std::size_t n) { return phantom_case(n, o->seed); },
                                         cli::progress);
      } catch (const std::exception& e) {
        cli::progress(std::string("bench proximity --scaling: ") + e.what());
        throw CLI::RuntimeError(1);
      }
      nlohmann::json out;
      out["machine"] = cli::machine_description();
      out["simd"] = simd::to_string(simd::active());
      out["frames"] = bo.frames;
      out["seed"] = bo.seed;
      out["scaling"] = j;
      const bool plotted = o->out.empty() || write_scaling(o->out, out);
      cli::print_json(out);
      if (!plotted) throw CLI::RuntimeError(1);
      return;
    }
    bench::ProximityScalingCase input;
    if (!o->mesh.empty()) {
      try {
        input.mesh = read_mesh(o->mesh, parse_length_unit(o->units));
      } catch (const std::exception& e) {
        cli::progress(std::string("bench proximity: ") + e.what());
        throw CLI::RuntimeError(1);
      }
      input.mesh_name = o->mesh;
      if (!input.mesh.triangles.empty()) deformation_of(input);
    } else {
      input = phantom_case(o->triangles, o->seed);
    }
    if (input.mesh.triangles.empty()) {
      cli::progress("bench proximity: the mesh has no triangles");
      throw CLI::RuntimeError(1);
    }
    const TriangleMesh& mesh = input.mesh;
    bo.mesh_name = input.mesh_name;
    if (input.deformation) {
      bo.deformation = input.deformation;
      bo.deformation_name = input.deformation_name;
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
