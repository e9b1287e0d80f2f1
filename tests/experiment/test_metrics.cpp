// Per-run metrics on a scripted three-step run vs hand-computed values,
// CSV/JSON files, and the summary.json shape.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "frdac/experiment/metrics.hpp"
#include "frdac_test/temp_dir.hpp"

namespace fe = frdac::experiment;
using frdac::Vec3;
using nlohmann::json;

namespace {

std::filesystem::path temp_dir(const std::string& name) {
  return frdac::test::fresh_temp_dir("metrics_" + name);
}

std::vector<std::string> read_lines(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(f);
  return out;
}

/// The scripted run: three ticks 0.1 s apart, run ends at 0.3 s, d_safe = 10 mm.
fe::RunLog scripted_run(fe::Method method = fe::Method::Ours, int run = 1, double shift = 0.0) {
  fe::RunInfo info;
  info.scenario = "static";
  info.method = method;
  info.run = run;
  info.seed = 99;
  info.d_safe = 0.010;
  info.n_full = 72;
  info.ac_model_size = 122806;
  fe::RunLog log(info, 16);

  // Rydén's d_phantom: tip to the nearest point of the downsampled cloud.
  const std::vector<Vec3> cloud{{0.012, 0, 0}, {0, 0.02, 0}, {0.03, 0.03, 0.03}};
  // The updated reference as a closed polygon (a 10 mm square at z = 1 mm).
  const std::vector<Vec3> ref{{0, 0, 0.001}, {0.01, 0, 0.001}, {0.01, 0.01, 0.001}, {0, 0.01, 0.001}};

  fe::TickRecord t;
  t.t_s = 0.0;
  t.tip_R = Vec3(0, 0, 0);
  t.target_R = Vec3(0.003 + shift, 0.004, 0);  // |P - Q| = 5 mm
  t.d_phantom_m = fe::nearest_point_distance(t.tip_R, cloud);  // 12 mm
  t.d_traj_polyline_m = fe::distance_to_closed_polyline(Vec3(0.005, -0.002, 0), ref);  // sqrt(5) mm
  t.clearance_true_m = 0.011;
  t.ac_eval_s = 0.001;
  t.registration_s = 0.016;
  t.update_latency_s = 0.002;
  log.add(t);

  t = fe::TickRecord{};
  t.t_s = 0.1;
  t.target_index = 1;
  t.tip_R = Vec3(0.001, 0, 0);
  t.target_R = Vec3(0.001, 0, 0.002);  // 2 mm
  t.d_phantom_m = 0.009;
  t.d_traj_polyline_m = fe::distance_to_closed_polyline(Vec3(0.012, 0.005, 0.001), ref);  // 2 mm
  t.clearance_true_m = 0.0095;  // below d_safe
  t.violation = true;
  t.state = fe::TickState::Constrained;
  t.force_R = Vec3(1.5, -2.0, 0.25);
  t.ac_eval_s = 0.003;
  log.add(t);

  t = fe::TickRecord{};
  t.t_s = 0.2;
  t.target_index = 1;
  t.tip_R = Vec3(0, 0, 0);
  t.target_R = Vec3(0, 0.006, 0.008);  // 10 mm
  t.d_phantom_m = 0.0105;
  t.d_traj_polyline_m = fe::distance_to_closed_polyline(Vec3(-0.003, -0.004, 0.001), ref);  // 5 mm
  t.clearance_true_m = -0.001;  // penetration
  t.ac_eval_s = 0.002;
  t.registration_s = 0.018;
  t.update_latency_s = 0.004;
  log.add(t);

  fe::RunEnd end;
  end.termination = fe::Termination::Completed;
  end.run_time_s = 0.3;
  end.wall_time_s = 0.05;
  end.targets_reached = 2;
  log.finish(end);
  return log;
}

}  // namespace

