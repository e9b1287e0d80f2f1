// StudyConfig: defaults = the paper's Sec. III-F, YAML load/save round trip, error messages.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <string>

#include "frdac/experiment/ablation.hpp"
#include "frdac/experiment/config.hpp"
#include "frdac/experiment/deviations.hpp"
#include "frdac_test/temp_dir.hpp"

namespace fe = frdac::experiment;

namespace {


std::string error_of(const std::string& yaml) {
  try {
    (void)fe::parse_study_config(yaml, "test.yaml");
  } catch (const fe::ConfigError& e) {
    return e.what();
  }
  return "";
}

std::filesystem::path temp_dir(const std::string& name) {
  return frdac::test::fresh_temp_dir("config_" + name);
}

}  // namespace

TEST(StudyConfig, DefaultsAreThePapersParameters) {
  const auto c = fe::default_study_config();
  EXPECT_EQ(c.registration.n_m, 8000);
  EXPECT_EQ(c.registration.n_s, 8000);
  EXPECT_DOUBLE_EQ(c.registration.fpfh_search_radius, 0.02);
  EXPECT_DOUBLE_EQ(c.registration.fpfh_normal_radius, 0.06);
  EXPECT_DOUBLE_EQ(c.ours.dibs_stretch_factor, 1.2);
  EXPECT_DOUBLE_EQ(c.ours.ctg_radius, 0.005);
  EXPECT_DOUBLE_EQ(c.ours.d_safe, 0.010);
  EXPECT_DOUBLE_EQ(c.ryden.d_safe, 0.008);
  EXPECT_DOUBLE_EQ(c.ryden.proxy.r1, 0.00499);
  EXPECT_DOUBLE_EQ(c.ryden.proxy.r2, 0.00501);
  EXPECT_DOUBLE_EQ(c.ryden.proxy.r3, 0.01);
  EXPECT_DOUBLE_EQ(c.ryden.proxy.rf, 0.008);
  EXPECT_DOUBLE_EQ(c.ryden.proxy.theta, 1.0 * std::numbers::pi / 180.0);
  EXPECT_DOUBLE_EQ(c.ryden.proxy.stiffness, 600.0);
  EXPECT_EQ(c.ryden.cloud_points, 1000);
  EXPECT_EQ(c.controller.compliance, (std::array<double, 3>{1000, 1000, 1000}));
  EXPECT_DOUBLE_EQ(c.controller.dissipative.sigma0, 700.0);   // 0.7 N/mm
  EXPECT_DOUBLE_EQ(c.controller.dissipative.sigma1, 10.0);    // 0.01 N s/mm
  EXPECT_DOUBLE_EQ(c.controller.dissipative.coulomb_force, 10.5);
  EXPECT_DOUBLE_EQ(c.controller.dissipative.transition, 0.002);
  EXPECT_DOUBLE_EQ(c.controller.dissipative.phi_min, 80.0 * std::numbers::pi / 180.0);
  EXPECT_DOUBLE_EQ(c.controller.dissipative.phi_max, 110.0 * std::numbers::pi / 180.0);
  EXPECT_DOUBLE_EQ(c.surgeon.virtual_surgeon.stride_max, 0.002);
  EXPECT_EQ(c.runs_per_level, 12);  // the paper's 4, tripled for the checks' Welch tests
  EXPECT_EQ(c.deformation.mixed_switch, "progress");
  EXPECT_TRUE(c.registration.tracker.refine_similarity);
  EXPECT_TRUE(c.loop.supervisor.enabled);
  EXPECT_EQ(c.ryden.proxy.max_iterations, 200);
  EXPECT_EQ(c.ryden.uncapped_sample_every, 10);
  EXPECT_TRUE(c.loop.single_loop_periods_from.empty());
  EXPECT_DOUBLE_EQ(c.timeout, 180.0);
  EXPECT_DOUBLE_EQ(c.loop.haptic_rate_hz, 1000.0);
  EXPECT_DOUBLE_EQ(c.loop.camera_rate_hz, 10.0);
  EXPECT_FALSE(c.loop.paper_faithful_single_loop);
  EXPECT_DOUBLE_EQ(c.loop.single_loop_period_ours, 0.023);   // Table I: 16 + 7 ms
  EXPECT_DOUBLE_EQ(c.loop.single_loop_period_ryden, 0.028);  // Table I: 28 ms
  EXPECT_EQ(c.phantom.procedural.triangles, 122806u);
  ASSERT_EQ(c.scenarios.size(), 8u);  // the paper's four, then their teleoperated twins
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(c.scenarios[i].mode, "virtual-surgeon");
    EXPECT_EQ(c.scenarios[i + 4].mode, "teleop");
    EXPECT_EQ(c.scenarios[i + 4].name, "teleop-" + c.scenarios[i].name);
    EXPECT_EQ(c.scenarios[i + 4].deformation, c.scenarios[i].deformation);
    EXPECT_EQ(c.scenarios[i + 4].reference, c.scenarios[i].reference);
    EXPECT_EQ(c.scenarios[i + 4].epsilon, c.scenarios[i].epsilon);
  }
  EXPECT_EQ(c.scenarios[0].name, "static");
  EXPECT_EQ(c.scenarios[1].name, "dynamic-slow");
  EXPECT_EQ(c.scenarios[2].name, "dynamic-fast");
  EXPECT_EQ(c.scenarios[3].name, "dynamic-mixed");
  const auto& st = c.scenarios[0];
  EXPECT_DOUBLE_EQ(st.epsilon, 0.008);
  EXPECT_DOUBLE_EQ(st.d_n, 0.01);
  EXPECT_EQ(st.n_full, 72);
  EXPECT_EQ(fe::effective_runs(c, st), 12);
  for (std::size_t i = 1; i < 4; ++i) {
    EXPECT_DOUBLE_EQ(c.scenarios[i].epsilon, 0.015);
    EXPECT_DOUBLE_EQ(c.scenarios[i].d_n, 0.02);
    EXPECT_EQ(fe::effective_runs(c, c.scenarios[i]), 12);
  }
  EXPECT_EQ(c.methods, (std::vector<fe::Method>{fe::Method::Ours, fe::Method::Ryden}));
  EXPECT_EQ(fe::validate(c), "");
}

