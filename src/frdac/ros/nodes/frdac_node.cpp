// frdac_node: the ROS 1 adapter over frdac::pipeline::FrdacPipeline (docs/ros.md).
//
//   camera thread (roscpp spinner): PointCloud2 -> parse_point_cloud2 -> on_camera_frame
//                                   -> registered-mesh marker every `mesh_marker_every` frames
//   haptic thread (rate_hz, own callback queue): CRTK measured_cp / setpoint_cp / operating_state
//                                   -> CommandGate -> tick -> servo_cp (+ wrench, status, markers)
//
// The node only converts messages, owns parameters and publishers, and calls one pipeline object.
// It commands motion only while the gate is open (ENABLED + homed, fresh robot and camera data)
// and the supervisor has not stopped; otherwise it holds (no servo_cp: the arm keeps its setpoint)
// and publishes a zero wrench.
//
// Teleoperation (a teleop-* scenario): the MTM's measured_cp drives the PSM through the pipeline's
// console mapping, and the constraint force for the hand goes to ~mtm_ns/body/servo_cf on every
// loop iteration: the pipeline's (faded) force while the MTM is ENABLED with fresh data and the
// PSM gate is open, zero force otherwise. The hand position that puts the tool on the current
// target is published on ~target_mtm_topic (the surgeon display's overlay; mock_mtm's operator aims at it).
#include <optional>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <sstream>
#include <memory>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <ros/callback_queue.h>
#include <fmt/format.h>
#include <ros/ros.h>
#include <geometry_msgs/PointStamped.h>
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/WrenchStamped.h>
#include <sensor_msgs/Joy.h>
#include <sensor_msgs/PointCloud2.h>
#include <std_msgs/String.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <crtk_msgs/OperatingState.h>

#include "frdac/core/io.hpp"
#include "frdac/ros/cloud.hpp"
#include "frdac/ros/convert.hpp"
#include "frdac/ros/gate.hpp"
#include "frdac/ros/markers.hpp"
#include "frdac/ros/engine.hpp"
#include "frdac/ros/nodes/node_params.hpp"

namespace {

using frdac::Vec3;
namespace fr = frdac::ros1;

using fr::param;

std::optional<double> optional_param(const ros::NodeHandle& nh, const std::string& name) {
  double v;
  if (nh.getParam(name, v)) return v;
  return std::nullopt;
}

class FrdacNode {
 public:
  FrdacNode() : pnh_("~") {}

