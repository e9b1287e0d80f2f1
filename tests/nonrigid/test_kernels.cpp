// BCPD's dense kernels (src/frdac/nonrigid/bcpd_kernels.hpp) on both kernel paths (core/simd.hpp):
// each against a direct Eigen evaluation, and BCPD on both paths against each other.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "frdac/core/simd.hpp"
#include "frdac/nonrigid/bcpd.hpp"
#include "frdac/nonrigid/bcpd_kernels.hpp"
#include "synthetic.hpp"

using namespace frdac;
using namespace frdac::nonrigid;

namespace {

struct PathGuard {
  simd::Isa saved = simd::active();
  ~PathGuard() { simd::set_active(saved); }
};

// The paths this CPU runs.
std::vector<simd::Isa> paths() {
  std::vector<simd::Isa> p{simd::Isa::Portable};
  if (simd::cpu_best() == simd::Isa::Avx2) p.push_back(simd::Isa::Avx2);
  return p;
}

// Distance in units in the last place between two finite doubles of the same sign.
double ulps(double a, double b) {
  if (a == b) return 0.0;
  std::int64_t ia, ib;
  std::memcpy(&ia, &a, 8);
  std::memcpy(&ib, &b, 8);
  return std::abs(static_cast<double>(ia - ib));
}

}  // namespace

TEST(BcpdKernels, ExpIsWithinTwoUlpAndHandlesTheEdges) {
  PathGuard guard;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-708.0, 709.0);
  std::vector<double> x(20003);
  for (double& v : x) v = u(rng);
  for (int k = 0; k < 2000; ++k) x[static_cast<std::size_t>(k)] = -20.0 * k / 2000.0;  // the Gaussians' range
  for (simd::Isa isa : paths()) {
    ASSERT_TRUE(simd::set_active(isa));
    std::vector<double> y = x;
    kernels::exp_inplace(y.data(), y.size());  // odd length: the tail path too
    double worst = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) worst = std::max(worst, ulps(y[i], std::exp(x[i])));
    EXPECT_LE(worst, 2.0) << simd::to_string(isa);
    std::vector<double> e = {0.0, -1e-300, -750.0, 750.0, std::numeric_limits<double>::quiet_NaN(),
                             -std::numeric_limits<double>::infinity()};
    kernels::exp_inplace(e.data(), e.size());
    EXPECT_EQ(e[0], 1.0);
    EXPECT_EQ(e[1], 1.0);
    EXPECT_EQ(e[2], 0.0);
    EXPECT_EQ(e[3], std::numeric_limits<double>::infinity());
    EXPECT_TRUE(std::isnan(e[4]));
    EXPECT_EQ(e[5], 0.0);
  }
}

