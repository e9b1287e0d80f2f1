#include "frdac/core/downsample.hpp"

#include <fmt/format.h>

#include <limits>
#include <stdexcept>

namespace frdac {

std::vector<std::size_t> uniform_indices(std::size_t size, std::size_t n) {
  const std::size_t m = n < size ? n : size;
  std::vector<std::size_t> out;
  out.reserve(m);
  if (m == 0) return out;
  // Index k is the floor of the centre of the k-th of m equal bins: (2k + 1) size / (2m).
  // The stride size/m >= 1 makes the indices strictly increasing, the last one is < size.
  // 128-bit arithmetic keeps it exact for any size_t size.
  __extension__ using u128 = unsigned __int128;
  const u128 den = static_cast<u128>(2) * m;
  for (std::size_t k = 0; k < m; ++k)
    out.push_back(static_cast<std::size_t>((static_cast<u128>(2) * k + 1) * size / den));
  return out;
}

std::vector<std::size_t> farthest_point_indices(const std::vector<Vec3>& points, std::size_t n, std::size_t start) {
  const std::size_t size = points.size();
  const std::size_t m = n < size ? n : size;
  std::vector<std::size_t> out;
  if (m == 0) return out;
  if (start >= size)
    throw std::out_of_range(fmt::format("farthest_point_indices: start {} out of range [0, {})", start, size));
  out.reserve(m);
  // min_sq[i]: squared distance of point i to the selected set; -1 marks selected points so that
  // duplicates (distance 0) are still picked once every distinct point has been taken.
  std::vector<double> min_sq(size, std::numeric_limits<double>::infinity());
  std::size_t current = start;
  for (std::size_t k = 0; k < m; ++k) {
    out.push_back(current);
    min_sq[current] = -1.0;
    const Vec3 c = points[current];
    std::size_t next = size;
    double best = -1.0;
    for (std::size_t i = 0; i < size; ++i) {
      double& d = min_sq[i];
      if (d < 0.0) continue;
      const double di = (points[i] - c).squaredNorm();
      if (di < d) d = di;
      if (d > best) best = d, next = i;  // strict: ties go to the lowest index (deterministic)
    }
    if (next == size) break;  // every point selected (only when m == size)
    current = next;
  }
  return out;
}

PointCloud select(const PointCloud& cloud, const std::vector<std::size_t>& indices) {
  PointCloud out;
  out.stamp = cloud.stamp;
  const bool normals = cloud.has_normals();
  out.points.reserve(indices.size());
  if (normals) out.normals.reserve(indices.size());
  for (const std::size_t i : indices) {
    if (i >= cloud.points.size())
      throw std::out_of_range(fmt::format("select: index {} out of range [0, {})", i, cloud.points.size()));
    out.points.push_back(cloud.points[i]);
    if (normals) out.normals.push_back(cloud.normals[i]);
  }
  return out;
}

PointCloud downsample_uniform(const PointCloud& cloud, std::size_t n) {
  return select(cloud, uniform_indices(cloud.size(), n));
}

PointCloud downsample_farthest(const PointCloud& cloud, std::size_t n) {
  return select(cloud, farthest_point_indices(cloud.points, n, 0));
}

}  // namespace frdac
