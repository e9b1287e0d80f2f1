#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "frdac/core/simd.hpp"
#include "frdac/registration/affine.hpp"
#include "frdac/registration/features.hpp"
#include "frdac/registration/spatial_grid.hpp"
#include "synthetic.hpp"

using namespace frdac;
using namespace frdac::registration;
using namespace frdac::registration::testing;

TEST(SpatialGrid, RadiusSearchAndNearestMatchBruteForce) {
  const PointCloud pc = sample_surface(3000, 1);
  SpatialGrid g;
  g.build(pc.points, 0.007);
  Rng rng(2);
  std::uniform_real_distribution<double> U(-0.17, 0.17);
  for (int t = 0; t < 300; ++t) {
    const Vec3 q(U(rng), U(rng), U(rng));
    const double r = 0.002 + 0.03 * (t % 10) / 10.0;
    std::vector<int> got;
    g.radius_search(q, r, got);
    std::sort(got.begin(), got.end());
    std::vector<int> want;
    int nn = -1;
    double bd = r * r;
    for (std::size_t i = 0; i < pc.size(); ++i) {
      const double d2 = (pc.points[i] - q).squaredNorm();
      if (d2 <= r * r) want.push_back(static_cast<int>(i));
      if (d2 <= bd && (nn < 0 || d2 < bd)) bd = d2, nn = static_cast<int>(i);
    }
    ASSERT_EQ(got, want);
    double d2 = -1;
    ASSERT_EQ(g.nearest(q, r, &d2), nn);
  }
  // Degenerate: a huge extent with a tiny cell is capped, queries still exact.
  std::vector<Vec3> far{Vec3(0, 0, 0), Vec3(1000, 0, 0), Vec3(0, 1000, 1000)};
  SpatialGrid h;
  h.build(far, 1e-4, 1000);
  EXPECT_EQ(h.nearest(Vec3(999.9, 0, 0), 1.0), 1);
}

TEST(SpatialGrid, QueriesOutsideTheBoxOnOneAxisOrNonFiniteFindNothingAndStayInBounds) {
  // A ball inside the box's y and z range but beyond it in x (either side), far away, or NaN:
  // no point, and no read outside the cell table (this once indexed before the table's start).
  const PointCloud pc = sample_surface(2000, 3);
  SpatialGrid g;
  g.build(pc.points, 0.005);
  const Vec3 c = 0.5 * (bounding_box(pc.points).min + bounding_box(pc.points).max);
  for (double dx : {-1.0, -0.3, 0.3, 1.0, 1e12, -1e300}) {
    const Vec3 q(c.x() + dx, c.y(), c.z());
    EXPECT_EQ(g.nearest(q, 0.01), -1) << dx;
    std::vector<int> out;
    g.radius_search(q, 0.01, out);
    EXPECT_TRUE(out.empty()) << dx;
  }
  EXPECT_EQ(g.nearest(Vec3(std::nan(""), c.y(), c.z()), 0.01), -1);
  EXPECT_EQ(g.nearest(c, std::numeric_limits<double>::infinity()), -1);  // an unbounded radius is refused
  EXPECT_EQ(g.nearest(pc.points[7], 1e-9), 7);
}

// The angle feature is binned by sign tests against the bin boundaries, not by atan2: the bin must
// be atan2's everywhere, at the boundaries (where the sign tests hand over to atan2), on the axes,
// at signed zeros and at (0, 0).
TEST(Fpfh, AngleBinEqualsTheAtan2Bin) {
  using registration::detail::fpfh_angle_bin;
  using registration::detail::fpfh_angle_bin_atan2;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<int> seen(11, 0);
  for (int i = 0; i < 200000; ++i) {
    const double x = U(rng), y = U(rng);
    const int b = fpfh_angle_bin(y, x);
    ASSERT_EQ(b, fpfh_angle_bin_atan2(y, x)) << x << " " << y;
    ++seen[static_cast<std::size_t>(b)];
  }
  for (int k = 0; k < 11; ++k) EXPECT_GT(seen[static_cast<std::size_t>(k)], 10000) << k;  // every bin reached
  const double pi = 3.14159265358979323846;
  for (int k = 0; k <= 11; ++k) {  // on and next to every boundary, at three radii
    const double th = -pi + 2.0 * pi * k / 11.0;
    for (double r : {1e-300, 1.0, 1e300})
      for (double e : {0.0, 1e-15, -1e-15, 1e-9, -1e-9, 1e-7, -1e-7}) {
        const double x = r * std::cos(th + e), y = r * std::sin(th + e);
        ASSERT_EQ(fpfh_angle_bin(y, x), fpfh_angle_bin_atan2(y, x)) << k << " " << r << " " << e;
      }
  }
  for (double x : {0.0, -0.0, 1.0, -1.0})
    for (double y : {0.0, -0.0, 1.0, -1.0}) ASSERT_EQ(fpfh_angle_bin(y, x), fpfh_angle_bin_atan2(y, x)) << x << " " << y;
}

