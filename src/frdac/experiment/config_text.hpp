#pragma once
/// @file config_text.hpp
/// Private to the study config (config.cpp, config_validate.cpp, config_yaml.cpp): how a number is
/// spelled in YAML and in messages, and the degree unit of the angle keys. Not installed API.

#include <charconv>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <string>

namespace frdac::experiment::detail {

inline constexpr double kDeg = std::numbers::pi / 180.0;
inline constexpr double kUnboundedDeg = std::numeric_limits<double>::infinity();

inline std::string fmt_double(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  std::string s(buf, res.ptr);
  // Keep it a float literal in YAML eyes only where that matters to humans; plain "1000" is fine.
  return s;
}

/// The degrees an angle of `rad` radians is written as: the shortest decimal d with d * kDeg == rad
/// exactly when one lies within a few ulps of rad / kDeg (always, for an angle read as d * kDeg),
/// so that a written config reads back to the same radians.
inline double deg_of(double rad) {
  const double d = rad / kDeg;
  if (!std::isfinite(d)) return d;
  double best = d;
  std::size_t best_len = std::string::npos;
  double lo = d, hi = d;
  for (int step = 0; step < 4; ++step, lo = std::nextafter(lo, -kUnboundedDeg), hi = std::nextafter(hi, kUnboundedDeg)) {
    for (const double cand : {lo, hi}) {
      if (cand * kDeg != rad) continue;
      const std::size_t len = fmt_double(cand).size();
      if (len < best_len) best = cand, best_len = len;
    }
  }
  return best;
}

}  // namespace frdac::experiment::detail
