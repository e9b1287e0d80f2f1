// Sphere-tree tests; the IDs in the test names (docs/proximity.md, "Tests"):
//  D1  build: each triangle in one leaf, bounded depth, spheres contain their subtree, fat anchors;
//  D2  implicit spheres follow a random similarity exactly (1e-12);
//  D3  the mode-I monitor flags every node whose implicit sphere misses a vertex;
//  D4  certified spheres contain their subtree under arbitrary deformation;
//  D11 rebuild trigger: an anisotropic stretch flags nodes, rigid motion and uniform scale none;
//  D12 queries against an updating / rebuilding writer see consistent snapshots;
//  D13 refit groups partition the tree; D14 lazy entries equal the eager refit bit for bit;
//  D15 racing readers complete each entry once; D16 entries being completed are computed
//      privately, never awaited; D17 tiny meshes through the lazy path; D18 the monitor covers
//      nodes inside groups; D19 the rebuild trigger sees a stretch inside a queried group.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cstring>
#include <latch>
#include <random>
#include <thread>

#include "frdac/proximity/capsule_query.hpp"
#include "frdac/proximity/synthetic_meshes.hpp"
#include "test_util.hpp"

using namespace frdac;
using namespace frdac::proximity;
using namespace frdac::proximity::testing;

namespace {

// Collect subtree vertices of every node (small meshes only).
std::vector<std::vector<int>> subtree_vertices(const SphereTopology& t) {
  std::vector<std::vector<int>> sv(t.nodes.size());
  for (int i = static_cast<int>(t.nodes.size()) - 1; i >= 0; --i) {
    const SphereNode& n = t.nodes[i];
    if (n.is_leaf()) {
      for (int k = t.leaf_vert_first[n.leaf]; k < t.leaf_vert_first[n.leaf + 1]; ++k) sv[i].push_back(t.leaf_verts[k]);
    } else {
      sv[i] = sv[i + 1];
      sv[i].insert(sv[i].end(), sv[n.right].begin(), sv[n.right].end());
    }
  }
  return sv;
}

// lam Q p + t for every vertex
std::vector<Vec3> similarity_of(const std::vector<Vec3>& P, const Mat3& Q, double lam, const Vec3& t) {
  std::vector<Vec3> V;
  V.reserve(P.size());
  for (const auto& p : P) V.push_back(lam * (Q * p) + t);
  return V;
}

void expect_contains(const Sphere& s, const std::vector<Vec3>& V, const std::vector<int>& ids, double tol) {
  for (int v : ids) {
    const double d = (V[v] - Vec3(s.c[0], s.c[1], s.c[2])).norm();
    ASSERT_LE(d, s.r + tol);
  }
}

}  // namespace

TEST(SphereTree, D1BuildStructure) {
  for (const auto& mesh : {icosphere(3), icosphere(5), tube(0.012, 0.1, 48, 40), procedural_aorta(20000, 64)}) {
    auto topo = build_sphere_topology(mesh.vertices, mesh.triangles, SphereTreeConfig{});
    const std::size_t m = mesh.triangles.size();
    std::vector<int> seen(m, 0);
    for (std::size_t l = 0; l < topo->num_leaves(); ++l) {
      const int cnt = topo->leaf_first[l + 1] - topo->leaf_first[l];
      EXPECT_GE(cnt, 1);
      EXPECT_LE(cnt, 8);
      for (int i = topo->leaf_first[l]; i < topo->leaf_first[l + 1]; ++i) ++seen[topo->tri_order[i]];
    }
    for (int s : seen) ASSERT_EQ(s, 1);
    EXPECT_LE(topo->max_depth, static_cast<int>(std::ceil(std::log2(double(m) / 8))) + 1);
    std::vector<Sphere> S;
    refit_spheres(*topo, mesh.vertices.data(), SphereMode::Certified, S);
    const auto sv = subtree_vertices(*topo);
    const double tol = 1e-12 * diameter(mesh.vertices);
    for (std::size_t i = 0; i < topo->nodes.size(); ++i) {
      const SphereNode& n = topo->nodes[i];
      expect_contains(S[i], mesh.vertices, sv[i], tol);
      if (!n.is_leaf() && n.anchored()) {
        Sphere imp;
        ASSERT_TRUE(implicit_sphere(n, mesh.vertices.data(), 1.2, 1e-3, imp));
        expect_contains(imp, mesh.vertices, sv[i], tol);
        EXPECT_TRUE(n.anchor[0] != n.anchor[1] && n.anchor[1] != n.anchor[2] && n.anchor[0] != n.anchor[2]);
        const Vec3 a = mesh.vertices[n.anchor[0]], b = mesh.vertices[n.anchor[1]], c = mesh.vertices[n.anchor[2]];
        const double L2 = std::max({(b - a).squaredNorm(), (c - a).squaredNorm(), (c - b).squaredNorm()});
        EXPECT_GE((b - a).cross(c - a).norm(), 0.1 * L2 * (1 - 1e-12));
      }
    }
  }
}

