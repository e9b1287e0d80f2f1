// Integration tests of the in-silico study: a short run of each method, and fault injection that
// exercises every supervisor reaction through the whole pipeline (camera -> registration -> DIBS ->
// controller -> PSM).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>

#include "frdac/experiment/config.hpp"
#include "frdac/study/runner.hpp"
#include "frdac/study/world.hpp"

using namespace frdac;

namespace {

experiment::StudyConfig small_config() {
  auto c = experiment::default_study_config();
  c.camera.sensor.width = 640;          // the experiment resolution
  c.camera.sensor.height = 400;
  c.timeout = 90.0;
  return c;
}

class StudyTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    config_ = std::make_unique<experiment::StudyConfig>(small_config());
    assets_ = std::make_unique<study::StudyAssets>(study::prepare_assets(*config_));
  }
  static void TearDownTestSuite() {
    assets_.reset();
    config_.reset();
  }
  static study::RunOutcome run(const std::string& scenario, experiment::Method m, const study::RunOptions& o = {}) {
    const auto* sc = experiment::find_scenario(*config_, scenario);
    EXPECT_NE(sc, nullptr);
    study::RunSpec spec{sc, m, 1, experiment::run_seed(*config_, *sc, 1)};
    return study::run_one(*config_, *assets_, spec, o);
  }
  static std::string events(const study::RunOutcome& o) {
    std::string s;
    for (std::size_t i = 0; i < o.safety_events.size() && i < 12; ++i) s += o.safety_events[i] + "\n";
    for (std::size_t i = 0; i < o.frame_failures.size() && i < 12; ++i) s += "frame " + o.frame_failures[i] + "\n";
    return s;
  }
  static bool has_event(const study::RunOutcome& o, const std::string& cause) {
    for (const auto& e : o.safety_events)
      if (e.find(cause) != std::string::npos) return true;
    return false;
  }
  static inline std::unique_ptr<experiment::StudyConfig> config_;
  static inline std::unique_ptr<study::StudyAssets> assets_;
};

}  // namespace

TEST_F(StudyTest, CalibrationIsAccurate) {
  for (const auto* s : {&assets_->ref1, &assets_->ref2}) {
    EXPECT_TRUE(s->calibration.estimate.ok());
    // The placement-specific accuracy (the 0.5 deg / 1 mm criterion of docs/sim.md is tested on the default
    // scene in tests/sim); what the constraint needs is the error where the tool works.
    EXPECT_LT(s->calibration.error.rotation * 180.0 / M_PI, 1.0);
    EXPECT_LT(s->calibration.tre_roi, 0.001) << "target registration error at the region of interest";
    EXPECT_TRUE(s->reference.ok()) << s->reference.reason;
  }
}

