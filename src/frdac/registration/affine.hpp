#pragma once
/// @file affine.hpp
/// 12-dof affine refinement of a similarity (docs/registration.md; beyond the paper, which returns
/// TEASER++'s similarity and calls it "affine" — keep it switchable).
///
/// Two estimators, both ridge-regularised toward the similarity's linear part M0 = s R:
///  - `fit_affine_pairs`: on given correspondences, robust by TLS re-weighting (residual <= gate)
///    iterated until the inlier set is stable;
///  - `affine_icp`: dense affine ICP over model points against the camera cloud (gated nearest
///    neighbours in a SpatialGrid, point-to-plane on the model normals plus a small point-to-point
///    term, back-face culling toward the camera viewpoint).
/// Guard (`check_affine`): the fit falls back to the similarity when the centred, ridged normal
/// matrix is ill-conditioned, det(L) <= 0, or a singular value of L / s leaves [sv_min, sv_max].
/// Units: metres. Frames: A_target_source (model -> camera in the tracker).

#include <cstddef>
#include <string>
#include <vector>

#include "frdac/core/transforms.hpp"
#include "frdac/registration/spatial_grid.hpp"

namespace frdac::registration {

struct AffineConfig {
  double ridge = 1e-2;          ///< lambda relative to the mean squared centred source radius x weight sum
  double max_condition = 1e4;   ///< condition number of the (ridged) 3x3 source covariance above which = fallback
  double sv_min = 0.85;         ///< band of the singular values of L / s (s = similarity scale)
  double sv_max = 1.15;
  int iterations = 5;           ///< robust re-weighting rounds (pairs)
  double gate = 0.004;          ///< [m] TLS residual gate (pairs)
  bool operator==(const AffineConfig&) const = default;
};

struct AffineFit {
  Affine3 A = Affine3::Identity();
  bool affine = false;          ///< true: the 12-dof fit was accepted; false: fell back to the similarity
  std::string reason;           ///< why it fell back (empty when accepted)
  double condition = 0.0;       ///< condition number of the source covariance (ridged)
  std::size_t inliers = 0;
  double rms = 0.0;             ///< [m]
};

/// Checks an affine against the similarity scale `s`: det > 0 and singular values of L/s in band.
/// Returns an empty string when acceptable, otherwise the reason.
[[nodiscard]] std::string check_affine(const Affine3& A, double s, const AffineConfig& config);

/// Robust 12-dof affine on pairs src[idx[k]] -> dst[idx[k]], started from / regularised toward `prior`.
[[nodiscard]] AffineFit fit_affine_pairs(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                                         const std::vector<int>& idx, const Similarity3& prior,
                                         const AffineConfig& config);

struct IcpConfig {
  int iterations = 8;
  double gate_start = 0.008;    ///< [m] max correspondence distance at the first iteration
  double gate_end = 0.003;      ///< [m] ... shrunk geometrically to this at the last
  double point_weight = 0.1;    ///< weight of the point-to-point term relative to point-to-plane
  double ridge = 1e-3;          ///< lambda relative to the weighted source spread (toward `prior`)
  bool affine = true;           ///< false: similarity-only ICP (rigid + scale, point-to-point)
  bool back_face_cull = true;   ///< drop model points whose transformed normal faces away from `viewpoint`
  Vec3 viewpoint = Vec3::Zero();///< camera centre in the target frame [m]
  double min_inlier_fraction = 0.05; ///< of the candidate points; below -> stop (not enough support)
  double converge_tol = 1e-6;   ///< [m] stop when the update moves points by less than this
  bool operator==(const IcpConfig&) const = default;
};

struct IcpResult {
  Affine3 A = Affine3::Identity();
  bool ok = false;
  std::string reason;
  std::size_t inliers = 0;      ///< associations used at the last iteration
  std::size_t candidates = 0;   ///< model points considered (after culling) at the last iteration
  double rms = 0.0;             ///< [m] residual of the last iteration's associations
  int iterations = 0;
};

/// Scratch buffers for affine_icp (reuse across frames to avoid allocation).
struct IcpScratch {
  std::vector<int> pairs_src, pairs_dst;
};

/// Dense affine ICP: model points `src[idx]` with unit normals `src_normals` (model frame) onto the
/// target points indexed by `grid` (built on `dst`). Starts at `init`; regularised toward `prior`'s
/// linear part. The guard of `check_affine` is applied by the caller.
[[nodiscard]] IcpResult affine_icp(const std::vector<Vec3>& src, const std::vector<Vec3>& src_normals,
                                   const std::vector<int>& idx, const std::vector<Vec3>& dst, const SpatialGrid& grid,
                                   const Affine3& init, const Similarity3& prior, const IcpConfig& config,
                                   IcpScratch* scratch = nullptr);

/// Best affine (LS) mapping src[i] -> dst[i] over all i (the oracle of the benchmark). Returns false
/// when degenerate.
bool fit_affine_ls(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, Affine3& A);

}  // namespace frdac::registration
