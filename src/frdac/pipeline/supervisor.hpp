#pragma once
/// @file supervisor.hpp
/// Safety supervisor of the FRDAC pipeline (beyond the paper; docs/pipeline.md, "Safety supervisor").
///
/// It watches the data the constraint depends on and decides, every haptic tick, what the robot
/// may do. Reactions (each logged once per episode with its cause and the simulated/wall time):
///
/// | cause                        | detected when                                        | reaction |
/// |------------------------------|------------------------------------------------------|----------|
/// | `MissingCamera`              | no frame yet `missing_frame_s` after start           | Stop (no model at all) |
/// | `StaleCamera`                | newest frame older than `stale_frame_s`              | Hold the last good model; Stop after `hold_max_s` |
/// | `RegistrationFailed`         | the registration returned a failure status           | Hold the last good model; Stop after `hold_max_s` |
/// | `RegistrationImplausible`    | scale / jump / anisotropy outside the configured band| treated as a failure (model not used) |
/// | `NonFiniteInput`             | NaN/inf in tip, target, query or force               | zero force and zero step this tick (Hold) |
/// | `ForbiddenRegionEntered`     | estimated clearance d_min < `breach_clearance`       | Retreat: step along the outward normal only, no motion towards the target; Stop after `breach_max_s` |
///
/// States: `Nominal` (full Algorithm 1), `Holding` (constraint runs on the last good model, the
/// virtual surgeon continues at `hold_speed_scale` of its speed), `Retreat`, `Stopped` (the robot
/// holds its setpoint, zero force). `Stopped` is latched until `reset()` unless
/// `auto_resume` is set, in which case `resume_good_frames` consecutive good frames resume.
/// Not thread-safe by itself: the pipeline calls it from the haptic thread only, and feeds frame
/// events through atomics (see pipeline.hpp).

#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "frdac/core/config_fields.hpp"

namespace frdac::pipeline {

enum class SafetyState : std::uint8_t { Nominal, Holding, Retreat, Stopped };
enum class FaultCause : std::uint8_t {
  None,
  MissingCamera,
  StaleCamera,
  RegistrationFailed,
  RegistrationImplausible,
  NonFiniteInput,
  ForbiddenRegionEntered,
  ErrorBoundExceeded,  ///< the online error bound m(t) is above its maximum (registration lost, calibration poor, ...)
};

[[nodiscard]] const char* to_string(SafetyState s);
[[nodiscard]] const char* to_string(FaultCause c);

struct SupervisorConfig {
  /// false: no hold, stop or retreat (the paper has no supervisor): every tick with a model and
  /// finite inputs may move; without a model or with non-finite inputs a tick still does nothing.
  bool enabled = true;
  double missing_frame_s = 1.0;      ///< [s] no frame at all this long after start -> Stop
  double stale_frame_s = 0.35;       ///< [s] newest frame older than this -> Holding (10 Hz + 60 ms latency + margin)
  double hold_max_s = 1.0;           ///< [s] Holding longer than this -> Stopped
  double hold_speed_scale = 0.25;    ///< surgeon speed factor while Holding
  double breach_clearance = 0.0;     ///< [m] estimated tool clearance below this -> Retreat
  double breach_max_s = 0.5;         ///< [s] Retreat longer than this -> Stopped
  /// [m] > 0: an error bound m(t) above this is a data fault (hold, then stop after hold_max_s);
  /// 0 = not checked. The pipeline sets it from ErrorBoundConfig::max_bound when the bound is on.
  double max_error_bound = 0.0;
  bool auto_resume = true;           ///< leave Stopped after `resume_good_frames` good frames
  int resume_good_frames = 3;
  bool operator==(const SupervisorConfig&) const = default;
};

/// The supervisor's parameters (core/config_fields.hpp), as the study's `loop` section reads them.
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, SupervisorConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("supervisor", c.enabled, "safety supervisor (hold / stop / retreat; beyond the paper)");
}

/// One logged supervisor event.
struct SafetyEvent {
  double t = 0.0;                    ///< [s] time of the event (the pipeline's clock)
  FaultCause cause = FaultCause::None;
  SafetyState from = SafetyState::Nominal;
  SafetyState to = SafetyState::Nominal;
  std::string detail;                ///< one line
};

/// What the haptic tick is allowed to do.
struct SafetyDecision {
  SafetyState state = SafetyState::Nominal;
  bool allow_target_motion = true;   ///< the virtual surgeon may move towards the target
  bool allow_constraint = true;      ///< the constraint force may be computed and applied
  double speed_scale = 1.0;          ///< multiplies the surgeon's stride
};

class SafetySupervisor {
 public:
  explicit SafetySupervisor(const SupervisorConfig& config = {});

  /// Starts supervising at time t0 (clears the state and the log).
  void reset(double t0);

  /// A camera frame was delivered (capture time, delivery time) and registered: `ok` false for a
  /// failed or implausible registration (with its cause and a one-line reason).
  void on_frame(double t_capture, double t_delivered, bool ok, FaultCause cause = FaultCause::None,
                const std::string& reason = {});

  /// Decides the tick at time t. `finite_inputs` false when anything the tick read is non-finite;
  /// `clearance` is the estimated tool clearance (d_min; +inf when not available); `error_bound` the
  /// online bound m(t) [m] (0 when not computed), checked against max_error_bound.
  SafetyDecision on_tick(double t, bool finite_inputs, double clearance, double error_bound = 0.0);

  [[nodiscard]] SafetyState state() const { return state_; }
  [[nodiscard]] const std::vector<SafetyEvent>& events() const { return events_; }
  [[nodiscard]] const SupervisorConfig& config() const { return config_; }
  /// Time since the last good model (capture time of the newest good frame) [s].
  [[nodiscard]] double model_age(double t) const;

 private:
  void transition(double t, SafetyState to, FaultCause cause, const std::string& detail);

  SupervisorConfig config_;
  SafetyState state_ = SafetyState::Nominal;
  FaultCause active_cause_ = FaultCause::None;
  double t0_ = 0.0;
  double last_good_capture_ = -std::numeric_limits<double>::infinity();
  double last_frame_capture_ = -std::numeric_limits<double>::infinity();
  double hold_since_ = 0.0;
  double retreat_since_ = 0.0;
  bool any_good_frame_ = false;
  bool last_frame_failed_ = false;
  FaultCause last_failure_cause_ = FaultCause::None;
  std::string last_failure_reason_;
  int good_frames_in_row_ = 0;
  bool nonfinite_active_ = false;
  std::vector<SafetyEvent> events_;
};

}  // namespace frdac::pipeline
