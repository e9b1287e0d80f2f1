#pragma once
/// @file pairwise.hpp
/// One registration of a source cloud to a target cloud: the study tracker's first round
/// (tracker.hpp) run once, with its result in the interface the Python API returns
/// (docs/python.md, `frdac.registration.register`).
///
/// Contract:
///  - Inputs in metres, source in its own frame, target in the target frame. The source plays the
///    model's role (features on virtual views of the whole cloud, computed once), the target the
///    camera's (a partial view seen from `viewpoint`).
///  - Correspondence mode (`correspondences`): pairs i -> i, the robust solve only; `fitness` and
///    `rmse_m` are then over the pairs (share within `noise_bound`, RMS of those residuals).
///  - Feature mode, the pipeline: optional voxel downsampling of both sides (`grid_subsample`), PCA normals,
///    FPFH, mutual matching, the TEASER-style robust solve (with or without scale), the dense
///    similarity ICP, and with `affine` the guarded affine refinement. Parameters not set here are
///    the study's (TrackerConfig defaults: a tissue scene of ~0.1 m seen from ~0.2 m).
///  - `fitness` = the fraction of (downsampled) source points whose nearest target point after the
///    alignment lies within `noise_bound`; `rmse_m` = the RMS of those distances.
///  - Never throws for bad data: a status and a one-line reason (too few points, non-finite
///    values, no consensus, a degenerate cloud). std::invalid_argument only for a bad config.
/// Why a function and not only the tracker: users register one pair of files far more often than
/// they track a stream, and the answer needs the fitness, which the tracker does not compute.

#include <limits>
#include <string>
#include <vector>

#include "frdac/core/transforms.hpp"
#include "frdac/core/types.hpp"
#include "frdac/registration/tracker.hpp"

