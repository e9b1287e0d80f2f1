#pragma once
/// @file registration_study.hpp
/// The paper's registration study (Sec. II-A, Fig. 2) behind `frdac study registration`, on the
/// procedural phantom with 12,000 vertices (23,996 triangles) of phantom_study.hpp:
///  1. the mean vertex error (1/N) sum |P_gt - P_reg| [mm] of our affine pipeline and of our
///     non-rigid method (BCPD++ warm-started from the affine result) on the inspiration and
///     expiration models at (8,000, 8,000) and (2,000, 2,000), with the time of each (over
///     `table_seeds` seeds);
///  2. FPFH_old (the rest->inspiration correspondences reused for expiration) vs FPFH_new
///     (re-extracted) over the registration sizes, `seeds` seeds each, a Welch t-test per size.
/// Single-threaded; deterministic for a seed except the timings.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace frdac::bench {

using Progress = std::function<void(const std::string&)>;

struct RegistrationStudyConfig {
  std::uint64_t seed = 1;   ///< first seed (the table uses seed.., the reuse comparison seed + 1000..)
  int seeds = 5;            ///< >= 2: seeds per size in the reuse comparison
  int table_seeds = 3;      ///< >= 1: seeds per cell of the affine / non-rigid table
  std::vector<std::size_t> sizes{1000, 2000, 4000, 6000, 8000, 10000, 12000};
  std::size_t triangles = 23996;
};

/// The study's JSON: "study", "config", "affine_vs_nonrigid" (part 1), "paper_affine_vs_nonrigid"
/// (the paper's values, for the side-by-side table), "fpfh_reuse" (part 2) and "total_s"; the caller
/// adds the machine line and the file paths. One progress line per table row and size.
[[nodiscard]] nlohmann::json run_registration_study(const RegistrationStudyConfig& config, const Progress& progress = {});

/// Part 1 of a run_registration_study result as a Markdown table, ours beside the paper's.
[[nodiscard]] std::string registration_table_markdown(const nlohmann::json& study);

}  // namespace frdac::bench