TEST(SphereTree, D2SimilarityInvariance) {
  const auto mesh = icosphere(4);
  auto topo = build_sphere_topology(mesh.vertices, mesh.triangles, SphereTreeConfig{});
  const auto sv = subtree_vertices(*topo);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int it = 0; it < 20; ++it) {
    const double lam = 0.5 + 1.5 * u(rng);
    const Mat3 Q = Eigen::AngleAxisd(6.28 * u(rng), rand_unit(rng)).toRotationMatrix();
    const Vec3 t = 0.1 * rand_unit(rng);
    std::vector<Vec3> V;
    for (const auto& p : mesh.vertices) V.push_back(lam * (Q * p) + t);
    for (std::size_t i = 0; i < topo->nodes.size(); ++i) {
      const SphereNode& n = topo->nodes[i];
      if (n.is_leaf() || !n.anchored()) continue;
      Sphere s0, s1;
      ASSERT_TRUE(implicit_sphere(n, mesh.vertices.data(), 1.2, 1e-3, s0));
      ASSERT_TRUE(implicit_sphere(n, V.data(), 1.2, 1e-3, s1));
      const Vec3 want = lam * (Q * Vec3(s0.c[0], s0.c[1], s0.c[2])) + t;
      EXPECT_NEAR((Vec3(s1.c[0], s1.c[1], s1.c[2]) - want).norm(), 0.0, 1e-12 * (lam * s0.r + 0.1));
      EXPECT_NEAR(s1.r, lam * s0.r, 1e-12 * lam * s0.r);
      expect_contains(s1, V, sv[i], 1e-12);
    }
  }
}

TEST(SphereTree, D3MonitorHasNoFalseNegatives) {
  const auto mesh = tube(0.012, 0.12, 40, 50);
  auto topo = build_sphere_topology(mesh.vertices, mesh.triangles, SphereTreeConfig{});
  const auto sv = subtree_vertices(*topo);
  std::mt19937_64 rng(5);
  std::size_t missing_nodes = 0;  // implicit spheres that miss a vertex: the monitor must flag each
  for (int it = 0; it < 6; ++it) {
    const auto V = deform(mesh.vertices, rng, 0.12, 0.002 * it);
    std::vector<Sphere> C;
    refit_spheres(*topo, V.data(), SphereMode::Certified, C);
    for (std::size_t i = 0; i < topo->nodes.size(); ++i) {
      const SphereNode& n = topo->nodes[i];
      if (n.is_leaf() || !n.anchored()) continue;
      Sphere imp;
      if (!implicit_sphere(n, V.data(), 1.2, 1e-3, imp)) continue;
      bool misses = false;
      for (int v : sv[i]) {
        if ((V[v] - Vec3(imp.c[0], imp.c[1], imp.c[2])).norm() > imp.r) misses = true;
      }
      if (misses) {
        ++missing_nodes;
        EXPECT_GT(C[i].r, imp.r) << "node " << i;  // flagged by r^C > r^I
      }
    }
  }
  EXPECT_GT(missing_nodes, 0u) << "the deformations must break some implicit spheres, or the test checks nothing";
}

