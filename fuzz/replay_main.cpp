// Replay driver: the `main` of the fuzz_<name>_replay executables, built in every build (any
// compiler, no libFuzzer). Runs the harness's LLVMFuzzerTestOneInput once over every input named
// on the command line: a file, or a directory whose regular files (not starting with '.') are run
// in name order. Each input is passed in a heap buffer of exactly its size, so an out-of-bounds
// read is caught under ASan. Exit status 0 when every input ran (a finding aborts the process),
// 2 on a usage error, an unreadable input or when there was no input at all.
// ctest runs it over fuzz/corpus/<name>/ and fuzz/regressions/<name>/ (fuzz/CMakeLists.txt).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

namespace fs = std::filesystem;

bool run_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "replay: cannot read %s\n", path.c_str());
    return false;
  }
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    std::fprintf(stderr, "replay: read error in %s\n", path.c_str());
    return false;
  }
  std::fprintf(stderr, "replay: %s (%zu bytes)\n", path.c_str(), bytes.size());
  const auto buffer = std::make_unique<std::uint8_t[]>(std::max<std::size_t>(bytes.size(), 1));
  std::copy(bytes.begin(), bytes.end(), buffer.get());
  (void)LLVMFuzzerTestOneInput(buffer.get(), bytes.size());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s FILE_OR_DIR...\n", argv[0]);
    return 2;
  }
  std::size_t runs = 0;
  for (int i = 1; i < argc; ++i) {
    const fs::path arg(argv[i]);
    std::error_code ec;
    if (fs::is_directory(arg, ec)) {
      std::vector<fs::path> files;
      for (const fs::directory_entry& e : fs::directory_iterator(arg, ec))
        if (e.is_regular_file(ec) && e.path().filename().string().front() != '.') files.push_back(e.path());
      if (ec) {
        std::fprintf(stderr, "replay: cannot list %s: %s\n", arg.c_str(), ec.message().c_str());
        return 2;
      }
      std::sort(files.begin(), files.end());
      for (const fs::path& f : files) {
        if (!run_file(f)) return 2;
        ++runs;
      }
    } else {
      if (!run_file(arg)) return 2;
      ++runs;
    }
  }
  if (runs == 0) {
    std::fprintf(stderr, "replay: no input found\n");
    return 2;
  }
  std::fprintf(stderr, "replay: %zu inputs ran without a finding\n", runs);
  return 0;
}
