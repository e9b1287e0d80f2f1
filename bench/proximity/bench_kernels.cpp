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
// Coherent tool path over the procedural aorta (circle over the surface, gap 0-30 mm, tilt),
// warm-started queries; reports nodes/leaves/exact tests per query.
void BM_QueryAorta(benchmark::State& st) {
  const auto mesh = procedural_aorta(static_cast<std::size_t>(st.range(0)));
  ModelConfig cfg;
  cfg.mode = st.range(1) == 0 ? SphereMode::Certified : SphereMode::Implicit;
  ProximityModel model(mesh, cfg);
  // path: around vertex 40% along the mesh, outward normal = radial direction of its ring
  std::vector<Capsule> caps;
  const std::size_t segs = 256;
  const std::size_t ring = (mesh.vertices.size() / segs) * 4 / 10;
  for (int i = 0; i < 2000; ++i) {
    const double t = i * 1e-3;
    const std::size_t k = ring * segs + static_cast<std::size_t>(20 + 10 * std::sin(5 * t)) % segs;
    const std::size_t k2 = (ring + static_cast<std::size_t>(8 * (1 + std::cos(5 * t)))) * segs + k % segs;
    const Vec3 p = mesh.vertices[k2];
    const Vec3 ctr = (mesh.vertices[(k2 / segs) * segs] + mesh.vertices[(k2 / segs) * segs + segs / 2]) / 2;
    const Vec3 n = (p - ctr).normalized();
    const double gap = 0.015 + 0.015 * std::sin(2 * 3.14159 * t / 1.5);
    const Vec3 tip = p + (gap + 0.005) * n;
    const Vec3 side = n.unitOrthogonal();
    const Vec3 dir = (n * std::cos(0.6 * std::sin(t)) + side * std::sin(0.6 * std::sin(t))).normalized();
    caps.push_back({tip, tip + 0.03 * dir, 0.005});
  }
  CapsuleQuery q;
  std::size_t i = 0;
  double nodes = 0, leaves = 0, tests = 0, n = 0;
  for (auto _ : st) {
    const ProximityResult r = q.query(model, caps[i++ % caps.size()]);
    benchmark::DoNotOptimize(r.d_min);
    nodes += r.nodes_visited;
    leaves += r.leaves_visited;
    tests += r.exact_tests;
    n += 1;
  }
  st.counters["nodes"] = nodes / n;
  st.counters["leaves"] = leaves / n;
  st.counters["exact"] = tests / n;
}
BENCHMARK(BM_QueryAorta)->Args({122806, 0})->Args({122806, 1})->Args({500000, 0})->Unit(benchmark::kMicrosecond);
}  // namespace
BENCHMARK_MAIN();
