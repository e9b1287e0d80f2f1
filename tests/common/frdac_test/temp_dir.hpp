// A fresh temporary directory for one test. ctest runs every test as its own process and two at
// a time (`ctest -j2`), and two build trees may run the same tests at once: a fixed name in /tmp
// lets one test rewrite or delete another's files while it reads them (CI saw exactly that). The
// name carries the prefix, the process id and the running test's suite and name, so no two
// concurrent tests share a directory. The directory is emptied on creation and removed when the
// test process exits, unless FRDAC_KEEP_TEST_FILES is set (to inspect a failure).
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace frdac::test {

namespace detail {
struct TempDirs {
  std::vector<std::filesystem::path> dirs;
  ~TempDirs() {
    if (std::getenv("FRDAC_KEEP_TEST_FILES") != nullptr) return;
    for (const auto& d : dirs) {
      std::error_code ec;
      std::filesystem::remove_all(d, ec);
    }
  }
};
inline TempDirs& temp_dirs() {
  static TempDirs t;
  return t;
}
}  // namespace detail

inline std::filesystem::path fresh_temp_dir(const std::string& prefix) {
  std::string name = "frdac_" + prefix + "_" + std::to_string(static_cast<long>(::getpid()));
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info()) {
    name += std::string("_") + info->test_suite_name() + "_" + info->name();
  }
  for (char& c : name) {
    if (c == '/') c = '_';  // parameterised test names
  }
  const auto dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  detail::temp_dirs().dirs.push_back(dir);
  return dir;
}

}  // namespace frdac::test
