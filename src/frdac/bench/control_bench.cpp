#include "frdac/bench/control_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <time.h>
#include <vector>

#include "frdac/control/dissipative_controller.hpp"
#include "frdac/control/passivity.hpp"
#include "frdac/control/ryden_proxy.hpp"
#include "frdac/core/downsample.hpp"
#include "frdac/core/rng.hpp"
#include "frdac/core/stats.hpp"
#include "frdac/core/timer.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/phantom.hpp"
#include "frdac/sim/depth_camera.hpp"
#include "frdac/sim/scene.hpp"
#include "frdac/study/world.hpp"

namespace frdac::bench {

namespace {

using frdac::Vec3;
using namespace frdac::control;

/// CPU time of the calling thread [s] (robust to other processes on a shared machine).
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double quantile(const std::vector<double>& v, double q) { return frdac::percentile(v, q); }

// ------------------------------------------------------------------------------------------------
// Dissipative controller: per-tick cost on a realistic input stream (approach, contact, sliding,
// release, rotating axis), timed tick by tick and in batches.
nlohmann::json bench_dissipative(std::uint64_t seed) {
  frdac::Rng rng(frdac::derive_seed(seed, 1));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  constexpr std::size_t kTicks = 200000;
  std::vector<DissipativeInput> inputs(kTicks);
  Vec3 n = Vec3(0.2, -0.3, -1.0).normalized();
  double d = 0.015;
  for (std::size_t k = 0; k < kTicks; ++k) {
    n = (n + 0.02 * Vec3(u(rng), u(rng), u(rng))).normalized();
    const Vec3 dx = 2e-5 * Vec3(u(rng), u(rng), u(rng)) + 1e-5 * std::sin(1e-3 * static_cast<double>(k)) * n;
    d = std::clamp(d - dx.dot(n), 0.0, 0.02);
    DissipativeInput& in = inputs[k];
    in.d_min = d;
    in.v_pen = -n;
    in.v_mov = n + 0.5 * Vec3(u(rng), u(rng), u(rng));
    in.target_distance = 0.01;
    in.dx = dx;
    in.period = 1e-3;
  }
  DissipativeController ctl;
  std::vector<double> tick_ns;
  tick_ns.reserve(kTicks);
  double sink = 0.0;
  std::size_t active = 0;
  for (const auto& in : inputs) {
    const auto t0 = std::chrono::steady_clock::now();
    const DissipativeOutput out = ctl.update(in);
    const auto t1 = std::chrono::steady_clock::now();
    sink += out.force.x();
    active += (out.flags & dissipative_flags::kActive) ? 1 : 0;
    tick_ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  // Timer overhead (two steady_clock reads), measured the same way.
  std::vector<double> empty_ns;
  empty_ns.reserve(20000);
  for (int i = 0; i < 20000; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto t1 = std::chrono::steady_clock::now();
    empty_ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  // Batched mean (no per-tick timer).
  ctl.reset();
  frdac::Stopwatch sw;
  const double cpu0 = thread_cpu_s();
  for (const auto& in : inputs) sink += ctl.update(in).force.y();
  const double batch_ns = 1e9 * sw.elapsed_s() / static_cast<double>(kTicks);
  const double batch_cpu_ns = 1e9 * (thread_cpu_s() - cpu0) / static_cast<double>(kTicks);
  return {{"ticks", kTicks},
          {"active_fraction", static_cast<double>(active) / static_cast<double>(kTicks)},
          {"tick_ns_median", quantile(tick_ns, 0.5)},
          {"tick_ns_p99", quantile(tick_ns, 0.99)},
          {"tick_ns_max", quantile(tick_ns, 1.0)},
          {"tick_ns_mean_batched", batch_ns},
          {"tick_ns_mean_batched_cpu", batch_cpu_ns},
          {"timer_overhead_ns_median", quantile(empty_ns, 0.5)},
          {"note", "per-tick wall times include the timer overhead; the batched means have none (cpu = thread CPU time)"},
          {"checksum", sink}};
}

// ------------------------------------------------------------------------------------------------
// Rydén proxy on noisy 1,000-point clouds of the phantom.
struct CloudSource {
  std::string name;
  frdac::sim::SceneConfig scene;
  std::shared_ptr<frdac::phantom::Deformation> deformation;
  std::unique_ptr<frdac::sim::DepthCamera> camera;
  Vec3 roi = Vec3::Zero();
  Vec3 normal = Vec3::Zero();    // outward surface normal at the ROI (towards the camera side)
  double spacing_mm = 0.0;       // mean nearest-neighbour spacing of the last cloud
};

/// A 1,000-point cloud around the ROI at time t (world frame).
std::vector<Vec3> make_cloud(CloudSource& src, double t, std::uint64_t frame, double roi_radius,
                             double sigma, frdac::Rng& rng) {
  std::vector<Vec3> pts;
  const auto verts = src.deformation->vertices_at(t);
  if (src.camera) {
    src.camera->update_tissue(verts);
    const auto f = src.camera->capture(t, frame);
    if (f.status == frdac::sim::CaptureStatus::Ok) {
      frdac::PointCloud roi_cloud;
      for (const auto& p : f.cloud.points) {
        const Vec3 w = src.scene.T_world_camera * p;
        if (roi_radius <= 0.0 || (w - src.roi).norm() < roi_radius) roi_cloud.points.push_back(w);
      }
      if (roi_cloud.size() >= 1000) pts = frdac::downsample_uniform(roi_cloud, 1000).points;
    }
  }
  if (pts.empty()) {  // surface sample of the visible patch with depth noise along the view ray
    src.camera.reset();
    src.name = "phantom_surface_sample";
    const Vec3 eye = src.scene.T_world_camera.translation();
    const auto& normals = src.deformation->normals();
    std::vector<Vec3> visible;
    for (std::size_t i = 0; i < verts.size(); ++i)
      if ((roi_radius <= 0.0 || (verts[i] - src.roi).norm() < roi_radius) && normals[i].dot(eye - verts[i]) > 0.0)
        visible.push_back(verts[i]);
    std::normal_distribution<double> g(0.0, sigma);
    const auto idx = frdac::uniform_indices(visible.size(), 1000);
    for (auto i : idx) {
      const Vec3 ray = (visible[i] - eye).normalized();
      pts.push_back(visible[i] + g(rng) * ray);
    }
  }
  return pts;
}

double mean_spacing(const std::vector<Vec3>& pts) {
  if (pts.size() < 2) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    double best = 1e9;
    for (std::size_t j = 0; j < pts.size(); ++j)
      if (i != j) best = std::min(best, (pts[i] - pts[j]).squaredNorm());
    sum += std::sqrt(best);
  }
  return sum / static_cast<double>(pts.size());
}

nlohmann::json bench_ryden(const ControlBenchConfig& o, const Progress& progress) {
  CloudSource src;
  src.scene = frdac::sim::SceneConfig::default_scene();
  src.roi = src.scene.roi_world;
  frdac::phantom::PhantomConfig pc;
  pc.triangles = o.triangles;
  if (progress) progress("bench control: generating the phantom (" + std::to_string(o.triangles) + " triangles)");
  frdac::TriangleMesh mesh = frdac::phantom::generate_phantom(pc);
  // Outward normal at the ROI: the nearest vertex normal.
  std::size_t best = 0;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    if ((mesh.vertices[i] - src.roi).squaredNorm() < (mesh.vertices[best] - src.roi).squaredNorm()) best = i;
  src.normal = mesh.vertex_normals.empty() ? Vec3(0, -1, 0) : mesh.vertex_normals[best].normalized();
  frdac::phantom::DeformationConfig dc;
  dc.level = frdac::phantom::Level::Fast;
  dc.amplitude = 0.003;  // [m] explicit: ~3.6 mm surface range as the paper's "fast" level
  frdac::sim::CameraConfig cc;
  cc.sigma_z_ref = o.sigma;
  try {
    auto tissue = frdac::study::make_simulated_tissue(mesh, dc, cc, src.scene.T_world_camera);
    src.deformation = std::move(tissue.deform);
    src.camera = std::move(tissue.camera);
    src.name = "simulated_depth_camera";
  } catch (const std::exception& e) {  // no camera (no Embree device): a surface sample instead
    if (progress) progress(std::string("bench control: camera unavailable (") + e.what() + ")");
    src.deformation = std::make_shared<frdac::phantom::Deformation>(mesh, dc);
    src.camera.reset();
    src.name = "phantom_surface_sample";
  }

  nlohmann::json modes = nlohmann::json::object();
  nlohmann::json headline;
  for (const ProxyMode mode : {ProxyMode::persistent, ProxyMode::push_out}) {
    RydenConfig rc;
    rc.mode = mode;
    rc.max_iterations = o.max_iterations;
    RydenProxy proxy(rc);
    frdac::Rng rng(frdac::derive_seed(o.seed, 2));
    // HIP path: a 20 mm circle around the ROI projected onto the rest surface (nearest vertex
    // facing the camera), held 8 +- 4 mm off the surface along its normal, i.e. inside the 13 mm
    // forbidden-region stand-off; ~2 mm per evaluation (the virtual surgeon's stride).
    const Vec3 t1 = src.normal.unitOrthogonal();
    const Vec3 t2 = src.normal.cross(t1);
    const Vec3 eye = src.scene.T_world_camera.translation();
    const auto& rest = src.deformation->rest().vertices;
    const auto& rest_n = src.deformation->normals();
    auto hip_at = [&](double s) {
      const double phi = 0.1 * s;
      const Vec3 c = src.roi + 0.020 * (std::cos(phi) * t1 + std::sin(phi) * t2);
      std::size_t bi = 0;
      double bd = 1e300;
      for (std::size_t i = 0; i < rest.size(); ++i) {
        const double d2 = (rest[i] - c).squaredNorm();
        if (d2 < bd && rest_n[i].dot(eye - rest[i]) > 0.0) {
          bd = d2;
          bi = i;
        }
      }
      return Vec3(rest[bi] + (0.008 + 0.004 * std::sin(0.37 * s)) * rest_n[bi]);
    };
    std::vector<double> eval_us, eval_cpu_us, iters;
    std::size_t capped = 0, violations = 0, evals = 0, entrenched = 0;
    double spacing = 0.0, build_us = 0.0;
    for (std::size_t f = 0; f < o.frames; ++f) {
      const double t = 0.1 * static_cast<double>(f);
      const auto pts = make_cloud(src, t, f, o.roi_radius, o.sigma, rng);
      const auto info = proxy.set_cloud(pts);
      build_us += 1e6 * info.build_time_s;
      if (f == 0) spacing = mean_spacing(pts);
      for (std::size_t e = 0; e < o.evals_per_frame; ++e) {
        const double s = static_cast<double>(f * o.evals_per_frame + e);
        const Vec3 hip = hip_at(s);
        const double c0 = thread_cpu_s();
        const auto r = proxy.evaluate(hip);
        eval_cpu_us.push_back(1e6 * (thread_cpu_s() - c0));
        eval_us.push_back(1e6 * r.eval_time_s);
        iters.push_back(static_cast<double>(r.iterations));
        capped += r.status == ProxyStatus::capped;
        violations += r.violation;
        entrenched += r.state == ProxyState::entrenched;
        ++evals;
      }
    }
    nlohmann::json m = {{"evaluations", evals},
                        {"eval_us_median", quantile(eval_us, 0.5)},
                        {"eval_us_p99", quantile(eval_us, 0.99)},
                        {"eval_us_max", quantile(eval_us, 1.0)},
                        {"eval_us_min", quantile(eval_us, 0.0)},
                        {"eval_us_mean", mean(eval_us)},
                        {"eval_cpu_us_median", quantile(eval_cpu_us, 0.5)},
                        {"eval_cpu_us_p99", quantile(eval_cpu_us, 0.99)},
                        {"eval_cpu_us_max", quantile(eval_cpu_us, 1.0)},
                        {"eval_cpu_us_mean", mean(eval_cpu_us)},
                        {"iterations_median", quantile(iters, 0.5)},
                        {"iterations_p99", quantile(iters, 0.99)},
                        {"iterations_max", quantile(iters, 1.0)},
                        {"capped", capped},
                        {"capped_fraction", static_cast<double>(capped) / static_cast<double>(std::max<std::size_t>(evals, 1))},
                        {"violations", violations},
                        {"entrenched_final", entrenched},
                        {"kdtree_build_us_mean", build_us / static_cast<double>(o.frames)},
                        {"cloud_spacing_mm", 1e3 * spacing}};
    modes[mode == ProxyMode::persistent ? "mode_A_persistent" : "mode_B_push_out"] = m;
    if (mode == ProxyMode::persistent) headline = m;
  }
  headline["max_iterations_cap"] = o.max_iterations;
  headline["cloud_points"] = 1000;
  headline["cloud_source"] = src.name;
  headline["phantom_triangles"] = o.triangles;
  headline["depth_noise_sigma_mm"] = 1e3 * o.sigma;
  headline["roi_radius_mm"] = 1e3 * o.roi_radius;
  headline["hip_path"] = "20 mm circle around the ROI, 8 +- 4 mm off the rest surface, ~2 mm per evaluation";
  headline["deformation"] = "fast, amplitude 3 mm along the rest normals, 1.5 Hz, clouds at 10 Hz";
  headline["modes"] = modes;
  return headline;
}

}  // namespace

nlohmann::json run_control_bench(const ControlBenchConfig& o, const Progress& progress) {
  auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  nlohmann::json j;
  j["seed"] = o.seed;
  say("bench control: dissipative controller tick");
  j["controllers"]["dissipative"] = bench_dissipative(o.seed);
  say("bench control: Rydén proxy on simulated phantom clouds");
  try {
    j["controllers"]["ryden"] = bench_ryden(o, progress);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("bench control: the proxy benchmark failed: ") + e.what());
  }
  say("bench control: passivity over " + std::to_string(o.passivity_runs) + " random runs");
  frdac::Stopwatch sw;
  const auto pr = random_passivity_study(o.seed, o.passivity_runs);
  j["passivity"] = {{"runs", pr.runs},
                    {"ticks_per_run", pr.runs ? pr.ticks / pr.runs : 0},
                    {"max_prefix_energy_J", pr.max_prefix_energy},
                    {"min_dissipation_J", pr.min_dissipation},
                    {"max_identity_residual_J", pr.max_identity_residual},
                    {"max_force_into_tissue_N", pr.max_force_into_tissue},
                    {"max_damping_power_J", pr.max_damping_power},
                    {"active_tick_fraction", pr.ticks ? static_cast<double>(pr.active_ticks) / static_cast<double>(pr.ticks) : 0.0},
                    {"engaged_tick_fraction", pr.ticks ? static_cast<double>(pr.engaged_ticks) / static_cast<double>(pr.ticks) : 0.0},
                    {"max_force_N", pr.max_force},
                    {"all_finite", pr.all_finite},
                    {"passed", pr.max_prefix_energy <= 1e-12 && pr.all_finite},
                    {"seconds", sw.elapsed_s()}};
  return j;
}

}  // namespace frdac::bench
