#include "frdac/study/realtime.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <pthread.h>
#include <sched.h>
#include <stdexcept>
#include <thread>
#include <vector>

#include "frdac/core/stats.hpp"
#include "frdac/core/rng.hpp"
#include "frdac/study/config_mapping.hpp"
#include "frdac/study/world.hpp"

namespace frdac::study {

namespace {

using Clock = std::chrono::steady_clock;


/// Pins `th` to `core`; false when the machine has fewer than 2 cores or the call failed.
bool pin_to_core(std::thread& th, int core) {
  const int n = static_cast<int>(std::thread::hardware_concurrency());
  if (n < 2) return false;
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(core % n, &set);
  return pthread_setaffinity_np(th.native_handle(), sizeof(set), &set) == 0;
}

/// Single-writer seqlock for the true tool pose (haptic thread writes, camera thread reads).
class ToolSeqlock {
 public:
  void write(const Vec3& tip) {
    seq_.fetch_add(1, std::memory_order_acq_rel);
    for (int i = 0; i < 3; ++i) v_[i].store(tip[i], std::memory_order_relaxed);
    seq_.fetch_add(1, std::memory_order_release);
  }
  Vec3 read() const {
    for (;;) {
      const auto s0 = seq_.load(std::memory_order_acquire);
      if (s0 & 1u) continue;
      Vec3 r(v_[0].load(std::memory_order_relaxed), v_[1].load(std::memory_order_relaxed),
             v_[2].load(std::memory_order_relaxed));
      std::atomic_thread_fence(std::memory_order_acquire);
      if (seq_.load(std::memory_order_relaxed) == s0) return r;
    }
  }

