#include "frdac/experiment/config.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <limits>
#include <map>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>
#include <type_traits>

#include "frdac/core/io.hpp"
#include "frdac/experiment/config_text.hpp"
#include "frdac/core/rng.hpp"

namespace frdac::experiment {
using detail::fmt_double;
using detail::kDeg;

namespace {


// ------------------------------------------------------------------------------------------------
// Reading: a map walker that records consumed keys and reports unknown ones with their full path.

class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string prefix, const std::string& origin)
      : node_(node), prefix_(std::move(prefix)), origin_(origin) {
    if (!node_.IsMap()) {
      fail_here(node_, prefix_.empty() ? std::string("the document must be a YAML map")
                                       : "key '" + prefix_ + "': expected a map of keys");
    }
  }

  [[nodiscard]] std::string path(const std::string& key) const {
    return prefix_.empty() ? key : prefix_ + "." + key;
  }

  /// The child node for `key`, or an invalid node when absent. Marks the key as known.
  YAML::Node child(const std::string& key) {
    known_.insert(key);
    return lookup(key);
  }

  [[noreturn]] void fail_here(const YAML::Node& n, const std::string& what) const {
    std::string where = origin_;
    if (n.IsDefined() && n.Mark().line >= 0) where += ":" + std::to_string(n.Mark().line + 1);
    throw ConfigError(where + ": " + what);
  }

  [[noreturn]] void bad_value(const YAML::Node& n, const std::string& key, const std::string& what) const {
    std::string text = n.IsScalar() ? n.Scalar() : (n.IsSequence() ? "<sequence>" : "<map>");
    fail_here(n, "key '" + path(key) + "': value '" + text + "' " + what);
  }

  void read(const std::string& key, double& out) {
    const YAML::Node n = child(key);
    if (!n.IsDefined() || n.IsNull()) return;
    if (!n.IsScalar()) bad_value(n, key, "is not a number");
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      bad_value(n, key, "is not a number");
    }
    if (!std::isfinite(v)) bad_value(n, key, "is not finite");
    out = v;
  }

  void read(const std::string& key, int& out) {
    const YAML::Node n = child(key);
    if (!n.IsDefined() || n.IsNull()) return;
    if (!n.IsScalar()) bad_value(n, key, "is not an integer");
    try {
      out = n.as<int>();
    } catch (const YAML::Exception&) {
      bad_value(n, key, "is not an integer");
    }
  }

  void read(const std::string& key, std::uint64_t& out) {
    const YAML::Node n = child(key);
    if (!n.IsDefined() || n.IsNull()) return;
    if (!n.IsScalar()) bad_value(n, key, "is not a non-negative integer");
    try {
      out = n.as<std::uint64_t>();
    } catch (const YAML::Exception&) {
      bad_value(n, key, "is not a non-negative integer");
    }
  }

  void read(const std::string& key, bool& out) {
    const YAML::Node n = child(key);
    if (!n.IsDefined() || n.IsNull()) return;
    if (!n.IsScalar()) bad_value(n, key, "is not a boolean (true/false)");
    try {
      out = n.as<bool>();
    } catch (const YAML::Exception&) {
      bad_value(n, key, "is not a boolean (true/false)");
    }
  }

  void read(const std::string& key, std::string& out) {
    const YAML::Node n = child(key);
    if (!n.IsDefined() || n.IsNull()) return;
    if (!n.IsScalar()) bad_value(n, key, "is not a string");
    out = n.Scalar();
  }

  /// A string restricted to `choices`.
  void read_choice(const std::string& key, std::string& out, const std::vector<std::string_view>& choices) {
    const YAML::Node n = lookup(key);
    std::string v = out;
    read(key, v);
    if (std::find(choices.begin(), choices.end(), v) == choices.end()) {
      std::string list;
      for (auto c : choices) list += (list.empty() ? "" : ", ") + std::string(c);
      bad_value(n, key, "is not one of: " + list);
    }
    out = v;
  }

  void read(const std::string& key, std::array<double, 3>& out) {
    const YAML::Node n = child(key);
    if (!n.IsDefined() || n.IsNull()) return;
    if (!n.IsSequence() || n.size() != 3) bad_value(n, key, "must be a list of 3 numbers");
    std::array<double, 3> v{};
    for (std::size_t i = 0; i < 3; ++i) {
      try {
        v[i] = n[i].as<double>();
      } catch (const YAML::Exception&) {
        bad_value(n[i], key + "[" + std::to_string(i) + "]", "is not a number");
      }
      if (!std::isfinite(v[i])) bad_value(n[i], key + "[" + std::to_string(i) + "]", "is not finite");
    }
    out = v;
  }

  void read(const std::string& key, std::vector<std::uint64_t>& out) {
    const YAML::Node n = child(key);
    if (!n.IsDefined() || n.IsNull()) return;
    if (!n.IsSequence()) bad_value(n, key, "must be a list of non-negative integers");
    std::vector<std::uint64_t> v;
    for (std::size_t i = 0; i < n.size(); ++i) {
      try {
        v.push_back(n[i].as<std::uint64_t>());
      } catch (const YAML::Exception&) {
        bad_value(n[i], key + "[" + std::to_string(i) + "]", "is not a non-negative integer");
      }
    }
    out = std::move(v);
  }

  void read(const std::string& key, std::vector<Method>& out) {
    const YAML::Node n = child(key);
    if (!n.IsDefined() || n.IsNull()) return;
    if (!n.IsSequence()) bad_value(n, key, "must be a list of methods (ours, ryden)");
    std::vector<Method> v;
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string s = n[i].IsScalar() ? n[i].Scalar() : std::string();
      const auto m = parse_method(s);
      if (!m) bad_value(n[i], key + "[" + std::to_string(i) + "]", "is not a method (ours, ryden)");
      v.push_back(*m);
    }
    out = std::move(v);
  }

  /// The name of a key of the map at `map_path`; a key that is not a scalar (a sequence, a map,
  /// null) throws ConfigError.
  [[nodiscard]] std::string key_name(const YAML::Node& key, const std::string& map_path) const {
    if (!key.IsScalar()) {
      const char* kind = key.IsSequence() ? "a sequence" : key.IsMap() ? "a map" : "null";
      fail_here(key, (map_path.empty() ? std::string("a top-level key") : "a key in '" + map_path + "'") + " is " +
                         kind + ", not a name");
    }
    return key.Scalar();
  }

  /// Throws on the first key of the map that no read() asked for.
  void finish() const {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      const std::string k = key_name(it->first, prefix_);
      if (!known_.contains(k)) {
        std::string list;
        for (const auto& s : known_) list += (list.empty() ? "" : ", ") + s;
        fail_here(it->first, "unknown key '" + path(k) + "' (known here: " + list + ")");
      }
    }
  }

  const YAML::Node& node() const { return node_; }
  /// Const lookup: never inserts into the map (yaml-cpp's non-const operator[] may).
  [[nodiscard]] YAML::Node lookup(const std::string& key) const {
    const YAML::Node& n = node_;
    return n[key];
  }
  const std::string& origin() const { return origin_; }

 private:
  YAML::Node node_;
  std::string prefix_;
  const std::string& origin_;
  std::set<std::string> known_;
};

