// Unit tests of the safety supervisor: each reaction, its timing and its recovery.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "frdac/pipeline/supervisor.hpp"

using namespace frdac::pipeline;

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Feeds good frames every 0.1 s captured 0.06 s before delivery, ticking at 1 kHz until t_end.
/// Returns the capture time of the last frame fed.
double run_good(SafetySupervisor& s, double t_from, double t_end, SafetyDecision* last = nullptr) {
  double last_capture = -1.0;
  for (int k = 0; t_from + 0.001 * k < t_end; ++k) {
    const double t = t_from + 0.001 * k;
    if (k % 100 == 0) {
      s.on_frame(t - 0.06, t, true);
      last_capture = t - 0.06;
    }
    auto d = s.on_tick(t, true, 0.02);
    if (last) *last = d;
  }
  return last_capture;
}
}  // namespace

TEST(Supervisor, NoMotionBeforeTheFirstModelThenStopWhenMissing) {
  SafetySupervisor s;
  s.reset(0.0);
  auto d = s.on_tick(0.1, true, kInf);
  EXPECT_FALSE(d.allow_target_motion);
  EXPECT_FALSE(d.allow_constraint);
  d = s.on_tick(1.5, true, kInf);  // > missing_frame_s
  EXPECT_EQ(d.state, SafetyState::Stopped);
  ASSERT_FALSE(s.events().empty());
  EXPECT_EQ(s.events().back().cause, FaultCause::MissingCamera);
}

TEST(Supervisor, NominalWithFreshGoodFrames) {
  SafetySupervisor s;
  s.reset(0.0);
  SafetyDecision d;
  run_good(s, 0.0, 2.0, &d);
  EXPECT_EQ(d.state, SafetyState::Nominal);
  EXPECT_TRUE(d.allow_target_motion);
  EXPECT_DOUBLE_EQ(d.speed_scale, 1.0);
  EXPECT_TRUE(s.events().empty());
}

TEST(Supervisor, StaleCameraHoldsThenStopsThenResumes) {
  SupervisorConfig cfg;
  SafetySupervisor s(cfg);
  s.reset(0.0);
  const double last_capture = run_good(s, 0.0, 1.0);
  // Frames stop (last capture 0.84). Stale after capture + 0.35 s.
  SafetyDecision d;
  double t_hold = -1, t_stop = -1;
  for (double t = 1.0; t < 3.0; t += 0.001) {
    d = s.on_tick(t, true, 0.02);
    if (d.state == SafetyState::Holding && t_hold < 0) t_hold = t;
    if (d.state == SafetyState::Stopped && t_stop < 0) t_stop = t;
  }
  ASSERT_GT(t_hold, 0);
  ASSERT_GT(t_stop, 0);
  EXPECT_NEAR(t_hold, last_capture + cfg.stale_frame_s, 0.003);
  EXPECT_NEAR(t_stop - t_hold, cfg.hold_max_s, 0.003);
  EXPECT_EQ(d.state, SafetyState::Stopped);
  EXPECT_FALSE(d.allow_target_motion);
  EXPECT_FALSE(d.allow_constraint);
  // While holding: reduced speed, constraint still on.
  SafetySupervisor h(cfg);
  h.reset(0.0);
  const double lc = run_good(h, 0.0, 1.0);
  const auto dh = h.on_tick(lc + cfg.stale_frame_s + 0.01, true, 0.02);
  EXPECT_EQ(dh.state, SafetyState::Holding);
  EXPECT_TRUE(dh.allow_constraint);
  EXPECT_DOUBLE_EQ(dh.speed_scale, cfg.hold_speed_scale);
  // Frames come back: resume after resume_good_frames good frames.
  run_good(s, 3.0, 3.5, &d);
  EXPECT_EQ(d.state, SafetyState::Nominal);
  bool saw_stale = false;
  for (const auto& e : s.events()) saw_stale |= e.cause == FaultCause::StaleCamera;
  EXPECT_TRUE(saw_stale);
}

TEST(Supervisor, FailedRegistrationHoldsLastGoodModelThenStops) {
  SupervisorConfig cfg;
  SafetySupervisor s(cfg);
  s.reset(0.0);
  run_good(s, 0.0, 1.0);
  s.on_frame(0.96, 1.02, false, FaultCause::RegistrationFailed, "no consensus");
  auto d = s.on_tick(1.021, true, 0.02);
  EXPECT_EQ(d.state, SafetyState::Holding);
  EXPECT_EQ(s.events().back().cause, FaultCause::RegistrationFailed);
  EXPECT_EQ(s.events().back().detail, "no consensus");
  for (double t = 1.021; t < 1.021 + cfg.hold_max_s + 0.01; t += 0.001) d = s.on_tick(t, true, 0.02);
  EXPECT_EQ(d.state, SafetyState::Stopped);
}

