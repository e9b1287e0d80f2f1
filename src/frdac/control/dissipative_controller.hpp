#pragma once
/// @file dissipative_controller.hpp
/// The dissipative (energy-redirection) active-constraint controller of FRDAC's AC enforcement
/// (paper Sec. II-C, Eq. (3)). The update law is our reconstruction [R]: docs/control.md, 1.
///
/// The element is an elasto-plastic spring whose elastic displacement z (the paper's v_act, up to
/// sign) is re-projected every tick onto an admissible set A_k = {angle(z, n) <= theta, |z| <= zeta}
/// built from the current penetration axis n (tool -> anatomy), a depth ramp and a motion gate.
/// F_AC = sigma0 * v_act + F_d with v_act = -z and F_d a guarded damping on the elastic rate.
///
/// Contract (each item is a test in tests/control):
///  - frames: every vector is in one Cartesian frame chosen by the caller (the PSM base frame R in
///    the pipeline); units SI: m, s, N, J, rad;
///  - zero force and z = 0 whenever d_min >= d_safe (or no surface is in range);
///  - |sigma0 z| <= F_c (Coulomb ceiling); |F_d| <= F_c;
///  - F_AC . n <= 0: the force never points towards the anatomy;
///  - discrete-time passivity: with E_k = F_AC,k . dx_k (the force of tick k accounted over the
///    displacement of tick k), sum_{k<=N} E_k <= -(V_N - V_0) for every prefix N, and the identity
///    sigma0 z_k . dx_k = (V_k - V_{k-1}) + D_k with D_k >= 0 holds for any input sequence;
///  - bad input (non-finite or infinite d_min, non-finite or zero-length v_pen away from contact,
///    zero-length / non-finite v_mov when it is needed, non-finite dx, non-positive period) yields
///    zero force, a `Status::bad_input` with error flags, holds the state, and never NaN;
///  - `update` does not allocate, lock, log or throw, and runs in constant time.
/// Not guaranteed: passivity of the *user* port in relative-motion mode (the tissue does work), and
/// the one-sample leak of a real sampled loop (see docs/control.md 1.4, closed-loop test C16).

#include <cstdint>
#include <limits>
#include <numbers>
#include <string>

#include "frdac/core/types.hpp"
#include "frdac/core/config_fields.hpp"
#include "frdac/control/dupont.hpp"

namespace frdac::control {

/// Which way the caller's v_pen points (the paper contradicts itself; docs/control.md 1.3).
enum class PenAxis : std::uint8_t {
  tool,    ///< v_pen points from the tissue to the tool, as Eq. (3) (P*_tool - P*_tissue)/d_min and the
           ///< baseline's HIP -> proxy vector; internally n = -v_pen. Default.
  tissue,  ///< v_pen points from the tool to the tissue, as Algorithm 1's FRDAC branch and the DIBS
           ///< query's n_hat; internally n = v_pen.
};

/// Role of the paper's 0.002 m "transition region" (not given in the paper; docs/control.md 1.3).
enum class TransitionRole : std::uint8_t {
  depth_ramp,        ///< lambda = clamp(p / delta, 0, 1) scales the ceiling and the cone (default)
  presliding_width,  ///< no depth ramp (lambda = 1 inside); Dupont breakaway z_ba = z_ss - delta
};

/// Parameters, SI units. Defaults are the paper's values (Sec. III-F) and our readings of what it
/// leaves open [R] (docs/control.md 1.1, 1.3).
struct DissipativeConfig {
  double sigma0 = 700.0;                 ///< [N/m] friction stiffness Sigma0 (0.7 N/mm)
  double sigma1 = 10.0;                  ///< [N s/m] viscous coefficient Sigma1 (0.01 N s/mm), on the elastic rate
  double coulomb_force = 10.5;           ///< [N] Coulomb ceiling F_c; z_ss = F_c / sigma0 = 15 mm
  double transition = 0.002;             ///< [m] transition region delta (see `transition_role`)
  TransitionRole transition_role = TransitionRole::depth_ramp;
  double phi_min = 80.0 * std::numbers::pi / 180.0;   ///< [rad] motion gate fully open below
  double phi_max = 110.0 * std::numbers::pi / 180.0;  ///< [rad] motion gate closed above
  bool motion_gate = true;               ///< false: w = 1 always (the Nearlab rule, test C17)
  double d_safe = 0.010;                 ///< [m] safety distance; penetration p = d_safe - d_min
  double theta_f = 0.0;                  ///< [rad] friction-cone half-angle, in [0, pi/2); 0 = pure redirection
  bool ramp_ceiling = true;              ///< ceiling zeta = lambda*w*z_ss (true) or w*z_ss (false, C17)
  double breakaway_ratio = 1.0;          ///< z_ba / z_ss in (0, 1]; 1 = hard clamp, < 1 = Dupont alpha step
  double move_deadband = 1e-6;           ///< [m] below this |target - tip| the previous gate angle is held
  PenAxis v_pen_points_to = PenAxis::tool;
  bool relative_motion = false;          ///< dx <- dx_tool - dx_surface (reacts to tissue approach; not passive
                                         ///< at the user port)
  bool use_last_axis_on_contact = true;  ///< at d_min <= 0 with v_pen undefined, reuse the last valid axis
                                         ///< (flag kAxisFallback); false: zero force + kBadAxis
  double contact_tolerance = 1e-9;       ///< [m] d_min at or below this counts as "on the surface"

