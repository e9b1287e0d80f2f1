/// @file config_yaml.cpp
/// to_yaml / save_yaml: the effective study config as commented YAML that parses back to it.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>
#include <string>

#include "frdac/core/io.hpp"
#include "frdac/experiment/config.hpp"
#include "frdac/experiment/config_text.hpp"

namespace frdac::experiment {
using detail::deg_of;
using detail::fmt_double;
using detail::kDeg;

namespace {

// ------------------------------------------------------------------------------------------------
// Writing.

class YamlWriter {
 public:
  void line(int indent, const std::string& key, const std::string& value, const std::string& comment) {
    std::string l(static_cast<std::size_t>(indent) * 2, ' ');
    l += key + ":";
    if (!value.empty()) l.append(" ").append(value);
    if (!comment.empty()) {
      if (l.size() < 44) l.resize(44, ' ');
      l.append("  # ").append(comment);
    }
    out_ << l << "\n";
  }
  void num(int indent, const std::string& key, double v, const std::string& comment) {
    line(indent, key, fmt_double(v), comment);
  }
  void num(int indent, const std::string& key, int v, const std::string& comment) {
    line(indent, key, std::to_string(v), comment);
  }
  void flag(int indent, const std::string& key, bool v, const std::string& comment) {
    line(indent, key, v ? "true" : "false", comment);
  }
  void str(int indent, const std::string& key, const std::string& v, const std::string& comment) {
    line(indent, key, quote(v), comment);
  }
  void raw(const std::string& s) { out_ << s; }
  [[nodiscard]] std::string text() const { return out_.str(); }

  /// A YAML double-quoted scalar that reads back as `v`: '"', '\\' and every control character are
  /// escaped (a raw line break inside quotes would be folded into a space when read back).
  static std::string quote(const std::string& v) {
    std::string q = "\"";
    for (const char ch : v) {
      const auto u = static_cast<unsigned char>(ch);
      if (ch == '"' || ch == '\\') {
        q += '\\';
        q += ch;
      } else if (u < 0x20 || u == 0x7f) {
        q += fmt::format("\\x{:02x}", u);
      } else {
        q += ch;
      }
    }
    return q + "\"";
  }

