/// @file bcpd.cpp
/// BCPD / BCPD++ (see bcpd.hpp for the model and the contract). Written from the papers' update
/// equations (Hirose, TPAMI 2021, Sec. 4 "Algorithm" and the BCPD++ paper's GP interpolation).
#include "frdac/nonrigid/bcpd.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <nanoflann.hpp>
#include <random>

#include "frdac/core/downsample.hpp"
#include "frdac/core/rng.hpp"
#include "frdac/core/timer.hpp"
#include "frdac/nonrigid/bcpd_kernels.hpp"

namespace frdac::nonrigid {

const char* to_string(BcpdStatus s) {
  switch (s) {
    case BcpdStatus::Ok: return "ok";
    case BcpdStatus::MaxIterations: return "max_iterations";
    case BcpdStatus::InvalidInput: return "invalid_input";
    case BcpdStatus::TooFewPoints: return "too_few_points";
    case BcpdStatus::TooManyPoints: return "too_many_points";
    case BcpdStatus::NumericalFailure: return "numerical_failure";
  }
  return "unknown";
}

double digamma(double x) {
  if (!(x > 0.0) || !std::isfinite(x)) return std::numeric_limits<double>::quiet_NaN();
  double r = 0.0;
  while (x < 10.0) {  // recurrence psi(x) = psi(x + 1) - 1/x
    r -= 1.0 / x;
    x += 1.0;
  }
  const double f = 1.0 / (x * x);
  // asymptotic series: ln x - 1/(2x) - sum B_2k / (2k x^2k)
  r += std::log(x) - 0.5 / x -
       f * (1.0 / 12.0 - f * (1.0 / 120.0 - f * (1.0 / 252.0 - f * (1.0 / 240.0 - f * (1.0 / 132.0)))));
  return r;
}

std::string validate(const BcpdConfig& c) {
  if (!(c.omega >= 0.0 && c.omega < 1.0)) return "omega must be in [0, 1)";
  if (!(c.lambda > 0.0) || !std::isfinite(c.lambda)) return "lambda must be finite and > 0";
  if (!(c.beta > 0.0) || !std::isfinite(c.beta)) return "beta must be finite and > 0";
  if (!(c.gamma > 0.0) || !std::isfinite(c.gamma)) return "gamma must be finite and > 0";
  if (!(c.kappa > 0.0)) return "kappa must be > 0 (inf allowed)";
  if (c.max_iterations < 1) return "max_iterations must be >= 1";
  if (!(c.tolerance >= 0.0)) return "tolerance must be >= 0";
  if (!(c.sigma2_min > 0.0)) return "sigma2_min must be > 0";
  if (!(c.eigen_cutoff >= 0.0 && c.eigen_cutoff < 1.0)) return "eigen_cutoff must be in [0, 1)";
  if (!(c.truncation_sigmas > 0.0)) return "truncation_sigmas must be > 0";
  if (c.max_points < 3) return "max_points must be >= 3";
  return {};
}

// ---------------------------------------------------------------------------------------------
// NonrigidField

struct FieldBuilder {
  static void set(NonrigidField& f, const Affine3& A0, const Similarity3& S_m, const Vec3& mu, double scale,
                  double beta, std::vector<Vec3> nodes, std::vector<Vec3> weights) {
    f.A0_ = A0;
    f.S_ = S_m;
    f.mu_ = mu;
    f.scale_ = scale;
    f.inv_2beta2_ = 1.0 / (2.0 * beta * beta);
    f.nodes_ = std::move(nodes);
    f.weights_ = std::move(weights);
  }
};

Vec3 NonrigidField::displacement(const Vec3& p) const {
  const Vec3 q = (A0_ * p - mu_) / scale_;
  Vec3 v = Vec3::Zero();
  for (std::size_t l = 0; l < nodes_.size(); ++l) v += std::exp(-(q - nodes_[l]).squaredNorm() * inv_2beta2_) * weights_[l];
  return scale_ * v;
}

std::vector<Vec3> NonrigidField::apply(const std::vector<Vec3>& points) const {
  std::vector<Vec3> out(points.size());
  const std::size_t L = nodes_.size();
  Eigen::ArrayXd nx(L), ny(L), nz(L), wx(L), wy(L), wz(L);
  for (std::size_t l = 0; l < L; ++l) {
    const auto i = static_cast<Eigen::Index>(l);
    nx[i] = nodes_[l].x(), ny[i] = nodes_[l].y(), nz[i] = nodes_[l].z();
    wx[i] = weights_[l].x(), wy[i] = weights_[l].y(), wz[i] = weights_[l].z();
  }
  const Mat3 sR = S_.s * S_.R;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3 p1 = A0_ * points[i];
    Vec3 q = (p1 - mu_) / scale_;
    if (L > 0) {
      double v[3];
      kernels::gaussian_field(nx.data(), ny.data(), nz.data(), wx.data(), wy.data(), wz.data(), L, q.data(),
                              inv_2beta2_, v);
      q += Vec3(v[0], v[1], v[2]);
    }
    // back to metres, then the similarity (metres)
    out[i] = sR * (scale_ * q + mu_) + S_.t;
  }
  return out;
}

