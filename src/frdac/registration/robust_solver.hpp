#pragma once
/// @file robust_solver.hpp
/// TEASER-style certifiably-robust registration of putative correspondences (written from the
/// TEASER/TEASER++ papers, Yang, Shi & Carlone T-RO 2021, and the GNC paper, Yang et al. RA-L 2020;
/// design notes: docs/registration.md; no code copied).
///
/// Model: b_i = s R a_i + t + e_i, |e_i| <= beta for inliers, anything for outliers. a_i lie in the
/// source frame, b_i in the target frame; the result is T_target_source.
///
/// Cascade (each stage documented at its function below):
///  1. TRIMs s_ij = |b_ij| / |a_ij| and scale by 1-D TLS adaptive voting (O(K log K)) restricted to a
///     prior interval (or a known scale), plus the other consensus peaks as hypotheses; above
///     `max_scale_pairs` pairs, the peaks of a histogram vote over every pair (O(K), no sort);
///  2. inlier graph at each scale hypothesis: edge (i, j) when | |b_ij| - s |a_ij| | <= 2 beta cbar;
///  3. maximum clique of each (exact bitset branch and bound with a time budget, or heuristic); the
///     largest wins;
///  4. GNC-TLS rotation on the clique's chain TIMs;
///  5. component-wise TLS translation on the clique;
///  6. LS (Umeyama) polish on the final inliers, and (optionally) re-selection of all correspondences
///     within beta of the polished estimate, iterated until stable. TEASER++ itself returns the
///     pre-clique voted scale; the polish re-estimates all seven parameters from every inlier.
/// Guarantees: never throws on bad data; returns a status and a reason. Deterministic (no random
/// sampling).
/// Not guaranteed: optimality when the clique search times out (`clique_optimal == false`).

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "frdac/core/transforms.hpp"
#include "frdac/registration/max_clique.hpp"

namespace frdac::registration {

enum class RegistrationStatus : std::uint8_t {
  Ok = 0,
  InvalidInput,           ///< sizes differ, non-finite values, bad parameters, empty or oversized clouds
  TooFewCorrespondences,  ///< fewer than 3 putative correspondences
  Degenerate,             ///< inliers (or all correspondences) collinear / coincident: pose not observable
  NoConsensus,            ///< fewer than `min_inliers` mutually consistent correspondences
  ScaleOutOfPrior,        ///< the consensus scale lies outside the prior interval
  LowOverlap,             ///< the registered model does not explain the camera cloud
};

[[nodiscard]] const char* to_string(RegistrationStatus s);

/// Per-stage wall times [ms].
struct StageTimings {
  double features_ms = 0.0;  ///< normals + FPFH (filled by the tracker)
  double match_ms = 0.0;     ///< feature matching (tracker)
  double scale_ms = 0.0;
  double graph_ms = 0.0;
  double clique_ms = 0.0;
  double rotation_ms = 0.0;
  double translation_ms = 0.0;
  double polish_ms = 0.0;
  double affine_ms = 0.0;    ///< affine refinement (tracker)
  double total_ms = 0.0;
};

struct RobustSolverConfig {
  double noise_bound = 0.004;   ///< beta [m]: max residual of an inlier (noise + sampling + non-rigid)
  double cbar2 = 1.0;           ///< TLS truncation (squared, in units of the bound)
  bool estimate_scale = true;   ///< false: known-scale mode with s = `known_scale`
  double known_scale = 1.0;
  double scale_min = 0.8;       ///< prior interval of the scale (unknown-scale mode)
  double scale_max = 1.25;
  /// Up to this many pairs, the TLS sweep over all of them (a sort, O(K log K)); above, the
  /// histogram vote over all of them, its top `histogram_hypotheses` peaks judged by their max
  /// clique (O(K); why: at 1,000 correspondences the sort was half the solve).
  std::size_t max_scale_pairs = 200'000;
  /// Other scales tried besides the TLS vote: the strongest local peaks of the pair-scale consensus
  /// over its smooth background (`scale_hypotheses`), each judged by the size of its max clique;
  /// the TLS vote is kept unless another clique is strictly larger. Why: with >= 90 % outliers the
  /// outlier pairs' broad scale distribution outvotes the inliers' narrow spike (the vote alone then
  /// fails on the bunny at 95 %), but a wrong scale has no large mutually consistent set.
  std::size_t scale_hypotheses = 4;   ///< 0 = the TLS vote alone
  /// Above max_scale_pairs: the histogram's strongest peaks judged by their max clique (the top one
  /// included). More than the TLS mode's: the histogram has no winner of its own, and a graph that
  /// cannot beat the incumbent clique costs only its core numbers (in 1 of 120 bunny cases at 95 %
  /// outliers the truth is not among the five strongest).
  std::size_t histogram_hypotheses = 8;
  CliqueConfig clique{};
  bool use_clique = true;       ///< false: all correspondences go to rotation (TEASER "NONE")
  double gnc_factor = 1.4;
  int gnc_max_iterations = 100;
  double gnc_cost_threshold = 1e-12;
  bool polish = true;           ///< LS (Umeyama) on the final inliers
  int reselect_iterations = 2;  ///< re-select all correspondences within beta of the polished fit (0 = off)
  std::size_t min_inliers = 3;
  double collinear_tolerance = 1e-3; ///< sigma_2 / sigma_1 of the centred inlier sources below = degenerate
  std::uint64_t seed = 1;       ///< unused: the solver draws no random numbers (kept for callers that set it)
  bool operator==(const RobustSolverConfig&) const = default;
};

struct RegistrationResult {
  RegistrationStatus status = RegistrationStatus::InvalidInput;
  std::string reason;                 ///< empty when Ok
  Similarity3 T_target_source;        ///< the similarity (identity when not Ok)
  Affine3 A_target_source = Affine3::Identity(); ///< affine (= similarity unless refined by the caller)
  double scale = 1.0;
  std::vector<int> inliers;           ///< indices into the correspondence list, sorted
  std::size_t clique_size = 0;
  bool clique_optimal = false;
  double voted_scale = 1.0;           ///< the voted scale before the clique and the polish (TLS, or the
                                      ///< histogram's top peak above max_scale_pairs)
  double rms_residual = 0.0;          ///< [m] over the inliers
  StageTimings timings;