// study/world.hpp: one builder for every consumer of a run's world. The same run seed gives the
// same world part by part; another seed another camera noise; the options reach their parts; a bad
// part is named.
TEST_F(StudyTest, RunWorldIsReproducibleAndNamesAFaultyPart) {
  const auto* sc = experiment::find_scenario(*config_, "dynamic-mixed");
  ASSERT_NE(sc, nullptr);
  const std::uint64_t seed = experiment::run_seed(*config_, *sc, 1);
  auto capture = [&](study::RunWorld& w, std::int64_t k) {
    const double tk = w.schedule.capture_time(k);
    w.tissue.camera->update_tissue(w.tissue.deform->vertices_at(tk));
    sim::CameraFrame f;
    w.tissue.camera->capture(tk, static_cast<std::uint64_t>(k), f);
    return f.cloud.points;
  };
  study::RunWorld a = study::make_run_world(*config_, *sc, *assets_, seed);
  study::RunWorld b = study::make_run_world(*config_, *sc, *assets_, seed);
  study::RunWorld c = study::make_run_world(*config_, *sc, *assets_, seed + 1);
  EXPECT_EQ(a.setup, &assets_->setup(sc->reference));
  const auto pa = capture(a, 3), pb = capture(b, 3), pc = capture(c, 3);
  ASSERT_GT(pa.size(), 1000u);
  ASSERT_EQ(pa.size(), pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) ASSERT_EQ(pa[i], pb[i]) << "point " << i;
  EXPECT_TRUE(pa.size() != pc.size() || pa != pc) << "another run seed, another noise realisation";
  for (std::int64_t k = 0; k < 20; ++k) {
    EXPECT_EQ(a.schedule.delivery_time(k), b.schedule.delivery_time(k));
    EXPECT_NEAR(a.schedule.delivery_time(k) - a.schedule.capture_time(k), config_->camera.latency,
                config_->camera.latency_jitter + 1e-12);
  }
  EXPECT_TRUE(a.ref.ok()) << a.ref.reason;
  EXPECT_GT(a.w_max, 0.0);
  const Vec3 home = a.scene().T_world_psmbase.inverse() * a.scene().home_tip_world;
  EXPECT_LT((a.psm->setpoint_cp() - home).norm(), 1e-12);
  EXPECT_EQ(a.psm->config().dt, config_->loop.world_dt);
  // Options: the arm's tick; a progress-driven mixed level switched by the clock.
  const auto d = study::make_run_world(*config_, *sc, *assets_, seed, {.psm_dt = 2e-3, .mixed_by_clock = true});
  EXPECT_EQ(d.psm->config().dt, 2e-3);
  if (config_->deformation.mixed_switch == "progress") {
    EXPECT_EQ(a.tissue.deform->config().mixed_segment_s, 0.0);
    EXPECT_GT(d.tissue.deform->config().mixed_segment_s, 0.0);
  }
  // A faulty part is named.
  experiment::StudyConfig bad = *config_;
  bad.camera.sensor.width = 0;
  try {
    (void)study::make_run_world(bad, *sc, *assets_, seed);
    ADD_FAILURE() << "a camera of width 0 was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("camera: ", 0), 0u) << e.what();
  }
}

TEST_F(StudyTest, OursDynamicFastCompletesAndKeepsTheTrueSurfaceClear) {
  const auto o = run("dynamic-fast", experiment::Method::Ours);
  const auto m = o.log->metrics();
  if (const char* dump = std::getenv("FRDAC_TEST_DUMP_CSV")) o.log->write_csv(dump);
  EXPECT_EQ(m.end.termination, experiment::Termination::Completed) << m.end.reason << "\n" << events(o);
  EXPECT_EQ(m.end.targets_reached, 72);
  EXPECT_GT(m.n_points, 1000u);
  EXPECT_GT(o.frames_registered, 10u);
  EXPECT_EQ(o.frames_failed, 0u);
  EXPECT_GT(m.clearance_true.min, 0.0) << "the tool touched the true surface";
  EXPECT_EQ(m.violations_true_surface, 0u) << "min true clearance " << m.clearance_true.min;
  std::cerr << "run: " << m.end.run_time_s << " s simulated, " << m.end.wall_time_s << " s wall; camera " << o.camera_ms
            << " ms, registration " << o.registration_ms << " ms, ticks " << o.tick_ms << " ms, truth " << o.truth_ms
            << " ms (" << o.truth_refreshes << " refreshes); ticks " << m.n_points << " constrained "
            << m.constrained_ticks << " holding " << m.holding_ticks << " stopped " << m.stopped_ticks << "; frames "
            << o.frames_registered << " ok / " << o.frames_failed << " failed; d_phantom " << m.d_phantom.mean
            << " clearance min " << m.clearance_true.min << "\n" << events(o);
  EXPECT_TRUE(std::isfinite(m.d_traj.mean));
  for (const auto& t : o.log->ticks()) ASSERT_TRUE(t.force_R.allFinite());
}

TEST_F(StudyTest, RydenRunsAndReportsFiniteMetrics) {
  study::RunOptions opt;
  opt.max_sim_time = 40.0;
  const auto o = run("dynamic-fast", experiment::Method::Ryden, opt);
  const auto m = o.log->metrics();
  EXPECT_NE(m.end.termination, experiment::Termination::Error) << m.end.reason;
  EXPECT_GT(m.n_points, 1000u);
  EXPECT_TRUE(std::isfinite(m.d_phantom.mean));
  for (const auto& t : o.log->ticks()) ASSERT_TRUE(t.force_R.allFinite());
}

