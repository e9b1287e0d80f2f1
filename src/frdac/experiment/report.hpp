#pragma once
/// @file report.hpp
/// Runs scripts/report.py (Debian's /usr/bin/python3 + python3-matplotlib) on a study directory.
///
/// Contract: never throws; the result says whether the report was produced and why not. The
/// script runs from argv (no shell, so any path is safe); its stdout/stderr go to DIR/report.log.
/// The script path is, in order: the `script`
/// argument, $FRDAC_REPORT_SCRIPT, then <source dir>/scripts/report.py fixed at build time.

#include <string>

namespace frdac::experiment {

enum class ReportStatus {
  Ok,              ///< DIR/index.html written (some figures may be skipped: see DIR/report.json)
  NoPython,        ///< /usr/bin/python3 (or numpy/matplotlib) is missing
  NoScript,        ///< report.py not found
  Failed,          ///< the script exited non-zero (reason names the exit code and the log)
};

struct ReportResult {
  ReportStatus status = ReportStatus::Failed;
  int exit_code = -1;
  std::string reason;      ///< one line, empty when Ok
  std::string index_html;  ///< DIR/index.html when Ok
  std::string log;         ///< DIR/report.log
};

/// The report script used when none is given (see the contract above).
[[nodiscard]] std::string default_report_script();

/// Runs the report script on `study_dir` (which must hold summary.json).
[[nodiscard]] ReportResult run_report(const std::string& study_dir, const std::string& script = "");

}  // namespace frdac::experiment
