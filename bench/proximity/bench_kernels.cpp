/// Google Benchmark micro-benchmarks of the DIBS leaf kernels and refit.
#include <benchmark/benchmark.h>

#include <random>

#include "frdac/proximity/capsule_query.hpp"
#include "frdac/proximity/segment_triangle.hpp"
#include "frdac/proximity/synthetic_meshes.hpp"

namespace {
using frdac::Vec3;
using namespace frdac::proximity;

void BM_SegTriExact(benchmark::State& st) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Vec3> p(64 * 5);
  for (auto& x : p) x = Vec3(u(rng), u(rng), u(rng));
  std::size_t i = 0;
  for (auto _ : st) {
    const std::size_t k = (i++ % 64) * 5;
    benchmark::DoNotOptimize(segment_triangle_exact(p[k], p[k + 1], p[k + 2], p[k + 3], p[k + 4]));
  }
}
BENCHMARK(BM_SegTriExact);

void BM_SegTriFloat8(benchmark::State& st) {
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<float> u(-1, 1);
  TriBlock8 b;
  for (auto& row : b.v)
    for (float& x : row) x = u(rng);
  const float p0[3] = {0.1f, 0.2f, 2.f}, p1[3] = {0.5f, -0.3f, 2.5f};
  alignas(32) float out[8];
  for (auto _ : st) {
    segment_triangle_sq_float8(p0, p1, b, out);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_SegTriFloat8);

void BM_RefitCertified(benchmark::State& st) {
  const auto mesh = procedural_aorta(static_cast<std::size_t>(st.range(0)));
  ProximityModel model(mesh);
  for (auto _ : st) benchmark::DoNotOptimize(model.update(mesh.vertices));
}
BENCHMARK(BM_RefitCertified)->Arg(122806)->Unit(benchmark::kMillisecond);
}  // namespace
BENCHMARK_MAIN();
