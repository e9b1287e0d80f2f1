#include <gtest/gtest.h>

#include <random>

#include "frdac/registration/tracker.hpp"
#include "synthetic.hpp"

using namespace frdac;
using namespace frdac::registration;
using namespace frdac::registration::testing;

namespace {

// Camera view of the surface under model->camera affine A: an independent dense sample, back-face
// culled toward the camera origin, with noise, strided down to ~n points.
PointCloud camera_view(const Affine3& A, std::uint64_t seed, std::size_t n = 8000, double sigma = 0.0003) {
  const PointCloud dense = sample_surface(30000, seed);
  Rng rng(seed + 1);
  std::normal_distribution<double> G(0, sigma);
  const Mat3 Ninv = A.linear().inverse().transpose();
  std::vector<Vec3> vis;
  for (std::size_t i = 0; i < dense.size(); ++i) {
    const Vec3 p = A * dense.points[i];
    const Vec3 nn = (Ninv * dense.normals[i]).normalized();
    if (nn.dot(-p.normalized()) < 0.15) continue;
    vis.push_back(p + Vec3(G(rng), G(rng), G(rng)));
  }
  PointCloud pc;
  const std::size_t m = std::min(n, vis.size());
  for (std::size_t k = 0; k < m; ++k) pc.points.push_back(vis[k * vis.size() / m]);
  return pc;
}

Affine3 pose(double s, const Vec3& t, double ang) {
  Affine3 A = Affine3::Identity();
  A.linear() = s * Eigen::AngleAxisd(ang, Vec3(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  A.translation() = t;
  return A;
}

double mean_err_mm(const Affine3& A, const Affine3& B, const std::vector<Vec3>& pts) {
  double e = 0;
  for (const auto& p : pts) e += (A * p - B * p).norm();
  return 1e3 * e / static_cast<double>(pts.size());
}

// Error over the model points the camera sees (same culling as camera_view): the affine is only
// constrained there; the unseen side is extrapolated (checked separately with a looser bound).
// Measured (2026-12-13): 1.8-2.3 mm visible, 2.1-4.8 mm overall -- worse than the 0.3 mm noise
// warrants; the bounds catch a wrong basin (14.8 mm seen at another pose), see docs/registration.md.
double visible_err_mm(const Affine3& A, const Affine3& B, const PointCloud& model) {
  const Mat3 Ninv = B.linear().inverse().transpose();
  double e = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < model.size(); ++i) {
    const Vec3 p = B * model.points[i];
    if ((Ninv * model.normals[i]).normalized().dot(-p.normalized()) < 0.15) continue;
    e += (A * model.points[i] - p).norm();
    ++n;
  }
  return n ? 1e3 * e / static_cast<double>(n) : 1e9;
}

class TrackerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    model_ = new PointCloud(sample_surface(8000, 100));
    tracker_ = new RegistrationTracker(*model_);
  }
  static void TearDownTestSuite() {
    delete tracker_;
    delete model_;
  }
  static PointCloud* model_;
  static RegistrationTracker* tracker_;
};
PointCloud* TrackerTest::model_ = nullptr;
RegistrationTracker* TrackerTest::tracker_ = nullptr;

}  // namespace

TEST_F(TrackerTest, FirstRoundThenReuseThenReExtraction) {
  RegistrationTracker& tr = *tracker_;
  tr.reset();
  ASSERT_TRUE(tr.model_reason().empty()) << tr.model_reason();
  const Affine3 A0 = pose(1.0, Vec3(0.01, -0.02, 0.55), 0.7);
  const TrackingResult r0 = tr.update(camera_view(A0, 1));
  ASSERT_EQ(r0.status, TrackStatus::Initialized) << r0.reason;
  EXPECT_TRUE(r0.has_model);
  EXPECT_LT(visible_err_mm(r0.T_camera_model, A0, *model_), 3.0);
  EXPECT_LT(mean_err_mm(r0.T_camera_model, A0, model_->points), 6.0);
  EXPECT_GT(r0.coverage, 0.8);
  EXPECT_GT(tr.reused_model_indices().size(), 10u);

  // Breathing: small affine changes about the first pose; reuse must carry it.
  for (int k = 1; k <= 5; ++k) {
    const double ph = 0.5 * (1 - std::cos(2 * M_PI * k / 6.0));
    Affine3 Ak = A0;
    Ak.linear() = A0.linear() * Vec3(1.0 + 0.02 * ph, 1.0 + 0.01 * ph, 1.0 - 0.01 * ph).asDiagonal();
    Ak.translation() += Vec3(0.002 * ph, -0.001 * ph, 0.0015 * ph);
    const TrackingResult r = tr.update(camera_view(Ak, 10 + k));
    ASSERT_EQ(r.status, TrackStatus::Tracked) << "frame " << k << ": " << r.reason;
    EXPECT_LT(visible_err_mm(r.T_camera_model, Ak, *model_), 3.0) << "frame " << k;
    EXPECT_LT(mean_err_mm(r.T_camera_model, Ak, model_->points), 6.0) << "frame " << k;
    EXPECT_GT(r.inlier_ratio, 0.5);
  }
  // A large jump (4 cm, 20 deg): reused pairs no longer map -> automatic re-extraction.
  const Affine3 Aj = pose(1.0, Vec3(0.05, 0.02, 0.6), 1.05);
  const TrackingResult rj = tr.update(camera_view(Aj, 30));
  ASSERT_EQ(rj.status, TrackStatus::ReExtracted) << rj.reason;
  EXPECT_FALSE(rj.reason.empty());
  EXPECT_LT(visible_err_mm(rj.T_camera_model, Aj, *model_), 3.0);
  EXPECT_LT(mean_err_mm(rj.T_camera_model, Aj, model_->points), 6.0);
  // Forced re-extraction.
  tr.request_reextraction();
  const TrackingResult rf = tr.update(camera_view(Aj, 31));
  EXPECT_EQ(rf.status, TrackStatus::ReExtracted) << rf.reason;
}