namespace {

using Mat3X = Eigen::Matrix<double, 3, Eigen::Dynamic>;
using MatX = Eigen::MatrixXd;
using VecX = Eigen::VectorXd;

double ms_since(const Stopwatch& w) { return w.elapsed_ms(); }

/// nanoflann adaptor over a 3 x M column-major matrix.
struct ColsAdaptor {
  const Mat3X* m = nullptr;
  [[nodiscard]] std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(m->cols()); }
  [[nodiscard]] double kdtree_get_pt(std::size_t i, std::size_t d) const {
    return (*m)(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(i));
  }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, ColsAdaptor>, ColsAdaptor, 3,
                                                   std::uint32_t>;

std::string check_points(const std::vector<Vec3>& p, const char* name, std::size_t max_points, BcpdStatus& st) {
  if (p.empty()) {
    st = BcpdStatus::InvalidInput;
    return std::string(name) + " is empty";
  }
  if (p.size() < 3) {
    st = BcpdStatus::TooFewPoints;
    return std::string(name) + " has " + std::to_string(p.size()) + " points (need >= 3)";
  }
  if (p.size() > max_points) {
    st = BcpdStatus::TooManyPoints;
    return std::string(name) + " has " + std::to_string(p.size()) + " points (limit " + std::to_string(max_points) + ")";
  }
  for (const Vec3& x : p)
    if (!x.allFinite()) {
      st = BcpdStatus::InvalidInput;
      return std::string(name) + " contains a non-finite coordinate";
    }
  return {};
}

bool affine_ok(const Affine3& A) {
  if (!A.matrix().allFinite()) return false;
  const double det = A.linear().determinant();
  return std::isfinite(det) && std::abs(det) > 1e-12;
}

/// The core VB loop on normalised, validated sets. Y: pre-mapped source (3 x M), X: target (3 x N).
struct Core {
  const BcpdConfig& c;
  const Mat3X& Y;
  const Mat3X& X;
  // outputs
  Mat3X Yhat;
  MatX nodes_w;               // L x 3 interpolation weights
  std::vector<Eigen::Index> node_idx;
  double s = 1.0, sigma2 = 1.0, n_hat = 0.0;
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();
  int iterations = 0;
  bool converged = false, used_kdtree = false;
  std::size_t rank = 0;
  double kernel_ms = 0.0;
  std::string fail;

  Core(const BcpdConfig& cfg, const Mat3X& y, const Mat3X& x) : c(cfg), Y(y), X(x) {}

  std::vector<std::pair<std::uint32_t, double>> nbrs;  // radius-search scratch
  ColsAdaptor adaptor{&Yhat};                          // the k-d tree's view of Yhat
  Eigen::ArrayXd d2, e;                                // dense P-step scratch (M each)

