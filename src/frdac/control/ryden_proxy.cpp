#include "frdac/control/ryden_proxy.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

#include <nanoflann.hpp>

#include "frdac/core/timer.hpp"

namespace frdac::control {

using namespace proxy_flags;

// ---------------------------------------------------------------------------------------------
// k-d tree over the finite cloud points (nanoflann), rebuilt for every cloud frame.
struct RydenProxy::Index {
  struct Adaptor {
    const std::vector<Vec3>* points;
    [[nodiscard]] std::size_t kdtree_get_point_count() const { return points->size(); }
    [[nodiscard]] double kdtree_get_pt(std::uint32_t i, std::size_t d) const { return (*points)[i][static_cast<Eigen::Index>(d)]; }
    template <class Box>
    bool kdtree_get_bbox(Box&) const { return false; }
  };
  using Metric = nanoflann::L2_Simple_Adaptor<double, Adaptor, double, std::uint32_t>;
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<Metric, Adaptor, 3, std::uint32_t>;

  std::vector<Vec3> points;
  Adaptor adaptor{&points};
  Tree tree{3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10, nanoflann::KDTreeSingleIndexAdaptorFlags::SkipInitialBuildIndex)};
};

namespace {

/// nanoflann result set that keeps the nearest point and the sum of unit vectors (x - p_i)/|x - p_i|
/// over every point closer than the radius, without storing the neighbours (no allocation).
struct NormalAccumulator {
  using DistanceType = double;
  using IndexType = std::uint32_t;

  const Vec3& x;
  const std::vector<Vec3>& points;
  double radius_sq;
  double best_sq = std::numeric_limits<double>::infinity();
  std::uint32_t best = std::numeric_limits<std::uint32_t>::max();
  Vec3 sum = Vec3::Zero();
  std::size_t count = 0;

  [[nodiscard]] bool full() const { return true; }
  [[nodiscard]] double worstDist() const { return radius_sq; }
  bool addPoint(double d2, std::uint32_t i) {
    if (!(d2 < radius_sq)) return true;
    if (d2 < best_sq || (d2 == best_sq && i < best)) {
      best_sq = d2;
      best = i;
    }
    if (d2 > 0.0) sum += (x - points[i]) / std::sqrt(d2);
    ++count;
    return true;
  }
};

}  // namespace

std::string validate(const RydenConfig& c) {
  auto finite_nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!(finite_nonneg(c.r1) && c.r1 > 0.0 && c.r1 < c.r2 && c.r2 <= c.r3 && std::isfinite(c.r3)))
    return "radii need 0 < r1 < r2 <= r3 (finite) [m]";
  if (!finite_nonneg(c.rf)) return "rf must be finite and >= 0 [m]";
  if (!(std::isfinite(c.theta) && c.theta >= 0.0 && c.theta < 0.5 * std::numbers::pi))
    return "theta must be in [0, pi/2) [rad]";
  if (!finite_nonneg(c.stiffness)) return "stiffness must be finite and >= 0 [N/m]";
  if (!(std::isfinite(c.step_cap) && c.step_cap > 0.0)) return "step_cap must be finite and > 0 [m]";
  if (!(std::isfinite(c.epsilon) && c.epsilon > 0.0)) return "epsilon must be finite and > 0 [m]";
  if (c.max_iterations == 0) return "max_iterations must be >= 1";
  if (!(c.force_limit >= 0.0)) return "force_limit must be >= 0 [N]";
  return {};
}

RydenProxy::RydenProxy(const RydenConfig& config) : config_(config), index_(std::make_unique<Index>()) {
  if (const auto why = validate(config_); !why.empty()) throw std::invalid_argument("RydenConfig: " + why);
}
RydenProxy::~RydenProxy() = default;
RydenProxy::RydenProxy(RydenProxy&&) noexcept = default;
RydenProxy& RydenProxy::operator=(RydenProxy&&) noexcept = default;

std::size_t RydenProxy::cloud_size() const { return index_->points.size(); }