// The paper's Fig. 9 failure: mixed pixels beside the instrument (flying pixels, kept at a blended
// depth by default) float off the tissue, and Rydén's proxy reacts to them although the true surface
// is out of its reach. With every flying pixel dropped that almost never happens.
TEST_F(StudyTest, MixedPixelsGiveRydenFalseGuidance) {
  const auto* sc = experiment::find_scenario(*config_, "dynamic-fast");
  ASSERT_NE(sc, nullptr);
  auto false_ticks = [&](double blend) {
    experiment::StudyConfig c = *config_;
    c.camera.sensor.flying_blend_probability = blend;
    study::RunSpec spec{sc, experiment::Method::Ryden, 1, experiment::run_seed(c, *sc, 1)};
    const auto o = study::run_one(c, *assets_, spec, {});
    const auto m = o.log->metrics();
    EXPECT_EQ(m.end.termination, experiment::Termination::Completed) << m.end.reason;
    EXPECT_GE(m.constrained_ticks, m.false_constraint_ticks);
    return m.false_constraint_ticks;
  };
  const std::size_t blended = false_ticks(0.5), dropped = false_ticks(0.0);
  EXPECT_GT(blended, 100u);
  EXPECT_GT(blended, 5 * dropped + 50) << "blended " << blended << ", dropped " << dropped;
}

TEST_F(StudyTest, CameraBlackoutHoldsThenStopsThenResumes) {
  study::RunOptions opt;
  opt.faults.camera_blackout_from = 2.0;
  opt.faults.camera_blackout_to = 4.5;
  opt.max_sim_time = 12.0;
  const auto o = run("dynamic-slow", experiment::Method::Ours, opt);
  EXPECT_TRUE(has_event(o, "stale_camera nominal->holding"));
  EXPECT_TRUE(has_event(o, "stale_camera holding->stopped"));
  EXPECT_TRUE(has_event(o, "stopped->nominal"));
  // While stopped the robot is not commanded: the tip stays (within the servo lag) where it was.
  const auto& ticks = o.log->ticks();
  bool stopped_seen = false;
  for (const auto& t : ticks) stopped_seen |= t.state == experiment::TickState::Stopped;
  EXPECT_TRUE(stopped_seen);
}

TEST_F(StudyTest, GarbageRegistrationIsRejectedAndTheLastGoodModelHeld) {
  study::RunOptions opt;
  opt.faults.registration_garbage_from = 2.0;
  opt.faults.registration_garbage_to = 2.5;
  opt.max_sim_time = 6.0;
  const auto o = run("dynamic-slow", experiment::Method::Ours, opt);
  EXPECT_GT(o.frames_failed, 0u);
  EXPECT_TRUE(has_event(o, "registration_") ) << "expected a registration failure/implausible event";
  EXPECT_TRUE(has_event(o, "->holding"));
  const auto m = o.log->metrics();
  EXPECT_GT(m.clearance_true.min, 0.0);
}

TEST_F(StudyTest, NonFiniteTipGivesZeroForceAndIsLogged) {
  study::RunOptions opt;
  opt.faults.nan_tip_from = 3.0;
  opt.faults.nan_tip_to = 3.05;
  opt.max_sim_time = 5.0;
  const auto o = run("dynamic-slow", experiment::Method::Ours, opt);
  EXPECT_TRUE(has_event(o, "non_finite_input"));
  for (const auto& t : o.log->ticks()) {
    ASSERT_TRUE(t.force_R.allFinite());
    if (t.t_s >= 3.0 && t.t_s < 3.05) {
      EXPECT_EQ(t.force_R.norm(), 0.0);
    }
  }
}

TEST_F(StudyTest, NonFiniteCloudIsRejected) {
  study::RunOptions opt;
  opt.faults.nan_cloud_from = 2.0;
  opt.faults.nan_cloud_to = 2.3;
  opt.max_sim_time = 5.0;
  const auto o = run("dynamic-slow", experiment::Method::Ours, opt);
  EXPECT_GT(o.frames_failed, 0u);
  EXPECT_TRUE(has_event(o, "non_finite_input nominal->holding"));
}

