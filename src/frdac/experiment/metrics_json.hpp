#pragma once
/// @file metrics_json.hpp
/// Private to the metrics (metrics.cpp, summary.cpp): the JSON spelling of a statistic and the
/// atomic file write both use. Not installed API.

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <system_error>

#include <nlohmann/json.hpp>

#include "frdac/core/io.hpp"
#include "frdac/experiment/metrics.hpp"

namespace frdac::experiment::detail {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

/// A statistic scaled for JSON, or null when the sample was empty.
inline nlohmann::json stat(const Description& d, double Description::*field, double scale) {
  if (d.n == 0) return nullptr;
  return d.*field * scale;
}

inline nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

/// Writes `text` to `path` atomically, creating the parent directory; MetricsError on failure.
inline void write_text(const std::string& path, const std::string& text) {
  namespace fs = std::filesystem;
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) throw MetricsError(path + ": cannot create directory " + parent.string() + ": " + ec.message());
  }
  try {
    write_file_atomic(path, text);
  } catch (const IoError& e) {
    throw MetricsError(e.what());
  }
}

}  // namespace frdac::experiment::detail
