// Query tests; the IDs in the test names (docs/proximity.md, "Tests"):
//  D5 query == brute force on >= 1e4 random capsules per mesh, with the witness contract;
//  D6 the same after deformations, in each mode; D7 cut-off; D8 warm start == cold start.
#include <gtest/gtest.h>

#include <filesystem>

#include "frdac/proximity/capsule_query.hpp"
#include "frdac/proximity/synthetic_meshes.hpp"
#include "test_util.hpp"
#ifdef FRDAC_HAVE_PHANTOM
#include "frdac/phantom/phantom.hpp"
#endif

using namespace frdac;
using namespace frdac::proximity;
using namespace frdac::proximity::testing;

namespace {

// Independent reference: every triangle, pruned only by its own exact bounding sphere.
struct Reference {
  const std::vector<Vec3>& V;
  const std::vector<Tri>& T;
  std::vector<Vec4> sph;  // centre, radius
  Reference(const std::vector<Vec3>& v, const std::vector<Tri>& t) : V(v), T(t) {
    for (const Tri& tr : T) {
      const Vec3 c = (V[tr[0]] + V[tr[1]] + V[tr[2]]) / 3.0;
      double r = 0;
      for (int k = 0; k < 3; ++k) r = std::max(r, (V[tr[k]] - c).norm());
      sph.emplace_back(c[0], c[1], c[2], r * (1 + 1e-12) + 1e-15);
    }
  }
  double axis_distance(const Capsule& c) const {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < T.size(); ++i) {
      const Vec3 ctr = sph[i].head<3>();
      const double t = closest_t(c, ctr);
      if ((c.p0 + t * (c.p1 - c.p0) - ctr).norm() - sph[i][3] >= best) continue;
      best = std::min(best, std::sqrt(segment_triangle_sq(c.p0, c.p1, V[T[i][0]], V[T[i][1]], V[T[i][2]])));
    }
    return best;
  }
  static double closest_t(const Capsule& c, const Vec3& p) {
    const Vec3 u = c.p1 - c.p0;
    const double uu = u.squaredNorm();
    return uu > 0 ? std::clamp((p - c.p0).dot(u) / uu, 0.0, 1.0) : 0.0;
  }
};

void check_witness(const ProximityResult& r, const Capsule& c, const std::vector<Vec3>& V,
                   const std::vector<Tri>& T, double tol) {
  ASSERT_EQ(r.status, QueryStatus::Ok);
  ASSERT_GE(r.triangle, 0);
  const Vec3 on_axis = c.p0 + r.segment_param * (c.p1 - c.p0);
  EXPECT_NEAR((on_axis - r.p_axis).norm(), 0.0, tol);
  EXPECT_GE(r.segment_param, 0.0);
  EXPECT_LE(r.segment_param, 1.0);
  EXPECT_GE(r.barycentric.minCoeff(), -1e-9);
  EXPECT_NEAR(r.barycentric.sum(), 1.0, 1e-9);
  const Tri& t = T[r.triangle];
  const Vec3 q = r.barycentric[0] * V[t[0]] + r.barycentric[1] * V[t[1]] + r.barycentric[2] * V[t[2]];
  EXPECT_NEAR((q - r.p_tissue).norm(), 0.0, tol);
  EXPECT_NEAR((r.p_axis - r.p_tissue).norm(), r.d_axis, tol);
  EXPECT_NEAR(r.d_min, r.d_axis - c.radius, tol);
  EXPECT_NEAR(r.direction.norm(), 1.0, 1e-9);
  EXPECT_NEAR((r.p_tool - (r.p_axis + c.radius * r.direction)).norm(), 0.0, tol);
  EXPECT_TRUE(std::isfinite(r.d_min));
}

