/// Runs the proximity harness on the procedural aorta without the CLI (development aid).
/// Usage: bench_proximity_dev [triangles] [frames] [libs 0|1]
#include <cstdlib>
#include <iostream>

#include "frdac/proximity/anchors/proximity_bench.hpp"
#include "frdac/proximity/synthetic_meshes.hpp"

int main(int argc, char** argv) {
  const std::size_t n = argc > 1 ? std::strtoul(argv[1], nullptr, 10) : 122806;
  frdac::proximity::anchors::BenchOptions o;
  if (argc > 2) o.frames = std::atoi(argv[2]);
  if (argc > 3) o.run_libraries = std::atoi(argv[3]) != 0;
  o.mesh_name = "procedural aorta";
  const auto mesh = frdac::proximity::procedural_aorta(n);
  const auto j = frdac::proximity::anchors::run_proximity_benchmark(mesh, o, [](const std::string& s) {
    std::cerr << s << std::endl;
  });
  std::cout << j.dump(1) << std::endl;
}