TEST(StudyConfig, ShippedStudyYamlIsExactlyTheDefaults) {
  const std::filesystem::path file = std::filesystem::path(FRDAC_SOURCE_DIR) / "config" / "study.yaml";
  ASSERT_TRUE(std::filesystem::exists(file)) << file;
  const auto c = fe::load_study_config(file.string());
  EXPECT_TRUE(c == fe::default_study_config()) << "config/study.yaml drifted from default_study_config()";
}

TEST(StudyConfig, ShippedPaperLoopYamlIsTheDefaultsInThePapersLoop) {
  // config/study-paper-loop.yaml (scripts/study runs it): the default study in the paper's single
  // loop at the Table I periods with 1 mm steps and the paper's run counts (4 per level, one static
  // trial) on a 0.1 ms world step, nothing else changed.
  const std::filesystem::path file = std::filesystem::path(FRDAC_SOURCE_DIR) / "config" / "study-paper-loop.yaml";
  ASSERT_TRUE(std::filesystem::exists(file)) << file;
  const auto c = fe::load_study_config(file.string());
  EXPECT_EQ(fe::validate(c), "");
  EXPECT_TRUE(c.loop.paper_faithful_single_loop);
  EXPECT_DOUBLE_EQ(c.loop.single_loop_period_ours, 0.023);
  EXPECT_DOUBLE_EQ(c.loop.single_loop_period_ryden, 0.028);
  EXPECT_DOUBLE_EQ(c.surgeon.virtual_surgeon.stride_max, 0.001);
  EXPECT_EQ(c.surgeon.virtual_surgeon.hybrid.constrained_step, fe::ConstrainedStep::unit_mm);
  auto expected = fe::default_study_config();
  expected.loop.paper_faithful_single_loop = true;
  expected.surgeon.virtual_surgeon.stride_max = 0.001;
  expected.surgeon.virtual_surgeon.hybrid.constrained_step = fe::ConstrainedStep::unit_mm;
  expected.runs_per_level = 4;
  expected.scenarios.resize(4);  // the virtual-surgeon scenarios: the replay is about the loop rate
  expected.scenarios[0].runs = 1;
  expected.loop.world_dt = 0.0001;
  EXPECT_TRUE(c == expected) << "config/study-paper-loop.yaml changes more than the loop and the step";
}