// Runs n capsules on the mesh in its current pose for all three modes, plus the deformed pose.
void run_mesh(const TriangleMesh& mesh, int n, std::uint64_t seed) {
  const double D = diameter(mesh.vertices);
  const double tol = 1e-9 * D;
  std::mt19937_64 rng(seed);
  for (int state = 0; state < 2; ++state) {
    std::vector<Vec3> V = mesh.vertices;
    std::vector<Vec3> Vi = mesh.vertices;  // pose for mode I (within the stretch bound)
    if (state == 1) {
      V = deform(mesh.vertices, rng, D, 0.002);
      // mode I: smooth field shrunk until the monitor reports no violated implicit sphere
      double k = 1.0;
      for (int it = 0; it < 12; ++it) {
        std::mt19937_64 r2(seed + 99);
        Vi = deform(mesh.vertices, r2, D * k, 0.0);
        ModelConfig cfg;
        cfg.mode = SphereMode::Implicit;
        cfg.monitor_implicit = true;
        ProximityModel probe(mesh, cfg);
        if (probe.update(Vi).flagged == 0) break;
        k *= 0.5;
      }
    }
    for (SphereMode mode : {SphereMode::Certified, SphereMode::Refit, SphereMode::Implicit}) {
      const std::vector<Vec3>& P = mode == SphereMode::Implicit ? Vi : V;
      Reference ref(P, mesh.triangles);
      ModelConfig cfg;
      cfg.mode = mode;
      ProximityModel model(mesh, cfg);
      ASSERT_EQ(model.update(P).status, UpdateStatus::Ok);
      CapsuleQuery warm, cold;
      std::mt19937_64 rc(seed * 7 + state);
      const int count = mode == SphereMode::Certified ? n : n / 4;
      for (int i = 0; i < count; ++i) {
        const Capsule c = random_capsule(rc, mesh, D);
        const ProximityResult r = warm.query(model, c);
        const double want = ref.axis_distance(c);
        ASSERT_NEAR(r.d_axis, want, tol) << "mode " << int(mode) << " state " << state << " i " << i;
        check_witness(r, c, P, mesh.triangles, tol);
        if (i % 10 == 0) {  // D8 warm start vs cold
          QueryOptions no_warm;
          no_warm.warm_start = false;
          const ProximityResult r2 = cold.query(model, c, no_warm);
          EXPECT_EQ(r2.d_axis, r.d_axis);
        }
        if (i % 10 == 5) {  // D7 cut-off
          QueryOptions cut;
          cut.max_clearance = (want - c.radius) * (i % 20 < 10 ? 0.9 : 1.1) + 1e-6 * (i % 20 < 10 ? -1 : 1);
          const ProximityResult r3 = cold.query(model, c, cut);
          if (want - c.radius >= cut.max_clearance) {
            EXPECT_EQ(r3.status, QueryStatus::NoneInRange);
            EXPECT_TRUE(r3.flags & kNoneInRange);
          } else {
            ASSERT_EQ(r3.status, QueryStatus::Ok);
            EXPECT_NEAR(r3.d_axis, want, tol);
          }
        }
      }
    }
  }
}

}  // namespace

TEST(Query, D5D6Icosphere1k) { run_mesh(icosphere(3), 10000, 1); }
TEST(Query, D5D6Icosphere20k) { run_mesh(icosphere(5), 10000, 2); }
TEST(Query, D5D6Tube) { run_mesh(tube(0.012, 0.12, 48, 60), 10000, 3); }
TEST(Query, D5D6ProceduralAorta) { run_mesh(procedural_aorta(12000, 48), 10000, 4); }

TEST(Query, D5D6Phantom) {
#ifdef FRDAC_HAVE_PHANTOM
  phantom::PhantomConfig pc;
  pc.triangles = 12000;
  TriangleMesh m;
  ASSERT_NO_THROW(m = phantom::generate_phantom(pc)) << "the phantom stage must generate a 12,000-triangle mesh";
  run_mesh(m, 10000, 5);
#else
  GTEST_SKIP() << "frdac::phantom not built";
#endif
}

TEST(Query, D5D6CtAorta) {
  const std::string path = std::string(FRDAC_SHARED_DATA_DIR) + "/aorta-ct.stl";
  TriangleMesh m;
  if (!std::filesystem::exists(path) || !read_stl(path, 1e-3, m)) GTEST_SKIP() << "no " << path;
  run_mesh(m, 10000, 6);
}