  // Low-rank kernel: G ≈ Q diag(lam) Q^T (Q = U_K exactly, or Nyström from L nodes), the prior
  // lambda Λ^{-1} and the interpolation map U_K Λ^{-1}. False (with `fail`) when unusable.
  MatX Q, ULinv;
  VecX prior;
  Eigen::Index K = 0;
  bool low_rank_kernel() {
    const Eigen::Index M = Y.cols();
    Stopwatch kw;
    const std::size_t Ms = static_cast<std::size_t>(M);
    const std::size_t L = (c.nystrom_samples == 0 || c.nystrom_samples >= Ms) ? Ms : c.nystrom_samples;
    node_idx.resize(L);
    if (L == Ms) {
      std::iota(node_idx.begin(), node_idx.end(), Eigen::Index{0});
    } else {
      std::vector<Eigen::Index> all(Ms);
      std::iota(all.begin(), all.end(), Eigen::Index{0});
      Rng rng(c.seed);
      for (std::size_t k = 0; k < L; ++k) {
        std::uniform_int_distribution<std::size_t> U(k, Ms - 1);
        std::swap(all[k], all[U(rng)]);
      }
      std::copy(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(L), node_idx.begin());
      std::sort(node_idx.begin(), node_idx.end());
    }
    const double inv2b2 = 1.0 / (2.0 * c.beta * c.beta);
    const auto Li = static_cast<Eigen::Index>(L);
    MatX Gml(M, Li);
    for (Eigen::Index l = 0; l < Li; ++l) {
      const Vec3 yl = Y.col(node_idx[static_cast<std::size_t>(l)]);
      Gml.col(l) = ((Y.colwise() - yl).colwise().squaredNorm().array() * -inv2b2).matrix().transpose();
      kernels::exp_inplace(Gml.col(l).data(), static_cast<std::size_t>(M));
    }
    MatX Gll(Li, Li);
    for (Eigen::Index l = 0; l < Li; ++l) Gll.row(l) = Gml.row(node_idx[static_cast<std::size_t>(l)]);
    Eigen::SelfAdjointEigenSolver<MatX> es(Gll);
    if (es.info() != Eigen::Success) {
      fail = "eigendecomposition of the kernel failed";
      return false;
    }
    const VecX& ev = es.eigenvalues();  // ascending
    const double emax = ev[Li - 1];
    K = 0;
    const Eigen::Index kcap = c.rank == 0 ? Li : std::min<Eigen::Index>(Li, static_cast<Eigen::Index>(c.rank));
    while (K < kcap && ev[Li - 1 - K] > c.eigen_cutoff * emax && ev[Li - 1 - K] > 0.0) ++K;
    if (K == 0) {
      fail = "kernel has no usable eigenvalue";
      return false;
    }
    rank = static_cast<std::size_t>(K);
    VecX lam(K);
    MatX UK(Li, K);
    for (Eigen::Index k = 0; k < K; ++k) {
      lam[k] = ev[Li - 1 - k];
      UK.col(k) = es.eigenvectors().col(Li - 1 - k);
    }
    ULinv = UK * lam.cwiseInverse().asDiagonal();  // L x K
    Q = (L == Ms) ? UK : MatX(Gml * ULinv);        // M x K: G ≈ Q diag(lam) Q^T
    prior = c.lambda * lam.cwiseInverse();          // lambda Λ^{-1}
    kernel_ms = ms_since(kw);

    return true;
  }

  // P step, radius search on the current Yhat (truncated at `radius`): nu, PX and sum_n nu'_n |x_n|^2.
  double p_step_tree(const VecX& c_m, double inv2s2, double out_term, double radius, VecX& nu, Mat3X& PX) {
    const Eigen::Index N = X.cols();
    double sum_xnu = 0.0;
    KdTree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree.buildIndex();
    nanoflann::SearchParams sp(32, 0.0, false);
    const double r2 = radius * radius;
    for (Eigen::Index n = 0; n < N; ++n) {
      const Vec3 x = X.col(n);
      nbrs.clear();
      tree.radiusSearch(x.data(), r2, nbrs, sp);
      double sum = 0.0;
      for (auto& [m, dd] : nbrs) {
        const double w = c_m[m] * std::exp(-dd * inv2s2);
        dd = w;
        sum += w;
      }
      const double den = sum + out_term;
      if (!(den > 1e-300) || sum <= 0.0) continue;
      const double inv = 1.0 / den;
      double pn = 0.0;
      for (const auto& [m, w] : nbrs) {
        const double p = w * inv;
        nu[m] += p;
        PX.col(m) += p * x;
        pn += p;
      }
      sum_xnu += pn * x.squaredNorm();
    }
    return sum_xnu;
  }