TEST(SphereTree, D4CertifiedContainsUnderArbitraryDeformation) {
  for (const auto& mesh : {icosphere(3), tube(0.01, 0.08, 32, 30)}) {
    auto topo = build_sphere_topology(mesh.vertices, mesh.triangles, SphereTreeConfig{});
    const auto sv = subtree_vertices(*topo);
    std::mt19937_64 rng(11);
    const double D = diameter(mesh.vertices);
    for (int it = 0; it < 8; ++it) {
      auto V = deform(mesh.vertices, rng, D, 0.5 * it / 7.0);  // noise up to 50 % of the size
      if (it == 7)
        for (auto& p : V) p = Vec3(p[0], 0.0, 0.0);  // collapse onto a line
      for (SphereMode mode : {SphereMode::Certified, SphereMode::Refit}) {
        std::vector<Sphere> S;
        std::vector<LeafSlab> NS;
        refit_spheres(*topo, V.data(), mode, S, nullptr, nullptr, &NS);
        std::size_t slabbed = 0;
        for (std::size_t i = 0; i < topo->nodes.size(); ++i) {
          expect_contains(S[i], V, sv[i], 1e-12 * D);
          // the node slabs (mode C, inside groups) hold every subtree vertex too
          const LeafSlab& sl = NS[i];
          if (sl.n[0] == 0.0 && sl.n[1] == 0.0 && sl.n[2] == 0.0) continue;
          ++slabbed;
          for (int v : sv[i]) {
            const double h = sl.n[0] * (V[v][0] - S[i].c[0]) + sl.n[1] * (V[v][1] - S[i].c[1]) + sl.n[2] * (V[v][2] - S[i].c[2]);
            ASSERT_GE(h, sl.lo - 1e-12 * D) << "node " << i;
            ASSERT_LE(h, sl.hi + 1e-12 * D) << "node " << i;
          }
        }
        if (mode == SphereMode::Refit) {
          EXPECT_EQ(slabbed, 0u);
        } else if (it < 7) {
          EXPECT_GT(slabbed, 0u) << "mode C nodes inside groups have slabs";
        }
      }
    }
  }
}

TEST(SphereTree, D11RebuildTrigger) {
  const auto mesh = procedural_aorta(20000, 64);
  ProximityModel model(mesh);
  std::mt19937_64 rng(2);
  // rigid motion and uniform scale: no node flagged
  for (int it = 0; it < 3; ++it) {
    const Mat3 Q = Eigen::AngleAxisd(1.0 + it, rand_unit(rng)).toRotationMatrix();
    const UpdateResult r = model.update(similarity_of(mesh.vertices, Q, 0.6 + 0.5 * it, Vec3(0.1, -0.2, 0.3)));
    ASSERT_EQ(r.status, UpdateStatus::Ok);
    EXPECT_LE(r.max_kappa, 1.0 + 1e-9);
    EXPECT_FALSE(r.rebuild_recommended);
  }
  // one-axis 1.5x stretch of a region
  std::vector<Vec3> V = mesh.vertices;
  for (auto& p : V)
    if (p[2] > 0.03) p[1] = 1.5 * p[1];
  UpdateResult r = model.update(V);
  EXPECT_GT(r.max_kappa, 1.2);
  EXPECT_TRUE(r.rebuild_recommended);
  // still exact before the rebuild, and kappa = 1 after it
  CapsuleQuery q;
  const Capsule cap{Vec3(0.03, 0.05, 0.05), Vec3(0.05, 0.04, 0.07), 0.005};
  const double before = q.query(model, cap).d_min;
  const auto bf = brute_force_query(V, mesh.triangles, std::span<const Capsule>(&cap, 1));
  EXPECT_NEAR(before, bf.d_min, 1e-12);
  r = model.rebuild();
  EXPECT_LE(r.max_kappa, 1.0 + 1e-9);
  EXPECT_FALSE(r.rebuild_recommended);
  q.reset();
  EXPECT_NEAR(q.query(model, cap).d_min, bf.d_min, 1e-12);
}

TEST(SphereTree, D12ConcurrentQueriesSeeConsistentSnapshots) {
  const auto mesh = icosphere(4, 0.05);
  ProximityModel model(mesh);
  // Each version v is the sphere scaled by (1 + 0.01 v): a consistent snapshot answers the
  // distance from the centre to a radius-0 capsule exactly as the scaled sphere does.
  std::atomic<bool> stop{false};
  std::atomic<int> bad{0}, done{0};
  std::thread reader([&] {
    CapsuleQuery q;
    const Capsule cap{Vec3(0.2, 0, 0), Vec3(0.2, 0, 0), 0.0};
    while (!stop.load()) {
      const SnapshotGuard g = model.acquire();
      const ProximityResult r = q.query(*g, std::span<const Capsule>(&cap, 1));
      const auto bf = brute_force_query(g->positions, mesh.triangles, std::span<const Capsule>(&cap, 1));
      if (std::abs(r.d_min - bf.d_min) > 1e-12 || r.snapshot_version != g->version) ++bad;
      ++done;
    }
  });
  for (int v = 1; v <= 200; ++v) {
    std::vector<Vec3> V;
    const double s = 1.0 + 0.01 * (v % 7);
    for (const auto& p : mesh.vertices) V.push_back(s * p);
    ASSERT_EQ(model.update(V).status, UpdateStatus::Ok);
    if (v % 50 == 0) model.rebuild();
  }
  while (done.load() < 20) std::this_thread::yield();
  stop = true;
  reader.join();
  EXPECT_EQ(bad.load(), 0);
  EXPECT_GT(done.load(), 0);
}