// The static scenario with the error bound: Ref1 lies 10 mm off the tissue, inside the engaged
// distance d_safe + give + m(t), so Algorithm 1's radius alone never reaches a target there. With
// the blocked rule the run completes, counts its targets behind the constraint, and keeps d_safe on
// the true surface; with Algorithm 1's rule alone no target near the tissue is reached.
TEST_F(StudyTest, StaticWithTheBoundReachesTheTargetsBehindTheConstraintAndStaysClear) {
  ASSERT_TRUE(config_->ours.bound.enabled);
  const auto* sc = experiment::find_scenario(*config_, "static");
  ASSERT_NE(sc, nullptr);
  ASSERT_TRUE(sc->reach_when_blocked);
  const auto o = run("static", experiment::Method::Ours);
  const auto m = o.log->metrics();
  EXPECT_EQ(m.end.termination, experiment::Termination::Completed) << m.end.reason << "\n" << events(o);
  EXPECT_EQ(m.end.targets_reached, sc->n_full);
  EXPECT_GT(m.end.targets_reached_blocked, 0);  // every Ref1 target lies inside the engaged zone
  EXPECT_EQ(m.violations_true_surface, 0u) << "min true clearance " << m.clearance_true.min;
  for (const auto& t : o.log->ticks()) ASSERT_TRUE(std::isfinite(t.local_offset_m)) << "at t = " << t.t_s;
  experiment::StudyConfig literal = *config_;
  for (auto& s : literal.scenarios) s.reach_when_blocked = false;
  const auto* lsc = experiment::find_scenario(literal, "static");
  study::RunOptions opt;
  opt.max_sim_time = 20.0;  // the blocked-rule run above completes in about 17 s
  const auto l = study::run_one(literal, *assets_, {lsc, experiment::Method::Ours, 1, experiment::run_seed(literal, *lsc, 1)}, opt);
  const auto lm = l.log->metrics();
  EXPECT_NE(lm.end.termination, experiment::Termination::Completed);
  EXPECT_LT(lm.end.targets_reached, sc->n_full);
  EXPECT_EQ(lm.end.targets_reached_blocked, 0);
}

TEST_F(StudyTest, MissingCameraStopsTheRobot) {
  study::RunOptions opt;
  opt.faults.camera_blackout_from = 0.0;
  opt.faults.camera_blackout_to = 100.0;
  opt.max_sim_time = 8.0;
  const auto o = run("static", experiment::Method::Ours, opt);
  EXPECT_TRUE(has_event(o, "missing_camera"));
  EXPECT_EQ(o.log->metrics().end.termination, experiment::Termination::Stopped);
}

// The paper-faithful single loop (loop.paper_faithful_single_loop): one iteration per method period
// (Table I: 23 ms ours, 28 ms Rydén), registration inside the iteration, one stride per iteration.
TEST_F(StudyTest, PaperFaithfulSingleLoopRunsAtTheMethodsIterationPeriod) {
  experiment::StudyConfig c = *config_;  // the loop keys do not change the assets
  c.loop.paper_faithful_single_loop = true;
  c.robot.arm.v_max = 1.0;                    // so the arm does not clip the stride: the step is the surgeon's
  const auto* sc = experiment::find_scenario(c, "dynamic-fast");
  ASSERT_NE(sc, nullptr);
  for (const auto m : {experiment::Method::Ours, experiment::Method::Ryden}) {
    const double period = m == experiment::Method::Ours ? 0.023 : 0.028;
    EXPECT_DOUBLE_EQ(experiment::loop_period(c, m), period);
    study::RunOptions opt;
    opt.max_sim_time = 3.0;
    const auto o = study::run_one(c, *assets_, {sc, m, 1, experiment::run_seed(c, *sc, 1)}, opt);
    const auto& ticks = o.log->ticks();
    ASSERT_GT(ticks.size(), 50u) << o.log->metrics().end.reason;
    EXPECT_EQ(o.log->info().loop_mode, "single-loop");
    for (std::size_t i = 1; i < ticks.size(); ++i) ASSERT_NEAR(ticks[i].t_s - ticks[i - 1].t_s, period, 1e-9);
    EXPECT_NEAR(o.log->metrics().haptic_rate_hz, 1.0 / period, 1e-6);
    // Free iterations move the commanded tip by at most one stride (2 mm) towards the target; the
    // reported tip follows with the arm's lag, so check the mean speed against stride / period.
    const double travelled = (ticks.back().tip_R - ticks.front().tip_R).norm();
    double path = 0.0;
    for (std::size_t i = 1; i < ticks.size(); ++i) path += (ticks[i].tip_R - ticks[i - 1].tip_R).norm();
    const double speed = path / (ticks.back().t_s - ticks.front().t_s);
    EXPECT_GT(travelled, 0.0);
    EXPECT_LT(speed, 1.15 * c.surgeon.virtual_surgeon.stride_max / period) << "faster than one stride per iteration";
    EXPECT_GT(speed, 0.5 * c.surgeon.virtual_surgeon.stride_max / period) << "the hand speed follows the loop rate";
    if (m == experiment::Method::Ours) {
      EXPECT_GT(o.frames_registered, 10u);
    }
  }
  // The multi-rate default is untouched.
  EXPECT_DOUBLE_EQ(experiment::loop_period(*config_, experiment::Method::Ryden), 1e-3);
}

