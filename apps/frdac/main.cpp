/// `frdac`: the command-line tool of the frdac library. Every sub-command registers itself (see
/// command.hpp); this file only builds the parent apps and dispatches.

#include <csignal>
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <sys/utsname.h>
#include <thread>

#include "command.hpp"
#include "frdac/core/simd.hpp"

namespace frdac::cli {

std::vector<Registrar>& registry() {
  static std::vector<Registrar> r;
  return r;
}

std::string machine_description() {
  std::string model = "unknown CPU";
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) {
      const auto pos = line.find(':');
      if (pos != std::string::npos) model = line.substr(pos + 2);
      break;
    }
  }
  struct utsname u {};
  std::string os = "unknown OS";
  if (uname(&u) == 0) os = std::string(u.sysname) + " " + u.release;
#if defined(__AVX2__) && defined(__FMA__)
  const char* build = "compiled for x86-64-v3";
#else
  const char* build = "compiled for the baseline ISA";
#endif
  return model + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores, " + os + "; " + build +
         ", kernels " + simd::resolution();
}

void print_json(const nlohmann::json& j) {
  std::cout << j.dump() << std::endl;
  // stdout redirected to a full disk: the JSON is the command's result, so a lost one is a failure.
  if (!std::cout) throw std::runtime_error("cannot write the JSON result to stdout (disk full or closed pipe?)");
}

void progress(const std::string& line) { std::cerr << line << std::endl; }

}  // namespace frdac::cli

int main(int argc, char** argv) {
  // A file-size limit (ulimit -f) must make a write fail with EFBIG, handled like a full disk
  // (the atomic writer removes its temporary and reports it), not kill the process mid-write.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"frdac: forbidden-region dynamic active constraints (in-silico testbed and tools)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "frdac 0.1.0");
  auto* bench = app.add_subcommand("bench", "Benchmarks (JSON on stdout)");
  bench->require_subcommand(1);
  auto* study = app.add_subcommand("study", "Studies that write tables and figures");
  study->require_subcommand(1);
  frdac::cli::Parents parents{app, *bench, *study};
  for (auto& r : frdac::cli::registry()) r(parents);
  try {
    app.parse(argc, argv);
  } catch (const CLI::RuntimeError& e) {
    return e.get_exit_code();  // a command's runtime failure (it printed the reason)
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // bad arguments (or --help / --version, which exit 0)
  } catch (const std::exception& e) {
    std::cerr << "frdac: error: " << e.what() << std::endl;
    return 1;
  }
  std::cout.flush();
  if (!std::cout) {
    std::cerr << "frdac: error: writing stdout failed (disk full or closed pipe?)" << std::endl;
    return 1;
  }
  return 0;
}