CloudInfo RydenProxy::set_cloud(std::span<const Vec3> points) {
  Stopwatch sw;
  CloudInfo info;
  info.points_in = points.size();
  auto& pts = index_->points;
  pts.clear();
  pts.reserve(points.size());
  for (const auto& p : points) {
    if (p.allFinite())
      pts.push_back(p);
    else
      ++info.dropped;
  }
  info.points_used = pts.size();
  index_->tree.buildIndex();
  info.build_time_s = sw.elapsed_s();
  return info;
}

ProxyQuery RydenProxy::query(const Vec3& x) const noexcept {
  ProxyQuery q;
  const auto& pts = index_->points;
  if (pts.empty()) return q;
  const double reach = config_.rf + config_.r3;
  NormalAccumulator acc{x, pts, reach * reach};
  index_->tree.findNeighbors(acc, x.data(), nanoflann::SearchParams());
  if (acc.count == 0) {  // nothing within rf + r3: only the clearance is needed (free)
    std::uint32_t idx = 0;
    double d2 = 0.0;
    if (index_->tree.knnSearch(x.data(), 1, &idx, &d2) == 1) {
      q.nearest = idx;
      q.clearance = std::sqrt(d2) - config_.rf;
    }
    return q;
  }
  q.nearest = acc.best;
  q.clearance = std::sqrt(acc.best_sq) - config_.rf;
  q.contributors = acc.count;
  const double len = acc.sum.norm();
  if (len >= 1e-9) {
    q.normal = acc.sum / len;
  } else {
    q.fallback = true;
    const Vec3 e = x - pts[acc.best];
    const double el = e.norm();
    if (el > 0.0) q.normal = e / el;
  }
  return q;
}

double RydenProxy::nearest_point_distance(const Vec3& x) const noexcept {
  if (index_->points.empty() || !x.allFinite()) return std::numeric_limits<double>::infinity();
  std::uint32_t idx = 0;
  double d2 = 0.0;
  if (index_->tree.knnSearch(x.data(), 1, &idx, &d2) != 1) return std::numeric_limits<double>::infinity();
  return std::sqrt(d2);
}

void RydenProxy::set_proxy(const Vec3& x) noexcept {
  if (!x.allFinite()) return;
  proxy_ = x;
  has_proxy_ = true;
}

void RydenProxy::reset() noexcept {
  proxy_.setZero();
  has_proxy_ = false;
}

ProxyState RydenProxy::classify(double clearance) const noexcept {
  if (clearance < config_.r1) return ProxyState::entrenched;
  if (clearance <= config_.r2) return ProxyState::contact;
  return ProxyState::free;
}

namespace {

/// The estimated normal, or a fallback when it is undefined (proxy exactly on a cloud point).
Vec3 usable_normal(const ProxyQuery& q, const Vec3& xp, const Vec3& hip, double eps, std::uint32_t& flags) {
  if (q.fallback) flags |= kNormalFallback;
  if (q.normal.squaredNorm() > 0.0) return q.normal;
  flags |= kNormalFallback;
  const Vec3 d = xp - hip;
  const double dl = d.norm();
  return dl > eps ? Vec3(d / dl) : Vec3::UnitZ();
}

}  // namespace

