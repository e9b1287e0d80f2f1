#include "frdac/phantom/deformation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <queue>
#include <stdexcept>

#include "frdac/core/mesh_ops.hpp"
#include "frdac/phantom/anatomy.hpp"

namespace frdac::phantom {

namespace {
constexpr double kPi = 3.14159265358979323846;

bool is_main_region(Region r) { return r == Region::AA || r == Region::ARCH || r == Region::DTA || r == Region::ABD; }

double level_amplitude(Level l) {
  switch (l) {
    case Level::Slow: return kAmplitudeSlow;
    case Level::Fast: return kAmplitudeFast;
    case Level::SuperFast: return kAmplitudeSuperFast;
    case Level::Mixed: return kAmplitudeSuperFast;
    case Level::Inspiration:
    case Level::Expiration: return kAmplitudeRespiratory;
    case Level::Static: return 0.0;
  }
  return 0.0;
}
}  // namespace

Level parse_level(const std::string& name) {
  if (name == "static") return Level::Static;
  if (name == "slow") return Level::Slow;
  if (name == "fast") return Level::Fast;
  if (name == "super-fast" || name == "superfast" || name == "super_fast") return Level::SuperFast;
  if (name == "mixed") return Level::Mixed;
  if (name == "inspiration") return Level::Inspiration;
  if (name == "expiration") return Level::Expiration;
  throw std::invalid_argument("unknown deformation level '" + name +
                              "' (expected static|slow|fast|super-fast|mixed|inspiration|expiration)");
}

std::string level_name(Level level) {
  switch (level) {
    case Level::Static: return "static";
    case Level::Slow: return "slow";
    case Level::Fast: return "fast";
    case Level::SuperFast: return "super-fast";
    case Level::Mixed: return "mixed";
    case Level::Inspiration: return "inspiration";
    case Level::Expiration: return "expiration";
  }
  return "unknown";
}

Profile parse_profile(const std::string& name) {
  if (Profile p{}; value_of(kProfileNames, name, p)) return p;
  throw std::invalid_argument("unknown deformation profile '" + name + "' (expected sine|breathing|pump)");
}

std::string profile_name(Profile profile) { return std::string(name_of(kProfileNames, profile, "unknown")); }

double nominal_amplitude(Level level) { return level_amplitude(level); }

double nominal_frequency(Level level) {
  switch (level) {
    case Level::Slow: return 1.0;
    case Level::Fast: return 1.5;
    case Level::SuperFast: return 2.0;
    case Level::Mixed: return 2.0;
    default: return 0.0;
  }
}

namespace {
bool has_labels(const TriangleMesh& mesh) {
  if (mesh.labels.size() != mesh.vertices.size()) return false;
  for (auto l : mesh.labels)
    if (static_cast<Region>(l) != Region::UNKNOWN) return true;
  return false;
}
}  // namespace

std::vector<Vec3> displacement_directions(const TriangleMesh& mesh, double blend, std::uint64_t anatomy_seed) {
  std::vector<Vec3> n;
  if (mesh.vertex_normals.size() == mesh.vertices.size() && all_finite(mesh.vertex_normals)) {
    n = mesh.vertex_normals;
    for (auto& v : n) {
      const double l = v.norm();
      v = l > 0.0 ? Vec3(v / l) : Vec3::Zero();
    }
  } else {
    n = area_weighted_vertex_normals(mesh);
  }
  if (!has_labels(mesh)) {
    // Loaded meshes (e.g. a CT segmentation with a staircase texture): average the normals over
    // the one-ring a few times so that the offsets do not amplify the texture.
    std::vector<std::vector<int>> nb(n.size());
    for (const Tri& t : mesh.triangles)
      for (int k = 0; k < 3; ++k) nb[static_cast<std::size_t>(t[k])].push_back(t[(k + 1) % 3]);
    std::vector<Vec3> next(n.size());
    for (int pass = 0; pass < 10; ++pass) {
      for (std::size_t v = 0; v < n.size(); ++v) {
        Vec3 s = n[v];
        for (int u : nb[v]) s += n[static_cast<std::size_t>(u)];
        const double l = s.norm();
        next[v] = l > 1e-12 ? Vec3(s / l) : n[v];
      }
      n.swap(next);
    }
    return n;
  }
  if (!(blend > 0.0)) return n;
  const Anatomy an = build_anatomy(anatomy_seed);
  const double k_mm = blend * 1e3;
  const AortaSdf sdf(an, k_mm, 0.25 * k_mm + 15.0);
  for (std::size_t i = 0; i < n.size(); ++i) {
    Vec3 g;
    sdf.eval(1e3 * mesh.vertices[i], &g);
    const double l = g.norm();
    if (l > 1e-9 && g.dot(n[i]) > 0.0) n[i] = g / l;
  }
  return n;
}

std::vector<double> region_weights(const TriangleMesh& mesh, double smoothing, std::uint64_t anatomy_seed) {
  const std::size_t nv = mesh.vertices.size();
  std::vector<double> w(nv, 1.0);
  if (!has_labels(mesh)) return w;
  const Anatomy an = build_anatomy(anatomy_seed);
  const Vessel& main = an.vessels.front();
  const double fwhm_mm = smoothing * 1e3;
  std::vector<double> main_w(main.points.size());
  for (std::size_t i = 0; i < main.points.size(); ++i) main_w[i] = main_weight(an, main.arclen[i], fwhm_mm);
  std::array<double, 11> branch_w{};
  for (std::size_t b = 1; b < an.vessels.size(); ++b)
    branch_w[static_cast<std::size_t>(an.vessels[b].region)] = main_weight(an, an.vessels[b].origin_arclen, fwhm_mm);
  for (std::size_t v = 0; v < nv; ++v) {
    const auto r = static_cast<Region>(mesh.labels[v]);
    if (r == Region::UNKNOWN || static_cast<std::size_t>(r) >= branch_w.size()) continue;
    if (!is_main_region(r)) {
      w[v] = branch_w[static_cast<std::size_t>(r)];
      continue;
    }
    const Vec3 p = 1e3 * mesh.vertices[v];
    std::size_t best = 0;
    double bd = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < main.points.size(); i += 2) {
      const double d = (main.points[i] - p).squaredNorm();
      if (d < bd) {
        bd = d;
        best = i;
      }
    }
    w[v] = main_w[best];
  }
  // A few Jacobi passes of neighbour averaging remove the small steps where the region label
  // changes (branch origin weight vs. the main aorta's weight at nearby arc lengths).
  std::vector<std::vector<int>> nb(nv);
  for (const Tri& t : mesh.triangles)
    for (int k = 0; k < 3; ++k) nb[static_cast<std::size_t>(t[k])].push_back(t[(k + 1) % 3]);
  std::vector<double> next(nv);
  for (int pass = 0; pass < 20; ++pass) {
    for (std::size_t v = 0; v < nv; ++v) {
      if (nb[v].empty()) {
        next[v] = w[v];
        continue;
      }
      double s = 0.0;
      for (int u : nb[v]) s += w[static_cast<std::size_t>(u)];
      next[v] = 0.5 * w[v] + 0.5 * s / static_cast<double>(nb[v].size());
    }
    w.swap(next);
  }
  return w;
}

