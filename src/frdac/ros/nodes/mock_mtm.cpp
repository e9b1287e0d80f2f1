// mock_mtm: a simulated dVRK MTM held by a simulated operator, with the CRTK topics
// (docs/ros.md, "Teleoperation"). The device and the operator are frdac::sim's (through
// fr::SimMaster), configured by the study config's `teleop:` section for the chosen scenario and
// run, ticked at the study's world step (1 kHz) of wall time.
//
// Publishes (under ~mtm_ns, default /MTMR): operating_state (latched, ENABLED + homed) and
// measured_cp (the handle position in the MTM frame, ~frame_id) every tick.
// Subscribes: body/servo_cf (geometry_msgs/WrenchStamped; the newest wrench is held, as the dVRK
// holds it), and ~target_topic (geometry_msgs/PointStamped, where the surgeon's display puts the
// target for the hand; frdac_node publishes it), which the operator aims at after its reaction
// delay. On exit it writes ~stats_file: servo_cf messages and rate, and the energy at the port.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <thread>

#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <geometry_msgs/PointStamped.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>

#include <crtk_msgs/OperatingState.h>

#include "frdac/core/io.hpp"
#include "frdac/ros/engine.hpp"
#include "frdac/ros/nodes/node_params.hpp"

namespace {

using frdac::Vec3;
namespace fr = frdac::ros1;

using fr::param;

class MockMtm {
 public:
  bool init() {
    mtm_ = fr::make_world_part<fr::SimMaster>(pnh_, "mock_mtm", "teleop-dynamic-fast");
    if (!mtm_) return false;
    const std::string ns = param<std::string>(pnh_, "mtm_ns", "/MTMR");
    frame_ = param<std::string>(pnh_, "frame_id", "MTMR_base");
    stats_file_ = param<std::string>(pnh_, "stats_file", "");
    state_pub_ = nh_.advertise<crtk_msgs::OperatingState>(ns + "/operating_state", 1, /*latch=*/true);
    measured_pub_ = nh_.advertise<geometry_msgs::PoseStamped>(ns + "/measured_cp", 100);
    nh_.setCallbackQueue(&queue_);
    const auto hints = ros::TransportHints().tcpNoDelay();
    wrench_sub_ = nh_.subscribe(ns + "/body/servo_cf", 100, &MockMtm::on_wrench, this, hints);
    target_sub_ = nh_.subscribe(param<std::string>(pnh_, "target_topic", "/frdac/target_mtm"), 4, &MockMtm::on_target,
                                this, hints);
    crtk_msgs::OperatingState s;
    s.header.stamp = ros::Time::now();
    s.state = "ENABLED";
    s.is_homed = true;
    state_pub_.publish(s);
    ROS_INFO("mock_mtm: %s ENABLED + homed in %s, ticking every %g s", ns.c_str(), frame_.c_str(), mtm_->dt());
    return true;
  }

  void run() {
    const auto start = std::chrono::steady_clock::now();
    fr::run_at_fixed_rate(mtm_->dt(), [&](std::uint64_t k) {
      queue_.callAvailable();
      mtm_->step(static_cast<double>(k) * mtm_->dt(), target_, force_);
      publish_pose();
    });
    write_stats(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }

 private:
  void publish_pose() {
    geometry_msgs::PoseStamped m;
    m.header.stamp = ros::Time::now();
    m.header.frame_id = frame_;
    const Vec3 p = mtm_->position();
    m.pose.position.x = p.x();
    m.pose.position.y = p.y();
    m.pose.position.z = p.z();
    m.pose.orientation.w = 1.0;  // position-only device model: a fixed handle orientation
    measured_pub_.publish(m);
  }

  void on_wrench(const geometry_msgs::WrenchStamped::ConstPtr& m) {
    const Vec3 f(m->wrench.force.x, m->wrench.force.y, m->wrench.force.z);
    if (!f.allFinite() || m->header.stamp.isZero()) {
      ++rejected_;
      ROS_WARN_THROTTLE(2.0, "mock_mtm: servo_cf ignored (zero stamp or non-finite force): zero force");
      force_.setZero();
      return;
    }
    force_ = f;
    ++wrenches_;
  }

  void on_target(const geometry_msgs::PointStamped::ConstPtr& m) {
    const Vec3 p(m->point.x, m->point.y, m->point.z);
    if (p.allFinite()) target_ = p;
  }

  void write_stats(double wall_s) {
    ROS_INFO("mock_mtm: %llu servo_cf in %.1f s (%.0f Hz); port energy max prefix %.3e J, operator work %.3e J",
             static_cast<unsigned long long>(wrenches_), wall_s, wall_s > 0 ? wrenches_ / wall_s : 0.0,
             mtm_->port_max_prefix_energy(), mtm_->operator_work_against());
    if (stats_file_.empty()) return;
    std::ostringstream f;
    f.precision(10);
    f << "{\n  \"servo_cf_received\": " << wrenches_ << ",\n  \"servo_cf_rejected\": " << rejected_
      << ",\n  \"wall_s\": " << wall_s << ",\n  \"servo_cf_received_per_s\": " << (wall_s > 0 ? wrenches_ / wall_s : 0.0)
      << ",\n  \"mtm_port_max_prefix_energy_J\": " << mtm_->port_max_prefix_energy()
      << ",\n  \"mtm_port_net_energy_J\": " << mtm_->port_energy()
      << ",\n  \"operator_work_against_constraint_J\": " << mtm_->operator_work_against() << "\n}\n";
    try {
      frdac::write_file_atomic(stats_file_, f.str());
    } catch (const std::exception& e) {
      ROS_ERROR("mock_mtm: %s", e.what());
    }
  }

  ros::NodeHandle nh_, pnh_{"~"};  // pnh_: the node's private parameters
  ros::CallbackQueue queue_;
  ros::Publisher state_pub_, measured_pub_;
  ros::Subscriber wrench_sub_, target_sub_;
  std::unique_ptr<fr::SimMaster> mtm_;
  std::string frame_, stats_file_;
  Vec3 force_ = Vec3::Zero();
  Vec3 target_ = Vec3::Constant(std::nan(""));
  std::uint64_t wrenches_ = 0, rejected_ = 0;
};

}  // namespace

int main(int argc, char** argv) { return frdac::ros1::node_main<MockMtm>(argc, argv, "mock_mtm"); }