  /// Coulomb length z_ss = F_c / sigma0 [m].
  [[nodiscard]] double z_ss() const { return coulomb_force / sigma0; }
  bool operator==(const DissipativeConfig&) const = default;
};

/// Empty when the configuration is usable, otherwise a one-line reason.
[[nodiscard]] std::string validate(const DissipativeConfig& config);

/// The controller's parameters (core/config_fields.hpp), as the study's `controller` section reads
/// them (d_safe is the study's engagement distance, not a parameter of its own).
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, DissipativeConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("sigma0_n_per_m", c.sigma0, "[N/m]", kNonNegative);
  v("sigma1_ns_per_m", c.sigma1, "[N s/m]", kNonNegative);
  v("coulomb_n", c.coulomb_force, "[N]", kNonNegative);
  v("transition_m", c.transition, "[m]", kPositive);
  v("min_motion_angle_deg", c.phi_min, "[deg]", Degrees{FieldRange{0.0, 180.0}});
  v("max_motion_angle_deg", c.phi_max, "[deg]", Degrees{FieldRange{0.0, 180.0}});  // > min (validate)
}

/// One tick's inputs. All vectors in the caller's frame.
struct DissipativeInput {
  double d_min = std::numeric_limits<double>::quiet_NaN();  ///< [m] clearance CTG-tissue (negative = overlap)
  bool none_in_range = false;  ///< proximity query found nothing within its cut-off (p = -inf, no error)
  Vec3 v_pen = Vec3::Zero();   ///< penetration direction, any positive length (see `PenAxis`)
  Vec3 v_mov = Vec3::Zero();   ///< intended motion direction (tip -> target), any positive length
  double target_distance = std::numeric_limits<double>::infinity();  ///< [m] |P_tar - P_tip|; gate deadband
  Vec3 dx = Vec3::Zero();      ///< [m] tool-point displacement over this tick (P_tip,k - P_tip,k-1)
  Vec3 dx_surface = Vec3::Zero();  ///< [m] surface displacement at P*_tissue (relative-motion mode only)
  double period = 1e-3;        ///< [s] tick period T
};

/// Status of one tick.
enum class DissipativeStatus : std::uint8_t { ok, bad_input };

/// What the element did this tick.
enum class Regime : std::uint8_t {
  off,       ///< outside the forbidden region (p <= 0): released, zero force
  elastic,   ///< 0 < |z| < zeta: the element holds (the predictor may have been redirected, see kRedirected)
  slip,      ///< clamped at the ceiling zeta > 0 (plastic slip, Coulomb)
  released,  ///< z = 0 inside the region (moving away, gate closed, zero ceiling, or nothing stored)
  error,     ///< bad input: zero force, state held
};

/// Flag bits of `DissipativeOutput::flags`.
namespace dissipative_flags {
inline constexpr std::uint32_t kActive = 1u << 0;            ///< p > 0
inline constexpr std::uint32_t kEngaged = 1u << 1;           ///< |z| > 0 after the tick
inline constexpr std::uint32_t kAxisFallback = 1u << 2;      ///< last valid axis reused (tool on the surface)
inline constexpr std::uint32_t kGateHeld = 1u << 3;          ///< deadband: previous gate angle held
inline constexpr std::uint32_t kDampingRejected = 1u << 4;   ///< dissipativity guard zeroed F_d
inline constexpr std::uint32_t kDampingClipped = 1u << 5;    ///< |F_d| clipped to F_c
inline constexpr std::uint32_t kDupontApplied = 1u << 6;     ///< Dupont alpha attenuated the predictor
inline constexpr std::uint32_t kDupontSkipped = 1u << 7;     ///< alpha step skipped to keep D_k >= 0
inline constexpr std::uint32_t kRedirected = 1u << 8;        ///< predictor outside the cone: projected onto it
inline constexpr std::uint32_t kBadDistance = 1u << 16;      ///< d_min NaN or infinite
inline constexpr std::uint32_t kBadAxis = 1u << 17;          ///< v_pen non-finite / zero and no fallback
inline constexpr std::uint32_t kBadMotion = 1u << 18;        ///< v_mov non-finite / zero when needed
inline constexpr std::uint32_t kBadDisplacement = 1u << 19;  ///< dx (or dx_surface) non-finite
inline constexpr std::uint32_t kBadPeriod = 1u << 20;        ///< period <= 0 or non-finite
inline constexpr std::uint32_t kErrorMask = 0xFFFF0000u;
}  // namespace dissipative_flags

