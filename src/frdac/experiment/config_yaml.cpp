/// @file config_yaml.cpp
/// to_yaml / save_yaml: the effective study config as commented YAML that parses back to it.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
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
  void num(int indent, const std::string& key, std::uint64_t v, const std::string& comment) {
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

/// Writes a section's fields from its field list (config.hpp, `visit_fields`).
template <class Section>
void write_fields(YamlWriter& w, int indent, const Section& c) {
  visit_fields(c, [&](const char* key, const auto& m, const char* comment, auto&&... extra) {
    using M = std::decay_t<decltype(m)>;
    if constexpr (ConfigSection<M>) {
      w.line(indent, key, "", comment);
      write_fields(w, indent + 1, m);
    } else if constexpr (std::is_same_v<M, bool>) {
      w.flag(indent, key, m, comment);
    } else if constexpr (std::is_same_v<M, std::string>) {
      w.str(indent, key, m, comment);
    } else if constexpr (std::is_enum_v<M>) {
      std::string name;
      for (const auto& [e, n] : (extra, ...).names)
        if (e == m) name = n;
      w.str(indent, key, name, comment);
    } else if constexpr ((std::is_same_v<std::decay_t<decltype(extra)>, Degrees> || ...)) {
      w.num(indent, key, detail::deg_of(m), comment);
    } else if constexpr (std::is_same_v<M, std::array<double, 3>>) {
      w.line(indent, key, fmt::format("[{}, {}, {}]", fmt_double(m[0]), fmt_double(m[1]), fmt_double(m[2])), comment);
    } else {
      w.num(indent, key, m, comment);
    }
  });
}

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
  visit_sections(c, [&](const char* key, const auto& sec, const char* comment) {
    w.line(0, key, "", comment);
    write_fields(w, 1, sec);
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
