/// @file config_validate.cpp
/// validate(StudyConfig): the first failing check, naming the YAML key and its value.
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
// Validation: the first failing check, naming the YAML key and its value (in YAML units).

class Checker {
 public:
  void require(bool ok, const std::string& key, const std::string& value, const std::string& what) {
    if (ok || !first_.empty()) return;
    first_ = "key '";  // appended, not "lit" + string: GCC 12's -Wrestrict misfires on the latter
    first_.append(key).append("': value '").append(value).append("' ").append(what);
  }
  void positive(const std::string& key, double v) { require(v > 0.0, key, fmt_double(v), "must be > 0"); }
  void non_negative(const std::string& key, double v) { require(v >= 0.0, key, fmt_double(v), "must be >= 0"); }
  void positive(const std::string& key, int v) { require(v > 0, key, std::to_string(v), "must be > 0"); }
  void range(const std::string& key, double v, double lo, double hi) {
    require(v >= lo && v <= hi, key, fmt_double(v),
            "must be in [" + fmt_double(lo) + ", " + fmt_double(hi) + "]");
  }
  [[nodiscard]] const std::string& result() const { return first_; }

 private:
  std::string first_;
};

bool valid_name(const std::string& s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '-' || ch == '_';
  });
}

}  // namespace

std::string validate(const StudyConfig& c) {
  Checker k;
  k.require(c.runs_per_level >= 1, "runs_per_level", std::to_string(c.runs_per_level), "must be >= 1");
  k.positive("timeout_s", c.timeout);
  k.non_negative("noise_scale", c.noise_scale);
  k.require(!c.methods.empty(), "methods", "[]", "must list at least one method");
  for (std::size_t i = 0; i < c.methods.size(); ++i) {
    for (std::size_t j = i + 1; j < c.methods.size(); ++j) {
      k.require(c.methods[i] != c.methods[j], "methods", std::string(method_name(c.methods[j])), "is listed twice");
    }
  }
  k.require(!c.scenarios.empty(), "scenarios", "{}", "must list at least one scenario");
  std::set<std::string> names;
  for (const auto& s : c.scenarios) {
    const std::string p = "scenarios." + s.name + ".";
    k.require(valid_name(s.name), "scenarios", s.name, "is not a valid name (use a-z, 0-9, '-', '_')");
    k.require(names.insert(s.name).second, "scenarios", s.name, "is listed twice");
    k.require(s.deformation == "static" || s.deformation == "slow" || s.deformation == "fast" ||
                  s.deformation == "super-fast" || s.deformation == "mixed",
              p + "deformation", s.deformation, "is not one of: static, slow, fast, super-fast, mixed");
    k.require(s.reference == "ref1" || s.reference == "ref2", p + "reference", s.reference, "is not one of: ref1, ref2");
    k.non_negative(p + "d_n_m", s.d_n);
    k.require(s.n_full >= 3, p + "n_full", std::to_string(s.n_full), "must be >= 3");
    k.positive(p + "epsilon_m", s.epsilon);
    k.require(s.runs >= 0, p + "runs", std::to_string(s.runs), "must be >= 0 (0 = runs_per_level)");
    k.non_negative(p + "d_safe_ours_m", s.d_safe_ours);
    k.non_negative(p + "d_safe_ryden_m", s.d_safe_ryden);
    if (!s.seeds.empty()) {
      const int runs = effective_runs(c, s);
      k.require(static_cast<int>(s.seeds.size()) == runs, p + "seeds", std::to_string(s.seeds.size()) + " seeds",
                "must list exactly one seed per run (" + std::to_string(runs) + ")");
    }
  }
  k.require(!c.phantom.source.empty(), "phantom.source", "", "must be 'procedural' or a mesh path");
  k.require(c.phantom.unit == "m" || c.phantom.unit == "mm", "phantom.unit", c.phantom.unit, "is not one of: m, mm");
  k.require(c.phantom.triangles >= 4 && c.phantom.triangles % 2 == 0, "phantom.triangles",
            std::to_string(c.phantom.triangles), "must be an even number >= 4 (closed mesh)");
  k.require(c.deformation.profile == "sine" || c.deformation.profile == "breathing" || c.deformation.profile == "pump",
            "deformation.profile", c.deformation.profile, "is not one of: sine, breathing, pump");
  for (auto [name, lv] : {std::pair<const char*, const DeformationLevelConfig*>{"slow", &c.deformation.slow},
                          {"fast", &c.deformation.fast}, {"super-fast", &c.deformation.super_fast}}) {
    k.non_negative(std::string("deformation.") + name + ".magnitude_m", lv->magnitude);
    k.positive(std::string("deformation.") + name + ".frequency_hz", lv->frequency_hz);
  }
  k.require(c.deformation.mixed_switch == "progress" || c.deformation.mixed_switch == "time", "deformation.mixed_switch",
            c.deformation.mixed_switch, "is not one of: progress, time");
  k.positive("deformation.mixed_segment_s", c.deformation.mixed_segment_s);
  k.positive("registration.n_m", c.registration.n_m);
  k.positive("registration.n_s", c.registration.n_s);
  k.positive("registration.fpfh_search_radius_m", c.registration.fpfh_search_radius);
  k.positive("registration.fpfh_normal_radius_m", c.registration.fpfh_normal_radius);
  k.require(c.ours.dibs_stretch_factor >= 1.0, "ours.dibs_stretch_factor", fmt_double(c.ours.dibs_stretch_factor),
            "must be >= 1");
  k.positive("ours.ctg_radius_m", c.ours.ctg_radius);
  k.non_negative("ours.ctg_length_m", c.ours.ctg_length);
  k.non_negative("ours.engage_margin_m", c.ours.engage_margin);
  k.positive("ours.error_bound_sigma", c.ours.error_bound_sigma);
  k.non_negative("ours.robot_tip_rms_m", c.ours.robot_tip_rms);
  k.positive("ours.error_bound_max_m", c.ours.error_bound_max);
  k.positive("ours.residual_radius_m", c.ours.residual_radius);
  k.positive("ours.d_safe_m", c.ours.d_safe);
  k.positive("ryden.r1_m", c.ryden.r1);
  k.require(c.ryden.r2 > c.ryden.r1, "ryden.r2_m", fmt_double(c.ryden.r2), "must be > ryden.r1_m");
  k.require(c.ryden.r3 > c.ryden.r2, "ryden.r3_m", fmt_double(c.ryden.r3), "must be > ryden.r2_m");
  k.positive("ryden.rf_m", c.ryden.rf);
  k.range("ryden.theta_deg", deg_of(c.ryden.theta), 0.0, 90.0);
  k.positive("ryden.stiffness_n_per_m", c.ryden.stiffness);
  k.positive("ryden.d_safe_m", c.ryden.d_safe);
  k.positive("ryden.cloud_points", c.ryden.cloud_points);
  k.positive("ryden.max_iterations", c.ryden.max_iterations);
  k.require(c.ryden.uncapped_sample_every >= 0, "ryden.uncapped_sample_every", std::to_string(c.ryden.uncapped_sample_every),
            "must be >= 0");
  for (std::size_t i = 0; i < 3; ++i) {
    k.positive("controller.compliance[" + std::to_string(i) + "]", c.controller.compliance[i]);
  }
  k.non_negative("controller.sigma0_n_per_m", c.controller.sigma0);
  k.non_negative("controller.sigma1_ns_per_m", c.controller.sigma1);
  k.non_negative("controller.coulomb_n", c.controller.coulomb);
  k.positive("controller.transition_m", c.controller.transition);
  k.range("controller.min_motion_angle_deg", deg_of(c.controller.min_motion_angle), 0.0, 180.0);
  k.range("controller.max_motion_angle_deg", deg_of(c.controller.max_motion_angle), 0.0, 180.0);
  k.require(c.controller.max_motion_angle > c.controller.min_motion_angle, "controller.max_motion_angle_deg",
            fmt_double(deg_of(c.controller.max_motion_angle)), "must be > controller.min_motion_angle_deg");
  k.positive("surgeon.stride_max_m", c.surgeon.stride_max);
  k.range("camera.width_px", c.camera.width, 16, 8192);  // beyond any depth sensor
  k.range("camera.height_px", c.camera.height, 16, 8192);
  k.require(static_cast<long long>(c.camera.width) * c.camera.height <= (1LL << 26), "camera.width_px x height_px",
            std::to_string(c.camera.width) + " x " + std::to_string(c.camera.height), "must be at most 2^26 pixels");
  k.range("camera.hfov_deg", deg_of(c.camera.hfov), 1.0, 179.0);
  k.positive("camera.standoff_m", c.camera.standoff);
  k.require(!(c.camera.standoff > 0.0) || (c.camera.standoff >= c.camera.min_range && c.camera.standoff <= c.camera.max_range),
            "camera.standoff_m", fmt_double(c.camera.standoff), "must lie within [camera.min_range_m, camera.max_range_m]");
  k.non_negative("camera.latency_s", c.camera.latency);
  k.non_negative("camera.latency_jitter_s", c.camera.latency_jitter);
  k.require(c.camera.latency_jitter <= c.camera.latency, "camera.latency_jitter_s",
            fmt_double(c.camera.latency_jitter), "must be <= camera.latency_s");
  k.non_negative("camera.sigma_z_500_m", c.camera.sigma_z_500);
  k.positive("camera.min_range_m", c.camera.min_range);
  k.require(c.camera.max_range > c.camera.min_range, "camera.max_range_m", fmt_double(c.camera.max_range),
            "must be > camera.min_range_m");
  k.range("camera.flying_blend_probability", c.camera.flying_blend_probability, 0.0, 1.0);
  k.non_negative("robot.latency_s", c.robot.latency);
  k.positive("robot.v_max_m_per_s", c.robot.v_max);
  k.non_negative("robot.tau_s", c.robot.tau);
  k.non_negative("robot.bias_rms_m", c.robot.bias_rms);
  k.non_negative("robot.jitter_m", c.robot.jitter);
  k.require(c.calibration.pairs >= 3, "calibration.pairs", std::to_string(c.calibration.pairs), "must be >= 3");
  visit_fields(c.teleop, [&](const char* key, const auto& member, const char*, auto&&... range) {
    if constexpr (sizeof...(range) == 1) {
      const FieldRange r = (range, ...);
      const double v = static_cast<double>(member);
      const std::string name = std::string("teleop.") + key;
      k.require(std::isfinite(v) && (r.lo_open ? v > r.lo : v >= r.lo) && v <= r.hi, name, fmt_double(v),
                std::string("must be in ") + (r.lo_open ? "(" : "[") + fmt_double(r.lo) + ", " + fmt_double(r.hi) + "]");
    }
  });
  k.require(c.teleop.tremor_low <= c.teleop.tremor_high, "teleop.tremor_high_hz", fmt_double(c.teleop.tremor_high),
            "must be >= teleop.tremor_low_hz");
  k.range("loop.haptic_rate_hz", c.loop.haptic_rate_hz, 1.0, 100000.0);  // haptics run at 1-10 kHz
  k.positive("loop.single_loop_period_ours_s", c.loop.single_loop_period_ours);
  k.positive("loop.single_loop_period_ryden_s", c.loop.single_loop_period_ryden);
  k.positive("loop.camera_rate_hz", c.loop.camera_rate_hz);
  k.positive("loop.world_dt_s", c.loop.world_dt);
  for (const auto& [key, period] : {std::pair{"loop.single_loop_period_ours_s", c.loop.single_loop_period_ours},
                                    std::pair{"loop.single_loop_period_ryden_s", c.loop.single_loop_period_ryden}})
    k.require(!(period > 0.0 && c.loop.world_dt > 0.0) ||
                  (period >= c.loop.world_dt &&
                   std::abs(period / c.loop.world_dt - std::round(period / c.loop.world_dt)) < 1e-6),
              key, fmt_double(period), "must be a whole multiple of loop.world_dt_s (one iteration spans whole world steps)");
  return k.result();
}

}  // namespace frdac::experiment