 private:
  std::atomic<std::uint64_t> seq_{0};
  std::atomic<double> v_[3]{};
};

}  // namespace

namespace {

/// What the two threads measured (each vector is written by one thread only).
struct RealtimeSamples {
  std::vector<double> starts, costs, acs, latencies;  // haptic: tick start [s], cost [s], AC [s]; delivery -> use [s]
  std::vector<double> render_ms, reg_ms, upd_ms;      // camera
  std::size_t missed = 0, reached = 0, frames = 0, failed = 0;
};

/// The report from the samples (medians, p99, jitter), in µs and ms.
RealtimeReport summarize(RealtimeSamples& m, bool pinned) {
  RealtimeReport r;
  const auto& starts = m.starts;
  r.ticks = starts.size();
  r.duration_s = starts.empty() ? 0.0 : starts.back() - starts.front();
  r.rate_hz = r.duration_s > 0 ? static_cast<double>(r.ticks - 1) / r.duration_s : 0.0;
  std::vector<double> periods;
  for (std::size_t i = 1; i < starts.size(); ++i) periods.push_back((starts[i] - starts[i - 1]) * 1e6);
  r.period_us_median = percentile(periods, 0.5);
  r.period_us_p99 = percentile(periods, 0.99);
  r.period_us_max = periods.empty() ? 0.0 : *std::max_element(periods.begin(), periods.end());
  double mean = 0, s2 = 0;
  for (double p : periods) mean += p;
  mean /= std::max<std::size_t>(1, periods.size());
  for (double p : periods) s2 += (p - mean) * (p - mean);
  r.jitter_us_sd = periods.size() > 1 ? std::sqrt(s2 / static_cast<double>(periods.size() - 1)) : 0.0;
  for (auto& c : m.costs) c *= 1e6;
  for (auto& a : m.acs) a *= 1e6;
  r.tick_cost_us_median = percentile(m.costs, 0.5);
  r.tick_cost_us_p99 = percentile(m.costs, 0.99);
  r.tick_cost_us_max = m.costs.empty() ? 0.0 : *std::max_element(m.costs.begin(), m.costs.end());
  r.ac_eval_us_median = percentile(m.acs, 0.5);
  r.ac_eval_us_p99 = percentile(m.acs, 0.99);
  r.missed_deadlines = m.missed;
  r.frames = m.frames;
  r.frames_failed = m.failed;
  r.render_ms_median = percentile(m.render_ms, 0.5);
  r.registration_ms_median = percentile(m.reg_ms, 0.5);
  r.model_update_ms_median = percentile(m.upd_ms, 0.5);
  for (auto& l : m.latencies) l *= 1e3;
  r.latency_ms_median = percentile(m.latencies, 0.5);
  r.latency_ms_p99 = percentile(m.latencies, 0.99);
  r.targets_reached = m.reached;
  r.note = std::string(pinned ? "haptic thread pinned to core 0 (PSM sim + pipeline tick), camera thread pinned to core 1 "
                               "(Embree render + registration + DIBS pose update or refit)"
                             : "threads not pinned (haptic: PSM sim + pipeline tick; camera: Embree render + registration + "
                               "DIBS pose update or refit)") +
           "; latency = frame delivery -> first tick using its model";
  return r;
}

/// The pipeline of a real-time run: the multi-rate design by definition, at the run's haptic rate,
/// without the uncapped cost sampler (it is for the simulated study, not a real-time loop).
std::unique_ptr<pipeline::FrdacPipeline> realtime_pipeline(const experiment::StudyConfig& config,
                                                           const experiment::ScenarioConfig& sc,
                                                           const StudyAssets::Setup& setup, const StudyAssets& assets,
                                                           const sim::ReferenceTrajectory& ref,
                                                           const RealtimeOptions& opt) {
  experiment::StudyConfig multi_rate = config;
  multi_rate.loop.paper_faithful_single_loop = false;
  multi_rate.loop.haptic_rate_hz = opt.haptic_rate_hz;
  auto pcfg = mapping::pipeline_config(multi_rate, sc, opt.method);
  pcfg.ryden_uncapped_every = 0;
  pipeline::PipelineInputs inputs;
  inputs.mesh_model = assets.phantom;
  inputs.cloud_model = assets.model_cloud;
  inputs.reference_model = ref.points_model;
  setup.apply_calibration(inputs);
  return std::make_unique<pipeline::FrdacPipeline>(pcfg, std::move(inputs));
}

}  // namespace

RealtimeReport run_realtime(const experiment::StudyConfig& config, const StudyAssets& assets,
                            const RealtimeOptions& opt) {
  const auto* sc = experiment::find_scenario(config, opt.scenario);
  if (!sc) throw std::runtime_error("run_realtime: unknown scenario " + opt.scenario);
  if (sc->mode == "teleop")
    throw std::runtime_error("run_realtime: " + opt.scenario +
                             " is teleoperated: it runs in simulated time (frdac experiment) or over ROS (scripts/ros-sim --teleop)");
  const std::uint64_t seed = experiment::run_seed(config, *sc, 1);
  // The arm advances once per haptic tick: robot time = wall time.
  RunWorld world;
  try {
    world = make_run_world(config, *sc, assets, seed, {.psm_dt = 1.0 / opt.haptic_rate_hz});
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("run_realtime: ") + e.what());
  }
  const StudyAssets::Setup& setup = *world.setup;
  const sim::SceneConfig& scene = setup.scene;
  phantom::Deformation& deform = *world.tissue.deform;
  const bool mixed_by_progress = deform.config().level == phantom::Level::Mixed && deform.config().mixed_segment_s == 0.0;
  const sim::ReferenceTrajectory& ref = world.ref;
  sim::DepthCamera& camera = *world.tissue.camera;
  sim::SimulatedPsm& psm = *world.psm;

  const auto pipe_ptr = realtime_pipeline(config, *sc, setup, assets, ref, opt);
  pipeline::FrdacPipeline& pipe = *pipe_ptr;

  const double period = 1.0 / opt.haptic_rate_hz;
  const double cam_period = 1.0 / config.loop.camera_rate_hz;
  const double latency = config.camera.latency;
  const std::size_t max_ticks = static_cast<std::size_t>(opt.duration_s * opt.haptic_rate_hz) + 8;

