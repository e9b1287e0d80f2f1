#include "frdac/registration/open3d_baselines.hpp"

#include "frdac/core/timer.hpp"

#if defined(FRDAC_HAVE_OPEN3D)
#include <omp.h>

#include <open3d/utility/Random.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/CorrespondenceChecker.h>
#include <open3d/pipelines/registration/FastGlobalRegistration.h>
#include <open3d/pipelines/registration/Feature.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#endif

namespace frdac::registration::baselines {

#if defined(FRDAC_HAVE_OPEN3D)
namespace reg = open3d::pipelines::registration;
namespace {

std::shared_ptr<open3d::geometry::PointCloud> cloud_of(const std::vector<Vec3>& pts, const std::vector<int>* idx) {
  auto pc = std::make_shared<open3d::geometry::PointCloud>();
  if (idx) {
    pc->points_.reserve(idx->size());
    for (int i : *idx) pc->points_.push_back(pts[static_cast<std::size_t>(i)]);
  } else {
    pc->points_ = pts;
  }
  return pc;
}

reg::Feature feature_of(const FeatureSet& f) {
  reg::Feature out;
  out.Resize(kFpfhDim, static_cast<int>(f.size()));
  for (std::size_t k = 0; k < f.size(); ++k)
    for (int b = 0; b < kFpfhDim; ++b) out.data_(b, static_cast<Eigen::Index>(k)) = f.row(k)[b];
  return out;
}

BaselineResult from(const reg::RegistrationResult& r, double ms) {
  BaselineResult a;
  a.T_target_source = r.transformation_;
  a.ms = ms;
  a.fitness = r.fitness_;
  a.inliers = r.correspondence_set_.size();
  a.ok = a.T_target_source.allFinite() && !a.T_target_source.isIdentity(0.0) && a.inliers >= 3;
  if (!a.ok) a.reason = "Open3D returned no registration (identity / no inliers)";
  return a;
}

reg::CorrespondenceSet corres_of(const std::vector<std::pair<int, int>>& pairs) {
  reg::CorrespondenceSet c;
  c.reserve(pairs.size());
  for (const auto& p : pairs) c.emplace_back(p.first, p.second);
  return c;
}

}  // namespace

bool open3d_available() { return true; }
void set_open3d_threads(int n) { omp_set_num_threads(n); }
void set_open3d_seed(int seed) { open3d::utility::random::Seed(seed); }

BaselineResult ransac_features(const std::vector<Vec3>& model_pts, const FeatureSet& model,
                             const std::vector<Vec3>& camera_pts, const FeatureSet& camera, const RansacParams& p) {
  const auto src = cloud_of(model_pts, &model.indices);
  const auto tgt = cloud_of(camera_pts, &camera.indices);
  const reg::Feature fs = feature_of(model), ft = feature_of(camera);
  reg::CorrespondenceCheckerBasedOnEdgeLength c1(p.edge_length_check);
  reg::CorrespondenceCheckerBasedOnDistance c2(p.max_correspondence_distance);
  Stopwatch sw;
  const auto r = reg::RegistrationRANSACBasedOnFeatureMatching(
      *src, *tgt, fs, ft, p.mutual_filter, p.max_correspondence_distance,
      reg::TransformationEstimationPointToPoint(p.with_scaling), 3, {c1, c2},
      reg::RANSACConvergenceCriteria(p.max_iterations, p.confidence));
  return from(r, sw.elapsed_ms());
}

BaselineResult fgr_features(const std::vector<Vec3>& model_pts, const FeatureSet& model,
                          const std::vector<Vec3>& camera_pts, const FeatureSet& camera) {
  const auto src = cloud_of(model_pts, &model.indices);
  const auto tgt = cloud_of(camera_pts, &camera.indices);
  const reg::Feature fs = feature_of(model), ft = feature_of(camera);
  Stopwatch sw;
  const auto r = reg::FastGlobalRegistrationBasedOnFeatureMatching(*src, *tgt, fs, ft, reg::FastGlobalRegistrationOption());
  return from(r, sw.elapsed_ms());
}

BaselineResult ransac_correspondences(const std::vector<Vec3>& model_pts, const std::vector<Vec3>& camera_pts,
                                    const std::vector<std::pair<int, int>>& pairs, const RansacParams& p) {
  const auto src = cloud_of(model_pts, nullptr);
  const auto tgt = cloud_of(camera_pts, nullptr);
  const auto c = corres_of(pairs);
  reg::CorrespondenceCheckerBasedOnEdgeLength c1(p.edge_length_check);
  reg::CorrespondenceCheckerBasedOnDistance c2(p.max_correspondence_distance);
  Stopwatch sw;
  const auto r = reg::RegistrationRANSACBasedOnCorrespondence(
      *src, *tgt, c, p.max_correspondence_distance, reg::TransformationEstimationPointToPoint(p.with_scaling), 3,
      {c1, c2}, reg::RANSACConvergenceCriteria(p.max_iterations, p.confidence));
  return from(r, sw.elapsed_ms());
}

BaselineResult fgr_correspondences(const std::vector<Vec3>& model_pts, const std::vector<Vec3>& camera_pts,
                                 const std::vector<std::pair<int, int>>& pairs) {
  const auto src = cloud_of(model_pts, nullptr);
  const auto tgt = cloud_of(camera_pts, nullptr);
  const auto c = corres_of(pairs);
  Stopwatch sw;
  const auto r = reg::FastGlobalRegistrationBasedOnCorrespondence(*src, *tgt, c, reg::FastGlobalRegistrationOption());
  return from(r, sw.elapsed_ms());
}

#else
namespace {
BaselineResult unavailable() {
  BaselineResult a;
  a.reason = "built without Open3D (FRDAC_WITH_BASELINES=OFF or Open3D not found)";
  return a;
}
}  // namespace
bool open3d_available() { return false; }
void set_open3d_threads(int) {}
void set_open3d_seed(int) {}
BaselineResult ransac_features(const std::vector<Vec3>&, const FeatureSet&, const std::vector<Vec3>&, const FeatureSet&,
                             const RansacParams&) {
  return unavailable();
}
BaselineResult fgr_features(const std::vector<Vec3>&, const FeatureSet&, const std::vector<Vec3>&, const FeatureSet&) {
  return unavailable();
}
BaselineResult ransac_correspondences(const std::vector<Vec3>&, const std::vector<Vec3>&,
                                    const std::vector<std::pair<int, int>>&, const RansacParams&) {
  return unavailable();
}
BaselineResult fgr_correspondences(const std::vector<Vec3>&, const std::vector<Vec3>&,
                                 const std::vector<std::pair<int, int>>&) {
  return unavailable();
}
#endif

}  // namespace frdac::registration::baselines
