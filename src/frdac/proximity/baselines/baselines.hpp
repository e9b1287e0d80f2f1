#pragma once
/// @file baselines.hpp
/// Comparison methods for `frdac bench proximity` (docs/proximity.md, "Benchmark"): every method sits
/// behind the same build / update / query calls so that all run over identical frame and pose
/// sequences. Library-backed methods (CGAL, Embree, FCL) are only linked into the benchmark
/// target `frdac::proximity_baselines`, never into the `frdac::proximity` library.
///
/// Each query answers the capsule clearance d_min [m] (axis distance - radius) with the witness
/// triangle; methods that cannot represent penetration (FCL) report 0 there.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "frdac/core/types.hpp"
#include "frdac/proximity/capsule_query.hpp"

namespace frdac::proximity::baselines {

struct BaselineResult {
  double d_min = 0.0;    ///< clearance [m]
  int triangle = -1;
  Vec3 p_axis = Vec3::Zero();    ///< witness on the axis (or on the capsule surface for FCL)
  Vec3 p_tissue = Vec3::Zero();  ///< witness on the mesh
};

/// A proximity method under test.
class Method {
 public:
  virtual ~Method() = default;
  [[nodiscard]] virtual std::string name() const = 0;
  /// One-time build at the rest pose.
  virtual void build(const TriangleMesh& rest) = 0;
  /// Per-camera-frame update: the new vertex positions and the affine part of the frame's motion
  /// (x_world = A x_rest + t; only the affine-map method uses it).
  virtual void update(const std::vector<Vec3>& vertices, const Mat3& A, const Vec3& t) = 0;
  /// One tool query (warm start from the method's own previous query where supported).
  virtual BaselineResult query(const Capsule& capsule) = 0;
  /// Short notes for the JSON (configuration, limits).
  [[nodiscard]] virtual std::string notes() const { return ""; }
  /// Nodes visited and exact triangle tests by the last query (0 when not reported).
  [[nodiscard]] virtual std::uint32_t last_nodes_visited() const { return 0; }
  [[nodiscard]] virtual std::uint32_t last_exact_tests() const { return 0; }
  [[nodiscard]] virtual std::uint32_t last_entries_completed() const { return 0; }
  [[nodiscard]] virtual std::uint32_t last_leaves_visited() const { return 0; }
  /// Bytes the method's library says it holds now (Embree: its device's memory monitor), or -1
  /// when it does not say; the harness measures every method's heap bytes itself.
  [[nodiscard]] virtual std::int64_t reported_bytes() const { return -1; }
};

std::unique_ptr<Method> make_dibs(SphereMode mode);
std::unique_ptr<Method> make_brute_force();
std::unique_ptr<Method> make_affine_map();
std::unique_ptr<Method> make_cgal_aabb();
std::unique_ptr<Method> make_embree(int spheres = 4);
/// FCL OBBRSS; `bottom_up` selects FCL's default bottom-up refit (wrong after the first refit:
/// FCL 0.7's RSS merge builds the third axis from the old node's axes) instead
/// of the correct top-down refit.
std::unique_ptr<Method> make_fcl_obbrss(bool bottom_up);

}  // namespace frdac::proximity::baselines
