#pragma once
/// @file passivity.hpp
/// Randomised passivity stress test of the dissipative controller (tests C9-C11 and C8,
/// docs/control.md "Tests"), shared by
/// tests/control and `frdac bench control`. Each run draws a controller variant (gate on/off, cone
/// angle, Dupont breakaway, transition role) and an excitation: random walks, circles, zig-zags and
/// closed loops of the tool, the penetration axis rotating by up to 30 deg per tick, d_min around
/// d_safe with jumps (moving tissue), noisy and jumping v_mov (jumping targets), random periods and
/// occasional bad samples. Deterministic for a seed. Units SI (J, N, m, s).

#include <cstddef>
#include <cstdint>

namespace frdac::control {

struct PassivityTrialConfig {
  std::size_t ticks = 400;            ///< ticks per run
  double max_axis_rotation = 0.5236;  ///< [rad] largest axis rotation per tick (30 deg)
  bool inject_bad_samples = true;     ///< ~1 % NaN / zero-length inputs (exercise the error path)
};

/// Worst values over one run (or over a study when aggregated).
struct PassivityResult {
  std::size_t runs = 0;
  std::size_t ticks = 0;
  std::size_t active_ticks = 0;        ///< ticks with p > 0
  std::size_t engaged_ticks = 0;       ///< ticks with |z| > 0
  double max_prefix_energy = -1e300;   ///< max over runs and prefixes of sum F_AC . dx [J] (<= 0 ideal)
  double min_dissipation = 1e300;      ///< min_k D_k [J] (>= 0 ideal)
  double max_identity_residual = 0.0;  ///< max |sigma0 z.dx - dV - D| [J]
  double max_force_into_tissue = -1e300;  ///< max F_AC . n [N] (<= 0 ideal)
  double max_damping_power = -1e300;   ///< max F_d . dx [J] (<= 0 ideal)
  double max_force = 0.0;              ///< max |F_AC| [N]
  bool all_finite = true;              ///< no NaN/inf in any output
};

/// One random run.
[[nodiscard]] PassivityResult random_passivity_trial(std::uint64_t seed, const PassivityTrialConfig& config = {});

/// `runs` runs with seeds derive_seed(seed, i), aggregated (worst values).
[[nodiscard]] PassivityResult random_passivity_study(std::uint64_t seed, std::size_t runs,
                                                     const PassivityTrialConfig& config = {});

}  // namespace frdac::control
