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
#include <vector>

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
    } else if constexpr (std::is_same_v<M, std::vector<Method>>) {
      std::string list = "[";
      for (std::size_t i = 0; i < m.size(); ++i) list += (i ? ", " : "") + std::string(method_name(m[i]));
      w.line(indent, key, list + "]", comment);
    } else if constexpr (std::is_same_v<M, std::vector<std::uint64_t>>) {
      std::string list = "[";
      for (std::size_t i = 0; i < m.size(); ++i) list += (i ? ", " : "") + std::to_string(m[i]);
      w.line(indent, key, list + "]", comment);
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
  const TopLevelFields<const StudyConfig> top{c};
  write_fields(w, 0, top);
  w.line(0, "scenarios", "", "name -> settings, in run order");
  for (const auto& s : c.scenarios) {
    w.line(1, s.name, "", "");
    if (!builtin_scenario(s.name)) {
      w.str(2, "base", s.deformation == "static" ? "static" : "dynamic-slow", "defaults for omitted keys");
    }
    write_fields(w, 2, s);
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
