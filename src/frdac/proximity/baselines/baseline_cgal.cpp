/// @file baseline_cgal.cpp
/// CGAL 5.5 AABB_tree baseline: rebuilt per frame, exact segment distance through the public
/// (documented as internal) `traversal_with_priority` hook with custom traits.

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cmath>

#include "frdac/proximity/baselines/baselines.hpp"
#include "frdac/proximity/segment_triangle.hpp"

namespace frdac::proximity::baselines {
namespace {

using K = CGAL::Simple_cartesian<double>;
using Tri3 = K::Triangle_3;
using Iter = std::vector<Tri3>::const_iterator;
using Prim = CGAL::AABB_triangle_primitive<K, Iter>;
using Traits = CGAL::AABB_traits<K, Prim>;
using Tree = CGAL::AABB_tree<Traits>;

struct SegTraits {
  using Priority = double;
  const std::vector<Vec3>* V;
  const std::vector<Tri>* T;
  Iter begin;
  Vec3 p0, p1, lo, hi;
  double best;   // axis distance
  int tri = -1;
  SegTriResult st;

  [[nodiscard]] bool go_further() const { return best > 0.0; }
  void intersection(int, const Prim& p) {
    const auto id = static_cast<int>(p.id() - begin);
    const Tri& t = (*T)[id];
    const SegTriResult r = segment_triangle_exact(p0, p1, (*V)[t[0]], (*V)[t[1]], (*V)[t[2]]);
    const double d = std::sqrt(r.sq_distance);
    if (d < best) { best = d; tri = id; st = r; }
  }
  // Lower bound: max(gap between the segment's box and the node box, centre-sphere bound).
  [[nodiscard]] double lower_bound(const CGAL::Bbox_3& b) const {
    double g2 = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double gap = std::max({b.min(k) - hi[k], lo[k] - b.max(k), 0.0});
      g2 += gap * gap;
    }
    const Vec3 c(0.5 * (b.xmin() + b.xmax()), 0.5 * (b.ymin() + b.ymax()), 0.5 * (b.zmin() + b.zmax()));
    const double hd = 0.5 * Vec3(b.xmax() - b.xmin(), b.ymax() - b.ymin(), b.zmax() - b.zmin()).norm();
    const Vec3 u = p1 - p0;
    const double uu = u.squaredNorm();
    const double t = uu > 0.0 ? std::clamp((c - p0).dot(u) / uu, 0.0, 1.0) : 0.0;
    const double ds = (p0 + t * u - c).norm() - hd;
    return std::max(std::sqrt(g2), ds);
  }
  template <class Node>
  [[nodiscard]] bool do_intersect(int, const Node& n) const { return lower_bound(n.bbox()) < best; }
  template <class Node>
  [[nodiscard]] std::pair<bool, double> do_intersect_with_priority(int, const Node& n) const {
    const double l = lower_bound(n.bbox());
    return {l < best, -l};
  }
};

class CgalAabb final : public Method {
 public:
  [[nodiscard]] std::string name() const override { return "cgal_aabb"; }
  [[nodiscard]] std::string notes() const override {
    return "CGAL 5.5 AABB_tree<Simple_cartesian<double>>, tree.rebuild() per frame (no refit API), exact "
           "segment-triangle distance via traversal_with_priority with custom traits (AABB gap / centre-sphere "
           "bound), warm start from the previous triangle, no kd-tree";
  }
  void build(const TriangleMesh& rest) override {
    T_ = rest.triangles;
    V_ = rest.vertices;
    fill();
    tree_.do_not_accelerate_distance_queries();
    tree_.rebuild(tris_.cbegin(), tris_.cend());
  }
  void update(const std::vector<Vec3>& V, const Mat3&, const Vec3&) override {
    V_ = V;
    fill();
    tree_.rebuild(tris_.cbegin(), tris_.cend());
  }
  BaselineResult query(const Capsule& c) override {
    SegTraits tr{&V_, &T_, tris_.cbegin(), c.p0, c.p1, c.p0.cwiseMin(c.p1), c.p0.cwiseMax(c.p1),
                 std::numeric_limits<double>::infinity(), -1, {}};
    if (last_ >= 0) {
      const Tri& t = T_[last_];
      tr.st = segment_triangle_exact(c.p0, c.p1, V_[t[0]], V_[t[1]], V_[t[2]]);
      tr.best = std::sqrt(tr.st.sq_distance);
      tr.tri = last_;
    }
    tree_.traversal_with_priority(0, tr);
    last_ = tr.tri;
    return {tr.best - c.radius, tr.tri, tr.st.on_segment, tr.st.on_triangle};
  }

 private:
  void fill() {
    tris_.resize(T_.size());
    for (std::size_t i = 0; i < T_.size(); ++i) {
      const Vec3 &a = V_[T_[i][0]], &b = V_[T_[i][1]], &c = V_[T_[i][2]];
      tris_[i] = Tri3(K::Point_3(a[0], a[1], a[2]), K::Point_3(b[0], b[1], b[2]), K::Point_3(c[0], c[1], c[2]));
    }
  }
  std::vector<Tri> T_;
  std::vector<Vec3> V_;
  std::vector<Tri3> tris_;
  Tree tree_;
  int last_ = -1;
};

}  // namespace

std::unique_ptr<Method> make_cgal_aabb() { return std::make_unique<CgalAabb>(); }

}  // namespace frdac::proximity::baselines