TEST(StudyConfig, AKeyGivenTwiceIsAnErrorAtAnyDepth) {
  EXPECT_NE(error_of("seed: 3\nseed: 4\n").find("test.yaml:2: key 'seed' is given twice (first at line 1)"), std::string::npos);
  EXPECT_NE(error_of("ours:\n  d_safe_m: 0.01\n  d_safe_m: 0.02\n").find("key 'd_safe_m' is given twice"), std::string::npos);
  EXPECT_NE(error_of("scenarios:\n  - {name: a, base: static, d_n_m: 0.01, d_n_m: 0.02}\n").find("given twice"),
            std::string::npos);
  EXPECT_EQ(error_of("seed: 3\nours: {d_safe_m: 0.01}\n"), "");
  EXPECT_THROW(fe::check_unique_keys("a: 1\na: 2\n", "x.yaml"), fe::ConfigError);
  // A list as a key: a ConfigError from every loader, the ablation's included (not yaml-cpp's own).
  EXPECT_THROW(fe::check_unique_keys("[a, b]: 1\n", "x.yaml"), fe::ConfigError);
  EXPECT_THROW((void)fe::parse_ablation("ablation:\n  - {name: a, set: {[x]: 1}}\n", "x.yaml"), fe::ConfigError);
}

TEST(StudyConfig, OnlyRegularFilesAreRead) {
  const auto dir = temp_dir("special");
  EXPECT_THROW((void)fe::load_study_config(dir.string()), fe::ConfigError);  // a directory
  EXPECT_THROW((void)fe::load_study_config((dir / "missing.yaml").string()), fe::ConfigError);
  std::ofstream((dir / "empty.yaml").string()).close();
  EXPECT_EQ(fe::load_study_config((dir / "empty.yaml").string()).seed, fe::default_study_config().seed);  // empty = defaults
}

TEST(StudyConfig, EmptyDocumentGivesDefaults) {
  EXPECT_TRUE(fe::parse_study_config("") == fe::default_study_config());
  EXPECT_TRUE(fe::parse_study_config("# only a comment\n") == fe::default_study_config());
}

TEST(StudyConfig, OmittedKeysKeepDefaults) {
  const auto c = fe::parse_study_config("ours:\n  d_safe_m: 0.015\nseed: 42\n");
  EXPECT_DOUBLE_EQ(c.ours.d_safe, 0.015);
  EXPECT_EQ(c.seed, 42u);
  EXPECT_DOUBLE_EQ(c.ours.ctg_radius, 0.005);  // sibling untouched
  EXPECT_DOUBLE_EQ(c.ryden.d_safe, 0.008);
  EXPECT_EQ(c.scenarios.size(), 8u);
}

TEST(StudyConfig, SaveLoadRoundTripIsExact) {
  auto c = fe::default_study_config();
  c.seed = 123456789012345ull;
  c.noise_scale = 0.3;
  c.methods = {fe::Method::Ryden};
  c.ours.d_safe = 0.1 + 0.2;  // not exactly representable in short decimal
  c.ryden.proxy.theta = (1.234567 + 1e-12) * (std::numbers::pi / 180.0);  // not a short decimal in degrees
  c.controller.compliance = {1000.0, 2000.5, 1.0 / 3.0};
  c.surgeon.virtual_surgeon.hybrid.constrained_step = fe::ConstrainedStep::compliance_clipped;
  c.camera.sensor.hfov_deg = 56.58840398;
  c.loop.paper_faithful_single_loop = true;
  c.loop.single_loop_period_ryden = 0.031;
  c.phantom.source = "/data/my \"aorta\".ply";
  c.phantom.unit = "mm";
  c.scenarios.resize(2);
  c.scenarios[1].runs = 3;
  c.scenarios[1].seeds = {7, 8, 9};
  fe::ScenarioConfig custom = *fe::builtin_scenario("dynamic-fast");
  custom.name = "dynamic-super-fast";
  custom.deformation = "super-fast";
  custom.d_safe_ours = 0.015;
  c.scenarios.push_back(custom);
  ASSERT_EQ(fe::validate(c), "");

  const auto dir = temp_dir("roundtrip");
  const std::string path = (dir / "effective.yaml").string();
  fe::save_yaml(c, path);
  const auto back = fe::load_study_config(path);
  EXPECT_TRUE(back == c) << fe::to_yaml(back);
  EXPECT_EQ(back.scenarios[2].name, "dynamic-super-fast");
  EXPECT_EQ(back.phantom.source, c.phantom.source);
  EXPECT_EQ(fe::to_yaml(back), fe::to_yaml(c));
  std::filesystem::remove_all(dir);
}

