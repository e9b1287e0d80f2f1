#pragma once
/// @file teleop_config.hpp
/// The pipeline's teleoperation settings (PipelineConfig::teleop) and their field list.

#include <type_traits>

#include "frdac/core/config_fields.hpp"
#include "frdac/teleop/teleop_map.hpp"

namespace frdac::pipeline {

/// Haptic teleoperation (docs/teleop.md): the surgeon's MTM drives the PSM through the console's
/// mapping instead of the virtual surgeon. The dissipative controller integrates the hand's motion
/// mapped to the tool (so its passivity holds at the hand), and its force goes to the hand as
/// F_mtm = s R^T F_AC, faded (never stepped) when the supervisor or the data gate withdraws it.
/// The backstop (separate from the rendering) keeps the PSM goal out of the engaged zone: ours
/// clamps it along the model's normal to d_safe + m(t); Rydén's goal is its proxy evaluated at the
/// mapped hand. The constraint is rendered at the
/// hand's mapped goal (at the backstopped tool there would be no penetration to feel), and a
/// target counts as reached when that goal is within epsilon of it.
struct TeleopConfig {
  bool enabled = false;
  teleop::TeleopMapConfig map;
  double fade_time = 0.05;     ///< [s] the rendered force fades to zero over this [A]
  bool backstop = true;        ///< clamp the PSM goal at the forbidden region
  bool operator==(const TeleopConfig&) const = default;
};

/// The console's parameters (core/config_fields.hpp), as the study's `teleop` section reads them
/// (`enabled` follows the scenario's mode; the mapping's rotation is set per camera placement).
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, TeleopConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("scale", c.map.scale, "PSM motion per MTM motion (dVRK: 0.2-0.5)", FieldRange{0.0, 1.0, true});
  v("fade_time_s", c.fade_time, "[s] the force fades over this when withdrawn", FieldRange{0.0, 2.0, true});
  v("backstop", c.backstop, "clamp the PSM goal at the forbidden region");
}

}  // namespace frdac::pipeline
