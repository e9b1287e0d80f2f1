// libFuzzer harness: the PLY reader, as a mesh (frdac::parse_mesh) and as a cloud
// (frdac::parse_cloud), ASCII and binary. IoError is the expected outcome for malformed input.
// Invariants: the outputs are well formed (fuzz_common.hpp), and a file that reads as a mesh also
// reads as a cloud with the same vertices and normals (the cloud reader skips the faces).

#include <cstddef>
#include <cstdint>
#include <string>

#include "frdac/core/io.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  bool mesh_ok = false;
  frdac::TriangleMesh mesh;
  try {
    mesh = frdac::parse_mesh(bytes, "ply");
    mesh_ok = true;
    frdac::fuzz::check_mesh(mesh);
  } catch (const frdac::IoError&) {
  }
  try {
    const frdac::PointCloud cloud = frdac::parse_cloud(bytes, "ply");
    frdac::fuzz::check_cloud(cloud);
    if (mesh_ok) {
      FRDAC_FUZZ_CHECK(cloud.points == mesh.vertices);
      FRDAC_FUZZ_CHECK(cloud.normals == mesh.vertex_normals);
    }
  } catch (const frdac::IoError&) {
    FRDAC_FUZZ_CHECK(!mesh_ok);  // every mesh is also a cloud
  }
  return 0;
}