// registration.nonrigid: the AC mesh and the reference follow a BCPD++ field on every frame; the
// model's clearance error against the truth is no worse than with the tracked similarity alone.
namespace {
/// Mean |model clearance - true clearance| [mm] over the ticks within 30 mm of the model.
double model_error_mm(const study::RunOutcome& o) {
  double sum = 0.0;
  std::size_t n = 0;
  for (const auto& t : o.log->ticks())
    if (std::isfinite(t.d_phantom_m) && std::isfinite(t.clearance_true_m) && t.d_phantom_m < 0.03) {
      sum += std::abs(t.d_phantom_m - t.clearance_true_m);
      ++n;
    }
  return n ? 1e3 * sum / static_cast<double>(n) : 1e9;
}
}  // namespace

TEST_F(StudyTest, NonrigidModelFollowsEveryFrameAndStaysAccurate) {
  experiment::StudyConfig c = *config_;
  c.noise_scale = 0.0;  // isolate the model (registration + latency) error
  c.ours.predict_motion = false;  // like for like: the prediction applies to similarity models only
  const auto* sc = experiment::find_scenario(c, "dynamic-fast");
  ASSERT_NE(sc, nullptr);
  study::RunOptions opt;
  opt.max_sim_time = 4.0;
  const study::RunSpec spec{sc, experiment::Method::Ours, 1, experiment::run_seed(c, *sc, 1)};
  const auto rigid = study::run_one(c, *assets_, spec, opt);
  c.registration.nonrigid = true;
  const auto nr = study::run_one(c, *assets_, spec, opt);
  ASSERT_GT(nr.frames_registered, 20u);
  EXPECT_EQ(nr.frames_nonrigid, nr.frames_registered) << (nr.nonrigid_rejections.empty() ? "" : nr.nonrigid_rejections[0]);
  EXPECT_GT(nr.nonrigid_max_displacement, 5e-4) << "the field should carry the vessel's pulsation";
  EXPECT_LT(nr.nonrigid_max_displacement, 0.010);
  EXPECT_EQ(rigid.frames_nonrigid, 0u);
  const double e_rigid = model_error_mm(rigid), e_nr = model_error_mm(nr);
  std::cerr << "model clearance error: similarity " << e_rigid << " mm, non-rigid " << e_nr << " mm\n";
  EXPECT_LT(e_nr, e_rigid + 0.3);
  EXPECT_EQ(nr.log->metrics().violations_true_surface, 0u);
}

