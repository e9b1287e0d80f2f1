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
using detail::fmt_double;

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
  [[nodiscard]] const std::string& result() const { return first_; }

 private:
  std::string first_;
};

/// The range checks of a section's field list (config.hpp, `visit_fields`), keys prefixed by `prefix`.
template <class Section>
void check_fields(Checker& k, const std::string& prefix, const Section& c) {
  visit_fields(c, [&](const char* key, const auto& m, const char*, auto&&... extra) {
    using M = std::decay_t<decltype(m)>;
    const std::string name = prefix + key;
    if constexpr (ConfigSection<M>) {
      check_fields(k, name + ".", m);
    } else if constexpr ((std::is_same_v<std::decay_t<decltype(extra)>, Choices> || ...)) {
      const auto& names = (extra, ...).names;
      std::string list;
      for (auto n : names) list += (list.empty() ? "" : ", ") + std::string(n);
      k.require(std::find(names.begin(), names.end(), m) != names.end(), name, m, "is not one of: " + list);
    } else if constexpr (((std::is_same_v<std::decay_t<decltype(extra)>, FieldRange> ||
                           std::is_same_v<std::decay_t<decltype(extra)>, Degrees>) || ...)) {
      constexpr bool kDegrees = (std::is_same_v<std::decay_t<decltype(extra)>, Degrees> || ...);
      FieldRange r{};
      if constexpr (kDegrees) r = (extra, ...).range;
      else r = (extra, ...);
      auto one = [&](const std::string& n, auto v) {
        const double d = static_cast<double>(v);
        const bool ok = std::isfinite(d) && (r.lo_open ? d > r.lo : d >= r.lo) && d <= r.hi;
        std::string what;
        if (std::isinf(r.hi)) what = std::string(r.lo_open ? "must be > " : "must be >= ") + fmt_double(r.lo);
        else what = std::string("must be in ") + (r.lo_open ? "(" : "[") + fmt_double(r.lo) + ", " + fmt_double(r.hi) + "]";
        if constexpr (std::is_integral_v<decltype(v)>) k.require(ok, n, std::to_string(v), what);
        else k.require(ok, n, fmt_double(d), what);
      };
      if constexpr (std::is_same_v<M, std::array<double, 3>>) {
        for (std::size_t i = 0; i < m.size(); ++i) one(name + "[" + std::to_string(i) + "]", m[i]);
      } else if constexpr (kDegrees) {
        one(name, detail::deg_of(m));
      } else {
        one(name, m);
      }
    }
  });
}

bool valid_name(const std::string& s) {
  if (s.empty()) return false;
  return std::all_of(s.begin(), s.end(), [](char ch) {
    return (ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '-' || ch == '_';
  });
}

}  // namespace

std::string validate(const StudyConfig& c) {
  Checker k;
  check_fields(k, "", TopLevelFields<const StudyConfig>{c});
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
    check_fields(k, p, s);
    if (!s.seeds.empty()) {
      const int runs = effective_runs(c, s);
      k.require(static_cast<int>(s.seeds.size()) == runs, p + "seeds", std::to_string(s.seeds.size()) + " seeds",
                "must list exactly one seed per run (" + std::to_string(runs) + ")");
    }
  }
  // Generated from the field lists, section by section; then the checks that span fields.
  visit_sections(c, [&](const char* key, const auto& sec, const char*) { check_fields(k, std::string(key) + ".", sec); });
  k.require(!c.phantom.source.empty(), "phantom.source", "", "must be 'procedural' or a mesh path");
  k.require(c.phantom.procedural.triangles >= 4 && c.phantom.procedural.triangles % 2 == 0, "phantom.triangles",
            std::to_string(c.phantom.procedural.triangles), "must be an even number >= 4 (closed mesh)");
  k.require(c.ryden.proxy.r2 > c.ryden.proxy.r1, "ryden.r2_m", fmt_double(c.ryden.proxy.r2), "must be > ryden.r1_m");
  k.require(c.ryden.proxy.r3 > c.ryden.proxy.r2, "ryden.r3_m", fmt_double(c.ryden.proxy.r3), "must be > ryden.r2_m");
  k.require(c.controller.dissipative.phi_max > c.controller.dissipative.phi_min, "controller.max_motion_angle_deg",
            fmt_double(detail::deg_of(c.controller.dissipative.phi_max)), "must be > controller.min_motion_angle_deg");
  k.require(static_cast<long long>(c.camera.sensor.width) * c.camera.sensor.height <= (1LL << 26), "camera.width_px x height_px",
            std::to_string(c.camera.sensor.width) + " x " + std::to_string(c.camera.sensor.height), "must be at most 2^26 pixels");
  k.require(!(c.camera.standoff > 0.0) || (c.camera.standoff >= c.camera.sensor.z_min && c.camera.standoff <= c.camera.sensor.z_max),
            "camera.standoff_m", fmt_double(c.camera.standoff), "must lie within [camera.min_range_m, camera.max_range_m]");
  k.require(c.camera.latency_jitter <= c.camera.latency, "camera.latency_jitter_s",
            fmt_double(c.camera.latency_jitter), "must be <= camera.latency_s");
  k.require(c.camera.sensor.z_max > c.camera.sensor.z_min, "camera.max_range_m", fmt_double(c.camera.sensor.z_max),
            "must be > camera.min_range_m");
  k.require(c.teleop.hand.tremor_low_hz <= c.teleop.hand.tremor_high_hz, "teleop.tremor_high_hz", fmt_double(c.teleop.hand.tremor_high_hz),
            "must be >= teleop.tremor_low_hz");
  for (const auto& [key, period] : {std::pair{"loop.single_loop_period_ours_s", c.loop.single_loop_period_ours},
                                    std::pair{"loop.single_loop_period_ryden_s", c.loop.single_loop_period_ryden}})
    k.require(!(period > 0.0 && c.loop.world_dt > 0.0) ||
                  (period >= c.loop.world_dt &&
                   std::abs(period / c.loop.world_dt - std::round(period / c.loop.world_dt)) < 1e-6),
              key, fmt_double(period), "must be a whole multiple of loop.world_dt_s (one iteration spans whole world steps)");
  return k.result();
}

}  // namespace frdac::experiment
