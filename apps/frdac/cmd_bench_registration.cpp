/// `frdac bench registration --json [--seed S] [--noise-scale K] [--level L] ...`: the phantom
/// benchmark, or with `--source FILE --target FILE [the other options of frdac register]` the
/// user's pair; both in bench/registration_bench.hpp. This file reads the options and prints.
#include <memory>
#include <stdexcept>

#include "command.hpp"
#include "register_inputs.hpp"
#include "frdac/bench/registration_bench.hpp"
#include "frdac/core/simd.hpp"

namespace {

using namespace frdac;
namespace reg = frdac::registration;

struct Options {
  bench::RegistrationBenchConfig bench;
  bool json = false;
  cli::RegisterInputOptions files;  ///< --source/--target: the user's pair instead of the phantom
};

/// `--source/--target`: the user's pair, registered as `frdac register` does, and Open3D's solvers on
/// the same downsampled clouds, features and pairs in the same run (registration::bench_pair).
/// Exit 1 when the inputs cannot be read or ours does not register.
void run_files(const Options& o) {
  cli::RegisterInputs in;
  try {
    in = cli::load_register_inputs(o.files, o.bench.seed);
  } catch (const std::exception& e) {
    cli::progress(std::string("bench registration: ") + e.what());
    throw CLI::RuntimeError(1);
  }
  reg::PairwiseConfig cfg = in.config;
  reg::PairwiseBench b;
  if (o.bench.open3d) {
    b = reg::bench_pair(in.source, in.target, cfg);
  } else {
    b.ours = reg::register_pair(in.source, in.target, cfg);
    b.open3d_reason = "--no-open3d";
  }
  const nlohmann::json methods = bench::pair_bench_methods(b, cfg);
  nlohmann::json j;
  j["machine"] = cli::machine_description() + "; single-threaded (Open3D OMP threads = 1)";
  j["simd"] = simd::to_string(simd::active());
  j["bench"] = "registration-files";
  j["source"] = o.files.source;
  j["target"] = o.files.target;
  j["units"] = o.files.units;
  j["source_points_read"] = in.source.size();
  j["target_points_read"] = in.target.size();
  j["parameters"] = methods["frdac"]["parameters"];
  j["parameters"]["voxel_auto"] = in.voxel_auto;
  j["open3d"] = !b.baselines.empty();
  if (b.baselines.empty()) j["open3d_reason"] = b.open3d_reason;
  j["methods"] = methods;
  cli::print_json(j);
  if (!b.ours.ok) {
    cli::progress("bench registration: ours did not register: " + b.ours.status + " (" + b.ours.reason + ")");
    throw CLI::RuntimeError(1);
  }
}

void run(const Options& o) {
  if (!o.files.source.empty()) return run_files(o);
  // A failure throws std::runtime_error with the reason: main() prints it and exits 1.
  nlohmann::json j = bench::run_registration_bench(o.bench, [](const std::string& line) { cli::progress(line); });
  j["machine"] = cli::machine_description() + "; single-threaded (Open3D OMP threads = 1)";
  cli::print_json(j);
}

void add(cli::Parents& p) {
  auto* c = p.bench.add_subcommand("registration",
                                   "FPFH + TEASER-style registration with correspondence reuse vs Open3D RANSAC/FGR");
  auto o = std::make_shared<Options>();
  c->add_flag("--json", o->json, "print one JSON object (always on; accepted for uniformity)");
  c->add_option("--seed", o->bench.seed, "seed of the camera pose, noise and model sampling")->check(frdac::cli::seed_range());
  c->add_option("--noise-scale", o->bench.noise_scale, "multiplies every camera noise term (0 = exact geometry)")->check(frdac::cli::in_range<double>(0.0, 100.0));
  c->add_option("--level", o->bench.level, "deformation level: static|slow|fast|super-fast|inspiration|expiration");
  c->add_option("--frames", o->bench.frames, "frames of the breathing sequence at 10 Hz (first = global round)")->check(frdac::cli::in_range<int>(2, 10000));
  c->add_option("--model-points", o->bench.model_points, "N_s")->check(frdac::cli::in_range<std::size_t>(3, 10000000));
  c->add_option("--camera-points", o->bench.camera_points, "N_m")->check(frdac::cli::in_range<std::size_t>(3, 10000000));
  c->add_option("--triangles", o->bench.triangles, "phantom triangle count")->check(frdac::cli::in_range<std::size_t>(1000, frdac::cli::kMaxTriangles));
  c->add_flag("--paper-literal-radii", o->bench.paper_literal_radii, "normals 0.06 m / features 0.02 m (paper's labels)");
  c->add_flag("--similarity-only", o->bench.similarity_only, "paper-faithful: no 12-dof affine refinement");
  c->add_flag("!--no-open3d", o->bench.open3d, "skip the Open3D baselines");
  c->add_option("--flying-blend", o->bench.flying_blend,
                "probability that a flying pixel is kept at a blended depth (mixed pixel) instead of dropped")->check(frdac::cli::in_range<double>(0.0, 1.0));
  cli::add_register_input_options(c, o->files, false);
  c->callback([o] { run(*o); });  // main() reports any exception and exits 1
}

}  // namespace

FRDAC_REGISTER_COMMAND(add);
