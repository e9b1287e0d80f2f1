#include "frdac/registration/affine.hpp"

#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace frdac::registration {

using Mat12 = Eigen::Matrix<double, 12, 12>;
using Vec12 = Eigen::Matrix<double, 12, 1>;

std::string check_affine(const Affine3& A, double s, const AffineConfig& cfg) {
  const Mat3 L = A.linear();
  if (!L.allFinite() || !A.translation().allFinite()) return "non-finite affine";
  const double det = L.determinant();
  if (!(det > 0.0)) return "det(L) <= 0 (reflection or singular)";
  if (!(s > 0.0)) return "similarity scale <= 0";
  Eigen::JacobiSVD<Mat3> svd(L);
  const Vec3 sv = svd.singularValues() / s;
  if (sv.maxCoeff() > cfg.sv_max || sv.minCoeff() < cfg.sv_min)
    return "singular values of L/s outside [" + std::to_string(cfg.sv_min) + ", " + std::to_string(cfg.sv_max) + "]";
  return {};
}

AffineFit fit_affine_pairs(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, const std::vector<int>& idx,
                           const Similarity3& prior, const AffineConfig& cfg) {
  AffineFit out;
  out.A = prior.affine();
  if (idx.size() < 4) {
    out.reason = "fewer than 4 pairs";
    return out;
  }
  const Mat3 L0 = prior.s * prior.R;
  Affine3 A = prior.affine();
  std::vector<char> inl(idx.size(), 1);
  const double g2 = cfg.gate * cfg.gate;
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const auto i = static_cast<std::size_t>(idx[k]);
    inl[k] = (dst[i] - A * src[i]).squaredNorm() <= g2 ? 1 : 0;
  }
  double cond = 0.0;
  std::size_t n_in = 0;
  for (int it = 0; it < std::max(1, cfg.iterations); ++it) {
    Vec3 pm = Vec3::Zero(), qm = Vec3::Zero();
    n_in = 0;
    for (std::size_t k = 0; k < idx.size(); ++k)
      if (inl[k]) {
        pm += src[static_cast<std::size_t>(idx[k])];
        qm += dst[static_cast<std::size_t>(idx[k])];
        ++n_in;
      }
    if (n_in < 4) {
      out.reason = "fewer than 4 inlier pairs";
      return out;
    }
    pm /= static_cast<double>(n_in);
    qm /= static_cast<double>(n_in);
    Mat3 C = Mat3::Zero(), X = Mat3::Zero();
    for (std::size_t k = 0; k < idx.size(); ++k)
      if (inl[k]) {
        const Vec3 dp = src[static_cast<std::size_t>(idx[k])] - pm, dq = dst[static_cast<std::size_t>(idx[k])] - qm;
        C.noalias() += dp * dp.transpose();
        X.noalias() += dq * dp.transpose();
      }
    const double lambda = cfg.ridge * C.trace() / 3.0;
    const Mat3 Cr = C + lambda * Mat3::Identity();
    Eigen::JacobiSVD<Mat3> svd(Cr);
    const Vec3 sv = svd.singularValues();
    cond = sv(2) > 0.0 ? sv(0) / sv(2) : std::numeric_limits<double>::infinity();
    const Mat3 L = (X + lambda * L0) * Cr.inverse();
    A.linear() = L;
    A.translation() = qm - L * pm;
    bool changed = false;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const auto i = static_cast<std::size_t>(idx[k]);
      const char now = (dst[i] - A * src[i]).squaredNorm() <= g2 ? 1 : 0;
      if (now != inl[k]) changed = true;
      inl[k] = now;
    }
    if (!changed) break;
  }
  out.condition = cond;
  out.inliers = n_in;
  double ss = 0;
  std::size_t c = 0;
  for (std::size_t k = 0; k < idx.size(); ++k)
    if (inl[k]) {
      const auto i = static_cast<std::size_t>(idx[k]);
      ss += (dst[i] - A * src[i]).squaredNorm();
      ++c;
    }
  out.rms = c ? std::sqrt(ss / static_cast<double>(c)) : 0.0;
  if (!(cond <= cfg.max_condition)) {
    out.reason = "ill-conditioned source covariance (cond " + std::to_string(cond) + ")";
    return out;
  }
  const std::string why = check_affine(A, prior.s, cfg);
  if (!why.empty()) {
    out.reason = why;
    return out;
  }
  out.A = A;
  out.affine = true;
  return out;
}

