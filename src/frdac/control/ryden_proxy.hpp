#pragma once
/// @file ryden_proxy.hpp
/// Rydén's forbidden-region proxy on a streamed point cloud, the comparison baseline of the paper
/// (Exp_Rydén; our reading [R]: docs/control.md, 3). Spheres of radius rf sit around every cloud point;
/// their union is the forbidden region. A proxy (radius r_c = (r1 + r2)/2) chases the haptic
/// interaction point (HIP, the tool tip) without entering the region; v_pen = unit(proxy - HIP).
///
/// Contract:
///  - units SI (m, N, rad); the cloud, the HIP and every output are in one frame (the PSM base R);
///  - clearance of a point p_i seen from the proxy: delta_i = |x_p - p_i| - rf; the proxy state is
///    the class of the closest point: entrenched (delta < r1), contact (r1 <= delta <= r2), free;
///  - the normal is the normalised sum of unit vectors (x_p - p_i)/|x_p - p_i| over delta_i < r3;
///  - Mode A (persistent proxy, warm start, angle test) and Mode B (push-out from the HIP each
///    evaluation) follow the step laws of docs/control.md, 3;
///  - every evaluation ends converged-free, converged-contact or capped, with
///    iterations <= max_iterations; it never throws and does not allocate (the k-d tree is rebuilt
///    by `set_cloud`, at camera rate, which allocates);
///  - an empty cloud, or a cloud without a finite point, gives a free proxy at the HIP, no force and
///    no violation, with `proxy_flags::kEmptyCloud`; non-finite points are dropped and counted.
/// Not guaranteed: convergence within the cap on coarse or noisy clouds (limit cycles are the
/// documented behaviour of the method, docs/control.md 3).

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "frdac/core/types.hpp"
#include "frdac/core/config_fields.hpp"

namespace frdac::control {

/// The two readings of the paper's proxy update (the paper does not settle it; docs/control.md 3).
enum class ProxyMode : std::uint8_t {
  persistent,  ///< Mode A: the proxy persists across evaluations and cloud frames (default)
  push_out,    ///< Mode B: restart at the HIP each evaluation, push out along n until free
};

enum class ProxyState : std::uint8_t { free, contact, entrenched };
enum class ProxyStatus : std::uint8_t { converged_free, converged_contact, capped, bad_input };

/// Parameters; defaults are the paper's (Sec. III-F) and our reconstructions [R] (s_t, epsilon, N_max).
struct RydenConfig {
  double r1 = 0.00499;           ///< [m] below: entrenched
  double r2 = 0.00501;           ///< [m] above: free; [r1, r2] contact
  double r3 = 0.010;             ///< [m] normal neighbourhood (clearance below r3)
  double rf = 0.008;             ///< [m] radius of the sphere around every point (0 = plain rendering)
  double theta = 1.0 * std::numbers::pi / 180.0;  ///< [rad] rest tolerance of the angle test
  double stiffness = 600.0;      ///< [N/m] K of the logged coupling force K (x_p - x_h)
  double step_cap = 0.0005;      ///< [m] s_t: longest contact (sliding) step
  double epsilon = 1e-7;         ///< [m] coincidence tolerance
  std::size_t max_iterations = 50000;  ///< N_max per evaluation (reproduction default)
  double force_limit = std::numeric_limits<double>::infinity();  ///< [N] device clip of the logged force
  ProxyMode mode = ProxyMode::persistent;

  [[nodiscard]] double r_c() const { return 0.5 * (r1 + r2); }   ///< effective proxy radius [m]
  [[nodiscard]] double band() const { return 0.5 * (r2 - r1); }  ///< contact half-width b [m]
  [[nodiscard]] double standoff() const { return rf + r_c(); }    ///< resting proxy-point distance [m]
  /// A small cap for a real-time loop; the proxy carries over to the next tick.
  [[nodiscard]] static RydenConfig realtime() {
    RydenConfig c;
    c.max_iterations = 200;
    return c;
  }
  bool operator==(const RydenConfig&) const = default;
};

/// Empty when usable, otherwise a one-line reason.
[[nodiscard]] std::string validate(const RydenConfig& config);

/// The proxy's parameters (core/config_fields.hpp), as the study's `ryden` section reads them.
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, RydenConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("r1_m", c.r1, "[m]", kPositive);
  v("r2_m", c.r2, "[m]");  // > r1_m (validate)
  v("r3_m", c.r3, "[m]");  // > r2_m (validate)
  v("rf_m", c.rf, "[m]", kPositive);
  v("theta_deg", c.theta, "[deg]", Degrees{FieldRange{0.0, 90.0}});
  v("stiffness_n_per_m", c.stiffness, "[N/m]", kPositive);
  v("max_iterations", c.max_iterations, "proxy iterations per evaluation in the loop (real-time cap)", kPositive);
}

