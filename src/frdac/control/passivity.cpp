#include "frdac/control/passivity.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "frdac/control/dissipative_controller.hpp"
#include "frdac/core/rng.hpp"

namespace frdac::control {
namespace {

Vec3 random_unit(Rng& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  for (;;) {
    const Vec3 v(g(rng), g(rng), g(rng));
    const double n = v.norm();
    if (n > 1e-6) return v / n;
  }
}

Vec3 any_perpendicular(const Vec3& n, Rng& rng) {
  for (;;) {
    const Vec3 v = random_unit(rng);
    const Vec3 p = v - v.dot(n) * n;
    const double l = p.norm();
    if (l > 1e-3) return p / l;
  }
}

void merge(PassivityResult& into, const PassivityResult& r) {
  into.runs += r.runs;
  into.ticks += r.ticks;
  into.active_ticks += r.active_ticks;
  into.engaged_ticks += r.engaged_ticks;
  into.max_prefix_energy = std::max(into.max_prefix_energy, r.max_prefix_energy);
  into.min_dissipation = std::min(into.min_dissipation, r.min_dissipation);
  into.max_identity_residual = std::max(into.max_identity_residual, r.max_identity_residual);
  into.max_force_into_tissue = std::max(into.max_force_into_tissue, r.max_force_into_tissue);
  into.max_damping_power = std::max(into.max_damping_power, r.max_damping_power);
  into.max_force = std::max(into.max_force, r.max_force);
  into.all_finite = into.all_finite && r.all_finite;
}

}  // namespace

namespace {

/// The tool's motion of one trial: a random walk, a circle, a zig-zag or a closed loop (a walk and
/// its exact reverse).
struct Excitation {
  int family = 0;
  double step = 0.0;
  Vec3 c_u = Vec3::Zero(), c_v = Vec3::Zero();
  double c_r = 0.0, c_w = 0.0;
  Vec3 z_dir = Vec3::Zero();
  int z_half = 1;
  std::vector<Vec3> loop;