// Refit groups: structure, and the lazy path (refit_upper + complete_group on demand, carry-over)
// gives exactly the eager refit's spheres, float copies and slabs.
TEST(SphereTree, D13RefitGroupsPartitionTheTree) {
  const auto mesh = procedural_aorta(20000, 64);
  for (int G : {8, 32, 64, 128}) {
    SphereTreeConfig tc;
    tc.group_triangles = G;
    auto topo = build_sphere_topology(mesh.vertices, mesh.triangles, tc);
    const auto sv = subtree_vertices(*topo);
    std::vector<int> leaf_seen(topo->num_leaves(), 0);
    for (std::size_t g = 0; g < topo->groups.size(); ++g) {
      const auto& grp = topo->groups[g];
      int tris = 0;
      for (int l = grp.leaf_begin; l < grp.leaf_end; ++l) {
        ++leaf_seen[l];
        tris += topo->leaf_first[l + 1] - topo->leaf_first[l];
      }
      EXPECT_LE(tris, G);
      for (int i = grp.root; i < grp.node_end; ++i) ASSERT_EQ(topo->node_group[i], static_cast<int>(g));
      // the distinct vertex list is the subtree's vertex set (padding repeats the first entry)
      std::vector<int> want = sv[grp.root];
      std::sort(want.begin(), want.end());
      want.erase(std::unique(want.begin(), want.end()), want.end());
      const int first = topo->group_vert_first[g], end = topo->group_vert_first[g + 1];
      EXPECT_EQ((end - first) % 4, 0);
      EXPECT_EQ(grp.vert_count, static_cast<int>(want.size()));
      std::vector<int> got(topo->group_verts.begin() + first, topo->group_verts.begin() + first + grp.vert_count);
      EXPECT_EQ(got, want);
    }
    for (int s : leaf_seen) ASSERT_EQ(s, 1);
    // upper nodes are internal with more than G triangles below them (so groups are maximal)
    for (int i : topo->upper) {
      EXPECT_LT(topo->node_group[i], 0);
      ASSERT_FALSE(topo->nodes[i].is_leaf());
      const int left = i + 1, right = topo->nodes[i].right;
      const auto count = [&](int root) {
        int c = 0, end = root;
        while (!topo->nodes[end].is_leaf()) end = topo->nodes[end].right;  // rightmost leaf
        int first = root;
        while (!topo->nodes[first].is_leaf()) first = first + 1;           // leftmost leaf
        for (int l = topo->nodes[first].leaf; l <= topo->nodes[end].leaf; ++l) c += topo->leaf_first[l + 1] - topo->leaf_first[l];
        return c;
      };
      EXPECT_GT(count(left) + count(right), G);
    }
  }
  SphereTreeConfig bad;
  bad.group_triangles = 4;
  EXPECT_THROW((void)build_sphere_topology(mesh.vertices, mesh.triangles, bad), std::invalid_argument);
}

