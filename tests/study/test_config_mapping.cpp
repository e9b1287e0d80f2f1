// Each parameter once: a study section that is a stage's own config (or splices one in) hands every
// parameter of the stage's field list to the stage, with no mapping line per parameter.
#include <gtest/gtest.h>

#include <cstdint>
#include <numbers>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "frdac/experiment/config.hpp"
#include "frdac/study/config_mapping.hpp"

namespace {

namespace fe = frdac::experiment;
namespace fm = frdac::study::mapping;

/// The values of a struct's listed parameters, in list order, as text (doubles exactly).
template <class Config>
std::vector<std::string> listed_values(const Config& c) {
  std::vector<std::string> out;
  visit_fields(c, [&](const char* key, const auto& m, const char*, auto&&...) {
    using M = std::decay_t<decltype(m)>;
    std::ostringstream s;
    s.precision(17);
    if constexpr (std::is_enum_v<M>) s << static_cast<int>(m);
    else if constexpr (std::is_same_v<M, std::string>) s << m;
    else s << m;
    out.push_back(std::string(key) + "=" + s.str());
  });
  return out;
}

// Non-default values for parameters of every spliced stage config, given as a user would.
const char* kYaml = R"(
camera:
  width_px: 320
  sigma_z_500_m: 0.0005
  flying_blend_probability: 0.25
robot:
  tau_s: 0.05
  jitter_m: 0.0001
ryden:
  theta_deg: 2
  max_iterations: 77
controller:
  sigma0_n_per_m: 500
  min_motion_angle_deg: 70
ours:
  error_bound_sigma: 2.5
  residual_radius_m: 0.02
  robot_tip_rms_m: 0.0025
surgeon:
  stride_max_m: 0.003
  constrained_step: unit-mm
registration:
  dense_refinement: false
loop:
  supervisor: false
deformation:
  mixed_switch: time
  mixed_segment_s: 50
calibration:
  pairs: 30
teleop:
  scale: 0.3
  mtm_mass_kg: 0.3
  tremor_rms_m: 0.0002
)";

TEST(ConfigMapping, EveryListedStageParameterReachesItsStage) {
  const fe::StudyConfig c = fe::parse_study_config(kYaml);
  const fe::ScenarioConfig& sc = *fe::find_scenario(c, "teleop-dynamic-fast");
  // The values read are the stage's own members (radians for the angles).
  EXPECT_EQ(c.camera.sensor.width, 320);
  EXPECT_EQ(c.ryden.proxy.max_iterations, 77u);
  EXPECT_EQ(c.ryden.proxy.theta, 2.0 * (std::numbers::pi / 180.0));
  EXPECT_EQ(c.controller.dissipative.phi_min, 70.0 * (std::numbers::pi / 180.0));
  EXPECT_EQ(c.teleop.hand.tremor_rms, 0.0002);

  // Every listed parameter arrives unchanged (noise_scale 1 leaves the noise terms as given).
  EXPECT_EQ(listed_values(fm::camera_config(c, 7)), listed_values(c.camera.sensor));
  EXPECT_EQ(listed_values(fm::psm_config(c, 7)), listed_values(c.robot.arm));
  const frdac::pipeline::PipelineConfig ours = fm::pipeline_config(c, sc, fe::Method::Ours);
  const frdac::pipeline::PipelineConfig ryden = fm::pipeline_config(c, sc, fe::Method::Ryden);
  EXPECT_EQ(listed_values(ryden.ryden), listed_values(c.ryden.proxy));
  EXPECT_EQ(listed_values(ours.controller), listed_values(c.controller.dissipative));
  EXPECT_EQ(listed_values(ours.bound), listed_values(c.ours.bound));
  EXPECT_EQ(listed_values(ours.teleop), listed_values(c.teleop.console));
  EXPECT_EQ(listed_values(ours.surgeon), listed_values(c.surgeon.virtual_surgeon));
  EXPECT_EQ(listed_values(ours.registration), listed_values(c.registration.tracker));
  EXPECT_EQ(listed_values(ours.supervisor), listed_values(c.loop.supervisor));
  EXPECT_EQ(listed_values(fm::deformation_config(c, sc, frdac::TriangleMesh{})), listed_values(c.deformation.model));
  EXPECT_EQ(c.calibration.pairs, 30);
  EXPECT_TRUE(ours.teleop.enabled);  // the scenario's mode, not a parameter
  EXPECT_FALSE(ryden.bound.enabled);  // the bound is ours'
}

TEST(ConfigMapping, TheStudysOwnRulesStayOnTop) {
  fe::StudyConfig c = fe::default_study_config();
  c.noise_scale = 2.0;
  const auto cam = fm::camera_config(c, 3);
  EXPECT_EQ(cam.sigma_z_ref, 2.0 * c.camera.sensor.sigma_z_ref);  // the study scales every noise SD
  EXPECT_EQ(cam.seed, 3u);
  const auto arm = fm::psm_config(c, 3);
  EXPECT_EQ(arm.bias_rms, 2.0 * c.robot.arm.bias_rms);
  EXPECT_EQ(arm.dt, c.loop.world_dt);
  EXPECT_EQ(arm.tool_radius, c.ours.ctg_radius);
  const auto p = fm::pipeline_config(c, *fe::find_scenario(c, "dynamic-fast"), fe::Method::Ours);
  EXPECT_EQ(p.bound.robot_tip_rms, c.robot.arm.bias_rms * 2.0);  // ours.robot_tip_rms_m 0: the arm's bias
  EXPECT_EQ(p.bound.give, c.controller.dissipative.transition);
  EXPECT_EQ(p.controller.d_safe, fe::engage_distance(c, *fe::find_scenario(c, "dynamic-fast"), fe::Method::Ours));
}

TEST(ConfigMapping, AnglesReadInDegreesWriteBackToTheSameRadians) {
  fe::StudyConfig c = fe::default_study_config();
  c.ryden.proxy.theta = 1.234567 * (std::numbers::pi / 180.0);
  c.controller.dissipative.phi_max = 100.5 * (std::numbers::pi / 180.0);
  const std::string yaml = fe::to_yaml(c);
  EXPECT_NE(yaml.find("theta_deg: 1.234567"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("max_motion_angle_deg: 100.5"), std::string::npos);
  EXPECT_TRUE(fe::parse_study_config(yaml) == c);
}

}  // namespace
