#include "frdac/registration/spatial_grid.hpp"

namespace frdac::registration {

void SpatialGrid::build(const std::vector<Vec3>& points, double cell_size, std::size_t max_cells) {
  pts_ = &points;
  if (points.empty()) {
    nx_ = ny_ = nz_ = 0;
    start_.assign(1, 0);
    order_.clear();
    return;
  }
  Vec3 lo = points[0], hi = points[0];
  for (const auto& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  h_ = cell_size > 0.0 ? cell_size : 1.0;
  const Vec3 ext = (hi - lo).cwiseMax(1e-12);
  max_cells = std::max<std::size_t>(max_cells, 1);
  for (;;) {
    const double cx = std::floor(ext.x() / h_) + 1, cy = std::floor(ext.y() / h_) + 1, cz = std::floor(ext.z() / h_) + 1;
    if (cx * cy * cz <= static_cast<double>(max_cells)) {
      nx_ = static_cast<long>(cx);
      ny_ = static_cast<long>(cy);
      nz_ = static_cast<long>(cz);
      break;
    }
    h_ *= 1.5;  // too many cells for this extent: coarser cells (queries stay exact)
  }
  inv_h_ = 1.0 / h_;
  origin_ = lo;
  const std::size_t ncell = static_cast<std::size_t>(nx_ * ny_ * nz_);
  start_.assign(ncell + 1, 0);
  cell_of_.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const long x = std::clamp(cell_coord(points[i].x(), 0), 0L, nx_ - 1);
    const long y = std::clamp(cell_coord(points[i].y(), 1), 0L, ny_ - 1);
    const long z = std::clamp(cell_coord(points[i].z(), 2), 0L, nz_ - 1);
    const auto c = static_cast<std::uint32_t>((z * ny_ + y) * nx_ + x);
    cell_of_[i] = c;
    ++start_[c + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start_[c + 1] += start_[c];
  order_.resize(points.size());
  // Stable counting sort; uses cell_of_ entries as running cursors via a second pass.
  std::vector<std::uint32_t>& cursor = cell_of_;
  // cursor[i] currently holds the cell; compute positions in point order (stable).
  thread_local std::vector<std::uint32_t> fill;
  fill.assign(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < points.size(); ++i) order_[fill[cursor[i]]++] = static_cast<std::uint32_t>(i);
}

int SpatialGrid::nearest(const Vec3& q, double radius, double* dist2) const {
  int best = -1;
  double bd = radius * radius;
  for_each_in_radius(q, radius, [&](int i, double d2) {
    if (d2 < bd || (best < 0 && d2 <= bd)) {
      bd = d2;
      best = i;
    }
  });
  if (best >= 0 && dist2) *dist2 = bd;
  return best;
}

void SpatialGrid::radius_search(const Vec3& q, double radius, std::vector<int>& out,
                                std::vector<double>* out_d2) const {
  for_each_in_radius(q, radius, [&](int i, double d2) {
    out.push_back(i);
    if (out_d2) out_d2->push_back(d2);
  });
}

}  // namespace frdac::registration
