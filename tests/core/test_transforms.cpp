#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "frdac/core/rng.hpp"
#include "frdac/core/transforms.hpp"

namespace frdac {
namespace {

Mat3 random_rotation(Rng& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

std::vector<Vec3> random_points(Rng& rng, int n) {
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  std::vector<Vec3> p;
  for (int i = 0; i < n; ++i) p.emplace_back(u(rng), u(rng), u(rng));
  return p;
}

TEST(Umeyama, RecoversKnownSimilarityExactly) {
  Rng rng(derive_seed(5, 0));
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    Similarity3 T_true;
    T_true.R = random_rotation(rng);
    T_true.s = std::exp(u(rng));
    T_true.t = Vec3(u(rng), u(rng), u(rng));
    const auto src = random_points(rng, 3 + trial % 50);
    const auto dst = transform_points(T_true, src);
    Similarity3 T;
    ASSERT_TRUE(umeyama(src, dst, true, T));
    EXPECT_NEAR(T.s, T_true.s, 1e-9 * T_true.s);
    EXPECT_LT(rotation_angle(T.R.transpose() * T_true.R), 1e-8);
    EXPECT_LT((T.t - T_true.t).norm(), 1e-9);
    EXPECT_NEAR(T.R.determinant(), 1.0, 1e-12);
    // Without scale on a rigid motion: Kabsch gives the same rotation and s = 1.
    Similarity3 T_rigid = T_true;
    T_rigid.s = 1.0;
    Similarity3 K;
    ASSERT_TRUE(umeyama(src, transform_points(T_rigid, src), false, K));
    EXPECT_EQ(K.s, 1.0);
    EXPECT_LT(rotation_angle(K.R.transpose() * T_true.R), 1e-8);
  }
}

TEST(Umeyama, WeightsSelectTheWeightedPairs) {
  Rng rng(derive_seed(5, 1));
  Similarity3 A, B;
  A.R = random_rotation(rng), A.s = 1.3, A.t = Vec3(0.1, -0.2, 0.3);
  B.R = random_rotation(rng), B.s = 0.7, B.t = Vec3(-0.4, 0.0, 0.2);
  const auto src = random_points(rng, 40);
  std::vector<Vec3> dst;
  std::vector<double> w;
  for (int i = 0; i < 40; ++i) {
    dst.push_back(i < 20 ? A * src[i] : B * src[i]);  // two inconsistent halves
    w.push_back(i < 20 ? 1.0 : 0.0);
  }
  Similarity3 T;
  ASSERT_TRUE(umeyama(src, dst, true, T, &w));
  EXPECT_NEAR(T.s, A.s, 1e-9);
  EXPECT_LT(rotation_angle(T.R.transpose() * A.R), 1e-8);
  EXPECT_LT((T.t - A.t).norm(), 1e-9);
  // Integer weights equal duplicated pairs.
  std::vector<Vec3> s2 = src, d2 = dst;
  std::vector<double> w2(40, 1.0);
  w2[3] = 3.0;
  s2.push_back(src[3]), s2.push_back(src[3]), d2.push_back(dst[3]), d2.push_back(dst[3]);
  Similarity3 Tw, Td;
  ASSERT_TRUE(umeyama(src, dst, true, Tw, &w2));
  ASSERT_TRUE(umeyama(s2, d2, true, Td));
  EXPECT_NEAR(Tw.s, Td.s, 1e-12);
  EXPECT_LT((Tw.R - Td.R).norm(), 1e-10);
  EXPECT_LT((Tw.t - Td.t).norm(), 1e-12);
  // All-zero, negative or non-finite weights are rejected.
  std::vector<double> zero(40, 0.0), neg(40, 1.0), nan(40, 1.0);
  neg[0] = -1.0;
  nan[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(umeyama(src, dst, true, T, &zero));
  EXPECT_FALSE(umeyama(src, dst, true, T, &neg));
  EXPECT_FALSE(umeyama(src, dst, true, T, &nan));
}

TEST(Umeyama, DegenerateInputsReturnFalse) {
  std::vector<Vec3> line, pts = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  for (int i = 0; i < 10; ++i) line.emplace_back(0.1 * i, 0.2 * i, -0.05 * i);
  Similarity3 T;
  EXPECT_FALSE(umeyama(line, line, true, T));                                     // collinear
  EXPECT_FALSE(umeyama(std::vector<Vec3>(5, Vec3(1, 2, 3)), std::vector<Vec3>(5, Vec3(1, 2, 3)), true, T));  // coincident
  EXPECT_FALSE(umeyama({pts[0], pts[1]}, {pts[0], pts[1]}, true, T));              // too few
  EXPECT_FALSE(umeyama(pts, {pts[0], pts[1]}, true, T));                           // size mismatch
  EXPECT_TRUE(umeyama(pts, pts, true, T));                                         // 3 non-collinear is enough
  EXPECT_NEAR(T.s, 1.0, 1e-12);
}

TEST(Umeyama, ReflectionGuardGivesProperRotation) {
  // dst is a mirror image of src: the best proper rotation must be returned, never a reflection.
  Rng rng(derive_seed(5, 2));
  const auto src = random_points(rng, 30);
  std::vector<Vec3> dst;
  for (const auto& p : src) dst.emplace_back(p.x(), p.y(), -p.z());
  Similarity3 T;
  ASSERT_TRUE(umeyama(src, dst, true, T));
  EXPECT_NEAR(T.R.determinant(), 1.0, 1e-12);
  EXPECT_LT((T.R * T.R.transpose() - Mat3::Identity()).norm(), 1e-12);
  EXPECT_GT(T.s, 0.0);
  // A planar set mirrored within its plane is matched exactly by a rotation (the guard must not
  // destroy exact solutions): points in z = 0 mirrored by z -> -z are unchanged.
  std::vector<Vec3> planar;
  for (const auto& p : src) planar.emplace_back(p.x(), p.y(), 0.0);
  ASSERT_TRUE(umeyama(planar, planar, true, T));
  EXPECT_LT((T.R - Mat3::Identity()).norm(), 1e-9);
}

TEST(Transforms, SimilarityAlgebra) {
  Rng rng(derive_seed(5, 3));
  Similarity3 A, B;
  A.R = random_rotation(rng), A.s = 2.0, A.t = Vec3(1, 2, 3);
  B.R = random_rotation(rng), B.s = 0.5, B.t = Vec3(-1, 0, 4);
  const Vec3 x(0.3, -0.7, 0.2);
  EXPECT_LT(((A * B) * x - A * (B * x)).norm(), 1e-12);
  EXPECT_LT((A.inverse() * (A * x) - x).norm(), 1e-12);
  EXPECT_LT((A.affine() * x - A * x).norm(), 1e-12);
  EXPECT_NEAR(rotation_angle(Eigen::AngleAxisd(0.3, Vec3::UnitZ()).toRotationMatrix()), 0.3, 1e-12);
}

}  // namespace
}  // namespace frdac
