#pragma once
/// @file tracker.hpp
/// `RegistrationTracker`: keeps the model registered to a stream of camera clouds
/// (paper Sec. II-A "FPFH only in the first round", Sec. III-D2 / Algorithm 1 "A_mc <- TEASER++").
///
/// First frame (and every re-extraction): camera FPFH (model FPFH is computed once in the
/// constructor), mutual matching capped to a few hundred pairs, the TEASER-style robust solve
/// (robust_solver.hpp), then the guarded affine refinement (dense affine ICP from the similarity).
///
/// Later frames reuse the correspondences (re-association [R], docs/registration.md): the model
/// indices of the first-round inliers are mapped onto the new cloud by a gated nearest-neighbour
/// search after the previous transform; a TLS-reweighted similarity is re-solved on these pairs warm-started from
/// the previous pose; then a few warm-started dense affine ICP iterations. Reuse is declared
/// degraded — and features are re-extracted on that frame — when the reused-pair inlier ratio,
/// the absolute inlier count, the residual or the camera coverage falls below its threshold.
///
/// Output: T_camera_model (Affine3, model frame -> camera frame) with a status. On any failure the
/// tracker keeps the last good model and says so (`holding_last_good`). Bad input (empty, NaN,
/// oversized, too few points, a view that sees nothing of the model) yields a status and a reason
/// in bounded time; nothing throws out of `update`.
///
/// Cost: the per-frame path allocates nothing once warmed up (scratch buffers are members).
/// Not thread-safe.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "frdac/core/config_fields.hpp"
#include "frdac/core/transforms.hpp"
#include "frdac/core/types.hpp"
#include "frdac/registration/affine.hpp"
#include "frdac/registration/features.hpp"
#include "frdac/registration/robust_solver.hpp"
#include "frdac/registration/spatial_grid.hpp"

namespace frdac::registration {

struct TrackerConfig {
  FeatureConfig model_features{};   ///< model side (`points` forced to All)
  FeatureConfig camera_features{};  ///< camera side (`points` Surface: keypoints)
  MatchConfig match{};
  RobustSolverConfig solver{};
  AffineConfig affine_guard{};
  bool refine_affine = true;        ///< false = paper-faithful similarity only
  /// With refine_affine = false: refine the similarity by dense similarity ICP (rigid + scale,
  /// point-to-point, same associations as the affine ICP) after every solve. Without it, the tracked
  /// similarity re-solved from the few dozen reused pairs slides along the vessel from frame to
  /// frame (docs/BENCHMARKS.md, registration); with it, it is re-anchored on the whole visible
  /// surface each frame.
  bool refine_similarity = true;
  IcpConfig first_icp{};            ///< dense refinement after the global solve
  IcpConfig frame_icp{};            ///< warm-started refinement per frame (fewer iterations)
  std::size_t icp_model_points = 1500; ///< model points used by the dense ICP (uniform subset)
  int model_views = 26;             ///< > 0: model features per virtual view (view directions on the
                                    ///< cube's faces, edges and corners; back-face culled at
                                    ///< `view_cos`), so model neighbourhoods look like a partial camera
                                    ///< view; 0: one feature set on the whole model
  double view_cos = 0.2;            ///< a model point is seen from view d when n . (-d) > view_cos
  std::size_t max_camera_points = 8000; ///< larger clouds are downsampled (index stride) first
  std::size_t min_camera_points = 50;   ///< fewer -> InvalidInput
  double reuse_gate = 0.006;        ///< [m] nearest-neighbour gate mapping reused pairs onto a new frame
  double reuse_inlier_bound = 0.004;///< [m] TLS bound of the per-frame similarity re-solve
  int reuse_iterations = 4;         ///< TLS re-weighting rounds per frame
  double min_reuse_ratio = 0.5;     ///< degraded when reused inliers < ratio x first-round inliers
  /// ... or below this absolute floor. Low because a re-extraction on a hard frame often finds
  /// only 10-16 inliers: a higher floor declares the next frame degraded although its pairs are
  /// still consistent (the reused pairs only warm-start the dense ICP). Figures: docs/registration.md.
  std::size_t min_reuse_inliers = 10;
  double max_rms = 0.003;           ///< [m] degraded when the ICP residual exceeds this
  double coverage_gate = 0.005;     ///< [m] camera point "explained" within this of the model
  double min_coverage = 0.5;        ///< fraction of (sampled) camera points explained; below = LowOverlap
  std::size_t coverage_samples = 400;
  bool auto_reextract = true;
  /// true (the paper): features extracted and matched once, the correspondences reused on later
  /// frames; false: every frame runs the global round (features + matching + solve), the paper's
  /// "FPFH_new" variant of Fig. 2 (its cost per frame: docs/experiment.md).
  bool reuse_correspondences = true;

  TrackerConfig();
  bool operator==(const TrackerConfig&) const = default;
};

/// The tracker's parameters (core/config_fields.hpp), as the study's `registration` section reads them.
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, TrackerConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("fpfh_first_round_only", c.reuse_correspondences, "reuse correspondences");
  v("affine_refinement", c.refine_affine, "12-dof affine after the similarity (beyond the paper)");
  v("dense_refinement", c.refine_similarity, "dense similarity ICP after each frame's robust solve (beyond the paper)");
}

