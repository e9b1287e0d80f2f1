/// @file own_methods.cpp
/// Benchmark adapters for frdac's own methods: DIBS (each mode), brute force, and the
/// "build once at rest, map through the affine transform" variant.

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>

#include "frdac/proximity/baselines/baselines.hpp"
#include "frdac/proximity/sphere_tree.hpp"

namespace frdac::proximity::baselines {
namespace {

class Dibs final : public Method {
 public:
  explicit Dibs(SphereMode mode) : mode_(mode) {}
  [[nodiscard]] std::string name() const override {
    return mode_ == SphereMode::Certified ? "dibs_certified" : mode_ == SphereMode::Implicit ? "dibs_implicit"
                                                                                             : "dibs_refit";
  }
  [[nodiscard]] std::string notes() const override {
    return mode_ == SphereMode::Certified
               ? "frdac DIBS, mode C (certified refit of the group roots and above per update, groups completed on demand and carried over; exact under any deformation), warm start"
               : mode_ == SphereMode::Implicit
                     ? "frdac DIBS, mode I (implicit anchor spheres, leaves refreshed per update; exact while "
                       "kappa <= 1.2), warm start"
                     : "frdac DIBS, mode R (plain refit)";
  }
  void build(const TriangleMesh& rest) override {
    ModelConfig cfg;
    cfg.mode = mode_;
    model_ = std::make_unique<ProximityModel>(rest, cfg);
    q_.reset();
  }
  void update(const std::vector<Vec3>& V, const Mat3&, const Vec3&) override { (void)model_->update(V); }
  BaselineResult query(const Capsule& c) override {
    last_ = q_.query(*model_, c);
    return {last_.d_min, last_.triangle, last_.p_axis, last_.p_tissue};
  }
  [[nodiscard]] std::uint32_t last_nodes_visited() const override { return last_.nodes_visited; }
  [[nodiscard]] std::uint32_t last_exact_tests() const override { return last_.exact_tests; }
  [[nodiscard]] std::uint32_t last_entries_completed() const override { return last_.entries_completed; }
  [[nodiscard]] std::uint32_t last_leaves_visited() const override { return last_.leaves_visited; }

 private:
  SphereMode mode_;
  std::unique_ptr<ProximityModel> model_;
  CapsuleQuery q_;
  ProximityResult last_;
};

class BruteForce final : public Method {
 public:
  [[nodiscard]] std::string name() const override { return "brute_force"; }
  [[nodiscard]] std::string notes() const override {
    return "exact double segment-triangle test on every triangle (the reference); timed on the checked subset";
  }
  void build(const TriangleMesh& rest) override {
    V_ = rest.vertices;
    T_ = rest.triangles;
  }
  void update(const std::vector<Vec3>& V, const Mat3&, const Vec3&) override { V_ = V; }
  BaselineResult query(const Capsule& c) override {
    const ProximityResult r = brute_force_query(V_, T_, std::span<const Capsule>(&c, 1));
    return {r.d_min, r.triangle, r.p_axis, r.p_tissue};
  }

