// Google Benchmark micro-benchmarks of the control stage: one dissipative-controller tick, one
// virtual-surgeon step, one Rydén proxy evaluation (resting contact and a lateral slide) and the
// k-d tree rebuild per cloud frame. The end-to-end figures are `frdac bench control --json`.

#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "frdac/control/dissipative_controller.hpp"
#include "frdac/control/ryden_proxy.hpp"
#include "frdac/control/virtual_surgeon.hpp"

namespace {

using frdac::Vec3;
using namespace frdac::control;

std::vector<Vec3> noisy_plane(int n, double h, double sigma, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  std::vector<Vec3> p;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) p.emplace_back((i - n / 2) * h, (j - n / 2) * h, g(rng));
  return p;
}

void BM_DissipativeTick(benchmark::State& state) {
  DissipativeController ctl;
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<DissipativeInput> inputs(4096);
  Vec3 n = -Vec3::UnitZ();
  for (auto& in : inputs) {
    n = (n + 0.02 * Vec3(u(rng), u(rng), u(rng))).normalized();
    in.d_min = 0.005 + 0.004 * u(rng);
    in.v_pen = -n;
    in.v_mov = n + 0.3 * Vec3(u(rng), u(rng), u(rng));
    in.target_distance = 0.01;
    in.dx = 1e-5 * Vec3(u(rng), u(rng), u(rng));
    in.period = 1e-3;
  }
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ctl.update(inputs[k++ & 4095]));
  }
}
BENCHMARK(BM_DissipativeTick);

void BM_VirtualSurgeonStep(benchmark::State& state) {
  VirtualSurgeon vs;
  std::vector<Vec3> targets;
  for (int i = 0; i < 72; ++i) targets.emplace_back(0.03 * std::cos(i * 0.0873), 0.03 * std::sin(i * 0.0873), 0.01);
  Vec3 tip(0.05, 0.0, 0.02);
  for (auto _ : state) {
    const auto t = vs.update_target(targets, tip);
    const auto s = vs.step(tip, t.target, false, Vec3::Zero());
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_VirtualSurgeonStep);

void BM_RydenRestingContact(benchmark::State& state) {
  const double h = static_cast<double>(state.range(0)) * 1e-4;  // grid spacing [m]
  RydenProxy rp;
  rp.set_cloud(noisy_plane(32, h, 0.0, 1));
  for (double z = 0.03; z >= 0.005; z -= 0.001) (void)rp.evaluate(Vec3(0.0005, 0.0005, z));
  std::size_t iters = 0;
  for (auto _ : state) {
    const auto r = rp.evaluate(Vec3(0.0005, 0.0005, 0.005));
    iters += r.iterations;
    benchmark::DoNotOptimize(r);
  }
  state.counters["iterations"] = benchmark::Counter(static_cast<double>(iters), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_RydenRestingContact)->Arg(10)->Arg(32);

void BM_RydenSlideOnNoisyCloud(benchmark::State& state) {
  RydenConfig cfg = RydenConfig::realtime();
  RydenProxy rp(cfg);
  rp.set_cloud(noisy_plane(32, 0.0032, 0.0004, 2));
  double x = -0.03;
  std::size_t iters = 0;
  for (auto _ : state) {
    x = x > 0.03 ? -0.03 : x + 0.0005;
    const auto r = rp.evaluate(Vec3(x, 0.0, 0.008));
    iters += r.iterations;
    benchmark::DoNotOptimize(r);
  }
  state.counters["iterations"] = benchmark::Counter(static_cast<double>(iters), benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_RydenSlideOnNoisyCloud);

void BM_RydenKdTreeRebuild(benchmark::State& state) {
  RydenProxy rp;
  const auto cloud = noisy_plane(32, 0.0032, 0.0004, 3);  // 1,024 points
  for (auto _ : state) benchmark::DoNotOptimize(rp.set_cloud(cloud));
}
BENCHMARK(BM_RydenKdTreeRebuild);

}  // namespace

BENCHMARK_MAIN();