TEST(Supervisor, ImplausibleRegistrationIsAFailure) {
  SafetySupervisor s;
  s.reset(0.0);
  run_good(s, 0.0, 1.0);
  s.on_frame(0.96, 1.02, false, FaultCause::RegistrationImplausible, "scale 2.0");
  const auto d = s.on_tick(1.021, true, 0.02);
  EXPECT_EQ(d.state, SafetyState::Holding);
  EXPECT_EQ(s.events().back().cause, FaultCause::RegistrationImplausible);
}

TEST(Supervisor, NonFiniteInputGivesAZeroOutputTickAndIsLoggedOnce) {
  SafetySupervisor s;
  s.reset(0.0);
  run_good(s, 0.0, 1.0);
  for (int k = 0; k < 10; ++k) {
    const auto d = s.on_tick(1.0 + 0.001 * k, false, 0.02);
    EXPECT_FALSE(d.allow_target_motion);
    EXPECT_FALSE(d.allow_constraint);
  }
  int n = 0;
  for (const auto& e : s.events()) n += e.cause == FaultCause::NonFiniteInput;
  EXPECT_EQ(n, 1);
  EXPECT_TRUE(s.on_tick(1.02, true, 0.02).allow_target_motion);
}

TEST(Supervisor, BreachRetreatsThenStops) {
  SupervisorConfig cfg;
  SafetySupervisor s(cfg);
  s.reset(0.0);
  run_good(s, 0.0, 1.0);
  auto d = s.on_tick(1.0, true, -0.001);
  EXPECT_EQ(d.state, SafetyState::Retreat);
  EXPECT_FALSE(d.allow_target_motion);
  EXPECT_TRUE(d.allow_constraint);
  EXPECT_EQ(s.events().back().cause, FaultCause::ForbiddenRegionEntered);
  // Clearance restored: back to nominal.
  d = s.on_tick(1.01, true, 0.001);
  EXPECT_EQ(d.state, SafetyState::Nominal);
  // Persisting breach: stop after breach_max_s.
  for (double t = 1.1; t < 1.1 + cfg.breach_max_s + 0.01; t += 0.001) {
    if (std::fmod(t, 0.1) < 0.001) s.on_frame(t - 0.06, t, true);
    d = s.on_tick(t, true, -0.002);
  }
  EXPECT_EQ(d.state, SafetyState::Stopped);
}

TEST(Supervisor, StopIsLatchedWithoutAutoResume) {
  SupervisorConfig cfg;
  cfg.auto_resume = false;
  SafetySupervisor s(cfg);
  s.reset(0.0);
  EXPECT_EQ(s.on_tick(2.0, true, kInf).state, SafetyState::Stopped);
  SafetyDecision d;
  run_good(s, 2.0, 3.0, &d);
  EXPECT_EQ(d.state, SafetyState::Stopped);
  s.reset(3.0);
  run_good(s, 3.0, 3.5, &d);
  EXPECT_EQ(d.state, SafetyState::Nominal);
}

TEST(Supervisor, AnExplodingErrorBoundHoldsThenStopsThenResumes) {
  SupervisorConfig c;
  c.max_error_bound = 0.015;
  SafetySupervisor s(c);
  s.reset(0.0);
  double t = 0.0;
  auto feed = [&](double until, double bound) {
    SafetyDecision d;
    for (; t < until; t += 0.001) {
      if (std::fmod(t + 1e-9, 0.1) < 0.001) s.on_frame(t - 0.06, t, true);
      d = s.on_tick(t, true, 0.02, bound);
    }
    return d;
  };
  EXPECT_EQ(feed(0.5, 0.004).state, SafetyState::Nominal);
  // Registration lost or calibration poor: the bound exceeds its maximum -> hold ...
  auto d = feed(0.6, 0.030);
  EXPECT_EQ(d.state, SafetyState::Holding);
  EXPECT_LT(d.speed_scale, 1.0);
  ASSERT_FALSE(s.events().empty());
  EXPECT_EQ(s.events().back().cause, FaultCause::ErrorBoundExceeded);
  EXPECT_NE(s.events().back().detail.find("error bound 30.0 mm > max 15.0 mm"), std::string::npos);
  EXPECT_STREQ(to_string(FaultCause::ErrorBoundExceeded), "error_bound_exceeded");
  // ... then stop once it has held for hold_max_s (1 s): no motion, no force.
  d = feed(1.7, 0.030);
  EXPECT_EQ(d.state, SafetyState::Stopped);
  EXPECT_FALSE(d.allow_target_motion);
  EXPECT_FALSE(d.allow_constraint);
  // A NaN bound is exceeded too (never taken as fine).
  SafetySupervisor n(c);
  n.reset(0.0);
  n.on_frame(0.0, 0.06, true);
  EXPECT_EQ(n.on_tick(0.07, true, 0.02, std::numeric_limits<double>::quiet_NaN()).state, SafetyState::Holding);
  // Good frames and a small bound again: it resumes.
  EXPECT_EQ(feed(2.5, 0.004).state, SafetyState::Nominal);
  // 0 = not checked.
  SafetySupervisor off;
  off.reset(0.0);
  off.on_frame(0.0, 0.06, true);
  EXPECT_EQ(off.on_tick(0.07, true, 0.02, 1.0).state, SafetyState::Nominal);
}
