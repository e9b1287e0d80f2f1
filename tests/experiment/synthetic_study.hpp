#pragma once
// A synthetic but plausible study directory in the documented layout (docs/experiment.md), written
// through the real RunLog / StudySummary API, to develop and test scripts/report.py without the
// pipeline. The numbers are made up (shaped like the paper's), never presented as results.

#include <string>

namespace frdac::experiment::testing {

struct SyntheticStudyOptions {
  int dynamic_runs = 4;          ///< runs per method of each dynamic scenario
  double step_period_s = 0.5;    ///< simulated time per tick
  bool with_phantom = true;      ///< write DIR/phantom.ply (ASCII, a tube arch in frame R)
  bool with_reference = true;    ///< write DIR/runs/<scenario>/reference.csv
  bool with_config = true;       ///< write DIR/config.yaml
  unsigned seed = 7;
};

/// Writes DIR/summary.json, DIR/runs/<scenario>/<method>/run<k>.{csv,json} for the four paper
/// scenarios and both methods, and the optional inputs. Throws on I/O failure.
void write_synthetic_study(const std::string& dir, const SyntheticStudyOptions& options = {});

}  // namespace frdac::experiment::testing
