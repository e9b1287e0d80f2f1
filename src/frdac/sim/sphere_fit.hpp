#pragma once
/// @file sphere_fit.hpp
/// Least-squares sphere fit to points (hand-eye fiducials, docs/sim.md "Hand-eye calibration"):
/// algebraic (linear) fit |p|^2 = 2 c.p + (r^2 - |c|^2), then Gauss-Newton on the geometric
/// residuals |p - c| - r with the radius either known (fixed) or free.

#include <string>
#include <vector>

#include "frdac/core/types.hpp"

namespace frdac::sim {

struct SphereFitConfig {
  double known_radius = 0.0;   ///< [m]; > 0 fixes the radius in the Gauss-Newton refinement
  int iterations = 10;         ///< Gauss-Newton iterations (0 = algebraic fit only)
  std::size_t min_points = 30; ///< fewer points -> TooFewPoints
  bool operator==(const SphereFitConfig&) const = default;
};

struct SphereFitResult {
  enum class Status { Ok, TooFewPoints, Degenerate, NonFinite };
  Status status = Status::Degenerate;
  std::string reason;
  Vec3 centre = Vec3::Zero();
  double radius = 0.0;         ///< fitted (or the known) radius [m]
  double rms = 0.0;            ///< RMS of |p - c| - r [m]
  std::size_t points = 0;
  int iterations = 0;
  [[nodiscard]] bool ok() const { return status == Status::Ok; }
};
[[nodiscard]] const char* to_string(SphereFitResult::Status s);

/// Fits a sphere. Degenerate when the points are (nearly) coplanar/collinear so the algebraic
/// system is rank deficient, or Gauss-Newton diverges.
[[nodiscard]] SphereFitResult fit_sphere(const std::vector<Vec3>& points, const SphereFitConfig& config = {});

}  // namespace frdac::sim
