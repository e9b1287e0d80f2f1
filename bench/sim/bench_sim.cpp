// Micro-benchmarks of the simulated hardware. The headline figure: one 10 Hz depth frame of the
// 122,806-triangle phantom (vertex update + BVH refit + ray cast + noise) on one core.
#include <benchmark/benchmark.h>

#include <random>

#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/phantom.hpp"
#include "frdac/sim/depth_camera.hpp"
#include "frdac/sim/hand_eye.hpp"
#include "frdac/sim/psm.hpp"
#include "frdac/sim/scene.hpp"

namespace {

struct World {
  frdac::TriangleMesh rest;
  std::vector<std::vector<frdac::Vec3>> frames;   // 10 deformed vertex sets (fast level, 1 s)
};

const World& world() {
  static const World w = [] {
    World x;
    frdac::phantom::PhantomConfig pc;   // 122,806 triangles
    x.rest = frdac::phantom::generate_phantom(pc);
    frdac::phantom::DeformationConfig dc;
    dc.level = frdac::phantom::Level::Fast;
    const frdac::phantom::Deformation d(x.rest, dc);
    for (int k = 0; k < 10; ++k) x.frames.push_back(d.vertices_at(0.1 * k));
    return x;
  }();
  return w;
}

// Full 10 Hz frame: write the deformed vertices, refit, cast, noise. Args: width, height.
void BM_CameraFrame(benchmark::State& state) {
  const World& w = world();
  const auto scene = frdac::sim::SceneConfig::default_scene();
  frdac::sim::CameraConfig cfg;
  cfg.width = static_cast<int>(state.range(0));
  cfg.height = static_cast<int>(state.range(1));
  frdac::sim::DepthCamera cam(cfg, scene.T_world_camera);
  (void)cam.set_tissue(w.rest);
  cam.set_tool(frdac::sim::ToolPose{scene.rcm_world(), scene.home_tip_world});
  frdac::sim::CameraFrame frame;
  cam.capture(0.0, 0, frame);   // first build
  std::uint64_t k = 0;
  for (auto _ : state) {
    (void)cam.update_tissue(w.frames[k % w.frames.size()]);
    cam.capture(0.1 * static_cast<double>(k), k, frame);
    benchmark::DoNotOptimize(frame.cloud.points.data());
    ++k;
  }
  state.counters["points"] = static_cast<double>(frame.cloud.size());
  state.counters["rays"] = static_cast<double>(frame.rays);
}
BENCHMARK(BM_CameraFrame)->Args({640, 400})->Args({1280, 800})->Unit(benchmark::kMillisecond);

// Ray cast + noise only (static scene, no refit).
void BM_CameraCaptureStatic(benchmark::State& state) {
  const World& w = world();
  const auto scene = frdac::sim::SceneConfig::default_scene();
  frdac::sim::CameraConfig cfg;
  cfg.width = static_cast<int>(state.range(0));
  cfg.height = static_cast<int>(state.range(1));
  frdac::sim::DepthCamera cam(cfg, scene.T_world_camera);
  (void)cam.set_tissue(w.rest);
  frdac::sim::CameraFrame frame;
  cam.capture(0.0, 0, frame);
  std::uint64_t k = 0;
  for (auto _ : state) {
    cam.capture(0.1 * static_cast<double>(k), k, frame);
    ++k;
  }
  state.counters["points"] = static_cast<double>(frame.cloud.size());
}
BENCHMARK(BM_CameraCaptureStatic)->Args({640, 400})->Args({1280, 800})->Unit(benchmark::kMillisecond);

// One 1 kHz PSM tick (servo + tick), the per-tick path.
void BM_PsmTick(benchmark::State& state) {
  frdac::sim::SimulatedPsm psm(frdac::sim::PsmConfig{}, frdac::Vec3(0, 0, -0.1));
  int i = 0;
  for (auto _ : state) {
    if (i++ % 10 == 0) (void)psm.servo_cp(frdac::Vec3(0.01 * std::sin(i * 1e-3), 0.0, -0.12));
    psm.tick();
    benchmark::DoNotOptimize(psm.measured_cp());
  }
}
BENCHMARK(BM_PsmTick);

// Kabsch + Gauss-Newton refinement on 50 pairs.
void BM_HandEyeEstimate(benchmark::State& state) {
  std::mt19937_64 rng(1);
  std::normal_distribution<double> g(0.0, 0.05);
  std::vector<frdac::Vec3> a, b;
  const frdac::Rigid3 T = frdac::sim::SceneConfig::default_scene().T_psmbase_camera();
  for (int i = 0; i < 50; ++i) {
    a.emplace_back(g(rng), g(rng), 0.55 + g(rng));
    b.push_back(T * a.back() + frdac::Vec3(g(rng), g(rng), g(rng)) * 0.02);
  }
  for (auto _ : state) benchmark::DoNotOptimize(frdac::sim::estimate_hand_eye(a, b));
}
BENCHMARK(BM_HandEyeEstimate)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
