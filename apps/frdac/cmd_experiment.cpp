/// `frdac experiment`: runs the in-silico study (the paper's static and dynamic experiments, both
/// methods) and writes the report. With no arguments it runs the paper's full study.

#include <cstdlib>
#include <filesystem>
#include <fmt/format.h>
#include <iostream>
#include <thread>

#include "command.hpp"
#include "frdac/experiment/config.hpp"
#include "frdac/study/runner.hpp"

#ifndef FRDAC_SOURCE_DIR
#define FRDAC_SOURCE_DIR "."
#endif

namespace {

struct Options {
  std::string config;
  std::string out = "results/study";
  std::uint64_t seed = 0;
  bool seed_set = false;
  int runs = 0;
  std::vector<std::string> scenarios;
  std::string method = "both";
  double noise_scale = -1.0;
  double timeout = -1.0;
  int jobs = 0;
  bool no_report = false;
};

/// Finds scripts/report.py: $FRDAC_REPORT_SCRIPT, then the source tree, then next to the binary.
std::string report_script() {
  if (const char* env = std::getenv("FRDAC_REPORT_SCRIPT")) return env;
  const std::filesystem::path src = std::filesystem::path(FRDAC_SOURCE_DIR) / "scripts" / "report.py";
  if (std::filesystem::exists(src)) return src.string();
  return "scripts/report.py";
}

void add(frdac::cli::Parents& p) {
  auto* c = p.root.add_subcommand("experiment", "Run the in-silico study (default: the paper's full study) and write the report");
  auto o = std::make_shared<Options>();
  c->add_option("--config", o->config, "Study YAML (see config/study.yaml); default: the paper's study")->check(CLI::ExistingFile);
  c->add_option("--out", o->out, "Output directory (summary.json, runs/, figures, index.html)");
  c->add_option("--seed", o->seed, "Base seed (overrides the config)")->each([o](const std::string&) { o->seed_set = true; });
  c->add_option("--runs", o->runs, "Runs per method of every dynamic scenario (overrides runs_per_level)")->check(CLI::PositiveNumber);
  c->add_option("--scenario", o->scenarios, "Scenario(s) to run: static, dynamic-slow, dynamic-fast, dynamic-mixed (repeatable)");
  c->add_option("--method", o->method, "ours | ryden | both")->check(CLI::IsMember({"ours", "ryden", "both"}));
  c->add_option("--noise-scale", o->noise_scale, "Multiply every sensor / robot noise SD")->check(CLI::NonNegativeNumber);
  c->add_option("--timeout", o->timeout, "Simulated run timeout [s] (overrides the config)")->check(CLI::PositiveNumber);
  c->add_option("--jobs", o->jobs, "Worker threads (default: the number of cores)")->check(CLI::PositiveNumber);
  c->add_flag("--no-report", o->no_report, "Do not draw the figures / index.html");
  c->callback([o] {
    using namespace frdac;
    experiment::StudyConfig cfg = o->config.empty() ? experiment::default_study_config()
                                                    : experiment::load_study_config(o->config);
    if (o->seed_set) cfg.seed = o->seed;
    if (o->runs > 0) {
      cfg.runs_per_level = o->runs;
      for (auto& s : cfg.scenarios)
        if (s.name != "static") s.runs = o->runs;
    }
    if (o->noise_scale >= 0) cfg.noise_scale = o->noise_scale;
    if (o->timeout > 0) cfg.timeout = o->timeout;
    if (o->method != "both") cfg.methods = {*experiment::parse_method(o->method)};
    if (!o->scenarios.empty()) {
      std::vector<experiment::ScenarioConfig> keep;
      for (const auto& name : o->scenarios) {
        const auto* s = experiment::find_scenario(cfg, name);
        if (!s) {
          std::cerr << "frdac experiment: unknown scenario '" << name << "'" << std::endl;
          throw CLI::RuntimeError(2);
        }
        keep.push_back(*s);
      }
      cfg.scenarios = keep;
    }
    if (auto r = experiment::validate(cfg); !r.empty()) {
      std::cerr << "frdac experiment: invalid configuration: " << r << std::endl;
      throw CLI::RuntimeError(2);
    }
    const int jobs = o->jobs > 0 ? o->jobs : std::max(1u, std::thread::hardware_concurrency());
    frdac::cli::progress(fmt::format("frdac experiment: {} scenario(s), writing to {}", cfg.scenarios.size(), o->out));
    nlohmann::json summary;
    try {
      summary = study::run_study(cfg, o->out, jobs, [](const std::string& s) { frdac::cli::progress(s); });
    } catch (const std::exception& e) {
      std::cerr << "frdac experiment: " << e.what() << std::endl;
      throw CLI::RuntimeError(1);
    }
    if (!o->no_report) {
      const std::string cmd = fmt::format("/usr/bin/python3 '{}' '{}' 1>&2", report_script(), o->out);
      frdac::cli::progress("report: " + cmd);
      if (std::system(cmd.c_str()) != 0) {
        std::cerr << "frdac experiment: the report script failed (the results are in " << o->out << ")" << std::endl;
        throw CLI::RuntimeError(1);
      }
    }
    frdac::cli::print_json(summary);
    frdac::cli::progress(fmt::format("frdac experiment: report at {}",
                                     (std::filesystem::absolute(o->out) / "index.html").string()));
  });
}

}  // namespace

FRDAC_REGISTER_COMMAND(add);
