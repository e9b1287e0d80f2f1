#include "frdac/control/dissipative_controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

namespace frdac::control {
namespace {

using namespace dissipative_flags;

constexpr double kMinDirectionLength = 1e-12;  // a direction shorter than this is "zero-length"

/// Projection onto the cone part only, with how it acted. u unit, theta in [0, pi/2).
struct ConeProjection {
  Vec3 point;
  bool moved = false;   // the predictor was outside the cone
};

ConeProjection project_cone(const Vec3& a, const Vec3& u, double theta) noexcept {
  const double ap = a.dot(u);
  const Vec3 a_perp = a - ap * u;
  const double r = a_perp.norm();
  if (theta <= 0.0) {
    if (r == 0.0 && ap >= 0.0) return {a, false};
    if (ap <= 0.0) return {Vec3::Zero(), true};
    return {ap * u, true};
  }
  const double ct = std::cos(theta);
  const double st = std::sin(theta);
  if (r * ct <= ap * st) return {a, false};  // psi <= theta (implies ap >= 0)
  const double ay = ap * ct + r * st;         // a . y, y the nearest cone generator
  if (ay <= 0.0) return {Vec3::Zero(), true};  // psi >= theta + 90 deg
  // Here r > 0: r == 0 with ap < 0 gives ay < 0 above.
  const Vec3 y = ct * u + (st / r) * a_perp;
  return {ay * y, true};
}

Vec3 clamp_norm(const Vec3& v, double limit, bool& clamped) noexcept {
  const double n2 = v.squaredNorm();
  clamped = false;
  if (n2 > limit * limit) {
    clamped = true;
    if (limit <= 0.0) return Vec3::Zero();
    return v * (limit / std::sqrt(n2));
  }
  return v;
}

/// Step 5, the predictor: a = z_prev + dx, attenuated along z^ by Dupont's alpha above the breakaway
/// displacement (scaled to the ceiling zeta) while loading; `dupont` tells whether it was.
Vec3 dupont_predictor(const Vec3& a, const Vec3& z_prev, const Vec3& dx, double z_ba, double z_ss, double zeta,
                      bool& dupont) noexcept {
  dupont = false;
  const double z_norm = z_prev.norm();
  if (!(z_ba < z_ss && zeta > 0.0 && z_norm > 0.0)) return a;
  const Vec3 z_hat = z_prev / z_norm;
  const double load = z_hat.dot(dx);
  const double z_ba_eff = z_ba * zeta / z_ss;
  if (!(load > 0.0 && z_norm > z_ba_eff)) return a;
  const double alpha = dupont_alpha_m(z_norm, z_ba_eff, zeta);
  dupont = alpha > 0.0;
  return a - (alpha * (z_norm / zeta) * load) * z_hat;
}

/// Step 6, the corrector: the prediction projected onto the admissible set (the cone of half-angle
/// theta about n, clamped to |z| <= zeta), with its regime and whether the cone moved it.
Vec3 correct(const Vec3& pred, const Vec3& n, double theta, double zeta, Regime& regime, bool& redirected) noexcept {
  redirected = false;
  if (!(zeta > 0.0)) {
    regime = Regime::released;
    return Vec3::Zero();
  }
  const ConeProjection cone = project_cone(pred, n, theta);
  bool clamped = false;
  const Vec3 zn = clamp_norm(cone.point, zeta, clamped);
  redirected = cone.moved;
  if (zn.squaredNorm() == 0.0)
    regime = Regime::released;
  else if (clamped)
    regime = Regime::slip;
  else
    regime = Regime::elastic;
  return zn;
}

/// Step 7: the damping force on the elastic rate (z_new - b) / period, zeroed when it would feed
/// energy into the motion or push towards the anatomy (the dissipativity guard), clipped at the
/// Coulomb force.
Vec3 damping_force(const DissipativeConfig& c, const Vec3& z_new, const Vec3& b, const Vec3& dx, const Vec3& n,
                   double period, std::uint32_t& flags) noexcept {
  Vec3 f_d = (-c.sigma1 / period) * (z_new - b);
  if (f_d.dot(dx) > 0.0 || f_d.dot(n) > 0.0) {
    if (f_d.squaredNorm() > 0.0) flags |= dissipative_flags::kDampingRejected;
    f_d.setZero();
  }
  if (const double fd2 = f_d.squaredNorm(); fd2 > c.coulomb_force * c.coulomb_force) {
    f_d *= c.coulomb_force / std::sqrt(fd2);
    flags |= dissipative_flags::kDampingClipped;
  }
  return f_d;
}

}  // namespace

std::string validate(const DissipativeConfig& c) {
  auto finite_pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!finite_pos(c.sigma0)) return "sigma0 must be finite and > 0 [N/m]";
  if (!(std::isfinite(c.sigma1) && c.sigma1 >= 0.0)) return "sigma1 must be finite and >= 0 [N s/m]";
  if (!finite_pos(c.coulomb_force)) return "coulomb_force must be finite and > 0 [N]";
  if (!finite_pos(c.transition)) return "transition must be finite and > 0 [m]";
  if (c.transition_role == TransitionRole::presliding_width && !(c.transition < c.z_ss()))
    return "presliding_width needs transition < z_ss = coulomb_force / sigma0";
  if (!(std::isfinite(c.phi_min) && std::isfinite(c.phi_max) && 0.0 <= c.phi_min &&
        c.phi_min < c.phi_max && c.phi_max <= std::numbers::pi))
    return "motion angles need 0 <= phi_min < phi_max <= pi [rad]";
  if (!finite_pos(c.d_safe)) return "d_safe must be finite and > 0 [m]";
  if (!(std::isfinite(c.theta_f) && c.theta_f >= 0.0 && c.theta_f < 0.5 * std::numbers::pi))
    return "theta_f must be in [0, pi/2) [rad]";
  if (!(c.breakaway_ratio > 0.0 && c.breakaway_ratio <= 1.0)) return "breakaway_ratio must be in (0, 1]";
  if (!(std::isfinite(c.move_deadband) && c.move_deadband >= 0.0)) return "move_deadband must be >= 0 [m]";
  if (!(std::isfinite(c.contact_tolerance) && c.contact_tolerance >= 0.0))
    return "contact_tolerance must be >= 0 [m]";
  return {};
}

