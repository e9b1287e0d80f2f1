#pragma once
/// @file mtm.hpp
/// The simulated master side of teleoperation (docs/sim.md, "MTM and operator"; the parameters and
/// their sources are in docs/teleop.md, "The simulated operator"): the MTM handle as a 3-D
/// translational mass-damper with a force limit, and a human operator who holds it.
///
/// Device: m dv/dt = F_hand + sat(F_render) - b v, each force held constant over a step (ZOH),
/// integrated in closed form, so a step response is exact to rounding and the energy its damping
/// removes, int b |v|^2 dt, is known exactly per step. sat() scales F_render down to |F| <= f_max.
///
/// Operator: the hand's intent h*(t) (a position in the MTM frame M, given every tick) is seen with a
/// reaction delay, followed at a limited hand speed and low-pass filtered (critically damped, the
/// voluntary bandwidth), then physiological tremor is added (a sum of sinusoids in the tremor band,
/// random directions and phases, a given RMS per axis). The arm is a spring-damper from that
/// reference to the handle, so it yields to the rendered force: F_hand = K (r - x) + B (dr/dt - v).
///
/// Frame M, SI units (m, s, N, kg, J). Deterministic for a seed; no allocation after construction.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "frdac/core/types.hpp"
#include "frdac/core/config_fields.hpp"

namespace frdac::sim {

struct MtmDeviceConfig {
  double mass = 0.2;           ///< [kg] effective translational mass at the handle [A]
  double damping = 1.0;        ///< [N s/m] physical viscous damping at the handle [A]
  double force_limit = 5.0;    ///< [N] largest rendered force magnitude (saturation) [A]
  [[nodiscard]] std::string validate() const;
  bool operator==(const MtmDeviceConfig&) const = default;
};

/// The device's parameters (core/config_fields.hpp), as the study's `teleop` section reads them.
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, MtmDeviceConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("mtm_mass_kg", c.mass, "[kg] MTM effective mass at the handle", FieldRange{0.0, 10.0, true});
  v("mtm_damping_ns_per_m", c.damping, "[N s/m] MTM physical damping", FieldRange{0.0, 100.0});
  v("mtm_force_limit_n", c.force_limit, "[N] MTM force saturation", FieldRange{0.0, 100.0, true});
}

/// What one device step did.
struct MtmStep {
  Vec3 dx = Vec3::Zero();         ///< [m] x(t + h) - x(t)
  Vec3 render_applied = Vec3::Zero();  ///< [N] the rendered force after saturation
  double dissipation = 0.0;       ///< [J] int b |v|^2 dt over the step (exact)
  bool saturated = false;
};

class MtmDevice {
 public:
  /// Throws std::invalid_argument for an invalid config. Starts at rest at `x0`.
  MtmDevice(const MtmDeviceConfig& config, const Vec3& x0);
  /// Advances by h > 0 with both forces held; a non-finite force counts as zero.
  MtmStep step(const Vec3& f_hand, const Vec3& f_render, double h) noexcept;
  [[nodiscard]] const Vec3& position() const { return x_; }
  [[nodiscard]] const Vec3& velocity() const { return v_; }
  [[nodiscard]] const MtmDeviceConfig& config() const { return config_; }

 private:
  MtmDeviceConfig config_;
  Vec3 x_, v_ = Vec3::Zero();
};

struct OperatorConfig {
  double reaction_delay = 0.150;  ///< [s] visuomotor delay of the intent [A]
  double bandwidth_hz = 2.0;      ///< [Hz] corner of the critically damped voluntary-motion filter [A]
  double max_hand_speed = 0.10;   ///< [m/s] fastest intended hand motion [A]
  double arm_stiffness = 300.0;   ///< [N/m] hand endpoint stiffness [A]
  double arm_damping = 10.0;      ///< [N s/m] hand endpoint damping [A]
  double tremor_rms = 1.0e-4;     ///< [m] tremor RMS per axis at the hand (0 = none) [A]
  double tremor_low_hz = 8.0;     ///< [Hz] tremor band [A]
  double tremor_high_hz = 12.0;
  int tremor_components = 12;     ///< sinusoids in the tremor sum (<= 32)
  double period = 1e-3;           ///< [s] the tick at which the intent is given
  std::uint64_t seed = 1;
  [[nodiscard]] std::string validate() const;
  bool operator==(const OperatorConfig&) const = default;
};

