#pragma once
/// @file ablation.hpp
/// An ablation study in one YAML file: a normal study config plus a top-level `ablation:` list of
/// variants, each a name, a description and a `set:` map of config keys that override the base
/// (merged key by key; a `scenarios:` or list value replaces the base's). `frdac experiment` runs each
/// variant as its own study into OUT/<name>/ and writes OUT/ablation.json.
///
///   ablation:
///     - name: paper
///       description: the paper's method
///       set: {ours: {engage_margin_m: 0, predict_motion: false}, loop: {supervisor: false}}
///
/// Contract: names are unique, non-empty, of [a-z0-9_-] (they are directory names); every variant
/// parses as a StudyConfig (errors name the variant and the key). Throws ConfigError.

#include <string>
#include <vector>

#include "frdac/experiment/config.hpp"

namespace frdac::experiment {

struct AblationVariant {
  std::string name;
  std::string description;
  std::string overrides_yaml;  ///< the variant's `set:` map as YAML (for the record)
  StudyConfig config;          ///< base + overrides
};

/// True when the YAML text has a top-level `ablation:` key.
[[nodiscard]] bool has_ablation(const std::string& yaml_text);
/// Parses an ablation file. `origin` names the source in errors. Throws ConfigError.
[[nodiscard]] std::vector<AblationVariant> parse_ablation(const std::string& yaml_text, const std::string& origin);

}  // namespace frdac::experiment