DissipativeController::DissipativeController(const DissipativeConfig& config) : config_(config) {
  if (const auto why = validate(config_); !why.empty())
    throw std::invalid_argument("DissipativeConfig: " + why);
  z_ss_ = config_.z_ss();
  z_ba_ = config_.transition_role == TransitionRole::presliding_width ? z_ss_ - config_.transition
                                                                       : config_.breakaway_ratio * z_ss_;
}

void DissipativeController::reset() noexcept {
  z_.setZero();
  last_axis_.setZero();
  has_axis_ = false;
  phi_prev_ = 0.0;
  has_phi_ = false;
  ledger_ = EnergyLedger{};
}

double DissipativeController::gate(double phi) const noexcept {
  if (phi <= config_.phi_min) return 1.0;
  if (phi >= config_.phi_max) return 0.0;
  return 0.5 * (1.0 + std::cos(std::numbers::pi * (phi - config_.phi_min) / (config_.phi_max - config_.phi_min)));
}

Vec3 DissipativeController::project(const Vec3& a, const Vec3& u, double theta, double zeta) noexcept {
  if (!(zeta > 0.0)) return Vec3::Zero();
  bool clamped = false;
  return clamp_norm(project_cone(a, u, theta).point, zeta, clamped);
}

void DissipativeController::book(DissipativeOutput& out, double v_prev) noexcept {
  const double identity = config_.sigma0 * out.z.dot(out.dx_port) - (out.stored_energy - v_prev) - out.dissipation;
  ledger_.delivered += out.delivered_energy;
  ledger_.max_prefix = std::max(ledger_.max_prefix, ledger_.delivered);
  ledger_.dissipated += out.dissipation;
  ledger_.stored = out.stored_energy;
  ledger_.max_identity_residual = std::max(ledger_.max_identity_residual, std::abs(identity));
  ++ledger_.ticks;
}

DissipativeOutput DissipativeController::fail(std::uint32_t error_flags) noexcept {
  DissipativeOutput out;
  out.status = DissipativeStatus::bad_input;
  out.regime = Regime::error;
  out.flags = error_flags | (z_.squaredNorm() > 0.0 ? kEngaged : 0u);
  out.z = z_;  // state held: a single bad sample does not discard the stored displacement
  out.v_act = -z_;
  out.stored_energy = 0.5 * config_.sigma0 * z_.squaredNorm();
  book(out, out.stored_energy);
  return out;
}

