#pragma once
/// @file spatial_grid.hpp
/// Uniform-grid spatial index for fixed-radius queries on 3-D points (metres).
///
/// Why a grid and not a KD-tree: every 3-D query in the registration stage is radius-bounded
/// (normal / FPFH neighbourhoods, gated nearest neighbours in tracking and ICP), and a counting-sort
/// grid builds in O(N + cells), much faster than a KD-tree (docs/registration.md), which matters on
/// the per-frame path. Queries are exact (all points within the radius are found,
/// for any radius; cells beyond the radius are skipped).
///
/// Contract: the grid keeps a pointer to the points it was built on; they must outlive it and not
/// change. Non-finite points must be rejected by the caller (validate at the boundary). The cell
/// count is capped (`max_cells`); when the bounding box is too large for the requested cell size the
/// cell size grows, so queries stay correct, only slower. `build` reuses its buffers (no allocation
/// once the capacity is reached).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "frdac/core/types.hpp"

namespace frdac::registration {

class SpatialGrid {
 public:
  /// Builds the grid over `points` with cell edge `cell_size` [m] (> 0).
  void build(const std::vector<Vec3>& points, double cell_size, std::size_t max_cells = 4'000'000);

  /// Index of the nearest point within `radius` of `q`, or -1 if none. `dist2` receives the squared
  /// distance (unchanged when none).
  [[nodiscard]] int nearest(const Vec3& q, double radius, double* dist2 = nullptr) const;

  /// Appends to `out` the indices of all points with |p - q| <= radius (any order); also the squared
  /// distances to `out_d2` when given. Clears neither vector.
  void radius_search(const Vec3& q, double radius, std::vector<int>& out,
                     std::vector<double>* out_d2 = nullptr) const;

  /// Calls f(index, squared distance) for every point within `radius` of q.
  template <typename F>
  void for_each_in_radius(const Vec3& q, double radius, F&& f) const;

  [[nodiscard]] double cell_size() const { return h_; }
  [[nodiscard]] std::size_t size() const { return pts_ ? pts_->size() : 0; }
  [[nodiscard]] bool empty() const { return size() == 0; }

 private:
  /// The cell index along `axis`, clamped to [-1, cells] (a coordinate outside the grid's range
  /// maps just outside it, NaN to -1; no overflow for far coordinates).
  [[nodiscard]] long cell_coord(double x, int axis) const {
    const double c = std::floor((x - origin_[axis]) * inv_h_);
    const double n = static_cast<double>(axis == 0 ? nx_ : axis == 1 ? ny_ : nz_);
    return !(c >= -1.0) ? -1L : c > n ? static_cast<long>(n) : static_cast<long>(c);
  }
  const std::vector<Vec3>* pts_ = nullptr;
  Vec3 origin_ = Vec3::Zero();
  double h_ = 1.0, inv_h_ = 1.0;
  long nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<std::uint32_t> start_;   // size cells + 1: prefix sums
  std::vector<std::uint32_t> order_;   // point indices sorted by cell
  std::vector<std::uint32_t> cell_of_; // scratch: cell of each point
};

template <typename F>
void SpatialGrid::for_each_in_radius(const Vec3& q, double radius, F&& f) const {
  if (!pts_ || pts_->empty() || !(radius >= 0.0) || !std::isfinite(radius) || !q.allFinite()) return;
  const double r2 = radius * radius;
  // A ball outside the grid's box on any axis holds no point (and must not index outside it);
  // far queries are clamped before the conversion to cells.
  const long x0 = std::max(0L, cell_coord(q.x() - radius, 0)), x1 = std::min(nx_ - 1, cell_coord(q.x() + radius, 0));
  const long y0 = std::max(0L, cell_coord(q.y() - radius, 1)), y1 = std::min(ny_ - 1, cell_coord(q.y() + radius, 1));
  const long z0 = std::max(0L, cell_coord(q.z() - radius, 2)), z1 = std::min(nz_ - 1, cell_coord(q.z() + radius, 2));
  if (x0 > x1 || y0 > y1 || z0 > z1) return;
  const auto& P = *pts_;
  for (long z = z0; z <= z1; ++z)
    for (long y = y0; y <= y1; ++y) {
      const std::size_t row = static_cast<std::size_t>((z * ny_ + y) * nx_);
      const std::uint32_t b = start_[row + static_cast<std::size_t>(x0)];
      const std::uint32_t e = start_[row + static_cast<std::size_t>(x1) + 1];
      for (std::uint32_t k = b; k < e; ++k) {
        const std::uint32_t i = order_[k];
        const double d2 = (P[i] - q).squaredNorm();
        if (d2 <= r2) f(static_cast<int>(i), d2);
      }
    }
}

}  // namespace frdac::registration