  ToolSeqlock tool;
  tool.write(psm.true_tip());
  std::atomic<bool> stop{false};
  std::atomic<double> last_delivery_s{-1.0};

  RealtimeSamples ms;
  ms.starts.reserve(max_ticks);
  ms.costs.reserve(max_ticks);
  ms.acs.reserve(max_ticks);
  ms.latencies.reserve(1024);

  pipe.reset(0.0);
  const auto t0 = Clock::now() + std::chrono::milliseconds(20);
  auto secs = [&](Clock::time_point tp) { return std::chrono::duration<double>(tp - t0).count(); };

  std::thread haptic([&] {
    for (std::size_t k = 0; k < max_ticks && !stop.load(std::memory_order_relaxed); ++k) {
      const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(static_cast<double>(k) * period));
      if (opt.spin_us > 0.0) {
        std::this_thread::sleep_until(deadline - std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(opt.spin_us * 1e-6)));
        while (Clock::now() < deadline) {
        }
      } else {
        std::this_thread::sleep_until(deadline);
      }
      const auto start = Clock::now();
      const double t = secs(start);
      if (t > opt.duration_s) break;
      if (t - static_cast<double>(k) * period > period) ++ms.missed;
      psm.tick();
      pipeline::TickInput in;
      in.t = t;
      in.tip = psm.measured_cp();
      in.setpoint = psm.setpoint_cp();
      const auto out = pipe.tick(in);
      if (out.safety != pipeline::SafetyState::Stopped) psm.servo_cp(out.command);
      tool.write(psm.true_tip());
      const auto end = Clock::now();
      ms.starts.push_back(t);
      ms.costs.push_back(std::chrono::duration<double>(end - start).count());
      if (out.have_model) ms.acs.push_back(out.ac_eval_s);
      if (out.new_model) {
        const double d = last_delivery_s.load();
        if (d >= 0) ms.latencies.push_back(secs(end) - d);
      }
      ms.reached = out.target_index + (out.finished ? 1 : 0);
      if (mixed_by_progress) {  // as in the simulated-time runner: a third, two thirds of the targets
        const auto n = static_cast<std::size_t>(sc->n_full);
        if (3 * ms.reached >= 2 * n) (void)deform.request_level(phantom::Level::SuperFast, t);
        else if (3 * ms.reached >= n) (void)deform.request_level(phantom::Level::Fast, t);
      }
      if (out.finished) {
        pipe.reset(t);  // keep going: a second lap, so the measurement lasts the whole duration
      }
    }
    stop.store(true);
  });

  std::thread cam([&] {
    sim::CameraFrame frame;
    for (std::int64_t k = 0; !stop.load(std::memory_order_relaxed); ++k) {
      const double tk = static_cast<double>(k) * cam_period;
      if (tk > opt.duration_s) break;
      std::this_thread::sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(tk)));
      camera.update_tissue(deform.vertices_at(tk));
      camera.set_tool(sim::ToolPose{scene.rcm_world(), scene.T_world_psmbase * tool.read()});
      camera.capture(tk, static_cast<std::uint64_t>(k), frame);
      ms.render_ms.push_back(frame.render_ms);
      std::this_thread::sleep_until(t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(tk + latency)));
      if (stop.load()) break;
      const double td = secs(Clock::now());
      last_delivery_s.store(td);
      const auto rep = pipe.on_camera_frame(frame.cloud, td);
      ++ms.frames;
      if (!rep.ok) ++ms.failed;
      ms.reg_ms.push_back(rep.registration_ms);
      ms.upd_ms.push_back(rep.model_update_ms);
    }
  });
  bool pinned = false;
  if (opt.pin_threads) {
    pinned = pin_to_core(haptic, 0);
    pinned = pin_to_core(cam, 1) && pinned;
  }
  haptic.join();
  stop.store(true);
  cam.join();

  return summarize(ms, pinned);
}

}  // namespace frdac::study
