#include "frdac/registration/max_clique.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <numeric>

#include "frdac/core/simd.hpp"

namespace frdac::registration {

void BitGraph::resize(std::size_t n) {
  n_ = n;
  words_ = (n + 63) / 64;
  rows_.assign(n_ * words_, 0);
}

void BitGraph::add_edge(std::size_t a, std::size_t b) {
  if (a == b || a >= n_ || b >= n_) return;
  rows_[a * words_ + (b >> 6)] |= std::uint64_t{1} << (b & 63);
  rows_[b * words_ + (a >> 6)] |= std::uint64_t{1} << (a & 63);
}

void BitGraph::mirror_upper() {
  for (std::size_t a = 0; a < n_; ++a)
    for (std::size_t w = a / 64; w < words_; ++w) {
      std::uint64_t bits = rows_[a * words_ + w];
      if (w == a / 64) bits &= ~((std::uint64_t{2} << (a & 63)) - 1);  // columns > a only
      while (bits) {
        const std::size_t b = w * 64 + static_cast<std::size_t>(std::countr_zero(bits));
        bits &= bits - 1;
        rows_[b * words_ + (a >> 6)] |= std::uint64_t{1} << (a & 63);
      }
    }
}

namespace {
// The bit count of a row, with the POPCNT instruction when the CPU has it (every x86-64-v3 CPU
// does; a baseline build otherwise calls libgcc's bit-twiddling popcount).
[[gnu::always_inline]] inline std::size_t count_bits_body(const std::uint64_t* r, std::size_t words) {
  std::size_t d = 0;
  for (std::size_t w = 0; w < words; ++w) d += static_cast<std::size_t>(std::popcount(r[w]));
  return d;
}
std::size_t count_bits_portable(const std::uint64_t* r, std::size_t words) { return count_bits_body(r, words); }
#if FRDAC_SIMD_X86
[[gnu::target("popcnt")]] std::size_t count_bits_popcnt(const std::uint64_t* r, std::size_t words) {
  return count_bits_body(r, words);
}
#endif
}  // namespace

std::size_t BitGraph::degree(std::size_t a) const {
#if FRDAC_SIMD_X86
  if (simd::avx2()) return count_bits_popcnt(row(a), words_);
#endif
  return count_bits_portable(row(a), words_);
}

std::size_t BitGraph::num_edges() const {
  std::size_t e = 0;
  for (std::size_t a = 0; a < n_; ++a) e += degree(a);
  return e / 2;
}

std::vector<int> core_numbers(const BitGraph& g) {
  const std::size_t n = g.size();
  std::vector<int> deg(n), core(n, 0);
  int maxd = 0;
  for (std::size_t v = 0; v < n; ++v) {
    deg[v] = static_cast<int>(g.degree(v));
    maxd = std::max(maxd, deg[v]);
  }
  // Bucket sort by degree (Batagelj–Zaversnik).
  std::vector<int> bin(static_cast<std::size_t>(maxd) + 2, 0), pos(n), vert(n);
  for (std::size_t v = 0; v < n; ++v) ++bin[static_cast<std::size_t>(deg[v])];
  int start = 0;
  for (int d = 0; d <= maxd; ++d) {
    const int c = bin[static_cast<std::size_t>(d)];
    bin[static_cast<std::size_t>(d)] = start;
    start += c;
  }
  for (std::size_t v = 0; v < n; ++v) {
    pos[v] = bin[static_cast<std::size_t>(deg[v])];
    vert[static_cast<std::size_t>(pos[v])] = static_cast<int>(v);
    ++bin[static_cast<std::size_t>(deg[v])];
  }
  for (int d = maxd; d > 0; --d) bin[static_cast<std::size_t>(d)] = bin[static_cast<std::size_t>(d) - 1];
  if (maxd >= 0 && !bin.empty()) bin[0] = 0;
  std::vector<char> removed(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const int v = vert[i];
    const auto uv = static_cast<std::size_t>(v);
    core[uv] = deg[uv];
    removed[uv] = 1;
    g.for_each_neighbour(uv, [&](std::size_t u) {
      if (removed[u] || deg[u] <= deg[uv]) return;
      const int du = deg[u];
      const int pu = pos[u];
      const int pw = bin[static_cast<std::size_t>(du)];
      const int wv = vert[static_cast<std::size_t>(pw)];
      if (static_cast<std::size_t>(wv) != u) {
        pos[u] = pw;
        vert[static_cast<std::size_t>(pu)] = wv;
        pos[static_cast<std::size_t>(wv)] = pu;
        vert[static_cast<std::size_t>(pw)] = static_cast<int>(u);
      }
      ++bin[static_cast<std::size_t>(du)];
      --deg[u];
    });
  }
  return core;
}

namespace {

using Clock = std::chrono::steady_clock;

// Branch and bound on a renumbered, pruned subgraph (bitset rows over m vertices).
struct Search {
  std::size_t m = 0, words = 0;
  std::vector<std::uint64_t> adj;  // m * words
  std::vector<int> best, cur;
  std::size_t nodes = 0;
  bool timed_out = false;
  Clock::time_point deadline;
  std::vector<std::vector<std::uint64_t>> pool;  // candidate sets per depth
  std::vector<std::vector<int>> order_pool, colour_pool;