std::vector<double> unfolded_weights(const TriangleMesh& mesh, const std::vector<Vec3>& directions,
                                     std::vector<double> weights, double amplitude, double margin, double radius,
                                     std::size_t* unresolved) {
  if (unresolved) *unresolved = 0;
  const std::size_t nv = mesh.vertices.size();
  if (weights.size() != nv || directions.size() != nv)
    throw std::invalid_argument("unfolded_weights: weights and directions must have one entry per vertex");
  if (!std::isfinite(amplitude) || !(margin >= 1.0) || !std::isfinite(margin) || !(radius > 0.0))
    throw std::invalid_argument("unfolded_weights: needs a finite amplitude, margin >= 1 and radius > 0");
  if (amplitude == 0.0 || mesh.triangles.size() < 2) return weights;
  std::vector<std::vector<std::pair<int, double>>> adj;  // built on the first fold only
  std::vector<double> dist(nv, std::numeric_limits<double>::infinity());
  TriangleMesh test;
  test.triangles = mesh.triangles;
  test.vertices.resize(nv);
  constexpr int kMaxRounds = 60;
  bool have_rest = false;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> at_rest;  // intersections the mesh already has
  for (int round = 0;; ++round) {
    const double c = margin * amplitude;
    for (std::size_t i = 0; i < nv; ++i) test.vertices[i] = mesh.vertices[i] + (c * weights[i]) * directions[i];
    auto pairs = self_intersecting_pairs(test, 0);
    if (!pairs.empty() && !have_rest) {  // only now: a fold-free mesh never pays for this check
      at_rest = self_intersecting_pairs(mesh, 0);
      std::sort(at_rest.begin(), at_rest.end());
      have_rest = true;
    }
    std::erase_if(pairs, [&](const auto& p) { return std::binary_search(at_rest.begin(), at_rest.end(), p); });
    if (pairs.empty()) return weights;
    if (round == kMaxRounds) {
      if (unresolved) *unresolved = pairs.size();
      return weights;
    }
    if (adj.empty()) {
      adj.resize(nv);
      for (const auto& t : mesh.triangles)
        for (int k = 0; k < 3; ++k) {
          const int a = t[k], b = t[(k + 1) % 3];
          const double len = (mesh.vertices[static_cast<std::size_t>(a)] - mesh.vertices[static_cast<std::size_t>(b)]).norm();
          adj[static_cast<std::size_t>(a)].emplace_back(b, len);
          adj[static_cast<std::size_t>(b)].emplace_back(a, len);
        }
    }
    // Edge-path distance from the folded triangles' vertices, out to `radius` (Dijkstra).
    std::fill(dist.begin(), dist.end(), std::numeric_limits<double>::infinity());
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
    for (const auto& [fa, fb] : pairs)
      for (const auto f : {fa, fb})
        for (int k = 0; k < 3; ++k) {
          const auto v = static_cast<std::size_t>(mesh.triangles[f][k]);
          if (dist[v] > 0.0) heap.emplace(dist[v] = 0.0, static_cast<int>(v));
        }
    std::vector<int> patch;
    while (!heap.empty()) {
      const auto [d, v] = heap.top();
      heap.pop();
      if (d > dist[static_cast<std::size_t>(v)]) continue;
      patch.push_back(v);
      for (const auto& [u, len] : adj[static_cast<std::size_t>(v)]) {
        const double du = d + len;
        if (du < radius && du < dist[static_cast<std::size_t>(u)]) heap.emplace(dist[static_cast<std::size_t>(u)] = du, u);
      }
    }
    // 15 % less at the fold, tapering smoothly (cosine) to nothing at `radius`: no step anywhere.
    for (const int v : patch) {
      const double x = dist[static_cast<std::size_t>(v)] / radius;
      weights[static_cast<std::size_t>(v)] *= 1.0 - 0.15 * 0.5 * (1.0 + std::cos(kPi * x));
    }
  }
}