  template <class Gauss, class Uniform>
  Vec3 motion(std::size_t k, std::size_t ticks, const Vec3& n, Rng& rng, Gauss& g, Uniform& U) {
    switch (family) {
      case 0: return step * Vec3(g(rng), g(rng), g(rng)) + U(-1.0, 1.0) * step * n;
      case 1: {
        const double a0 = c_w * static_cast<double>(k);
        const double a1 = c_w * static_cast<double>(k + 1);
        return c_r * ((std::cos(a1) - std::cos(a0)) * c_u + (std::sin(a1) - std::sin(a0)) * c_v);
      }
      case 2: {
        const double sgn = ((static_cast<int>(k) / z_half) % 2 == 0) ? 1.0 : -1.0;
        return sgn * step * z_dir + 0.1 * step * Vec3(g(rng), g(rng), g(rng));
      }
      default: {
        if (k < ticks / 2) {
          const Vec3 dx = step * Vec3(g(rng), g(rng), g(rng)) + U(-1.0, 1.0) * step * n;
          loop.push_back(dx);
          return dx;
        }
        const std::size_t j = ticks - 1 - k;
        return j < loop.size() ? Vec3(-loop[j]) : Vec3::Zero();
      }
    }
  }
};

/// The independent checks of one tick: finite outputs, the energy delivered to the tool over its
/// true displacement, dissipation, the force into the tissue, damping power and the energy identity.
void check_tick(const DissipativeOutput& out, const Vec3& dx, const Vec3& n, const DissipativeConfig& cc,
                double& prefix, double& v_prev, Vec3& last_n, PassivityResult& res) {
  const bool finite = out.force.allFinite() && out.z.allFinite() && std::isfinite(out.dissipation) &&
                      std::isfinite(out.stored_energy) && std::isfinite(out.delivered_energy);
  res.all_finite = res.all_finite && finite;
  ++res.ticks;
  if (out.flags & dissipative_flags::kActive) ++res.active_ticks;
  if (out.flags & dissipative_flags::kEngaged) ++res.engaged_ticks;
  prefix += out.force.dot(dx);  // energy delivered to the tool over its true displacement
  res.max_prefix_energy = std::max(res.max_prefix_energy, prefix);
  res.min_dissipation = std::min(res.min_dissipation, out.dissipation);
  const Vec3 axis_used = (out.flags & dissipative_flags::kAxisFallback) ? last_n : n;
  if (out.ok() && (out.flags & dissipative_flags::kActive)) {
    res.max_force_into_tissue = std::max(res.max_force_into_tissue, out.force.dot(axis_used));
    if (!(out.flags & dissipative_flags::kAxisFallback)) last_n = n;
  }
  res.max_damping_power = std::max(res.max_damping_power, out.damping_force.dot(out.dx_port));
  res.max_force = std::max(res.max_force, out.force.norm());
  const double v_now = 0.5 * cc.sigma0 * out.z.squaredNorm();
  const double identity = cc.sigma0 * out.z.dot(out.dx_port) - (v_now - v_prev) - out.dissipation;
  res.max_identity_residual = std::max(res.max_identity_residual, std::abs(identity));
  v_prev = v_now;
}

}  // namespace

PassivityResult random_passivity_trial(std::uint64_t seed, const PassivityTrialConfig& cfg) {
  Rng rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  auto U = [&](double a, double b) { return a + (b - a) * u01(rng); };
  auto coin = [&](double p) { return u01(rng) < p; };

  // ---- controller variant ----
  DissipativeConfig cc;
  cc.motion_gate = coin(0.8);
  cc.theta_f = coin(0.5) ? 0.0 : U(0.0, 0.8);
  cc.breakaway_ratio = coin(0.6) ? 1.0 : U(0.2, 0.95);
  cc.transition_role = coin(0.85) ? TransitionRole::depth_ramp : TransitionRole::presliding_width;
  cc.ramp_ceiling = coin(0.85);
  cc.v_pen_points_to = coin(0.5) ? PenAxis::tool : PenAxis::tissue;
  if (coin(0.2)) cc.sigma1 = U(0.0, 50.0);
  DissipativeController ctl(cc);

  // ---- excitation ----
  Excitation ex;
  ex.family = static_cast<int>(rng() % 4);  // 0 walk, 1 circle, 2 zig-zag, 3 closed loop
  ex.step = std::exp(U(std::log(1e-5), std::log(3e-3)));  // typical step length [m]
  Vec3 n = random_unit(rng);  // tool -> anatomy
  Vec3 x = Vec3::Zero();
  double d = cc.d_safe + U(-0.01, 0.01);
  Vec3 target = x + 0.05 * U(0.0, 1.0) * random_unit(rng);
  // circle
  ex.c_u = random_unit(rng);
  ex.c_v = any_perpendicular(ex.c_u, rng);
  ex.c_r = U(0.002, 0.03);
  ex.c_w = U(0.01, 0.5);
  // zig-zag
  ex.z_dir = (U(-1.0, 1.0) * n + any_perpendicular(n, rng)).normalized();
  ex.z_half = 1 + static_cast<int>(rng() % 40);
  ex.loop.reserve(cfg.ticks);

  PassivityResult res;
  res.runs = 1;
  double prefix = 0.0;
  double v_prev = 0.0;
  Vec3 last_n = n;
  for (std::size_t k = 0; k < cfg.ticks; ++k) {
    // tool motion
    Vec3 dx = ex.motion(k, cfg.ticks, n, rng, g, U);
    if (coin(0.02)) dx *= U(3.0, 10.0);  // jerks
    x += dx;

    // penetration axis: rotating, sometimes by up to max_axis_rotation in one tick
    if (coin(0.5)) {
      const double angle = coin(0.2) ? U(0.0, cfg.max_axis_rotation) : U(0.0, 0.05);
      n = Eigen::AngleAxisd(angle, any_perpendicular(n, rng)) * n;
      n.normalize();
    }
    // clearance: the tool approaching along n, moving tissue, jumps; kept around d_safe
    d -= dx.dot(n);
    d += 2e-4 * g(rng);
    if (coin(0.02)) d += U(-0.005, 0.005);
    if (d > 0.03) d = 0.03 - U(0.0, 0.01);
    if (d < -0.01) d = -0.01 + U(0.0, 0.005);

    // intended motion: jumping targets, noise, deadband
    if (coin(0.02)) target = x + 0.05 * U(0.0, 1.0) * random_unit(rng);
    Vec3 v_mov = (target - x) + 0.002 * Vec3(g(rng), g(rng), g(rng));
    if (coin(0.05)) v_mov = random_unit(rng);
    double target_distance = (target - x).norm();
    if (coin(0.03)) target_distance = U(0.0, 2e-6);

    DissipativeInput in;
    in.d_min = d;
    const double scale = std::exp(U(std::log(0.1), std::log(10.0)));
    in.v_pen = (cc.v_pen_points_to == PenAxis::tool ? -scale : scale) * n;
    in.v_mov = v_mov;
    in.target_distance = target_distance;
    in.dx = dx;
    in.period = coin(0.7) ? 1e-3 : U(1e-4, 2e-2);
    if (coin(0.01)) in.none_in_range = true;
    if (cfg.inject_bad_samples && coin(0.01)) {
      switch (rng() % 6) {
        case 0: in.d_min = std::numeric_limits<double>::quiet_NaN(); break;
        case 1: in.d_min = std::numeric_limits<double>::infinity(); break;
        case 2: in.v_pen = Vec3::Zero(); break;          // on the surface (fallback) or bad axis
        case 3: in.v_mov = Vec3::Zero(); in.target_distance = 1.0; break;
        case 4: in.period = 0.0; break;
        default: in.dx = Vec3::Constant(std::numeric_limits<double>::quiet_NaN()); break;
      }
      if (in.v_pen.squaredNorm() == 0.0 && coin(0.5)) in.d_min = 0.0;
      in.none_in_range = false;
    }

    const DissipativeOutput out = ctl.update(in);

    check_tick(out, dx, n, cc, prefix, v_prev, last_n, res);
  }
  return res;
}

PassivityResult random_passivity_study(std::uint64_t seed, std::size_t runs, const PassivityTrialConfig& config) {
  PassivityResult all;
  for (std::size_t i = 0; i < runs; ++i) merge(all, random_passivity_trial(derive_seed(seed, i), config));
  return all;
}

}  // namespace frdac::control
