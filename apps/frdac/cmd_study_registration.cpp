/// `frdac study registration [--out DIR] [--seed S] [--seeds K] [--sizes a,b,...]`: the paper's
/// registration study (bench/registration_study.hpp). JSON summary on stdout and in
/// DIR/registration_study.json, the Markdown table DIR/table_affine_vs_nonrigid.md, and the figure
/// DIR/fig2_fpfh_reuse.png drawn by scripts/plot_registration_study.py (Debian's /usr/bin/python3 +
/// matplotlib).
#include <filesystem>
#include <memory>

#include "command.hpp"
#include "frdac/bench/registration_study.hpp"
#include "frdac/core/io.hpp"
#include "frdac/core/process.hpp"

namespace {

using namespace frdac;

struct Options {
  bench::RegistrationStudyConfig study;
  std::string out = "out/registration_study";
  bool plot = true;
};

void run(const Options& o) {
  // A failure throws std::runtime_error with the reason: main() prints it and exits 1.
  nlohmann::json j = bench::run_registration_study(o.study, [](const std::string& line) { cli::progress(line); });
  j["machine"] = cli::machine_description() + "; single-threaded";
  std::filesystem::create_directories(o.out);
  const std::string json_path = (std::filesystem::path(o.out) / "registration_study.json").string();
  auto write = [](const std::string& path, const std::string& text) {
    try {
      write_file_atomic(path, text);
    } catch (const std::exception& e) {
      cli::progress(std::string("study registration: ") + e.what());
      throw CLI::RuntimeError(1);
    }
  };
  write(json_path, j.dump(2) + "\n");
  // The paper's Sec. II-A table (affine vs non-rigid), ours beside the paper's, as Markdown.
  const std::string table_path = (std::filesystem::path(o.out) / "table_affine_vs_nonrigid.md").string();
  write(table_path, bench::registration_table_markdown(j));
  j["table"] = table_path;
  if (o.plot) {
    const std::string script = std::string(FRDAC_SOURCE_DIR) + "/scripts/plot_registration_study.py";
    const std::string png = (std::filesystem::path(o.out) / "fig2_fpfh_reuse.png").string();
    std::filesystem::remove(png);  // a failed plot must not leave an older figure beside the new JSON
    const int rc = run_process({"/usr/bin/python3", script, json_path, png});
    j["figure"] = rc == 0 ? png : std::string("plot failed (exit ") + std::to_string(rc) + ")";
  }
  j["json"] = json_path;
  cli::print_json(j);
}

void add(cli::Parents& p) {
  auto* c = p.study.add_subcommand("registration",
                                   "paper Sec. II-A / Fig. 2: affine vs non-rigid error, FPFH_old vs FPFH_new reuse");
  auto o = std::make_shared<Options>();
  c->add_option("--out", o->out, "output directory (registration_study.json, table_affine_vs_nonrigid.md, fig2_fpfh_reuse.png)");
  c->add_option("--seed", o->study.seed, "first seed")->check(frdac::cli::seed_range());
  c->add_option("--seeds", o->study.seeds, "seeds per size in the reuse comparison")->check(frdac::cli::in_range<int>(2, 1000));
  c->add_option("--table-seeds", o->study.table_seeds, "seeds per cell of the affine/non-rigid table")->check(frdac::cli::in_range<int>(1, 1000));
  c->add_option("--sizes", o->study.sizes, "registration sizes of the reuse comparison")->delimiter(',')->check(frdac::cli::in_range<std::size_t>(3, 10000000));
  c->add_option("--triangles", o->study.triangles, "phantom triangle count (23,996 = 12,000 vertices)")->check(frdac::cli::in_range<std::size_t>(1000, frdac::cli::kMaxTriangles));
  c->add_flag("!--no-plot", o->plot, "skip the figure");
  c->callback([o] { run(*o); });  // main() reports any exception and exits 1
}

}  // namespace

FRDAC_REGISTER_COMMAND(add);