 private:
  std::ostringstream out_;
};

}  // namespace

std::string to_yaml(const StudyConfig& c) {
  YamlWriter w;
  w.raw("# frdac study configuration (effective values). SI units; the unit is in each key name.\n");
  w.line(0, "seed", std::to_string(c.seed), "base seed; per-run seeds derived from it");
  w.num(0, "runs_per_level", c.runs_per_level, "runs per method for scenarios with runs: 0");
  w.num(0, "timeout_s", c.timeout, "[s] simulated run timeout");
  w.num(0, "noise_scale", c.noise_scale, "multiplies every noise SD");
  std::string methods = "[";
  for (std::size_t i = 0; i < c.methods.size(); ++i) methods += (i ? ", " : "") + std::string(method_name(c.methods[i]));
  w.line(0, "methods", methods + "]", "ours | ryden");
  w.line(0, "scenarios", "", "name -> settings, in run order");
  for (const auto& s : c.scenarios) {
    w.line(1, s.name, "", "");
    if (!builtin_scenario(s.name)) {
      w.str(2, "base", s.deformation == "static" ? "static" : "dynamic-slow", "defaults for omitted keys");
    }
    w.str(2, "mode", s.mode, "virtual-surgeon | teleop");
    w.str(2, "deformation", s.deformation, "static | slow | fast | super-fast | mixed");
    w.str(2, "reference", s.reference, "reference trajectory label");
    w.num(2, "d_n_m", s.d_n, "[m] circle offset along its normal");
    w.num(2, "n_full", s.n_full, "reference points");
    w.num(2, "epsilon_m", s.epsilon, "[m] target reached when |P_tar - P_tip| < epsilon");
    w.flag(2, "reach_when_blocked", s.reach_when_blocked,
           "also reached behind an engaged constraint within epsilon across its normal");
    w.num(2, "runs", s.runs, "runs per method; 0 = runs_per_level");
    w.num(2, "d_safe_ours_m", s.d_safe_ours, "[m] 0 = ours.d_safe_m");
    w.num(2, "d_safe_ryden_m", s.d_safe_ryden, "[m] 0 = ryden.d_safe_m");
    std::string seeds = "[";
    for (std::size_t i = 0; i < s.seeds.size(); ++i) seeds += (i ? ", " : "") + std::to_string(s.seeds[i]);
    w.line(2, "seeds", seeds + "]", "explicit per-run seeds; [] = derived");
  }
  w.line(0, "phantom", "", "");
  w.str(1, "source", c.phantom.source, "procedural | mesh path");
  w.str(1, "unit", c.phantom.unit, "unit of a mesh file: m | mm");
  w.num(1, "triangles", c.phantom.triangles, "AC mesh polygons");
  w.line(0, "deformation", "", "");
  w.str(1, "profile", c.deformation.profile, "sine | breathing | pump");
  for (auto [name, lv] : {std::pair<const char*, const DeformationLevelConfig*>{"slow", &c.deformation.slow},
                          {"fast", &c.deformation.fast}, {"super-fast", &c.deformation.super_fast}}) {
    w.line(1, name, "", "");
    w.num(2, "magnitude_m", lv->magnitude, "[m] measured surface-distance range");
    w.num(2, "frequency_hz", lv->frequency_hz, "[Hz] pump rate");
  }
  w.str(1, "mixed_switch", c.deformation.mixed_switch, "progress (thirds of the targets) | time (mixed_segment_s)");
  w.num(1, "mixed_segment_s", c.deformation.mixed_segment_s, "[s] mixed_switch: time: per slow / fast segment");
  w.line(0, "registration", "", "");
  w.num(1, "n_m", c.registration.n_m, "camera cloud downsample count");
  w.num(1, "n_s", c.registration.n_s, "model cloud downsample count");
  w.num(1, "fpfh_search_radius_m", c.registration.fpfh_search_radius, "[m]");
  w.num(1, "fpfh_normal_radius_m", c.registration.fpfh_normal_radius, "[m]");
  w.flag(1, "fpfh_first_round_only", c.registration.fpfh_first_round_only, "reuse correspondences");
  w.flag(1, "affine_refinement", c.registration.affine_refinement, "12-dof affine after the similarity (beyond the paper)");
  w.flag(1, "nonrigid", c.registration.nonrigid, "BCPD++ non-rigid field per frame (beyond the paper)");
  w.flag(1, "dense_refinement", c.registration.dense_refinement, "dense similarity ICP after each frame's robust solve (beyond the paper)");
  w.line(0, "ours", "", "");
  w.num(1, "dibs_stretch_factor", c.ours.dibs_stretch_factor, "");
  w.num(1, "ctg_radius_m", c.ours.ctg_radius, "[m]");
  w.num(1, "ctg_length_m", c.ours.ctg_length, "[m]");
  w.num(1, "engage_margin_m", c.ours.engage_margin, "[m] engage at d_safe + margin (true clearance >= d_safe)");
  w.flag(1, "predict_motion", c.ours.predict_motion, "latency compensation: each tick uses the model predicted at its time");
  w.flag(1, "error_bound", c.ours.error_bound, "engage at d_safe + m(t), the online error bound; false = engage_margin_m");
  w.num(1, "error_bound_sigma", c.ours.error_bound_sigma, "coverage k (sigmas)");
  w.num(1, "robot_tip_rms_m", c.ours.robot_tip_rms, "[m] robot tip error RMS; 0 = robot.bias_rms_m x noise_scale");
  w.num(1, "error_bound_max_m", c.ours.error_bound_max, "[m] larger: supervisor holds, then stops");
  w.num(1, "residual_radius_m", c.ours.residual_radius, "[m] camera points near the tool for the registration term");
  w.flag(1, "local_correction", c.ours.local_correction, "correct the clearance at the tool by the local offset");
  w.num(1, "d_safe_m", c.ours.d_safe, "[m]");
  w.line(0, "ryden", "", "");
  w.num(1, "r1_m", c.ryden.r1, "[m]");
  w.num(1, "r2_m", c.ryden.r2, "[m]");
  w.num(1, "r3_m", c.ryden.r3, "[m]");
  w.num(1, "rf_m", c.ryden.rf, "[m]");
  w.num(1, "theta_deg", deg_of(c.ryden.theta), "[deg]");
  w.num(1, "stiffness_n_per_m", c.ryden.stiffness, "[N/m]");
  w.num(1, "d_safe_m", c.ryden.d_safe, "[m]");
  w.num(1, "cloud_points", c.ryden.cloud_points, "downsampled cloud size");
  w.num(1, "max_iterations", c.ryden.max_iterations, "proxy iterations per evaluation in the loop (real-time cap)");
  w.num(1, "uncapped_sample_every", c.ryden.uncapped_sample_every, "ticks between timed uncapped evaluations; 0 = never");
  w.line(0, "controller", "", "");
  w.line(1, "compliance",
         fmt::format("[{}, {}, {}]", fmt_double(c.controller.compliance[0]), fmt_double(c.controller.compliance[1]),
                     fmt_double(c.controller.compliance[2])),
         "S = diag(s1, s2, s3)");
  w.num(1, "sigma0_n_per_m", c.controller.sigma0, "[N/m]");
  w.num(1, "sigma1_ns_per_m", c.controller.sigma1, "[N s/m]");
  w.num(1, "coulomb_n", c.controller.coulomb, "[N]");
  w.num(1, "transition_m", c.controller.transition, "[m]");
  w.num(1, "min_motion_angle_deg", deg_of(c.controller.min_motion_angle), "[deg]");
  w.num(1, "max_motion_angle_deg", deg_of(c.controller.max_motion_angle), "[deg]");
  w.line(0, "surgeon", "", "");
  w.num(1, "stride_max_m", c.surgeon.stride_max, "[m]");
  w.str(1, "constrained_step", std::string(constrained_step_name(c.surgeon.constrained_step)),
        "stride | unit-mm | compliance-clipped");
  w.flag(1, "reset_violation_each_iteration", c.surgeon.reset_violation_each_iteration, "");
  w.line(0, "camera", "", "");
  w.num(1, "width_px", c.camera.width, "[px]");
  w.num(1, "height_px", c.camera.height, "[px]");
  w.num(1, "hfov_deg", deg_of(c.camera.hfov), "[deg]");
  w.num(1, "standoff_m", c.camera.standoff, "[m]");
  w.num(1, "latency_s", c.camera.latency, "[s]");
  w.num(1, "latency_jitter_s", c.camera.latency_jitter, "[s]");
  w.num(1, "sigma_z_500_m", c.camera.sigma_z_500, "[m]");
  w.num(1, "min_range_m", c.camera.min_range, "[m]");
  w.num(1, "max_range_m", c.camera.max_range, "[m]");
  w.num(1, "flying_blend_probability", c.camera.flying_blend_probability,
        "a flying pixel (depth jump > 5 mm) is kept at a blended depth with this probability, else dropped");
  w.line(0, "robot", "", "");
  w.num(1, "latency_s", c.robot.latency, "[s]");
  w.num(1, "v_max_m_per_s", c.robot.v_max, "[m/s]");
  w.num(1, "tau_s", c.robot.tau, "[s]");
  w.num(1, "bias_rms_m", c.robot.bias_rms, "[m]");
  w.num(1, "jitter_m", c.robot.jitter, "[m]");
  w.line(0, "calibration", "", "");
  w.num(1, "pairs", c.calibration.pairs, "hand-eye point pairs");
  w.line(0, "loop", "", "");
  w.num(1, "haptic_rate_hz", c.loop.haptic_rate_hz, "[Hz]");
  w.num(1, "camera_rate_hz", c.loop.camera_rate_hz, "[Hz]");
  w.num(1, "world_dt_s", c.loop.world_dt, "[s]");
  w.flag(1, "paper_faithful_single_loop", c.loop.paper_faithful_single_loop, "");
  w.num(1, "single_loop_period_ours_s", c.loop.single_loop_period_ours, "[s]");
  w.num(1, "single_loop_period_ryden_s", c.loop.single_loop_period_ryden, "[s]");
  w.str(1, "single_loop_periods_from", c.loop.single_loop_periods_from, "summary.json whose measured costs set the periods; empty = as above");
  w.flag(1, "supervisor", c.loop.supervisor, "safety supervisor (hold / stop / retreat; beyond the paper)");
  w.line(0, "teleop", "", "teleoperation scenarios: mapping, rendering, simulated MTM and operator");
  visit_fields(c.teleop, [&](const char* key, const auto& member, const char* comment, auto&&...) {
    if constexpr (std::is_same_v<std::decay_t<decltype(member)>, bool>) w.flag(1, key, member, comment);
    else w.num(1, key, member, comment);
  });
  return w.text();
}

void save_yaml(const StudyConfig& config, const std::string& path) {
  try {
    write_file_atomic(path, to_yaml(config));
  } catch (const IoError& e) {
    throw ConfigError(e.what());
  }
}

}  // namespace frdac::experiment