TEST(Metrics, GeometryHelpers) {
  const std::vector<Vec3> cloud{{0.012, 0, 0}, {0, 0.02, 0}};
  EXPECT_DOUBLE_EQ(fe::nearest_point_distance(Vec3::Zero(), cloud), 0.012);
  EXPECT_TRUE(std::isinf(fe::nearest_point_distance(Vec3::Zero(), {})));
  const std::vector<Vec3> ref{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  EXPECT_NEAR(fe::distance_to_closed_polyline(Vec3(0.5, 0.5, 0), ref), 0.5, 1e-15);
  EXPECT_NEAR(fe::distance_to_closed_polyline(Vec3(-0.5, 0.5, 0), ref), 0.5, 1e-15);  // closing edge 3 -> 0
  EXPECT_NEAR(fe::distance_to_closed_polyline(Vec3(2, 2, 0), ref), std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(fe::distance_to_closed_polyline(Vec3(0.5, 0, 3), ref), 3.0, 1e-15);
  EXPECT_DOUBLE_EQ(fe::paper_frequency_hz(0.016, 0.007), 1.0 / 0.023);
  EXPECT_NEAR(fe::paper_frequency_hz(0.016, 0.007), 43.48, 0.005);  // paper Table I, ours
  EXPECT_NEAR(fe::paper_frequency_hz(0.0, 0.028), 35.71, 0.005);    // paper Table I, Rydén
  EXPECT_EQ(fe::paper_frequency_hz(0.0, 0.0), 0.0);
}

TEST(Metrics, FalseConstraintsAreConstrainedTicksWithTheSurfaceOutOfReach) {
  // Engagement reach 3 mm of true clearance, slack 3 mm: a constrained tick counts as false beyond
  // 6 mm; free ticks never count.
  fe::RunInfo info;
  info.engage_clearance = 0.003;
  fe::RunLog log(info, 8);
  auto tick = [&](double t_s, double clearance, bool constrained) {
    fe::TickRecord t;
    t.t_s = t_s;
    t.clearance_true_m = clearance;
    t.violation = constrained;
    log.add(t);
  };
  tick(0.0, 0.002, true);    // real contact
  tick(0.1, 0.0059, true);   // within the slack
  tick(0.2, 0.0061, true);   // false
  tick(0.3, 0.020, true);    // false (a point in the air)
  tick(0.4, 0.020, false);   // free
  tick(0.5, fe::kNotMeasured, true);  // no truth: not counted
  fe::RunEnd end;
  end.run_time_s = 0.6;
  log.finish(end);
  const auto m = log.metrics();
  EXPECT_EQ(m.constrained_ticks, 5u);
  EXPECT_EQ(m.false_constraint_ticks, 2u);
  EXPECT_EQ(m.to_json()["false_constraint_ticks"], 2);
  // Unknown reach: no count.
  fe::RunLog unknown(fe::RunInfo{}, 1);
  fe::TickRecord t;
  t.clearance_true_m = 1.0;
  t.violation = true;
  unknown.add(t);
  unknown.finish(end);
  EXPECT_EQ(unknown.metrics().false_constraint_ticks, 0u);
  // make_run_info: ours d_safe + the largest error bound in every scenario (with the fixed margin:
  // + the margin when deforming), Rydén r_f + r2 - CTG radius (8.01 mm).
  const auto c = fe::default_study_config();
  for (const auto& s : c.scenarios) {
    const auto ours = fe::make_run_info(c, s, fe::Method::Ours, 1);
    const auto ryden = fe::make_run_info(c, s, fe::Method::Ryden, 1);
    EXPECT_DOUBLE_EQ(ours.engage_clearance, ours.d_safe + c.ours.bound.max_bound) << s.name;
    auto fixed = c;
    fixed.ours.bound.enabled = false;
    EXPECT_DOUBLE_EQ(fe::make_run_info(fixed, s, fe::Method::Ours, 1).engage_clearance,
                     ours.d_safe + (s.deformation == "static" ? 0.0 : c.ours.engage_margin)) << s.name;
    EXPECT_DOUBLE_EQ(ryden.engage_clearance, c.ryden.proxy.rf + c.ryden.proxy.r2 - c.ours.ctg_radius) << s.name;
    EXPECT_NEAR(ryden.engage_clearance, 0.00801, 1e-12) << s.name;
  }
}

TEST(Metrics, ScriptedThreeStepRunMatchesHandComputedValues) {
  const auto log = scripted_run();
  const auto m = log.metrics();
  EXPECT_TRUE(m.completed);
  EXPECT_EQ(m.n_points, 3u);
  // d_traj = (5 + 2 + 10) / 3 mm; SD = sqrt(((5-17/3)^2 + (2-17/3)^2 + (10-17/3)^2) / 2)
  EXPECT_NEAR(m.d_traj.mean, 17.0 / 3.0 * 1e-3, 1e-15);
  EXPECT_NEAR(m.d_traj.sd, std::sqrt((4.0 / 9 + 121.0 / 9 + 169.0 / 9) / 2.0) * 1e-3, 1e-15);
  EXPECT_NEAR(m.d_traj.max, 0.010, 1e-15);
  // point-to-polyline variant: (sqrt(5) + 2 + 5) / 3 mm
  EXPECT_NEAR(m.d_traj_polyline.mean, (std::sqrt(5.0) + 7.0) / 3.0 * 1e-3, 1e-15);
  // d_phantom = (12 + 9 + 10.5) / 3 = 10.5 mm; the first value is Rydén's tip-to-cloud definition
  EXPECT_NEAR(m.d_phantom.mean, 0.0105, 1e-15);
  EXPECT_NEAR(m.d_phantom.min, 0.009, 1e-15);
  // true clearance: 11, 9.5, -1 mm; two ticks below d_safe = 10 mm, one penetration
  EXPECT_NEAR(m.clearance_true.min, -0.001, 1e-15);
  EXPECT_NEAR(m.clearance_true.mean, (0.011 + 0.0095 - 0.001) / 3.0, 1e-15);
  EXPECT_EQ(m.violations_true_surface, 2u);
  EXPECT_NEAR(m.below_d_safe_duration_s, 0.2, 1e-12);  // tick 2 lasts 0.1 s, tick 3 until run end 0.3 s
  EXPECT_EQ(m.penetration_ticks, 1u);
  EXPECT_NEAR(m.penetration_duration_s, 0.1, 1e-12);
  EXPECT_EQ(m.constrained_ticks, 1u);
  // timings: AC 1, 3, 2 ms; registrations 16 and 18 ms
  EXPECT_NEAR(m.ac_eval.mean, 0.002, 1e-15);
  EXPECT_NEAR(m.ac_eval.median, 0.002, 1e-15);
  EXPECT_EQ(m.registration.n, 2u);
  EXPECT_NEAR(m.registration.mean, 0.017, 1e-15);
  EXPECT_NEAR(m.frequency_hz, 1.0 / (0.017 + 0.002), 1e-9);  // 1 / (registration + mean AC)
  EXPECT_NEAR(m.update_latency.median, 0.003, 1e-15);
  EXPECT_NEAR(m.haptic_rate_hz, 10.0, 1e-9);  // 2 intervals over 0.2 s
  EXPECT_NEAR(m.time_per_point_s, 0.1, 1e-12);
  EXPECT_NEAR(m.tick_interval.mean, 0.1, 1e-12);
  EXPECT_EQ(m.end.targets_reached, 2);

  const json j = m.to_json();
  EXPECT_NEAR(j["d_traj_mm"].get<double>(), 17.0 / 3.0, 1e-12);
  EXPECT_NEAR(j["d_phantom_mm"].get<double>(), 10.5, 1e-12);
  EXPECT_NEAR(j["min_clearance_true_mm"].get<double>(), -1.0, 1e-12);
  EXPECT_EQ(j["violations_true_surface"].get<int>(), 2);
  EXPECT_NEAR(j["ac_eval_ms_median"].get<double>(), 2.0, 1e-12);
  EXPECT_NEAR(j["frequency_hz"].get<double>(), 1.0 / 0.019, 1e-9);
  EXPECT_TRUE(j["fpfh_ms"].is_null());          // not measured
  EXPECT_TRUE(j["tick_cost_us_median"].is_null());  // not measured
  EXPECT_EQ(j["termination"], "completed");
}

TEST(Metrics, UnfinishedLogIsReportedAsError) {
  fe::RunInfo info;
  info.scenario = "static";
  fe::RunLog log(info, 4);
  fe::TickRecord t;
  t.t_s = 1.5;
  log.add(t);
  const auto m = log.metrics();
  EXPECT_FALSE(m.completed);
  EXPECT_EQ(m.end.termination, fe::Termination::Error);
  EXPECT_EQ(m.end.reason, "run log not finished");
  EXPECT_EQ(m.haptic_rate_hz, 0.0);  // single tick: no rate
  EXPECT_EQ(m.violations_true_surface, 0u);  // clearance not measured is not a violation
}

TEST(Metrics, RunInfoFromConfigAndHapticRateOverride) {
  auto c = fe::default_study_config();
  c.scenarios[3].d_safe_ours = 0.015;
  const auto info = fe::make_run_info(c, c.scenarios[3], fe::Method::Ours, 2);
  EXPECT_EQ(info.scenario, "dynamic-mixed");
  EXPECT_EQ(info.run, 2);
  EXPECT_EQ(info.seed, fe::run_seed(c, c.scenarios[3], 2));
  EXPECT_DOUBLE_EQ(info.d_safe, 0.015);
  EXPECT_DOUBLE_EQ(info.epsilon, 0.015);
  EXPECT_EQ(info.loop_mode, "multi-rate");
  EXPECT_EQ(info.registration_source, 8000u);
  const auto ry = fe::make_run_info(c, c.scenarios[0], fe::Method::Ryden, 1);
  EXPECT_DOUBLE_EQ(ry.d_safe, 0.008);
  EXPECT_EQ(ry.registration_source, 0u);

  // a log decimated to one record per surgeon step carries the measured loop rate in RunEnd
  auto log = scripted_run();
  fe::RunEnd end = log.end();
  end.haptic_rate_hz = 1000.5;
  end.haptic_ticks = 300;
  log.finish(end);
  const auto m = log.metrics();
  EXPECT_DOUBLE_EQ(m.haptic_rate_hz, 1000.5);
  EXPECT_EQ(m.to_json()["haptic_ticks"], 300);
}

TEST(Metrics, AddDoesNotReallocateWithinReservedCapacity) {
  fe::RunLog log(fe::RunInfo{}, 1000);
  const auto* data_before = log.ticks().data();
  const auto cap = log.capacity();
  ASSERT_GE(cap, 1000u);
  fe::TickRecord t;
  for (int i = 0; i < 1000; ++i) {
    t.t_s = i * 1e-3;
    log.add(t);
  }
  EXPECT_EQ(log.ticks().data(), data_before);
  EXPECT_EQ(log.capacity(), cap);
}

TEST(Metrics, CsvAndJsonFiles) {
  const auto dir = temp_dir("files");
  const auto log = scripted_run(fe::Method::Ryden, 2);
  log.write_files(dir.string());
  const auto stem = std::filesystem::path(fe::run_file_stem(dir.string(), "static", fe::Method::Ryden, 2));
  EXPECT_EQ(stem, dir / "runs" / "static" / "ryden" / "run2");
  const auto lines = read_lines(stem.string() + ".csv");
  ASSERT_EQ(lines.size(), 4u);
  const auto header = split(lines[0]);
  const auto& cols = fe::csv_columns();
  ASSERT_EQ(header.size(), cols.size());
  for (std::size_t i = 0; i < cols.size(); ++i) EXPECT_EQ(header[i], cols[i]);
  for (const char* required : {"t_s", "target_index", "tip_x_m", "tip_y_m", "tip_z_m", "target_x_m", "target_y_m",
                               "target_z_m", "d_traj_m", "d_phantom_m", "clearance_true_m", "violation", "ac_eval_us",
                               "registration_ms", "force_x_n", "force_y_n", "force_z_n", "state"}) {
    EXPECT_NE(std::find(header.begin(), header.end(), required), header.end()) << required;
  }
  auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const auto row1 = split(lines[2]);
  ASSERT_EQ(row1.size(), cols.size());
  EXPECT_NEAR(std::stod(row1[col("d_traj_m")]), 0.002, 1e-12);
  EXPECT_NEAR(std::stod(row1[col("ac_eval_us")]), 3000.0, 1e-9);
  EXPECT_EQ(row1[col("registration_ms")], "nan");
  EXPECT_EQ(row1[col("state")], "constrained");
  EXPECT_EQ(row1[col("violation")], "1");
  EXPECT_EQ(row1[col("below_d_safe_true")], "1");
  EXPECT_NEAR(std::stod(row1[col("force_y_n")]), -2.0, 1e-12);
  const auto row0 = split(lines[1]);
  EXPECT_NEAR(std::stod(row0[col("registration_ms")]), 16.0, 1e-9);
  EXPECT_EQ(row0[col("below_d_safe_true")], "0");

  std::ifstream jin(stem.string() + ".json");
  const json j = json::parse(jin);
  EXPECT_EQ(j["method"], "ryden");
  EXPECT_EQ(j["run"], 2);
  EXPECT_EQ(j["n_points"], 3);
  EXPECT_NEAR(j["d_traj_mm"].get<double>(), 17.0 / 3.0, 1e-12);

  const std::vector<Vec3> ref{{0, 0, 0}, {0.01, 0, 0.005}};
  fe::write_reference_csv(dir.string(), "static", ref);
  const auto rl = read_lines(dir / "runs" / "static" / "reference.csv");
  ASSERT_EQ(rl.size(), 3u);
  EXPECT_EQ(rl[0], "index,x_m,y_m,z_m");
  EXPECT_EQ(rl[2], "1,0.01,0,0.005");
  std::filesystem::remove_all(dir);
  EXPECT_THROW(log.write_csv("/proc/frdac-no-such-dir/x.csv"), fe::MetricsError);
}

TEST(StudySummary, ShapeAndTests) {
  fe::StudySummary summary({"static", "dynamic-slow"});
  // static: one run per method -> per-tick Welch test on run 1
  const auto ours_static = scripted_run(fe::Method::Ours, 1);
  const auto ryden_static = scripted_run(fe::Method::Ryden, 1, 0.004);
  summary.add(ours_static);
  summary.add(ryden_static);
  // dynamic-slow: four runs per method with different d_traj -> Welch over per-run means
  std::vector<double> means[2];
  for (int mi = 0; mi < 2; ++mi) {
    for (int run = 1; run <= 4; ++run) {
      const double shift = (mi == 0 ? 0.0 : 0.006) + 0.0005 * run * (run % 2 ? 1 : -1);
      auto log = scripted_run(mi == 0 ? fe::Method::Ours : fe::Method::Ryden, run, shift);
      fe::RunInfo info = log.info();
      info.scenario = "dynamic-slow";
      fe::RunLog copy(info, log.size());
      for (const auto& t : log.ticks()) copy.add(t);
      fe::RunEnd end = log.end();
      if (mi == 1 && run == 3) end.termination = fe::Termination::Timeout;
      copy.finish(end);
      means[mi].push_back(copy.metrics().d_traj.mean);
      summary.add(copy);
    }
  }
  // a scenario that only one method ran
  {
    auto log = scripted_run(fe::Method::Ours, 1);
    fe::RunInfo info = log.info();
    info.scenario = "dynamic-fast";
    fe::RunLog copy(info);
    for (const auto& t : log.ticks()) copy.add(t);
    copy.finish(log.end());
    summary.add(copy);
  }
  EXPECT_EQ(summary.size(), 11u);

  const auto dir = temp_dir("summary");
  summary.write(dir.string());
  std::ifstream in(dir / "summary.json");
  const json j = json::parse(in);
  ASSERT_TRUE(j.contains("scenarios"));
  const auto& sc = j["scenarios"];
  ASSERT_EQ(sc.size(), 3u);
  for (const auto& name : {"static", "dynamic-slow", "dynamic-fast"}) {
    ASSERT_TRUE(sc.contains(name)) << name;
    const auto& s = sc[name];
    ASSERT_TRUE(s.contains("p_value_d_traj")) << name;
    for (const auto& method : {"ours", "ryden"}) {
      ASSERT_TRUE(s.contains(method)) << name << "/" << method;
      for (const auto& key : {"runs", "completed", "violations_true_surface", "min_clearance_true_mm", "d_traj_mm",
                              "d_phantom_mm", "run_time_s", "ac_eval_ms_median", "haptic_rate_hz",
                              "update_latency_ms_median"}) {
        EXPECT_TRUE(s[method].contains(key)) << name << "/" << method << "/" << key;
      }
    }
  }
  // static: one trial each, test over per-tick samples (3 vs 3)
  const auto& st = sc["static"];
  EXPECT_EQ(st["t_test_d_traj"]["basis"], "per_tick_samples_first_run");
  const auto expect_static = fe::welch_t_test(ours_static.d_traj_samples(), ryden_static.d_traj_samples());
  ASSERT_TRUE(expect_static.ok());
  EXPECT_NEAR(st["p_value_d_traj"].get<double>(), expect_static.p, 1e-15);
  EXPECT_EQ(st["ours"]["runs"], 1);
  EXPECT_EQ(st["ours"]["completed"], 1);
  EXPECT_EQ(st["ours"]["violations_true_surface"], 2);
  EXPECT_NEAR(st["ours"]["min_clearance_true_mm"].get<double>(), -1.0, 1e-12);
  EXPECT_NEAR(st["ours"]["d_traj_mm"].get<double>(), 17.0 / 3.0, 1e-12);
  EXPECT_NEAR(st["ours"]["d_phantom_mm"].get<double>(), 10.5, 1e-12);
  EXPECT_NEAR(st["ours"]["run_time_s"].get<double>(), 0.3, 1e-12);
  EXPECT_NEAR(st["ours"]["ac_eval_ms_median"].get<double>(), 2.0, 1e-12);
  EXPECT_NEAR(st["ours"]["haptic_rate_hz"].get<double>(), 10.0, 1e-9);
  EXPECT_NEAR(st["ours"]["update_latency_ms_median"].get<double>(), 3.0, 1e-12);
  EXPECT_TRUE(st["ours"]["d_traj_mm_sd"].is_null());  // one run: no across-run SD

  // dynamic-slow: per-run means, four each
  const auto& ds = sc["dynamic-slow"];
  EXPECT_EQ(ds["t_test_d_traj"]["basis"], "per_run_means");
  const auto expect_dyn = fe::welch_t_test(means[0], means[1]);
  ASSERT_TRUE(expect_dyn.ok());
  EXPECT_NEAR(ds["p_value_d_traj"].get<double>(), expect_dyn.p, 1e-15);
  EXPECT_NEAR(ds["t_test_d_traj"]["t"].get<double>(), expect_dyn.t, 1e-12);
  EXPECT_LT(ds["t_test_d_traj"]["t"].get<double>(), 0.0);  // ours - Rydén < 0
  EXPECT_EQ(ds["ours"]["runs"], 4);
  EXPECT_EQ(ds["ryden"]["completed"], 3);  // the timeout is counted, not hidden
  EXPECT_EQ(ds["ryden"]["per_run"]["termination"][2], "timeout");
  EXPECT_EQ(ds["ryden"]["violations_true_surface"], 8);
  EXPECT_NEAR(ds["ryden"]["d_traj_mm"].get<double>(), fe::mean(means[1]) * 1e3, 1e-12);
  EXPECT_NEAR(ds["ryden"]["d_traj_mm_sd"].get<double>(), fe::sd(means[1]) * 1e3, 1e-12);
  EXPECT_EQ(ds["ours"]["per_run"]["d_traj_mm"].size(), 4u);

  // dynamic-fast: Rydén did not run -> runs 0, nulls, no p-value
  const auto& df = sc["dynamic-fast"];
  EXPECT_EQ(df["ryden"]["runs"], 0);
  EXPECT_TRUE(df["ryden"]["d_traj_mm"].is_null());
  EXPECT_TRUE(df["p_value_d_traj"].is_null());
  EXPECT_EQ(df["t_test_d_traj"]["status"], "too_few_samples");
  std::filesystem::remove_all(dir);
}

TEST(StudySummary, ResultDoesNotDependOnTheOrderRunsAreAdded) {
  std::vector<fe::RunLog> logs;
  for (int run = 1; run <= 3; ++run) {
    for (auto m : {fe::Method::Ours, fe::Method::Ryden}) {
      logs.push_back(scripted_run(m, run, (m == fe::Method::Ours ? 0.0 : 0.003) + 0.001 * run));
    }
  }
  fe::StudySummary forward, backward;
  for (const auto& l : logs) forward.add(l);
  for (auto it = logs.rbegin(); it != logs.rend(); ++it) backward.add(*it);
  EXPECT_EQ(forward.to_json().dump(), backward.to_json().dump());
  // one run per method of a scenario: the per-tick test uses that run, whichever run number it has
  fe::StudySummary single;
  single.add(scripted_run(fe::Method::Ours, 3));
  single.add(scripted_run(fe::Method::Ryden, 2, 0.004));
  const auto j = single.to_json();
  EXPECT_EQ(j["scenarios"]["static"]["t_test_d_traj"]["basis"], "per_tick_samples_first_run");
  EXPECT_EQ(j["scenarios"]["static"]["t_test_d_traj"]["n_ours"], 3);
}

namespace {

/// A hand-made run: 2 approach ticks (target 0), then 3 tracking ticks; run ends at 0.5 s.
fe::RunLog phased_run() {
  fe::RunInfo info;
  info.scenario = "dynamic-mixed";
  info.method = fe::Method::Ours;
  info.d_safe = 0.010;
  fe::RunLog log(info, 8);
  struct Row {
    double t;
    int target;
    double d_traj, curve, clear, model;
    std::uint8_t level;
  };
  const Row rows[] = {{0.0, 0, 0.040, 0.030, 0.045, 0.047, 1},   // approach, outside the 30 mm window
                      {0.1, 0, 0.030, 0.020, 0.025, 0.026, 1},   // approach, error 1 mm
                      {0.2, 1, 0.004, 0.001, 0.012, 0.014, 2},   // tracking, error 2 mm
                      {0.3, 2, 0.006, 0.002, 0.009, 0.009, 2},   // tracking, below d_safe, error 0
                      {0.4, 3, 0.008, 0.003, 0.011, 0.008, 3}};  // tracking, error 3 mm
  for (const auto& r : rows) {
    fe::TickRecord t;
    t.t_s = r.t;
    t.target_index = r.target;
    t.tip_R = Vec3::Zero();
    t.target_R = Vec3(r.d_traj, 0, 0);
    t.d_traj_polyline_m = r.curve;
    t.clearance_true_m = r.clear;
    t.model_clearance_m = r.model;
    t.d_phantom_m = r.model;
    t.level = r.level;
    log.add(t);
  }
  fe::RunEnd end;
  end.termination = fe::Termination::Completed;
  end.run_time_s = 0.5;
  log.finish(end);
  return log;
}

/// Metrics of a run whose tracking-phase d_traj, curve distance and run time are given.
fe::RunMetrics tracked(const std::string& scenario, fe::Method m, int run, double d_traj, double run_time,
                       std::size_t below = 0) {
  fe::RunMetrics r;
  r.info.scenario = scenario;
  r.info.method = m;
  r.info.run = run;
  r.info.d_safe = m == fe::Method::Ours ? 0.010 : 0.008;
  r.end.termination = fe::Termination::Completed;
  r.completed = true;
  r.reached_first_target = true;
  r.levels_seen = {scenario == "static" ? "static" : "fast"};
  const std::vector<double> v{d_traj};
  r.tracking.d_traj = fe::describe(v);
  r.tracking.d_traj_curve = fe::describe(v);
  r.tracking.d_phantom = fe::describe(v);
  r.tracking.run_time_s = run_time;
  r.violations_true_surface = below;
  const std::vector<double> c{below ? 0.007 : 0.012};
  r.clearance_true = fe::describe(c);
  return r;
}

const json* find_check(const json& checks, const std::string& metric, const std::string& method = "") {
  for (const auto& c : checks)
    if (c["metric"] == metric && (method.empty() || c["method"] == method)) return &c;
  return nullptr;
}

}  // namespace

TEST(Metrics, ApproachAndTrackingSplitAtTheFirstTargetReached) {
  const auto m = phased_run().metrics();
  EXPECT_TRUE(m.reached_first_target);
  EXPECT_EQ(m.approach.n_points, 2u);
  EXPECT_NEAR(m.approach.start_s, 0.0, 1e-15);
  EXPECT_NEAR(m.approach.run_time_s, 0.2, 1e-15);
  EXPECT_NEAR(m.approach.d_traj.mean, 0.035, 1e-12);
  EXPECT_EQ(m.tracking.n_points, 3u);
  EXPECT_NEAR(m.tracking.start_s, 0.2, 1e-15);
  EXPECT_NEAR(m.tracking.run_time_s, 0.3, 1e-12);
  EXPECT_NEAR(m.tracking.d_traj.mean, 0.006, 1e-12);
  EXPECT_NEAR(m.tracking.d_traj_curve.mean, 0.002, 1e-12);
  EXPECT_NEAR(m.tracking.clearance_true.min, 0.009, 1e-15);
  EXPECT_EQ(m.tracking.ticks_below_d_safe_true, 1u);
  EXPECT_EQ(m.approach.ticks_below_d_safe_true, 0u);
  // Model error over the 4 ticks within 30 mm of the true surface: 1, 2, 0, 3 mm.
  EXPECT_EQ(m.model_error.n, 4u);
  EXPECT_NEAR(m.model_error.mean, 0.0015, 1e-12);
  EXPECT_NEAR(m.model_error.max, 0.003, 1e-12);
  EXPECT_NEAR(m.model_error.p95, 0.002 + 0.85 * 0.001, 1e-12);  // type 7 at 0.95 * 3 = 2.85
  EXPECT_EQ(m.levels_seen, (std::vector<std::string>{"slow", "fast", "super-fast"}));
  const json j = m.to_json();
  EXPECT_NEAR(j["tracking"]["d_traj_mm"].get<double>(), 6.0, 1e-9);
  EXPECT_NEAR(j["approach"]["run_time_s"].get<double>(), 0.2, 1e-12);
  EXPECT_NEAR(j["model_error_at_tool_mm"].get<double>(), 1.5, 1e-9);
  EXPECT_EQ(j["levels_seen"].size(), 3u);

  // A run that never reaches its first target is all approach.
  const fe::RunLog full = phased_run();
  fe::RunLog stuck(full.info());
  for (const auto& t : full.ticks())
    if (t.target_index == 0) stuck.add(t);
  fe::RunEnd end;
  end.termination = fe::Termination::Timeout;
  end.run_time_s = 9.0;
  stuck.finish(end);
  const auto s = stuck.metrics();
  EXPECT_FALSE(s.reached_first_target);
  EXPECT_EQ(s.tracking.n_points, 0u);
  EXPECT_NEAR(s.approach.run_time_s, 9.0, 1e-12);
  EXPECT_TRUE(s.to_json()["tracking"]["d_traj_mm"].is_null());
}

TEST(StudySummary, ChecksSayReproducedNotReproducedOrContradicted) {
  fe::StudySummary summary({"dynamic-slow", "dynamic-fast", "dynamic-mixed"});
  // slow: ours 1 mm lower (reproduced); fast: the same up to noise (not reproduced); mixed: ours
  // 1 mm higher (contradicted). Run times: ours 1 s shorter everywhere.
  const double jitter[] = {0.0002, -0.0001, 0.0003, -0.0002, 0.0001, -0.0003};
  for (int run = 1; run <= 6; ++run) {
    const double j = jitter[run - 1];
    summary.add(tracked("dynamic-slow", fe::Method::Ours, run, 0.015 + j, 10.0 + j * 1e3));
    summary.add(tracked("dynamic-slow", fe::Method::Ryden, run, 0.016 - j, 11.0 - j * 1e3));
    summary.add(tracked("dynamic-fast", fe::Method::Ours, run, 0.016 + j, 10.0 + j * 1e3));
    summary.add(tracked("dynamic-fast", fe::Method::Ryden, run, 0.016 + jitter[(run + 2) % 6], 11.0 - j * 1e3));
    summary.add(tracked("dynamic-mixed", fe::Method::Ours, run, 0.017 + j, 10.0 + j * 1e3, run == 2 ? 5 : 0));
    summary.add(tracked("dynamic-mixed", fe::Method::Ryden, run, 0.016 - j, 11.0 - j * 1e3));
  }
  const json j = summary.to_json();
  const auto& sc = j["scenarios"];
  const json* slow = find_check(sc["dynamic-slow"]["checks"], "d_traj");
  const json* fast = find_check(sc["dynamic-fast"]["checks"], "d_traj");
  const json* mixed = find_check(sc["dynamic-mixed"]["checks"], "d_traj");
  ASSERT_TRUE(slow && fast && mixed);
  EXPECT_EQ((*slow)["status"], "reproduced");
  EXPECT_EQ((*fast)["status"], "not_reproduced");
  EXPECT_EQ((*mixed)["status"], "contradicted");
  for (const json* c : {slow, fast, mixed}) {
    for (const char* key : {"claim", "status", "effect", "ci95", "p"}) EXPECT_TRUE(c->contains(key)) << key;
    const double effect = (*c)["effect"].get<double>();
    const auto ci = (*c)["ci95"];
    ASSERT_EQ(ci.size(), 2u);
    EXPECT_LT(ci[0].get<double>(), effect);
    EXPECT_GT(ci[1].get<double>(), effect);
    EXPECT_EQ((*c)["n_ours"], 6);
  }
  EXPECT_NEAR((*slow)["effect"].get<double>(), -1.0, 1e-9);  // mm
  EXPECT_LT((*slow)["p"].get<double>(), 0.05);
  EXPECT_LT((*slow)["ci95"][1].get<double>(), 0.0);  // the interval excludes 0 exactly when p < 0.05
  EXPECT_GE((*fast)["p"].get<double>(), 0.05);
  EXPECT_LT((*fast)["ci95"][0].get<double>(), 0.0);
  EXPECT_GT((*fast)["ci95"][1].get<double>(), 0.0);
  EXPECT_GT((*mixed)["effect"].get<double>(), 0.0);
  // Dynamic scenarios check the run time (ours 1 s shorter: reproduced), not d_phantom.
  const json* time = find_check(sc["dynamic-slow"]["checks"], "run_time");
  ASSERT_TRUE(time);
  EXPECT_EQ((*time)["status"], "reproduced");
  EXPECT_EQ((*time)["unit"], "s");
  EXPECT_EQ(find_check(sc["dynamic-slow"]["checks"], "d_phantom"), nullptr);
  // Safety: a tick below d_safe on the true surface is a failed check, never an omitted one.
  const json* safe_mixed = find_check(sc["dynamic-mixed"]["checks"], "ticks_below_d_safe_true", "ours");
  const json* safe_slow = find_check(sc["dynamic-slow"]["checks"], "ticks_below_d_safe_true", "ryden");
  ASSERT_TRUE(safe_mixed && safe_slow);
  EXPECT_EQ((*safe_mixed)["status"], "failed");
  EXPECT_EQ((*safe_mixed)["effect"], 5);
  EXPECT_EQ((*safe_slow)["status"], "passed");
  // One run per method cannot be tested across runs: untestable, with no effect or p.
  fe::StudySummary one;
  one.add(tracked("static", fe::Method::Ours, 1, 0.008, 5.0));
  one.add(tracked("static", fe::Method::Ryden, 1, 0.009, 6.0));
  const json o = one.to_json()["scenarios"]["static"]["checks"];
  const json* st = find_check(o, "d_traj");
  ASSERT_TRUE(st);
  EXPECT_EQ((*st)["status"], "untestable");
  EXPECT_TRUE((*st)["p"].is_null());
  EXPECT_NE(find_check(o, "d_phantom"), nullptr);  // static checks d_phantom (Sec. IV-A) ...
  EXPECT_EQ(find_check(o, "run_time"), nullptr);   // ... and not the run time
}

TEST(StudySummary, RydenIsChargedNoRegistrationAndItsUncappedCost) {
  fe::StudySummary summary;
  for (auto m : {fe::Method::Ours, fe::Method::Ryden}) {
    fe::RunInfo info;
    info.scenario = "dynamic-fast";
    info.method = m;
    info.fpfh_s = m == fe::Method::Ours ? 0.010 : fe::kNotMeasured;
    fe::RunLog log(info);
    for (int k = 0; k < 4; ++k) {
      fe::TickRecord t;
      t.t_s = 0.001 * k;
      t.ac_eval_s = m == fe::Method::Ours ? 5e-6 : 2e-6;  // Rydén: the loop's capped evaluation
      t.registration_s = k == 0 ? 0.002 : fe::kNotMeasured;  // Rydén's runs register too (the reference)
      if (m == fe::Method::Ryden && k % 2 == 0) t.ac_eval_uncapped_s = k == 0 ? 1e-4 : 3e-4;
      if (m == fe::Method::Ryden && k == 0) t.cloud_prep_s = 5e-5;
      log.add(t);
    }
    fe::RunEnd end;
    end.termination = fe::Termination::Completed;
    end.run_time_s = 0.004;
    log.finish(end);
    summary.add(log);
  }
  const json c = summary.to_json()["costs"];
  EXPECT_NEAR(c["ours"]["registration_ms_mean"].get<double>(), 2.0, 1e-12);
  EXPECT_NEAR(c["ours"]["fpfh_ms"].get<double>(), 10.0, 1e-12);
  EXPECT_NEAR(c["ours"]["frequency_hz"].get<double>(), 1.0 / (0.002 + 5e-6), 1e-6);
  EXPECT_TRUE(c["ryden"]["registration_ms_mean"].is_null());
  EXPECT_TRUE(c["ryden"]["fpfh_ms"].is_null());
  EXPECT_NEAR(c["ryden"]["ac_eval_ms_mean"].get<double>(), 0.2, 1e-12);  // the uncapped samples
  EXPECT_NEAR(c["ryden"]["ac_eval_capped_ms_mean"].get<double>(), 0.002, 1e-12);
  EXPECT_NEAR(c["ryden"]["cloud_prep_ms_mean"].get<double>(), 0.05, 1e-12);
  EXPECT_NEAR(c["ryden"]["ac_eval_ms_max"].get<double>(), 0.3, 1e-12);
  EXPECT_EQ(c["ryden"]["ac_evaluations_sampled"], 2);
  // The paper's frequency with the uncapped evaluation and no registration: 1 / 0.2 ms.
  EXPECT_NEAR(c["ryden"]["frequency_hz"].get<double>(), 5000.0, 1e-6);
  EXPECT_NEAR(c["ryden"]["frequency_capped_hz"].get<double>(), 5e5, 1e-3);
}

TEST(Metrics, MarginCoverageCountsTheTicksWhoseModelErrorExceededTheMargin) {
  fe::RunInfo info;
  info.scenario = "dynamic-fast";
  info.d_safe = 0.010;
  fe::RunLog log(info);
  struct Row {
    double clear, model, margin;
  };
  // Within 30 mm: errors 1, 3, 5, 2 mm against margins 4, 4, 4, 1.5 mm -> 2 misses of 4; the tick
  // at 40 mm and the one without a margin do not count.
  const Row rows[] = {{0.015, 0.016, 0.004}, {0.012, 0.015, 0.004}, {0.020, 0.015, 0.004},
                      {0.011, 0.013, 0.0015}, {0.040, 0.050, 0.004}, {0.012, 0.020, fe::kNotMeasured}};
  double t = 0.0;
  for (const auto& r : rows) {
    fe::TickRecord k;
    k.t_s = (t += 0.001);
    k.clearance_true_m = r.clear;
    k.model_clearance_m = r.model;
    k.margin_m = r.margin;
    log.add(k);
  }
  fe::RunEnd end;
  end.termination = fe::Termination::Completed;
  end.run_time_s = t;
  log.finish(end);
  const auto m = log.metrics();
  EXPECT_EQ(m.margin_ticks, 4u);
  EXPECT_EQ(m.margin_miss_ticks, 2u);
  const json j = m.to_json();
  EXPECT_NEAR(j["margin_coverage_miss_fraction"].get<double>(), 0.5, 1e-15);
  // Per scenario, pooled over the ticks of every run.
  fe::StudySummary summary;
  summary.add(log);
  fe::RunInfo info2 = info;
  info2.run = 2;
  fe::RunLog clean(info2);
  for (const auto& k : log.ticks()) {
    fe::TickRecord c = k;
    c.margin_m = 0.01;  // covers every error, and gives the 6th tick (8 mm error) a margin too
    clean.add(c);
  }
  clean.finish(end);
  summary.add(clean);
  const json s = summary.to_json()["scenarios"]["dynamic-fast"]["ours"];
  EXPECT_NEAR(s["margin_coverage_miss_fraction"].get<double>(), 2.0 / 9.0, 1e-15);
  EXPECT_EQ(s["per_run"]["margin_coverage_miss_fraction"].size(), 2u);
}
