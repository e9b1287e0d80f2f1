#pragma once
/// @file proximity_bench.hpp
/// The `frdac bench proximity` harness (docs/proximity.md, "Benchmark"): one process, every
/// method (frdac's own variants and the library baselines of proximity/baselines) over identical
/// camera-frame and tool-pose sequences, single-threaded.
///
/// Workload: 30 Hz camera frames, 33 queries per frame (1 kHz); the mesh moves by a non-affine
/// field (the caller's deformation, or a built-in radial pulsation + moving bulge) followed by an
/// affine perturbation (anisotropic scale +-3 %, shear 1 %, rotation ~1 deg, translation 1.5 mm);
/// the tool (capsule, radius 5 mm, length 30 mm) follows a circular path over the surface with
/// gap = 15 + 15 sin(2 pi t / 1.5 s) mm from the capsule surface and a shaft tilt up to 40 deg.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "frdac/core/types.hpp"

namespace frdac::bench {

struct ProximityBenchOptions {
  int frames = 60;                ///< camera frames per method
  int queries_per_frame = 33;     ///< 1 kHz / 30 Hz
  double camera_hz = 30.0;
  int check_every = 10;           ///< every n-th query is checked against brute force
  int fcl_frames = 4;             ///< FCL's top-down refit is slow: frames for FCL only
  double radius = 0.005;          ///< [m] tool radius (paper Sec. III-F)
  double tool_length = 0.030;     ///< [m] capsule axis length
  std::uint64_t seed = 1;
  bool run_libraries = true;      ///< CGAL, Embree, FCL
  /// Optional non-affine deformation: rest-order vertex positions at time t [s]. Empty = built-in.
  std::function<std::vector<Vec3>(double)> deformation;
  std::string deformation_name = "built-in radial pulsation + moving bulge";
  std::string mesh_name = "mesh";
  /// Optional CSV of every timed query (method, frame, query, query_us, nodes_visited,
  /// exact_tests, entries_completed, leaves_visited, d_min_m), for tail-latency analysis. Empty = none. Throws std::runtime_error when it
  /// cannot be written.
  std::string trace_path;
  /// Run only these methods (names as in the JSON: dibs_certified, dibs_implicit, affine_map,
  /// cgal_aabb, embree, fcl_obbrss, fcl_obbrss_bottom_up); the brute-force reference always runs.
  /// Empty = all.
  std::vector<std::string> methods;
  /// The tool circles the rest vertex nearest this point [m] (the scaling curve: the same place on
  /// every resolution of the phantom); empty = a seeded random vertex.
  std::optional<Vec3> path_centre_near;
};

/// Runs every method and returns the JSON object of the `bench proximity` command (without the
/// "machine" field, which the CLI adds). `progress` receives one line per stage.
nlohmann::json run_proximity_benchmark(const TriangleMesh& rest, const ProximityBenchOptions& options,
                                       const std::function<void(const std::string&)>& progress);

/// One size of the scaling curve: the mesh and its deformation (empty = the built-in one).
struct ProximityScalingCase {
  TriangleMesh mesh;
  std::function<std::vector<Vec3>(double)> deformation;
  std::string mesh_name, deformation_name;
};

/// `bench proximity --scaling`: run_proximity_benchmark at each size (the mesh from
/// `make_case(size)`, built and freed one size at a time), the tool circling the same place at
/// every size (the first size's path centre), with `options` except `check_every`,
/// which grows in proportion above 330,000 triangles (check_every x n / 330,000), so the
/// brute-force reference costs about what it costs at 330,000 (docs/proximity.md, "Scaling"). Returns
/// {"rows": [{triangles, vertices, check_every, methods: {name: {query_median_us, query_p99_us,
/// update_ms, memory_bytes, bytes_per_triangle, max_error_m, wrong_queries}}}],
///  "fits": {name: {query_median_us_vs_ln_n: {intercept, slope, r2, per_doubling_us},
///                  query_p99_us_vs_ln_n: {...}, update_ms_vs_n: {intercept_ms, slope_ns_per_triangle, r2},
///                  query_median_power: {coefficient_us, exponent, r2}, update_power: {coefficient_ms, exponent, r2}}}},
/// the power laws being c * triangles^exponent fitted as lines in ln-ln.
nlohmann::json run_proximity_scaling(const std::vector<std::size_t>& sizes, const ProximityBenchOptions& options,
                                     const std::function<ProximityScalingCase(std::size_t)>& make_case,
                                     const std::function<void(const std::string&)>& progress);

}  // namespace frdac::bench
