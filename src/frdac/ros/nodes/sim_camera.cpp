// sim_camera: the simulated depth camera and the simulated world's ground truth (docs/ros.md).
//
// At start-up it builds the study's world for the chosen scenario and run (procedural phantom,
// respiratory deformation, the camera, the hand-eye calibration of the PSM placement) exactly as
// frdac::study does, and publishes the calibration *estimate* T_psmbase_camera on /tf_static
// (robot_frame <- camera_frame), as a real set-up publishes its hand-eye result.
// Then, on the wall clock (world time t = 0 when the world is ready, or, with ~start_after_topic,
// when the first message arrives on that std_msgs/String topic: scripts/ros-sim gives frdac_node's
// status topic, so world time is the constraint's run time, as in frdac::study, however long the
// node took to load):
//  - camera frame k is exposed at t_k = k / rate (the tissue deformed at t_k, the tool drawn at the
//    newest true tip, so it occludes the tissue), rendered, and published at t_k + latency (+ the
//    seeded jitter) as an unorganized PointCloud2 in the camera optical frame, stamped t_k;
//    when rendering falls behind the wall clock (an overloaded machine), the frames whose exposure
//    time has already been overtaken by the next one are dropped (counted, logged), as a real
//    camera driver drops frames: the stamps stay on real time, never an ever older backlog;
//  - every true tip from mock_psm gives the true clearance of the tool capsule (CTG) to the true
//    deformed surface (frdac::study's measure), published on ~clearance_topic and summarised in
//    ~summary_file (JSON) at exit.
// Fault injection: frames exposed in [~blackout_from_s, ~blackout_to_s) are not published.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <string>
#include <thread>

#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <ros/topic.h>
#include <geometry_msgs/PointStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/Float64.h>
#include <std_msgs/String.h>
#include <tf2_ros/static_transform_broadcaster.h>

#include <nlohmann/json.hpp>

#include "frdac/core/io.hpp"
#include "frdac/ros/cloud.hpp"
#include "frdac/ros/convert.hpp"
#include "frdac/ros/engine.hpp"
#include "frdac/ros/nodes/node_params.hpp"

namespace {

using frdac::Vec3;
namespace fr = frdac::ros1;

using fr::param;

class SimCamera {
 public:
  SimCamera() : pnh_("~") {}