  bool init() {
    fr::NodeSetupSpec spec;
    spec.study_config = param<std::string>(pnh_, "study_config", "");
    spec.scenario = param<std::string>(pnh_, "scenario", spec.scenario);
    spec.method = param<std::string>(pnh_, "method", spec.method);
    spec.model_mesh = param<std::string>(pnh_, "model_mesh", spec.model_mesh);
    spec.model_units = param<std::string>(pnh_, "model_units", spec.model_units);
    spec.reference = param<std::string>(pnh_, "reference", spec.reference);
    spec.haptic_rate_hz = param<double>(pnh_, "rate_hz", spec.haptic_rate_hz);
    spec.d_safe_m = optional_param(pnh_, "d_safe_m");
    spec.epsilon_m = optional_param(pnh_, "epsilon_m");
    spec.surgeon_speed_mps = optional_param(pnh_, "surgeon_speed_mps");
    const std::string arm = param<std::string>(pnh_, "arm_ns", "/PSM1");
    cloud_topic_ = param<std::string>(pnh_, "cloud_topic", "/camera/depth/points");
    robot_frame_ = param<std::string>(pnh_, "robot_frame", "PSM1_base");
    camera_frame_ = param<std::string>(pnh_, "camera_frame", "camera_depth_optical_frame");
    fr::GateConfig gc;
    gc.robot_timeout_s = param<double>(pnh_, "robot_timeout_s", gc.robot_timeout_s);
    gc.camera_timeout_s = param<double>(pnh_, "camera_timeout_s", gc.camera_timeout_s);
    gc.require_homed = param<bool>(pnh_, "require_homed", gc.require_homed);
    if (auto r = gc.validate(); !r.empty()) {
      ROS_FATAL("frdac_node: %s", r.c_str());
      return false;
    }
    gate_ = fr::CommandGate(gc);
    const double max_future = param<double>(pnh_, "max_cloud_future_s", 0.1);
    if (!(max_future >= 0.0) || !std::isfinite(max_future)) {
      ROS_FATAL("frdac_node: ~max_cloud_future_s must be a finite number >= 0 [s]");
      return false;
    }
    stamp_order_ = fr::CloudStampOrder(max_future);
    wrench_every_ = every(param<double>(pnh_, "wrench_rate_hz", 100.0), spec.haptic_rate_hz);
    status_every_ = every(param<double>(pnh_, "status_rate_hz", 10.0), spec.haptic_rate_hz);
    markers_every_ = every(param<double>(pnh_, "markers_rate_hz", 20.0), spec.haptic_rate_hz);
    mesh_every_ = std::max(1, param<int>(pnh_, "mesh_marker_every", 10));
    const int mesh_tris = std::max(100, param<int>(pnh_, "mesh_marker_triangles", 6000));
    std::vector<double> rcm = param<std::vector<double>>(pnh_, "rcm", {0.0, 0.0, 0.0});
    if (rcm.size() != 3 || !Vec3(rcm[0], rcm[1], rcm[2]).allFinite()) {
      ROS_FATAL("frdac_node: ~rcm must be 3 finite numbers [m] in %s", robot_frame_.c_str());
      return false;
    }
    rcm_ = Vec3(rcm[0], rcm[1], rcm[2]);
    period_ = 1.0 / spec.haptic_rate_hz;

    try {
      ROS_INFO("frdac_node: loading the model (%s), scenario %s, method %s", spec.model_mesh.c_str(),
               spec.scenario.c_str(), spec.method.c_str());
      pipe_ = std::make_unique<fr::Constraint>(spec);
    } catch (const std::exception& e) {
      ROS_FATAL("frdac_node: %s", e.what());
      return false;
    }
    const auto T_psmbase_camera = hand_eye_transform();
    if (!T_psmbase_camera) return false;
    const auto fiducials = calibration_fiducials();
    if (!fiducials) return false;
    marker_cfg_.frame_id = robot_frame_;
    marker_cfg_.ctg_radius = pipe_->ctg_radius();
    marker_cfg_.ctg_length = pipe_->ctg_length();
    marker_cfg_.force_scale = param<double>(pnh_, "force_arrow_m_per_n", marker_cfg_.force_scale);
    display_mesh_ = fr::decimate_for_display(pipe_->model_mesh(), static_cast<std::size_t>(mesh_tris));
    try {
      pipe_->start(*T_psmbase_camera, *fiducials);
    } catch (const std::exception& e) {
      ROS_FATAL("frdac_node: %s", e.what());
      return false;
    }
    ROS_INFO("frdac_node: pipeline ready (model features %.0f ms, display mesh %zu triangles, d_engage %.1f mm)",
             pipe_->model_features_ms(), display_mesh_.num_triangles(), pipe_->engage_distance() * 1e3);

    // Transport queues deep enough that a 1 kHz stream is not thinned by a briefly slow subscriber
    // (the arm itself keeps only the newest goal).
    servo_pub_ = nh_.advertise<geometry_msgs::PoseStamped>(arm + "/servo_cp", 100);
    wrench_pub_ = nh_.advertise<geometry_msgs::WrenchStamped>(param<std::string>(pnh_, "wrench_topic", "/frdac/wrench"), 100);
    status_pub_ = nh_.advertise<std_msgs::String>(param<std::string>(pnh_, "status_topic", "/frdac/status"), 10);
    markers_pub_ = nh_.advertise<visualization_msgs::MarkerArray>(param<std::string>(pnh_, "markers_topic", "/frdac/markers"), 4);

    robot_nh_.setCallbackQueue(&robot_queue_);
    const auto hints = ros::TransportHints().tcpNoDelay();
    sub_measured_ = robot_nh_.subscribe(arm + "/measured_cp", 4, &FrdacNode::on_measured, this, hints);
    sub_setpoint_ = robot_nh_.subscribe(arm + "/setpoint_cp", 4, &FrdacNode::on_setpoint, this, hints);
    sub_state_ = robot_nh_.subscribe(arm + "/operating_state", 4, &FrdacNode::on_state, this, hints);
    sub_cloud_ = nh_.subscribe(cloud_topic_, 1, &FrdacNode::on_cloud, this);
    if (pipe_->teleop() && !init_teleop(hints)) return false;
    return true;
  }

