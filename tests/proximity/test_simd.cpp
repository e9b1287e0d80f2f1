// The run-time kernel choice (core/simd.hpp): the portable and the AVX2 path give the same
// certified DIBS answers, and the resolution honours the request and the CPU.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>
#include <string>

#include "frdac/core/simd.hpp"
#include "frdac/proximity/capsule_query.hpp"
#include "frdac/proximity/synthetic_meshes.hpp"
#include "test_util.hpp"

using namespace frdac;
using namespace frdac::proximity;
using namespace frdac::proximity::testing;

namespace {

// Restores the process's path after a test that switches it.
struct PathGuard {
  simd::Isa saved = simd::active();
  ~PathGuard() { simd::set_active(saved); }
};

// Builds the model under the active path (so the refit runs on it), then queries every capsule.
std::vector<ProximityResult> answer(const TriangleMesh& mesh, const std::vector<Vec3>& V, SphereMode mode,
               const std::vector<Capsule>& caps) {
  ModelConfig cfg;
  cfg.mode = mode;
  ProximityModel model(mesh, cfg);
  EXPECT_EQ(model.update(V).status, UpdateStatus::Ok);
  std::vector<ProximityResult> out;
  CapsuleQuery q;
  for (const Capsule& c : caps) out.push_back(q.query(model, c));
  return out;
}

}  // namespace

TEST(Simd, ResolutionHonoursTheRequestAndTheCpu) {
  PathGuard guard;
  EXPECT_FALSE(simd::resolution().empty());
  ASSERT_TRUE(simd::set_active(simd::Isa::Portable));
  EXPECT_EQ(simd::active(), simd::Isa::Portable);
  EXPECT_FALSE(simd::avx2());
  EXPECT_NE(simd::resolution().find("portable"), std::string::npos);
  const bool cpu_has = simd::cpu_best() == simd::Isa::Avx2;
  EXPECT_EQ(simd::set_active(simd::Isa::Avx2), cpu_has);
  EXPECT_EQ(simd::avx2(), cpu_has);  // refused requests leave the path unchanged (portable)
  EXPECT_STREQ(simd::to_string(simd::Isa::Avx2), "avx2");
  EXPECT_STREQ(simd::to_string(simd::Isa::Portable), "portable");
}

// FRDAC_SIMD (the ctest case Proximity.PortableKernelsKeepTheContracts sets "portable") picks the
// path; unset, the path is the best the CPU has (the build's FRDAC_SIMD is "auto" by default).
TEST(Simd, EnvironmentSelectsThePath) {
  const char* env = std::getenv("FRDAC_SIMD");
  const std::string want = env ? env : "";
  if (want == "portable") {
    EXPECT_EQ(simd::active(), simd::Isa::Portable);
  } else if (want.empty() || want == "auto") {
#ifndef FRDAC_TEST_SIMD_CAPPED
    EXPECT_EQ(simd::active(), simd::cpu_best());
#endif
  }
  EXPECT_NE(simd::resolution().find(simd::to_string(simd::active())), std::string::npos) << simd::resolution();
}

// The certified answer (distance, closest triangle, witness) is the exact double kernel's on both
// paths: only the float prefilter and the spheres' rounding differ, and both are conservative.
TEST(Simd, BothPathsGiveTheSameCertifiedAnswers) {
  if (simd::cpu_best() != simd::Isa::Avx2) GTEST_SKIP() << "this CPU has only the portable path";
  PathGuard guard;
  const TriangleMesh mesh = icosphere(4);
  const double D = diameter(mesh.vertices);
  std::mt19937_64 rng(2024);
  const std::vector<Vec3> V = deform(mesh.vertices, rng, D, 0.002);
  std::vector<Capsule> caps;
  for (int i = 0; i < 3000; ++i) caps.push_back(random_capsule(rng, mesh, D));
  for (SphereMode mode : {SphereMode::Certified, SphereMode::Refit}) {
    ASSERT_TRUE(simd::set_active(simd::Isa::Portable));
    const std::vector<ProximityResult> p = answer(mesh, V, mode, caps);
    ASSERT_TRUE(simd::set_active(simd::Isa::Avx2));
    const std::vector<ProximityResult> a = answer(mesh, V, mode, caps);
    ASSERT_EQ(p.size(), a.size());
    for (std::size_t i = 0; i < caps.size(); ++i) {
      const ProximityResult &rp = p[i], &ra = a[i];
      ASSERT_EQ(rp.status, ra.status) << "capsule " << i;
      EXPECT_EQ(rp.d_axis, ra.d_axis) << "capsule " << i;  // bit-identical
      EXPECT_EQ(rp.d_min, ra.d_min) << "capsule " << i;
      if (rp.triangle != ra.triangle) {
        // a tie (shared edge or vertex): the same distance from another triangle, same point
        EXPECT_LE((rp.p_tissue - ra.p_tissue).norm(), 1e-12 * D) << "capsule " << i;
      } else {
        EXPECT_EQ(rp.p_tissue, ra.p_tissue) << "capsule " << i;
      }
    }
  }
}

// The prefilter's lanes on both paths are at most the exact distance plus the query's margin, and
// the switch really changes the kernel (the float AVX2 lanes are not the rounded exact ones).
TEST(Simd, BothPrefiltersAreConservative) {
  PathGuard guard;
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> u(-1, 1);
  const bool both = simd::cpu_best() == simd::Isa::Avx2;
  int lanes_differ = 0;
  for (int it = 0; it < 500; ++it) {
    TriBlock8 blk;
    for (int l = 0; l < 8; ++l)
      for (int r = 0; r < 9; ++r) blk.v[r][l] = static_cast<float>(0.01 * u(rng));
    const float p0[3] = {float(0.03 * u(rng)), float(0.03 * u(rng)), float(0.03 * u(rng))};
    const float p1[3] = {float(p0[0] + 0.03 * u(rng)), float(p0[1] + 0.03 * u(rng)), float(p0[2] + 0.03 * u(rng))};
    float out[2][8];
    for (simd::Isa isa : {simd::Isa::Portable, simd::Isa::Avx2}) {
      if (!simd::set_active(isa)) continue;
      float* o = out[static_cast<int>(isa)];
      segment_triangle_sq_float8(p0, p1, blk, o);
      const Vec3 q0(p0[0], p0[1], p0[2]), q1(p1[0], p1[1], p1[2]);
      for (int l = 0; l < 8; ++l) {
        const Vec3 a(blk.v[0][l], blk.v[1][l], blk.v[2][l]), b(blk.v[3][l], blk.v[4][l], blk.v[5][l]),
            c(blk.v[6][l], blk.v[7][l], blk.v[8][l]);
        const double d = std::sqrt(segment_triangle_sq(q0, q1, a, b, c));
        EXPECT_LE(std::sqrt(double(o[l])), d + 1e-5 * 0.07 + 1e-9) << simd::to_string(isa) << " lane " << l;
      }
    }
    if (both) {
      for (int l = 0; l < 8; ++l) lanes_differ += out[0][l] != out[1][l];
    }
  }
  if (both) {
    EXPECT_GT(lanes_differ, 0) << "set_active did not switch the prefilter kernel";
  }
}