TEST(SphereTree, D14LazyEntriesEqualTheEagerRefit) {
  const auto mesh = procedural_aorta(20000, 64);
  std::mt19937_64 rng(7);
  for (int G : {8, 64, 512})  // 8: every leaf is its own group root; 512: the default
  for (SphereMode mode : {SphereMode::Certified, SphereMode::Implicit, SphereMode::Refit}) {
    ModelConfig cfg;
    cfg.mode = mode;
    cfg.tree.group_triangles = G;
    ProximityModel model(mesh, cfg);
    CapsuleQuery q;
    for (int frame = 0; frame < 4; ++frame) {
      const auto V = deform(mesh.vertices, rng, 0.05, 0.002);
      ASSERT_EQ(model.update(V).status, UpdateStatus::Ok);
      const SnapshotGuard g = model.acquire();
      const SphereTopology& t = *g->topology;
      // carried-over entries are complete before any query; the rest are not
      std::size_t carried = 0, lazy = 0;
      for (int j = 0; j < static_cast<int>(t.nodes.size()); ++j) {
        carried += g->entry_state(j) == Snapshot::Entry::Carried;
        lazy += g->lazy(j);
      }
      if (frame > 0) {
        EXPECT_GT(carried, 0u) << "the previous frame's queries used groups";
      } else {
        EXPECT_EQ(carried, 0u) << "nothing was queried before the first update";
      }
      for (int k = 0; k < 20; ++k) {
        const Vec3 c = V[static_cast<std::size_t>(k * 397) % V.size()];
        const Capsule cap{c + Vec3(0.004, 0.003, 0.01), c + Vec3(0.02, 0.0, 0.03), 0.0025};
        const ProximityResult r = q.query(*g, std::span<const Capsule>(&cap, 1));
        const auto bf = brute_force_query(V, mesh.triangles, std::span<const Capsule>(&cap, 1));
        ASSERT_EQ(r.status, QueryStatus::Ok);
        EXPECT_NEAR(r.d_min, bf.d_min, 1e-12);
      }
      std::vector<Sphere> S;
      std::vector<TriBlock8> B;
      std::vector<LeafSlab> L, NS;
      refit_spheres(t, V.data(), mode, S, &B, &L, &NS);
      std::size_t complete = 0;
      for (int i = 0; i < static_cast<int>(t.nodes.size()); ++i) {
        const bool ready = !g->lazy(i) || g->entry_state(i) == Snapshot::Entry::Used ||
                           g->entry_state(i) == Snapshot::Entry::Carried;
        if (!ready) continue;
        complete += g->lazy(i);
        if (!(mode == SphereMode::Implicit && !t.nodes[i].is_leaf() && t.nodes[i].anchored())) {  // else: in the query
          for (int d = 0; d < 3; ++d) ASSERT_EQ(g->spheres[i].c[d], S[i].c[d]) << "node " << i;
          ASSERT_EQ(g->spheres[i].r, S[i].r) << "node " << i;
        }
        if (!t.nodes[i].is_leaf() && mode != SphereMode::Implicit) {
          ASSERT_EQ(std::memcmp(&g->node_slabs[i], &NS[i], sizeof(LeafSlab)), 0) << "node " << i;
        }
        if (g->lazy(i) && t.nodes[i].is_leaf()) {
          const int l = t.nodes[i].leaf;
          ASSERT_EQ(std::memcmp(&g->blocks[l], &B[l], sizeof(TriBlock8)), 0) << "leaf " << l;
          ASSERT_EQ(std::memcmp(&g->slabs[l], &L[l], sizeof(LeafSlab)), 0) << "leaf " << l;
        }
      }
      EXPECT_GT(complete, 0u);
      EXPECT_LT(complete, lazy) << "the queries should have needed only the entries along their paths";
    }
  }
}

TEST(SphereTree, D15ConcurrentReadersCompleteEntriesOnce) {
  const auto mesh = procedural_aorta(20000, 64);
  ModelConfig cfg;
  cfg.carry_over_groups = 0;  // every frame starts with every entry incomplete: the readers race
  ProximityModel model(mesh, cfg);
  std::mt19937_64 rng(9);
  for (int frame = 0; frame < 20; ++frame) {
    const auto V = deform(mesh.vertices, rng, 0.05, 0.002);
    ASSERT_EQ(model.update(V).status, UpdateStatus::Ok);
    std::vector<Capsule> caps;
    for (int k = 0; k < 30; ++k) {
      const Vec3 c = V[static_cast<std::size_t>((k + 7 * frame) * 211) % V.size()];
      caps.push_back({c + Vec3(0.003, 0.004, 0.008), c + Vec3(0.01, 0.02, 0.03), 0.0025});
    }
    std::latch start(2);
    std::vector<double> got[2];
    auto reader = [&](int id) {
      CapsuleQuery q;
      start.arrive_and_wait();
      for (const Capsule& cap : caps) got[id].push_back(q.query(model, cap).d_min);  // same capsules, same groups
    };
    std::thread a(reader, 0), b(reader, 1);
    a.join();
    b.join();
    const SnapshotGuard g = model.acquire();
    for (int j = 0; j < static_cast<int>(g->topology->nodes.size()); ++j)
      ASSERT_NE(g->entry_state(j), Snapshot::Entry::Busy) << "a completion was left half done";
    for (std::size_t k = 0; k < caps.size(); ++k) {
      const auto bf = brute_force_query(V, mesh.triangles, std::span<const Capsule>(&caps[k], 1));
      EXPECT_NEAR(got[0][k], bf.d_min, 1e-12);
      EXPECT_NEAR(got[1][k], bf.d_min, 1e-12);
    }
  }
}

