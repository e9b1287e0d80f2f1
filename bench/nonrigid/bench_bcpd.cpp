// Google Benchmark of BCPD / BCPD++ on a synthetic deformed tube (single-threaded).
// The phantom numbers are `frdac bench nonrigid --json`.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "frdac/core/rng.hpp"
#include "frdac/nonrigid/bcpd.hpp"

namespace {

using frdac::Vec3;

void tube_pair(std::size_t n, std::vector<Vec3>& src, std::vector<Vec3>& dst) {
  frdac::Rng rng(3);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> G(0.0, 0.0003);
  src.clear();
  dst.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const double th = 2 * M_PI * U(rng), z = 0.15 * (U(rng) - 0.5);
    const Vec3 p(0.02 * std::cos(th), 0.02 * std::sin(th), z);
    const Vec3 nrm(std::cos(th), std::sin(th), 0.0);
    const double b = 0.004 * std::exp(-(p - Vec3(0.02, 0, 0.03)).squaredNorm() / (2 * 0.025 * 0.025));
    src.push_back(p);
    dst.push_back(p + b * nrm + Vec3(0.004 * (z / 0.075) * (z / 0.075) + G(rng), G(rng), G(rng)));
  }
}

void BM_BcpdPlusPlus(benchmark::State& state) {
  std::vector<Vec3> src, dst;
  tube_pair(static_cast<std::size_t>(state.range(0)), src, dst);
  frdac::nonrigid::BcppConfig c;
  c.bcpd.beta = 1.0;
  c.source_samples = c.target_samples = static_cast<std::size_t>(state.range(1));
  int iters = 0;
  for (auto _ : state) {
    const auto r = frdac::nonrigid::register_bcpd_pp(src, dst, c);
    iters = r.iterations;
    benchmark::DoNotOptimize(r.deformed.data());
  }
  state.counters["vb_iterations"] = iters;
}
BENCHMARK(BM_BcpdPlusPlus)->Args({2000, 300})->Args({2000, 400})->Args({8000, 400})->Unit(benchmark::kMillisecond);

void BM_BcpdNystrom(benchmark::State& state) {
  std::vector<Vec3> src, dst;
  tube_pair(static_cast<std::size_t>(state.range(0)), src, dst);
  frdac::nonrigid::BcpdConfig c;
  c.beta = 1.0;
  for (auto _ : state) {
    const auto r = frdac::nonrigid::register_bcpd(src, dst, c);
    benchmark::DoNotOptimize(r.deformed.data());
  }
}
BENCHMARK(BM_BcpdNystrom)->Arg(500)->Arg(1000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
