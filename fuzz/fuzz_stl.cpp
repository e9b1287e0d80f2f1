// libFuzzer harness: the STL reader (frdac::parse_mesh, "stl"), ASCII and binary, with vertex
// welding. IoError is the expected outcome for malformed input. Invariants: the mesh is well
// formed (fuzz_common.hpp) and welded (no two vertices are equal), and STL carries no normals or
// labels.

#include <cstddef>
#include <cstdint>
#include <set>
#include <string>
#include <tuple>

#include "frdac/core/io.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    const frdac::TriangleMesh mesh = frdac::parse_mesh(bytes, "stl");
    frdac::fuzz::check_mesh(mesh);
    FRDAC_FUZZ_CHECK(mesh.vertex_normals.empty() && mesh.labels.empty());
    std::set<std::tuple<double, double, double>> seen;
    for (const frdac::Vec3& v : mesh.vertices) FRDAC_FUZZ_CHECK(seen.emplace(v.x(), v.y(), v.z()).second);
  } catch (const frdac::IoError&) {
  }
  return 0;
}
