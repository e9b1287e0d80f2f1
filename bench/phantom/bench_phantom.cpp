// Google Benchmark: phantom generation time and the deformation measurement.
#include <benchmark/benchmark.h>

#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/measure.hpp"
#include "frdac/phantom/phantom.hpp"

namespace {

void BM_GeneratePhantom(benchmark::State& state) {
  frdac::phantom::PhantomConfig c;
  c.triangles = static_cast<std::size_t>(state.range(0));
  for (auto _ : state) {
    auto m = frdac::phantom::generate_phantom(c);
    benchmark::DoNotOptimize(m.vertices.data());
  }
  state.counters["triangles"] = static_cast<double>(c.triangles);
}
BENCHMARK(BM_GeneratePhantom)->Arg(23996)->Arg(122806)->Arg(500000)->Unit(benchmark::kMillisecond)->Iterations(1)->Repetitions(3);

const frdac::TriangleMesh& default_phantom() {
  static const frdac::TriangleMesh m = frdac::phantom::generate_phantom({});
  return m;
}

void BM_DeformationVerticesAt(benchmark::State& state) {
  frdac::phantom::DeformationConfig dc;
  dc.level = frdac::phantom::Level::Fast;
  const frdac::phantom::Deformation d(default_phantom(), dc);
  double t = 0.0;
  for (auto _ : state) {
    auto v = d.vertices_at(t);
    benchmark::DoNotOptimize(v.data());
    t += 0.001;
  }
}
BENCHMARK(BM_DeformationVerticesAt)->Unit(benchmark::kMillisecond);

void BM_DeformationConstruct(benchmark::State& state) {
  frdac::phantom::DeformationConfig dc;
  dc.level = frdac::phantom::Level::Fast;
  for (auto _ : state) {
    const frdac::phantom::Deformation d(default_phantom(), dc);
    benchmark::DoNotOptimize(d.weights().data());
  }
}
BENCHMARK(BM_DeformationConstruct)->Unit(benchmark::kMillisecond);

void BM_MeasureDeformationRange(benchmark::State& state) {
  frdac::phantom::DeformationConfig dc;
  dc.level = static_cast<frdac::phantom::Level>(state.range(0));
  const frdac::phantom::Deformation d(default_phantom(), dc);
  double range = 0.0;
  for (auto _ : state) range = frdac::phantom::measure_deformation_range(d).range;
  state.counters["range_mm"] = 1e3 * range;
}
BENCHMARK(BM_MeasureDeformationRange)
    ->Arg(static_cast<int>(frdac::phantom::Level::Slow))
    ->Arg(static_cast<int>(frdac::phantom::Level::Fast))
    ->Arg(static_cast<int>(frdac::phantom::Level::SuperFast))
    ->Unit(benchmark::kMillisecond);

void BM_VisibleVertices(benchmark::State& state) {
  const auto& m = default_phantom();
  const auto box = frdac::bounding_box(m.vertices);
  std::size_t n = 0;
  for (auto _ : state) n = frdac::phantom::visible_vertices(m, box).size();
  state.counters["visible"] = static_cast<double>(n);
}
BENCHMARK(BM_VisibleVertices)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