  [[nodiscard]] bool ok() const { return status == RegistrationStatus::Ok; }
};

/// Solves for T_target_source from putative pairs (src[i] -> dst[i]).
[[nodiscard]] RegistrationResult solve_robust(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                                              const RobustSolverConfig& config = {});

// --- building blocks (exposed for tests) ---------------------------------------------------------

/// 1-D truncated least squares by adaptive voting: minimises
///   sum_k min((x - x_k)^2 / alpha_k^2, cbar2)
/// over x, where `half_width[k]` = sqrt(cbar2) * alpha_k. Candidates are the weighted means of the
/// consensus sets between consecutive interval endpoints (closed intervals; enters before exits at
/// ties), scored with the TEASER-paper cost sum_S w (x_k - xhat)^2 + cbar2 (K - |S|), w = 1/alpha^2.
/// Only candidates in [lo, hi] are accepted. Returns false when no candidate exists.
struct ScalarTlsResult {
  double estimate = 0.0;
  double cost = 0.0;
  std::vector<int> inliers;  ///< k with |x_k - estimate| <= half_width[k]
  bool valid = false;
};
[[nodiscard]] ScalarTlsResult scalar_tls(const std::vector<double>& x, const std::vector<double>& half_width,
                                         double cbar2 = 1.0, double lo = -1e300, double hi = 1e300);

/// Candidate values of a 1-D consensus with a smooth background: the consensus count C(v) (intervals
/// [x_k - h_k, x_k + h_k] covering v) on a log-spaced grid of step `log_step` over [lo, hi] (lo > 0),
/// minus its mean over a window of +-`background` (log units) around v, excluding +-`core` (a
/// smooth background is assumed: the outliers' pair ratios have no steps inside the prior); the
/// `count` highest local maxima at least `core` apart, each refined to the precision-weighted mean
/// of the intervals covering it. Best first; empty when nothing is covered. O(K + bins).
[[nodiscard]] std::vector<double> consensus_peaks(const std::vector<double>& x, const std::vector<double>& half_width,
                                                  double lo, double hi, std::size_t count, double log_step = 0.0025,
                                                  double core = 0.0125, double background = 0.1);

/// GNC-TLS rotation: R minimising sum_k min(|b_k - R a_k|^2 / delta^2, 1) (no centring; the inputs
/// are translation-invariant measurements). Weights >= 0.5 at the end are the inliers.
struct RotationResult {
  Mat3 R = Mat3::Identity();
  std::vector<int> inliers;
  int iterations = 0;
  bool valid = false;
};
[[nodiscard]] RotationResult gnc_tls_rotation(const std::vector<Vec3>& a, const std::vector<Vec3>& b, double delta,
                                              double gnc_factor = 1.4, int max_iterations = 100,
                                              double cost_threshold = 1e-12);

/// Component-wise TLS translation: t_axis = TLS over (b_i - s R a_i)_axis with half-width `bound`;
/// inliers are those inlier on all three axes.
struct TranslationResult {
  Vec3 t = Vec3::Zero();
  std::vector<int> inliers;  ///< indices into the given lists
  bool valid = false;
};
[[nodiscard]] TranslationResult tls_translation(const std::vector<Vec3>& a, const std::vector<Vec3>& b, double s,
                                                const Mat3& R, double bound);

/// Weighted LS similarity (Umeyama) on a subset `idx` of the pairs; w may be null (unit weights).
/// Returns false when degenerate (fewer than 3 pairs, collinear, zero weight).
bool fit_similarity(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, const std::vector<int>& idx,
                    const std::vector<double>* w, bool with_scale, Similarity3& T_dst_src);

/// sigma_2 / sigma_1 of the centred points (0 for fewer than 2 distinct points): 0 = collinear.
[[nodiscard]] double collinearity_ratio(const std::vector<Vec3>& pts, const std::vector<int>& idx);

}  // namespace frdac::registration