// A reader never waits for another: an entry that is being completed (Busy) is computed privately.
// The shared spheres, slabs and float copies of a whole group are poisoned and marked Busy here,
// so reading them would prune the true closest triangle.
TEST(SphereTree, D16BusyEntriesAreComputedPrivatelyNotAwaited) {
  const auto mesh = procedural_aorta(20000, 64);
  ModelConfig cfg;
  cfg.carry_over_groups = 0;
  ProximityModel model(mesh, cfg);
  std::mt19937_64 rng(13);
  const auto V = deform(mesh.vertices, rng, 0.05, 0.002);
  ASSERT_EQ(model.update(V).status, UpdateStatus::Ok);
  const SnapshotGuard g = model.acquire();
  const SphereTopology& t = *g->topology;
  ASSERT_GT(t.groups.size(), 4u);
  int checked = 0;
  for (std::size_t gi = 1; gi < t.groups.size(); gi += t.groups.size() / 4) {
    const auto& grp = t.groups[gi];
    for (int i = grp.root; i < grp.node_end; ++i) {
      if (!g->lazy(i)) continue;
      g->stamps[i].store(g->stamp_of(0));  // Busy: owned by another (imaginary) reader
      g->spheres[i].r = -1e9;             // lb = +1e9: prunes all
    }
    for (int l = grp.leaf_begin; l < grp.leaf_end; ++l) {
      g->slabs[l] = {{0, 0, 1}, 1e9, 2e9};
      for (auto& row : g->blocks[l].v)
        for (float& x : row) x = 1e9f;
    }
    // a capsule 3 mm off a triangle in the middle of the group
    const int tri = t.tri_order[(t.leaf_first[grp.leaf_begin] + t.leaf_first[grp.leaf_end]) / 2];
    const Tri& tr = mesh.triangles[tri];
    const Vec3 c = (V[tr[0]] + V[tr[1]] + V[tr[2]]) / 3.0;
    const Vec3 nrm = (V[tr[1]] - V[tr[0]]).cross(V[tr[2]] - V[tr[0]]).normalized();
    const Capsule cap{c + 0.003 * nrm, c + 0.003 * nrm + 0.02 * nrm.unitOrthogonal(), 0.001};
    CapsuleQuery q;
    const auto r = q.query(*g, std::span<const Capsule>(&cap, 1));
    const auto bf = brute_force_query(V, mesh.triangles, std::span<const Capsule>(&cap, 1));
    ASSERT_EQ(r.status, QueryStatus::Ok);
    EXPECT_NEAR(r.d_min, bf.d_min, 1e-12);
    // the answer is in the busy group, so the query did go through its private copies
    const auto in_group = std::find(t.tri_order.begin() + t.leaf_first[grp.leaf_begin],
                                    t.tri_order.begin() + t.leaf_first[grp.leaf_end], r.triangle);
    ASSERT_NE(in_group, t.tri_order.begin() + t.leaf_first[grp.leaf_end]) << "the closest triangle must be in group " << gi;
    for (int i = grp.root; i < grp.node_end; ++i) {
      if (!g->lazy(i)) continue;
      ASSERT_EQ(g->entry_state(i), Snapshot::Entry::Busy) << "the query must not touch an entry another reader owns";
      ASSERT_EQ(g->spheres[i].r, -1e9);
    }
    ++checked;
  }
  EXPECT_EQ(checked, 4);
}

