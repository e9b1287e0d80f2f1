/// `frdac bench control --json [--seed S]`: per-tick cost of the dissipative controller, the Rydén
/// proxy's evaluation-time and iteration distribution on simulated noisy clouds of the phantom, and
/// the passivity figure over 10,000 random runs (docs/control.md); bench/control_bench.hpp runs
/// them, this file reads the options and prints.

#include <memory>

#include "command.hpp"
#include "frdac/bench/control_bench.hpp"

namespace {

void add(frdac::cli::Parents& p) {
  auto* c = p.bench.add_subcommand("control", "Controller tick cost, Rydén proxy evaluation times, passivity");
  struct Options {
    bool json = false;
    frdac::bench::ControlBenchConfig bench;
  };
  auto o = std::make_shared<Options>();
  c->add_flag("--json", o->json, "JSON on stdout (the only output format)");
  c->add_option("--seed", o->bench.seed, "base seed")->check(frdac::cli::seed_range());
  c->add_option("--passivity-runs", o->bench.passivity_runs, "random passivity runs (default 10000)")->check(frdac::cli::in_range<std::size_t>(1, 10000000));
  c->add_option("--frames", o->bench.frames, "cloud frames for the proxy benchmark (default 120)")->check(frdac::cli::in_range<std::size_t>(1, 100000));
  c->add_option("--proxy-cap", o->bench.max_iterations, "proxy iteration cap N_max (default 50000)")->check(frdac::cli::in_range<std::size_t>(1, 1000000000));
  c->add_option("--triangles", o->bench.triangles, "phantom triangles for the simulated camera (default 40000)")->check(frdac::cli::in_range<std::size_t>(1000, frdac::cli::kMaxTriangles));
  c->add_option("--roi-radius", o->bench.roi_radius, "[m] crop the camera frame around the ROI before downsampling (0 = whole frame)")->check(frdac::cli::in_range<double>(0.0, 10.0));
  c->callback([o] {
    // A failure throws std::runtime_error with the reason: main() prints it and exits 1.
    nlohmann::json j = frdac::bench::run_control_bench(o->bench, [](const std::string& line) { frdac::cli::progress(line); });
    j["machine"] = frdac::cli::machine_description();
    frdac::cli::print_json(j);
  });
}

}  // namespace

FRDAC_REGISTER_COMMAND(add);