TEST(StudyConfig, UnknownKeysAreNamedWithTheirPath) {
  auto e = error_of("ours:\n  d_saf_m: 0.01\n");
  EXPECT_NE(e.find("test.yaml:2"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key 'ours.d_saf_m'"), std::string::npos) << e;
  e = error_of("seeed: 3\n");
  EXPECT_NE(e.find("unknown key 'seeed'"), std::string::npos) << e;
  e = error_of("scenarios:\n  static:\n    epsilon: 0.01\n");
  EXPECT_NE(e.find("unknown key 'scenarios.static.epsilon'"), std::string::npos) << e;
  e = error_of("deformation:\n  slow:\n    amplitude_m: 0.01\n");
  EXPECT_NE(e.find("unknown key 'deformation.slow.amplitude_m'"), std::string::npos) << e;
}

TEST(StudyConfig, BadValuesNameKeyAndValue) {
  struct Case { const char* yaml; const char* expected; };
  const Case cases[] = {
      {"ours:\n  d_safe_m: -0.01\n", "key 'ours.d_safe_m': value '-0.01' must be > 0"},
      {"ours:\n  d_safe_m: abc\n", "key 'ours.d_safe_m': value 'abc' is not a number"},
      {"timeout_s: .inf\n", "key 'timeout_s': value '.inf' is not finite"},
      {"runs_per_level: 2.5\n", "key 'runs_per_level': value '2.5' is not an integer"},
      {"runs_per_level: 0\n", "key 'runs_per_level': value '0' must be >= 1"},
      {"seed: -4\n", "key 'seed': value '-4' is not a non-negative integer"},
      {"methods: [ours, rydn]\n", "key 'methods[1]': value 'rydn' is not a method"},
      {"methods: [ours, ours]\n", "key 'methods': value 'ours' is listed twice"},
      {"loop:\n  paper_faithful_single_loop: maybe\n", "key 'loop.paper_faithful_single_loop': value 'maybe' is not a boolean"},
      {"loop:\n  single_loop_period_ours_s: 0.0005\n", "key 'loop.single_loop_period_ours_s': value '5e-04' must be a whole multiple of loop.world_dt_s"},
      {"loop:\n  single_loop_period_ryden_s: 0.0235\n", "key 'loop.single_loop_period_ryden_s': value '0.0235' must be a whole multiple of loop.world_dt_s"},
      {"loop:\n  single_loop_period_ryden_s: 0\n", "key 'loop.single_loop_period_ryden_s': value '0' must be > 0"},
      {"scenarios:\n  static: {reference: Ref2}\n", "key 'scenarios.static.reference': value 'Ref2' is not one of: ref1, ref2"},
      {"camera:\n  standoff_m: 1.5\n", "key 'camera.standoff_m': value '1.5' must lie within [camera.min_range_m, camera.max_range_m]"},
      {"surgeon:\n  constrained_step: long\n", "key 'surgeon.constrained_step': value 'long' is not one of"},
      {"controller:\n  compliance: [1, 2]\n", "key 'controller.compliance': value '<sequence>' must be a list of 3 numbers"},
      {"controller:\n  min_motion_angle_deg: 120\n", "key 'controller.max_motion_angle_deg': value '110' must be > controller.min_motion_angle_deg"},
      {"ryden:\n  r2_m: 0.004\n", "key 'ryden.r2_m': value '0.004' must be > ryden.r1_m"},
      {"scenarios:\n  static:\n    deformation: wobbly\n", "key 'scenarios.static.deformation': value 'wobbly' is not one of"},
      {"scenarios:\n  static:\n    runs: 2\n    seeds: [1]\n", "key 'scenarios.static.seeds': value '1 seeds' must list exactly one seed per run (2)"},
      {"scenarios:\n  my-test:\n    runs: 2\n", "'my-test' is not a built-in scenario"},
      {"scenarios:\n  my-test:\n    base: nope\n", "key 'scenarios.my-test.base': value 'nope' is not a built-in scenario"},
      {"scenarios:\n  Bad Name:\n    base: static\n", "value 'Bad Name' is not a valid name"},
      {"ours: 3\n", "key 'ours': expected a map"},
      {"- a\n- b\n", "the document must be a YAML map"},
      {"ours: {d_safe_m: [1, 2\n", "YAML syntax error"},
      {"phantom:\n  triangles: 7\n", "key 'phantom.triangles': value '7' must be an even number"},
  };
  for (const auto& c : cases) {
    const std::string e = error_of(c.yaml);
    EXPECT_NE(e.find(c.expected), std::string::npos) << "yaml:\n" << c.yaml << "error: " << e;
    EXPECT_EQ(e.rfind("test.yaml", 0), 0u) << "error must start with the origin: " << e;
  }
}

TEST(StudyConfig, MissingFileIsAConfigError) {
  EXPECT_THROW((void)fe::load_study_config("/nonexistent/dir/study.yaml"), fe::ConfigError);
  EXPECT_THROW(fe::save_yaml(fe::default_study_config(), "/nonexistent/dir/out.yaml"), fe::ConfigError);
}

TEST(StudyConfig, ScenariosReplaceTheListAndCustomNamesUseBase) {
  const auto c = fe::parse_study_config(
      "scenarios:\n"
      "  dynamic-mixed:\n"
      "    runs: 2\n"
      "  mixed-d15:\n"
      "    base: dynamic-mixed\n"
      "    d_safe_ours_m: 0.015\n"
      "  static:\n");
  ASSERT_EQ(c.scenarios.size(), 3u);
  EXPECT_EQ(c.scenarios[0].name, "dynamic-mixed");  // file order is run order
  EXPECT_EQ(c.scenarios[0].runs, 2);
  EXPECT_EQ(c.scenarios[1].name, "mixed-d15");
  EXPECT_EQ(c.scenarios[1].deformation, "mixed");
  EXPECT_DOUBLE_EQ(c.scenarios[1].epsilon, 0.015);
  EXPECT_EQ(c.scenarios[2].name, "static");
  EXPECT_DOUBLE_EQ(c.scenarios[2].epsilon, 0.008);
  EXPECT_DOUBLE_EQ(fe::effective_d_safe(c, c.scenarios[1], fe::Method::Ours), 0.015);
  EXPECT_DOUBLE_EQ(fe::effective_d_safe(c, c.scenarios[1], fe::Method::Ryden), 0.008);
  EXPECT_DOUBLE_EQ(fe::effective_d_safe(c, c.scenarios[2], fe::Method::Ours), 0.010);
  EXPECT_EQ(fe::effective_runs(c, c.scenarios[1]), 12);  // runs: 0 -> runs_per_level
  EXPECT_NE(fe::find_scenario(c, "mixed-d15"), nullptr);
  EXPECT_EQ(fe::find_scenario(c, "dynamic-slow"), nullptr);
}

TEST(StudyConfig, RunSeedsAreDeterministicDistinctAndOverridable) {
  auto c = fe::default_study_config();
  const auto& slow = c.scenarios[1];
  const auto& fast = c.scenarios[2];
  EXPECT_EQ(fe::run_seed(c, slow, 1), fe::run_seed(c, slow, 1));
  EXPECT_NE(fe::run_seed(c, slow, 1), fe::run_seed(c, slow, 2));
  EXPECT_NE(fe::run_seed(c, slow, 1), fe::run_seed(c, fast, 1));
  const auto s1 = fe::run_seed(c, slow, 1);
  c.seed = 2;
  EXPECT_NE(fe::run_seed(c, c.scenarios[1], 1), s1);
  c.scenarios[1].seeds = {11, 22, 33, 44};
  EXPECT_EQ(fe::run_seed(c, c.scenarios[1], 3), 33u);
}

TEST(StudyConfig, MethodNames) {
  EXPECT_EQ(fe::method_name(fe::Method::Ours), "ours");
  EXPECT_EQ(fe::method_name(fe::Method::Ryden), "ryden");
  EXPECT_EQ(fe::parse_method("ryden"), fe::Method::Ryden);
  EXPECT_FALSE(fe::parse_method("Ryden").has_value());
}

TEST(StudyConfig, LoopPeriodsComeFromTheMeasuredCosts) {
  const auto dir = temp_dir("periods");
  const auto summary = (dir / "summary.json").string();
  std::ofstream(summary) << R"({"costs": {"ours": {"registration_ms_mean": 1.63, "ac_eval_ms_mean": 0.0071},
                                         "ryden": {"registration_ms_mean": null, "cloud_prep_ms_mean": 0.117,
                                                   "ac_eval_ms_mean": 0.156}}})";
  auto c = fe::default_study_config();
  c.loop.paper_faithful_single_loop = true;
  c.loop.world_dt = 0.0001;
  // Without a source the configured (paper) periods stay, labelled "config".
  const auto same = fe::resolve_loop_periods(c);
  EXPECT_EQ(same.source, "config");
  EXPECT_DOUBLE_EQ(c.loop.single_loop_period_ours, 0.023);
  c.loop.single_loop_periods_from = summary;
  const auto p = fe::resolve_loop_periods(c);
  EXPECT_EQ(p.source, "measured");
  EXPECT_EQ(p.from, summary);
  // ours: registration + AC evaluation; Rydén: cloud preparation + AC evaluation, no registration.
  EXPECT_NEAR(p.ours_measured_s, 1.6371e-3, 1e-12);
  EXPECT_NEAR(p.ryden_measured_s, 0.273e-3, 1e-12);
  // Rounded up to whole 0.1 ms world steps, and in force in the config.
  EXPECT_NEAR(c.loop.single_loop_period_ours, 1.7e-3, 1e-12);
  EXPECT_NEAR(c.loop.single_loop_period_ryden, 0.3e-3, 1e-12);
  EXPECT_EQ(fe::validate(c), "");
  EXPECT_EQ(fe::loop_period(c, fe::Method::Ours), c.loop.single_loop_period_ours);
  // A missing file, a file without costs, and a non-numeric cost are errors that say so.
  auto bad = [&](const std::string& text) {
    const auto f = (dir / "bad.json").string();
    std::ofstream(f) << text;
    auto b = c;
    b.loop.single_loop_periods_from = f;
    try {
      (void)fe::resolve_loop_periods(b);
    } catch (const fe::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(bad("{}").find("has no costs.ours"), std::string::npos);
  EXPECT_NE(bad("not json").find("not a JSON file"), std::string::npos);
  EXPECT_NE(bad(R"({"costs": {"ours": {"registration_ms_mean": "x", "ac_eval_ms_mean": 1}, "ryden": {}}})").find("not a number"),
            std::string::npos);
  EXPECT_NE(bad(R"({"costs": {"ours": {"registration_ms_mean": 1, "ac_eval_ms_mean": 1}, "ryden": {}}})")
                .find("costs.ryden.ac_eval_ms_mean is missing"),
            std::string::npos);
  auto missing = c;
  missing.loop.single_loop_periods_from = (dir / "nope.json").string();
  EXPECT_THROW((void)fe::resolve_loop_periods(missing), fe::ConfigError);
}

TEST(StudyConfig, AblationVariantsMergeOntoTheBase) {
  const std::string text = R"(methods: [ours]
runs_per_level: 2
ours: {engage_margin_m: 0.004}
ablation:
  - name: paper
    description: the paper
    set: {ours: {engage_margin_m: 0, predict_motion: false}, loop: {supervisor: false}}
  - name: all
    set: {}
)";
  EXPECT_TRUE(fe::has_ablation(text));
  EXPECT_FALSE(fe::has_ablation("methods: [ours]\n"));
  const auto v = fe::parse_ablation(text, "abl.yaml");
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].name, "paper");
  EXPECT_EQ(v[0].description, "the paper");
  EXPECT_EQ(v[0].config.ours.engage_margin, 0.0);
  EXPECT_FALSE(v[0].config.ours.predict_motion);
  EXPECT_FALSE(v[0].config.loop.supervisor.enabled);
  EXPECT_EQ(v[0].config.runs_per_level, 2);  // the base's keys stay
  EXPECT_EQ(v[1].config.ours.engage_margin, 0.004);
  EXPECT_TRUE(v[1].config.ours.predict_motion);
  EXPECT_EQ(v[1].config.methods, (std::vector<fe::Method>{fe::Method::Ours}));
  auto error = [](const std::string& t) {
    try {
      (void)fe::parse_ablation(t, "abl.yaml");
    } catch (const fe::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error("ablation: []\n").find("non-empty list"), std::string::npos);
  EXPECT_NE(error("ablation:\n  - {name: a}\n  - {name: a}\n").find("duplicate name 'a'"), std::string::npos);
  EXPECT_NE(error("ablation:\n  - {name: 'A b'}\n").find("[a-z0-9_-]"), std::string::npos);
  EXPECT_NE(error("ablation:\n  - {name: a, sett: {}}\n").find("unknown key 'sett'"), std::string::npos);
  EXPECT_NE(error("ablation:\n  - {name: a, set: {ours: {d_saf_m: 1}}}\n").find("ours.d_saf_m"), std::string::npos);
}

