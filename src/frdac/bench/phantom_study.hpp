#pragma once
/// @file phantom_study.hpp
/// The paper's registration study on the procedural phantom (Sec. II-A, Fig. 2), shared by
/// `frdac study registration` and `frdac bench nonrigid`.
///
/// Models: the phantom at rest (default 23,996 triangles = 12,000 vertices, Fig. 2 caption), and its
/// static inspiration / expiration states (phantom/deformation.hpp: +-kAmplitudeRespiratory along
/// the displacement directions with the Sailer weights). Vertex indices are shared, so the ground
/// truth of every vertex is known.
/// Scenario (per seed): the model cloud = n_s distinct rest vertices (seeded random subset, mesh
/// normals); the target cloud = n_m distinct deformed vertices (an independent subset, the same
/// indices for inspiration and expiration so that FPFH_old pairs can be reused by index), moved by a
/// seeded rigid "camera" motion (~10 deg, ~2 cm).
/// Error: the paper's (1/N) sum_i |P_i^gt - P_i^reg| [mm] over all N phantom vertices, where P^reg
/// applies the estimated map (affine, or BCPD++ field) to the rest vertices.
/// Affine pipeline: FPFH (registration/features.hpp) on both clouds, mutual matching, the
/// TEASER-style robust solve, guarded dense affine ICP (back-face culling off: the target is a whole
/// model, not a camera view). FPFH_old: the rest->inspiration putative pairs re-solved on the
/// expiration target (no target features computed); FPFH_new: features re-extracted on it.
/// Non-rigid: BCPD++ warm-started from the affine result.

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "frdac/core/transforms.hpp"
#include "frdac/core/types.hpp"
#include "frdac/nonrigid/bcpd.hpp"

namespace frdac::bench {

using nonrigid::BcppConfig;
using nonrigid::BcpdResult;

struct StudyModels {
  TriangleMesh rest;
  std::vector<Vec3> rest_normals;
  std::vector<Vec3> inspiration, expiration;                 ///< vertex positions (phantom frame)
  std::vector<Vec3> inspiration_normals, expiration_normals; ///< area-weighted normals of the deformed meshes
  double generate_ms = 0.0;
};

/// Generates the phantom (`triangles`, even) and its two static states. Throws on a bad count.
[[nodiscard]] StudyModels make_study_models(std::size_t triangles = 23996);

struct Scenario {
  std::vector<std::size_t> model_idx, target_idx;  ///< vertex indices of the two clouds
  Affine3 T_camera_world = Affine3::Identity();    ///< the seeded rigid motion applied to the target
};
[[nodiscard]] Scenario make_scenario(std::size_t vertices, std::size_t n_s, std::size_t n_m, std::uint64_t seed);

/// A cloud from vertices (and normals), by index, mapped by T.
[[nodiscard]] PointCloud make_cloud(const std::vector<Vec3>& v, const std::vector<Vec3>& n,
                                    const std::vector<std::size_t>& idx, const Affine3& T);

/// The paper's mean vertex error [mm]: (1/N) sum |a_i - b_i| * 1000.
[[nodiscard]] double mean_vertex_error_mm(const std::vector<Vec3>& a, const std::vector<Vec3>& b);

struct AffineRun {
  bool ok = false;
  std::string reason;
  Affine3 A = Affine3::Identity();   ///< T_target_model (affine when the guard accepted it)
  Similarity3 S;                     ///< the robust solver's similarity
  bool affine_applied = false;
  std::vector<std::pair<int, int>> pairs;  ///< putative (model cloud idx, target cloud idx)
  std::size_t inliers = 0;
  double model_features_ms = 0.0;    ///< offline (model side)
  double target_features_ms = 0.0;   ///< 0 when pairs were reused
  double match_ms = 0.0;
  double solve_ms = 0.0;             ///< robust solver
  double icp_ms = 0.0;               ///< affine ICP + guard
  double online_ms = 0.0;            ///< target features + match + solve + ICP
};

struct AffinePipelineConfig {
  bool refine_affine = true;     ///< false: similarity only (the paper's TEASER++ output)
  double normal_radius = 0.02;   ///< [m]
  double feature_radius = 0.06;  ///< [m]
};

/// Runs our affine pipeline. When `reuse` is given, its pairs (indices into the clouds) are used
/// instead of matching features (FPFH_old: no features computed). Otherwise model features are
/// computed per call (timed apart as the offline cost).
[[nodiscard]] AffineRun run_affine_pipeline(const PointCloud& model, const PointCloud& target,
                                            const std::vector<std::pair<int, int>>* reuse = nullptr,
                                            const AffinePipelineConfig& config = {});

}  // namespace frdac::bench
