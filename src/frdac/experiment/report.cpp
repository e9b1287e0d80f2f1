#include "frdac/experiment/report.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <string>
#include <vector>

extern char** environ;

#include <cstdlib>
#include <filesystem>

namespace frdac::experiment {
namespace {

namespace fs = std::filesystem;
constexpr const char* kPython = "/usr/bin/python3";

/// Runs argv (no shell) with stdout and stderr to `log` (or /dev/null when empty); returns the exit
/// code, or -1 when the process could not be started or did not exit normally.
int spawn(const std::vector<std::string>& argv, const std::string& log) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const std::string out = log.empty() ? "/dev/null" : log;
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0].c_str(), &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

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
  if (spawn({kPython, "-c", "import matplotlib, numpy"}, "") != 0) {
    r.status = ReportStatus::NoPython;
    r.reason = "python3-matplotlib / python3-numpy not importable by /usr/bin/python3";
    return r;
  }
  if (!fs::exists(path, ec)) {
    r.status = ReportStatus::NoScript;
    r.reason = "report script not found: " + path;
    return r;
  }
  r.exit_code = spawn({kPython, path, study_dir}, r.log);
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