namespace frdac::registration {

struct PairwiseConfig {
  bool scale = true;             ///< estimate the scale (prior [scale_min, scale_max]); false: s = 1
  bool affine = false;           ///< the guarded 12-dof refinement after the similarity (feature mode)
  /// Correspondence mode (TEASER++'s convention): source point i corresponds to target point i
  /// (same counts); only the robust solver runs, with `noise_bound`. No features, no ICP.
  bool correspondences = false;
  double voxel = 0.0;            ///< [m] grid downsampling of both clouds (feature mode); 0 = none
  /// [m] Every length of the study's tracker (radii, bounds, ICP and coverage gates) is multiplied by
  /// length_scale / kStudyLength; 0 = the study's lengths (a tissue scene of ~0.1 m, 6 mm grid).
  double length_scale = 0.0;
  double normal_radius = 0.0;    ///< [m] PCA neighbourhood; 0 = 10/3 length units (study: 0.02)
  double fpfh_radius = 0.0;      ///< [m] FPFH neighbourhood; 0 = 10 length units (study: 0.06)
  double noise_bound = 0.0;      ///< [m] inlier bound of the robust solve and of `fitness`; 0 = 2/3 length units (study: 0.004)
  double scale_min = 0.1;        ///< scale prior (scale = true)
  double scale_max = 10.0;
  int model_views = 26;          ///< source features per virtual view (26) or on the whole cloud (0)
  /// With `scale` (feature mode): a failed round is tried again on the source scaled by sqrt 2,
  /// 1/sqrt 2, 2 and 1/2, the first that registers wins. Why: FPFH radii are absolute lengths, so
  /// features match only near scale 1; scaling the source moves its radii relative to its shape.
  bool scale_search = true;
  Vec3 viewpoint = Vec3::Zero(); ///< [m] target frame: where the target was seen from (normals face it)
  std::uint64_t seed = 1;
};

/// The study's length unit: the camera-side feature grid (FeatureConfig::surface_spacing).
inline constexpr double kStudyLength = 0.006;

/// Empty when usable, otherwise a one-line reason.
[[nodiscard]] std::string validate(const PairwiseConfig& config);

struct PairwiseTimings {  ///< [ms], wall time
  double normals = 0.0;   ///< source (views) + target
  double fpfh = 0.0;      ///< source (views) + target
  double matching = 0.0;
  double solve = 0.0;     ///< robust solve (scale, graph, clique, rotation, translation, polish)
  double refine = 0.0;    ///< dense ICP and the affine refinement
  double total = 0.0;
  StageTimings solver;    ///< the robust solve's stages (scale, graph, clique, rotation, translation, polish)
};

struct PairwiseResult {
  bool ok = false;
  std::string status = "invalid_input";  ///< RegistrationStatus name (to_string)
  std::string reason;                   ///< empty when ok
  Affine3 T_target_source = Affine3::Identity();  ///< the final map (affine when applied, else the similarity)
  Similarity3 similarity;               ///< the similarity part
  bool affine_applied = false;
  std::size_t source_points = 0;        ///< after downsampling
  std::size_t target_points = 0;
  std::size_t correspondences = 0;      ///< putative pairs given to the robust solver
  std::size_t inliers = 0;
  std::size_t max_clique = 0;           ///< size of the consistency graph's max clique (correspondence mode;
                                        ///< feature mode: the tracker does not report it, 0)
  double fitness = 0.0;
  double rmse_m = 0.0;
  double icp_rms_m = 0.0;
  double source_scale_tried = 1.0;      ///< the source scale k whose round is reported (1 unless the scale
                                        ///< search registered at another); timing_ms sums every round tried
  PairwiseTimings timing_ms;
};

/// Registers `source` to `target` (see the file comment). Normals of `source` orient its PCA
/// normals when present.
[[nodiscard]] PairwiseResult register_pair(const PointCloud& source, const PointCloud& target,
                                           const PairwiseConfig& config = {});

/// One Open3D 0.16 baseline of `bench_pair`.
struct PairwiseBaseline {
  std::string method;  ///< open3d_ransac_features | open3d_fgr_features | open3d_ransac_correspondences | open3d_fgr_correspondences
  bool ok = false;
  std::string reason;  ///< Open3D's, when not ok
  Affine3 T_target_source = Affine3::Identity();
  double solve_ms = 0.0;            ///< [ms] the Open3D call only: the features and pairs are ours, not charged
  double fitness = 0.0, rmse_m = 0.0;  ///< as PairwiseResult's (same clouds, same bound)
  double rotation_to_ours_deg = std::numeric_limits<double>::quiet_NaN();  ///< when both are ok
  double translation_to_ours_m = std::numeric_limits<double>::quiet_NaN();
};
struct PairwiseBench {
  PairwiseResult ours;
  std::vector<PairwiseBaseline> baselines;  ///< empty without the Open3D baselines
  bool open3d = false;
  std::string open3d_reason;                ///< why there are none
};
/// `register_pair`, and in the same run Open3D's solvers on the same inputs, one thread:
///  - feature mode: RANSAC on our FPFH features (feature matching, mutual filter, with scaling when
///    `config.scale`), FGR on the same features (rigid), RANSAC on our putative pairs, all on our
///    downsampled clouds (the target after the tracker's own cap), scored like ours;
///  - correspondence mode: RANSAC and FGR on the pairs i -> i.
/// Max correspondence distance of RANSAC: 2 x the noise bound; Open3D is seeded with `config.seed`
/// before each RANSAC, so a run repeats. The baselines run after ours (ours' times are its own). Why: a user's own pair is where a
/// solver is chosen, and a comparison needs the same features, pairs and score.
[[nodiscard]] PairwiseBench bench_pair(const PointCloud& source, const PointCloud& target,
                                       const PairwiseConfig& config = {});

/// The result and the parameters as one JSON object (keys: docs/python.md), serialised.
[[nodiscard]] std::string to_json(const PairwiseResult& result, const PairwiseConfig& config);

}  // namespace frdac::registration