  /// T_psmbase_camera: the ~T_psmbase_camera parameter, else tf (robot_frame <- camera_frame);
  /// nullopt (logged) when neither gives a valid transform.
  std::optional<frdac::Rigid3> hand_eye_transform() {
    frdac::Rigid3 T_psmbase_camera = frdac::Rigid3::Identity();
    std::vector<double> T_list;
    if (pnh_.getParam("T_psmbase_camera", T_list)) {
      std::string err;
      auto T = fr::rigid_from_list(T_list, &err);
      if (!T) {
        ROS_FATAL("frdac_node: ~T_psmbase_camera: %s", err.c_str());
        return std::nullopt;
      }
      T_psmbase_camera = *T;
      ROS_INFO("frdac_node: T_psmbase_camera from the parameter");
    } else {
      const double timeout = param<double>(pnh_, "tf_timeout_s", 30.0);
      tf2_ros::Buffer buffer;
      tf2_ros::TransformListener listener(buffer);
      ROS_INFO("frdac_node: waiting up to %.0f s for tf %s <- %s", timeout, robot_frame_.c_str(), camera_frame_.c_str());
      try {
        const auto tf = buffer.lookupTransform(robot_frame_, camera_frame_, ros::Time(0), ros::Duration(timeout));
        auto T = fr::to_rigid(tf.transform);
        if (!T) throw std::runtime_error("non-finite transform");
        T_psmbase_camera = *T;
      } catch (const std::exception& e) {
        ROS_FATAL("frdac_node: no transform %s <- %s: %s (set ~T_psmbase_camera or publish it on tf)",
                  robot_frame_.c_str(), camera_frame_.c_str(), e.what());
        return std::nullopt;
      }
      ROS_INFO("frdac_node: T_psmbase_camera from tf");
    }
    return T_psmbase_camera;
  }

  /// The calibration's point pairs (R) and residual, for the error bound's calibration term: on the
  /// parameter server under ~calibration_ns (a calibration tool, or sim_camera, puts them there
  /// before it publishes the transform). Absent: empty (the term takes its fallback); malformed:
  /// nullopt (logged).
  std::optional<fr::CalibrationFiducials> calibration_fiducials() {
    fr::CalibrationFiducials fiducials;
    const std::string cal_ns = param<std::string>(pnh_, "calibration_ns", "/frdac/calibration");
    std::vector<double> fid_list;
    if (ros::param::get(cal_ns + "/fiducials_m", fid_list)) {
      double fre = std::numeric_limits<double>::quiet_NaN();
      ros::param::get(cal_ns + "/fre_m", fre);
      std::string err;
      const auto f = fr::fiducials_from_list(fid_list, fre, &err);
      if (!f) {
        ROS_FATAL("frdac_node: %s: %s", cal_ns.c_str(), err.c_str());
        return std::nullopt;
      }
      fiducials = *f;
      ROS_INFO("frdac_node: %zu calibration fiducials from %s (residual %.2f mm)", fiducials.points_R.size(), cal_ns.c_str(),
               fiducials.fre_m * 1e3);
    } else {
      ROS_WARN("frdac_node: no calibration fiducials under %s: the error bound's calibration term takes its fallback",
               cal_ns.c_str());
    }
    return fiducials;
  }