 private:
  std::vector<Vec3> V_;
  std::vector<Tri> T_;
};

// Rest-pose DIBS hierarchy, never refitted. A frame's motion x = A x_rest + t bounds world
// distances from below by sigma_min(A) times rest-space distances; leaves are mapped lazily.
class AffineMap final : public Method {
 public:
  [[nodiscard]] std::string name() const override { return "affine_map"; }
  [[nodiscard]] std::string notes() const override {
    return "frdac sphere tree built once at rest and never refitted; per frame only the affine part (A, t) of the "
           "motion is used: node bounds sigma_min(A) * rest distance, exact test on A x_rest + t. Exact for a purely "
           "affine motion; its max_error here is the non-affine part of the benchmark deformation";
  }
  void build(const TriangleMesh& rest) override {
    rest_ = rest.vertices;
    topo_ = build_sphere_topology(rest.vertices, rest.triangles, SphereTreeConfig{});
    refit_spheres(*topo_, rest_.data(), SphereMode::Certified, spheres_, &blocks_);
    A_.setIdentity();
    t_.setZero();
    Ainv_.setIdentity();
    sigma_min_ = 1.0;
  }
  void update(const std::vector<Vec3>&, const Mat3& A, const Vec3& t) override {
    A_ = A;
    t_ = t;
    Ainv_ = A.inverse();
    // sigma_min(A) = 1 / sqrt(lambda_max(A^-T A^-1)); Gershgorin bounds lambda_max from above, so
    // this is a safe (slightly low) lower bound on sigma_min.
    const Mat3 B = Ainv_.transpose() * Ainv_;
    double lmax = 0.0;
    for (int r = 0; r < 3; ++r) lmax = std::max(lmax, std::abs(B(r, 0)) + std::abs(B(r, 1)) + std::abs(B(r, 2)));
    sigma_min_ = (1.0 - 1e-12) / std::sqrt(lmax);
  }
  BaselineResult query(const Capsule& c) override {
    const Vec3 r0 = Ainv_ * (c.p0 - t_), r1 = Ainv_ * (c.p1 - t_);
    const Vec3 u = r1 - r0;
    const double uu = u.squaredNorm(), inv_uu = uu > 0 ? 1.0 / uu : 0.0;
    double best = std::numeric_limits<double>::infinity();
    int best_tri = -1;
    SegTriResult best_st;
    const auto& T = topo_->triangles;
    auto exact = [&](int tri) {
      const Tri& tr = T[tri];
      const SegTriResult st = segment_triangle_exact(c.p0, c.p1, A_ * rest_[tr[0]] + t_, A_ * rest_[tr[1]] + t_,
                                                     A_ * rest_[tr[2]] + t_);
      const double d = std::sqrt(st.sq_distance);
      if (d < best) { best = d; best_tri = tri; best_st = st; }
    };
    if (last_ >= 0) exact(last_);
    auto lb = [&](int j) {
      const Sphere& s = spheres_[j];
      const Vec3 w = Vec3(s.c[0], s.c[1], s.c[2]) - r0;
      const double t = std::clamp(w.dot(u) * inv_uu, 0.0, 1.0);
      return sigma_min_ * ((w - t * u).norm() - s.r);
    };
    struct E { int n; double lb; };
    std::array<E, 256> st;
    int top = 0;
    st[top++] = {0, lb(0)};
    while (top > 0) {
      const E e = st[--top];
      if (e.lb >= best) continue;
      const SphereNode& n = topo_->nodes[e.n];
      if (n.is_leaf()) {
        const Sphere& ls = spheres_[e.n];
        const float f0[3] = {float(r0[0] - ls.c[0]), float(r0[1] - ls.c[1]), float(r0[2] - ls.c[2])};
        const float f1[3] = {float(r1[0] - ls.c[0]), float(r1[1] - ls.c[1]), float(r1[2] - ls.c[2])};
        alignas(32) float d2[8];
        segment_triangle_sq_float8(f0, f1, blocks_[n.leaf], d2);
        const int lo = topo_->leaf_first[n.leaf], cnt = topo_->leaf_first[n.leaf + 1] - lo;
        const double mag = std::max(Vec3(f0[0], f0[1], f0[2]).norm(), Vec3(f1[0], f1[1], f1[2]).norm()) + ls.r;
        for (int l = 0; l < cnt; ++l) {
          const double thr = best + sigma_min_ * (1e-5 * mag + 1e-12);
          if (!(sigma_min_ * std::sqrt(static_cast<double>(d2[l])) >= thr)) exact(topo_->tri_order[lo + l]);
        }
        continue;
      }
      const int a = e.n + 1, b = n.right;
      const double la = lb(a), lbb = lb(b);
      if (la <= lbb) {
        if (lbb < best) st[top++] = {b, lbb};
        if (la < best) st[top++] = {a, la};
      } else {
        if (la < best) st[top++] = {a, la};
        if (lbb < best) st[top++] = {b, lbb};
      }
    }
    last_ = best_tri;
    return {best - c.radius, best_tri, best_st.on_segment, best_st.on_triangle};
  }

 private:
  std::vector<Vec3> rest_;
  std::shared_ptr<const SphereTopology> topo_;
  std::vector<Sphere> spheres_;
  std::vector<TriBlock8> blocks_;
  Mat3 A_, Ainv_;
  Vec3 t_;
  double sigma_min_ = 1.0;
  int last_ = -1;
};

}  // namespace

std::unique_ptr<Method> make_dibs(SphereMode mode) { return std::make_unique<Dibs>(mode); }
std::unique_ptr<Method> make_brute_force() { return std::make_unique<BruteForce>(); }
std::unique_ptr<Method> make_affine_map() { return std::make_unique<AffineMap>(); }

}  // namespace frdac::proximity::baselines
