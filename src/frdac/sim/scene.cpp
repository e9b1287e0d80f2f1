#include "frdac/sim/scene.hpp"

#include <cmath>
#include <stdexcept>

namespace frdac::sim {

Rigid3 look_at_camera(const Vec3& eye, const Vec3& target, const Vec3& right) {
  const Vec3 f = target - eye;
  if (!(f.norm() > 0.0)) throw std::invalid_argument("look_at_camera: eye equals target");
  const Vec3 z = f.normalized();
  Vec3 x = right - right.dot(z) * z;
  if (!(x.norm() > 1e-9)) throw std::invalid_argument("look_at_camera: 'right' is parallel to the view direction");
  x.normalize();
  const Vec3 y = z.cross(x);   // x right, y down, z forward: right-handed
  Rigid3 T = Rigid3::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

SceneConfig SceneConfig::default_scene() { return around(Vec3(kArchRoi[0], kArchRoi[1], kArchRoi[2])); }

SceneConfig SceneConfig::for_reference(int ref, double standoff) {
  if (ref == 1) return around(Vec3(kAscendingRoi[0], kAscendingRoi[1], kAscendingRoi[2]), standoff);
  if (ref == 2) return around(Vec3(kArchRoi[0], kArchRoi[1], kArchRoi[2]), standoff);
  throw std::invalid_argument("SceneConfig::for_reference: ref must be 1 or 2");
}

SceneConfig SceneConfig::around(const Vec3& roi, double standoff) {
  if (!(standoff > 0.0) || !std::isfinite(standoff))
    throw std::invalid_argument("SceneConfig: camera standoff must be a finite distance > 0");
  SceneConfig s;
  s.roi_world = roi;
  // Camera (fixed for every ROI): `standoff` anterior of the arch wall, looking +y, aimed at the
  // phantom's mid-length so the whole phantom is in view.
  const Vec3 eye(0.005, kArchRoi[1] - standoff, -0.090);
  s.T_world_camera = look_at_camera(eye, eye + Vec3::UnitY(), Vec3::UnitZ());
  // PSM: RCM 0.13 m from the ROI, anterior, tilted to patient-left and cranial.
  const Vec3 dir = Vec3(0.40, -0.80, 0.45).normalized();   // ROI -> RCM
  const Vec3 rcm = s.roi_world + 0.130 * dir;
  Rigid3 T = Rigid3::Identity();
  const Vec3 z = dir;
  Vec3 x = Vec3::UnitZ() - Vec3::UnitZ().dot(z) * z;   // x_R roughly cranial
  x.normalize();
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = rcm;
  s.T_world_psmbase = T;
  // Home: 0.09 m down the shaft from the RCM (0.04 m above the ROI wall), so that a run starts with
  // the tool outside every forbidden region (at 0.03 m the tool began 7.3 mm from the ascending
  // aorta, inside d_safe, before any constraint could act).
  s.home_tip_world = rcm - 0.090 * dir;
  return s;
}

}  // namespace frdac::sim
