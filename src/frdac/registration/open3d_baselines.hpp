#pragma once
/// @file open3d_baselines.hpp
/// Comparison baselines: Open3D 0.16 RANSAC-based feature matching / correspondence registration and
/// Fast Global Registration, fed with *our* clouds, features and correspondences (the same inputs
/// as our solver). Only for benchmarks; Open3D stays out of this header (compile times).
/// Built when FRDAC_WITH_BASELINES is ON and Open3D is found; otherwise `open3d_available()` is false
/// and every call returns ok = false with a reason.

#include <string>
#include <utility>
#include <vector>

#include "frdac/core/types.hpp"
#include "frdac/registration/features.hpp"

namespace frdac::registration::baselines {

struct BaselineResult {
  bool ok = false;
  Mat4 T_target_source = Mat4::Identity();  ///< Open3D's 4x4 (similarity for RANSAC with scaling, rigid for FGR)
  double ms = 0.0;                          ///< wall time of the Open3D call only [ms]
  double fitness = 0.0;                     ///< Open3D's fitness
  std::size_t inliers = 0;                  ///< Open3D's correspondence_set size
  std::string reason;
};

[[nodiscard]] bool open3d_available();

/// Limits Open3D's OpenMP threads (the benchmark uses 1: "one core").
void set_open3d_threads(int n);
/// Seeds Open3D's random generator (RANSAC's samples): with one thread a seeded call repeats
/// exactly. Why: a comparison with a randomised baseline must be reproducible.
void set_open3d_seed(int seed);

struct RansacParams {
  double max_correspondence_distance = 0.005;  ///< [m]
  bool with_scaling = true;
  double edge_length_check = 0.9;
  int max_iterations = 100000;
  double confidence = 0.999;
  bool mutual_filter = true;
};

/// RegistrationRANSACBasedOnFeatureMatching on the feature points of `model` (source) and `camera`.
[[nodiscard]] BaselineResult ransac_features(const std::vector<Vec3>& model_pts, const FeatureSet& model,
                                           const std::vector<Vec3>& camera_pts, const FeatureSet& camera,
                                           const RansacParams& params);
/// FastGlobalRegistrationBasedOnFeatureMatching (default options).
[[nodiscard]] BaselineResult fgr_features(const std::vector<Vec3>& model_pts, const FeatureSet& model,
                                        const std::vector<Vec3>& camera_pts, const FeatureSet& camera);
/// RegistrationRANSACBasedOnCorrespondence on given index pairs (model index, camera index).
[[nodiscard]] BaselineResult ransac_correspondences(const std::vector<Vec3>& model_pts, const std::vector<Vec3>& camera_pts,
                                                  const std::vector<std::pair<int, int>>& pairs,
                                                  const RansacParams& params);
/// FastGlobalRegistrationBasedOnCorrespondence (default options).
[[nodiscard]] BaselineResult fgr_correspondences(const std::vector<Vec3>& model_pts, const std::vector<Vec3>& camera_pts,
                                               const std::vector<std::pair<int, int>>& pairs);

}  // namespace frdac::registration::baselines
