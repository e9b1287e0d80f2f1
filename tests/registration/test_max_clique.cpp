#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "frdac/core/rng.hpp"
#include "frdac/registration/max_clique.hpp"

using namespace frdac::registration;

namespace {

BitGraph random_graph(std::size_t n, double p, std::uint64_t seed) {
  frdac::Rng rng(seed);
  std::bernoulli_distribution B(p);
  BitGraph g(n);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j)
      if (B(rng)) g.add_edge(i, j);
  return g;
}

// Exhaustive clique enumeration (no bounds): every clique is visited.
void enumerate(const BitGraph& g, std::vector<int>& cur, std::size_t start, std::size_t& best) {
  best = std::max(best, cur.size());
  for (std::size_t v = start; v < g.size(); ++v) {
    bool ok = true;
    for (int u : cur) ok = ok && g.has_edge(static_cast<std::size_t>(u), v);
    if (!ok) continue;
    cur.push_back(static_cast<int>(v));
    enumerate(g, cur, v + 1, best);
    cur.pop_back();
  }
}

std::size_t brute_force(const BitGraph& g) {
  std::vector<int> cur;
  std::size_t best = 0;
  enumerate(g, cur, 0, best);
  return best;
}

bool is_clique(const BitGraph& g, const std::vector<int>& c) {
  for (std::size_t i = 0; i < c.size(); ++i)
    for (std::size_t j = i + 1; j < c.size(); ++j)
      if (!g.has_edge(static_cast<std::size_t>(c[i]), static_cast<std::size_t>(c[j]))) return false;
  return true;
}

}  // namespace

TEST(MaxClique, EqualsBruteForceOnRandomGraphs) {
  int cases = 0;
  for (std::size_t n : {1u, 2u, 5u, 10u, 17u, 25u, 33u, 40u})
    for (double p : {0.1, 0.3, 0.5, 0.7, 0.9})
      for (std::uint64_t seed = 0; seed < 4; ++seed) {
        if (n == 40 && p > 0.8) continue;  // exhaustive enumeration too slow there
        const BitGraph g = random_graph(n, p, 1000 * n + 10 * seed + static_cast<std::uint64_t>(p * 10));
        const CliqueResult r = max_clique(g, {CliqueMode::Exact, 10.0});
        ASSERT_TRUE(r.optimal);
        ASSERT_TRUE(is_clique(g, r.vertices));
        ASSERT_EQ(r.vertices.size(), brute_force(g)) << "n=" << n << " p=" << p << " seed=" << seed;
        ASSERT_LE(static_cast<int>(r.vertices.size()), r.core_bound);
        ++cases;
      }
  EXPECT_GT(cases, 150);
}

TEST(MaxClique, HeuristicIsAValidLowerBound) {
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const BitGraph g = random_graph(30, 0.5, seed);
    const CliqueResult h = max_clique(g, {CliqueMode::Heuristic, 1.0});
    const CliqueResult e = max_clique(g, {CliqueMode::Exact, 10.0});
    EXPECT_TRUE(is_clique(g, h.vertices));
    EXPECT_LE(h.vertices.size(), e.vertices.size());
    EXPECT_EQ(h.heuristic_size, static_cast<int>(h.vertices.size()));
  }
}

TEST(MaxClique, PlantedCliqueInSparseGraphIsFound) {
  frdac::Rng rng(7);
  BitGraph g = random_graph(300, 0.02, 3);
  std::vector<int> planted;
  for (int i = 0; i < 300; i += 11) planted.push_back(i);
  for (std::size_t i = 0; i < planted.size(); ++i)
    for (std::size_t j = i + 1; j < planted.size(); ++j)
      g.add_edge(static_cast<std::size_t>(planted[i]), static_cast<std::size_t>(planted[j]));
  const CliqueResult r = max_clique(g, {CliqueMode::Exact, 10.0});
  EXPECT_TRUE(r.optimal);
  EXPECT_EQ(r.vertices, planted);
}

TEST(MaxClique, CompleteAndEmptyGraphs) {
  BitGraph full(64);
  for (std::size_t i = 0; i < 64; ++i)
    for (std::size_t j = i + 1; j < 64; ++j) full.add_edge(i, j);
  const CliqueResult r = max_clique(full);
  EXPECT_EQ(r.vertices.size(), 64u);
  EXPECT_TRUE(r.optimal);
  EXPECT_EQ(r.heuristic_size, 64);  // the heuristic meets the core bound exactly
  const BitGraph none(10);
  const CliqueResult e = max_clique(none);
  EXPECT_EQ(e.vertices.size(), 1u);
  const BitGraph zero(0);
  EXPECT_TRUE(max_clique(zero).vertices.empty());
}

TEST(MaxClique, CoreNumbersMatchNaivePeeling) {
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    const BitGraph g = random_graph(40, 0.2 + 0.05 * static_cast<double>(seed), seed);
    const auto core = core_numbers(g);
    // naive: for each k, repeatedly remove vertices of degree < k; survivors have core >= k
    for (int k = 0; k <= 40; ++k) {
      std::vector<char> alive(40, 1);
      bool changed = true;
      while (changed) {
        changed = false;
        for (std::size_t v = 0; v < 40; ++v) {
          if (!alive[v]) continue;
          int d = 0;
          for (std::size_t u = 0; u < 40; ++u) d += alive[u] && g.has_edge(v, u);
          if (d < k) alive[v] = 0, changed = true;
        }
      }
      for (std::size_t v = 0; v < 40; ++v) ASSERT_EQ(alive[v] != 0, core[v] >= k) << "v=" << v << " k=" << k;
    }
  }
}

TEST(MaxClique, TimeBudgetReturnsBestSoFar) {
  const BitGraph g = random_graph(400, 0.9, 5);
  const CliqueResult r = max_clique(g, {CliqueMode::Exact, 0.01});
  EXPECT_TRUE(is_clique(g, r.vertices));
  EXPECT_GE(r.vertices.size(), static_cast<std::size_t>(r.heuristic_size));
  EXPECT_TRUE(r.timed_out);
  EXPECT_FALSE(r.optimal);
}
