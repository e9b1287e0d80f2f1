#pragma once
/// @file transforms.hpp
/// Rigid, similarity and affine transforms with frame-explicit names.
///
/// Naming: `T_a_b` maps coordinates expressed in frame b into frame a, so
/// `T_psmbase_model = T_psmbase_camera * T_camera_model` reads like the maths, and
/// `p_a = T_a_b * p_b`. All translations are in metres.

#include <Eigen/Geometry>
#include <cstddef>
#include <vector>

#include "frdac/core/types.hpp"

namespace frdac {

using Rigid3 = Eigen::Isometry3d;   ///< rotation + translation
using Affine3 = Eigen::Affine3d;    ///< general 12-dof affine map (linear part may be any invertible 3x3)

/// Similarity x -> s R x + t (7 dof). `s` > 0, `R` a proper rotation.
struct Similarity3 {
  double s = 1.0;
  Mat3 R = Mat3::Identity();
  Vec3 t = Vec3::Zero();

  [[nodiscard]] Vec3 operator*(const Vec3& x) const { return s * (R * x) + t; }
  [[nodiscard]] Similarity3 operator*(const Similarity3& o) const {
    return {s * o.s, R * o.R, s * (R * o.t) + t};
  }
  [[nodiscard]] Similarity3 inverse() const {
    const Mat3 Rt = R.transpose();
    return {1.0 / s, Rt, -(Rt * t) / s};
  }
  [[nodiscard]] Affine3 affine() const {
    Affine3 A = Affine3::Identity();
    A.linear() = s * R;
    A.translation() = t;
    return A;
  }
  [[nodiscard]] static Similarity3 identity() { return {}; }
};

/// Applies a transform to every point (returns a new vector; the input frame is the transform's source).
template <typename Transform>
[[nodiscard]] std::vector<Vec3> transform_points(const Transform& T_a_b, const std::vector<Vec3>& points_b) {
  std::vector<Vec3> out;
  out.reserve(points_b.size());
  for (const auto& p : points_b) out.push_back(T_a_b * p);
  return out;
}

/// Rotation angle of R in radians (geodesic distance to the identity), in [0, pi].
[[nodiscard]] double rotation_angle(const Mat3& R);

/// Closed-form least-squares similarity (Umeyama 1991) mapping `src` onto `dst` (same size >= 3),
/// optionally with per-pair weights. With `with_scale == false` returns s = 1 (Kabsch).
/// Returns false when the problem is degenerate (fewer than 3 pairs, collinear, zero weight).
/// Allocates nothing; the pointer form serves fixed-size arrays (the 1 kHz motion prediction).
/// (Pointer + count rather than std::span: the ROS adapter includes this header as C++17.)
bool umeyama(const Vec3* src, const Vec3* dst, std::size_t n, bool with_scale, Similarity3& T_dst_src,
             const double* weights = nullptr);
inline bool umeyama(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, bool with_scale,
                    Similarity3& T_dst_src, const std::vector<double>* weights = nullptr) {
  if (dst.size() != src.size() || (weights && weights->size() != src.size())) return false;
  return umeyama(src.data(), dst.data(), src.size(), with_scale, T_dst_src, weights ? weights->data() : nullptr);
}

}  // namespace frdac
