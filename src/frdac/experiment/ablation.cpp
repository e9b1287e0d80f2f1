#include "frdac/experiment/ablation.hpp"

#include <yaml-cpp/yaml.h>

#include <set>

namespace frdac::experiment {
namespace {

YAML::Node load(const std::string& text, const std::string& origin) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ": YAML syntax error: " + e.what());
  }
}

/// base <- over, map by map; any non-map value (scalars, lists, `scenarios` entries) replaces.
YAML::Node merged(const YAML::Node& base, const YAML::Node& over) {
  if (!base.IsMap() || !over.IsMap()) return YAML::Clone(over);
  YAML::Node out = YAML::Clone(base);
  for (const auto& kv : over) {
    const std::string key = kv.first.as<std::string>();
    out[key] = out[key] && out[key].IsMap() && kv.second.IsMap() ? merged(out[key], kv.second) : YAML::Clone(kv.second);
  }
  return out;
}

std::string emit(const YAML::Node& n) {
  YAML::Emitter e;
  e << n;
  return e.c_str();
}

}  // namespace

bool has_ablation(const std::string& yaml_text) {
  try {
    const YAML::Node root = YAML::Load(yaml_text);
    return root.IsMap() && root["ablation"];
  } catch (const YAML::Exception&) {
    return false;  // the normal loader reports the syntax error
  }
}

std::vector<AblationVariant> parse_ablation(const std::string& yaml_text, const std::string& origin) {
  check_unique_keys(yaml_text, origin);
  const YAML::Node root = load(yaml_text, origin);
  if (!root.IsMap() || !root["ablation"]) throw ConfigError(origin + ": no top-level 'ablation' list");
  const YAML::Node list = root["ablation"];
  if (!list.IsSequence() || list.size() == 0) throw ConfigError(origin + ": 'ablation' must be a non-empty list of variants");
  YAML::Node base = YAML::Clone(root);
  base.remove("ablation");
  std::vector<AblationVariant> out;
  std::set<std::string> names;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node v = list[i];
    const std::string where = origin + ": ablation[" + std::to_string(i) + "]";
    if (!v.IsMap()) throw ConfigError(where + ": must be a map with name, description, set");
    for (const auto& kv : v) {
      const std::string k = kv.first.as<std::string>();
      if (k != "name" && k != "description" && k != "set") throw ConfigError(where + ": unknown key '" + k + "' (name, description, set)");
    }
    AblationVariant a;
    try {
      a.name = v["name"] ? v["name"].as<std::string>() : "";
      a.description = v["description"] ? v["description"].as<std::string>() : "";
    } catch (const YAML::Exception&) {
      throw ConfigError(where + ": name and description must be strings");
    }
    if (a.name.empty() || a.name.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") != std::string::npos)
      throw ConfigError(where + ": name '" + a.name + "' must be non-empty and of [a-z0-9_-]");
    if (!names.insert(a.name).second) throw ConfigError(where + ": duplicate name '" + a.name + "'");
    const YAML::Node set = v["set"] ? v["set"] : YAML::Node(YAML::NodeType::Map);
    if (!set.IsMap()) throw ConfigError(where + " (" + a.name + "): 'set' must be a map of config keys");
    a.overrides_yaml = emit(set);
    a.config = parse_study_config(emit(merged(base, set)), origin + " (ablation variant " + a.name + ")");
    out.push_back(std::move(a));
  }
  return out;
}

}  // namespace frdac::experiment
