#pragma once
/// @file deviations.hpp
/// What the effective study config changes against the paper's method (Cui & Rodriguez y Baena,
/// RA-L 2025, Sec. III-F, IV and Algorithm 1), so the report can say which result comes from which
/// difference. Generated from the config, never written by hand into a result.
///
/// Contract: one entry per difference in force, in a fixed order; each names the config key (or the
/// testbed part), its value here, the paper's, and why it differs. Parameters the paper does not give
/// at all (testbed assumptions, docs/sim.md) are not deviations and are not listed.

#include <nlohmann/json.hpp>

#include "frdac/experiment/config.hpp"

namespace frdac::experiment {

/// [{key, value, paper, note}] as strings.
[[nodiscard]] nlohmann::json deviations(const StudyConfig& config);

}  // namespace frdac::experiment