  // P step, dense over every source point.
  double p_step_dense(const VecX& c_m, double inv2s2, double out_term, VecX& nu, Mat3X& PX) {
    const Eigen::Index M = Y.cols(), N = X.cols();
    if (d2.size() != M) {  // once per run: overwritten for every target point
      d2.resize(M);
      e.resize(M);
    }
    double sum_xnu = 0.0;
    for (Eigen::Index n = 0; n < N; ++n) {
      const double x0 = X(0, n), x1 = X(1, n), x2 = X(2, n);
      d2 = (Yhat.row(0).array() - x0).square() + (Yhat.row(1).array() - x1).square() +
           (Yhat.row(2).array() - x2).square();
      e = -inv2s2 * d2;
      kernels::exp_inplace(e.data(), static_cast<std::size_t>(M));
      e *= c_m.array();
      const double sum = e.sum();
      const double den = sum + out_term;
      if (!(den > 1e-300) || sum <= 0.0) continue;
      e *= 1.0 / den;
      nu.array() += e;
      PX.row(0).array() += x0 * e.transpose();
      PX.row(1).array() += x1 * e.transpose();
      PX.row(2).array() += x2 * e.transpose();
      sum_xnu += (sum / den) * (x0 * x0 + x1 * x1 + x2 * x2);
    }
    return sum_xnu;
  }

