// Runs scripts/report.py (Debian's /usr/bin/python3 + python3-matplotlib) on small synthetic study
// directories and checks that every expected file is produced. Skipped when python3 or matplotlib
// is missing. Set FRDAC_KEEP_REPORT=DIR to keep the full synthetic report for inspection.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "frdac/experiment/report.hpp"
#include "frdac_test/temp_dir.hpp"
#include "frdac/core/process.hpp"
#include "synthetic_study.hpp"

namespace fs = std::filesystem;
namespace ft = frdac::experiment::testing;

namespace {

const char* kPython = "/usr/bin/python3";

bool python_with_matplotlib() {
  if (!fs::exists(kPython)) return false;
  return frdac::run_process({kPython, "-c", "import matplotlib, numpy"}, "/dev/null") == 0;
}

int run_report(const fs::path& dir, const fs::path& log) {
  const fs::path script = fs::path(FRDAC_SOURCE_DIR) / "scripts" / "report.py";
  return frdac::run_process({kPython, script.string(), dir.string()}, log.string());
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path fresh_dir(const std::string& name) {
  return frdac::test::fresh_temp_dir("report_" + name);
}

const std::vector<std::string> kFigures{
    "fig5_static_trajectories.png", "fig6_static_boxplots.png",   "fig7_mixed_run4_trajectories.png",
    "fig8_d_phantom_levels.png",    "fig9_d_traj_levels.png",     "fig10_ryden_guidance.png",   "fig11_ac_eval_time.png",
    "extra_clearance_true.png",     "extra_ac_time_hist.png",     "extra_timeseries_mixed.png",
    "fig12_ryden_eval_cost.png",   "extra_error_bound.png"};
const std::vector<std::string> kTables{"table1_cost.html", "table2_ours_times.html", "table3_ryden_times.html",
                                       "table_tracking_safety.html", "table_tracking_phase.html"};

}  // namespace

TEST(Report, FullSyntheticStudyProducesEveryFigureAndTable) {
  if (!python_with_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 with matplotlib+numpy not available";
  const char* keep = std::getenv("FRDAC_KEEP_REPORT");
  const fs::path dir = keep ? fs::path(keep) : fresh_dir("full");
  if (keep) fs::create_directories(dir);
  ft::write_synthetic_study(dir.string());
  const fs::path log = dir / "report.log";
  ASSERT_EQ(run_report(dir, log), 0) << slurp(log);
  ASSERT_TRUE(fs::exists(dir / "index.html")) << slurp(log);
  const std::string index = slurp(dir / "index.html");
  for (const auto& f : kFigures) {
    EXPECT_TRUE(fs::exists(dir / f)) << f << "\n" << slurp(log);
    if (fs::exists(dir / f)) {
      EXPECT_GT(fs::file_size(dir / f), 10000u) << f;  // a real plot, not an empty canvas
    }
    EXPECT_NE(index.find("src=\"" + f + "\""), std::string::npos) << f << " not linked from index.html";
  }
  for (const auto& t : kTables) {
    EXPECT_TRUE(fs::exists(dir / "tables" / t)) << t;
  }
  EXPECT_NE(index.find("Table I"), std::string::npos);
  EXPECT_NE(index.find("Table II"), std::string::npos);
  EXPECT_NE(index.find("Table III"), std::string::npos);
  EXPECT_EQ(index.find("skipped"), std::string::npos) << "a figure was skipped with complete inputs";
  // the manifest lists what was produced
  const auto manifest = nlohmann::json::parse(slurp(dir / "report.json"));
  EXPECT_EQ(manifest["figures"].size(), kFigures.size());
  EXPECT_TRUE(manifest["skipped"].empty());
  if (!keep) fs::remove_all(dir);
}

TEST(Report, MissingOptionalInputsAreSkippedWithANote) {
  if (!python_with_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 with matplotlib+numpy not available";
  const fs::path dir = fresh_dir("partial");
  ft::SyntheticStudyOptions opt;
  opt.dynamic_runs = 2;
  opt.with_phantom = false;
  opt.with_reference = false;
  opt.with_config = false;
  ft::write_synthetic_study(dir.string(), opt);
  fs::remove_all(dir / "runs" / "dynamic-mixed");  // no mixed runs at all
  const fs::path log = dir / "report.log";
  ASSERT_EQ(run_report(dir, log), 0) << slurp(log);
  const std::string index = slurp(dir / "index.html");
  EXPECT_TRUE(fs::exists(dir / "fig6_static_boxplots.png"));
  EXPECT_TRUE(fs::exists(dir / "fig5_static_trajectories.png"));  // drawn without the phantom
  EXPECT_FALSE(fs::exists(dir / "fig7_mixed_run4_trajectories.png"));
  EXPECT_NE(index.find("skipped"), std::string::npos);
  EXPECT_NE(index.find("phantom.ply"), std::string::npos) << "the note should name the missing input";
  fs::remove_all(dir);
}

TEST(Report, PhantomInAnotherFrameIsFlagged) {
  if (!python_with_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 with matplotlib+numpy not available";
  const fs::path dir = fresh_dir("frame");
  ft::SyntheticStudyOptions opt;
  opt.dynamic_runs = 1;
  ft::write_synthetic_study(dir.string(), opt);
  {  // a phantom 2 m away from the trajectories (e.g. written in the world frame instead of R)
    std::ofstream ply(dir / "phantom.ply");
    ply << "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
           "element face 1\nproperty list uchar int vertex_indices\nend_header\n2 2 2\n2.01 2 2\n2 2.01 2\n3 0 1 2\n";
  }
  const fs::path log = dir / "report.log";
  ASSERT_EQ(run_report(dir, log), 0) << slurp(log);
  EXPECT_NE(slurp(dir / "index.html").find("must be in the PSM base frame R"), std::string::npos);
  fs::remove_all(dir);
}

// A synthetic study with two dynamic runs per level and no per-run files (summary.json and the
// optional extras only) in `dir`.
void write_summary_only_study(const fs::path& dir) {
  ft::SyntheticStudyOptions opt;
  opt.dynamic_runs = 2;
  ft::write_synthetic_study(dir.string(), opt);
  fs::remove_all(dir / "runs");
}

TEST(Report, SummaryOnlyDirectoryStillGivesAnIndex) {
  if (!python_with_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 with matplotlib+numpy not available";
  const fs::path dir = fresh_dir("summary_only");
  write_summary_only_study(dir);
  const fs::path log = dir / "report.log";
  ASSERT_EQ(run_report(dir, log), 0) << slurp(log);
  EXPECT_TRUE(fs::exists(dir / "index.html"));
  EXPECT_TRUE(fs::exists(dir / "tables" / "table_tracking_safety.html"));
  fs::remove_all(dir);
}

TEST(Report, PaperLoopReplayBesideTheStudyIsShownWithItsChecks) {
  // scripts/study writes the paper's single-loop replay to DIR/paper-loop; the main index shows its
  // checks and links its report. Without it, no such section.
  if (!python_with_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 with matplotlib+numpy not available";
  const fs::path dir = fresh_dir("paper_loop");
  write_summary_only_study(dir);
  const fs::path log = dir / "report.log";
  ASSERT_EQ(run_report(dir, log), 0) << slurp(log);
  EXPECT_EQ(slurp(dir / "index.html").find("The paper's loop replayed"), std::string::npos);
  write_summary_only_study(dir / "paper-loop");
  ASSERT_EQ(run_report(dir, log), 0) << slurp(log);
  std::string index = slurp(dir / "index.html");
  const auto at = index.find("The paper's loop replayed");
  ASSERT_NE(at, std::string::npos);
  EXPECT_NE(index.find("href='paper-loop/index.html'"), std::string::npos);
  EXPECT_NE(index.find("tracking run time", at), std::string::npos);   // the replay's own checks follow
  EXPECT_EQ(index.find("not the same realisation"), std::string::npos);
  // A replay run with another seed is flagged.
  std::ofstream(dir / "paper-loop" / "config.yaml") << "seed: 7\n";
  std::ofstream(dir / "config.yaml") << "seed: 1\n";
  ASSERT_EQ(run_report(dir, log), 0) << slurp(log);
  index = slurp(dir / "index.html");
  EXPECT_NE(index.find("not the same realisation"), std::string::npos);
  // An unreadable replay costs a note, not the report.
  std::ofstream(dir / "paper-loop" / "summary.json") << "{\"scenarios\": null}";
  ASSERT_EQ(run_report(dir, log), 0) << slurp(log);
  EXPECT_NE(slurp(dir / "index.html").find("paper-loop replay present but unreadable"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Report, MissingSummaryIsAnError) {
  if (!python_with_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 with matplotlib+numpy not available";
  const fs::path dir = fresh_dir("empty");
  const fs::path log = fresh_dir("empty_log") / "report.log";
  EXPECT_NE(run_report(dir, log), 0);
  EXPECT_NE(slurp(log).find("summary.json"), std::string::npos) << slurp(log);
  fs::remove(log);
  // the library bridge reports the failure with a status, not an exception
  const auto r = frdac::experiment::run_report(dir.string());
  EXPECT_EQ(r.status, frdac::experiment::ReportStatus::Failed);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.reason.find("report.log"), std::string::npos);
  const auto none = frdac::experiment::run_report(dir.string(), "/nonexistent/report.py");
  EXPECT_EQ(none.status, frdac::experiment::ReportStatus::NoScript);
  fs::remove_all(dir);
}

TEST(Report, LibraryBridgeProducesTheIndex) {
  if (!python_with_matplotlib()) GTEST_SKIP() << "/usr/bin/python3 with matplotlib+numpy not available";
  const fs::path dir = fresh_dir("bridge");
  ft::SyntheticStudyOptions opt;
  opt.dynamic_runs = 1;
  ft::write_synthetic_study(dir.string(), opt);
  const auto r = frdac::experiment::run_report(dir.string());
  ASSERT_EQ(r.status, frdac::experiment::ReportStatus::Ok) << r.reason;
  EXPECT_TRUE(fs::exists(r.index_html));
  EXPECT_TRUE(fs::exists(dir / "fig9_d_traj_levels.png"));
  fs::remove_all(dir);
}
