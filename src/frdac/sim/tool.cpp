#include "frdac/sim/tool.hpp"

#include <Eigen/Geometry>

#include "frdac/sim/primitives.hpp"

namespace frdac::sim {

TriangleMesh make_tool_mesh(const ToolPose& pose, const ToolGeometryConfig& c) {
  const Vec3 u = pose.axis_to_rcm();                  // tip -> RCM
  const Vec3 wrist = pose.tip + c.jaw_length * u;
  TriangleMesh m = make_cylinder(wrist, pose.rcm, c.shaft_radius, c.segments);
  Mat3 axes;
  axes.col(2) = u;
  axes.col(0) = any_perpendicular(u);
  axes.col(1) = u.cross(axes.col(0));
  const Vec3 centre = pose.tip + 0.5 * c.jaw_length * u;
  append_mesh(m, make_box(centre, axes, Vec3(0.5 * c.jaw_width, 0.5 * c.jaw_thickness, 0.5 * c.jaw_length)));
  return m;
}

std::array<Sphere, 2> fiducial_spheres(const ToolPose& pose, const FiducialConfig& c) {
  const Vec3 u = pose.axis_to_rcm();
  return {Sphere{pose.tip + c.offset_near * u, 0.5 * c.diameter_near},
          Sphere{pose.tip + c.offset_far * u, 0.5 * c.diameter_far}};
}

Vec3 tip_from_fiducials(const Vec3& centre_near, const Vec3& centre_far, const FiducialConfig& c) {
  return centre_near + c.offset_near * (centre_near - centre_far).normalized();
}

}  // namespace frdac::sim