// Meshes of a few triangles: the root is a group root, or a leaf that is its own group.
TEST(SphereTree, D17TinyMeshesThroughTheLazyPath) {
  std::mt19937_64 rng(17);
  for (int m : {1, 2, 8, 9, 40}) {
    const auto full = icosphere(1, 0.02);  // 80 triangles
    TriangleMesh mesh;
    mesh.vertices = full.vertices;
    mesh.triangles.assign(full.triangles.begin(), full.triangles.begin() + m);
    ProximityModel model(mesh);
    CapsuleQuery q;
    for (int frame = 0; frame < 3; ++frame) {
      const auto V = deform(mesh.vertices, rng, 0.04, 0.01);
      ASSERT_EQ(model.update(V).status, UpdateStatus::Ok);
      for (int k = 0; k < 20; ++k) {
        const Capsule cap = random_capsule(rng, mesh, 0.04);
        const auto r = q.query(model, cap);
        const auto bf = brute_force_query(V, mesh.triangles, std::span<const Capsule>(&cap, 1));
        ASSERT_EQ(r.status, QueryStatus::Ok);
        EXPECT_NEAR(r.d_min, bf.d_min, 1e-12) << m << " triangles";
      }
    }
  }
}

// The mode-I monitor counts every anchored node, the ones inside groups included (the eager refit
// adds complete_group's counts): a missed vertex anywhere is flagged.
TEST(SphereTree, D18MonitorCoversNodesInsideGroups) {
  const auto mesh = tube(0.012, 0.12, 40, 50);
  ModelConfig cfg;
  cfg.mode = SphereMode::Implicit;
  cfg.monitor_implicit = true;
  ProximityModel model(mesh, cfg);
  const auto topo = model.acquire()->topology;  // no pin held: update() waits for pinned slots
  const SphereTopology& t = *topo;
  const auto sv = subtree_vertices(t);
  std::mt19937_64 rng(21);
  std::size_t inside_missing = 0;
  for (int it = 0; it < 6; ++it) {
    const auto V = deform(mesh.vertices, rng, 0.12, 0.002 * it);
    const UpdateResult r = model.update(V);
    ASSERT_EQ(r.status, UpdateStatus::Ok);
    std::size_t missing = 0, inside = 0;
    for (std::size_t i = 0; i < t.nodes.size(); ++i) {
      const SphereNode& n = t.nodes[i];
      Sphere imp;
      if (n.is_leaf() || !n.anchored() || !implicit_sphere(n, V.data(), 1.2, 1e-3, imp)) continue;
      bool misses = false;
      for (int v : sv[i])
        if ((V[v] - Vec3(imp.c[0], imp.c[1], imp.c[2])).norm() > imp.r) misses = true;
      if (!misses) continue;
      ++missing;
      const int grp = t.node_group[i];
      if (grp >= 0 && t.groups[grp].root != static_cast<int>(i)) ++inside;
    }
    EXPECT_GE(r.flagged, missing) << "every node whose implicit sphere misses a vertex is flagged";
    if (missing > 0) {
      EXPECT_TRUE(r.rebuild_recommended);
    }
    inside_missing += inside;
  }
  EXPECT_GT(inside_missing, 0u) << "the deformations must break implicit spheres inside groups, or this checks nothing";
}

