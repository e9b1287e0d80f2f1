#pragma once
/// @file command.hpp
/// Sub-command registry of the `frdac` CLI. Each command lives in its own `cmd_<name>.cpp` and
/// registers itself with FRDAC_REGISTER_COMMAND, so adding a command touches no other file.
///
/// Conventions for every command: `--help`; machine-readable JSON (one object) on stdout;
/// progress and logs on stderr; exit code 0 on success, 1 on a runtime failure, 2 on bad arguments.

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <system_error>
#include <type_traits>
#include <vector>

#include <fmt/format.h>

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

/// Largest phantom / mesh size an option accepts (a whole-organ CT surface has 1-2 million).
inline constexpr std::size_t kMaxTriangles = 20'000'000;

/// Checks a numeric option in its real type T, before CLI11 converts it: the whole text must parse
/// as T (so "-1" is refused for an unsigned option instead of wrapping to 2^64-1, and "2.5" for an
/// integer one), a floating-point value must be finite (nan/inf refused), and the value must lie in
/// [lo, hi]. Every numeric option of every command carries one, so no value is silently clamped or
/// replaced by a default.
template <class T>
CLI::Validator in_range(T lo, T hi) {
  static_assert(std::is_arithmetic_v<T>);
  auto text = [](T v) {
    if constexpr (std::is_floating_point_v<T>) return fmt::format("{:g}", v);
    else return fmt::format("{}", v);
  };
  const std::string desc = fmt::format("in [{}, {}]", text(lo), text(hi));
  return CLI::Validator(
      [lo, hi, desc](std::string& s) -> std::string {
        const char* b = s.data();
        const char* e = b + s.size();
        if (b != e && *b == '+') ++b;
        T v{};
        const auto [p, ec] = std::from_chars(b, e, v);
        const char* kind = std::is_floating_point_v<T> ? "a number"
                           : std::is_unsigned_v<T>     ? "a non-negative integer"
                                                       : "an integer";
        if (b == e || ec == std::errc::invalid_argument || p != e)
          return fmt::format("'{}' is not {} (expected {})", s, kind, desc);
        if (ec == std::errc::result_out_of_range) return fmt::format("'{}' is out of range (expected {})", s, desc);
        if constexpr (std::is_floating_point_v<T>) {
          if (!std::isfinite(v)) return fmt::format("'{}' is not a finite number (expected {})", s, desc);
        }
        if (v < lo || v > hi) return fmt::format("{} is outside the accepted range: expected {}", s, desc);
        return {};
      },
      desc);
}

/// A seed: any 64-bit unsigned value (negative values refused, not wrapped).
inline CLI::Validator seed_range() { return in_range<std::uint64_t>(0, std::numeric_limits<std::uint64_t>::max()); }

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