  /// Teleoperation: the MTM's topics, the clutch pedal, the force and target publishers.
  bool init_teleop(const ros::TransportHints& hints) {
    teleop_ = true;
    const std::string mtm = param<std::string>(pnh_, "mtm_ns", "/MTMR");
    fr::MasterGateConfig mc;
    mc.mtm_timeout_s = param<double>(pnh_, "mtm_timeout_s", mc.mtm_timeout_s);
    mc.require_homed = param<bool>(pnh_, "mtm_require_homed", mc.require_homed);
    if (auto r = mc.validate(); !r.empty()) {
      ROS_FATAL("frdac_node: %s", r.c_str());
      return false;
    }
    master_gate_ = fr::MasterGate(mc);
    mtm_frame_ = param<std::string>(pnh_, "mtm_frame", "MTMR_base");
    servo_cf_pub_ = nh_.advertise<geometry_msgs::WrenchStamped>(mtm + "/body/servo_cf", 100);
    target_mtm_pub_ = nh_.advertise<geometry_msgs::PointStamped>(param<std::string>(pnh_, "target_mtm_topic", "/frdac/target_mtm"), 10);
    target_every_ = every(param<double>(pnh_, "target_mtm_rate_hz", 100.0), 1.0 / period_);
    sub_mtm_measured_ = robot_nh_.subscribe(mtm + "/measured_cp", 4, &FrdacNode::on_mtm_measured, this, hints);
    sub_mtm_state_ = robot_nh_.subscribe(mtm + "/operating_state", 4, &FrdacNode::on_mtm_state, this, hints);
    sub_clutch_ = robot_nh_.subscribe(param<std::string>(pnh_, "clutch_topic", "/footpedals/clutch"), 4,
                                      &FrdacNode::on_clutch, this, hints);
    ROS_INFO("frdac_node: teleoperation from %s (servo_cf at the loop rate, zero force unless ENABLED and fresh)", mtm.c_str());
    return true;
  }

  void run() {
    t0_ = ros::Time::now();
    pipe_->reset(0.0);
    ros::AsyncSpinner camera_spinner(1);  // the camera thread (global queue: the cloud only)
    camera_spinner.start();
    const auto start = std::chrono::steady_clock::now();
    haptic_loop();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    camera_spinner.stop();
    wrench_pub_.publish(fr::wrench(Vec3::Zero(), robot_frame_, ros::Time::now()));
    if (teleop_) servo_cf_pub_.publish(fr::wrench(Vec3::Zero(), mtm_frame_, ros::Time::now()));  // never leave a force on the hand
    write_stats(wall);
  }

 private:
  static int every(double rate_hz, double haptic_hz) {
    return rate_hz > 0 ? std::max(1, static_cast<int>(std::lround(haptic_hz / rate_hz))) : 0;
  }
  double now_s() const { return (ros::Time::now() - t0_).toSec(); }

