#pragma once
/// @file bcpd.hpp
/// Non-rigid point set registration written from Hirose's Bayesian Coherent Point Drift
/// (BCPD, IEEE TPAMI 43(7), 2021) and its acceleration BCPD++ (Hirose, "Acceleration of non-rigid
/// point set registration with downsampling and Gaussian process regression", TPAMI 2021).
/// Facts from the papers only; no code copied. Design and parameters: docs/nonrigid.md.
///
/// Model. Source points y_m (M of them, the model) and target points x_n (N, the camera / deformed
/// model). Each target point is drawn from a Gaussian centred at the transformed source point
///   T(y_m) = s R (y_m + v_m) + t,
/// with probability 1 - omega, or from a uniform outlier density over the target's bounding box
/// with probability omega. The displacements v = (v_1..v_M) have the motion-coherence Gaussian-
/// process prior p(v) ∝ exp(-lambda/2 v^T (G^{-1} ⊗ I_3) v), G_mm' = exp(-|y_m - y_m'|^2 / (2 beta^2)).
/// Mixing coefficients alpha_m ~ Dirichlet(kappa 1) (kappa = inf: alpha_m = 1/M). The posterior over
/// (v, alpha, correspondences) and the point estimates of (s, R, t, sigma^2) are found by variational
/// Bayes; each iteration updates, in this order: P (correspondence posteriors, with the
/// exp(-s^2 D Sigma_mm / 2 sigma^2) factor), (v, Sigma), alpha, (s, R, t), sigma^2 (see bcpd.cpp).
///
/// Units and frames. Inputs in metres; the result maps source (model) coordinates into the target
/// frame (T_target_source). Internally both sets are normalised by the *target's* centroid and RMS
/// radius (one common map, so a warm start survives), and `beta`, `lambda`, the tolerances are in
/// those normalised units, as in the reference program (beta = 2 there means twice the RMS radius).
///
/// Accelerations (both documented in the papers):
///  - low-rank G: Nyström sampling of `nystrom_samples` source points, the `rank` leading
///    eigenpairs of the sampled kernel; G ≈ Q Λ Q^T, so the posterior covariance
///    Sigma = Q (lambda Λ^{-1} + Q^T Γ Q)^{-1} Q^T costs O(M K^2) per iteration. `nystrom_samples` = 0
///    (or >= M) uses all points, i.e. the exact eigendecomposition truncated at `eigen_cutoff`
///    (the "full" version);
///  - P near convergence: once 3.5 sigma is small against the set, P is evaluated only over the
///    source points within `truncation_sigmas` sigma of each target point (nanoflann KD-tree on the
///    current T(y)); the neglected terms are below exp(-truncation_sigmas^2 / 2) relative.
/// BCPD++ (`register_bcpd_pp`): both sets downsampled (farthest-point sampling), registered, then the
/// displacement field is interpolated to every source point by the GP posterior mean
/// v(z) = G_zY G_YY^{-1} v_hat (through the same factorisation), see `NonrigidField::apply`.
///
/// Guarantees: never throws on bad data; bad inputs (empty, < 3 points, non-finite, more than
/// `max_points`, degenerate spread, bad parameters) return a status and a reason after O(M + N)
/// work. Deterministic (the Nyström sample is seeded). Not thread-safe per call; calls are
/// independent (no global state). Not guaranteed: the global optimum (VB is a local method; a large
/// initial misalignment needs the similarity part and gamma >= 1, or an affine warm start).

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "frdac/core/transforms.hpp"
#include "frdac/core/types.hpp"

