#include "frdac/pipeline/supervisor.hpp"

#include <cmath>
#include <fmt/format.h>

namespace frdac::pipeline {

const char* to_string(SafetyState s) {
  switch (s) {
    case SafetyState::Nominal: return "nominal";
    case SafetyState::Holding: return "holding";
    case SafetyState::Retreat: return "retreat";
    case SafetyState::Stopped: return "stopped";
  }
  return "?";
}

const char* to_string(FaultCause c) {
  switch (c) {
    case FaultCause::None: return "none";
    case FaultCause::MissingCamera: return "missing_camera";
    case FaultCause::StaleCamera: return "stale_camera";
    case FaultCause::RegistrationFailed: return "registration_failed";
    case FaultCause::RegistrationImplausible: return "registration_implausible";
    case FaultCause::NonFiniteInput: return "non_finite_input";
    case FaultCause::ForbiddenRegionEntered: return "forbidden_region_entered";
    case FaultCause::ErrorBoundExceeded: return "error_bound_exceeded";
  }
  return "?";
}

namespace {
constexpr std::size_t kMaxEvents = 4096;  // bounded log; the count of dropped events is in the last one
}

SafetySupervisor::SafetySupervisor(const SupervisorConfig& config) : config_(config) { reset(0.0); }

void SafetySupervisor::reset(double t0) {
  state_ = SafetyState::Nominal;
  active_cause_ = FaultCause::None;
  t0_ = t0;
  last_good_capture_ = -std::numeric_limits<double>::infinity();
  last_frame_capture_ = -std::numeric_limits<double>::infinity();
  hold_since_ = retreat_since_ = t0;
  any_good_frame_ = false;
  last_frame_failed_ = false;
  last_failure_cause_ = FaultCause::None;
  last_failure_reason_.clear();
  good_frames_in_row_ = 0;
  nonfinite_active_ = false;
  events_.clear();
  events_.reserve(256);
}

double SafetySupervisor::model_age(double t) const { return t - last_good_capture_; }

void SafetySupervisor::on_frame(double t_capture, double /*t_delivered*/, bool ok, FaultCause cause,
                                const std::string& reason) {
  last_frame_capture_ = t_capture;
  if (ok) {
    last_good_capture_ = t_capture;
    any_good_frame_ = true;
    last_frame_failed_ = false;
    ++good_frames_in_row_;
  } else {
    last_frame_failed_ = true;
    last_failure_cause_ = cause == FaultCause::None ? FaultCause::RegistrationFailed : cause;
    last_failure_reason_ = reason;
    good_frames_in_row_ = 0;
  }
}

void SafetySupervisor::transition(double t, SafetyState to, FaultCause cause, const std::string& detail) {
  if (events_.size() < kMaxEvents) events_.push_back({t, cause, state_, to, detail});
  if (to == SafetyState::Holding && state_ != SafetyState::Holding) hold_since_ = t;
  if (to == SafetyState::Retreat && state_ != SafetyState::Retreat) retreat_since_ = t;
  state_ = to;
  active_cause_ = cause;
}

SafetyDecision SafetySupervisor::on_tick(double t, bool finite_inputs, double clearance, double error_bound) {
  if (!config_.enabled) {
    if (!any_good_frame_ || !finite_inputs) return {SafetyState::Nominal, false, false, 0.0};
    return {SafetyState::Nominal, true, true, 1.0};
  }
  // 1. Latched stop: only good data resumes it (and only with auto_resume).
  if (state_ == SafetyState::Stopped) {
    const bool fresh = any_good_frame_ && !last_frame_failed_ && model_age(t) <= config_.stale_frame_s;
    const bool bound_ok = !(config_.max_error_bound > 0.0) || error_bound <= config_.max_error_bound;
    if (config_.auto_resume && fresh && good_frames_in_row_ >= config_.resume_good_frames &&
        finite_inputs && !(clearance < config_.breach_clearance) && bound_ok) {
      transition(t, SafetyState::Nominal, FaultCause::None,
                 fmt::format("resumed after {} good frames", good_frames_in_row_));
    } else {
      return {SafetyState::Stopped, false, false, 0.0};
    }
  }

  // 2. Model availability and freshness.
  FaultCause data_fault = FaultCause::None;
  std::string detail;
  if (!any_good_frame_) {
    if (t - t0_ > config_.missing_frame_s) {
      transition(t, SafetyState::Stopped, FaultCause::MissingCamera,
                 fmt::format("no usable camera frame {:.3f} s after start", t - t0_));
      good_frames_in_row_ = 0;
      return {SafetyState::Stopped, false, false, 0.0};
    }
    // Start-up: no model yet, nothing may move.
    return {state_, false, false, 0.0};
  }
  if (last_frame_failed_) {
    data_fault = last_failure_cause_;
    detail = last_failure_reason_.empty() ? "registration failed" : last_failure_reason_;
  } else if (model_age(t) > config_.stale_frame_s) {
    data_fault = FaultCause::StaleCamera;
    detail = fmt::format("newest good frame is {:.3f} s old", model_age(t));
  } else if (config_.max_error_bound > 0.0 && !(error_bound <= config_.max_error_bound)) {
    data_fault = FaultCause::ErrorBoundExceeded;
    detail = fmt::format("error bound {:.1f} mm > max {:.1f} mm", error_bound * 1e3, config_.max_error_bound * 1e3);
  }

  if (data_fault != FaultCause::None) {
    if (state_ != SafetyState::Holding && state_ != SafetyState::Retreat)
      transition(t, SafetyState::Holding, data_fault, detail);
    if (t - hold_since_ > config_.hold_max_s) {
      transition(t, SafetyState::Stopped, data_fault,
                 fmt::format("held the last good model for {:.3f} s: {}", t - hold_since_, detail));
      good_frames_in_row_ = 0;
      return {SafetyState::Stopped, false, false, 0.0};
    }
  } else if (state_ == SafetyState::Holding) {
    transition(t, SafetyState::Nominal, FaultCause::None, "fresh good model");
  }

  // 3. Non-finite inputs: this tick does nothing (zero force, zero step).
  if (!finite_inputs) {
    if (!nonfinite_active_) {
      nonfinite_active_ = true;
      if (events_.size() < kMaxEvents)
        events_.push_back({t, FaultCause::NonFiniteInput, state_, state_, "non-finite input: zero force, zero step"});
    }
    return {state_, false, false, 0.0};
  }
  nonfinite_active_ = false;

  // 4. Breach of the forbidden region itself (estimated clearance below the breach level).
  if (clearance < config_.breach_clearance) {
    if (state_ != SafetyState::Retreat)
      transition(t, SafetyState::Retreat, FaultCause::ForbiddenRegionEntered,
                 fmt::format("estimated clearance {:.2f} mm", clearance * 1e3));
    if (t - retreat_since_ > config_.breach_max_s) {
      transition(t, SafetyState::Stopped, FaultCause::ForbiddenRegionEntered,
                 fmt::format("still inside after {:.3f} s of retreat", t - retreat_since_));
      good_frames_in_row_ = 0;
      return {SafetyState::Stopped, false, false, 0.0};
    }
    return {SafetyState::Retreat, false, true, 1.0};
  }
  if (state_ == SafetyState::Retreat)
    transition(t, data_fault == FaultCause::None ? SafetyState::Nominal : SafetyState::Holding, FaultCause::None,
               "clearance restored");

  if (state_ == SafetyState::Holding) return {SafetyState::Holding, true, true, config_.hold_speed_scale};
  return {SafetyState::Nominal, true, true, 1.0};
}

}  // namespace frdac::pipeline