TEST(Query, MultiSegmentSharesBest) {
  const auto mesh = icosphere(4, 0.05);
  ProximityModel model(mesh);
  CapsuleQuery q;
  std::mt19937_64 rng(8);
  for (int i = 0; i < 500; ++i) {
    const Capsule shaft = random_capsule(rng, mesh, 0.1);
    Capsule tip = random_capsule(rng, mesh, 0.1);
    tip.radius = 0.5 * shaft.radius;
    const Capsule both[2] = {shaft, tip};
    const ProximityResult r = q.query(model, std::span<const Capsule>(both, 2));
    const auto b0 = brute_force_query(mesh.vertices, mesh.triangles, std::span<const Capsule>(&shaft, 1));
    const auto b1 = brute_force_query(mesh.vertices, mesh.triangles, std::span<const Capsule>(&tip, 1));
    ASSERT_NEAR(r.d_min, std::min(b0.d_min, b1.d_min), 1e-12);
    EXPECT_EQ(r.segment, b0.d_min <= b1.d_min ? 0 : 1);
  }
}

// update_pose: a posed snapshot (mesh = s R base + t) answers exactly like a model refitted on the
// transformed vertices, and like the independent reference; the pose survives a rebuild and is
// reset by update(); invalid poses are rejected with the previous snapshot kept.
namespace {
Similarity3 random_similarity(std::mt19937_64& r, double D) {
  std::uniform_real_distribution<double> u(-1, 1);
  Similarity3 T;
  T.s = 1.0 + 0.2 * u(r);
  T.R = Eigen::AngleAxisd(3.0 * u(r), rand_unit(r)).toRotationMatrix();
  T.t = Vec3(u(r), u(r), u(r)) * D;
  return T;
}
std::vector<Vec3> moved_by(const Similarity3& T, const std::vector<Vec3>& V) {
  std::vector<Vec3> out;
  for (const Vec3& v : V) out.push_back(T * v);
  return out;
}
}  // namespace

TEST(Query, PosedSnapshotEqualsRefitOnTransformedMesh) {
  const TriangleMesh mesh = procedural_aorta(12000, 48);
  const double D = diameter(mesh.vertices);
  std::mt19937_64 rng(17);
  ProximityModel posed(mesh);
  for (int frame = 0; frame < 5; ++frame) {
    const Similarity3 T = random_similarity(rng, D);
    const auto up = posed.update_pose(T);
    ASSERT_EQ(up.status, UpdateStatus::Ok) << up.reason;
    TriangleMesh moved = mesh;
    moved.vertices = moved_by(T, mesh.vertices);
    ProximityModel refit(moved);
    Reference ref(moved.vertices, moved.triangles);
    const double Dm = D * T.s, tol = 1e-9 * Dm;
    CapsuleQuery qa, qb;
    for (int i = 0; i < 2000; ++i) {
      const Capsule c = random_capsule(rng, moved, Dm);
      const ProximityResult a = qa.query(posed, c);
      const ProximityResult b = qb.query(refit, c);
      ASSERT_EQ(a.status, b.status);
      ASSERT_NEAR(a.d_axis, ref.axis_distance(c), tol) << "frame " << frame << " i " << i;
      ASSERT_NEAR(a.d_axis, b.d_axis, tol);
      check_witness(a, c, moved.vertices, moved.triangles, tol);
      if (i % 50 == 0) {  // cut-off in the current frame's units
        QueryOptions cut;
        cut.max_clearance = a.d_min * 0.5 - 1e-6;
        const ProximityResult r3 = qa.query(posed, c, cut);
        if (a.d_min >= cut.max_clearance) {
          EXPECT_EQ(r3.status, QueryStatus::NoneInRange);
        } else {
          EXPECT_NEAR(r3.d_axis, a.d_axis, tol);
        }
      }
    }
  }
}