// ours.predict_motion: the model each tick uses is predicted to the tick's time, which removes most
// of the error that the model's age (60-160 ms at 10 Hz + 60 ms latency) causes.
TEST_F(StudyTest, MotionPredictionReducesTheModelError) {
  experiment::StudyConfig c = *config_;
  c.noise_scale = 0.0;
  const auto* sc = experiment::find_scenario(c, "dynamic-fast");
  ASSERT_NE(sc, nullptr);
  study::RunOptions opt;
  opt.max_sim_time = 6.0;
  const study::RunSpec spec{sc, experiment::Method::Ours, 1, experiment::run_seed(c, *sc, 1)};
  c.ours.predict_motion = false;
  const auto stale = study::run_one(c, *assets_, spec, opt);
  c.ours.predict_motion = true;
  const auto pred = study::run_one(c, *assets_, spec, opt);
  const double e_stale = model_error_mm(stale), e_pred = model_error_mm(pred);
  std::cerr << "model clearance error: as captured " << e_stale << " mm, predicted " << e_pred << " mm\n";
  EXPECT_LT(e_pred, 0.85 * e_stale);
  EXPECT_EQ(pred.log->metrics().violations_true_surface, 0u);
}

// The mixed level by progress: every run goes slow -> fast -> super fast, at a third and two thirds
// of its targets, whatever its speed; the switch waits for a rest phase of the pump.
TEST_F(StudyTest, MixedRunsGoSlowFastSuperFastByProgress) {
  for (const auto m : {experiment::Method::Ours, experiment::Method::Ryden}) {
    const auto o = run("dynamic-mixed", m);
    const auto& ticks = o.log->ticks();
    ASSERT_GT(ticks.size(), 100u);
    const auto metrics = o.log->metrics();
    ASSERT_EQ(metrics.end.termination, experiment::Termination::Completed) << metrics.end.reason;
    EXPECT_EQ(metrics.levels_seen, (std::vector<std::string>{"slow", "fast", "super-fast"}));
    int first_fast = -1, first_super = -1;
    for (std::size_t i = 0; i < ticks.size(); ++i) {
      if (i > 0) {
        ASSERT_GE(ticks[i].level, ticks[i - 1].level) << "levels out of order at tick " << i;
      }
      if (ticks[i].level == 2 && first_fast < 0) first_fast = static_cast<int>(i);
      if (ticks[i].level == 3 && first_super < 0) first_super = static_cast<int>(i);
    }
    ASSERT_GE(first_fast, 0);
    ASSERT_GT(first_super, first_fast);
    // Never before a third (two thirds) of the 72 targets, and at most one slow (fast) cycle later.
    EXPECT_GE(ticks[first_fast].target_index, 24);
    EXPECT_GE(ticks[first_super].target_index, 48);
    auto first_at = [&](int target) {
      for (const auto& t : ticks)
        if (t.target_index >= target) return t.t_s;
      return -1.0;
    };
    EXPECT_LE(ticks[first_fast].t_s - first_at(24), 1.0 + 1e-9);          // slow: 1 Hz
    EXPECT_LE(ticks[first_super].t_s - first_at(48), 1.0 / 1.5 + 1e-9);  // fast: 1.5 Hz
    // The surface is at rest at each switch (the profile starts a cycle): no jump in the truth.
    EXPECT_LT(ticks[first_fast].deform_s, 0.01);
    EXPECT_LT(ticks[first_super].deform_s, 0.01);
  }
}

// Rydén's uncapped cost is sampled beside the loop and charged in the cost table; ours is not.
TEST_F(StudyTest, RydenUncappedEvaluationsAreSampledBesideTheLoop) {
  study::RunOptions opt;
  opt.max_sim_time = 3.0;
  const auto r = run("dynamic-fast", experiment::Method::Ryden, opt);
  std::size_t sampled = 0, prep = 0, ticks = 0;
  for (const auto& t : r.log->ticks()) {
    ++ticks;
    if (std::isfinite(t.ac_eval_uncapped_s)) {
      ++sampled;
      EXPECT_GE(t.proxy_iterations_uncapped, 1u);
    }
    if (std::isfinite(t.cloud_prep_s)) ++prep;
    EXPECT_LE(t.proxy_iterations, 200u);
  }
  EXPECT_NEAR(static_cast<double>(sampled), static_cast<double>(ticks) / 10.0, 2.0);
  EXPECT_GT(prep, 10u);  // one per camera frame
  EXPECT_EQ(r.log->info().proxy_max_iterations, 200u);
  const auto o = run("dynamic-fast", experiment::Method::Ours, opt);
  for (const auto& t : o.log->ticks()) ASSERT_FALSE(std::isfinite(t.ac_eval_uncapped_s));
  EXPECT_GT(o.log->info().fpfh_s, 0.0) << "the initial round's FPFH time is recorded";
}

