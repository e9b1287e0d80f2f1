/// The C++ side of the Python agreement test (tests/python/test_proximity.py): builds the DIBS model
/// from a mesh file, optionally publishes a deformed vertex set, and answers a file of capsules in
/// order with one query object, exactly as `frdac.proximity.Model.query` is called from Python.
///
/// Usage: frdac_query_reference MESH CAPSULES OUT [DEFORMED_MESH]
///  - CAPSULES: K x 7 little-endian float64 (p0 xyz, p1 xyz, radius);
///  - OUT: K x 9 float64 (d_min, d_axis, point_tool xyz, point_tissue xyz, triangle).
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "frdac/core/io.hpp"
#include "frdac/proximity/capsule_query.hpp"

int main(int argc, char** argv) {
  if (argc != 4 && argc != 5) {
    std::cerr << "usage: frdac_query_reference MESH CAPSULES OUT [DEFORMED_MESH]\n";
    return 2;
  }
  try {
    const frdac::TriangleMesh mesh = frdac::read_mesh(argv[1]);
    const std::string raw = frdac::read_file_bytes(argv[2]);
    if (raw.size() % (7 * sizeof(double)) != 0) throw std::runtime_error("capsule file: not K x 7 doubles");
    const std::size_t k = raw.size() / (7 * sizeof(double));
    std::vector<double> in(7 * k);
    std::memcpy(in.data(), raw.data(), raw.size());
    frdac::proximity::ProximityModel model(mesh);
    if (argc == 5) {
      const frdac::TriangleMesh deformed = frdac::read_mesh(argv[4]);
      const auto r = model.update(deformed.vertices);
      if (r.status != frdac::proximity::UpdateStatus::Ok) throw std::runtime_error("update: " + r.reason);
    }
    frdac::proximity::CapsuleQuery query;
    std::vector<double> out;
    out.reserve(9 * k);
    for (std::size_t i = 0; i < k; ++i) {
      const double* c = &in[7 * i];
      const frdac::proximity::Capsule cap{{c[0], c[1], c[2]}, {c[3], c[4], c[5]}, c[6]};
      const auto r = query.query(model, cap);
      out.insert(out.end(), {r.d_min, r.d_axis, r.p_tool.x(), r.p_tool.y(), r.p_tool.z(), r.p_tissue.x(),
                             r.p_tissue.y(), r.p_tissue.z(), static_cast<double>(r.triangle)});
    }
    frdac::write_file_atomic(argv[3], std::string_view(reinterpret_cast<const char*>(out.data()),
                                                       out.size() * sizeof(double)));
  } catch (const std::exception& e) {
    std::cerr << "frdac_query_reference: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