namespace frdac::nonrigid {

struct BcpdConfig {
  double omega = 0.05;      ///< outlier probability in [0, 1)
  double lambda = 2.0;      ///< motion-coherence strength (larger = stiffer; ~1e9 = rigid)
  double beta = 0.5;        ///< Gaussian kernel width [normalised units: target RMS radius]
  double gamma = 1.0;       ///< initial sigma^2 = gamma x (mean squared distance between the sets) / 3
  double kappa = std::numeric_limits<double>::infinity(); ///< Dirichlet concentration of alpha
  bool estimate_similarity = true; ///< update s, R, t (false: keep the initial alignment, v only)
  bool estimate_scale = true;      ///< false: s stays 1
  int max_iterations = 100;
  int min_iterations = 5;
  double tolerance = 1e-4;  ///< stop when the RMS change of T(y) per iteration [normalised] drops below
  double sigma2_min = 1e-8; ///< floor of sigma^2 [normalised^2]
  std::size_t nystrom_samples = 150; ///< Nyström samples for G; 0 = exact (all source points)
  std::size_t rank = 70;    ///< eigenpairs kept (K); clamped to the sample count
  double eigen_cutoff = 1e-10; ///< drop eigenvalues below cutoff x the largest
  bool kdtree = true;       ///< truncated P through a KD-tree once sigma is small
  double truncation_sigmas = 3.5; ///< radius of the truncated P [sigma]
  double kdtree_switch = 0.4; ///< switch to the KD-tree when truncation_sigmas x sigma < this [normalised]
  std::size_t max_points = 200'000; ///< larger inputs are rejected (TooManyPoints); BCPD++ downsamples first
  std::uint64_t seed = 1;   ///< Nyström sample
};

/// BCPD++: downsampling + BCPD + GP interpolation.
struct BcppConfig {
  BcpdConfig bcpd{};
  std::size_t source_samples = 400;  ///< M' (farthest-point sampled); >= source size = no downsampling
  std::size_t target_samples = 400;  ///< N'
  std::size_t max_input_points = 2'000'000; ///< larger inputs are rejected before any work
};

enum class BcpdStatus : std::uint8_t {
  Ok = 0,          ///< converged (tolerance met)
  MaxIterations,   ///< result usable; the tolerance was not met within max_iterations
  InvalidInput,    ///< empty, non-finite, bad parameters, degenerate (zero-spread) sets
  TooFewPoints,    ///< fewer than 3 points in a set
  TooManyPoints,   ///< above max_points / max_input_points
  NumericalFailure ///< sigma^2 or the similarity became non-finite / degenerate during the iterations
};
[[nodiscard]] const char* to_string(BcpdStatus s);
/// Ok or MaxIterations: the transform is usable.
[[nodiscard]] inline bool usable(BcpdStatus s) { return s == BcpdStatus::Ok || s == BcpdStatus::MaxIterations; }

struct BcpdTimings {
  double prepare_ms = 0.0;     ///< validation, normalisation, downsampling
  double kernel_ms = 0.0;      ///< Nyström / eigendecomposition of G
  double iterate_ms = 0.0;     ///< the VB iterations
  double interpolate_ms = 0.0; ///< GP interpolation to the full source (BCPD++)
  double total_ms = 0.0;
};

/// The estimated deformation as a function on source-frame points: it can be applied to any point
/// (model mesh vertices not in the registered subset) by GP interpolation of the displacement.
class NonrigidField {
 public:
  /// T(p) for each p (source frame, metres) -> target frame: A0 (initial map), then p + v(p) with
  /// v interpolated from the nodes, then s R (.) + t. An empty (default) field is the identity.
  [[nodiscard]] std::vector<Vec3> apply(const std::vector<Vec3>& points) const;
  /// Displacement v(p) [m] in the pre-mapped source frame (after A0, before s R . + t).
  [[nodiscard]] Vec3 displacement(const Vec3& p) const;
  /// The initial map A0 and the similarity estimated by BCPD (both target frame, metres).
  [[nodiscard]] const Affine3& initial() const { return A0_; }
  [[nodiscard]] const Similarity3& similarity() const { return S_; }
  [[nodiscard]] bool empty() const { return nodes_.empty(); }
  [[nodiscard]] std::size_t nodes() const { return nodes_.size(); }

 private:
  friend struct FieldBuilder;
  Affine3 A0_ = Affine3::Identity();
  Similarity3 S_;                     // metres
  Vec3 mu_ = Vec3::Zero();            // normalisation: q = (p - mu) / scale
  double scale_ = 1.0;
  double inv_2beta2_ = 1.0;           // normalised
  std::vector<Vec3> nodes_;           // normalised node positions (pre-mapped source)
  std::vector<Vec3> weights_;         // normalised: v(q) = sum_l g(q, node_l) w_l
};

struct BcpdResult {
  BcpdStatus status = BcpdStatus::InvalidInput;
  std::string reason;               ///< empty when Ok
  std::vector<Vec3> deformed;       ///< T(y_m) for every input source point, target frame [m]
  NonrigidField field;              ///< to apply the result to other source-frame points
  Similarity3 T_similarity;         ///< the similarity part s R . + t [m] (after the initial map)
  double sigma2 = 0.0;              ///< final sigma^2 [m^2]
  double n_hat = 0.0;               ///< expected number of inlier target points
  int iterations = 0;
  bool used_kdtree = false;         ///< the truncated P was used at least once
  std::size_t rank = 0;             ///< eigenpairs of G actually used
  std::size_t source_used = 0, target_used = 0;  ///< points registered (after BCPD++ downsampling)
  BcpdTimings timings;
  [[nodiscard]] bool ok() const { return usable(status); }
};

/// BCPD on the given sets. `T_target_source_init` (e.g. the affine pipeline's A_mc) is applied to
/// the source first; then (s, R, t) start at identity and v at 0; a good warm start wants a small
/// gamma (0.01-0.1).
[[nodiscard]] BcpdResult register_bcpd(const std::vector<Vec3>& source, const std::vector<Vec3>& target,
                                       const BcpdConfig& config = {},
                                       const Affine3& T_target_source_init = Affine3::Identity());

/// BCPD++: farthest-point downsampling of both sets to (source_samples, target_samples), BCPD, then
/// GP interpolation of the displacement to every source point (`deformed` has source.size() entries).
/// The non-rigid defaults for the phantom (BCPD++ on 800 + 800 samples, warm-started from the
/// affine result: a smooth, stiff field); used by the study's pipeline and the registration study.
[[nodiscard]] BcppConfig phantom_bcpp_config();

[[nodiscard]] BcpdResult register_bcpd_pp(const std::vector<Vec3>& source, const std::vector<Vec3>& target,
                                          const BcppConfig& config = {},
                                          const Affine3& T_target_source_init = Affine3::Identity());

/// Checks a config; empty string when valid, else the reason.
[[nodiscard]] std::string validate(const BcpdConfig& config);

/// Digamma function psi(x) for x > 0 (used for finite kappa; exposed for tests).
[[nodiscard]] double digamma(double x);

}  // namespace frdac::nonrigid