  // ---- robot callbacks: run in the haptic thread (robot_queue_.callAvailable()).
  void on_measured(const geometry_msgs::PoseStamped::ConstPtr& m) {
    if (auto p = fr::valid_position(*m)) {
      tip_ = *p;
      gate_.on_measured(now_s());
    } else {
      ROS_WARN_THROTTLE(2.0, "frdac_node: measured_cp ignored (zero stamp, non-finite position or invalid quaternion)");
    }
  }
  void on_setpoint(const geometry_msgs::PoseStamped::ConstPtr& m) {
    if (auto p = fr::valid_position(*m)) {
      setpoint_ = *p;
      setpoint_msg_ = *m;
      gate_.on_setpoint(now_s());
      if (m->header.frame_id != robot_frame_ && !m->header.frame_id.empty())
        ROS_WARN_THROTTLE(10.0, "frdac_node: setpoint_cp is in frame '%s', ~robot_frame is '%s'",
                          m->header.frame_id.c_str(), robot_frame_.c_str());
    } else {
      ROS_WARN_THROTTLE(2.0, "frdac_node: setpoint_cp ignored (zero stamp, non-finite position or invalid quaternion)");
    }
  }
  void on_state(const crtk_msgs::OperatingState::ConstPtr& m) {
    if (m->state != gate_.state() || m->is_homed != gate_.homed())
      ROS_INFO("frdac_node: arm operating_state %s, homed %d", m->state.c_str(), static_cast<int>(m->is_homed));
    gate_.on_operating_state(m->state, m->is_homed, now_s());
  }

  void on_mtm_measured(const geometry_msgs::PoseStamped::ConstPtr& m) {
    if (auto p = fr::valid_position(*m)) {
      mtm_ = *p;
      master_gate_.on_measured(now_s());
    } else {
      ROS_WARN_THROTTLE(2.0, "frdac_node: MTM measured_cp ignored (zero stamp, non-finite position or invalid quaternion)");
    }
  }
  void on_mtm_state(const crtk_msgs::OperatingState::ConstPtr& m) {
    if (m->state != master_gate_.state() || m->is_homed != master_gate_.homed())
      ROS_INFO("frdac_node: MTM operating_state %s, homed %d", m->state.c_str(), static_cast<int>(m->is_homed));
    master_gate_.on_operating_state(m->state, m->is_homed);
  }
  void on_clutch(const sensor_msgs::Joy::ConstPtr& m) { clutch_ = !m->buttons.empty() && m->buttons[0] != 0; }

  /// Teleoperation, every loop iteration: the force for the hand (zero unless both gates are open
  /// and the tick produced one) and, at its rate, the target for the hand.
  void publish_teleop(bool ticked, bool master_ready, std::uint64_t k, const fr::TickOut& out) {
    const ros::Time stamp = ros::Time::now();
    const Vec3 f = ticked && master_ready && out.force_mtm.allFinite() ? out.force_mtm : Vec3::Zero();
    servo_cf_pub_.publish(fr::wrench(f, mtm_frame_, stamp));
    ++servo_cf_sent_;
    if (ticked && target_every_ && k % static_cast<std::uint64_t>(target_every_) == 0 && out.target_mtm.allFinite()) {
      geometry_msgs::PointStamped p;
      p.header.stamp = stamp;
      p.header.frame_id = mtm_frame_;
      p.point.x = out.target_mtm.x();
      p.point.y = out.target_mtm.y();
      p.point.z = out.target_mtm.z();
      target_mtm_pub_.publish(p);
    }
  }

  // ---- camera callback: the camera thread.
  /// A rejected cloud: counted, and logged once per reason kind per 2 s (a stream of bad clouds does
  /// not flood the log, a new kind of problem is always reported).
  void reject_cloud(const std::string& kind, const std::string& detail) {
    ++clouds_rejected_;
    const double t = now_s();
    if (kind != last_reject_kind_ || t - last_reject_log_s_ > 2.0) {
      ROS_ERROR("frdac_node: cloud dropped: %s: %s", kind.c_str(), detail.c_str());
      last_reject_kind_ = kind;
      last_reject_log_s_ = t;
    }
  }

