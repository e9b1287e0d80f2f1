#include "frdac/ros/convert.hpp"

#include <cmath>

#include <fmt/format.h>

namespace frdac::ros1 {

std::optional<Eigen::Quaterniond> valid_orientation(const geometry_msgs::Quaternion& m) {
  Eigen::Quaterniond q(m.w, m.x, m.y, m.z);
  if (!q.coeffs().allFinite() || !(std::abs(q.norm() - 1.0) <= 1e-2)) return std::nullopt;
  q.normalize();
  return q;
}

std::optional<Vec3> valid_position(const geometry_msgs::PoseStamped& msg) {
  if (msg.header.stamp.isZero()) return std::nullopt;
  if (!valid_orientation(msg.pose.orientation)) return std::nullopt;
  const Vec3 p(msg.pose.position.x, msg.pose.position.y, msg.pose.position.z);
  if (!p.allFinite()) return std::nullopt;
  return p;
}

namespace {
std::optional<Rigid3> make_rigid(double x, double y, double z, double qx, double qy, double qz, double qw) {
  Eigen::Quaterniond q(qw, qx, qy, qz);
  const Vec3 t(x, y, z);
  if (!t.allFinite() || !q.coeffs().allFinite() || q.norm() < 1e-9) return std::nullopt;
  q.normalize();
  Rigid3 T = Rigid3::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = t;
  return T;
}
}  // namespace

std::optional<Rigid3> to_rigid(const geometry_msgs::Pose& p) {
  return make_rigid(p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y, p.orientation.z,
                    p.orientation.w);
}

std::optional<Rigid3> to_rigid(const geometry_msgs::Transform& t) {
  return make_rigid(t.translation.x, t.translation.y, t.translation.z, t.rotation.x, t.rotation.y, t.rotation.z,
                    t.rotation.w);
}

geometry_msgs::Pose to_pose(const Rigid3& T) {
  geometry_msgs::Pose p;
  p.position.x = T.translation().x();
  p.position.y = T.translation().y();
  p.position.z = T.translation().z();
  const Eigen::Quaterniond q(T.linear());
  p.orientation.x = q.x();
  p.orientation.y = q.y();
  p.orientation.z = q.z();
  p.orientation.w = q.w();
  return p;
}

std::optional<Rigid3> rigid_from_list(const std::vector<double>& v, std::string* error) {
  auto fail = [&](std::string e) -> std::optional<Rigid3> {
    if (error) *error = std::move(e);
    return std::nullopt;
  };
  for (double x : v)
    if (!std::isfinite(x)) return fail("non-finite value");
  if (v.size() == 7) {
    auto T = make_rigid(v[0], v[1], v[2], v[3], v[4], v[5], v[6]);
    if (!T) return fail("zero quaternion");
    return T;
  }
  if (v.size() == 16) {
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) M(r, c) = v[static_cast<std::size_t>(4 * r + c)];
    if (std::abs(M(3, 0)) + std::abs(M(3, 1)) + std::abs(M(3, 2)) + std::abs(M(3, 3) - 1.0) > 1e-9)
      return fail("last row of the 4x4 matrix is not 0 0 0 1");
    const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0.0)
      return fail("the 3x3 block is not a rotation");
    Rigid3 T = Rigid3::Identity();
    T.linear() = R;
    T.translation() = M.topRightCorner<3, 1>();
    return T;
  }
  return fail(fmt::format("expected 7 values [x y z qx qy qz qw] or 16 (row-major 4x4), got {}", v.size()));
}

std::optional<geometry_msgs::PoseStamped> servo_goal(const Vec3& position, const geometry_msgs::PoseStamped& setpoint,
                                                     const ros::Time& stamp) {
  const auto q = valid_orientation(setpoint.pose.orientation);
  if (!q || !position.allFinite()) return std::nullopt;
  geometry_msgs::PoseStamped g;
  g.header.frame_id = setpoint.header.frame_id;
  g.header.stamp = stamp;
  g.pose.orientation.x = q->x();
  g.pose.orientation.y = q->y();
  g.pose.orientation.z = q->z();
  g.pose.orientation.w = q->w();
  g.pose.position.x = position.x();
  g.pose.position.y = position.y();
  g.pose.position.z = position.z();
  return g;
}

geometry_msgs::WrenchStamped wrench(const Vec3& force, const std::string& frame_id, const ros::Time& stamp) {
  geometry_msgs::WrenchStamped w;
  w.header.frame_id = frame_id;
  w.header.stamp = stamp;
  const Vec3 f = force.allFinite() ? force : Vec3::Zero();
  w.wrench.force.x = f.x();
  w.wrench.force.y = f.y();
  w.wrench.force.z = f.z();
  return w;
}

std::string status_line(const TickOut& out, const char* gate_reason, bool commanding,
                        std::size_t frames_ok, std::size_t frames_failed, std::size_t clouds_rejected) {
  const double d = std::isfinite(out.d_min) ? out.d_min * 1e3 : -1.0;
  return fmt::format(
      "commanding={} gate={} safety={} model={} target={} finished={} violation={} d_min_mm={:.3f} force_n={:.4f} "
      "frames_ok={} frames_failed={} clouds_rejected={} tick_us={:.1f}",
      commanding ? 1 : 0, gate_reason, out.safety, out.model_version, out.target_index,
      out.finished ? 1 : 0, out.violation ? 1 : 0, d, out.force.norm(), frames_ok, frames_failed, clouds_rejected,
      out.tick_cost_s * 1e6);
}

}  // namespace frdac::ros1