enum class TrackStatus : std::uint8_t {
  Initialized,     ///< first successful global registration
  Tracked,         ///< reused correspondences, warm-started
  ReExtracted,     ///< reuse degraded; features re-extracted and re-solved on this frame
  Failed,          ///< this frame failed; `T_camera_model` holds the last good model (if any)
};

[[nodiscard]] const char* to_string(TrackStatus s);

struct TrackingResult {
  TrackStatus status = TrackStatus::Failed;
  RegistrationStatus detail = RegistrationStatus::InvalidInput; ///< solver-level status of this frame
  std::string reason;               ///< empty when all went as designed
  Affine3 T_camera_model = Affine3::Identity();  ///< current model (last good on failure)
  Similarity3 S_camera_model;       ///< similarity part (before affine refinement)
  bool has_model = false;           ///< false until the first success
  bool holding_last_good = false;   ///< this frame failed and the previous model is kept
  bool affine_applied = false;      ///< the 12-dof refinement passed its guard
  std::string affine_reason;        ///< why it fell back to the similarity
  std::size_t correspondences = 0;  ///< putative (first round) or reused pairs (tracking)
  std::size_t inliers = 0;
  double inlier_ratio = 0.0;        ///< reused inliers / first-round inliers (tracking)
  double coverage = 0.0;            ///< fraction of sampled camera points within coverage_gate of the model
  double icp_rms = 0.0;             ///< [m]
  bool downsampled = false;         ///< the input was larger than max_camera_points
  StageTimings timings;             ///< features/match/solver/affine [ms]
  double frame_ms = 0.0;            ///< whole update() wall time [ms]
};

class RegistrationTracker {
 public:
  /// `model` is the model cloud in the model frame (N_s points). Normals are taken from it when
  /// present (mesh normals), else estimated. Model FPFH are computed here (offline cost, `model_features_ms`).
  RegistrationTracker(const PointCloud& model, TrackerConfig config = {});
  ~RegistrationTracker();
  RegistrationTracker(const RegistrationTracker&) = delete;
  RegistrationTracker& operator=(const RegistrationTracker&) = delete;

  /// Processes one camera cloud (camera frame). Never throws.
  TrackingResult update(const PointCloud& camera);
  /// Forces feature re-extraction on the next update.
  void request_reextraction() { force_reextract_ = true; }
  /// Forgets the current model (next update runs the global registration).
  void reset();

  [[nodiscard]] bool has_model() const { return has_model_; }
  [[nodiscard]] const Affine3& T_camera_model() const { return T_camera_model_; }
  [[nodiscard]] const TrackerConfig& config() const { return cfg_; }
  [[nodiscard]] double model_features_ms() const { return model_features_ms_; }
  [[nodiscard]] std::string model_reason() const { return model_reason_; }
  [[nodiscard]] std::size_t num_model_features() const { return model_feat_.size(); }
  /// Model indices of the reused correspondences (first-round inliers).
  [[nodiscard]] const std::vector<int>& reused_model_indices() const { return reuse_model_; }
  /// Last frame's pairs (model index, camera index) as used by the solver: first-round putative
  /// pairs on a global frame, re-associated reused pairs on a tracked frame. For benchmarks.
  [[nodiscard]] const std::vector<std::pair<int, int>>& last_pairs() const { return last_pairs_; }
  /// The camera features of the last global round (for benchmarks that feed other solvers).
  [[nodiscard]] const FeatureSet& last_camera_features() const { return cam_feat_; }
  [[nodiscard]] const FeatureSet& model_features() const { return model_feat_; }
  /// The camera cloud actually used by the last update (after any downsampling).
  [[nodiscard]] const std::vector<Vec3>& last_camera_points() const { return *cam_pts_; }

 private:
  bool global_round(const std::vector<Vec3>& cam, TrackingResult& r);
  bool track_round(const std::vector<Vec3>& cam, TrackingResult& r);
  bool refine_and_verify(const std::vector<Vec3>& cam, Similarity3& S, const Affine3& init,
                         const IcpConfig& icp, TrackingResult& r, Affine3& A_out);
  double coverage(const std::vector<Vec3>& cam, const Affine3& A);

  TrackerConfig cfg_;
  std::vector<Vec3> model_pts_, model_nrm_;
  std::vector<int> icp_idx_;
  FeatureSet model_feat_, cam_feat_;
  FeatureMatcher matcher_;
  double model_features_ms_ = 0.0;
  std::string model_reason_;

  bool has_model_ = false, force_reextract_ = false;
  Affine3 T_camera_model_ = Affine3::Identity();
  Similarity3 S_camera_model_;
  std::vector<int> reuse_model_;    // model indices of first-round inliers
  std::size_t reuse_ref_count_ = 0; // first-round inlier count

  // scratch
  SpatialGrid cam_grid_, model_grid_;
  std::vector<Vec3> cam_ds_, model_tf_, pa_, pb_;
  const std::vector<Vec3>* cam_pts_ = &cam_ds_;
  std::vector<std::pair<int, int>> last_pairs_;
  std::vector<int> sel_;
  IcpScratch icp_scratch_;
};

}  // namespace frdac::registration