  void on_cloud(const sensor_msgs::PointCloud2::ConstPtr& m) {
    if (!camera_frame_.empty() && m->header.frame_id != camera_frame_) {
      reject_cloud("wrong_frame", "frame '" + m->header.frame_id + "', expected '" + camera_frame_ +
                                      "' (T_psmbase_camera is for that frame)");
      return;
    }
    if (m->header.stamp.isZero()) {
      reject_cloud("zero_stamp", "a zero stamp means invalid data");
      return;
    }
    const double stamp = m->header.stamp.toSec();
    if (const auto v = stamp_order_.check(stamp, ros::Time::now().toSec()); v != fr::CloudStampOrder::Verdict::Ok) {
      reject_cloud(fr::to_string(v),
                   v == fr::CloudStampOrder::Verdict::Stale
                       ? fmt::format("stamp {:.6f} s is not newer than the last cloud's {:.6f} s (reordered or replayed)",
                                     stamp, stamp_order_.last())
                       : fmt::format("stamp {:.6f} s is more than {:.3f} s ahead of the node's clock (unsynchronised clocks?)",
                                     stamp, stamp_order_.max_future_s()));
      return;
    }
    const auto r = fr::parse_point_cloud2(*m, cloud_);
    if (!r.ok()) {
      reject_cloud(fr::to_string(r.status), r.reason);
      return;
    }
    stamp_order_.accept(stamp);
    const double t = now_s();
    last_cloud_s_.store(t);
    const auto rep = pipe_->on_cloud(cloud_.points, (m->header.stamp - t0_).toSec(), t);
    if (rep.ok) {
      ++frames_ok_;
    } else {
      ++frames_failed_;
      ROS_WARN_THROTTLE(2.0, "frdac_node: frame not used: %s: %s", rep.cause.c_str(), rep.reason.c_str());
    }
    if (rep.ok && (frames_ok_ % static_cast<std::size_t>(mesh_every_) == 1 || mesh_every_ == 1)) {
      visualization_msgs::MarkerArray arr;
      arr.markers.push_back(fr::mesh_marker(display_mesh_, rep.T_psmbase_model, marker_cfg_));
      markers_pub_.publish(arr);
    }
  }

