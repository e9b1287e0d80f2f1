/// Runs the proximity harness without the CLI (development aid; same harness and JSON as
/// `frdac bench proximity`, without the "machine" field).
/// Usage: bench_proximity_dev [triangles] [frames] [libs 0|1] [phantom 0|1]
#include <cstdlib>
#include <iostream>
#include <memory>

#include "frdac/bench/proximity_bench.hpp"
#include "frdac/proximity/synthetic_meshes.hpp"
#ifdef FRDAC_HAVE_PHANTOM
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/phantom.hpp"
#endif

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 122806;
  frdac::bench::ProximityBenchOptions o;
  if (argc > 2) o.frames = std::atoi(argv[2]);
  if (argc > 3) o.run_libraries = std::atoi(argv[3]) != 0;
  const bool use_phantom = argc > 4 && std::atoi(argv[4]) != 0;
  frdac::TriangleMesh mesh;
  o.mesh_name = "procedural benchmark aorta";
#ifdef FRDAC_HAVE_PHANTOM
  std::unique_ptr<frdac::phantom::Deformation> def;
  if (use_phantom) {
    frdac::phantom::PhantomConfig pc;
    pc.triangles = n;
    mesh = frdac::phantom::generate_phantom(pc);
    o.mesh_name = "frdac phantom";
    frdac::phantom::DeformationConfig dc;
    dc.level = frdac::phantom::Level::Fast;
    def = std::make_unique<frdac::phantom::Deformation>(mesh, dc);
    const auto* d = def.get();
    o.deformation = [d](double t) { return d->vertices_at(t); };
    o.deformation_name = "frdac::phantom::Deformation (fast level)";
  }
#else
  (void)use_phantom;
#endif
  if (mesh.triangles.empty()) mesh = frdac::proximity::procedural_aorta(n);
  const auto j = frdac::bench::run_proximity_benchmark(mesh, o, [](const std::string& s) {
    std::cerr << s << std::endl;
  });
  std::cout << j.dump(1) << std::endl;
}