  bool init() {
    camera_frame_ = param<std::string>(pnh_, "camera_frame", "camera_depth_optical_frame");
    robot_frame_ = param<std::string>(pnh_, "robot_frame", "PSM1_base");
    blackout_from_ = param<double>(pnh_, "blackout_from_s", -1.0);
    blackout_to_ = param<double>(pnh_, "blackout_to_s", -1.0);
    summary_file_ = param<std::string>(pnh_, "summary_file", "");
    start_after_topic_ = param<std::string>(pnh_, "start_after_topic", "");
    const fr::WorldParams w = fr::world_params(pnh_, "dynamic-fast");
    run_ = w.run;
    try {
      ROS_INFO("sim_camera: building the world (phantom, calibration) for %s run %d", w.scenario.c_str(), run_);
      scene_ = std::make_unique<fr::SimScene>(w.study_config, w.scenario, run_);
    } catch (const std::exception& e) {
      ROS_FATAL("sim_camera: %s", e.what());
      return false;
    }
    tip_R_ = scene_->home_tip_psmbase();
    cloud_pub_ = nh_.advertise<sensor_msgs::PointCloud2>(param<std::string>(pnh_, "cloud_topic", "/camera/depth/points"), 2);
    clearance_pub_ = nh_.advertise<std_msgs::Float64>(param<std::string>(pnh_, "clearance_topic", "/sim/true_clearance"), 1000);
    truth_nh_.setCallbackQueue(&truth_queue_);
    true_sub_ = truth_nh_.subscribe(param<std::string>(pnh_, "true_cp_topic", "/sim/PSM1/true_cp"), 1000,
                                    &SimCamera::on_true_tip, this, ros::TransportHints().tcpNoDelay());
    // The calibration's point pairs and residual first (frdac_node reads them once it has the
    // transform), then the hand-eye estimate, as a real set-up would publish it (parent R, child C).
    {
      const std::string cal_ns = param<std::string>(pnh_, "calibration_ns", "/frdac/calibration");
      const fr::CalibrationFiducials f = scene_->calibration_fiducials();
      std::vector<double> flat;
      for (const auto& p : f.points_R) flat.insert(flat.end(), {p.x(), p.y(), p.z()});
      ros::param::set(cal_ns + "/fiducials_m", flat);
      ros::param::set(cal_ns + "/fre_m", f.fre_m);
    }
    geometry_msgs::TransformStamped tf;
    tf.header.stamp = ros::Time::now();
    tf.header.frame_id = robot_frame_;
    tf.child_frame_id = camera_frame_;
    const frdac::Rigid3 T = scene_->T_psmbase_camera_estimate();
    const auto pose = fr::to_pose(T);
    tf.transform.translation.x = pose.position.x;
    tf.transform.translation.y = pose.position.y;
    tf.transform.translation.z = pose.position.z;
    tf.transform.rotation = pose.orientation;
    tf_broadcaster_.sendTransform(tf);
    ROS_INFO("sim_camera: world ready; hand-eye estimate on tf (%s <- %s): rotation error %.3f deg, %.3f mm at the RCM",
             robot_frame_.c_str(), camera_frame_.c_str(), scene_->calibration_rotation_error_deg(),
             scene_->calibration_translation_error_mm());
    return true;
  }

  void run() {
    if (!start_after_topic_.empty()) {
      ROS_INFO("sim_camera: the world clock starts with the first message on %s", start_after_topic_.c_str());
      if (!ros::topic::waitForMessage<std_msgs::String>(start_after_topic_, nh_)) return;  // shut down first
    }
    t0_ = ros::Time::now();
    ROS_INFO("sim_camera: world clock started (t = 0)");
    ready_.store(true);
    ros::AsyncSpinner truth_spinner(1, &truth_queue_);
    truth_spinner.start();
    frdac::PointCloud cloud;
    sensor_msgs::PointCloud2 msg;
    for (std::int64_t k = 0; ros::ok(); ++k) {
      k = skip_overtaken_frames(k);
      const double tk = scene_->capture_time(k);
      if (!sleep_until_world(tk)) break;
      Vec3 tip_R;
      {
        std::lock_guard lk(tip_mu_);
        tip_R = tip_R_;
      }
      scene_->render(k, tip_R, cloud.points);
      ++captured_;
      if (blackout_from_ >= 0 && tk >= blackout_from_ && tk < blackout_to_) {
        ++blacked_out_;
        if (blacked_out_ == 1) ROS_WARN("sim_camera: camera blackout from %.2f s to %.2f s", blackout_from_, blackout_to_);
        continue;
      }
      fr::to_point_cloud2(cloud, msg);
      msg.header.frame_id = camera_frame_;
      msg.header.stamp = t0_ + ros::Duration(tk);
      if (!sleep_until_world(scene_->delivery_time(k))) break;
      cloud_pub_.publish(msg);
      ++published_;
    }
    truth_spinner.stop();
    write_summary();
  }

 private:
  double world_now() const { return (ros::Time::now() - t0_).toSec(); }

  /// The first frame at or after k whose successor is not yet due: frames overtaken by the wall
  /// clock are dropped (a frame exposed late is still rendered, at its own exposure time).
  std::int64_t skip_overtaken_frames(std::int64_t k) {
    const double now = world_now();
    std::int64_t next = k;
    while (scene_->capture_time(next + 1) <= now) ++next;
    if (next > k) {
      dropped_ += static_cast<std::size_t>(next - k);
      ROS_WARN_THROTTLE(5.0, "sim_camera: rendering is behind the wall clock: %zu frames dropped so far", dropped_);
    }
    return next;
  }