Deformation::Deformation(TriangleMesh rest, DeformationConfig config)
    : Deformation(rest, config, region_weights(rest, config.weight_smoothing, config.anatomy_seed)) {}

Deformation::Deformation(TriangleMesh rest, DeformationConfig config, std::vector<double> weights)
    : rest_(std::move(rest)), config_(config), weights_(std::move(weights)) {
  if (const std::string why = validate(rest_); !why.empty()) throw std::invalid_argument("Deformation: " + why);
  if (weights_.size() != rest_.vertices.size())
    throw std::invalid_argument(fmt::format("Deformation: {} weights for {} vertices", weights_.size(), rest_.vertices.size()));
  if (config_.level == Level::Mixed && !(config_.mixed_segment_s >= 0.0 && std::isfinite(config_.mixed_segment_s)))
    throw std::invalid_argument("Deformation: mixed_segment_s must be finite and >= 0 (0 = switch on request)");
  if (!(config_.breathing_n >= 1.0) || !(config_.pump_rise > 0.0 && config_.pump_rise < 1.0) || !(config_.pump_tau > 0.0))
    throw std::invalid_argument("Deformation: invalid profile parameters");
  normals_ = displacement_directions(rest_, config_.direction_blend, config_.anatomy_seed);
  // The fold guard works on the largest displacement this deformation reaches (Mixed: super fast's).
  const Level top = config_.level == Level::Mixed ? Level::SuperFast : config_.level;
  double a_max = config_.amplitude >= 0.0 && config_.level != Level::Mixed ? config_.amplitude : level_amplitude(top);
  // Only on labelled phantom meshes, whose deformation model is ours; a user's scan is deformed as
  // given (its own folded slivers and staircase texture are beyond a weight guard, docs/phantom.md).
  if (a_max != 0.0 && has_labels(rest_)) {
    if (config_.level == Level::Inspiration || config_.level == Level::Expiration) {
      // Both static states from the same weights, so they stay exact opposites (x0 +- A w n).
      std::size_t left_in = 0, left_out = 0;
      weights_ = unfolded_weights(rest_, normals_, std::move(weights_), a_max, 1.1, 0.004, &left_in);
      weights_ = unfolded_weights(rest_, normals_, std::move(weights_), -a_max, 1.1, 0.004, &left_out);
      unresolved_folds_ = left_in + left_out;
    } else {
      weights_ = unfolded_weights(rest_, normals_, std::move(weights_), a_max, 1.1, 0.004, &unresolved_folds_);
    }
  }
  if (config_.level == Level::Mixed && config_.mixed_segment_s > 0.0) {  // clock-driven switches
    schedule_.t_fast = next_rest(config_.mixed_segment_s);
    schedule_.t_super = next_rest(schedule_.t_fast.load() + config_.mixed_segment_s);
  }
}

