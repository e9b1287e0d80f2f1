/// `frdac report DIR`: (re)builds the figures, tables and index.html of a study directory with
/// scripts/report.py. `frdac config [--config FILE] [--out FILE]`: validates a study config and
/// writes/prints the effective configuration.
#include <fstream>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "frdac/experiment/config.hpp"
#include "frdac/experiment/report.hpp"

namespace {

namespace fe = frdac::experiment;

struct ReportOptions {
  std::string dir;
  std::string script;
};

struct ConfigOptions {
  std::string config;
  std::string out;
};

void add(frdac::cli::Parents& p) {
  auto ro = std::make_shared<ReportOptions>();
  auto* rc = p.root.add_subcommand("report", "Write figures, tables and index.html for a study directory");
  rc->add_option("dir", ro->dir, "study directory holding summary.json")->required();
  rc->add_option("--script", ro->script, "report script (default: the source tree's scripts/report.py)");
  rc->callback([ro] {
    const fe::ReportResult r = fe::run_report(ro->dir, ro->script);
    nlohmann::json j;
    j["dir"] = ro->dir;
    j["ok"] = r.status == fe::ReportStatus::Ok;
    j["log"] = r.log;
    if (r.status != fe::ReportStatus::Ok) {
      std::cerr << "frdac report: " << r.reason << std::endl;
      j["reason"] = r.reason;
      frdac::cli::print_json(j);
      throw CLI::RuntimeError(1);
    }
    j["index"] = r.index_html;
    std::ifstream in(ro->dir + "/report.json");
    if (in) {
      try {
        j["manifest"] = nlohmann::json::parse(in);
      } catch (const nlohmann::json::exception&) {
        j["manifest"] = nullptr;
      }
    }
    frdac::cli::print_json(j);
  });

  auto co = std::make_shared<ConfigOptions>();
  auto* cc = p.root.add_subcommand("config", "Validate a study config (YAML) and write the effective config");
  cc->add_option("--config", co->config, "study config file (default: the built-in paper study)");
  cc->add_option("--out", co->out, "write the effective config (every key) to this YAML file");
  cc->callback([co] {
    fe::StudyConfig c;
    try {
      c = co->config.empty() ? fe::default_study_config() : fe::load_study_config(co->config);
      if (!co->out.empty()) fe::save_yaml(c, co->out);
    } catch (const fe::ConfigError& e) {
      std::cerr << "frdac config: " << e.what() << std::endl;
      throw CLI::RuntimeError(1);
    }
    nlohmann::json j;
    j["valid"] = true;
    j["config"] = co->config.empty() ? "<built-in defaults>" : co->config;
    if (!co->out.empty()) j["written"] = co->out;
    j["seed"] = c.seed;
    j["methods"] = nlohmann::json::array();
    for (auto m : c.methods) j["methods"].push_back(std::string(fe::method_name(m)));
    j["scenarios"] = nlohmann::json::array();
    for (const auto& s : c.scenarios) {
      j["scenarios"].push_back({{"name", s.name}, {"deformation", s.deformation},
                                {"runs", fe::effective_runs(c, s)},
                                {"epsilon_m", s.epsilon}, {"d_n_m", s.d_n},
                                {"d_safe_ours_m", fe::effective_d_safe(c, s, fe::Method::Ours)},
                                {"d_safe_ryden_m", fe::effective_d_safe(c, s, fe::Method::Ryden)}});
    }
    frdac::cli::print_json(j);
  });
}

}  // namespace

FRDAC_REGISTER_COMMAND(add);