template <class F>
void section(MapReader& parent, const std::string& key, F&& body) {
  const YAML::Node n = parent.child(key);
  if (!n.IsDefined() || n.IsNull()) return;
  MapReader r(n, parent.path(key), parent.origin());
  body(r);
  r.finish();
}

/// Reads a section's fields from its field list (config.hpp, `visit_fields`).
template <class Section>
void read_fields(MapReader& s, Section& c) {
  visit_fields(c, [&](const char* key, auto& m, const char*, auto&&... extra) {
    using M = std::decay_t<decltype(m)>;
    if constexpr (ConfigSection<M>) {
      section(s, key, [&](MapReader& sub) { read_fields(sub, m); });
    } else if constexpr (std::is_enum_v<M>) {
      const auto& names = (extra, ...).names;
      std::string v;
      std::vector<std::string_view> choices;
      for (const auto& [e, n] : names) {
        if (e == m) v = n;
        choices.push_back(n);
      }
      s.read_choice(key, v, choices);
      for (const auto& [e, n] : names)
        if (n == v) m = e;
    } else if constexpr ((std::is_same_v<std::decay_t<decltype(extra)>, Choices> || ...)) {
      s.read_choice(key, m, (extra, ...).names);
    } else if constexpr ((std::is_same_v<std::decay_t<decltype(extra)>, Degrees> || ...)) {
      double deg = std::numeric_limits<double>::quiet_NaN();  // stays NaN when the key is absent
      s.read(key, deg);
      if (!std::isnan(deg)) m = deg * kDeg;
    } else {
      s.read(key, m);
    }
  });
}


