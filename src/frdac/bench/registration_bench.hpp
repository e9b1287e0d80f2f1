#pragma once
/// @file registration_bench.hpp
/// The AC-generation benchmark behind `frdac bench registration` (docs/registration.md).
///
/// Phantom mode (run_registration_bench): the paper's registration size (8,000, 8,000) on the
/// procedural phantom (model: N_s points sampled on the rest mesh), the simulated depth camera
/// (partial view, noise, dropouts) on the deforming phantom, camera clouds uniformly downsampled to
/// N_m points, and a breathing sequence at 10 Hz. Our tracker (first round: features + matching +
/// robust solve + affine refinement; later frames: reused correspondences) against Open3D 0.16
/// RANSAC (with scaling) and FGR on the same clouds, features and correspondences, all
/// single-threaded, in the same process. Errors: the paper's (1/N) sum |P_gt - P_reg| [mm] over all
/// model mesh vertices, against the true deformed mesh mapped into the camera frame; the oracle is
/// the best (LS) affine from the ground-truth vertex correspondences.
///
/// Pair mode (pair_bench_methods): the user's pair registered as `frdac register` does, against
/// Open3D's solvers on the same clouds, features and pairs (registration::bench_pair); no ground
/// truth, so each is scored by fitness and RMSE against the target and by its difference from ours.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "frdac/registration/pairwise.hpp"
#include "frdac/sim/depth_camera.hpp"

namespace frdac::bench {

using Progress = std::function<void(const std::string&)>;

/// What the phantom benchmark runs (the CLI's options; the defaults are the paper's size).
struct RegistrationBenchConfig {
  std::uint64_t seed = 1;               ///< camera pose, noise and model sampling
  double noise_scale = 1.0;             ///< multiplies every camera noise term (0 = exact geometry)
  std::string level = "fast";           ///< deformation level (phantom::parse_level)
  int frames = 20;                      ///< >= 2; the first is the global round
  std::size_t model_points = 8000;      ///< N_s
  std::size_t camera_points = 8000;     ///< N_m
  std::size_t triangles = 122806;       ///< phantom size
  bool paper_literal_radii = false;     ///< normals 0.06 m / features 0.02 m (the paper's labels)
  bool similarity_only = false;         ///< no 12-dof affine refinement (the paper's solver alone)
  bool open3d = true;                   ///< run the Open3D baselines (when built with Open3D)
  double flying_blend = sim::CameraConfig{}.flying_blend_probability;
};

/// The phantom benchmark's JSON ("bench", "simd", "config", "methods": frdac, open3d_ransac,
/// open3d_fgr); the caller adds the machine line. Progress lines (one per frame) go to `progress`.
/// Throws std::runtime_error when the world cannot be built, the model is unusable or the level
/// unknown.
[[nodiscard]] nlohmann::json run_registration_bench(const RegistrationBenchConfig& config, const Progress& progress = {});

/// The pair benchmark's per-method JSON: "frdac" (registration::to_json plus `comparable_ms`, our
/// cost without the features the baselines are given) and one record per Open3D baseline.
[[nodiscard]] nlohmann::json pair_bench_methods(const registration::PairwiseBench& b, const registration::PairwiseConfig& cfg);

}  // namespace frdac::bench