namespace proxy_flags {
inline constexpr std::uint32_t kEmptyCloud = 1u << 0;      ///< no (finite) point: free, no force
inline constexpr std::uint32_t kNormalFallback = 1u << 1;  ///< normal sum vanished: e_{i*} or HIP axis used
inline constexpr std::uint32_t kForceClipped = 1u << 2;    ///< |K (x_p - x_h)| clipped to force_limit
inline constexpr std::uint32_t kProxyInitialised = 1u << 3;  ///< Mode A: proxy placed at the HIP (first call)
inline constexpr std::uint32_t kBadHip = 1u << 16;          ///< HIP non-finite: nothing changed
}  // namespace proxy_flags

/// What `set_cloud` accepted.
struct CloudInfo {
  std::size_t points_in = 0;    ///< points offered
  std::size_t points_used = 0;  ///< finite points indexed
  std::size_t dropped = 0;      ///< non-finite points dropped
  double build_time_s = 0.0;    ///< k-d tree rebuild time [s]
};

/// One evaluation.
struct ProxyResult {
  ProxyStatus status = ProxyStatus::converged_free;
  ProxyState state = ProxyState::free;  ///< class of the closest point at the final proxy
  std::uint32_t flags = 0;
  Vec3 hip = Vec3::Zero();       ///< x_h [m]
  Vec3 proxy = Vec3::Zero();     ///< x_p [m]
  double depth = 0.0;            ///< |x_p - x_h| [m]
  bool violation = false;        ///< x_p != x_h (depth > epsilon): Algorithm 1's "HIP != proxy"
  Vec3 v_pen = Vec3::Zero();     ///< unit(x_p - x_h), zero without violation (points away from the tissue)
  Vec3 force = Vec3::Zero();     ///< K (x_p - x_h), clipped [N]; logged, not fed to the virtual surgeon
  Vec3 normal = Vec3::Zero();    ///< estimated normal at the final proxy (zero when free)
  double clearance = std::numeric_limits<double>::infinity();  ///< delta_min at the final proxy [m]
  std::size_t iterations = 0;    ///< loop iterations (neighbour queries) of this evaluation
  double eval_time_s = 0.0;      ///< wall time of this evaluation [s]

  [[nodiscard]] bool converged() const {
    return status == ProxyStatus::converged_free || status == ProxyStatus::converged_contact;
  }
};

/// Neighbourhood of a position: closest clearance and the normal estimate.
struct ProxyQuery {
  double clearance = std::numeric_limits<double>::infinity();  ///< delta_min = min |x - p_i| - rf [m]
  std::size_t nearest = std::numeric_limits<std::size_t>::max();  ///< index (into the used points)
  Vec3 normal = Vec3::Zero();   ///< unit, zero when no contributor (see kNormalFallback)
  std::size_t contributors = 0; ///< points with delta_i < r3
  bool fallback = false;        ///< normal = e_{i*} because the sum vanished
};

class RydenProxy {
 public:
  /// Throws std::invalid_argument for an invalid configuration (start-up only).
  explicit RydenProxy(const RydenConfig& config = {});
  ~RydenProxy();
  RydenProxy(RydenProxy&&) noexcept;
  RydenProxy& operator=(RydenProxy&&) noexcept;
  RydenProxy(const RydenProxy&) = delete;
  RydenProxy& operator=(const RydenProxy&) = delete;

  /// Replaces the cloud (whole frame) and rebuilds the k-d tree; the proxy is kept (Mode A).
  CloudInfo set_cloud(std::span<const Vec3> points);
  CloudInfo set_cloud(const PointCloud& cloud) { return set_cloud(std::span<const Vec3>(cloud.points)); }

  /// One evaluation for the HIP x_h. Never throws; no allocation.
  ProxyResult evaluate(const Vec3& hip) noexcept;

  /// Neighbourhood query at x (one iteration's worth of work). No allocation.
  [[nodiscard]] ProxyQuery query(const Vec3& x) const noexcept;

  /// min_i |x - p_i| (the paper's d_phantom for this method), +inf for an empty cloud.
  [[nodiscard]] double nearest_point_distance(const Vec3& x) const noexcept;

  /// Places the persistent proxy (Mode A) explicitly, e.g. to test a resting start.
  void set_proxy(const Vec3& x) noexcept;
  /// Forgets the proxy; the next Mode A evaluation starts at the HIP.
  void reset() noexcept;

  [[nodiscard]] bool has_proxy() const { return has_proxy_; }
  [[nodiscard]] const Vec3& proxy() const { return proxy_; }
  [[nodiscard]] const RydenConfig& config() const { return config_; }
  [[nodiscard]] std::size_t cloud_size() const;

 private:
  void evaluate_persistent(const Vec3& hip, ProxyResult& out) noexcept;
  void evaluate_push_out(const Vec3& hip, ProxyResult& out) noexcept;
  [[nodiscard]] ProxyState classify(double clearance) const noexcept;

  struct Index;  // nanoflann k-d tree over the used points
  RydenConfig config_;
  std::unique_ptr<Index> index_;
  Vec3 proxy_ = Vec3::Zero();
  bool has_proxy_ = false;
};

}  // namespace frdac::control