TEST(StudyConfig, ShippedAblationRunsThePapersMethodThenEachAddition) {
  const std::filesystem::path file = std::filesystem::path(FRDAC_SOURCE_DIR) / "config" / "study-ablation.yaml";
  ASSERT_TRUE(std::filesystem::exists(file)) << file;
  std::ifstream in(file);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto v = fe::parse_ablation(text, file.string());
  ASSERT_GE(v.size(), 3u);
  EXPECT_EQ(v.front().name, "paper");
  EXPECT_EQ(v.back().name, "all");
  const auto& paper = v.front().config;
  EXPECT_FALSE(paper.ours.bound.enabled);
  EXPECT_EQ(paper.ours.engage_margin, 0.0);
  EXPECT_FALSE(paper.ours.predict_motion);
  EXPECT_FALSE(paper.loop.supervisor.enabled);
  EXPECT_FALSE(paper.registration.tracker.refine_similarity);
  // "all" is the default ours.
  auto expected = fe::default_study_config();
  const auto& all = v.back().config;
  EXPECT_EQ(all.ours.bound.enabled, expected.ours.bound.enabled);
  EXPECT_EQ(all.ours.engage_margin, expected.ours.engage_margin);
  EXPECT_EQ(all.ours.predict_motion, expected.ours.predict_motion);
  EXPECT_EQ(all.loop.supervisor.enabled, expected.loop.supervisor.enabled);
  EXPECT_EQ(all.registration.tracker.refine_similarity, expected.registration.tracker.refine_similarity);
  // The paper's method lists none of our additions as a deviation; the default lists each of them.
  auto keys = [](const fe::StudyConfig& c) {
    std::vector<std::string> k;
    for (const auto& d : fe::deviations(c)) k.push_back(d["key"].get<std::string>());
    return k;
  };
  const auto kp = keys(paper), kd = keys(fe::default_study_config());
  for (const char* addition : {"ours.error_bound", "ours.predict_motion", "loop.supervisor", "registration.dense_refinement"}) {
    EXPECT_EQ(std::count(kp.begin(), kp.end(), addition), 0) << addition;
    EXPECT_EQ(std::count(kd.begin(), kd.end(), addition), 1) << addition;
  }
  EXPECT_EQ(std::count(kd.begin(), kd.end(), "ryden.max_iterations"), 1);
  EXPECT_EQ(std::count(kp.begin(), kp.end(), "ours.engage_margin_m"), 0);
}
