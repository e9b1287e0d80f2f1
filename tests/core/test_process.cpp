// run_process (process.hpp): argv passed verbatim, no shell; the child's stdout and stderr both reach
// the log (regression: the log was opened close-on-exec, so the child's stdout was closed).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "frdac/core/process.hpp"
#include "frdac_test/temp_dir.hpp"

namespace {

std::string read_all(const std::filesystem::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(RunProcess, StdoutAndStderrReachTheLog) {
  const auto dir = frdac::test::fresh_temp_dir("process");
  const auto log = dir / "log.txt";
  ASSERT_EQ(frdac::run_process({"/bin/echo", "hello; touch INJECTED"}, log.string()), 0);
  EXPECT_EQ(read_all(log), "hello; touch INJECTED\n");  // one argument, printed verbatim: no shell
  EXPECT_FALSE(std::filesystem::exists("INJECTED"));
  EXPECT_NE(frdac::run_process({"/bin/ls", (dir / "missing").string()}, log.string()), 0);
  EXPECT_NE(read_all(log).find("missing"), std::string::npos) << read_all(log);  // stderr in the log too
}

TEST(RunProcess, ProgramsThatCannotStartReturnMinusOne) {
  EXPECT_EQ(frdac::run_process({}), -1);
  EXPECT_EQ(frdac::run_process({""}), -1);
  EXPECT_EQ(frdac::run_process({"/nonexistent/program"}), -1);
}

}  // namespace