// The rebuild trigger also sees a stretch confined inside one refit group: the update's own
// statistics cover the group roots and the nodes above them (and the groups it carries over);
// queries that complete a group add its inside nodes, and the next update (or update_pose)
// reports them. Rigid motion with queries everywhere recommends nothing.
TEST(SphereTree, D19RebuildTriggerSeesStretchInsideQueriedGroups) {
  const auto mesh = procedural_aorta(20000, 64);
  const auto topo0 = build_sphere_topology(mesh.vertices, mesh.triangles, {});
  const SphereTopology& t = *topo0;
  ASSERT_GT(t.groups.size(), 4u);
  const auto sv = subtree_vertices(t);
  // Find an inside node whose one-axis 2x stretch (about its centroid) the group roots and upper
  // nodes do not see but the eager refit does: the case the per-frame statistics alone miss.
  int node = -1;
  std::vector<Vec3> V;
  for (std::size_t i = 0; i < t.nodes.size() && node < 0; ++i) {
    const int g = t.node_group[i];
    if (g < 0 || t.groups[g].root == static_cast<int>(i) || t.nodes[i].is_leaf() || sv[i].size() > 60) continue;
    V = mesh.vertices;
    Vec3 c = Vec3::Zero();
    for (int v : sv[i]) c += mesh.vertices[v];
    c /= static_cast<double>(sv[i].size());
    for (int v : sv[i]) V[v][1] = c[1] + 2.0 * (V[v][1] - c[1]);
    std::vector<Sphere> S;
    const RefitStats upper = refit_upper(t, V.data(), SphereMode::Certified, S);
    const RefitStats eager = refit_spheres(t, V.data(), SphereMode::Certified, S);
    if (upper.max_kappa <= 1.2 && upper.degenerate == 0 && eager.max_kappa > 1.2) node = static_cast<int>(i);
  }
  ASSERT_GE(node, 0) << "no inside node whose stretch the upper statistics miss: this test would check nothing";
  int leaf_node = node;
  while (!t.nodes[leaf_node].is_leaf()) leaf_node = leaf_node + 1;
  const int tri = t.tri_order[t.leaf_first[t.nodes[leaf_node].leaf]];
  const auto& f = mesh.triangles[tri];
  const Vec3 centroid = (V[f[0]] + V[f[1]] + V[f[2]]) / 3.0;
  const Capsule cap{centroid - Vec3(0, 0, 1e-4), centroid + Vec3(0, 0, 1e-4), 5e-4};
  for (const int carry : {0, 256}) {
    ModelConfig cfg;
    cfg.carry_over_groups = carry;
    ProximityModel model(mesh, cfg);
    UpdateResult r = model.update(V);
    ASSERT_EQ(r.status, UpdateStatus::Ok);
    EXPECT_LE(r.max_kappa, 1.2);
    EXPECT_FALSE(r.rebuild_recommended) << "no query has entered the stretched group yet";
    CapsuleQuery q;
    const auto res = q.query(model, cap);
    const auto bf = brute_force_query(V, mesh.triangles, std::span<const Capsule>(&cap, 1));
    ASSERT_EQ(res.status, QueryStatus::Ok);
    EXPECT_NEAR(res.d_min, bf.d_min, 1e-12);
    EXPECT_EQ(model.acquire()->entry_state(node), Snapshot::Entry::Used) << "the query completed the stretched node";
    r = model.update_pose(Similarity3::identity());  // reports what queries found so far in the published version
    EXPECT_GT(r.queried_max_kappa, 1.2) << "carry " << carry;
    EXPECT_TRUE(r.rebuild_recommended);
    q.reset();  // no warm start: the query descends into the group again
    (void)q.query(model, cap);
    r = model.update(V);  // the next frame, one late
    EXPECT_GT(r.queried_max_kappa, 1.2) << "carry " << carry;
    EXPECT_TRUE(r.rebuild_recommended);
    if (carry > 0) {
      EXPECT_GT(r.max_kappa, 1.2) << "the carried-over group is in the update's own statistics";
    } else {
      EXPECT_LE(r.max_kappa, 1.2);
    }
    r = model.rebuild();
    EXPECT_LE(r.max_kappa, 1.0 + 1e-9);
    EXPECT_FALSE(r.rebuild_recommended);
    q.reset();
    (void)q.query(model, cap);
    r = model.update_pose(Similarity3::identity());
    EXPECT_LE(r.queried_max_kappa, 1.0 + 1e-9) << "after the rebuild the stretched shape is the rest shape";
    EXPECT_FALSE(r.rebuild_recommended);
  }
  // Rigid motion and uniform scale with queries all over the mesh: nothing recommended.
  ProximityModel model(mesh);
  CapsuleQuery q;
  std::mt19937_64 rng(19);
  for (int it = 0; it < 4; ++it) {
    const Mat3 Q = Eigen::AngleAxisd(0.7 + it, rand_unit(rng)).toRotationMatrix();
    const std::vector<Vec3> W = similarity_of(mesh.vertices, Q, 0.7 + 0.3 * it, Vec3(0.05, -0.1, 0.2));
    const UpdateResult r = model.update(W);
    ASSERT_EQ(r.status, UpdateStatus::Ok);
    EXPECT_LE(r.max_kappa, 1.0 + 1e-9);
    EXPECT_LE(r.queried_max_kappa, 1.0 + 1e-9);
    EXPECT_FALSE(r.rebuild_recommended) << it;
    TriangleMesh moved;
    moved.vertices = W;
    moved.triangles = mesh.triangles;
    for (int k = 0; k < 200; ++k) (void)q.query(model, random_capsule(rng, moved, 0.02));
  }
}
