#pragma once
/// @file scene.hpp
/// Ground-truth layout of the simulated operating scene: where the camera and the PSM base are
/// in the world/phantom frame W.
///
/// Frames (T_a_b maps coordinates in b into a):
///  - W  world/phantom, metres: +x patient left, +y posterior, +z cranial, origin at the aortic
///       valve (phantom spans z ~ [-0.31, 0.135] m). The patient lies supine; anterior is -y.
///  - C  camera optical frame: z forward (viewing direction), x right, y down (image axes).
///  - R  PSM base frame, origin at the remote centre of motion (RCM); the instrument workspace is a
///       cone around -z_R (dVRK convention), so z_R points from the tissue towards the RCM.
///
/// Default scene (documented in docs/sim.md): the camera is on the anterior side (-y), 0.55 m in
/// front of the anterior aortic wall, looking along +y, with image x along +z_W (cranial to the
/// right) so the 0.45 m long phantom fits the 65 deg horizontal field. The RCM is 0.13 m from the
/// region of interest (the arch, where the reference trajectories are), on the same anterior side,
/// tilted towards patient-left and cranial so the shaft is seen obliquely and occludes the tissue.

#include "frdac/core/transforms.hpp"

namespace frdac::sim {

struct SceneConfig {
  Rigid3 T_world_camera = Rigid3::Identity();   ///< camera optical frame C -> world W (truth)
  Rigid3 T_world_psmbase = Rigid3::Identity();  ///< PSM base R (origin at RCM) -> world W (truth)
  Vec3 roi_world = Vec3::Zero();                ///< region of interest on the anterior wall [m]
  Vec3 home_tip_world = Vec3::Zero();           ///< PSM home tip position [m]

  /// The default scene described above (PSM around the arch ROI, where Ref2 / the dynamic runs are).
  [[nodiscard]] static SceneConfig default_scene();
  /// Same camera (`standoff` [m] anterior of the arch wall, paper: 0.5-0.6 m); the RCM placed 0.13 m
  /// from `roi_world` (anterior, tilted to patient-left and cranial).
  [[nodiscard]] static SceneConfig around(const Vec3& roi_world, double standoff = kDefaultStandoff);
  /// Scene for a reference trajectory: 1 -> ascending-aorta ROI (Ref1, static), 2 -> arch ROI (Ref2, dynamic).
  /// Throws std::invalid_argument for another value or a standoff that is not > 0.
  [[nodiscard]] static SceneConfig for_reference(int ref, double standoff = kDefaultStandoff);

  static constexpr double kDefaultStandoff = 0.550;  ///< [m] camera to the arch wall [paper III-D1: 500-600 mm]

  static constexpr double kArchRoi[3] = {0.005, -0.015, 0.060};     ///< anterior wall over AA / arch [m]
  static constexpr double kAscendingRoi[3] = {-0.015, 0.001, 0.049}; ///< anterior wall of the AA below the arch (Ref1) [m]

  /// Ground-truth hand-eye transform: camera -> PSM base.
  [[nodiscard]] Rigid3 T_psmbase_camera() const { return T_world_psmbase.inverse() * T_world_camera; }
  /// RCM position in W.
  [[nodiscard]] Vec3 rcm_world() const { return T_world_psmbase.translation(); }
};

/// Rigid transform of a camera at `eye` looking at `target`, with image x as close as possible to
/// `right` (optical frame z = forward, x = right, y = down). Throws std::invalid_argument if
/// eye == target or `right` is parallel to the viewing direction.
[[nodiscard]] Rigid3 look_at_camera(const Vec3& eye, const Vec3& target, const Vec3& right);

}  // namespace frdac::sim
