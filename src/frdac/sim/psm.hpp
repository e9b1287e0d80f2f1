#pragma once
/// @file psm.hpp
/// Simulated dVRK Patient Side Manipulator, position level (docs/sim.md, "PSM"; its dynamics are
/// testbed assumptions [A]).
///
/// Everything here is in the PSM base frame R (origin at the remote centre of motion, the
/// instrument workspace is a cone around -z_R), metres and seconds.
///
/// Semantics (after the dVRK CRTK interface):
///  - `servo_cp(p)` sends a Cartesian tip goal. It arrives after `latency` and then *replaces* the
///    previous goal (no queueing of targets: only the newest arrived command matters).
///  - Each 1 kHz `tick()` moves the internal setpoint towards the goal by at most v_max * dt (stride
///    limit); the true tip follows the setpoint with a first-order lag (time constant tau).
///  - `setpoint_cp()` is the rate-limited setpoint; `measured_cp()` is what the kinematics report:
///    the true tip plus a smooth position-dependent bias (RMS `bias_rms`) plus white jitter redrawn
///    every tick. `true_tip()` is the simulation's ground truth (rendering, metrics).
///  - Optional position kinematics (dVRK DH values): closed-form IK, joint limits and the 45 mm RCM safety
///    distance; commands violating them are refused with a status and do not replace the goal.
///  - No allocation and no exceptions after construction (servo_cp / tick are per-tick paths).

#include <array>
#include <cstdint>
#include <string>

#include "frdac/core/rng.hpp"
#include "frdac/core/config_fields.hpp"
#include "frdac/core/types.hpp"

namespace frdac::sim {

/// Position-only PSM kinematics with a straight wrist (dVRK DH values). Joint q1 outer yaw [rad],
/// q2 outer pitch [rad], q3 insertion [m]. Wrist point in R: r (sin q1 cos q2, -sin q2, -cos q1 cos q2),
/// r = q3 - insertion_offset; the tip is `wrist_to_tip` further along the shaft.
struct PsmKinematics {
  double insertion_offset = 0.0156;   ///< q3 - |wrist| [m] (from the dVRK DH: 0.4318 - 0.4162)
  double wrist_to_tip = 0.010;        ///< straight-wrist jaw length [m] [A]
  double q1_limit = 1.588;            ///< |q1| <= 91 deg (older psm.json) [rad]
  double q2_limit = 0.925;            ///< |q2| <= 53 deg [rad]
  double q3_min = 0.0, q3_max = 0.240;   ///< insertion range [m]
  double rcm_safe_distance = 0.045;   ///< tips closer than this to the RCM are refused [m]

  struct Joints { double q1 = 0, q2 = 0, q3 = 0; };
  enum class Status { Ok, TooCloseToRcm, JointLimit, NonFinite };
  struct IkResult { Status status = Status::Ok; Joints q; };

  /// Tip position for joints q (always defined).
  [[nodiscard]] Vec3 forward(const Joints& q) const;
  /// Closed-form inverse (unique on the workspace half-space z < 0); status tells why it is refused.
  [[nodiscard]] IkResult inverse(const Vec3& tip) const;
  bool operator==(const PsmKinematics&) const = default;
};
[[nodiscard]] const char* to_string(PsmKinematics::Status s);

/// Smooth, position-dependent tracking/calibration error e(x) of the reported tip: a sum of `modes`
/// random plane waves with wavelength `wavelength`, scaled so that its RMS magnitude (over phases)
/// is `rms`. Deterministic for a seed; allocation-free evaluation.
class SmoothBias {
 public:
  static constexpr int kMaxModes = 16;
  SmoothBias() = default;
  SmoothBias(double rms, double wavelength, int modes, std::uint64_t seed);
  [[nodiscard]] Vec3 operator()(const Vec3& x) const;

