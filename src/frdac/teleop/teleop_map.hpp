#pragma once
/// @file teleop_map.hpp
/// The console's master-to-slave mapping of dVRK teleoperation (docs/teleop.md, "Mapping"): the
/// MTM handle position moves the PSM tool by x_psm = a_psm + s R (x_mtm - a_mtm), and a force on the
/// tool is shown on the hand as F_mtm = s R^T F_psm, so that F_mtm . dx_mtm = F_psm . dx_psm for
/// every displacement (power is conserved across the scaling; why: a passive controller at the PSM
/// stays passive at the hand).
///
/// Frames: x_mtm in the MTM frame M (the console's, metres), x_psm in the PSM base frame R; R is the
/// rotation M -> R (the console aligns the MTM with the camera view). Units SI.
///
/// Clutch: pressing it disengages (the PSM goal holds where it was, the hand moves freely, no force);
/// releasing re-anchors at the hand's position and the tool's of that instant (the caller's: the
/// PSM's setpoint, which the backstop may have held short of the last mapped goal), so the PSM never
/// jumps and no penetration of the hand is carried across a clutch. Never throws or allocates after construction; non-finite input leaves the state unchanged.

#include <string>

#include "frdac/core/types.hpp"

namespace frdac::teleop {

struct TeleopMapConfig {
  double scale = 0.2;            ///< s: PSM motion per MTM motion (dVRK consoles use 0.2-0.5) [A]
  Mat3 R_psm_mtm = Mat3::Identity();  ///< rotation M -> R (orthonormal, det +1)
  bool operator==(const TeleopMapConfig&) const = default;
};

/// Empty when usable, else a one-line reason (scale in (0, 1], R a rotation to 1e-9).
[[nodiscard]] std::string validate(const TeleopMapConfig& config);

class TeleopMap {
 public:
  /// Throws std::invalid_argument when `validate(config)` fails (start-up only).
  explicit TeleopMap(const TeleopMapConfig& config = {});

  /// Anchors the mapping at the current hand and tool positions (the console's "operator present"
  /// start, and every clutch release). Returns false (nothing changed) for non-finite input.
  bool engage(const Vec3& mtm, const Vec3& psm) noexcept;
  /// Disengages; `psm_goal` then returns the tool position held at this instant.
  void disengage() noexcept { engaged_ = false; }
  /// The clutch pedal: pressed -> disengage (hold the last goal); released -> engage at (mtm, psm).
  /// A repeated state is a no-op; a non-finite release stays clutched.
  void clutch(bool pressed, const Vec3& mtm, const Vec3& psm) noexcept;
  [[nodiscard]] bool clutched() const { return clutched_; }

  [[nodiscard]] bool engaged() const { return engaged_; }
  [[nodiscard]] bool anchored() const { return anchored_; }
  /// PSM goal for a hand position: mapped when engaged, else the held goal (the last anchor or the
  /// last mapped goal). Before the first engage: `mtm` unchanged is not meaningful, returns a_psm.
  [[nodiscard]] Vec3 psm_goal(const Vec3& mtm) noexcept;
  /// The hand position that maps to `psm` under the current anchors (the operator's view of where
  /// to put the hand for a tool target).
  [[nodiscard]] Vec3 mtm_for(const Vec3& psm) const noexcept;
  /// s R dx_mtm: the tool displacement of a hand displacement.
  [[nodiscard]] Vec3 displacement_to_psm(const Vec3& dx_mtm) const noexcept { return scale_R_ * dx_mtm; }
  /// s R^T F_psm: the force on the hand of a force on the tool (power-conserving).
  [[nodiscard]] Vec3 force_to_mtm(const Vec3& f_psm) const noexcept { return scale_R_.transpose() * f_psm; }
  [[nodiscard]] const TeleopMapConfig& config() const { return config_; }

 private:
  TeleopMapConfig config_;
  Mat3 scale_R_ = Mat3::Identity();
  Vec3 a_mtm_ = Vec3::Zero(), a_psm_ = Vec3::Zero(), held_ = Vec3::Zero();
  bool engaged_ = false, anchored_ = false, clutched_ = false;
};

}  // namespace frdac::teleop
