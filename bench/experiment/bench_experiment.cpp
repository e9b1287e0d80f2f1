#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>
#include <vector>

#include "frdac/experiment/metrics.hpp"
#include "frdac/experiment/statistics.hpp"

namespace fe = frdac::experiment;

namespace {

fe::TickRecord tick(int i) {
  fe::TickRecord t;
  t.t_s = i * 1e-3;
  t.tip_R = frdac::Vec3(std::sin(i * 1e-3), std::cos(i * 1e-3), 0.1);
  t.target_R = t.tip_R + frdac::Vec3(0.003, 0.004, 0.0);
  t.d_phantom_m = 0.011;
  t.clearance_true_m = 0.0105 + 0.001 * std::sin(i * 0.01);
  t.ac_eval_s = 20e-6;
  t.tick_cost_s = 30e-6;
  return t;
}

fe::RunLog filled(int n) {
  fe::RunLog log(fe::RunInfo{}, static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) log.add(tick(i));
  fe::RunEnd end;
  end.termination = fe::Termination::Completed;
  end.run_time_s = n * 1e-3;
  log.finish(end);
  return log;
}

// The only experiment call on the 1 kHz path: RunLog::add into reserved capacity.
void BM_RunLogAdd(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const fe::TickRecord t = tick(1);
  for (auto _ : state) {
    state.PauseTiming();
    fe::RunLog log(fe::RunInfo{}, n);
    state.ResumeTiming();
    for (std::size_t i = 0; i < n; ++i) log.add(t);
    benchmark::DoNotOptimize(log.ticks().data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}
BENCHMARK(BM_RunLogAdd)->Arg(60000);

void BM_RunMetrics(benchmark::State& state) {
  const auto log = filled(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(log.metrics());
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_RunMetrics)->Arg(60000)->Unit(benchmark::kMillisecond);

void BM_WriteCsv(benchmark::State& state) {
  const auto log = filled(static_cast<int>(state.range(0)));
  const auto path = (std::filesystem::temp_directory_path() / "frdac_bench_run.csv").string();
  for (auto _ : state) log.write_csv(path);
  state.SetItemsProcessed(state.iterations() * state.range(0));
  std::filesystem::remove(path);
}
BENCHMARK(BM_WriteCsv)->Arg(60000)->Unit(benchmark::kMillisecond);

void BM_WelchPerTick(benchmark::State& state) {
  std::vector<double> a(static_cast<std::size_t>(state.range(0))), b(a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    a[i] = std::sin(0.37 * static_cast<double>(i));
    b[i] = 0.1 + std::cos(0.11 * static_cast<double>(i));
  }
  for (auto _ : state) benchmark::DoNotOptimize(fe::welch_t_test(a, b));
}
BENCHMARK(BM_WelchPerTick)->Arg(60000)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
