#include "frdac/ros/markers.hpp"

#include <cmath>

#include <Eigen/Geometry>

namespace frdac::ros1 {

namespace {

geometry_msgs::Point point(const Vec3& p) {
  geometry_msgs::Point q;
  q.x = p.x();
  q.y = p.y();
  q.z = p.z();
  return q;
}

visualization_msgs::Marker base(const MarkerConfig& c, const char* ns, int type, float r, float g, float b, float a) {
  visualization_msgs::Marker m;
  m.header.frame_id = c.frame_id;
  m.header.stamp = ros::Time();  // zero: use the newest tf
  m.ns = ns;
  m.id = 0;
  m.type = type;
  m.action = visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.scale.x = m.scale.y = m.scale.z = 1.0;
  m.color.r = r;
  m.color.g = g;
  m.color.b = b;
  m.color.a = a;
  return m;
}

visualization_msgs::Marker deleted(const MarkerConfig& c, const char* ns, int type) {
  auto m = base(c, ns, type, 0, 0, 0, 1);
  m.action = visualization_msgs::Marker::DELETE;
  return m;
}

}  // namespace

visualization_msgs::Marker mesh_marker(const TriangleMesh& mesh_model, const Affine3& T_psmbase_model,
                                       const MarkerConfig& config) {
  auto m = base(config, kMeshNs, visualization_msgs::Marker::TRIANGLE_LIST, 0.85f, 0.35f, 0.35f, 0.6f);
  m.points.reserve(3 * mesh_model.num_triangles());
  for (const auto& t : mesh_model.triangles)
    for (int k = 0; k < 3; ++k) m.points.push_back(point(T_psmbase_model * mesh_model.vertices[static_cast<std::size_t>(t[k])]));
  return m;
}

visualization_msgs::MarkerArray tool_markers(const TickOut& out, const Vec3& tip, const Vec3& rcm,
                                             const MarkerConfig& config) {
  visualization_msgs::MarkerArray arr;
  // Tool: the CTG cylinder from the tip towards the RCM.
  const Vec3 back = rcm - tip;
  if (tip.allFinite() && back.allFinite() && back.norm() > 1e-9) {
    const double len = std::min(config.ctg_length, back.norm());
    const Vec3 axis = back.normalized();
    auto m = base(config, kToolNs, visualization_msgs::Marker::CYLINDER, 0.6f, 0.6f, 0.65f, 0.9f);
    Rigid3 T = Rigid3::Identity();
    T.linear() = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), axis).toRotationMatrix();
    T.translation() = tip + 0.5 * len * axis;
    const Eigen::Quaterniond q(T.linear());
    m.pose.position = point(T.translation());
    m.pose.orientation.x = q.x();
    m.pose.orientation.y = q.y();
    m.pose.orientation.z = q.z();
    m.pose.orientation.w = q.w();
    m.scale.x = m.scale.y = 2.0 * config.ctg_radius;
    m.scale.z = len;
    arr.markers.push_back(m);
  } else {
    arr.markers.push_back(deleted(config, kToolNs, visualization_msgs::Marker::CYLINDER));
  }
  // Closest pair (ours: tool point, tissue point).
  const bool pair = std::isfinite(out.d_min) && out.p_tool.allFinite() && out.p_tissue.allFinite();
  if (pair) {
    auto m = base(config, kPairNs, visualization_msgs::Marker::LINE_LIST, 1.0f, 0.9f, 0.1f, 1.0f);
    m.scale.x = config.line_width;
    m.points = {point(out.p_tool), point(out.p_tissue)};
    arr.markers.push_back(m);
  } else {
    arr.markers.push_back(deleted(config, kPairNs, visualization_msgs::Marker::LINE_LIST));
  }
  // Force arrow at the tool's closest point (or the tip).
  const double f = out.force.allFinite() ? out.force.norm() : 0.0;
  if (f > 1e-9) {
    auto m = base(config, kForceNs, visualization_msgs::Marker::ARROW, 0.1f, 0.8f, 0.2f, 1.0f);
    const Vec3 start = pair ? out.p_tool : tip;
    m.points = {point(start), point(start + out.force * config.force_scale)};
    m.scale.x = 0.0015;  // shaft diameter [m]
    m.scale.y = 0.003;   // head diameter
    m.scale.z = 0.004;   // head length
    arr.markers.push_back(m);
  } else {
    arr.markers.push_back(deleted(config, kForceNs, visualization_msgs::Marker::ARROW));
  }
  return arr;
}

}  // namespace frdac::ros1