TEST(BcpdKernels, GramDiagonalAndFieldEqualTheDirectEvaluation) {
  PathGuard guard;
  std::mt19937_64 rng(8);
  std::normal_distribution<double> n01;
  for (std::size_t M : {1u, 7u, 37u, 803u})
    for (std::size_t K : {1u, 3u, 9u, 70u}) {
      Eigen::MatrixXd Q(M, K);
      for (Eigen::Index i = 0; i < Q.size(); ++i) Q.data()[i] = n01(rng);
      Eigen::VectorXd w(M);
      for (Eigen::Index i = 0; i < w.size(); ++i) w[i] = std::abs(n01(rng));
      const Eigen::MatrixXd Aref = Q.transpose() * w.asDiagonal() * Q;
      Eigen::MatrixXd SPD = Aref + Eigen::MatrixXd::Identity(K, K) * (1.0 + K);
      const Eigen::LLT<Eigen::MatrixXd> llt(SPD);
      const Eigen::MatrixXd L = llt.matrixL();
      const Eigen::VectorXd sref = (Q * llt.solve(Q.transpose())).diagonal();
      for (simd::Isa isa : paths()) {
        ASSERT_TRUE(simd::set_active(isa));
        Eigen::MatrixXd A(K, K);
        kernels::weighted_gram(Q.data(), M, K, w.data(), A.data());
        EXPECT_LE((A - Aref).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + Aref.cwiseAbs().maxCoeff()))
            << simd::to_string(isa) << " M " << M << " K " << K;
        EXPECT_EQ(A, A.transpose());
        Eigen::VectorXd sig(M);
        kernels::inverse_quadratic_diagonal(L.data(), Q.data(), M, K, sig.data());
        EXPECT_LE((sig - sref).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + sref.cwiseAbs().maxCoeff()))
            << simd::to_string(isa) << " M " << M << " K " << K;
      }
    }
  // the field: 1, 5 and 150 nodes (tails and the 4-wide body)
  for (std::size_t L : {1u, 5u, 150u}) {
    std::vector<double> c[6];
    for (auto& v : c) {
      v.resize(L);
      for (double& e : v) e = n01(rng);
    }
    const double q[3] = {0.3, -0.2, 0.5}, k = 0.7;
    double want[3] = {0, 0, 0};
    for (std::size_t l = 0; l < L; ++l) {
      const double d2 = (c[0][l] - q[0]) * (c[0][l] - q[0]) + (c[1][l] - q[1]) * (c[1][l] - q[1]) +
                        (c[2][l] - q[2]) * (c[2][l] - q[2]);
      for (int d = 0; d < 3; ++d) want[d] += std::exp(-k * d2) * c[3 + d][l];
    }
    for (simd::Isa isa : paths()) {
      ASSERT_TRUE(simd::set_active(isa));
      double got[3];
      kernels::gaussian_field(c[0].data(), c[1].data(), c[2].data(), c[3].data(), c[4].data(), c[5].data(), L, q, k,
                              got);
      for (int d = 0; d < 3; ++d) EXPECT_NEAR(got[d], want[d], 1e-13 * (1.0 + L)) << simd::to_string(isa);
    }
  }
}

// BCPD++ with the default accelerations on both paths: the same status and iterations within one,
// and the registered points within 1e-6 of the set's radius (the paths differ by rounding only;
// the convergence test may stop one iteration apart, which moves the points by < the tolerance).
TEST(BcpdKernels, BothKernelPathsAgree) {
  if (simd::cpu_best() != simd::Isa::Avx2) GTEST_SKIP() << "this CPU has only the portable path";
  PathGuard guard;
  std::vector<Vec3> src, nrm;
  frdac::nonrigid::testing::tube(900, 3, src, nrm);
  const Affine3 motion = frdac::nonrigid::testing::rigid_motion(0.08, Vec3(0.3, 1.0, 0.2), Vec3(0.01, -0.005, 0.008));
  std::vector<Vec3> target = frdac::nonrigid::testing::deform(src, nrm);
  for (Vec3& p : target) p = motion * p;
  frdac::nonrigid::testing::add_noise(target, 0.0003, 4);
  BcpdConfig cfg;
  cfg.beta = 1.0;
  cfg.lambda = 2.0;
  BcpdResult r[2];
  for (simd::Isa isa : {simd::Isa::Portable, simd::Isa::Avx2}) {
    ASSERT_TRUE(simd::set_active(isa));
    r[static_cast<int>(isa)] = register_bcpd(src, target, cfg);
    ASSERT_TRUE(r[static_cast<int>(isa)].ok()) << r[static_cast<int>(isa)].reason;
  }
  EXPECT_LE(std::abs(r[0].iterations - r[1].iterations), 1);
  double radius = 0.0, worst = 0.0;
  for (const Vec3& p : src) radius = std::max(radius, p.norm());
  for (std::size_t i = 0; i < src.size(); ++i) worst = std::max(worst, (r[0].deformed[i] - r[1].deformed[i]).norm());
  EXPECT_LE(worst, 1e-6 * radius) << "portable vs avx2, " << r[0].iterations << " / " << r[1].iterations << " iterations";
  EXPECT_GT(worst, 0.0) << "the two runs took the same code";
}
