#pragma once
/// @file max_clique.hpp
/// Maximum clique on an undirected graph stored as bitset rows (written from the PMC paper of
/// Rossi et al., SIAM J. Sci. Comput. 2015, and the Tomita / San Segundo colour-bound literature;
/// no code copied).
///
/// Algorithm (exact mode):
///  1. Core numbers by Batagelj–Zaversnik bucket peeling, O(V + E). omega <= k_max + 1.
///  2. Heuristic lower bound: from each vertex in decreasing core order, a greedy walk that always
///     takes the candidate with the highest core number (PMC's "kcore" heuristic). If it reaches
///     k_max + 1 the search stops (the bound is met).
///  3. Vertices whose core number + 1 cannot beat the incumbent are pruned; the rest are renumbered
///     in degeneracy order and searched by branch and bound on bitsets: greedy colouring of the
///     candidate set gives an upper bound per vertex, branch on the highest colour first, prune when
///     |C| + colour <= |best| (BBMC-style).
///  4. A time budget is checked every 1024 search nodes (finer than PMC's per-root check). On
///     timeout the best clique found so far is returned with `optimal = false`.
/// Heuristic mode runs steps 1–2 only. Deterministic.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace frdac::registration {

/// Undirected simple graph with bitset adjacency rows (n <= ~10^4; memory n^2/8 bytes).
class BitGraph {
 public:
  explicit BitGraph(std::size_t n = 0) { resize(n); }
  void resize(std::size_t n);
  void add_edge(std::size_t a, std::size_t b);
  /// Row-wise construction: ORs `bits` into word `w` of row `a` (only bits of columns b > a), then
  /// `mirror_upper()` once sets every (b, a) for a set (a, b). Why: a pair loop sets a row's bits a
  /// word at a time.
  void or_row_word(std::size_t a, std::size_t w, std::uint64_t bits) { rows_[a * words_ + w] |= bits; }
  void mirror_upper();
  [[nodiscard]] bool has_edge(std::size_t a, std::size_t b) const {
    return (rows_[a * words_ + (b >> 6)] >> (b & 63)) & 1u;
  }
  [[nodiscard]] std::size_t size() const { return n_; }
  [[nodiscard]] std::size_t words() const { return words_; }
  [[nodiscard]] const std::uint64_t* row(std::size_t a) const { return rows_.data() + a * words_; }
  /// Calls f(b) for every neighbour b of `a`, in increasing order.
  template <class F>
  void for_each_neighbour(std::size_t a, F&& f) const {
    const std::uint64_t* r = row(a);
    for (std::size_t w = 0; w < words_; ++w)
      for (std::uint64_t bits = r[w]; bits; bits &= bits - 1) f(w * 64 + static_cast<std::size_t>(std::countr_zero(bits)));
  }
  [[nodiscard]] std::size_t degree(std::size_t a) const;
  [[nodiscard]] std::size_t num_edges() const;

 private:
  std::size_t n_ = 0, words_ = 0;
  std::vector<std::uint64_t> rows_;
};

enum class CliqueMode { Exact, Heuristic };

struct CliqueConfig {
  CliqueMode mode = CliqueMode::Exact;
  double time_budget_s = 0.05;  ///< [s] wall-time budget of the exact search (heuristic always completes)
  /// Only a clique larger than this matters to the caller: when the core bound (k_max + 1) is not
  /// larger, no search runs and the result is empty (`optimal` false). 0 = always search.
  std::size_t must_exceed = 0;
  bool operator==(const CliqueConfig&) const = default;
};

struct CliqueResult {
  std::vector<int> vertices;   ///< sorted vertex ids of the best clique found
  bool optimal = false;        ///< true when proven maximum (exact mode finished, or heuristic met the core bound)
  bool timed_out = false;
  int core_bound = 0;          ///< k_max + 1, an upper bound on the clique number
  int heuristic_size = 0;      ///< size of the heuristic clique
  std::size_t nodes = 0;       ///< branch-and-bound nodes visited
};

/// Core numbers (Batagelj–Zaversnik).
[[nodiscard]] std::vector<int> core_numbers(const BitGraph& g);

/// Maximum clique (exact with budget, or heuristic). Empty graph -> empty clique; a graph with
/// vertices but no edges -> a single vertex.
[[nodiscard]] CliqueResult max_clique(const BitGraph& g, const CliqueConfig& config = {});
/// The same with the core numbers of `g` given (core_numbers(g)); why: a caller that ranks
/// several graphs by their core bound first does not compute them twice.
[[nodiscard]] CliqueResult max_clique(const BitGraph& g, const CliqueConfig& config, const std::vector<int>& core);

}  // namespace frdac::registration
