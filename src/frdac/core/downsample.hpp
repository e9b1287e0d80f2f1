#pragma once
/// @file downsample.hpp
/// Count-targeted, deterministic downsampling (the paper's "uniformly downsampled to N_m / N_s").
///
/// The paper does not say which method it used. We provide:
///  - `uniform_indices`: N indices spread evenly over the input order (every-k-th with fractional
///    stride) — stable under small changes of the input, the default for camera clouds;
///  - `farthest_point_indices`: spatially uniform (greedy farthest point), deterministic start.
/// Both return exactly min(N, size) distinct indices: `uniform_indices` sorted ascending,
/// `farthest_point_indices` in selection order (first = `start`, ties to the lowest index, so exact
/// duplicates are taken only after every distinct point). Deterministic: no randomness at all.
/// `farthest_point_indices` is O(size * N) time, O(size) memory; it throws std::out_of_range when
/// `start` >= size of a non-empty input. `select` throws std::out_of_range for a bad index.

#include <cstddef>
#include <vector>

#include "frdac/core/types.hpp"

namespace frdac {

[[nodiscard]] std::vector<std::size_t> uniform_indices(std::size_t size, std::size_t n);
[[nodiscard]] std::vector<std::size_t> farthest_point_indices(const std::vector<Vec3>& points, std::size_t n,
                                                              std::size_t start = 0);

/// Downsamples a cloud to exactly min(n, size) points with `uniform_indices` (normals follow).
[[nodiscard]] PointCloud downsample_uniform(const PointCloud& cloud, std::size_t n);
/// Downsamples a cloud to exactly min(n, size) points with farthest-point sampling.
[[nodiscard]] PointCloud downsample_farthest(const PointCloud& cloud, std::size_t n);

/// Subset of a cloud by index (normals follow).
[[nodiscard]] PointCloud select(const PointCloud& cloud, const std::vector<std::size_t>& indices);

}  // namespace frdac
