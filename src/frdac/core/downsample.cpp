#include "frdac/core/downsample.hpp"

#include <fmt/format.h>

#include <limits>
#include <stdexcept>

#include "frdac/core/simd.hpp"

#if FRDAC_SIMD_X86
#include <immintrin.h>
#endif

namespace frdac {
namespace {

// One farthest-point step: min_sq[i] = min(min_sq[i], |p_i - c|^2) for the unselected points
// (min_sq >= 0), and the index of the largest min_sq (ties to the lowest index; `size` if none).
// |p - c|^2 = (dx^2 + dy^2) + dz^2 in this order, without fused multiply-adds, on both paths, so
// that both select exactly the same points.
std::size_t fps_step_portable(const Vec3* P, std::size_t size, const Vec3& c, double* min_sq) {
  std::size_t next = size;
  double best = -1.0;
  for (std::size_t i = 0; i < size; ++i) {
    double& d = min_sq[i];
    if (d < 0.0) continue;
    const double dx = P[i][0] - c[0], dy = P[i][1] - c[1], dz = P[i][2] - c[2];
    const double di = (dx * dx + dy * dy) + dz * dz;
    if (di < d) d = di;
    if (d > best) best = d, next = i;  // strict: ties go to the lowest index (deterministic)
  }
  return next;
}

#if FRDAC_SIMD_X86
// Four points per step (lanes see indices i = lane mod 4); each lane keeps its first maximum, and
// the lanes are merged by value, then by the lower index: the portable loop's choice.
FRDAC_TARGET_AVX2 std::size_t fps_step_avx2(const Vec3* P, std::size_t size, const Vec3& c, double* min_sq) {
  const double* base = P->data();
  const __m256d cx = _mm256_set1_pd(c[0]), cy = _mm256_set1_pd(c[1]), cz = _mm256_set1_pd(c[2]);
  const __m256i stride = _mm256_set_epi64x(9, 6, 3, 0);
  __m256d best = _mm256_set1_pd(-1.0);
  __m256i best_i = _mm256_set1_epi64x(static_cast<long long>(size));
  __m256i idx = _mm256_set_epi64x(3, 2, 1, 0);
  const __m256i four = _mm256_set1_epi64x(4);
  const __m256d zero = _mm256_setzero_pd();
  std::size_t i = 0;
  for (; i + 4 <= size; i += 4) {
    const double* b = base + 3 * i;
    const __m256d dx = _mm256_sub_pd(_mm256_i64gather_pd(b, stride, 8), cx);
    const __m256d dy = _mm256_sub_pd(_mm256_i64gather_pd(b + 1, stride, 8), cy);
    const __m256d dz = _mm256_sub_pd(_mm256_i64gather_pd(b + 2, stride, 8), cz);
    const __m256d di = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
    const __m256d d = _mm256_loadu_pd(min_sq + i);
    const __m256d live = _mm256_cmp_pd(d, zero, _CMP_GE_OQ);               // not selected
    const __m256d lower = _mm256_and_pd(live, _mm256_cmp_pd(di, d, _CMP_LT_OQ));
    const __m256d nd = _mm256_blendv_pd(d, di, lower);
    _mm256_storeu_pd(min_sq + i, nd);
    const __m256d gt = _mm256_and_pd(live, _mm256_cmp_pd(nd, best, _CMP_GT_OQ));
    best = _mm256_blendv_pd(best, nd, gt);
    best_i = _mm256_castpd_si256(_mm256_blendv_pd(_mm256_castsi256_pd(best_i), _mm256_castsi256_pd(idx), gt));
    idx = _mm256_add_epi64(idx, four);
  }
  alignas(32) double bv[4];
  alignas(32) long long bi[4];
  _mm256_store_pd(bv, best);
  _mm256_store_si256(reinterpret_cast<__m256i*>(bi), best_i);
  double top = -1.0;
  std::size_t next = size;
  for (int l = 0; l < 4; ++l) {
    const auto li = static_cast<std::size_t>(bi[l]);
    if (bv[l] > top || (bv[l] == top && li < next)) top = bv[l], next = li;
  }
  for (; i < size; ++i) {  // the tail, in index order after every lane's indices
    double& d = min_sq[i];
    if (d < 0.0) continue;
    const double dx = P[i][0] - c[0], dy = P[i][1] - c[1], dz = P[i][2] - c[2];
    const double di = (dx * dx + dy * dy) + dz * dz;
    if (di < d) d = di;
    if (d > top) top = d, next = i;
  }
  return top < 0.0 ? size : next;
}
#endif

std::size_t fps_step(const Vec3* P, std::size_t size, const Vec3& c, double* min_sq) {
#if FRDAC_SIMD_X86
  if (simd::avx2()) return fps_step_avx2(P, size, c, min_sq);
#endif
  return fps_step_portable(P, size, c, min_sq);
}

}  // namespace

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
    const std::size_t next = fps_step(points.data(), size, points[current], min_sq.data());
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
