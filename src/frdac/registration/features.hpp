#pragma once
/// @file features.hpp
/// Normals, FPFH descriptors (Rusu et al., ICRA 2009) and feature-space correspondences.
///
/// Written from the FPFH paper and Open3D's documented conventions (its pair-feature sign convention
/// and its "own SPFH added" variant; docs/registration.md; no code copied).
///
/// Design (why it is not the textbook "every point against every point within r"):
///  - The radius neighbourhoods are taken over a *search surface*: a grid subsample of the cloud with
///    spacing `surface_spacing` (one point per cell, the one nearest the cell centre). A histogram is
///    a distribution over the ball, so a spatially uniform subsample estimates it with far fewer
///    pairs; at 0.06 m on 8,000 points the full neighbourhood has ~10^3 points (~10^7 pairs per
///    cloud), the subsampled one far fewer. Both clouds use the same metric spacing, so their
///    histograms stay comparable.
///    `surface_spacing = 0` uses every point (textbook behaviour, for cross-checks).
///  - Features are computed on the search-surface points (`FeaturePoints::Surface`, the camera
///    default: these are the keypoints) or on every input point (`FeaturePoints::All`, the model
///    default: computed once, offline, so every model point can be matched).
///  - Normals: PCA over the surface neighbours within `normal_radius`, oriented to agree with
///    reference normals when given (model: mesh normals) or towards `viewpoint` (camera: its origin).
///  - Radii (the paper, Sec. III-F, says "FPFH search radius = 0.02 m, FPFH normal radius = 0.06 m",
///    the reverse of the usual convention): defaults normals 0.02 m / features 0.06 m; the literal
///    assignment is `FeatureConfig::paper_literal()`.
///
/// Units: metres. Frames: features are invariant to the cloud's frame (rigid motions), so each cloud
/// is processed in its own frame (model frame, camera frame).

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "frdac/core/types.hpp"

namespace frdac::registration {

inline constexpr int kFpfhDim = 33;

enum class FeaturePoints { Surface, All };

struct FeatureConfig {
  double normal_radius = 0.02;    ///< [m] PCA neighbourhood for normals
  double feature_radius = 0.06;   ///< [m] SPFH/FPFH neighbourhood
  double surface_spacing = 0.006; ///< [m] grid spacing of the search surface; 0 = all points
  bool same_side_neighbours = true; ///< use only neighbours whose normal faces the same side (n_p.n_q > 0):
                                    ///< a cheap self-occlusion model so model and partial camera
                                    ///< neighbourhoods agree on thin tubes
  FeaturePoints points = FeaturePoints::Surface;
  Vec3 viewpoint = Vec3::Zero();  ///< [m] normals face this point when no reference normals are given
  std::size_t min_neighbours = 5; ///< points with fewer surface neighbours get no feature
  bool normals_from_reference = false; ///< use the reference normals as they are (no PCA); else PCA
                                       ///< normals oriented by them (same estimator on both clouds)

  /// The paper's literal radii (normal 0.06 m, feature 0.02 m), Sec. III-F.
  [[nodiscard]] static FeatureConfig paper_literal() {
    FeatureConfig c;
    c.normal_radius = 0.06;
    c.feature_radius = 0.02;
    return c;
  }
  bool operator==(const FeatureConfig&) const = default;
};

/// Features of one cloud. Row k describes input point `indices[k]`.
struct FeatureSet {
  std::vector<int> indices;            ///< into the input points
  std::vector<Vec3> normals;           ///< unit normal at each feature point
  std::vector<float> data;             ///< row-major, kFpfhDim floats per feature point
  double normals_ms = 0.0;             ///< wall time of the normal estimation
  double fpfh_ms = 0.0;                ///< wall time of the SPFH/FPFH stage
  std::string reason;                  ///< empty on success, else why no features were produced

  [[nodiscard]] std::size_t size() const { return indices.size(); }
  [[nodiscard]] const float* row(std::size_t k) const { return data.data() + k * kFpfhDim; }
};

/// Computes FPFH features. `reference_normals` (same size as points, may be null) orient the
/// normals. Non-finite input gives an empty set with a reason. Deterministic.
[[nodiscard]] FeatureSet compute_fpfh(const std::vector<Vec3>& points, const std::vector<Vec3>* reference_normals,
                                      const FeatureConfig& config);

/// Grid subsample: one point per cell of edge `spacing` (the one closest to the cell centre),
/// returned as sorted indices. Deterministic, O(N).
[[nodiscard]] std::vector<int> grid_subsample(const std::vector<Vec3>& points, double spacing);

/// A putative correspondence: model (source) point index -> camera (target) point index, indices
/// into the clouds passed to compute_fpfh; `score` = nearest/second-nearest feature distance ratio
/// (lower is more distinctive).
struct Correspondence {
  int source = -1;
  int target = -1;
  float score = 1.0f;
};

struct MatchConfig {
  bool mutual = true;              ///< keep (i, j) only if each is the other's nearest neighbour
  double ratio = 1.0;              ///< Lowe ratio d1/d2 threshold; >= 1 disables the test
  bool tuple_test = false;         ///< FGR tuple test on random triples
  double tuple_scale = 0.95;       ///< tau of the tuple test
  std::size_t tuple_trials_per_corr = 100;
  std::size_t max_correspondences = 300; ///< cap (most distinctive first); 0 = no cap. The robust
                                         ///< solve is quadratic in the count (docs/registration.md)
  std::uint64_t seed = 1;          ///< for the tuple test
  float kd_eps = 1.0f;             ///< approximate 33-D search: neighbours within (1 + eps) of the true
                                   ///< nearest distance (0 = exact)
  bool operator==(const MatchConfig&) const = default;
};

struct MatchResult {
  std::vector<Correspondence> correspondences;  ///< sorted by score (best first), capped
  std::size_t mutual_count = 0;    ///< after the mutual/ratio/tuple filters, before the cap
  double ms = 0.0;
};

/// Matches camera features against model features in 33-D (nanoflann KD-tree on the model side,
/// built once). Not thread-safe for concurrent `match` calls.
class FeatureMatcher {
 public:
  FeatureMatcher();
  ~FeatureMatcher();
  FeatureMatcher(FeatureMatcher&&) noexcept;
  FeatureMatcher& operator=(FeatureMatcher&&) noexcept;
  FeatureMatcher(const FeatureMatcher&) = delete;
  FeatureMatcher& operator=(const FeatureMatcher&) = delete;

  /// Builds the model-side index (keeps a copy of the features).
  void set_model(const FeatureSet& model);
  [[nodiscard]] bool has_model() const;

  /// Matches; model/camera point coordinates (the clouds the features were computed on) are needed
  /// only for the tuple test.
  [[nodiscard]] MatchResult match(const FeatureSet& camera, const MatchConfig& config,
                                  const std::vector<Vec3>* model_points = nullptr,
                                  const std::vector<Vec3>* camera_points = nullptr) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

namespace detail {
/// The FPFH angle feature's bin (of 11 on [-pi, pi]) of atan2(y, x), as the features compute it
/// (sign tests, no atan2), and by the atan2 formula it must equal; exposed for tests.
[[nodiscard]] int fpfh_angle_bin(double y, double x);
[[nodiscard]] int fpfh_angle_bin_atan2(double y, double x);
}  // namespace detail

}  // namespace frdac::registration
