#pragma once
/// @file control_bench.hpp
/// The AC-enforcement benchmark behind `frdac bench control` (docs/control.md): the dissipative
/// controller's per-tick cost on a realistic input stream (approach, contact, sliding, release,
/// rotating axis; timed tick by tick and in batches, with the timer's own overhead), the Rydén
/// proxy's evaluation time and iteration distribution on simulated noisy 1,000-point clouds of the
/// deforming phantom (the simulated depth camera; a surface sample with depth noise when no camera
/// device is available), and the passivity figure over random runs (control/passivity.hpp).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

namespace frdac::bench {

using Progress = std::function<void(const std::string&)>;

struct ControlBenchConfig {
  std::uint64_t seed = 1;              ///< base seed (controller stream 1, proxy HIP path 2)
  std::size_t passivity_runs = 10000;  ///< random passivity runs
  std::size_t frames = 120;            ///< cloud frames (10 Hz) for the proxy benchmark
  std::size_t evals_per_frame = 4;     ///< proxy evaluations per frame (the paper's loop ran at ~35 Hz)
  std::size_t max_iterations = 50000;  ///< proxy iteration cap (RydenConfig's N_max; the paper states none)
  std::size_t triangles = 40000;       ///< phantom resolution for the simulated camera
  double sigma = 0.00035;              ///< [m] axial depth noise at 500 mm (camera / surface sample)
  double roi_radius = 0.0;             ///< [m] crop the frame around the ROI before downsampling (0 = whole frame)
};

/// The JSON record: "seed", "controllers" ("dissipative", "ryden") and "passivity"; the caller adds
/// the machine line. Throws std::runtime_error when the proxy benchmark cannot run.
[[nodiscard]] nlohmann::json run_control_bench(const ControlBenchConfig& config, const Progress& progress = {});

}  // namespace frdac::bench