  // ---- the haptic loop.
  /// Fixed-bin histogram of per-tick costs (1 us bins up to 5 ms): no allocation on the tick path.
  struct CostHistogram {
    static constexpr std::size_t kBins = 5000;
    std::array<std::uint64_t, kBins + 1> bins{};
    std::uint64_t n = 0;
    double max_us = 0.0;
    void add(double us) {
      ++n;
      max_us = std::max(max_us, us);
      bins[std::min<std::size_t>(kBins, static_cast<std::size_t>(std::max(0.0, us)))]++;
    }
    double quantile(double q) const {
      if (n == 0) return 0.0;
      const auto want = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(n)));
      std::uint64_t c = 0;
      for (std::size_t i = 0; i <= kBins; ++i)
        if ((c += bins[i]) >= want) return static_cast<double>(i) + 0.5;
      return max_us;
    }
  };

  void haptic_loop() {
    using Clock = std::chrono::steady_clock;
    const auto dt = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_));
    auto deadline = Clock::now();
    bool gate_was_open = false, was_commanding = false;
    std::string last_safety = "nominal";
    std::uint64_t k = 0;
    fr::TickOut out;
    while (ros::ok()) {
      deadline += dt;
      const auto now_c = Clock::now();
      if (now_c > deadline + 50 * dt) deadline = now_c;  // far behind (suspended): do not burst
      std::this_thread::sleep_until(deadline);
      const auto wake = Clock::now();
      robot_queue_.callAvailable();
      // The arm's process is gone (its operating_state publisher left): forget its state, so that
      // only a new operating_state event (ENABLED, homed) from its successor re-opens the gate. (Only
      // this publisher: a successor's latched state arrives through its link, so once it is counted
      // here it cannot be forgotten again, whatever order its other topics connect in.)
      if (k % 100 == 0 && sub_state_.getNumPublishers() == 0 && !gate_.state().empty()) {
        ROS_WARN("frdac_node: the arm's publishers disappeared: waiting for a new operating_state");
        gate_.forget_robot();
      }
      const double t = now_s();
      if (const double tc = last_cloud_s_.load(); tc > -1e300) gate_.on_camera(tc);
      const auto dec = gate_.decide(t);
      bool commanding = false, master_ready = false;
      if (dec.allow) {
        if (!gate_was_open) {
          pipe_->resync_command();  // the first goal after a pause starts at the setpoint
          ROS_INFO("frdac_node: gate open (arm ENABLED and homed, fresh data): commanding");
        }
        fr::TickIn in;
        in.t = t;
        in.tip = tip_;
        in.setpoint = setpoint_;
        in.rcm = rcm_;
        if (teleop_) {
          master_ready = master_gate_.decide(t).allow;
          in.mtm_ready = master_ready;
          in.mtm = master_ready ? mtm_ : Vec3::Constant(std::nan(""));
          in.clutch = clutch_;
        }
        out = pipe_->tick(in);
        pipeline_cost_.add(out.tick_cost_s * 1e6);
        commanding = !out.stopped && out.command.allFinite();
        if (commanding) {
          if (const auto goal = fr::servo_goal(out.command, setpoint_msg_, ros::Time::now())) {
            servo_pub_.publish(*goal);
            ++servo_sent_;
          } else {
            commanding = false;  // hold: never send an invalid pose (on_setpoint validates it too)
            ROS_ERROR_THROTTLE(2.0, "frdac_node: servo_cp not sent: invalid goal or setpoint orientation");
          }
        }
        if (out.safety != last_safety) {
          ROS_INFO("frdac_node: supervisor %s -> %s (%s)", last_safety.c_str(), out.safety.c_str(),
                   out.safety_event.empty() ? "no event" : out.safety_event.c_str());
          last_safety = out.safety;
        }
        if (out.finished && !finished_logged_) {
          finished_logged_ = true;
          ROS_INFO("frdac_node: reference trajectory completed (%zu targets)", out.target_index + 1);
        }
      } else if (gate_was_open) {
        ROS_WARN("frdac_node: holding (no servo_cp, zero wrench): %s", fr::to_string(dec.reason));
      } else {
        ROS_WARN_THROTTLE(5.0, "frdac_node: holding: %s", fr::to_string(dec.reason));
      }
      gate_was_open = dec.allow;
      if (teleop_) publish_teleop(dec.allow, master_ready, k, out);  // the pipeline fades its own reactions
      if (!commanding) out.force.setZero();
      if (was_commanding && !commanding) wrench_pub_.publish(fr::wrench(Vec3::Zero(), robot_frame_, ros::Time::now()));
      was_commanding = commanding;
      if (wrench_every_ && k % static_cast<std::uint64_t>(wrench_every_) == 0)
        wrench_pub_.publish(fr::wrench(out.force, robot_frame_, ros::Time::now()));
      if (status_every_ && k % static_cast<std::uint64_t>(status_every_) == 0) {
        std_msgs::String s;
        s.data = fr::status_line(out, fr::to_string(dec.reason), commanding, frames_ok_.load(), frames_failed_.load(),
                                 clouds_rejected_.load()) +
                 " servo_sent=" + std::to_string(servo_sent_);
        status_pub_.publish(s);
      }
      if (markers_every_ && dec.allow && k % static_cast<std::uint64_t>(markers_every_) == 0)
        markers_pub_.publish(fr::tool_markers(out, tip_, rcm_, marker_cfg_));
      loop_cost_.add(std::chrono::duration<double, std::micro>(Clock::now() - wake).count());
      ++k;
    }
    ticks_ = k;
  }

  void write_stats(double wall_s) {
    const double rate = wall_s > 0 ? static_cast<double>(servo_sent_) / wall_s : 0.0;
    ROS_INFO("frdac_node: %llu loop iterations, %llu servo_cp; pipeline tick median %.1f us, p99 %.1f us; "
             "loop work (callbacks + tick + publish) median %.1f us, p99 %.1f us, max %.0f us",
             static_cast<unsigned long long>(ticks_), static_cast<unsigned long long>(servo_sent_),
             pipeline_cost_.quantile(0.5), pipeline_cost_.quantile(0.99), loop_cost_.quantile(0.5),
             loop_cost_.quantile(0.99), loop_cost_.max_us);
    const std::string path = param<std::string>(pnh_, "stats_file", "");
    if (path.empty()) return;
    std::ostringstream f;
    f << "{\n  \"loop_iterations\": " << ticks_ << ",\n  \"servo_cp_sent\": " << servo_sent_
      << ",\n  \"wall_s\": " << wall_s << ",\n  \"servo_cp_sent_per_s\": " << rate
      << ",\n  \"pipeline_tick_us_median\": " << pipeline_cost_.quantile(0.5)
      << ",\n  \"pipeline_tick_us_p99\": " << pipeline_cost_.quantile(0.99)
      << ",\n  \"pipeline_tick_us_max\": " << pipeline_cost_.max_us
      << ",\n  \"loop_work_us_median\": " << loop_cost_.quantile(0.5)
      << ",\n  \"loop_work_us_p99\": " << loop_cost_.quantile(0.99)
      << ",\n  \"loop_work_us_max\": " << loop_cost_.max_us
      << ",\n  \"frames_ok\": " << frames_ok_.load() << ",\n  \"frames_failed\": " << frames_failed_.load()
      << ",\n  \"clouds_rejected\": " << clouds_rejected_.load() << ",\n  \"servo_cf_sent\": " << servo_cf_sent_
      << ",\n  \"servo_cf_sent_per_s\": " << (wall_s > 0 ? static_cast<double>(servo_cf_sent_) / wall_s : 0.0) << "\n}\n";
    try {
      frdac::write_file_atomic(path, f.str());
    } catch (const std::exception& e) {
      ROS_ERROR("frdac_node: %s", e.what());
    }
  }

  ros::NodeHandle nh_, pnh_, robot_nh_;
  ros::CallbackQueue robot_queue_;
  ros::Subscriber sub_measured_, sub_setpoint_, sub_state_, sub_cloud_;
  ros::Publisher servo_pub_, wrench_pub_, status_pub_, markers_pub_;
  // teleoperation (haptic thread)
  bool teleop_ = false, clutch_ = false;
  fr::MasterGate master_gate_;
  ros::Subscriber sub_mtm_measured_, sub_mtm_state_, sub_clutch_;
  ros::Publisher servo_cf_pub_, target_mtm_pub_;
  std::string mtm_frame_;
  Vec3 mtm_ = Vec3::Zero();
  int target_every_ = 10;
  std::uint64_t servo_cf_sent_ = 0;
  std::unique_ptr<fr::Constraint> pipe_;
  fr::CommandGate gate_;
  fr::CloudStampOrder stamp_order_;  // camera thread only
  fr::MarkerConfig marker_cfg_;
  frdac::TriangleMesh display_mesh_;
  std::string cloud_topic_, robot_frame_, camera_frame_;
  Vec3 rcm_ = Vec3::Zero(), tip_ = Vec3::Zero(), setpoint_ = Vec3::Zero();
  geometry_msgs::PoseStamped setpoint_msg_;
  ros::Time t0_;
  double period_ = 1e-3;
  int wrench_every_ = 10, status_every_ = 100, markers_every_ = 50, mesh_every_ = 10;
  // camera thread
  frdac::PointCloud cloud_;
  std::string last_reject_kind_;
  double last_reject_log_s_ = -1e9;
  std::atomic<double> last_cloud_s_{-1e308};
  std::atomic<std::size_t> frames_ok_{0}, frames_failed_{0}, clouds_rejected_{0};
  // haptic thread
  std::uint64_t servo_sent_ = 0, ticks_ = 0;
  bool finished_logged_ = false;
  CostHistogram pipeline_cost_, loop_cost_;
};

}  // namespace

int main(int argc, char** argv) { return frdac::ros1::node_main<FrdacNode>(argc, argv, "frdac_node"); }
