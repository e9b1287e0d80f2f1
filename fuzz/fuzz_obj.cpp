// libFuzzer harness: the OBJ reader (frdac::parse_mesh, "obj"): v / vn / vt / f with every corner
// form, negative indices, polygons. IoError is the expected outcome for malformed input.
// Invariant: the mesh is well formed (fuzz_common.hpp); OBJ carries no labels.

#include <cstddef>
#include <cstdint>
#include <string>

#include "frdac/core/io.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const frdac::TriangleMesh mesh = frdac::parse_mesh(bytes, "obj");
    frdac::fuzz::check_mesh(mesh);
    FRDAC_FUZZ_CHECK(mesh.labels.empty());
  } catch (const frdac::IoError&) {
  }
  return 0;
}