// update(base, pose): new base positions and their pose in one publish answer like a model built on
// pose(base); an invalid pose is rejected before anything is copied.
TEST(Query, UpdateWithPoseIsOnePublishOfPoseOfBase) {
  const TriangleMesh mesh = procedural_aorta(4000, 32);
  const double D = diameter(mesh.vertices);
  std::mt19937_64 rng(23);
  ProximityModel model(mesh);
  std::vector<Vec3> base = mesh.vertices;
  std::normal_distribution<double> n(0.0, 0.002 * D);
  for (auto& v : base) v += Vec3(n(rng), n(rng), n(rng));  // a deformed base (as after an affine frame)
  const Similarity3 T = random_similarity(rng, D);
  const std::uint64_t v0 = model.version();
  const auto up = model.update(base, T);
  ASSERT_EQ(up.status, UpdateStatus::Ok) << up.reason;
  EXPECT_EQ(up.version, v0 + 1) << "exactly one publish";
  const auto moved = moved_by(T, base);
  CapsuleQuery q;
  for (int i = 0; i < 200; ++i) {
    TriangleMesh mm = mesh;
    mm.vertices = moved;
    const Capsule c = random_capsule(rng, mm, D * T.s);
    EXPECT_NEAR(q.query(model, c).d_axis, brute_force_query(moved, mesh.triangles, {&c, 1}).d_axis, 1e-9 * D * T.s);
  }
  Similarity3 bad = T;
  bad.s = -1.0;
  EXPECT_EQ(model.update(base, bad).status, UpdateStatus::InvalidPose);
  EXPECT_EQ(model.version(), up.version);
}

TEST(Query, PoseLifecycleAndValidation) {
  const TriangleMesh mesh = procedural_aorta(4000, 32);
  const double D = diameter(mesh.vertices);
  std::mt19937_64 rng(5);
  ProximityModel model(mesh);
  const Capsule c{mesh.vertices[10] + Vec3(0, 0, 0.3 * D), mesh.vertices[10] + Vec3(0.1 * D, 0, 0.3 * D), 0.01 * D};
  CapsuleQuery q;
  const Similarity3 T = random_similarity(rng, D);
  ASSERT_EQ(model.update_pose(T).status, UpdateStatus::Ok);
  const double want = brute_force_query(moved_by(T, mesh.vertices), mesh.triangles, {&c, 1}).d_axis;
  EXPECT_NEAR(q.query(model, c).d_axis, want, 1e-9 * D);
  // Invalid poses: rejected, previous snapshot (and its answer) kept.
  const std::uint64_t v = model.version();
  Similarity3 bad = T;
  bad.s = 0.0;
  EXPECT_EQ(model.update_pose(bad).status, UpdateStatus::InvalidPose);
  bad = T;
  bad.R(0, 0) += 0.01;
  EXPECT_EQ(model.update_pose(bad).status, UpdateStatus::InvalidPose);
  bad = T;
  bad.R = -T.R;  // det -1: a reflection
  EXPECT_EQ(model.update_pose(bad).status, UpdateStatus::InvalidPose);
  bad = T;
  bad.t[1] = std::nan("");
  EXPECT_EQ(model.update_pose(bad).status, UpdateStatus::InvalidPose);
  EXPECT_EQ(model.version(), v);
  EXPECT_NEAR(q.query(model, c).d_axis, want, 1e-9 * D);
  // A rebuild keeps the pose.
  ASSERT_EQ(model.rebuild().status, UpdateStatus::Ok);
  EXPECT_NEAR(q.query(model, c).d_axis, want, 1e-9 * D);
  // update() replaces the base and resets the pose; a later pose applies to the new base (this also
  // exercises the second buffer catching up with a new base geometry).
  std::vector<Vec3> V2 = deform(mesh.vertices, rng, D, 0.01);
  ASSERT_EQ(model.update(V2).status, UpdateStatus::Ok);
  EXPECT_NEAR(q.query(model, c).d_axis, brute_force_query(V2, mesh.triangles, {&c, 1}).d_axis, 1e-9 * D);
  for (int k = 0; k < 3; ++k) {
    const Similarity3 T2 = random_similarity(rng, D);
    ASSERT_EQ(model.update_pose(T2).status, UpdateStatus::Ok);
    EXPECT_NEAR(q.query(model, c).d_axis, brute_force_query(moved_by(T2, V2), mesh.triangles, {&c, 1}).d_axis,
                1e-9 * D) << k;
  }
  // A rejected update() poisons neither buffer.
  std::vector<Vec3> nan = V2;
  nan[3][0] = std::nan("");
  EXPECT_EQ(model.update(nan).status, UpdateStatus::NonFiniteVertex);
  const Similarity3 T3 = random_similarity(rng, D);
  ASSERT_EQ(model.update_pose(T3).status, UpdateStatus::Ok);
  EXPECT_NEAR(q.query(model, c).d_axis, brute_force_query(moved_by(T3, V2), mesh.triangles, {&c, 1}).d_axis, 1e-9 * D);
}