void RydenProxy::evaluate_persistent(const Vec3& hip, ProxyResult& out) noexcept {
  const RydenConfig& c = config_;
  const double rc = c.r_c();
  if (!has_proxy_) {
    proxy_ = hip;
    has_proxy_ = true;
    out.flags |= kProxyInitialised;
  }
  Vec3 xp = proxy_;
  ProxyQuery q;
  bool fresh = false;  // q describes xp (no move since the query)
  out.status = ProxyStatus::capped;
  for (std::size_t k = 1; k <= c.max_iterations; ++k) {
    out.iterations = k;
    q = query(xp);
    fresh = true;
    const Vec3 u = hip - xp;
    const double ul = u.norm();
    if (q.clearance > c.r2) {  // FREE
      if (ul <= c.epsilon) {
        out.status = ProxyStatus::converged_free;
        break;
      }
      xp += (std::min(ul, q.clearance - rc) / ul) * u;
    } else if (q.clearance >= c.r1) {  // CONTACT
      if (ul <= c.epsilon) {
        out.status = ProxyStatus::converged_contact;
        break;
      }
      const Vec3 n = usable_normal(q, xp, hip, c.epsilon, out.flags);
      const double un = u.dot(n);
      if (un >= 0.0) {  // the HIP is on the free side: leave the surface
        xp += (std::min(ul, std::max(q.clearance - rc, c.step_cap)) / ul) * u;
      } else {
        const double angle = std::atan2(u.cross(n).norm(), -un);  // angle(x_p - x_h, n)
        if (angle <= c.theta) {
          out.status = ProxyStatus::converged_contact;
          break;
        }
        const Vec3 t = u - un * n;  // slide in the estimated tangent plane
        const double tl = t.norm();
        if (tl > 0.0) xp += (std::min(tl, c.step_cap) / tl) * t;
      }
    } else {  // ENTRENCHED: push out along the estimated normal
      const Vec3 n = usable_normal(q, xp, hip, c.epsilon, out.flags);
      xp += (rc - q.clearance) * n;
    }
    fresh = false;
  }
  proxy_ = xp;
  if (!fresh) q = query(xp);  // capped: describe the proxy that is kept
  out.proxy = xp;
  out.clearance = q.clearance;
  out.normal = q.normal;
}

void RydenProxy::evaluate_push_out(const Vec3& hip, ProxyResult& out) noexcept {
  const RydenConfig& c = config_;
  Vec3 xp = hip;
  ProxyQuery q;
  bool fresh = false;
  out.status = ProxyStatus::capped;
  for (std::size_t k = 1; k <= c.max_iterations; ++k) {
    out.iterations = k;
    q = query(xp);
    fresh = true;
    if (q.clearance > c.r2) {
      out.status = ProxyStatus::converged_free;
      break;
    }
    const Vec3 n = usable_normal(q, xp, hip, c.epsilon, out.flags);
    xp += (c.r2 + c.band() - q.clearance) * n;
    fresh = false;
  }
  if (!fresh) q = query(xp);
  proxy_ = xp;
  has_proxy_ = true;
  out.proxy = xp;
  out.clearance = q.clearance;
  out.normal = q.normal;
}

ProxyResult RydenProxy::evaluate(const Vec3& hip) noexcept {
  Stopwatch sw;
  ProxyResult out;
  out.hip = hip;
  if (!hip.allFinite()) {
    out.status = ProxyStatus::bad_input;
    out.flags = kBadHip;
    out.hip = Vec3::Zero();
    out.proxy = has_proxy_ ? proxy_ : Vec3::Zero();
    out.eval_time_s = sw.elapsed_s();
    return out;
  }
  if (index_->points.empty()) {  // nothing to avoid: the proxy is the HIP
    out.flags |= kEmptyCloud;
    proxy_ = hip;
    has_proxy_ = true;
    out.proxy = hip;
    out.status = ProxyStatus::converged_free;
    out.eval_time_s = sw.elapsed_s();
    return out;
  }
  if (config_.mode == ProxyMode::persistent)
    evaluate_persistent(hip, out);
  else
    evaluate_push_out(hip, out);

  out.state = classify(out.clearance);
  const Vec3 d = out.proxy - hip;
  out.depth = d.norm();
  out.violation = out.depth > config_.epsilon;
  out.v_pen = out.violation ? Vec3(d / out.depth) : Vec3::Zero();
  out.force = config_.stiffness * d;
  if (const double f = out.force.norm(); f > config_.force_limit) {
    out.force *= config_.force_limit / f;
    out.flags |= kForceClipped;
  }
  out.eval_time_s = sw.elapsed_s();
  return out;
}

}  // namespace frdac::control
