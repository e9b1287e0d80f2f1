/// @file baseline_fcl.cpp
/// FCL 0.7 baseline: BVHModel<OBBRSSd> with replaceSubModel + endReplaceModel(refit, bottomup) per
/// frame, fcl::distance against fcl::Capsuled (GJK/libccd) with nearest points.

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/narrowphase/distance.h>

#include <memory>

#include "frdac/proximity/baselines/baselines.hpp"

namespace frdac::proximity::baselines {
namespace {

class FclObbrss final : public Method {
 public:
  explicit FclObbrss(bool bottom_up) : bottom_up_(bottom_up) {}
  [[nodiscard]] std::string name() const override { return bottom_up_ ? "fcl_obbrss_bottom_up" : "fcl_obbrss"; }
  [[nodiscard]] std::string notes() const override {
    return std::string("FCL 0.7 BVHModel<OBBRSSd>, beginReplaceModel/replaceSubModel/endReplaceModel(true, ") +
           (bottom_up_ ? "bottomup=true: the default refit, wrong because RSS::operator+ builds the third axis "
                         "from the old node's axes (docs/proximity.md, DIBS as reconstructed here)"
                       : "bottomup=false: top-down refit from all primitives, correct but slow") +
           "), fcl::distance vs fcl::Capsuled with GST_LIBCCD and nearest points; clearance is 0 when the capsule "
           "overlaps the mesh";
  }
  void build(const TriangleMesh& rest) override {
    T_.clear();
    for (const Tri& t : rest.triangles) T_.emplace_back(t[0], t[1], t[2]);
    pts_.assign(rest.vertices.begin(), rest.vertices.end());
    model_ = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
    model_->beginModel(static_cast<int>(T_.size()), static_cast<int>(pts_.size()));
    model_->addSubModel(pts_, T_);
    model_->endModel();
  }
  void update(const std::vector<Vec3>& V, const Mat3&, const Vec3&) override {
    for (std::size_t i = 0; i < V.size(); ++i) pts_[i] = V[i];
    model_->beginReplaceModel();
    model_->replaceSubModel(pts_);
    model_->endReplaceModel(true, bottom_up_);
  }
  BaselineResult query(const Capsule& c) override {
    const Vec3 u = c.p1 - c.p0;
    const double L = u.norm();
    fcl::Capsuled cap(c.radius, L);
    fcl::Transform3d tf = fcl::Transform3d::Identity();
    if (L > 0.0)
      tf.linear() = fcl::Quaterniond::FromTwoVectors(fcl::Vector3d::UnitZ(), u / L).toRotationMatrix();
    tf.translation() = 0.5 * (c.p0 + c.p1);
    fcl::DistanceRequestd req;
    req.enable_nearest_points = true;
    req.gjk_solver_type = fcl::GST_LIBCCD;
    fcl::DistanceResultd res;
    const double d = fcl::distance(model_.get(), fcl::Transform3d::Identity(), &cap, tf, req, res);
    return {std::max(d, 0.0), static_cast<int>(res.b1), res.nearest_points[1], res.nearest_points[0]};
  }

 private:
  bool bottom_up_;
  std::vector<fcl::Triangle> T_;
  std::vector<fcl::Vector3d> pts_;
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> model_;
};

}  // namespace

std::unique_ptr<Method> make_fcl_obbrss(bool bottom_up) { return std::make_unique<FclObbrss>(bottom_up); }

}  // namespace frdac::proximity::baselines