  // The s, R, t update from the posterior moments (U = y + v, weights nu). False when degenerate.
  bool update_similarity(const Mat3X& PX, const Mat3X& U, const VecX& nu, double sbar2) {
    const Vec3 xbar = PX.rowwise().sum() / n_hat;
    const Vec3 ubar = (U * nu) / n_hat;
    const Mat3 Sxu = (PX * U.transpose()) / n_hat - xbar * ubar.transpose();
    const Mat3 Suu = (U * nu.asDiagonal() * U.transpose()) / n_hat - ubar * ubar.transpose() +
                     sbar2 * Mat3::Identity();
    Eigen::JacobiSVD<Mat3> svd(Sxu, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Mat3 Dg = Mat3::Identity();
    Dg(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
    R = svd.matrixU() * Dg * svd.matrixV().transpose();
    if (c.estimate_scale) {
      const double tr = Suu.trace();
      s = tr > 1e-300 ? (R.transpose() * Sxu).trace() / tr : 1.0;
    }
    t = xbar - s * R * ubar;
    if (!(s > 1e-6) || !std::isfinite(s) || !R.allFinite() || !t.allFinite()) {
      fail = "similarity update degenerate (s = " + std::to_string(s) + ")";
      return false;
    }
    return true;
  }

  void run() {
    const Eigen::Index M = Y.cols();
    const double D = 3.0;
    if (!low_rank_kernel()) return;

    // --- initialisation -------------------------------------------------------------------------
    Yhat = Y;
    const Vec3 xm = X.rowwise().mean(), ym = Y.rowwise().mean();
    const double xx = X.colwise().squaredNorm().mean(), yy = Y.colwise().squaredNorm().mean();
    sigma2 = c.gamma * std::max(xx + yy - 2.0 * xm.dot(ym), 1e-12) / D;
    VecX alpha = VecX::Constant(M, 1.0 / static_cast<double>(M));
    VecX sig_m = VecX::Zero(M);  // Sigma_mm
    Mat3X U = Y;                  // y + v
    MatX a(K, 3);
    a.setZero();
    const Vec3 lo = X.rowwise().minCoeff(), hi = X.rowwise().maxCoeff();
    const double volume = std::max((hi - lo).prod(), 1e-6);
    const bool finite_kappa = std::isfinite(c.kappa);

    VecX nu(M), c_m(M);
    Mat3X PX(3, M);

    for (iterations = 1; iterations <= c.max_iterations; ++iterations) {
      // ---- P step ----
      const double inv2s2 = 1.0 / (2.0 * sigma2);
      c_m = (-(s * s) * D * inv2s2) * sig_m;
      kernels::exp_inplace(c_m.data(), static_cast<std::size_t>(M));
      c_m.array() *= alpha.array();
      // outlier term, multiplied through by (2 pi sigma^2)^{D/2} / (1 - omega)
      const double out_term =
          c.omega > 0.0 ? c.omega / (1.0 - c.omega) / volume * std::pow(2.0 * M_PI * sigma2, 0.5 * D) : 0.0;
      nu.setZero();
      PX.setZero();
      double sum_xnu = 0.0;  // sum_n nu'_n |x_n|^2
      const double radius = c.truncation_sigmas * std::sqrt(sigma2);
      const bool use_tree = c.kdtree && radius < c.kdtree_switch;
      if (use_tree) used_kdtree = true;
      sum_xnu = use_tree ? p_step_tree(c_m, inv2s2, out_term, radius, nu, PX) : p_step_dense(c_m, inv2s2, out_term, nu, PX);
      n_hat = nu.sum();
      if (!(n_hat > 1e-9) || !std::isfinite(n_hat)) {
        fail = "no target point is explained by the source (N_hat = 0)";
        return;
      }

      // ---- v, Sigma ----
      const double g = s * s / sigma2;
      MatX r(M, 3);
      const Mat3 Rt = R.transpose();
      for (Eigen::Index m = 0; m < M; ++m) {
        const Vec3 rm = (s / sigma2) * (Rt * (PX.col(m) - nu[m] * t)) - g * nu[m] * Y.col(m);
        r.row(m) = rm.transpose();
      }
      const VecX gnu = g * nu;
      MatX A(K, K);  // Q^T diag(g nu) Q
      kernels::weighted_gram(Q.data(), static_cast<std::size_t>(M), static_cast<std::size_t>(K), gnu.data(), A.data());
      A.diagonal() += prior;
      Eigen::LLT<MatX> llt(A);
      if (llt.info() != Eigen::Success) {
        fail = "posterior precision not positive definite";
        return;
      }
      a = llt.solve(Q.transpose() * r);  // K x 3
      // Sigma_mm = q_m^T A^{-1} q_m = |L^{-1} q_m|^2 (A = L L^T): one triangular solve
      const MatX Lf = llt.matrixL();
      kernels::inverse_quadratic_diagonal(Lf.data(), Q.data(), static_cast<std::size_t>(M), static_cast<std::size_t>(K),
                                          sig_m.data());
      const MatX V = Q * a;  // M x 3
      U = Y + V.transpose();

      if (finite_kappa) {
        const double dg = digamma(c.kappa * static_cast<double>(M) + n_hat);
        for (Eigen::Index m = 0; m < M; ++m) alpha[m] = std::exp(digamma(c.kappa + nu[m]) - dg);
      }

      // ---- s, R, t ----
      const double sbar2 = nu.dot(sig_m) / n_hat;
      if (c.estimate_similarity && !update_similarity(PX, U, nu, sbar2)) return;
      // ---- Yhat, sigma^2 ----
      Mat3X Ynew = (s * R) * U;
      Ynew.colwise() += t;
      const double cross = (PX.array() * Ynew.array()).sum();
      const double yy2 = (Ynew.colwise().squaredNorm().transpose().array() * nu.array()).sum();
      sigma2 = (sum_xnu - 2.0 * cross + yy2) / (D * n_hat) + s * s * sbar2;
      if (!std::isfinite(sigma2)) {
        fail = "sigma^2 became non-finite";
        return;
      }
      sigma2 = std::max(sigma2, c.sigma2_min);
      const double change = std::sqrt((Ynew - Yhat).colwise().squaredNorm().mean());
      Yhat = std::move(Ynew);
      if (iterations >= c.min_iterations && change < c.tolerance) {
        converged = true;
        break;
      }
    }
    if (iterations > c.max_iterations) iterations = c.max_iterations;
    // interpolation weights: v(q) = sum_l g(q, y_l) w_l, w = U_K Λ^{-1} a (exact case: Q = U_K, same)
    nodes_w = ULinv * a;  // L x 3
  }
};

BcpdResult run_bcpd(const std::vector<Vec3>& source, const std::vector<Vec3>& target, const BcpdConfig& cfg,
                    const Affine3& A0, const std::vector<Vec3>* full_source, Stopwatch& total, double prep_ms_before) {
  BcpdResult res;
  Stopwatch w;
  // normalisation: target centroid and RMS radius
  Vec3 mu = Vec3::Zero();
  for (const Vec3& x : target) mu += x;
  mu /= static_cast<double>(target.size());
  double rr = 0.0;
  for (const Vec3& x : target) rr += (x - mu).squaredNorm();
  const double scale = std::sqrt(rr / static_cast<double>(target.size()));
  if (!(scale > 1e-12)) {
    res.status = BcpdStatus::InvalidInput;
    res.reason = "target has zero spread";
    return res;
  }
  const auto M = static_cast<Eigen::Index>(source.size()), N = static_cast<Eigen::Index>(target.size());
  Mat3X Y(3, M), X(3, N);
  for (Eigen::Index m = 0; m < M; ++m) Y.col(m) = (A0 * source[static_cast<std::size_t>(m)] - mu) / scale;
  for (Eigen::Index n = 0; n < N; ++n) X.col(n) = (target[static_cast<std::size_t>(n)] - mu) / scale;
  if (!Y.allFinite()) {
    res.status = BcpdStatus::InvalidInput;
    res.reason = "initial transform maps the source to non-finite points";
    return res;
  }
  {
    const Vec3 ym = Y.rowwise().mean();
    if (!((Y.colwise() - ym).colwise().squaredNorm().mean() > 1e-20)) {
      res.status = BcpdStatus::InvalidInput;
      res.reason = "source has zero spread";
      return res;
    }
  }
  res.timings.prepare_ms = prep_ms_before + w.elapsed_ms();
  res.source_used = source.size();
  res.target_used = target.size();

  Stopwatch it;
  Core core(cfg, Y, X);
  core.run();
  res.timings.kernel_ms = core.kernel_ms;
  res.timings.iterate_ms = it.elapsed_ms() - core.kernel_ms;
  res.iterations = core.iterations;
  res.used_kdtree = core.used_kdtree;
  res.rank = core.rank;
  if (!core.fail.empty()) {
    res.status = BcpdStatus::NumericalFailure;
    res.reason = core.fail;
    res.timings.total_ms = total.elapsed_ms();
    return res;
  }
  res.sigma2 = core.sigma2 * scale * scale;
  res.n_hat = core.n_hat;
  // similarity in metres: p' = s R (p - mu) + scale t + mu
  Similarity3 S_m;
  S_m.s = core.s;
  S_m.R = core.R;
  S_m.t = scale * core.t + mu - core.s * core.R * mu;
  res.T_similarity = S_m;
  std::vector<Vec3> nodes(core.node_idx.size()), weights(core.node_idx.size());
  for (std::size_t l = 0; l < nodes.size(); ++l) {
    nodes[l] = Y.col(core.node_idx[l]);
    weights[l] = core.nodes_w.row(static_cast<Eigen::Index>(l)).transpose();
  }
  FieldBuilder::set(res.field, A0, S_m, mu, scale, cfg.beta, std::move(nodes), std::move(weights));
  Stopwatch ip;
  if (full_source) {
    res.deformed = res.field.apply(*full_source);
    res.timings.interpolate_ms = ip.elapsed_ms();
  } else {
    res.deformed.resize(source.size());
    for (Eigen::Index m = 0; m < M; ++m) res.deformed[static_cast<std::size_t>(m)] = scale * core.Yhat.col(m) + mu;
  }
  res.status = core.converged ? BcpdStatus::Ok : BcpdStatus::MaxIterations;
  if (!core.converged) res.reason = "tolerance not met in " + std::to_string(cfg.max_iterations) + " iterations";
  res.timings.total_ms = total.elapsed_ms();
  return res;
}

std::vector<Vec3> thin(const std::vector<Vec3>& p, std::size_t n) {
  if (p.size() <= n) return p;
  // cheap pre-thinning for huge inputs (order-based), then farthest-point sampling
  std::vector<Vec3> pre;
  const std::vector<Vec3>* src = &p;
  if (p.size() > 20 * n) {
    const auto idx = uniform_indices(p.size(), 20 * n);
    pre.reserve(idx.size());
    for (std::size_t i : idx) pre.push_back(p[i]);
    src = &pre;
  }
  const auto idx = farthest_point_indices(*src, n, 0);
  std::vector<Vec3> out;
  out.reserve(idx.size());
  for (std::size_t i : idx) out.push_back((*src)[i]);
  return out;
}

/// The checks both entry points run on their inputs: false with res.status / res.reason set.
bool inputs_ok(const std::vector<Vec3>& source, const std::vector<Vec3>& target, std::size_t max_points,
               const Affine3& T_target_source_init, BcpdResult& res) {
  BcpdStatus st = BcpdStatus::InvalidInput;
  for (const auto& [points, name] : {std::pair{&source, "source"}, std::pair{&target, "target"}}) {
    if (std::string why = check_points(*points, name, max_points, st); !why.empty()) {
      res.status = st;
      res.reason = why;
      return false;
    }
  }
  if (!affine_ok(T_target_source_init)) {
    res.reason = "initial transform is non-finite or singular";
    return false;
  }
  return true;
}

}  // namespace

BcpdResult register_bcpd(const std::vector<Vec3>& source, const std::vector<Vec3>& target, const BcpdConfig& config,
                         const Affine3& T_target_source_init) {
  Stopwatch total;
  BcpdResult res;
  res.reason = validate(config);
  if (!res.reason.empty()) return res;
  if (!inputs_ok(source, target, config.max_points, T_target_source_init, res)) return res;
  return run_bcpd(source, target, config, T_target_source_init, nullptr, total, 0.0);
}

BcpdResult register_bcpd_pp(const std::vector<Vec3>& source, const std::vector<Vec3>& target, const BcppConfig& config,
                            const Affine3& T_target_source_init) {
  Stopwatch total;
  BcpdResult res;
  res.reason = validate(config.bcpd);
  if (res.reason.empty() && (config.source_samples < 3 || config.target_samples < 3))
    res.reason = "source_samples and target_samples must be >= 3";
  if (res.reason.empty() && (config.source_samples > config.bcpd.max_points || config.target_samples > config.bcpd.max_points))
    res.reason = "samples exceed bcpd.max_points";
  if (!res.reason.empty()) return res;
  if (!inputs_ok(source, target, config.max_input_points, T_target_source_init, res)) return res;
  Stopwatch w;
  const std::vector<Vec3> ys = thin(source, config.source_samples);
  const std::vector<Vec3> xs = thin(target, config.target_samples);
  return run_bcpd(ys, xs, config.bcpd, T_target_source_init, &source, total, w.elapsed_ms());
}

BcppConfig phantom_bcpp_config() {
  BcppConfig c;
  // 800 samples per side beat our affine error on both respiratory states; fewer did not reliably
  // (docs/nonrigid.md has the comparison and the cost).
  c.source_samples = 800;
  c.target_samples = 800;
  c.bcpd.beta = 1.0;        // ~ the phantom's RMS radius: smooth field
  c.bcpd.lambda = 1000.0;   // stiff: the respiratory offsets are a few mm
  c.bcpd.estimate_similarity = false;  // the affine warm start carries the global part
  c.bcpd.gamma = 0.05;       // warm-started from the affine: trust the initial alignment
  c.bcpd.omega = 0.02;
  c.bcpd.nystrom_samples = 150;
  c.bcpd.rank = 70;
  c.bcpd.kdtree_switch = 1.0;  // truncated P from the start (warm start: sigma is small already)
  c.bcpd.max_iterations = 30;
  c.bcpd.tolerance = 5e-4;
  return c;
}

}  // namespace frdac::nonrigid
