// mock_psm: a simulated dVRK PSM with the CRTK topics and the dVRK's KINEMATIC semantics
// (docs/ros.md): a servo_cp replaces the previous goal (queue of depth one, after the command
// latency), the setpoint follows it (rate-limited), the measured pose follows the setpoint with the
// simulated first-order lag. The arm is frdac::sim::SimulatedPsm (through fr::SimArm), configured as in frdac::study for
// the chosen scenario and run, ticked at 1 kHz of wall time.
//
// Publishes (under ~arm_ns, default /PSM1): operating_state (latched, on change), measured_cp and
// setpoint_cp at ~rate_hz; and, for the simulation only, the true tip on ~true_cp_topic.
// Subscribes: servo_cp, state_command (enable, disable, home, unhome, pause, resume).
#include <chrono>
#include <cstdio>
#include <cmath>
#include <string>
#include <thread>

#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <geometry_msgs/PointStamped.h>
#include <geometry_msgs/PoseStamped.h>

#include <crtk_msgs/OperatingState.h>
#include <crtk_msgs/StringStamped.h>

#include "frdac/ros/convert.hpp"
#include "frdac/ros/engine.hpp"
#include "frdac/ros/nodes/node_params.hpp"

namespace {

using frdac::Vec3;
namespace fr = frdac::ros1;

using fr::param;

class MockPsm {
 public:
  MockPsm() : pnh_("~") {}

  bool init() {
    if (psm_ = fr::make_world_part<fr::SimArm>(pnh_, "mock_psm", "dynamic-fast"); !psm_) return false;
    const std::string arm = param<std::string>(pnh_, "arm_ns", "/PSM1");
    frame_ = param<std::string>(pnh_, "frame_id", "PSM1_base");
    const double rate = param<double>(pnh_, "rate_hz", 1000.0);
    if (!(rate > 0.0 && rate * psm_->dt() <= 1.0 + 1e-9)) {
      ROS_FATAL("mock_psm: ~rate_hz %g outside (0, %g] (the arm ticks every %g s)", rate, 1.0 / psm_->dt(), psm_->dt());
      return false;
    }
    publish_every_ = std::max(1, static_cast<int>(std::lround(1.0 / (rate * psm_->dt()))));
    enabled_ = homed_ = param<bool>(pnh_, "start_enabled", true);

    state_pub_ = nh_.advertise<crtk_msgs::OperatingState>(arm + "/operating_state", 1, /*latch=*/true);
    measured_pub_ = nh_.advertise<geometry_msgs::PoseStamped>(arm + "/measured_cp", 100);
    setpoint_pub_ = nh_.advertise<geometry_msgs::PoseStamped>(arm + "/setpoint_cp", 100);
    true_pub_ = nh_.advertise<geometry_msgs::PointStamped>(param<std::string>(pnh_, "true_cp_topic", "/sim/PSM1/true_cp"), 100);
    nh_.setCallbackQueue(&queue_);
    const auto hints = ros::TransportHints().tcpNoDelay();
    servo_sub_ = nh_.subscribe(arm + "/servo_cp", 4, &MockPsm::on_servo, this, hints);
    state_sub_ = nh_.subscribe(arm + "/state_command", 8, &MockPsm::on_state_command, this);
    // A fixed orientation for the (position-only) simulated arm: the shaft along +z_R (tip towards -z).
    orientation_.w = 1.0;
    publish_state();
    ROS_INFO("mock_psm: %s at home [%.4f %.4f %.4f] m in %s, publishing every %d ticks, %s", arm.c_str(),
             psm_->home().x(), psm_->home().y(), psm_->home().z(), frame_.c_str(),
             publish_every_, enabled_ ? "ENABLED + homed" : "DISABLED");
    return true;
  }

  void run() {
    fr::run_at_fixed_rate(psm_->dt(), [&](std::uint64_t k) {
      queue_.callAvailable();
      psm_->tick();
      if (k % static_cast<std::uint64_t>(publish_every_) == 0) publish_poses();
    });
  }

 private:
  void publish_state() {
    crtk_msgs::OperatingState s;
    s.header.stamp = ros::Time::now();
    s.state = enabled_ ? (paused_ ? "PAUSED" : "ENABLED") : "DISABLED";
    s.is_homed = homed_;
    s.is_busy = false;
    state_pub_.publish(s);
  }

  geometry_msgs::PoseStamped pose(const Vec3& p, const ros::Time& stamp) const {
    geometry_msgs::PoseStamped m;
    m.header.stamp = stamp;
    m.header.frame_id = frame_;
    m.pose.position.x = p.x();
    m.pose.position.y = p.y();
    m.pose.position.z = p.z();
    m.pose.orientation = orientation_;
    return m;
  }

  void publish_poses() {
    const ros::Time stamp = ros::Time::now();
    measured_pub_.publish(pose(psm_->measured_cp(), stamp));
    setpoint_pub_.publish(pose(psm_->setpoint_cp(), stamp));
    geometry_msgs::PointStamped t;
    t.header.stamp = stamp;
    t.header.frame_id = frame_;
    t.point.x = psm_->true_tip().x();
    t.point.y = psm_->true_tip().y();
    t.point.z = psm_->true_tip().z();
    true_pub_.publish(t);
  }

  void on_servo(const geometry_msgs::PoseStamped::ConstPtr& m) {
    if (!enabled_ || !homed_ || paused_) {
      ROS_WARN_THROTTLE(2.0, "mock_psm: servo_cp ignored: the arm is not ENABLED and homed");
      return;
    }
    const auto p = fr::valid_position(*m);
    if (!p) {
      ROS_WARN_THROTTLE(2.0, "mock_psm: servo_cp ignored: zero stamp or non-finite position");
      return;
    }
    if (!psm_->servo_cp(*p))
      ROS_WARN_THROTTLE(2.0, "mock_psm: servo_cp refused (outside the kinematic workspace)");
  }

  void on_state_command(const crtk_msgs::StringStamped::ConstPtr& m) {
    const std::string& c = m->string;
    if (c == "enable") enabled_ = true;
    else if (c == "disable") enabled_ = paused_ = false;
    else if (c == "home") enabled_ = homed_ = true;
    else if (c == "unhome") homed_ = false;
    else if (c == "pause") paused_ = enabled_;
    else if (c == "resume") paused_ = false;
    else {
      ROS_WARN("mock_psm: unknown state_command '%s'", c.c_str());
      return;
    }
    ROS_INFO("mock_psm: state_command %s", c.c_str());
    publish_state();
  }

  ros::NodeHandle nh_, pnh_;
  ros::CallbackQueue queue_;
  ros::Publisher state_pub_, measured_pub_, setpoint_pub_, true_pub_;
  ros::Subscriber servo_sub_, state_sub_;
  std::unique_ptr<fr::SimArm> psm_;
  geometry_msgs::Quaternion orientation_;
  std::string frame_;
  int publish_every_ = 1;
  bool enabled_ = true, homed_ = true, paused_ = false;
};

}  // namespace

int main(int argc, char** argv) { return frdac::ros1::node_main<MockPsm>(argc, argv, "mock_psm"); }
