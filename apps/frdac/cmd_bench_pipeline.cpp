/// `frdac bench pipeline --json`: the multi-rate wall-clock mode measured on this machine — haptic
/// rate and jitter, per-tick cost, camera-to-constraint latency — next to the paper's single-loop
/// 43.48 Hz (ours) and 35.71 Hz (Rydén).

#include <fmt/format.h>
#include <iostream>

#include "command.hpp"
#include "frdac/experiment/config.hpp"
#include "frdac/study/realtime.hpp"

namespace {

struct Options {
  double duration = 10.0;
  double rate = 1000.0;
  std::string scenario = "dynamic-fast";
  std::string method = "ours";
  int triangles = 122806;
  std::string config;
  double spin_us = 200.0;
  bool json = true;
};

void add(frdac::cli::Parents& p) {
  auto* c = p.bench.add_subcommand("pipeline", "Multi-rate mode in wall-clock time: haptic rate, jitter, tick cost, latency");
  auto o = std::make_shared<Options>();
  c->add_option("--duration", o->duration, "Wall seconds to run")->check(frdac::cli::in_range<double>(0.001, 86400.0));
  c->add_option("--rate", o->rate, "Haptic rate [Hz]")->check(frdac::cli::in_range<double>(1.0, 100000.0));
  c->add_option("--scenario", o->scenario, "static | dynamic-slow | dynamic-fast | dynamic-mixed");
  c->add_option("--method", o->method, "ours | ryden")->check(CLI::IsMember({"ours", "ryden"}));
  c->add_option("--triangles", o->triangles, "Phantom triangles (even)")->check(frdac::cli::in_range<int>(1000, static_cast<int>(frdac::cli::kMaxTriangles)));
  c->add_option("--config", o->config, "Study YAML (default: the built-in study config); --triangles still applies")
      ->check(CLI::ExistingFile);
  c->add_option("--spin-us", o->spin_us, "Spin this long before each haptic deadline instead of sleeping [us]; 0 = sleep only")->check(frdac::cli::in_range<double>(0.0, 1000000.0));
  c->add_flag("--json", o->json, "JSON output (always; accepted for uniformity with the other bench commands)");
  c->callback([o] {
    using namespace frdac;
    auto cfg = o->config.empty() ? experiment::default_study_config() : experiment::load_study_config(o->config);
    cfg.phantom.procedural.triangles = static_cast<std::size_t>(o->triangles);
    study::StudyAssets assets;
    try {
      assets = study::prepare_assets(cfg, [](const std::string& s) { frdac::cli::progress(s); });
    } catch (const std::exception& e) {
      std::cerr << "frdac bench pipeline: " << e.what() << std::endl;
      throw CLI::RuntimeError(1);
    }
    study::RealtimeOptions ro;
    ro.duration_s = o->duration;
    ro.haptic_rate_hz = o->rate;
    ro.spin_us = o->spin_us;
    ro.scenario = o->scenario;
    ro.method = *experiment::parse_method(o->method);
    frdac::cli::progress(fmt::format("running {} s of wall-clock multi-rate mode at {} Hz", o->duration, o->rate));
    const auto r = study::run_realtime(cfg, assets, ro);
    nlohmann::json j;
    j["machine"] = frdac::cli::machine_description();
    j["scenario"] = o->scenario;
    j["method"] = o->method;
    j["triangles"] = assets.phantom.num_triangles();
    j["duration_s"] = r.duration_s;
    j["haptic"] = {{"target_hz", o->rate},        {"rate_hz", r.rate_hz}, {"spin_us", o->spin_us},
                   {"ticks", r.ticks},            {"period_us_median", r.period_us_median},
                   {"period_us_p99", r.period_us_p99}, {"period_us_max", r.period_us_max},
                   {"jitter_us_sd", r.jitter_us_sd},   {"missed_deadlines", r.missed_deadlines},
                   {"tick_cost_us_median", r.tick_cost_us_median}, {"tick_cost_us_p99", r.tick_cost_us_p99},
                   {"tick_cost_us_max", r.tick_cost_us_max},       {"ac_eval_us_median", r.ac_eval_us_median},
                   {"ac_eval_us_p99", r.ac_eval_us_p99}};
    j["camera"] = {{"frames", r.frames}, {"frames_failed", r.frames_failed},
                   {"render_ms_median", r.render_ms_median}, {"registration_ms_median", r.registration_ms_median},
                   {"model_update_ms_median", r.model_update_ms_median}};
    j["latency_ms_median"] = r.latency_ms_median;
    j["latency_ms_p99"] = r.latency_ms_p99;
    j["targets_reached"] = r.targets_reached;
    j["paper_single_loop_hz"] = {{"ours", 43.48}, {"ryden", 35.71}};
    j["speedup_vs_paper_ours"] = r.rate_hz / 43.48;
    j["note"] = r.note;
    frdac::cli::print_json(j);
  });
}

}  // namespace

FRDAC_REGISTER_COMMAND(add);