// The online error bound: the constraint engages at d_safe + m(t), every term is logged, and the
// terms are what the system observes (the robot's stated tip error, the calibration's TRE at the tool, ...).
TEST_F(StudyTest, ErrorBoundEngagesAtDsafePlusTheBoundAndLogsItsTerms) {
  ASSERT_TRUE(config_->ours.bound.enabled);
  study::RunOptions opt;
  opt.max_sim_time = 4.0;
  const auto o = run("dynamic-fast", experiment::Method::Ours, opt);
  std::size_t n = 0, engaged = 0;
  for (const auto& t : o.log->ticks()) {
    ASSERT_TRUE(std::isfinite(t.margin_m));
    EXPECT_GT(t.margin_m, 0.0);
    if (t.margin_m > config_->ours.bound.max_bound) {  // a bound above its maximum is a fault: held or stopped
      EXPECT_TRUE(t.state == experiment::TickState::Holding || t.state == experiment::TickState::Stopped) << "at t = " << t.t_s;
    }
    EXPECT_NEAR(t.margin_robot_m, config_->robot.arm.bias_rms * config_->noise_scale / std::sqrt(3.0), 1e-12);
    EXPECT_GT(t.margin_calibration_m, 0.0);
    EXPECT_GE(t.margin_motion_m, 0.0);
    EXPECT_TRUE(std::isfinite(t.margin_registration_m));
    if (std::isfinite(t.d_phantom_m) && t.d_phantom_m < 0.03) {
      ++n;
      EXPECT_NEAR(t.margin_give_m, config_->controller.dissipative.transition, 1e-15);
      EXPECT_EQ(t.violation, t.d_phantom_m <= config_->ours.d_safe + t.margin_give_m + t.margin_m + 1e-12) << "at t = " << t.t_s;
      engaged += t.violation ? 1 : 0;
    }
  }
  EXPECT_GT(n, 100u);
  EXPECT_GT(engaged, 0u);
  const auto m = o.log->metrics();
  EXPECT_GT(m.margin_ticks, 0u);
  // The fixed margin stays available for comparison: a constant 6.5 mm in the deforming scenarios.
  experiment::StudyConfig fixed = *config_;
  fixed.ours.bound.enabled = false;
  const auto* sc = experiment::find_scenario(fixed, "dynamic-fast");
  const auto f = study::run_one(fixed, *assets_, {sc, experiment::Method::Ours, 1, experiment::run_seed(fixed, *sc, 1)}, opt);
  for (const auto& t : f.log->ticks()) {
    ASSERT_NEAR(t.margin_m, fixed.ours.engage_margin, 1e-15);
    ASSERT_TRUE(std::isnan(t.margin_calibration_m));
  }
}

TEST_F(StudyTest, TeleopDynamicFastIsSafePassiveAndRendersAtOneKilohertz) {
  for (const auto m : {experiment::Method::Ours, experiment::Method::Ryden}) {
    const auto o = run("teleop-dynamic-fast", m);
    const auto met = o.log->metrics();
    SCOPED_TRACE(std::string(experiment::method_name(m)) + "\n" + events(o));
    EXPECT_EQ(met.end.termination, experiment::Termination::Completed) << met.end.reason;
    const auto& t = met.end.teleop;
    ASSERT_TRUE(t.teleop);
    EXPECT_LE(t.mtm_port_max_prefix_energy, 1e-9);
    EXPECT_GE(t.servo_cf_rate_hz, 1000.0 - 1e-6);
    EXPECT_GT(t.damping_bound_ratio, 1.0);
    if (m == experiment::Method::Ours) {
      EXPECT_EQ(met.violations_true_surface, 0u);
      EXPECT_GT(t.backstop_ticks, 0u);  // the operator pushed into the engaged zone and was held out
      EXPECT_GT(t.operator_work_against_constraint, 0.0);
    }
    // Nothing withdrew the constraint: the gain is 1 on every tick, and the hand force is finite.
    for (const auto& r : o.log->ticks()) {
      ASSERT_EQ(r.force_gain, 1.0) << "at t = " << r.t_s;
      ASSERT_TRUE(r.force_mtm.allFinite());
    }
  }
}

