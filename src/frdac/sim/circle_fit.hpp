#pragma once
/// @file circle_fit.hpp
/// Best-fit 3-D circle, reproducing the circle-fitting-3d package the paper used
/// (read from its source; docs/sim.md, "Reference trajectories"): plane by SVD of the centred
/// points, in-plane basis u = direction from the 1st to the 2nd projected point, 2-D Kasa
/// least-squares circle, centre mapped back to 3-D.

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "frdac/core/types.hpp"

namespace frdac::sim {

struct CircleFit3 {
  enum class Status { Ok, TooFewPoints, Collinear, NonFinite };
  Status status = Status::TooFewPoints;
  std::string reason;
  Vec3 centre = Vec3::Zero();   ///< [m]
  double radius = 0.0;          ///< [m]
  Vec3 normal = Vec3::UnitZ();  ///< unit plane normal; its sign is arbitrary (as in the package)
  Vec3 u = Vec3::UnitX();       ///< unit in-plane axis: from the 1st to the 2nd projected point
  Vec3 v = Vec3::UnitY();       ///< normal x u (right-handed about `normal`)
  double rms = 0.0;             ///< RMS of the 3-D distance of the inputs to the circle [m]
  std::size_t points = 0;       ///< distinct points used
  [[nodiscard]] bool ok() const { return status == Status::Ok; }
  /// Flips the normal (keeps u, recomputes v): used to orient it away from the tissue.
  void flip_normal() { normal = -normal; v = normal.cross(u); }
};
[[nodiscard]] const char* to_string(CircleFit3::Status s);

/// Fits a circle. Exact duplicates are removed first; fewer than 3 distinct points, or collinear
/// points (2nd singular value below `collinear_tolerance` times the 1st), are rejected with a status.
[[nodiscard]] CircleFit3 fit_circle_3d(const std::vector<Vec3>& points, double collinear_tolerance = 1e-9);

/// Samples n points P_k = C + offset n + R (cos th_k u + sin th_k v), th_k = 2 pi k / n
/// (k = 0..n-1). With `repeat_first` the angles are linspace(0, 2 pi, n), so the last point repeats
/// the first (numpy-style sampling, kept as an option).
[[nodiscard]] std::vector<Vec3> sample_circle(const CircleFit3& circle, int n, double offset = 0.0,
                                              bool repeat_first = false);

}  // namespace frdac::sim