void read_scenarios(MapReader& parent, std::vector<ScenarioConfig>& out) {
  const YAML::Node n = parent.child("scenarios");
  if (!n.IsDefined() || n.IsNull()) return;
  if (!n.IsMap()) parent.bad_value(n, "scenarios", "must be a map of scenario name -> settings");
  std::vector<ScenarioConfig> list;
  for (auto it = n.begin(); it != n.end(); ++it) {
    const std::string name = parent.key_name(it->first, parent.path("scenarios"));
    const std::string key = "scenarios." + name;
    YAML::Node body = it->second;
    if (body.IsNull()) body = YAML::Node(YAML::NodeType::Map);
    MapReader r(body, key, parent.origin());
    std::string base = name;
    r.read("base", base);
    auto sc = builtin_scenario(base);
    if (!sc) {
      if (base == name) {
        r.fail_here(it->first, "key '" + key + "': '" + name +
                                   "' is not a built-in scenario (static, dynamic-slow, dynamic-fast, "
                                   "dynamic-mixed, or one of them prefixed by teleop-); give 'base: <built-in "
                                   "name>' for its defaults");
      }
      r.bad_value(r.lookup("base"), "base",
                  "is not a built-in scenario (static, dynamic-slow, dynamic-fast, dynamic-mixed, or one of them "
                  "prefixed by teleop-)");
    }
    sc->name = name;
    read_fields(r, *sc);
    r.finish();
    list.push_back(std::move(*sc));
  }
  out = std::move(list);
}

StudyConfig parse_node(const YAML::Node& root, const std::string& origin) {
  StudyConfig c = default_study_config();
  if (!root.IsDefined() || root.IsNull()) return c;  // empty file: all defaults
  MapReader r(root, "", origin);
  TopLevelFields<StudyConfig> top{c};
  read_fields(r, top);
  read_scenarios(r, c.scenarios);
  visit_sections(c, [&](const char* key, auto& sec, const char*) {
    section(r, key, [&](MapReader& s) { read_fields(s, sec); });
  });
  r.finish();
  if (std::string why = validate(c); !why.empty()) throw ConfigError(origin + ": " + why);
  return c;
}

}  // namespace

// ------------------------------------------------------------------------------------------------

std::optional<ScenarioConfig> builtin_scenario(std::string_view name) {
  if (constexpr std::string_view kTeleop = "teleop-"; name.starts_with(kTeleop)) {
    // The teleoperated twin: the same world and reference, a simulated operator on the MTM.
    auto s = builtin_scenario(name.substr(kTeleop.size()));
    if (!s || s->mode == "teleop") return std::nullopt;
    s->name = std::string(name);
    s->mode = "teleop";
    return s;
  }
  ScenarioConfig s;
  s.name = std::string(name);
  if (name == "static") {
    s.deformation = "static";
    s.reference = "ref1";
    s.d_n = 0.01;
    s.epsilon = 0.008;
    s.reach_when_blocked = true;  // Ref1 lies inside the engaged distance (d_safe + give + m(t))
    s.runs = 0;  // runs_per_level: per-run means make the static checks testable (the paper: one trial)
    return s;
  }
  s.reference = "ref2";
  s.d_n = 0.02;
  s.epsilon = 0.015;
  s.runs = 0;
  if (name == "dynamic-slow") s.deformation = "slow";
  else if (name == "dynamic-fast") s.deformation = "fast";
  else if (name == "dynamic-mixed") s.deformation = "mixed";
  else return std::nullopt;
  return s;
}

StudyConfig default_study_config() {
  StudyConfig c;
  for (const char* n : {"static", "dynamic-slow", "dynamic-fast", "dynamic-mixed", "teleop-static",
                        "teleop-dynamic-slow", "teleop-dynamic-fast", "teleop-dynamic-mixed"}) {
    c.scenarios.push_back(*builtin_scenario(n));
  }
  return c;
}

namespace {

YAML::Node load_yaml(const std::string& yaml_text, const std::string& origin) {
  try {
    return YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
}

void check_unique_keys(const YAML::Node& node, const std::string& origin, int depth) {
  if (depth > 64) throw ConfigError(origin + ": nested deeper than 64 levels");
  if (node.IsMap()) {
    std::map<std::string, int> seen;  // key -> first line (1-based)
    for (const auto& kv : node) {
      const int line = kv.first.Mark().line + 1;
      if (!kv.first.IsScalar())  // a list or map as a key: no loader of the study can read it
        throw ConfigError(fmt::format("{}:{}: a key must be a name, not a list or map", origin, line));
      {
        const auto [it, fresh] = seen.emplace(kv.first.Scalar(), line);
        if (!fresh)
          throw ConfigError(fmt::format("{}:{}: key '{}' is given twice (first at line {})", origin, line, kv.first.Scalar(),
                                        it->second));
      }
      check_unique_keys(kv.second, origin, depth + 1);
    }
  } else if (node.IsSequence()) {
    for (const auto& item : node) check_unique_keys(item, origin, depth + 1);
  }
}

}  // namespace

void check_unique_keys(const std::string& yaml_text, const std::string& origin) {
  check_unique_keys(load_yaml(yaml_text, origin), origin, 0);
}

StudyConfig parse_study_config(const std::string& yaml_text, const std::string& origin) {
  const YAML::Node root = load_yaml(yaml_text, origin);
  check_unique_keys(root, origin, 0);
  return parse_node(root, origin);
}

std::string read_config_text(const std::string& path) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::is_regular_file(st) && std::filesystem::file_size(path, ec) == 0 && !ec) return {};
  try {
    return read_file_bytes(path);
  } catch (const IoError& e) {
    throw ConfigError(std::string(e.what()) + " (a study config file was expected)");
  }
}