Level Deformation::level_at(double t) const {
  if (config_.level != Level::Mixed) return config_.level;
  if (t < schedule_.t_fast.load(std::memory_order_acquire)) return Level::Slow;
  if (t < schedule_.t_super.load(std::memory_order_acquire)) return Level::Fast;
  return Level::SuperFast;
}

double Deformation::cycles_at(double t, double* frequency) const {
  double cycles = 0.0, f = 0.0;
  if (config_.level == Level::Mixed) {
    const double f1 = nominal_frequency(Level::Slow), f2 = nominal_frequency(Level::Fast),
                 f3 = nominal_frequency(Level::SuperFast);
    const double t1 = schedule_.t_fast.load(std::memory_order_acquire);
    const double t2 = std::max(t1, schedule_.t_super.load(std::memory_order_acquire));
    if (t < t1) {
      cycles = f1 * t;
      f = f1;
    } else if (t < t2) {
      cycles = f1 * t1 + f2 * (t - t1);
      f = f2;
    } else {
      cycles = f1 * t1 + f2 * (t2 - t1) + f3 * (t - t2);
      f = f3;
    }
  } else {
    f = config_.frequency > 0.0 ? config_.frequency : nominal_frequency(config_.level);
    cycles = f * t;
  }
  if (frequency) *frequency = f;
  return cycles + config_.phase / (2.0 * kPi);
}

double Deformation::next_rest(double t) const {
  double f = 0.0;
  const double c = cycles_at(t, &f);
  if (!(f > 0.0)) return t;
  const double frac = c - std::floor(c);
  if (frac < 1e-9 || frac > 1.0 - 1e-9) return t;  // at a rest phase now (up to rounding)
  return t + (1.0 - frac) / f;
}

double Deformation::request_level(Level next, double t) {
  if (config_.level != Level::Mixed) throw std::invalid_argument("Deformation::request_level: the level is not mixed");
  if (next != Level::Fast && next != Level::SuperFast)
    throw std::invalid_argument("Deformation::request_level: only fast or super-fast can be requested");
  if (!std::isfinite(t)) throw std::invalid_argument("Deformation::request_level: non-finite time");
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (schedule_.t_fast.load() == kInf) schedule_.t_fast.store(next_rest(t), std::memory_order_release);
  if (next == Level::Fast) return schedule_.t_fast.load();
  if (schedule_.t_super.load() == kInf) {
    // Fast lasts at least one whole cycle, also when super fast is asked for before fast began.
    const double t1 = schedule_.t_fast.load();
    const double ts = t > t1 ? next_rest(t) : t1 + 1.0 / nominal_frequency(Level::Fast);
    schedule_.t_super.store(ts, std::memory_order_release);
  }
  return schedule_.t_super.load();
}

std::array<double, 2> Deformation::switch_times() const { return {schedule_.t_fast.load(), schedule_.t_super.load()}; }

double Deformation::profile_at(double t) const {
  const Level level = config_.level;
  if (level == Level::Static) return 0.0;
  if (level == Level::Inspiration || level == Level::Expiration) return 1.0;
  double f = 0.0;
  const double cycles = cycles_at(t, &f);  // continuous across the Mixed switches
  switch (config_.profile) {
    case Profile::Sine: return 0.5 * (1.0 - std::cos(2.0 * kPi * cycles));
    case Profile::Breathing: return std::pow(std::sin(kPi * cycles), 2.0 * config_.breathing_n);
    case Profile::Pump: {
      const double u = cycles - std::floor(cycles);
      const double d = config_.pump_rise;
      if (u < d) return 0.5 * (1.0 - std::cos(kPi * u / d));
      const double period = 1.0 / f;
      const double fall = (1.0 - d) * period / config_.pump_tau;
      const double e_end = std::exp(-fall);
      return (std::exp(-(u - d) * period / config_.pump_tau) - e_end) / (1.0 - e_end);
    }
  }
  return 0.0;
}

double Deformation::scale_at(double t) const {
  const Level l = level_at(t);
  double a = config_.amplitude >= 0.0 && config_.level != Level::Mixed ? config_.amplitude : level_amplitude(l);
  if (config_.level == Level::Expiration) a = -a;
  return a * profile_at(t);
}

std::vector<Vec3> Deformation::vertices_at_scale(double c) const {
  std::vector<Vec3> out(rest_.vertices.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = rest_.vertices[i] + (c * weights_[i]) * normals_[i];
  return out;
}

std::vector<Vec3> Deformation::vertices_at(double t) const { return vertices_at_scale(scale_at(t)); }

TriangleMesh Deformation::mesh_at(double t) const {
  TriangleMesh m;
  m.vertices = vertices_at(t);
  m.triangles = rest_.triangles;
  m.labels = rest_.labels;
  m.vertex_normals = area_weighted_vertex_normals(m);
  return m;
}

}  // namespace frdac::phantom
