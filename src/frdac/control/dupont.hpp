#pragma once
/// @file dupont.hpp
/// Dupont et al.'s single-state elasto-plastic friction model (a standard model) in one dimension,
/// written over position increments (Hayward et al.'s discrete-time form). It is the reference for
/// the optional Dupont breakaway step of the 3-D controller and is checked by test C12.
/// Units SI: m, s, N.

namespace frdac::control {

/// Dupont's breakaway function alpha_m(u), for 0 <= z_ba < z_max: 0 for u <= z_ba, 1 for
/// u >= z_max, 0.5 + 0.5 sin(pi (u - (z_max + z_ba)/2) / (z_max - z_ba)) between. C^1 and
/// monotone non-decreasing in u. With z_ba >= z_max it is the step 1[u >= z_max].
[[nodiscard]] double dupont_alpha_m(double u, double z_ba, double z_max) noexcept;

/// Parameters of the 1-D model (F_s = F_c: no Stribeck term).
struct ElastoPlastic1dConfig {
  double sigma0 = 700.0;        ///< [N/m] bristle stiffness
  double sigma1 = 10.0;         ///< [N s/m] bristle damping
  double sigma2 = 0.0;          ///< [N s/m] viscous friction on the sliding velocity
  double coulomb_force = 10.5;  ///< [N] F_c; z_ss = F_c / sigma0
  double breakaway = 0.010;     ///< [m] z_ba < z_ss
};

/// 1-D elasto-plastic element: z' = x' (1 - alpha(z, x') z / z_ss), F = sigma0 z + sigma1 z' + sigma2 x'.
/// `step` integrates one position increment dx over dt > 0 (exact for the elastic part, |z| <= z_ss).
class ElastoPlastic1d {
 public:
  explicit ElastoPlastic1d(const ElastoPlastic1dConfig& config = {}) : config_(config) {}

  /// Advances by dx [m] over dt [s] > 0 and returns the friction force [N].
  double step(double dx, double dt) noexcept;

  /// alpha(z, x') of the model: 0 on sign mismatch (elastic unloading), alpha_m(|z|) otherwise.
  [[nodiscard]] double alpha(double z, double xdot) const noexcept;

  [[nodiscard]] double z() const { return z_; }
  /// Position of the bristle anchor (the plastic, "slid" displacement) [m].
  [[nodiscard]] double anchor() const { return x_ - z_; }

 private:
  ElastoPlastic1dConfig config_;
  double z_ = 0.0;
  double x_ = 0.0;
};

}  // namespace frdac::control