/// One tick's outputs. Energies in J; all finite by contract.
struct DissipativeOutput {
  DissipativeStatus status = DissipativeStatus::ok;
  Regime regime = Regime::off;
  std::uint32_t flags = 0;
  Vec3 force = Vec3::Zero();          ///< F_AC [N] = sigma0 * v_act + F_d
  Vec3 damping_force = Vec3::Zero();  ///< F_d [N] (after the guard and the clip)
  Vec3 v_act = Vec3::Zero();          ///< [m] = -z (the paper's "friction component")
  Vec3 z = Vec3::Zero();              ///< [m] elastic displacement after the tick
  Vec3 axis = Vec3::Zero();           ///< n used this tick, unit, tool -> anatomy (zero when off/error)
  double penetration = 0.0;           ///< p = d_safe - d_min [m] (0 when off/error)
  double lambda = 0.0;                ///< depth ramp in [0, 1]
  double gate = 0.0;                  ///< motion gate w in [0, 1]
  double phi = 0.0;                   ///< gate angle angle(v_mov, n) [rad]
  double ceiling = 0.0;               ///< zeta [m]
  double stored_energy = 0.0;         ///< V_k = 0.5 sigma0 |z_k|^2
  double dissipation = 0.0;           ///< D_k >= 0 this tick
  double delivered_energy = 0.0;      ///< E_k = F_AC . dx_port (energy given to the tool this tick)
  Vec3 dx_port = Vec3::Zero();        ///< displacement integrated this tick (dx, or dx - dx_surface; 0 on error)

  [[nodiscard]] bool ok() const { return status == DissipativeStatus::ok; }
};

/// Running energy totals since construction / the last `reset()`.
struct EnergyLedger {
  double delivered = 0.0;         ///< sum E_k [J]
  double max_prefix = -std::numeric_limits<double>::infinity();  ///< max over prefixes of sum E_k [J]
  double dissipated = 0.0;        ///< sum D_k [J]
  double stored = 0.0;            ///< V_N [J]
  double max_identity_residual = 0.0;  ///< max_k |sigma0 z_k.dx_k - (V_k - V_{k-1}) - D_k| [J]
  std::uint64_t ticks = 0;
};

/// The controller. One instance per constrained tool point; not thread-safe (one control loop).
class DissipativeController {
 public:
  /// Throws std::invalid_argument when `validate(config)` fails (start-up only).
  explicit DissipativeController(const DissipativeConfig& config = {});

  /// One control tick. Call it every tick, also when d_min >= d_safe (it releases itself there).
  /// Never throws, never allocates.
  DissipativeOutput update(const DissipativeInput& in) noexcept;

  /// Releases the element and clears the gate memory and the energy ledger.
  void reset() noexcept;

  [[nodiscard]] const DissipativeConfig& config() const { return config_; }
  [[nodiscard]] const Vec3& z() const { return z_; }
  [[nodiscard]] const EnergyLedger& ledger() const { return ledger_; }

  /// Euclidean projection of `a` onto {angle(z, u) <= theta, |z| <= zeta} (u unit, theta in
  /// [0, pi/2), zeta >= 0). Closed form: keep a inside the cone, 0 beyond theta + 90 deg, else its
  /// component along the nearest cone ray; then clamp the length to zeta. Exposed for tests.
  [[nodiscard]] static Vec3 project(const Vec3& a, const Vec3& u, double theta, double zeta) noexcept;

  /// Motion gate w(phi) in [0, 1]: 1 below phi_min, raised cosine between, 0 above phi_max.
  [[nodiscard]] double gate(double phi) const noexcept;

 private:
  DissipativeOutput fail(std::uint32_t error_flags) noexcept;
  void book(DissipativeOutput& out, double v_prev) noexcept;

  DissipativeConfig config_;
  double z_ss_ = 0.0;
  double z_ba_ = 0.0;          // Dupont breakaway length at full ceiling [m]
  Vec3 z_ = Vec3::Zero();
  Vec3 last_axis_ = Vec3::Zero();
  bool has_axis_ = false;
  double phi_prev_ = 0.0;
  bool has_phi_ = false;
  EnergyLedger ledger_;
};

}  // namespace frdac::control