// The SPFH pairs have a portable and an AVX2 path (core/simd.hpp): both give the same bits.
TEST(Fpfh, Avx2PathGivesThePortableFeaturesExactly) {
  if (simd::cpu_best() != simd::Isa::Avx2) GTEST_SKIP() << "this CPU has only the portable path";
  const simd::Isa saved = simd::active();
  for (const bool all : {false, true}) {
    PointCloud pc = sample_surface(3000, 21);
    pc.points[7] = pc.points[6];  // a coincident pair (D = 0)
    FeatureConfig cfg;
    cfg.points = all ? FeaturePoints::All : FeaturePoints::Surface;
    ASSERT_TRUE(simd::set_active(simd::Isa::Portable));
    const FeatureSet a = compute_fpfh(pc.points, &pc.normals, cfg);
    ASSERT_TRUE(simd::set_active(simd::Isa::Avx2));
    const FeatureSet b = compute_fpfh(pc.points, &pc.normals, cfg);
    ASSERT_GT(a.size(), 1000u);
    EXPECT_EQ(a.indices, b.indices);
    ASSERT_EQ(a.data.size(), b.data.size());
    std::size_t diff = 0;
    for (std::size_t k = 0; k < a.data.size(); ++k) diff += a.data[k] != b.data[k] ? 1 : 0;
    EXPECT_EQ(diff, 0u) << (all ? "all points" : "surface points");
  }
  simd::set_active(saved);
}

TEST(Fpfh, InvariantUnderRigidMotion) {
  const PointCloud pc = sample_surface(4000, 3);
  FeatureConfig cfg;
  cfg.points = FeaturePoints::Surface;
  cfg.viewpoint = Vec3(0, 0, 0);
  const FeatureSet a = compute_fpfh(pc.points, &pc.normals, cfg);
  ASSERT_GT(a.size(), 100u);
  Rng rng(4);
  const Mat3 R = random_rotation(rng);
  const Vec3 t(0.3, -0.1, 0.2);
  std::vector<Vec3> pts, nrm;
  for (std::size_t i = 0; i < pc.size(); ++i) {
    pts.push_back(R * pc.points[i] + t);
    nrm.push_back(R * pc.normals[i]);
  }
  // The grid subsample depends on the frame, so compare on every point (no subsample).
  cfg.surface_spacing = 0.0;
  cfg.feature_radius = 0.04;
  cfg.normals_from_reference = true;  // isolate the FPFH from PCA round-off
  const FeatureSet f0 = compute_fpfh(pc.points, &pc.normals, cfg);
  const FeatureSet f1 = compute_fpfh(pts, &nrm, cfg);
  ASSERT_EQ(f0.size(), f1.size());
  double maxdiff = 0;
  std::size_t differing = 0;
  for (std::size_t k = 0; k < f0.size(); ++k) {
    ASSERT_EQ(f0.indices[k], f1.indices[k]);
    double d = 0;
    for (int b = 0; b < kFpfhDim; ++b) d = std::max(d, static_cast<double>(std::abs(f0.row(k)[b] - f1.row(k)[b])));
    maxdiff = std::max(maxdiff, d);
    differing += d > 1e-3;
  }
  EXPECT_EQ(differing, 0u);
  // Float storage of histograms summing to 200 per block; rare bin flips at exact boundaries.
  EXPECT_LT(maxdiff, 1e-2);
  // Each block of the feature sums to ~200 (own SPFH 100 + normalised neighbourhood 100).
  for (int blk = 0; blk < 3; ++blk) {
    double s = 0;
    for (int b = 0; b < 11; ++b) s += f0.row(0)[blk * 11 + b];
    EXPECT_NEAR(s, 200.0, 1e-3);
  }
}