IcpResult affine_icp(const std::vector<Vec3>& src, const std::vector<Vec3>& nrm, const std::vector<int>& idx,
                     const std::vector<Vec3>& dst, const SpatialGrid& grid, const Affine3& init, const Similarity3& prior,
                     const IcpConfig& cfg, IcpScratch* scratch) {
  IcpResult res;
  res.A = init;
  if (idx.empty() || dst.empty() || grid.empty()) {
    res.reason = "no points";
    return res;
  }
  IcpScratch local;
  IcpScratch& sc = scratch ? *scratch : local;
  Vec3 c = Vec3::Zero();
  for (int i : idx) c += src[static_cast<std::size_t>(i)];
  c /= static_cast<double>(idx.size());
  const Mat3 L0 = prior.s * prior.R;
  Affine3 A = init;
  const int iters = std::max(1, cfg.iterations);
  for (int it = 0; it < iters; ++it) {
    const double f = iters > 1 ? static_cast<double>(it) / (iters - 1) : 1.0;
    const double gate = cfg.gate_start * std::pow(cfg.gate_end / cfg.gate_start, f);
    const Mat3 L = A.linear();
    const Vec3 t = A.translation();
    const Mat3 Ninv = L.inverse().transpose();
    sc.pairs_src.clear();
    sc.pairs_dst.clear();
    std::size_t cand = 0;
    Mat12 H = Mat12::Zero();
    Vec12 g = Vec12::Zero();
    Mat3 Spp = Mat3::Zero(), Sqp = Mat3::Zero();
    Vec3 sp = Vec3::Zero(), sq = Vec3::Zero();
    double ss = 0.0;
    for (int i : idx) {
      const auto ui = static_cast<std::size_t>(i);
      const Vec3 p = L * src[ui] + t;
      Vec3 n = Ninv * nrm[ui];
      const double nn = n.norm();
      if (!(nn > 0.0)) continue;
      n /= nn;
      if (cfg.back_face_cull && n.dot(cfg.viewpoint - p) <= 0.0) continue;
      ++cand;
      double d2 = 0.0;
      const int j = grid.nearest(p, gate, &d2);
      if (j < 0) continue;
      sc.pairs_src.push_back(i);
      sc.pairs_dst.push_back(j);
      ss += d2;
      const Vec3& q = dst[static_cast<std::size_t>(j)];
      const Vec3 pc = src[ui] - c;
      if (cfg.affine) {
        const Mat3 W = n * n.transpose() + cfg.point_weight * Mat3::Identity();
        const double pt[4] = {pc.x(), pc.y(), pc.z(), 1.0};
        const Vec3 Wq = W * q;
        for (int a = 0; a < 4; ++a) {
          g.segment<3>(3 * a) += pt[a] * Wq;
          for (int b = a; b < 4; ++b) H.block<3, 3>(3 * a, 3 * b) += (pt[a] * pt[b]) * W;
        }
      } else {
        Spp.noalias() += pc * pc.transpose();
        Sqp.noalias() += q * pc.transpose();
        sp += pc;
        sq += q;
      }
    }
    res.candidates = cand;
    res.inliers = sc.pairs_src.size();
    res.rms = res.inliers ? std::sqrt(ss / static_cast<double>(res.inliers)) : 0.0;
    res.iterations = it + 1;
    if (res.inliers < 12 || static_cast<double>(res.inliers) < cfg.min_inlier_fraction * static_cast<double>(cand)) {
      res.reason = "too few associations (" + std::to_string(res.inliers) + " of " + std::to_string(cand) + ")";
      res.A = A;
      return res;
    }
    Affine3 An = A;
    if (cfg.affine) {
      for (int a = 0; a < 4; ++a)
        for (int b = 0; b < a; ++b) H.block<3, 3>(3 * a, 3 * b) = H.block<3, 3>(3 * b, 3 * a).transpose();
      double tr = 0;
      for (int k = 0; k < 9; ++k) tr += H(k, k);
      const double lambda = cfg.ridge * tr / 9.0;
      for (int k = 0; k < 9; ++k) {
        H(k, k) += lambda;
        g(k) += lambda * L0(k % 3, k / 3);
      }
      const Vec12 th = H.ldlt().solve(g);
      if (!th.allFinite()) {
        res.reason = "singular affine ICP system";
        res.A = A;
        return res;
      }
      Mat3 Ln;
      for (int col = 0; col < 3; ++col) Ln.col(col) = th.segment<3>(3 * col);
      const Vec3 tp = th.segment<3>(9);
      An.linear() = Ln;
      An.translation() = tp - Ln * c;
    } else {
      const double n = static_cast<double>(res.inliers);
      const Vec3 mp = sp / n, mq = sq / n;
      const Mat3 C = Spp / n - mp * mp.transpose();
      const Mat3 S = Sqp / n - mq * mp.transpose();
      Eigen::JacobiSVD<Mat3> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Mat3 D = Mat3::Identity();
      if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
      const Mat3 R = svd.matrixU() * D * svd.matrixV().transpose();
      const double s = (svd.singularValues().asDiagonal() * D).trace() / C.trace();
      An.linear() = s * R;
      An.translation() = mq - s * R * mp - s * R * c;
    }
    // Convergence: displacement of the candidate cloud's extent.
    const double dl = (An.linear() - A.linear()).norm() * 0.1 + (An * c - A * c).norm();
    A = An;
    if (dl < cfg.converge_tol) break;
  }
  res.A = A;
  res.ok = true;
  return res;
}

bool fit_affine_ls(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, Affine3& A) {
  if (src.size() != dst.size() || src.size() < 4) return false;
  Vec3 pm = Vec3::Zero(), qm = Vec3::Zero();
  for (std::size_t i = 0; i < src.size(); ++i) {
    pm += src[i];
    qm += dst[i];
  }
  pm /= static_cast<double>(src.size());
  qm /= static_cast<double>(src.size());
  Mat3 C = Mat3::Zero(), X = Mat3::Zero();
  for (std::size_t i = 0; i < src.size(); ++i) {
    const Vec3 dp = src[i] - pm, dq = dst[i] - qm;
    C.noalias() += dp * dp.transpose();
    X.noalias() += dq * dp.transpose();
  }
  Eigen::JacobiSVD<Mat3> svd(C);
  if (!(svd.singularValues()(2) > 1e-12 * svd.singularValues()(0))) return false;
  const Mat3 L = X * C.inverse();
  A = Affine3::Identity();
  A.linear() = L;
  A.translation() = qm - L * pm;
  return A.matrix().allFinite();
}

}  // namespace frdac::registration
