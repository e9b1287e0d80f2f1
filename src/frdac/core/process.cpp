#include "frdac/core/process.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>

extern char** environ;

namespace frdac {

int run_process(const std::vector<std::string>& argv, const std::string& log) {
  if (argv.empty() || argv[0].empty()) return -1;
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  if (posix_spawn_file_actions_init(&fa) != 0) return -1;
  bool ok = true;
  // No O_CLOEXEC on the log: the action opens it as the child's fd 1, which must survive the exec
  // (with it, the child's stdout was closed and only its stderr reached the log).
  if (!log.empty())
    ok = posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644) == 0 &&
         posix_spawn_file_actions_adddup2(&fa, 1, 2) == 0;
  else
    ok = posix_spawn_file_actions_adddup2(&fa, 2, 1) == 0;
  pid_t pid = 0;
  const int rc = ok ? posix_spawn(&pid, args[0], &fa, nullptr, args.data(), environ) : -1;
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) return -1;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace frdac