TEST(Fpfh, BothPaperRadiusAssignmentsRunAndMatch) {
  const PointCloud model = sample_surface(8000, 5);
  const PointCloud cam = sample_surface(8000, 6);  // independent resampling of the same surface
  for (const FeatureConfig& base : {FeatureConfig{}, FeatureConfig::paper_literal()}) {
    FeatureConfig mc = base;
    mc.points = FeaturePoints::All;
    const FeatureSet fm = compute_fpfh(model.points, &model.normals, mc);
    FeatureConfig cc = base;
    cc.points = FeaturePoints::Surface;
    const FeatureSet fc = compute_fpfh(cam.points, &cam.normals, cc);
    ASSERT_GT(fm.size(), 7000u);
    ASSERT_GT(fc.size(), 100u);
    FeatureMatcher m;
    m.set_model(fm);
    MatchConfig mcfg;
    mcfg.max_correspondences = 0;
    const MatchResult r = m.match(fc, mcfg);
    ASSERT_GT(r.correspondences.size(), 10u);
    std::size_t good = 0;
    for (const auto& c : r.correspondences)
      good += (model.points[static_cast<std::size_t>(c.source)] - cam.points[static_cast<std::size_t>(c.target)]).norm() < 0.01;
    // Identity pose: a useful fraction of the matches must be geometrically right.
    EXPECT_GT(static_cast<double>(good) / static_cast<double>(r.correspondences.size()), 0.2)
        << "normal r " << base.normal_radius << " feature r " << base.feature_radius;
  }
}

TEST(Fpfh, MutualFilterIsSymmetricAndCapApplies) {
  const PointCloud a = sample_surface(3000, 7);
  const PointCloud b = sample_surface(3000, 8);
  FeatureConfig cfg;
  cfg.points = FeaturePoints::Surface;
  const FeatureSet fa = compute_fpfh(a.points, &a.normals, cfg);
  const FeatureSet fb = compute_fpfh(b.points, &b.normals, cfg);
  FeatureMatcher ab, ba;
  ab.set_model(fa);
  ba.set_model(fb);
  MatchConfig mc;
  mc.max_correspondences = 0;
  auto r1 = ab.match(fb, mc).correspondences;
  auto r2 = ba.match(fa, mc).correspondences;
  std::vector<std::pair<int, int>> s1, s2;
  for (auto& c : r1) s1.emplace_back(c.source, c.target);
  for (auto& c : r2) s2.emplace_back(c.target, c.source);
  std::sort(s1.begin(), s1.end());
  std::sort(s2.begin(), s2.end());
  EXPECT_EQ(s1, s2);
  mc.max_correspondences = 10;
  const auto capped = ab.match(fb, mc);
  EXPECT_EQ(capped.correspondences.size(), std::min<std::size_t>(10, s1.size()));
  for (std::size_t k = 1; k < capped.correspondences.size(); ++k)
    EXPECT_LE(capped.correspondences[k - 1].score, capped.correspondences[k].score);
  // Ratio and tuple tests only remove.
  mc.max_correspondences = 0;
  mc.ratio = 0.9;
  EXPECT_LE(ab.match(fb, mc).correspondences.size(), s1.size());
  mc.ratio = 1.0;
  mc.tuple_test = true;
  EXPECT_LE(ab.match(fb, mc, &a.points, &b.points).correspondences.size(), s1.size());
}