// The paper's FPFH_new variant (registration.fpfh_first_round_only: false): every frame runs the
// global round, and is as accurate as the reuse path on the same frames.
TEST_F(TrackerTest, NoReuseRunsTheGlobalRoundOnEveryFrame) {
  TrackerConfig cfg;
  cfg.reuse_correspondences = false;
  RegistrationTracker tr(*model_, cfg);
  const Affine3 A0 = pose(1.0, Vec3(0.01, -0.02, 0.55), 0.7);
  ASSERT_EQ(tr.update(camera_view(A0, 1)).status, TrackStatus::Initialized);
  for (int k = 1; k <= 2; ++k) {
    Affine3 Ak = A0;
    Ak.linear() = A0.linear() * Vec3(1.0 + 0.01 * k, 1.0, 1.0 - 0.005 * k).asDiagonal();
    Ak.translation() += Vec3(0.001 * k, 0.0, 0.001 * k);
    const TrackingResult r = tr.update(camera_view(Ak, 40 + k));
    ASSERT_EQ(r.status, TrackStatus::ReExtracted) << "frame " << k << ": " << r.reason;
    EXPECT_LT(visible_err_mm(r.T_camera_model, Ak, *model_), 3.0) << "frame " << k;
  }
}

TEST_F(TrackerTest, BadInputsKeepTheLastGoodModel) {
  RegistrationTracker& tr = *tracker_;
  tr.reset();
  // Before any model: failures say so, no model.
  const TrackingResult e0 = tr.update(PointCloud{});
  EXPECT_EQ(e0.status, TrackStatus::Failed);
  EXPECT_FALSE(e0.has_model);
  EXPECT_FALSE(e0.holding_last_good);
  const Affine3 A0 = pose(1.0, Vec3(0.0, 0.0, 0.5), 0.7);
  const TrackingResult ok = tr.update(camera_view(A0, 2));
  ASSERT_EQ(ok.status, TrackStatus::Initialized) << ok.reason;
  const Affine3 good = tr.T_camera_model();

  auto expect_held = [&](const TrackingResult& r, RegistrationStatus detail, const char* what) {
    EXPECT_EQ(r.status, TrackStatus::Failed) << what;
    EXPECT_EQ(r.detail, detail) << what << ": " << r.reason;
    EXPECT_TRUE(r.holding_last_good) << what;
    EXPECT_FALSE(r.reason.empty()) << what;
    EXPECT_TRUE(r.T_camera_model.isApprox(good)) << what;
    EXPECT_TRUE(tr.T_camera_model().isApprox(good)) << what;
  };
  expect_held(tr.update(PointCloud{}), RegistrationStatus::InvalidInput, "empty");
  PointCloud nan = camera_view(A0, 3);
  nan.points[17].z() = std::numeric_limits<double>::quiet_NaN();
  expect_held(tr.update(nan), RegistrationStatus::InvalidInput, "NaN");
  PointCloud few;
  few.points = {Vec3(0, 0, 0.5), Vec3(0.01, 0, 0.5)};
  expect_held(tr.update(few), RegistrationStatus::TooFewCorrespondences, "two points");
  // Collinear cloud: a line of points.
  PointCloud line;
  for (int k = 0; k < 500; ++k) line.points.emplace_back(0.001 * k, 0.0, 0.5);
  const TrackingResult rl = tr.update(line);
  EXPECT_EQ(rl.status, TrackStatus::Failed) << rl.reason;
  EXPECT_TRUE(rl.holding_last_good);
  EXPECT_TRUE(rl.T_camera_model.isApprox(good));
  // A view that sees nothing of the model: a flat plate of random points.
  PointCloud plate;
  Rng rng(4);
  std::uniform_real_distribution<double> U(-0.1, 0.1);
  for (int k = 0; k < 8000; ++k) plate.points.emplace_back(U(rng), U(rng), 0.5 + 0.0003 * U(rng));
  const TrackingResult rp = tr.update(plate);
  EXPECT_EQ(rp.status, TrackStatus::Failed) << rp.reason;
  EXPECT_TRUE(rp.holding_last_good);
  EXPECT_TRUE(tr.T_camera_model().isApprox(good));
  // 10^6 points: downsampled (bounded time), then registered.
  const PointCloud view = camera_view(A0, 5, 1'000'000);
  PointCloud big;
  big.points.reserve(1'000'000);
  while (big.points.size() < 1'000'000) big.points.insert(big.points.end(), view.points.begin(), view.points.end());
  big.points.resize(1'000'000);
  tr.request_reextraction();
  const TrackingResult rb = tr.update(big);
  EXPECT_TRUE(rb.downsampled);
  EXPECT_NE(rb.status, TrackStatus::Failed) << rb.reason;
}

TEST(TrackerModel, UnusableModelIsReportedNotThrown) {
  RegistrationTracker empty{PointCloud{}};
  EXPECT_FALSE(empty.model_reason().empty());
  PointCloud cam;
  cam.points.assign(100, Vec3(0, 0, 1));
  const TrackingResult r = empty.update(cam);
  EXPECT_EQ(r.status, TrackStatus::Failed);
  EXPECT_EQ(r.detail, RegistrationStatus::InvalidInput);
  PointCloud nanm = sample_surface(100, 1);
  nanm.points[3].x() = std::numeric_limits<double>::infinity();
  RegistrationTracker bad{nanm};
  EXPECT_FALSE(bad.model_reason().empty());
}
