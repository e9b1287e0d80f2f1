#include "frdac/core/transforms.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace frdac {

double rotation_angle(const Mat3& R) {
  const double c = std::clamp((R.trace() - 1.0) * 0.5, -1.0, 1.0);
  // acos loses precision near 0; use atan2 of the skew part's norm for a stable angle.
  const Vec3 w(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  return std::atan2(0.5 * w.norm(), c);
}

bool umeyama(const Vec3* src, const Vec3* dst, std::size_t n, bool with_scale, Similarity3& T_dst_src,
             const double* weights) {
  if (n < 3) return false;
  double wsum = 0.0;
  Vec3 ms = Vec3::Zero(), md = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weights ? weights[i] : 1.0;
    if (!(w >= 0.0) || !std::isfinite(w)) return false;
    wsum += w;
    ms += w * src[i];
    md += w * dst[i];
  }
  if (!(wsum > 0.0)) return false;
  ms /= wsum;
  md /= wsum;
  Mat3 H = Mat3::Zero();
  double var_s = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double w = weights ? weights[i] : 1.0;
    const Vec3 a = src[i] - ms, b = dst[i] - md;
    H += w * b * a.transpose();
    var_s += w * a.squaredNorm();
  }
  H /= wsum;
  var_s /= wsum;
  if (!(var_s > 0.0)) return false;
  Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 sv = svd.singularValues();
  // Collinear (or coincident) points: the second singular value vanishes and the roll is undefined.
  if (sv(1) <= 1e-12 * std::max(sv(0), 1e-300)) return false;
  Mat3 S = Mat3::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) S(2, 2) = -1.0;
  const Mat3 R = svd.matrixU() * S * svd.matrixV().transpose();
  const double s = with_scale ? (sv.asDiagonal() * S).trace() / var_s : 1.0;
  if (!(s > 0.0) || !std::isfinite(s)) return false;
  T_dst_src.s = s;
  T_dst_src.R = R;
  T_dst_src.t = md - s * (R * ms);
  return true;
}

}  // namespace frdac