  bool sleep_until_world(double t) {
    while (ros::ok()) {
      const double rest = t - world_now();
      if (rest <= 0) return true;
      std::this_thread::sleep_for(std::chrono::duration<double>(std::min(rest, 0.05)));
    }
    return false;
  }

  void on_true_tip(const geometry_msgs::PointStamped::ConstPtr& m) {
    const Vec3 tip_R(m->point.x, m->point.y, m->point.z);
    if (!tip_R.allFinite() || m->header.stamp.isZero()) return;
    {
      std::lock_guard lk(tip_mu_);
      tip_R_ = tip_R;
    }
    if (!ready_.load()) return;
    const double t = (m->header.stamp - t0_).toSec();
    if (t < 0) return;
    const double c = scene_->true_clearance(t, tip_R);
    if (!std::isfinite(c)) return;
    ++evaluations_;
    min_clearance_ = std::min(min_clearance_, c);
    if (c < scene_->d_safe()) ++below_d_safe_;
    std_msgs::Float64 out;
    out.data = c;
    clearance_pub_.publish(out);
  }

  void write_summary() {
    const double t_end = world_now();
    ROS_INFO("sim_camera: %zu frames published (%zu blacked out, %zu dropped behind the clock); true clearance: %zu evaluations, min %.2f mm, %zu below d_safe %.1f mm",
             published_, blacked_out_, dropped_, evaluations_, min_clearance_ * 1e3, below_d_safe_, scene_->d_safe() * 1e3);
    if (summary_file_.empty()) return;
    nlohmann::json j;
    j["scenario"] = scene_->scenario();
    j["run"] = run_;
    j["seed"] = scene_->seed();
    j["world_time_s"] = t_end;
    j["frames_captured"] = captured_;
    j["frames_published"] = published_;
    j["frames_blacked_out"] = blacked_out_;
    j["frames_dropped"] = dropped_;
    j["truth_evaluations"] = evaluations_;
    j["truth_refreshes"] = scene_->truth_refreshes();
    j["min_true_clearance_m"] = evaluations_ ? min_clearance_ : -1.0;
    j["ticks_below_d_safe"] = below_d_safe_;
    j["d_safe_m"] = scene_->d_safe();
    j["calibration_rotation_error_deg"] = scene_->calibration_rotation_error_deg();
    j["calibration_translation_error_mm"] = scene_->calibration_translation_error_mm();
    try {
      frdac::write_file_atomic(summary_file_, j.dump(2) + "\n");
    } catch (const std::exception& e) {
      ROS_ERROR("sim_camera: %s", e.what());
    }
  }

  ros::NodeHandle nh_, pnh_, truth_nh_;
  ros::CallbackQueue truth_queue_;
  ros::Publisher cloud_pub_, clearance_pub_;
  ros::Subscriber true_sub_;
  tf2_ros::StaticTransformBroadcaster tf_broadcaster_;
  std::unique_ptr<fr::SimScene> scene_;
  int run_ = 1;
  std::string camera_frame_, robot_frame_, summary_file_, start_after_topic_;
  double blackout_from_ = -1.0, blackout_to_ = -1.0;
  ros::Time t0_;
  std::atomic<bool> ready_{false};
  std::mutex tip_mu_;
  Vec3 tip_R_ = Vec3::Zero();
  std::size_t captured_ = 0, published_ = 0, blacked_out_ = 0, dropped_ = 0;
  // truth thread
  std::size_t evaluations_ = 0, below_d_safe_ = 0;
  double min_clearance_ = std::numeric_limits<double>::infinity();
};

}  // namespace

int main(int argc, char** argv) { return frdac::ros1::node_main<SimCamera>(argc, argv, "sim_camera"); }