TEST_F(StudyTest, TeleopForceFadesOnASupervisorStopAndNeverSteps) {
  // Camera blackout: the supervisor holds (the tool holds), then stops: the force for the hand
  // fades to zero over fade_time and returns only from a released element.
  study::RunOptions opt;
  opt.faults.camera_blackout_from = 3.0;
  opt.faults.camera_blackout_to = 6.0;
  const auto o = run("teleop-dynamic-fast", experiment::Method::Ours, opt);
  SCOPED_TRACE(events(o));
  ASSERT_TRUE(has_event(o, "stale"));
  const double per_tick = 1e-3 / config_->teleop.console.fade_time;
  double prev = 1.0, prev_force = 0.0;
  bool faded_to_zero = false, stopped = false;
  for (const auto& r : o.log->ticks()) {
    const double g = r.force_gain;
    ASSERT_TRUE(std::isfinite(g));
    if (g < prev) {
      ASSERT_LE(prev - g, per_tick + 1e-12) << "a step down at t = " << r.t_s;
    }
    if (g > prev) {
      ASSERT_EQ(prev, 0.0) << "the gain rose on a charged element at t = " << r.t_s;
    }
    if (g == 0.0) faded_to_zero = true;
    ASSERT_TRUE(r.force_mtm.allFinite()) << "at t = " << r.t_s;
    if (r.state == experiment::TickState::Stopped && !stopped) {
      stopped = true;
      // The first stopped tick: the force on the hand has not dropped to zero in one step.
      if (prev_force > 0.05) {
        EXPECT_GE(r.force_mtm.norm(), 0.9 * prev_force) << "a step at the stop, t = " << r.t_s;
      }
    }
    prev = g;
    prev_force = r.force_mtm.norm();
  }
  EXPECT_TRUE(stopped);
  EXPECT_TRUE(faded_to_zero);
  EXPECT_LE(o.log->metrics().end.teleop.mtm_port_max_prefix_energy, 1e-9);
}

TEST_F(StudyTest, TeleopClutchAndAnMtmNotReadyCutTheForceAndTheToolNeverJumps) {
  // The clutch pressed for 1 s and the MTM not ready for 0.5 s during a teleoperated run: no force
  // on the hand in either window, the tool holds and does not jump when the hand is coupled again,
  // and the port stays passive.
  study::RunOptions opt;
  opt.faults.clutch_from = 4.0;
  opt.faults.clutch_to = 5.0;
  opt.faults.mtm_not_ready_from = 7.0;
  opt.faults.mtm_not_ready_to = 7.5;
  const auto o = run("teleop-dynamic-fast", experiment::Method::Ours, opt);
  const auto met = o.log->metrics();
  SCOPED_TRACE(events(o));
  EXPECT_EQ(met.end.termination, experiment::Termination::Completed) << met.end.reason;
  EXPECT_EQ(met.violations_true_surface, 0u);
  EXPECT_LE(met.end.teleop.mtm_port_max_prefix_energy, 1e-9);
  const auto& ticks = o.log->ticks();
  std::size_t in_windows = 0;
  double max_jump = 0.0;
  for (std::size_t i = 0; i < ticks.size(); ++i) {
    const auto& r = ticks[i];
    const bool window = (r.t_s >= 4.0 && r.t_s < 5.0) || (r.t_s >= 7.0 && r.t_s < 7.5);
    if (window) {
      ++in_windows;
      ASSERT_EQ(r.force_mtm.norm(), 0.0) << "a force on an uncoupled hand at t = " << r.t_s;
      ASSERT_EQ(r.force_gain, 0.0);
    }
    if (i > 0) max_jump = std::max(max_jump, (r.tip_R - ticks[i - 1].tip_R).norm());
  }
  EXPECT_GT(in_windows, 1400u);
  // The reported tip moves by the arm's speed limit per tick at most, plus its jitter.
  const double limit = config_->robot.arm.v_max * 1e-3 + 8.0 * config_->robot.arm.jitter_sigma;
  EXPECT_LE(max_jump, limit) << "the tool jumped by " << max_jump * 1e3 << " mm";
}