  const std::uint64_t* row(std::size_t v) const { return adj.data() + v * words; }

  void expand(std::size_t depth, const std::vector<std::uint64_t>& P) {
    if (timed_out) return;
    if ((++nodes & 1023u) == 0 && Clock::now() > deadline) {
      timed_out = true;
      return;
    }
    if (order_pool.size() <= depth) {
      order_pool.resize(depth + 1);
      colour_pool.resize(depth + 1);
      pool.resize(depth + 2);
    }
    auto& order = order_pool[depth];
    auto& colour = colour_pool[depth];
    order.clear();
    colour.clear();
    // Greedy sequential colouring on bitsets; only vertices whose colour can lift |C| past |best|
    // are recorded as branch candidates.
    const int kmin = static_cast<int>(best.size()) - static_cast<int>(cur.size()) + 1;
    std::vector<std::uint64_t>& Q = pool[depth + 1];
    Q = P;
    int k = 0;
    std::vector<std::uint64_t> Qk(words);
    bool any = true;
    while (any) {
      ++k;
      Qk = Q;
      any = false;
      for (std::size_t w = 0; w < words; ++w) {
        while (Qk[w]) {
          const std::size_t v = w * 64 + static_cast<std::size_t>(std::countr_zero(Qk[w]));
          Qk[w] &= Qk[w] - 1;
          Q[v >> 6] &= ~(std::uint64_t{1} << (v & 63));
          const auto* r = row(v);
          for (std::size_t x = w; x < words; ++x) Qk[x] &= ~r[x];
          if (k >= kmin) {
            order.push_back(static_cast<int>(v));
            colour.push_back(k);
          }
        }
      }
      for (std::size_t w = 0; w < words; ++w)
        if (Q[w]) {
          any = true;
          break;
        }
    }
    std::vector<std::uint64_t> Pl = P;
    std::vector<std::uint64_t> newP(words);
    for (std::size_t i = order.size(); i-- > 0;) {
      if (static_cast<int>(cur.size()) + colour_pool[depth][i] <= static_cast<int>(best.size())) return;
      const auto v = static_cast<std::size_t>(order_pool[depth][i]);
      cur.push_back(static_cast<int>(v));
      const auto* r = row(v);
      bool empty = true;
      for (std::size_t w = 0; w < words; ++w) {
        newP[w] = Pl[w] & r[w];
        if (newP[w]) empty = false;
      }
      if (empty) {
        if (cur.size() > best.size()) best = cur;
      } else {
        expand(depth + 1, newP);
      }
      cur.pop_back();
      if (timed_out) return;
      Pl[v >> 6] &= ~(std::uint64_t{1} << (v & 63));
    }
  }
};

}  // namespace

CliqueResult max_clique(const BitGraph& g, const CliqueConfig& config) {
  return g.size() == 0 ? max_clique(g, config, {}) : max_clique(g, config, core_numbers(g));
}

CliqueResult max_clique(const BitGraph& g, const CliqueConfig& config, const std::vector<int>& core) {
  CliqueResult res;
  const std::size_t n = g.size();
  if (n == 0) {
    res.optimal = true;
    return res;
  }
  const auto t0 = Clock::now();
  if (core.size() != n) return max_clique(g, config);
  const int kmax = *std::max_element(core.begin(), core.end());
  res.core_bound = kmax + 1;
  if (static_cast<std::size_t>(res.core_bound) <= config.must_exceed) return res;

  // --- heuristic (greedy by core number from each start vertex, highest core first) ---
  std::vector<int> by_core(n);
  std::iota(by_core.begin(), by_core.end(), 0);
  std::stable_sort(by_core.begin(), by_core.end(), [&](int a, int b) {
    return core[static_cast<std::size_t>(a)] > core[static_cast<std::size_t>(b)];
  });
  std::vector<int> best{by_core[0]};
  std::vector<int> cand, next, clique;
  for (int v : by_core) {
    const auto uv = static_cast<std::size_t>(v);
    if (core[uv] + 1 <= static_cast<int>(best.size())) break;  // sorted: no later start can win
    cand.clear();
    g.for_each_neighbour(uv, [&](std::size_t u) {
      if (core[u] + 1 > static_cast<int>(best.size())) cand.push_back(static_cast<int>(u));
    });
    std::stable_sort(cand.begin(), cand.end(), [&](int a, int b) {
      return core[static_cast<std::size_t>(a)] > core[static_cast<std::size_t>(b)];
    });
    clique.assign(1, v);
    while (!cand.empty()) {
      const int u = cand.front();
      clique.push_back(u);
      next.clear();
      for (std::size_t i = 1; i < cand.size(); ++i)
        if (g.has_edge(static_cast<std::size_t>(u), static_cast<std::size_t>(cand[i]))) next.push_back(cand[i]);
      cand.swap(next);
      if (clique.size() + cand.size() <= best.size()) break;
    }
    if (clique.size() > best.size()) best = clique;
    if (static_cast<int>(best.size()) >= res.core_bound) break;
  }
  res.heuristic_size = static_cast<int>(best.size());
  if (static_cast<int>(best.size()) >= res.core_bound || config.mode == CliqueMode::Heuristic) {
    res.optimal = static_cast<int>(best.size()) >= res.core_bound;
    std::sort(best.begin(), best.end());
    res.vertices = best;
    return res;
  }

  // --- exact: prune by core bound, renumber in degeneracy order, branch and bound ---
  std::vector<int> keepv;
  for (int v : by_core)
    if (core[static_cast<std::size_t>(v)] + 1 > static_cast<int>(best.size())) keepv.push_back(v);
  // Lowest core last in the order list => colouring walks high-core vertices first.
  std::stable_sort(keepv.begin(), keepv.end(), [&](int a, int b) {
    const auto ua = static_cast<std::size_t>(a), ub = static_cast<std::size_t>(b);
    if (core[ua] != core[ub]) return core[ua] > core[ub];
    return g.degree(ua) > g.degree(ub);
  });
  Search s;
  s.m = keepv.size();
  s.words = (s.m + 63) / 64;
  s.adj.assign(s.m * s.words, 0);
  for (std::size_t i = 0; i < s.m; ++i)
    for (std::size_t j = i + 1; j < s.m; ++j)
      if (g.has_edge(static_cast<std::size_t>(keepv[i]), static_cast<std::size_t>(keepv[j]))) {
        s.adj[i * s.words + (j >> 6)] |= std::uint64_t{1} << (j & 63);
        s.adj[j * s.words + (i >> 6)] |= std::uint64_t{1} << (i & 63);
      }
  // Incumbent in the new numbering is only needed by size; store the original clique separately.
  const std::vector<int> heuristic_best = best;
  s.best.assign(best.size(), -1);  // size-only sentinel
  s.deadline = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config.time_budget_s));
  std::vector<std::uint64_t> P(s.words, 0);
  for (std::size_t i = 0; i < s.m; ++i) P[i >> 6] |= std::uint64_t{1} << (i & 63);
  if (s.m > 0) s.expand(0, P);
  res.nodes = s.nodes;
  res.timed_out = s.timed_out;
  res.optimal = !s.timed_out;
  if (!s.best.empty() && s.best[0] >= 0 && s.best.size() > heuristic_best.size()) {
    res.vertices.clear();
    for (int v : s.best) res.vertices.push_back(keepv[static_cast<std::size_t>(v)]);
  } else {
    res.vertices = heuristic_best;
  }
  std::sort(res.vertices.begin(), res.vertices.end());
  return res;
}

}  // namespace frdac::registration
