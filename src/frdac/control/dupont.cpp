#include "frdac/control/dupont.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace frdac::control {

double dupont_alpha_m(double u, double z_ba, double z_max) noexcept {
  if (u >= z_max) return 1.0;
  if (u <= z_ba) return 0.0;
  const double mid = 0.5 * (z_max + z_ba);
  return 0.5 + 0.5 * std::sin(std::numbers::pi * (u - mid) / (z_max - z_ba));
}

double ElastoPlastic1d::alpha(double z, double xdot) const noexcept {
  if (z == 0.0 || xdot == 0.0) return 0.0;
  if ((z > 0.0) != (xdot > 0.0)) return 0.0;  // reversal: purely elastic unloading
  const double z_ss = config_.coulomb_force / config_.sigma0;
  return dupont_alpha_m(std::abs(z), config_.breakaway, z_ss);
}

double ElastoPlastic1d::step(double dx, double dt) noexcept {
  if (!(dt > 0.0) || !std::isfinite(dx)) return config_.sigma0 * z_;
  const double z_ss = config_.coulomb_force / config_.sigma0;
  const double xdot = dx / dt;
  // Sub-step so that one increment never exceeds 1 % of z_ss (keeps the explicit update accurate).
  const int n = std::clamp(static_cast<int>(std::ceil(std::abs(dx) / (0.01 * z_ss))), 1, 100000);
  const double h = dx / n;
  const double z0 = z_;
  for (int i = 0; i < n; ++i) {
    const double a = alpha(z_, h);
    z_ += h * (1.0 - a * z_ / z_ss);
    z_ = std::clamp(z_, -z_ss, z_ss);
  }
  x_ += dx;
  const double zdot = (z_ - z0) / dt;
  return config_.sigma0 * z_ + config_.sigma1 * zdot + config_.sigma2 * xdot;
}

}  // namespace frdac::control
