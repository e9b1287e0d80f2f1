// libFuzzer harness: the PCD cloud reader (frdac::parse_cloud, "pcd"), DATA ascii and binary, any
// field layout. IoError is the expected outcome for malformed input. Invariant: the cloud is well
// formed (fuzz_common.hpp).

#include <cstddef>
#include <cstdint>
#include <string>

#include "frdac/core/io.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    frdac::fuzz::check_cloud(frdac::parse_cloud(bytes, "pcd"));
  } catch (const frdac::IoError&) {
  }
  return 0;
}
