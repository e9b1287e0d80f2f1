#pragma once
/// @file convert.hpp
/// The one place where ROS messages meet frdac's Eigen types (SI units both sides: ROS carries
/// metres, newtons, seconds). Pure functions, no ROS calls; unit-tested without a roscore.

#include <optional>
#include <string>
#include <vector>

#include <geometry_msgs/Pose.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/Transform.h>
#include <geometry_msgs/WrenchStamped.h>

#include "frdac/core/transforms.hpp"
#include "frdac/core/types.hpp"
#include "frdac/ros/engine.hpp"

namespace frdac::ros1 {

/// The unit quaternion of an orientation; nullopt when a component is non-finite or its norm is
/// not 1 within 1e-2 (a zero, garbage or unnormalised quaternion is invalid data, never guessed).
[[nodiscard]] std::optional<Eigen::Quaterniond> valid_orientation(const geometry_msgs::Quaternion& q);
/// Position of a pose [m]; std::nullopt when the position is non-finite, the orientation is not a
/// valid quaternion (`valid_orientation`), or the stamp is zero (CRTK: invalid).
[[nodiscard]] std::optional<Vec3> valid_position(const geometry_msgs::PoseStamped& msg);
/// Rigid transform of a Pose (the quaternion is normalised; nullopt if non-finite or zero norm).
[[nodiscard]] std::optional<Rigid3> to_rigid(const geometry_msgs::Pose& pose);
[[nodiscard]] std::optional<Rigid3> to_rigid(const geometry_msgs::Transform& tf);
[[nodiscard]] geometry_msgs::Pose to_pose(const Rigid3& T);
/// T from a parameter list: 7 values [x y z qx qy qz qw] or 16 values (row-major 4x4, last row
/// 0 0 0 1). nullopt with `error` set when the list is malformed or the rotation is not orthonormal.
[[nodiscard]] std::optional<Rigid3> rigid_from_list(const std::vector<double>& v, std::string* error = nullptr);

/// servo_cp goal: `position` with the orientation (normalised) and frame of the latest setpoint_cp.
/// nullopt when `position` is non-finite or the setpoint's orientation is not a valid quaternion:
/// the caller then holds (sends nothing), so no NaN ever reaches the robot.
[[nodiscard]] std::optional<geometry_msgs::PoseStamped> servo_goal(const Vec3& position,
                                                                  const geometry_msgs::PoseStamped& setpoint,
                                                                  const ros::Time& stamp);
/// The constraint force [N] in frame R (torque zero: the constraint is a point force at the tool).
[[nodiscard]] geometry_msgs::WrenchStamped wrench(const Vec3& force, const std::string& frame_id, const ros::Time& stamp);

/// One-line status: key=value pairs (state, gate, safety, target, d_min_mm, force_n, ...).
[[nodiscard]] std::string status_line(const TickOut& out, const char* gate_reason, bool commanding,
                                      std::size_t frames_ok, std::size_t frames_failed, std::size_t clouds_rejected);


}  // namespace frdac::ros1
