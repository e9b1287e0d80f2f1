#pragma once
/// @file process.hpp
/// Starting a child process without a shell. Why: a path with a quote or `;` in it (a user's
/// --out) must never become a command.
///
/// Contract: `argv[0]` is the program's path (no PATH search); the arguments are passed verbatim.
/// stdout and stderr go to `log` (created or truncated) when it is given, else to this process's
/// stderr (stdout of the child never mixes into our JSON on stdout). Waits for the child. Returns
/// its exit code, or -1 when it could not be started or did not exit normally (signal). Never
/// throws.

#include <string>
#include <vector>

namespace frdac {

[[nodiscard]] int run_process(const std::vector<std::string>& argv, const std::string& log = "");

}  // namespace frdac