 private:
  int n_ = 0;
  std::array<Vec3, kMaxModes> amp_{}, k_{};
  std::array<double, kMaxModes> phase_{};
};

struct PsmConfig {
  double dt = 0.001;              ///< tick [s] (1 kHz)
  double latency = 0.010;         ///< command latency L_rob [s]
  double v_max = 0.050;           ///< Cartesian speed limit [m/s] (stride v_max * dt per tick)
  double tau = 0.030;             ///< first-order lag of the tip behind the setpoint [s]
  double bias_rms = 0.0015;       ///< RMS of the smooth reported-tip bias [m] (dVRK scale: 1-3 mm) [A]
  double bias_wavelength = 0.060; ///< spatial wavelength of the bias field [m] [A]
  int bias_modes = 8;             ///< plane waves in the bias field (<= 16)
  double jitter_sigma = 0.00005;  ///< white jitter of the reported tip, per axis [m]
  bool use_kinematics = true;     ///< refuse commands outside the kinematic workspace (PsmKinematics)
  PsmKinematics kinematics;
  double tool_radius = 0.005;     ///< instrument radius for proximity/collision use [m]
  std::uint64_t seed = 1;

  /// Empty when valid, otherwise the reason.
  [[nodiscard]] std::string validate() const;
  /// Multiplies the reported-tip error terms (bias RMS and jitter) by k >= 0.
  void scale_noise(double k);
  bool operator==(const PsmConfig&) const = default;
};

/// The arm's parameters (core/config_fields.hpp), as the study's `robot` section reads them.
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, PsmConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("latency_s", c.latency, "[s]", kNonNegative);
  v("v_max_m_per_s", c.v_max, "[m/s]", kPositive);
  v("tau_s", c.tau, "[s]", kNonNegative);
  v("bias_rms_m", c.bias_rms, "[m]", kNonNegative);
  v("jitter_m", c.jitter_sigma, "[m]", kNonNegative);
}

/// Segment of the instrument shaft in R: from the tip back towards the RCM, with a radius.
struct ToolSegment {
  Vec3 tip = Vec3::Zero();        ///< [m] the segment's end at the tip
  Vec3 back = Vec3::Zero();       ///< [m] the other end (towards / at the RCM)
  double radius = 0.0;            ///< [m]
};

class SimulatedPsm {
 public:
  enum class CommandStatus { Accepted, Refused };
  struct CommandResult {
    CommandStatus status = CommandStatus::Accepted;
    PsmKinematics::Status reason = PsmKinematics::Status::Ok;
  };

  /// Throws std::invalid_argument if `config.validate()` fails. The arm starts at rest at `tip0`.
  SimulatedPsm(const PsmConfig& config, const Vec3& tip0_psmbase);

  /// Sends a tip goal at the current time; it becomes the goal after `latency`, replacing the
  /// previous goal. Refused (goal unchanged) when non-finite or outside the kinematic workspace.
  CommandResult servo_cp(const Vec3& tip_goal_psmbase);
  /// Advances one tick (dt).
  void tick();
  /// Ticks until time() >= t (no-op if t <= time()).
  void advance_to(double t);

  [[nodiscard]] double time() const { return t_; }
  [[nodiscard]] const Vec3& setpoint_cp() const { return setpoint_; }
  [[nodiscard]] const Vec3& measured_cp() const { return measured_; }
  [[nodiscard]] const Vec3& true_tip() const { return tip_; }
  /// The goal currently being tracked (the newest command that has arrived).
  [[nodiscard]] const Vec3& goal() const { return goal_; }
  /// True when the goal is reached by the setpoint and the tip is within `tol` of it.
  [[nodiscard]] bool settled(double tol = 1e-6) const;
  /// Shaft segment in R from the true tip back to the RCM (length |tip|), radius tool_radius.
  [[nodiscard]] ToolSegment tool_segment() const;
  /// Same from the reported tip (what the controller believes).
  [[nodiscard]] ToolSegment measured_tool_segment() const;
  /// Joint values of the true tip (the encoders; valid when use_kinematics).
  [[nodiscard]] PsmKinematics::Joints measured_js() const;
  [[nodiscard]] const PsmConfig& config() const { return cfg_; }
  /// The reported-tip bias field (ground truth, for tests and analysis).
  [[nodiscard]] Vec3 bias_at(const Vec3& x) const { return bias_(x); }

 private:
  struct Pending { double t_apply; Vec3 goal; };
  static constexpr std::size_t kQueue = 256;
  PsmConfig cfg_;
  SmoothBias bias_;
  Rng rng_;
  double t_ = 0.0;
  double alpha_ = 1.0;              // lag factor per tick: 1 - exp(-dt/tau)
  Vec3 goal_, setpoint_, tip_, measured_;
  std::array<Pending, kQueue> queue_{};
  std::size_t head_ = 0, size_ = 0;
  std::int64_t tick_ = 0;

  void update_measured();
};

}  // namespace frdac::sim
