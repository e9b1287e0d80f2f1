// Micro-benchmarks of the registration stage (report-only; numbers go to docs/registration.md).
#include <benchmark/benchmark.h>

#include <numeric>
#include <random>

#include "../../tests/registration/bunny_problem.hpp"
#include "../../tests/registration/synthetic.hpp"
#include "frdac/registration/pairwise.hpp"
#include "frdac/registration/features.hpp"
#include "frdac/registration/max_clique.hpp"
#include "frdac/registration/robust_solver.hpp"
#include "frdac/registration/spatial_grid.hpp"

using namespace frdac;
using namespace frdac::registration;

namespace {

void make_pairs(std::size_t n, double outliers, std::vector<Vec3>& a, std::vector<Vec3>& b, std::uint64_t seed) {
  Rng rng(seed);
  const PointCloud pc = testing::sample_surface(n, seed);
  Similarity3 T;
  T.R = testing::random_rotation(rng);
  T.t = Vec3(0.05, 0.1, 0.5);
  T.s = 1.02;
  std::normal_distribution<double> G(0, 0.0005);
  std::uniform_real_distribution<double> U(-0.15, 0.15);
  a = pc.points;
  b.clear();
  for (std::size_t i = 0; i < n; ++i) {
    if (static_cast<double>(i) < outliers * static_cast<double>(n)) b.push_back(T * Vec3(U(rng), U(rng), U(rng)));
    else b.push_back(T * a[i] + Vec3(G(rng), G(rng), G(rng)));
  }
}

void BM_SolveRobust(benchmark::State& st) {
  std::vector<Vec3> a, b;
  make_pairs(static_cast<std::size_t>(st.range(0)), static_cast<double>(st.range(1)) / 100.0, a, b, 3);
  RobustSolverConfig cfg;
  cfg.noise_bound = 0.002;
  cfg.estimate_scale = st.range(2) != 0;
  std::size_t inl = 0;
  for (auto _ : st) {
    const auto r = solve_robust(a, b, cfg);
    inl = r.inliers.size();
    benchmark::DoNotOptimize(r.T_target_source.t);
  }
  st.counters["inliers"] = static_cast<double>(inl);
}
/// TEASER++'s bunny protocol (tests/registration/bunny_problem.hpp): 1,000 correspondences, the
/// correspondence mode of `frdac register` (robust solve only). Args: outliers %, scale on/off.
/// Skips without the data (FRDAC_SHARED_DATA_DIR).
void BM_BunnyCorrespondences(benchmark::State& st) {
  const std::vector<Vec3>* b = testing::bunny_points(FRDAC_SHARED_DATA_DIR);
  if (!b) {
    st.SkipWithError("no bunny data in FRDAC_SHARED_DATA_DIR");
    return;
  }
  const testing::BunnyProblem p =
      testing::make_bunny_problem(*b, {static_cast<double>(st.range(0)) / 100.0, st.range(1) != 0, 1});
  const registration::PairwiseConfig c = testing::bunny_config(p, st.range(1) != 0);
  PointCloud a, d;
  a.points = p.src;
  d.points = p.dst;
  std::size_t inl = 0;
  double rot = 0.0;
  registration::StageTimings t;
  for (auto _ : st) {
    const auto r = registration::register_pair(a, d, c);
    inl = r.inliers;
    rot = rotation_angle(r.similarity.R * p.truth.R.transpose()) * 180.0 / 3.141592653589793;
    t = r.timing_ms.solver;
    benchmark::DoNotOptimize(r.T_target_source);
  }
  st.counters["inliers"] = static_cast<double>(inl);
  st.counters["rot_err_deg"] = rot;
  // The last iteration's solver stages [ms]: where the time goes.
  st.counters["scale_ms"] = t.scale_ms;
  st.counters["graph_ms"] = t.graph_ms;
  st.counters["clique_ms"] = t.clique_ms;
  st.counters["rotation_ms"] = t.rotation_ms;
}
BENCHMARK(BM_BunnyCorrespondences)
    ->ArgsProduct({{50, 90, 95}, {1}})
    ->Args({95, 0})
    ->Args({99, 0})
    ->Unit(benchmark::kMillisecond);

BENCHMARK(BM_SolveRobust)
    ->ArgsProduct({{100, 300, 1000}, {50, 95, 99}, {0, 1}})
    ->Unit(benchmark::kMillisecond);

void BM_Fpfh8000(benchmark::State& st) {
  const PointCloud pc = testing::sample_surface(8000, 5);
  FeatureConfig cfg;
  cfg.points = st.range(0) ? FeaturePoints::All : FeaturePoints::Surface;
  for (auto _ : st) {
    const auto f = compute_fpfh(pc.points, &pc.normals, cfg);
    benchmark::DoNotOptimize(f.data.data());
  }
}
BENCHMARK(BM_Fpfh8000)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_GridBuild8000(benchmark::State& st) {
  const PointCloud pc = testing::sample_surface(8000, 6);
  SpatialGrid g;
  for (auto _ : st) {
    g.build(pc.points, 0.006);
    benchmark::DoNotOptimize(g.size());
  }
}
BENCHMARK(BM_GridBuild8000)->Unit(benchmark::kMicrosecond);

void BM_MaxCliqueRandom(benchmark::State& st) {
  Rng rng(7);
  const auto n = static_cast<std::size_t>(st.range(0));
  std::bernoulli_distribution B(static_cast<double>(st.range(1)) / 100.0);
  BitGraph g(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      if (B(rng)) g.add_edge(i, j);
  for (auto _ : st) {
    const auto r = max_clique(g, {CliqueMode::Exact, 10.0});
    benchmark::DoNotOptimize(r.vertices.data());
  }
}
BENCHMARK(BM_MaxCliqueRandom)->ArgsProduct({{100, 300}, {5, 30}})->Unit(benchmark::kMillisecond);

}  // namespace
