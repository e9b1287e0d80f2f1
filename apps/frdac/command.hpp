#pragma once
/// @file command.hpp
/// Sub-command registry of the `frdac` CLI. Each command lives in its own `cmd_<name>.cpp` and
/// registers itself with FRDAC_REGISTER_COMMAND, so adding a command touches no other file.
///
/// Conventions for every command: `--help`; machine-readable JSON (one object) on stdout;
/// progress and logs on stderr; exit code 0 on success, 1 on a runtime failure, 2 on bad arguments.

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace frdac::cli {

/// The parent apps a command can attach to.
struct Parents {
  CLI::App& root;    ///< `frdac <cmd>`
  CLI::App& bench;   ///< `frdac bench <cmd>`
  CLI::App& study;   ///< `frdac study <cmd>`
};

using Registrar = std::function<void(Parents&)>;
std::vector<Registrar>& registry();

struct AutoRegister {
  explicit AutoRegister(Registrar r) { registry().push_back(std::move(r)); }
};

/// One-line description of this machine for benchmark JSON ("machine" field): CPU model, cores, OS.
std::string machine_description();

/// Prints a JSON object on stdout as one line.
void print_json(const nlohmann::json& j);

/// Writes a progress line to stderr (no-op when stderr is not wanted).
void progress(const std::string& line);

}  // namespace frdac::cli

#define FRDAC_CLI_CONCAT_(a, b) a##b
#define FRDAC_CLI_CONCAT(a, b) FRDAC_CLI_CONCAT_(a, b)
/// Registers `fn(Parents&)` as a CLI command at static-initialisation time.
#define FRDAC_REGISTER_COMMAND(fn) \
  static const ::frdac::cli::AutoRegister FRDAC_CLI_CONCAT(frdac_cli_reg_, __LINE__){fn}