StudyConfig load_study_config(const std::string& path) { return parse_study_config(read_config_text(path), path); }

LoopPeriods resolve_loop_periods(StudyConfig& c) {
  LoopPeriods lp;
  lp.ours_s = lp.ours_measured_s = c.loop.single_loop_period_ours;
  lp.ryden_s = lp.ryden_measured_s = c.loop.single_loop_period_ryden;
  const std::string& path = c.loop.single_loop_periods_from;
  if (path.empty()) return lp;
  const std::string where = "loop.single_loop_periods_from '" + path + "'";
  std::string text;
  try {
    text = read_file_bytes(path);
  } catch (const IoError& e) {
    throw ConfigError(where + ": " + e.what());
  }
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw ConfigError(where + ": not a JSON file: " + e.what());
  }
  auto number = [&](const char* method, const char* key, bool optional) -> double {
    const auto* costs = j.contains("costs") && j["costs"].is_object() ? &j["costs"] : nullptr;
    if (!costs || !costs->contains(method) || !(*costs)[method].is_object())
      throw ConfigError(where + ": has no costs." + method + " (run the study first)");
    const auto& m = (*costs)[method];
    if (!m.contains(key) || m[key].is_null()) {
      if (optional) return 0.0;
      throw ConfigError(where + ": costs." + method + "." + key + " is missing");
    }
    if (!m[key].is_number()) throw ConfigError(where + ": costs." + method + "." + key + " is not a number");
    const double v = m[key].get<double>();
    if (!std::isfinite(v) || v < 0.0)
      throw ConfigError(where + ": costs." + method + "." + key + " = " + fmt_double(v) + " is not a finite cost >= 0");
    return v;
  };
  // Each method's loop iteration costs what it really does: ours registers and evaluates the mesh;
  // Rydén prepares the cloud (downsample + k-d tree) and runs the uncapped proxy.
  lp.ours_measured_s = 1e-3 * (number("ours", "registration_ms_mean", false) + number("ours", "ac_eval_ms_mean", false));
  lp.ryden_measured_s = 1e-3 * (number("ryden", "cloud_prep_ms_mean", true) + number("ryden", "ac_eval_ms_mean", false));
  const double dt = c.loop.world_dt;
  if (!(dt > 0.0)) throw ConfigError("loop.world_dt_s must be > 0");
  auto whole_steps = [&](double period) { return dt * std::max(1.0, std::ceil(period / dt - 1e-9)); };
  lp.ours_s = c.loop.single_loop_period_ours = whole_steps(lp.ours_measured_s);
  lp.ryden_s = c.loop.single_loop_period_ryden = whole_steps(lp.ryden_measured_s);
  lp.source = "measured";
  lp.from = path;
  return lp;
}

const ScenarioConfig* find_scenario(const StudyConfig& config, std::string_view name) {
  for (const auto& s : config.scenarios) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

int effective_runs(const StudyConfig& config, const ScenarioConfig& scenario) {
  return scenario.runs > 0 ? scenario.runs : config.runs_per_level;
}

double loop_period(const StudyConfig& config, Method m) {
  if (!config.loop.paper_faithful_single_loop) return 1.0 / config.loop.haptic_rate_hz;
  return m == Method::Ours ? config.loop.single_loop_period_ours : config.loop.single_loop_period_ryden;
}

double effective_d_safe(const StudyConfig& config, const ScenarioConfig& scenario, Method m) {
  if (m == Method::Ours) return scenario.d_safe_ours > 0.0 ? scenario.d_safe_ours : config.ours.d_safe;
  return scenario.d_safe_ryden > 0.0 ? scenario.d_safe_ryden : config.ryden.d_safe;
}

double engage_distance(const StudyConfig& config, const ScenarioConfig& scenario, Method m) {
  const bool deforming = scenario.deformation != "static";
  if (m == Method::Ours && config.ours.bound.enabled) return effective_d_safe(config, scenario, m);  // + m(t)
  return effective_d_safe(config, scenario, m) + (m == Method::Ours && deforming ? config.ours.engage_margin : 0.0);
}

std::uint64_t run_seed(const StudyConfig& config, const ScenarioConfig& scenario, int run) {
  if (run >= 1 && static_cast<std::size_t>(run) <= scenario.seeds.size()) {
    return scenario.seeds[static_cast<std::size_t>(run - 1)];
  }
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a of the name: stable across platforms
  for (unsigned char ch : scenario.name) h = (h ^ ch) * 1099511628211ull;
  return derive_seed(derive_seed(config.seed, h), static_cast<std::uint64_t>(run));
}

}  // namespace frdac::experiment
