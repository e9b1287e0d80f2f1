#pragma once
/// @file tool.hpp
/// Geometry of the simulated instrument: its render shape (it occludes the tissue) and the hand-eye
/// fiducials (docs/sim.md, "Depth camera" and "Hand-eye calibration").
///
/// The instrument is described by two points in one frame (the caller's: world for rendering):
/// the remote centre of motion (RCM) and the tip. The shaft axis runs from the tip back through the
/// RCM. Rendering geometry: a shaft cylinder (8 mm diameter) from the RCM to the wrist and a
/// jaw box (5 x 4 x 10 mm) from the wrist to the tip. The wrist is straight (the jaw continues the
/// shaft axis), which is what the position-only PSM model assumes.

#include <array>

#include "frdac/core/types.hpp"

namespace frdac::sim {

/// Pose of the instrument as two points in one frame [m].
struct ToolPose {
  Vec3 rcm = Vec3::Zero();   ///< remote centre of motion (shaft passes through it)
  Vec3 tip = Vec3::Zero();   ///< jaw tip; must differ from `rcm`
  /// Unit axis from the tip back towards the RCM.
  [[nodiscard]] Vec3 axis_to_rcm() const { return (rcm - tip).normalized(); }
};

/// Rendering geometry of the instrument [m].
struct ToolGeometryConfig {
  double shaft_radius = 0.004;    ///< 8 mm diameter (da Vinci standard instrument) [A]
  double jaw_length = 0.010;      ///< wrist-to-tip length; the jaw box spans it [A]
  double jaw_width = 0.005;       ///< [m]
  double jaw_thickness = 0.004;   ///< [m]
  int segments = 24;              ///< facets around the shaft
  bool operator==(const ToolGeometryConfig&) const = default;
};

/// Triangle mesh of the instrument (shaft cylinder RCM -> wrist plus jaw box wrist -> tip), in the
/// frame of `pose`. The vertex and triangle counts depend only on `config` (so a renderer can keep
/// its buffers). The jaw box orientation about the shaft is a fixed deterministic choice.
[[nodiscard]] TriangleMesh make_tool_mesh(const ToolPose& pose, const ToolGeometryConfig& config = {});

/// An exact sphere [m].
struct Sphere {
  Vec3 centre = Vec3::Zero();
  double radius = 0.0;
};

/// The two hand-eye fiducial spheres mounted on the shaft (20 and 24 mm, as Hwang et al. 2020's
/// CAD parts "D20" and "D24").
/// Their centres lie on the shaft axis at `offset_near` / `offset_far` from the tip towards the RCM.
struct FiducialConfig {
  double diameter_near = 0.020;   ///< sphere closer to the tip [m]
  double diameter_far = 0.024;    ///< sphere farther from the tip [m]
  double offset_near = 0.030;     ///< tip -> near centre along the shaft [m] [A]
  double offset_far = 0.080;      ///< tip -> far centre along the shaft [m] [A] (50 mm apart: no mutual occlusion)
  bool operator==(const FiducialConfig&) const = default;
};

/// Spheres {near, far} for a tool pose, in the pose's frame.
[[nodiscard]] std::array<Sphere, 2> fiducial_spheres(const ToolPose& pose, const FiducialConfig& config = {});

/// Tip extrapolated from two fitted fiducial centres: near + offset_near * unit(near - far).
[[nodiscard]] Vec3 tip_from_fiducials(const Vec3& centre_near, const Vec3& centre_far,
                                      const FiducialConfig& config = {});

}  // namespace frdac::sim
