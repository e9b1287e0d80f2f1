#include "frdac/experiment/report.hpp"

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "frdac/core/process.hpp"

namespace frdac::experiment {
namespace {

namespace fs = std::filesystem;
constexpr const char* kPython = "/usr/bin/python3";

}  // namespace

std::string default_report_script() {
  if (const char* env = std::getenv("FRDAC_REPORT_SCRIPT"); env && *env) return env;
#ifdef FRDAC_REPORT_SCRIPT_PATH
  return FRDAC_REPORT_SCRIPT_PATH;
#else
  return "scripts/report.py";
#endif
}

ReportResult run_report(const std::string& study_dir, const std::string& script) {
  ReportResult r;
  const std::string path = script.empty() ? default_report_script() : script;
  r.log = (fs::path(study_dir) / "report.log").string();
  std::error_code ec;
  if (!fs::exists(kPython, ec)) {
    r.status = ReportStatus::NoPython;
    r.reason = std::string(kPython) + " not found (install python3-matplotlib python3-numpy)";
    return r;
  }
  if (run_process({kPython, "-c", "import matplotlib, numpy"}, "/dev/null") != 0) {
    r.status = ReportStatus::NoPython;
    r.reason = "python3-matplotlib / python3-numpy not importable by /usr/bin/python3";
    return r;
  }
  if (!fs::exists(path, ec)) {
    r.status = ReportStatus::NoScript;
    r.reason = "report script not found: " + path;
    return r;
  }
  r.exit_code = run_process({kPython, path, study_dir}, r.log);
  if (r.exit_code != 0) {
    r.status = ReportStatus::Failed;
    r.reason = "report.py exited with code " + std::to_string(r.exit_code) + " (see " + r.log + ")";
    return r;
  }
  r.status = ReportStatus::Ok;
  r.index_html = (fs::path(study_dir) / "index.html").string();
  return r;
}

}  // namespace frdac::experiment