DissipativeOutput DissipativeController::update(const DissipativeInput& in) noexcept {
  const DissipativeConfig& c = config_;
  // ---- validate the boundary ----
  std::uint32_t err = 0;
  if (!(std::isfinite(in.period) && in.period > 0.0)) err |= kBadPeriod;
  if (!in.none_in_range && !std::isfinite(in.d_min)) err |= kBadDistance;
  if (!in.dx.allFinite() || (c.relative_motion && !in.dx_surface.allFinite())) err |= kBadDisplacement;
  if (err != 0) return fail(err);

  const Vec3 dx = c.relative_motion ? Vec3(in.dx - in.dx_surface) : in.dx;
  const Vec3 z_prev = z_;
  const double v_prev = 0.5 * c.sigma0 * z_prev.squaredNorm();

  // ---- step 1: outside the forbidden region ----
  const double p = in.none_in_range ? -std::numeric_limits<double>::infinity() : c.d_safe - in.d_min;
  if (!(p > 0.0)) {
    DissipativeOutput out;
    out.regime = Regime::off;
    out.dx_port = dx;
    out.dissipation = v_prev;  // the released elastic energy is dissipated, never returned
    z_.setZero();
    book(out, v_prev);
    return out;
  }

  // ---- the penetration axis n (tool -> anatomy) ----
  std::uint32_t flags = kActive;
  Vec3 n;
  const double pen_len = in.v_pen.allFinite() ? in.v_pen.norm() : 0.0;
  if (pen_len > kMinDirectionLength) {
    n = in.v_pen / pen_len;
    if (c.v_pen_points_to == PenAxis::tool) n = -n;
  } else if (c.use_last_axis_on_contact && has_axis_ && in.d_min <= c.contact_tolerance) {
    n = last_axis_;
    flags |= kAxisFallback;
  } else {
    return fail(kBadAxis);
  }

  // ---- step 3: motion gate ----
  double phi = phi_prev_;
  if (in.target_distance <= c.move_deadband && has_phi_) {
    flags |= kGateHeld;
  } else {
    const double mov_len = in.v_mov.allFinite() ? in.v_mov.norm() : 0.0;
    if (!(mov_len > kMinDirectionLength)) return fail(kBadMotion);
    phi = std::atan2(in.v_mov.cross(n).norm(), in.v_mov.dot(n));
  }
  // Commit the per-tick memory only now that the input is known to be good.
  last_axis_ = n;
  has_axis_ = true;
  phi_prev_ = phi;
  has_phi_ = true;

  // ---- steps 2 and 4: ramp, gate, admissible set ----
  const double lambda = c.transition_role == TransitionRole::depth_ramp ? std::clamp(p / c.transition, 0.0, 1.0) : 1.0;
  const double w = c.motion_gate ? gate(phi) : 1.0;
  const double zeta = (c.ramp_ceiling ? lambda : 1.0) * w * z_ss_;
  const double theta = lambda * c.theta_f;

  // ---- step 5: predictor (optional Dupont attenuation) ----
  const Vec3 a = z_prev + dx;
  bool dupont = false;
  const Vec3 a_tilde = dupont_predictor(a, z_prev, dx, z_ba_, z_ss_, zeta, dupont);

  // ---- step 6: corrector = projection onto the admissible set ----
  auto dissipation = [&](const Vec3& zn) {
    return c.sigma0 * zn.dot(a - zn) + 0.5 * c.sigma0 * (zn - z_prev).squaredNorm();
  };
  Regime regime = Regime::elastic;
  bool redirected = false;
  Vec3 z_new = correct(a_tilde, n, theta, zeta, regime, redirected);
  double D = dissipation(z_new);
  if (dupont) {
    if (D < 0.0) {  // skip the alpha step on a tick where it would break D_k >= 0 (docs/control.md 1.4)
      z_new = correct(a, n, theta, zeta, regime, redirected);
      D = dissipation(z_new);
      flags |= kDupontSkipped;
    } else {
      flags |= kDupontApplied;
    }
  }
  if (redirected) flags |= kRedirected;
  const Vec3 b = project(z_prev, n, theta, zeta);

  // ---- step 7: damping on the elastic rate, with the dissipativity guard ----
  const Vec3 f_d = damping_force(c, z_new, b, dx, n, in.period, flags);

  // ---- steps 8 and 9: output and energy bookkeeping ----
  z_ = z_new;
  DissipativeOutput out;
  out.regime = regime;
  out.z = z_new;
  out.v_act = -z_new;
  out.damping_force = f_d;
  out.force = c.sigma0 * out.v_act + f_d;
  out.axis = n;
  out.penetration = p;
  out.lambda = lambda;
  out.gate = w;
  out.phi = phi;
  out.ceiling = zeta;
  out.stored_energy = 0.5 * c.sigma0 * z_new.squaredNorm();
  out.dissipation = D;
  out.dx_port = dx;
  out.delivered_energy = out.force.dot(dx);
  if (z_new.squaredNorm() > 0.0) flags |= kEngaged;
  out.flags = flags;
  book(out, v_prev);
  return out;
}

}  // namespace frdac::control
