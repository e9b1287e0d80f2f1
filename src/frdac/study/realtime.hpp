#pragma once
/// @file realtime.hpp
/// Multi-rate wall-clock mode (beyond the paper): the constraint (query + controller + command)
/// runs in its own thread at a fixed rate (default 1 kHz) against the newest model snapshot,
/// while the camera and the registration run at camera rate in another thread. The simulated
/// world advances with the wall clock. Used by `frdac bench pipeline` to measure the real rates,
/// jitter, per-tick cost and camera-to-constraint latency on this machine.
///
/// Latency definition: from the moment a camera frame is delivered to the pipeline (after the
/// sensor latency) to the first haptic tick that uses the model registered from it
/// = registration + model update time + the wait for the next tick.

#include <string>

#include "frdac/study/runner.hpp"

namespace frdac::study {

struct RealtimeOptions {
  double duration_s = 10.0;      ///< wall time to run
  double haptic_rate_hz = 1000.0;
  std::string scenario = "dynamic-fast";
  experiment::Method method = experiment::Method::Ours;
  bool pin_threads = true;       ///< pin the haptic thread to core 0 and the camera thread to core 1 (if available)
  /// [us] the haptic thread sleeps until this long before each deadline, then spins (keeps its core
  /// and caches warm: a thread that sleeps the whole period wakes on a cold core); 0 = sleep only.
  double spin_us = 200.0;
};

struct RealtimeReport {
  double duration_s = 0.0;
  std::size_t ticks = 0;
  double rate_hz = 0.0;                 ///< ticks / duration
  double period_us_median = 0.0, period_us_p99 = 0.0, period_us_max = 0.0;  ///< tick start intervals
  double jitter_us_sd = 0.0;
  double tick_cost_us_median = 0.0, tick_cost_us_p99 = 0.0, tick_cost_us_max = 0.0;
  double ac_eval_us_median = 0.0, ac_eval_us_p99 = 0.0;
  std::size_t missed_deadlines = 0;     ///< ticks that started more than one period late
  std::size_t frames = 0, frames_failed = 0;
  double render_ms_median = 0.0, registration_ms_median = 0.0, model_update_ms_median = 0.0;
  double latency_ms_median = 0.0, latency_ms_p99 = 0.0;
  std::size_t targets_reached = 0;
  std::string note;
};

/// Runs the pipeline in multi-rate wall-clock mode. Throws std::runtime_error on set-up failure.
[[nodiscard]] RealtimeReport run_realtime(const experiment::StudyConfig& config, const StudyAssets& assets,
                                          const RealtimeOptions& options);

}  // namespace frdac::study
