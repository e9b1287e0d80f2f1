#pragma once
/// @file config_text.hpp
/// Private to the study config (config.cpp, config_validate.cpp, config_yaml.cpp): how a number is
/// spelled in YAML and in messages, and the degree unit of the angle keys. Not installed API.

#include <charconv>
#include <numbers>
#include <string>

namespace frdac::experiment::detail {

inline constexpr double kDeg = std::numbers::pi / 180.0;

inline std::string fmt_double(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  std::string s(buf, res.ptr);
  // Keep it a float literal in YAML eyes only where that matters to humans; plain "1000" is fine.
  return s;
}

inline double deg_of(double rad) { return rad / kDeg; }

}  // namespace frdac::experiment::detail