/// The operator's parameters (core/config_fields.hpp), as the study's `teleop` section reads them.
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, OperatorConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("reaction_delay_s", c.reaction_delay, "[s] operator's visuomotor delay", FieldRange{0.0, 2.0});
  v("bandwidth_hz", c.bandwidth_hz, "[Hz] operator's voluntary-motion bandwidth", FieldRange{0.0, 50.0, true});
  v("hand_speed_m_per_s", c.max_hand_speed, "[m/s] operator's fastest intended hand motion", FieldRange{0.0, 2.0, true});
  v("arm_stiffness_n_per_m", c.arm_stiffness, "[N/m] hand endpoint stiffness", FieldRange{0.0, 10000.0, true});
  v("arm_damping_ns_per_m", c.arm_damping, "[N s/m] hand endpoint damping", FieldRange{0.0, 1000.0});
  v("tremor_rms_m", c.tremor_rms, "[m] tremor RMS per axis at the hand", FieldRange{0.0, 0.01});
  v("tremor_low_hz", c.tremor_low_hz, "[Hz] tremor band, low end", FieldRange{0.0, 100.0, true});
  v("tremor_high_hz", c.tremor_high_hz, "[Hz] tremor band, high end", FieldRange{0.0, 100.0, true});
}

class SimulatedOperator {
 public:
  static constexpr int kMaxTremor = 32;
  /// Throws std::invalid_argument for an invalid config. The hand starts at rest at `x0`, its
  /// intent there (the delay line is filled with x0).
  SimulatedOperator(const OperatorConfig& config, const Vec3& x0);
  /// One tick (period) at time t [s]: the intent now (non-finite: keep the previous one). Advances
  /// the delay line, the speed limit and the filter; the voluntary reference is then r(t) and moves
  /// on linearly at its rate until the next call.
  void set_intent(double t, const Vec3& intent) noexcept;
  /// The arm's force on the handle at time t (the tremor is evaluated at t) for the handle state.
  [[nodiscard]] Vec3 hand_force(double t, const Vec3& x, const Vec3& v) const noexcept;
  /// The reference the arm pulls towards, tremor included, and its rate.
  [[nodiscard]] Vec3 reference(double t) const noexcept;
  [[nodiscard]] Vec3 reference_rate(double t) const noexcept;
  /// The filtered voluntary reference without tremor.
  [[nodiscard]] const Vec3& voluntary() const { return r_; }
  /// Tremor displacement at t (zero mean, `tremor_rms` RMS per axis over a long window).
  [[nodiscard]] Vec3 tremor(double t) const noexcept;
  [[nodiscard]] const OperatorConfig& config() const { return config_; }

 private:
  OperatorConfig config_;
  std::vector<Vec3> delay_;       // ring of intents, one per period
  std::size_t head_ = 0;
  Vec3 limited_, r_, rdot_ = Vec3::Zero();
  double t_ = 0.0, wn_ = 0.0;
  int n_tremor_ = 0;
  std::array<Vec3, kMaxTremor> tremor_amp_{};
  std::array<double, kMaxTremor> tremor_w_{}, tremor_phase_{};
};

/// One sample interval of the held handle: `substeps` device steps of dt / substeps, the arm's force
/// re-evaluated at each (time t + k h), the rendered force held throughout. Returns the summed
/// displacement and dissipation, the applied (saturated) force and whether it saturated.
MtmStep hold_interval(MtmDevice& device, const SimulatedOperator& hand, double t, const Vec3& f_render, double dt,
                      int substeps) noexcept;

}  // namespace frdac::sim