TEST(Fpfh, BadInputs) {
  FeatureConfig cfg;
  EXPECT_EQ(compute_fpfh({}, nullptr, cfg).size(), 0u);
  std::vector<Vec3> nan{Vec3(0, 0, 0), Vec3(std::nan(""), 0, 0)};
  const FeatureSet f = compute_fpfh(nan, nullptr, cfg);
  EXPECT_EQ(f.size(), 0u);
  EXPECT_FALSE(f.reason.empty());
  // Isolated points (no neighbours) get no feature rather than NaN.
  std::vector<Vec3> sparse{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  EXPECT_EQ(compute_fpfh(sparse, nullptr, cfg).size(), 0u);
}

TEST(Affine, RecoversAKnownAffineFromPairs) {
  const PointCloud pc = sample_surface(500, 9);
  Affine3 A = Affine3::Identity();
  A.linear() << 1.02, 0.01, -0.015, 0.0, 0.98, 0.02, 0.01, 0.0, 1.03;
  A.linear() = Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix() * A.linear();
  A.translation() = Vec3(0.1, 0.2, -0.05);
  std::vector<Vec3> dst;
  std::vector<int> idx;
  Rng rng(10);
  std::normal_distribution<double> G(0, 0.0002);
  for (std::size_t i = 0; i < pc.size(); ++i) {
    dst.push_back(A * pc.points[i] + Vec3(G(rng), G(rng), G(rng)));
    idx.push_back(static_cast<int>(i));
  }
  for (int k = 0; k < 50; ++k) dst[static_cast<std::size_t>(k * 7)] += Vec3(0.05, 0, 0);  // outliers
  Similarity3 prior;
  prior.R = Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  prior.t = A.translation();
  AffineConfig cfg;
  cfg.gate = 0.01;
  cfg.ridge = 1e-6;
  const AffineFit f = fit_affine_pairs(pc.points, dst, idx, prior, cfg);
  ASSERT_TRUE(f.affine) << f.reason;
  EXPECT_LT((f.A.linear() - A.linear()).norm(), 2e-3);
  EXPECT_LT((f.A.translation() - A.translation()).norm(), 5e-4);
  EXPECT_EQ(f.inliers, 450u);
}

TEST(Affine, FallsBackOnIllConditionedOrImplausibleFits) {
  // Planar sources: the normal direction is unobservable.
  std::vector<Vec3> src, dst;
  std::vector<int> idx;
  Rng rng(11);
  std::uniform_real_distribution<double> U(-0.05, 0.05);
  for (int k = 0; k < 200; ++k) {
    src.emplace_back(U(rng), U(rng), 0.0);
    dst.push_back(src.back() + Vec3(0.01, 0, 0));
    idx.push_back(k);
  }
  AffineConfig cfg;
  cfg.ridge = 0.0;
  const AffineFit f = fit_affine_pairs(src, dst, idx, Similarity3{}, cfg);
  EXPECT_FALSE(f.affine);
  EXPECT_FALSE(f.reason.empty());
  EXPECT_TRUE(f.A.isApprox(Similarity3{}.affine()));  // the similarity, not a wild affine
  // Implausible anisotropy / reflection.
  Affine3 stretch = Affine3::Identity();
  stretch.linear() = Vec3(1.5, 1.0, 1.0).asDiagonal();
  EXPECT_FALSE(check_affine(stretch, 1.0, cfg).empty());
  Affine3 mirror = Affine3::Identity();
  mirror.linear() = Vec3(-1.0, 1.0, 1.0).asDiagonal();
  EXPECT_FALSE(check_affine(mirror, 1.0, cfg).empty());
  EXPECT_TRUE(check_affine(Affine3::Identity(), 1.0, cfg).empty());
  // Too few pairs.
  EXPECT_FALSE(fit_affine_pairs(src, dst, {0, 1, 2}, Similarity3{}, cfg).affine);
}

TEST(Affine, DenseIcpConvergesFromASimilarity) {
  const PointCloud model = sample_surface(6000, 12);
  const PointCloud surf = sample_surface(20000, 13);  // the "camera": an independent dense sample
  Affine3 A = Affine3::Identity();
  A.linear() = Vec3(1.02, 0.99, 1.01).asDiagonal();
  A.translation() = Vec3(0.0, 0.0, 0.5);
  std::vector<Vec3> cam;
  for (const auto& p : surf.points) cam.push_back(A * p);
  SpatialGrid g;
  g.build(cam, 0.006);
  Similarity3 S;
  S.t = Vec3(0.001, -0.001, 0.5);
  std::vector<int> idx;
  for (int i = 0; i < 6000; i += 4) idx.push_back(i);
  IcpConfig ic;
  ic.iterations = 15;
  ic.back_face_cull = false;
  ic.gate_start = 0.01;
  ic.gate_end = 0.003;
  const IcpResult r = affine_icp(model.points, model.normals, idx, cam, g, S.affine(), S, ic);
  ASSERT_TRUE(r.ok) << r.reason;
  double err = 0;
  for (const auto& p : model.points) err += (r.A * p - A * p).norm();
  err /= static_cast<double>(model.size());
  EXPECT_LT(err, 0.0005);
}

TEST(Affine, OracleLsIsExactForAffineData) {
  const PointCloud pc = sample_surface(300, 14);
  Affine3 A = Affine3::Identity();
  A.linear() << 1.1, 0.1, 0, 0, 0.9, 0.05, 0.02, 0, 1.05;
  A.translation() = Vec3(1, 2, 3);
  std::vector<Vec3> dst;
  for (const auto& p : pc.points) dst.push_back(A * p);
  Affine3 B;
  ASSERT_TRUE(fit_affine_ls(pc.points, dst, B));
  EXPECT_LT((A.matrix() - B.matrix()).norm(), 1e-9);
}
