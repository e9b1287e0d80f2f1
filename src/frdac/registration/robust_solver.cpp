#include "frdac/registration/robust_solver.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <numeric>

#include "frdac/core/timer.hpp"
#include "frdac/registration/pair_rows.hpp"

namespace frdac::registration {

const char* to_string(RegistrationStatus s) {
  switch (s) {
    case RegistrationStatus::Ok: return "ok";
    case RegistrationStatus::InvalidInput: return "invalid_input";
    case RegistrationStatus::TooFewCorrespondences: return "too_few_correspondences";
    case RegistrationStatus::Degenerate: return "degenerate";
    case RegistrationStatus::NoConsensus: return "no_consensus";
    case RegistrationStatus::ScaleOutOfPrior: return "scale_out_of_prior";
    case RegistrationStatus::LowOverlap: return "low_overlap";
  }
  return "unknown";
}

// ------------------------------------------------------------------------------------------------
namespace {

/// An interval end of the scalar TLS sweep.
struct SweepEvent {
  double v;
  int k;
  bool enter;
};

/// Stable LSD radix sort by v (16-bit digits of the order-preserving bit pattern of the double;
/// a digit all events share is skipped). Equal v keep their input order. O(n) per pass: the scale
/// vote sorts ~4e5 events, where std::sort's n log n dominated the whole solve.
void radix_sort_by_value(std::vector<SweepEvent>& ev) {
  auto key = [](double v) {
    const auto u = std::bit_cast<std::uint64_t>(v);
    return (u >> 63) != 0 ? ~u : (u | (std::uint64_t{1} << 63));
  };
  constexpr int kBits = 16;
  constexpr std::size_t kBins = std::size_t{1} << kBits;
  std::vector<SweepEvent> tmp(ev.size());
  std::vector<std::uint32_t> count(kBins);
  for (int shift = 0; shift < 64; shift += kBits) {
    std::fill(count.begin(), count.end(), 0u);
    for (const SweepEvent& e : ev) ++count[(key(e.v) >> shift) & (kBins - 1)];
    if (std::find(count.begin(), count.end(), static_cast<std::uint32_t>(ev.size())) != count.end()) continue;
    std::uint32_t sum = 0;
    for (auto& c : count) {
      const std::uint32_t n = c;
      c = sum;
      sum += n;
    }
    for (const SweepEvent& e : ev) tmp[count[(key(e.v) >> shift) & (kBins - 1)]++] = e;
    ev.swap(tmp);
  }
}

}  // namespace

ScalarTlsResult scalar_tls(const std::vector<double>& x, const std::vector<double>& hw, double cbar2, double lo,
                           double hi) {
  ScalarTlsResult res;
  const std::size_t K = x.size();
  if (K == 0 || hw.size() != K) return res;
  using Ev = SweepEvent;
  std::vector<Ev> ev;
  ev.reserve(2 * K);
  // Sorted by v; closed intervals: enter before exit at a tie. Large sets: all enters, then all
  // exits, through a stable radix sort (which keeps that order at a tie); small ones: std::sort.
  constexpr std::size_t kRadixFrom = 4096;
  if (2 * K >= kRadixFrom && 2 * K < std::numeric_limits<std::uint32_t>::max()) {
    for (std::size_t k = 0; k < K; ++k)
      if (hw[k] > 0.0 && std::isfinite(x[k])) ev.push_back({x[k] - hw[k], static_cast<int>(k), true});
    for (std::size_t k = 0; k < K; ++k)
      if (hw[k] > 0.0 && std::isfinite(x[k])) ev.push_back({x[k] + hw[k], static_cast<int>(k), false});
    if (ev.empty()) return res;
    radix_sort_by_value(ev);
  } else {
    for (std::size_t k = 0; k < K; ++k) {
      if (!(hw[k] > 0.0) || !std::isfinite(x[k])) continue;
      ev.push_back({x[k] - hw[k], static_cast<int>(k), true});
      ev.push_back({x[k] + hw[k], static_cast<int>(k), false});
    }
    if (ev.empty()) return res;
    std::sort(ev.begin(), ev.end(), [](const Ev& a, const Ev& b) {
      if (a.v != b.v) return a.v < b.v;
      return a.enter && !b.enter;
    });
  }
  // alpha_k = hw_k / sqrt(cbar2)  =>  w_k = cbar2 / hw_k^2
  double sw = 0, swx = 0, swx2 = 0;
  std::size_t cnt = 0;
  double best_cost = std::numeric_limits<double>::infinity(), best_x = 0;
  for (std::size_t e = 0; e < ev.size(); ++e) {
    const auto k = static_cast<std::size_t>(ev[e].k);
    const double w = cbar2 / (hw[k] * hw[k]);
    if (ev[e].enter) {
      sw += w;
      swx += w * x[k];
      swx2 += w * x[k] * x[k];
      ++cnt;
    } else {
      sw -= w;
      swx -= w * x[k];
      swx2 -= w * x[k] * x[k];
      --cnt;
    }
    // Evaluate once all events at this coordinate are processed (and only non-empty sets).
    if (e + 1 < ev.size() && ev[e + 1].v == ev[e].v && ev[e + 1].enter == ev[e].enter) continue;
    if (cnt == 0 || !(sw > 0.0)) continue;
    const double xh = swx / sw;
    if (xh < lo || xh > hi) continue;
    const double cost = std::max(0.0, swx2 - swx * swx / sw) + cbar2 * static_cast<double>(K - cnt);
    if (cost < best_cost) {
      best_cost = cost;
      best_x = xh;
    }
  }
  if (!std::isfinite(best_cost)) return res;
  // Refine: recompute the exact consensus of the winner (guards against running-sum drift).
  double s0 = 0, s1 = 0;
  for (std::size_t k = 0; k < K; ++k)
    if (hw[k] > 0.0 && std::abs(x[k] - best_x) <= hw[k]) {
      const double w = 1.0 / (hw[k] * hw[k]);
      s0 += w;
      s1 += w * x[k];
    }
  if (s0 > 0.0 && s1 / s0 >= lo && s1 / s0 <= hi) best_x = s1 / s0;
  res.estimate = best_x;
  res.cost = best_cost;
  for (std::size_t k = 0; k < K; ++k)
    if (hw[k] > 0.0 && std::abs(x[k] - best_x) <= hw[k]) res.inliers.push_back(static_cast<int>(k));
  res.valid = true;
  return res;
}

// ------------------------------------------------------------------------------------------------
namespace {

/// The `count` highest local maxima (at least `core` apart, log units) of the counts `c` on a log
/// grid of step `log_step`, after subtracting each bin's mean over +-`background` excluding
/// +-`core`; best first, ties to the lower bin.
std::vector<std::ptrdiff_t> peak_bins(const std::vector<double>& c, std::size_t count, double log_step, double core,
                                      double background) {
  const std::size_t bins = c.size();
  std::vector<double> prefix(bins + 1, 0.0);
  for (std::size_t i = 0; i < bins; ++i) prefix[i + 1] = prefix[i] + c[i];
  const auto nc = static_cast<std::ptrdiff_t>(std::ceil(core / log_step));
  const auto nb = static_cast<std::ptrdiff_t>(std::ceil(background / log_step));
  const auto nbins = static_cast<std::ptrdiff_t>(bins);
  auto sum = [&](std::ptrdiff_t a, std::ptrdiff_t b) {  // sum of c over [a, b], clamped
    a = std::max<std::ptrdiff_t>(a, 0);
    b = std::min<std::ptrdiff_t>(b, nbins - 1);
    return b < a ? 0.0 : prefix[static_cast<std::size_t>(b + 1)] - prefix[static_cast<std::size_t>(a)];
  };
  auto width = [&](std::ptrdiff_t a, std::ptrdiff_t b) {
    return static_cast<double>(std::max<std::ptrdiff_t>(0, std::min(b, nbins - 1) - std::max<std::ptrdiff_t>(a, 0) + 1));
  };
  std::vector<double> score(bins);
  for (std::ptrdiff_t i = 0; i < nbins; ++i) {
    const double n = width(i - nb, i - nc - 1) + width(i + nc + 1, i + nb);
    const double bg = n > 0.0 ? (sum(i - nb, i - nc - 1) + sum(i + nc + 1, i + nb)) / n : 0.0;
    score[static_cast<std::size_t>(i)] = c[static_cast<std::size_t>(i)] - bg;
  }
  std::vector<std::ptrdiff_t> peaks;
  for (std::ptrdiff_t i = 0; i < nbins; ++i) {
    const double v = score[static_cast<std::size_t>(i)];
    if (!(v > 0.0)) continue;
    bool is_max = true;
    for (std::ptrdiff_t j = std::max<std::ptrdiff_t>(0, i - nc); j <= std::min(nbins - 1, i + nc) && is_max; ++j)
      if (score[static_cast<std::size_t>(j)] > v || (score[static_cast<std::size_t>(j)] == v && j < i)) is_max = false;
    if (is_max) peaks.push_back(i);
  }
  std::stable_sort(peaks.begin(), peaks.end(), [&](std::ptrdiff_t a, std::ptrdiff_t b) {
    return score[static_cast<std::size_t>(a)] > score[static_cast<std::size_t>(b)];
  });
  if (peaks.size() > count) peaks.resize(count);
  return peaks;
}

}  // namespace

std::vector<double> consensus_peaks(const std::vector<double>& x, const std::vector<double>& hw, double lo, double hi,
                                    std::size_t count, double log_step, double core, double background) {
  std::vector<double> out;
  if (count == 0 || x.empty() || hw.size() != x.size() || !(lo > 0.0) || !(hi > lo) || !(log_step > 0.0)) return out;
  const double l0 = std::log(lo);
  const auto bins = static_cast<std::size_t>(std::ceil((std::log(hi) - l0) / log_step)) + 1;
  if (bins > 1'000'000) return out;
  std::vector<double> diff(bins + 1, 0.0);
  for (std::size_t k = 0; k < x.size(); ++k) {
    const double a = std::max(x[k] - hw[k], lo), b = std::min(x[k] + hw[k], hi);
    if (!(b >= a) || !(hw[k] > 0.0)) continue;
    const auto i0 = static_cast<std::size_t>(std::max(0.0, std::ceil((std::log(a) - l0) / log_step)));
    const auto i1 = static_cast<std::size_t>(std::max(0.0, std::floor((std::log(b) - l0) / log_step)));
    if (i0 > i1 || i0 >= bins) continue;
    diff[i0] += 1.0;
    diff[std::min(i1 + 1, bins)] -= 1.0;
  }
  std::vector<double> c(bins);
  double run = 0.0;
  for (std::size_t i = 0; i < bins; ++i) {
    run += diff[i];
    c[i] = run;
  }
  const std::vector<std::ptrdiff_t> peaks = peak_bins(c, count, log_step, core, background);
  for (std::ptrdiff_t i : peaks) {
    const double v = std::exp(l0 + static_cast<double>(i) * log_step);
    double s0 = 0.0, s1 = 0.0;
    for (std::size_t k = 0; k < x.size(); ++k)
      if (hw[k] > 0.0 && std::abs(x[k] - v) <= hw[k]) {
        const double w = 1.0 / (hw[k] * hw[k]);
        s0 += w;
        s1 += w * x[k];
      }
    out.push_back(s0 > 0.0 && s1 / s0 >= lo && s1 / s0 <= hi ? s1 / s0 : v);
  }
  return out;
}

// ------------------------------------------------------------------------------------------------
namespace {

Mat3 weighted_rotation(const std::vector<Vec3>& a, const std::vector<Vec3>& b, const std::vector<double>& w) {
  Mat3 H = Mat3::Zero();
  for (std::size_t k = 0; k < a.size(); ++k) H.noalias() += w[k] * b[k] * a[k].transpose();
  // R = argmax tr(R^T H) = U diag(1, 1, det(U V^T)) V^T  with H = U S V^T (b ~ R a)
  Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

}  // namespace

RotationResult gnc_tls_rotation(const std::vector<Vec3>& a, const std::vector<Vec3>& b, double delta,
                                double gnc_factor, int max_iterations, double cost_threshold) {
  RotationResult res;
  const std::size_t K = a.size();
  if (K < 2 || b.size() != K || !(delta > 0.0)) return res;
  std::vector<double> w(K, 1.0), r2(K);
  Mat3 R = weighted_rotation(a, b, w);
  const double d2 = delta * delta;
  auto residuals = [&] {
    double mx = 0;
    for (std::size_t k = 0; k < K; ++k) {
      r2[k] = (b[k] - R * a[k]).squaredNorm();
      mx = std::max(mx, r2[k]);
    }
    return mx;
  };
  const double rmax = residuals();
  double mu = d2 / (2.0 * rmax - d2);
  int it = 0;
  if (mu > 0.0) {
    double prev_cost = std::numeric_limits<double>::infinity();
    for (it = 0; it < max_iterations; ++it) {
      for (std::size_t k = 0; k < K; ++k) {
        const double lo = mu / (mu + 1.0) * d2, hi = (mu + 1.0) / mu * d2;
        if (r2[k] <= lo) w[k] = 1.0;
        else if (r2[k] >= hi) w[k] = 0.0;
        else w[k] = delta * std::sqrt(mu * (mu + 1.0)) / std::sqrt(r2[k]) - mu;
      }
      double cost = 0;
      for (std::size_t k = 0; k < K; ++k) cost += w[k] * r2[k];
      double wsum = 0;
      for (double x : w) wsum += x;
      if (wsum <= 0.0) break;
      R = weighted_rotation(a, b, w);
      residuals();
      if (std::abs(cost - prev_cost) < cost_threshold) break;
      prev_cost = cost;
      mu *= gnc_factor;
    }
  } else {
    std::fill(w.begin(), w.end(), 1.0);  // all residuals within the bound: the LS rotation stands
  }
  res.R = R;
  res.iterations = it;
  for (std::size_t k = 0; k < K; ++k)
    if (w[k] >= 0.5) res.inliers.push_back(static_cast<int>(k));
  res.valid = true;
  return res;
}

TranslationResult tls_translation(const std::vector<Vec3>& a, const std::vector<Vec3>& b, double s, const Mat3& R,
                                  double bound) {
  TranslationResult res;
  const std::size_t K = a.size();
  if (K == 0 || b.size() != K || !(bound > 0.0)) return res;
  std::vector<double> comp(K), hw(K, bound);
  std::vector<int> votes(K, 0);
  for (int ax = 0; ax < 3; ++ax) {
    for (std::size_t k = 0; k < K; ++k) comp[k] = (b[k] - s * (R * a[k]))(ax);
    const ScalarTlsResult r = scalar_tls(comp, hw, 1.0);
    if (!r.valid) return res;
    res.t(ax) = r.estimate;
    for (int k : r.inliers) ++votes[static_cast<std::size_t>(k)];
  }
  for (std::size_t k = 0; k < K; ++k)
    if (votes[k] == 3) res.inliers.push_back(static_cast<int>(k));
  res.valid = true;
  return res;
}

bool fit_similarity(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, const std::vector<int>& idx,
                    const std::vector<double>* w, bool with_scale, Similarity3& T) {
  if (idx.size() < 3) return false;
  double W = 0;
  Vec3 ma = Vec3::Zero(), mb = Vec3::Zero();
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const auto i = static_cast<std::size_t>(idx[k]);
    const double wi = w ? (*w)[k] : 1.0;
    W += wi;
    ma += wi * src[i];
    mb += wi * dst[i];
  }
  if (!(W > 0.0)) return false;
  ma /= W;
  mb /= W;
  Mat3 S = Mat3::Zero();
  double va = 0;
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const auto i = static_cast<std::size_t>(idx[k]);
    const double wi = w ? (*w)[k] : 1.0;
    const Vec3 da = src[i] - ma, db = dst[i] - mb;
    S.noalias() += wi * db * da.transpose();
    va += wi * da.squaredNorm();
  }
  S /= W;
  va /= W;
  if (!(va > 0.0)) return false;
  Eigen::JacobiSVD<Mat3> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec3 sv = svd.singularValues();
  if (!(sv(0) > 0.0) || sv(1) < 1e-9 * sv(0)) return false;  // collinear sources or targets
  Mat3 D = Mat3::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1.0;
  T.R = svd.matrixU() * D * svd.matrixV().transpose();
  T.s = with_scale ? (sv(0) * D(0, 0) + sv(1) * D(1, 1) + sv(2) * D(2, 2)) / va : 1.0;
  if (!(T.s > 0.0)) return false;
  T.t = mb - T.s * (T.R * ma);
  return true;
}

double collinearity_ratio(const std::vector<Vec3>& pts, const std::vector<int>& idx) {
  if (idx.size() < 2) return 0.0;
  Vec3 m = Vec3::Zero();
  for (int i : idx) m += pts[static_cast<std::size_t>(i)];
  m /= static_cast<double>(idx.size());
  Mat3 C = Mat3::Zero();
  for (int i : idx) {
    const Vec3 d = pts[static_cast<std::size_t>(i)] - m;
    C.noalias() += d * d.transpose();
  }
  Eigen::JacobiSVD<Mat3> svd(C);
  const Vec3 s = svd.singularValues();
  if (!(s(0) > 0.0)) return 0.0;
  return std::sqrt(std::max(0.0, s(1)) / s(0));
}

// ------------------------------------------------------------------------------------------------
namespace {

/// Why the input cannot be solved (with its status), or empty.
std::string check_input(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, const RobustSolverConfig& cfg,
                        RegistrationStatus& status) {
  const std::size_t N = src.size();
  status = RegistrationStatus::InvalidInput;
  if (dst.size() != N) return "source and target sizes differ";
  if (!(cfg.noise_bound > 0.0) || !std::isfinite(cfg.noise_bound) || !(cfg.cbar2 > 0.0))
    return "noise_bound and cbar2 must be finite and > 0";
  if (cfg.estimate_scale && !(cfg.scale_min > 0.0 && cfg.scale_min <= cfg.scale_max))
    return "scale prior must satisfy 0 < scale_min <= scale_max";
  if (!cfg.estimate_scale && !(cfg.known_scale > 0.0)) return "known_scale must be > 0";
  for (std::size_t i = 0; i < N; ++i)
    if (!src[i].allFinite() || !dst[i].allFinite()) return "non-finite point in correspondence " + std::to_string(i);
  status = RegistrationStatus::TooFewCorrespondences;
  if (N < 3) return "fewer than 3 correspondences (" + std::to_string(N) + ")";
  std::vector<int> all(N);
  std::iota(all.begin(), all.end(), 0);
  status = RegistrationStatus::Degenerate;
  if (collinearity_ratio(src, all) < cfg.collinear_tolerance) return "all source points collinear or coincident";
  if (collinearity_ratio(dst, all) < cfg.collinear_tolerance) return "all target points collinear or coincident";
  return {};
}

/// 1. (large sets, more than max_scale_pairs pairs) The scale hypotheses without a sort: every
/// pair's scale interval [(|b_ij| - pair_bound) / |a_ij|, (|b_ij| + pair_bound) / |a_ij|] is counted
/// on the log grid of consensus_peaks, in one pass (O(M + bins)); the strongest background-subtracted
/// peaks, best first (histogram_hypotheses of them), are the hypotheses (the first is s_hat). Their
/// max cliques decide: a TLS vote on these sets is outvoted by the outliers' broad scale
/// distribution at >= 90 % outliers anyway.
bool histogram_scale_hypotheses(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                                const RobustSolverConfig& cfg, double pair_bound, double& s_hat,
                                std::vector<double>& alternatives) {
  constexpr double kLogStep = 0.0025;  // the grid of consensus_peaks
  const double lo = cfg.scale_min, hi = cfg.scale_max;
  if (!(lo > 0.0) || !(hi > lo)) return false;
  const double l0 = std::log(lo);
  const auto bins = static_cast<std::size_t>(std::ceil((std::log(hi) - l0) / kLogStep)) + 1;
  if (bins > 1'000'000) return false;
  detail::ScaleBins grid;
  grid.pair_bound = pair_bound;
  grid.lo = lo;
  grid.hi = hi;
  grid.l0 = l0;
  grid.inv_step = 1.0 / kLogStep;
  grid.bins = static_cast<std::int32_t>(bins);
  std::vector<std::int64_t> diff(bins + 2, 0);  // [bins + 1]: the sink of the spans of no grid point
  std::vector<double> rel;  // relative half-widths of every 64th counted pair, for the peak width
  const std::size_t N = src.size();
  const detail::BinningLog ln;
  detail::PairRows rows(src, dst);
  std::vector<std::int32_t> first(N), end(N);
  std::size_t counted = 0;
  for (std::size_t i = 0; i < N; ++i) {
    rows.row(i);
    rows.bin_row(i, grid, ln, first.data(), end.data());
    const double* lb = rows.lb();
    for (std::size_t j = i + 1; j < N; ++j) {
      const std::int32_t f = first[j];
      ++diff[static_cast<std::size_t>(f)];
      --diff[static_cast<std::size_t>(end[j])];
      const bool spans = f < grid.bins;
      if ((spans & ((counted & 63u) == 0)) && lb[j] > 0.0) rel.push_back(pair_bound / lb[j]);
      counted += spans ? 1 : 0;
    }
  }
  if (counted == 0) return false;
  std::vector<double> c(bins);
  double run = 0.0;
  for (std::size_t k = 0; k < bins; ++k) {
    run += static_cast<double>(diff[k]);
    c[k] = run;
  }
  double core = 0.0125;  // the peak width follows the pairs' relative half-widths, as in vote_scale
  if (!rel.empty()) {
    std::nth_element(rel.begin(), rel.begin() + static_cast<std::ptrdiff_t>(rel.size() / 2), rel.end());
    core = std::clamp(rel[rel.size() / 2], 0.0125, 0.1);
  }
  const std::size_t count = cfg.use_clique ? std::max<std::size_t>(cfg.histogram_hypotheses, 1) : 1;
  const std::vector<std::ptrdiff_t> peaks = peak_bins(c, count, kLogStep, core, 8.0 * core);
  if (peaks.empty()) return false;
  s_hat = std::exp(l0 + static_cast<double>(peaks.front()) * kLogStep);
  for (std::size_t k = 1; k < peaks.size(); ++k)
    alternatives.push_back(std::exp(l0 + static_cast<double>(peaks[k]) * kLogStep));
  return true;
}

/// 1. The scale: TLS vote over every pair's length ratio, and with the clique the other consensus
/// peaks to judge by their max clique. Above max_scale_pairs pairs: histogram_scale_hypotheses.
/// False when no pair scale lies inside the prior.
bool vote_scale(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, const RobustSolverConfig& cfg,
                double pair_bound, double& s_hat, std::vector<double>& alternatives) {
  const double min_len = 1e-9;
  const std::size_t N = src.size();
  const std::size_t M = N * (N - 1) / 2;
  if (M > cfg.max_scale_pairs)
    return histogram_scale_hypotheses(src, dst, cfg, pair_bound, s_hat, alternatives);
  std::vector<double> x, hw;
  x.reserve(M);
  hw.reserve(M);
  for (std::size_t i = 0; i < N; ++i)
    for (std::size_t j = i + 1; j < N; ++j) {
      const double la = (src[j] - src[i]).norm();
      if (la < min_len) continue;
      const double lb = (dst[j] - dst[i]).norm();
      const double xi = lb / la, h = pair_bound / la;
      if (xi + h < cfg.scale_min || xi - h > cfg.scale_max) continue;  // cannot be an inlier within the prior
      x.push_back(xi);
      hw.push_back(h);
    }
  const ScalarTlsResult r = scalar_tls(x, hw, 1.0, cfg.scale_min, cfg.scale_max);
  if (!r.valid) return false;
  s_hat = r.estimate;
  if (cfg.use_clique && cfg.scale_hypotheses > 0 && cfg.scale_min > 0.0) {
    // The peak width follows the pairs' relative half-widths (their median, in log units): a
    // wide inlier plateau needs a wide core and background window, a sharp one a narrow one.
    std::vector<double> rel;
    rel.reserve(x.size());
    for (std::size_t k = 0; k < x.size(); ++k)
      if (x[k] > 0.0) rel.push_back(hw[k] / x[k]);
    double core = 0.0125;
    if (!rel.empty()) {
      std::nth_element(rel.begin(), rel.begin() + static_cast<std::ptrdiff_t>(rel.size() / 2), rel.end());
      core = std::clamp(rel[rel.size() / 2], 0.0125, 0.1);
    }
    // Peaks within the TLS estimate's own window are the same hypothesis.
    for (double c : consensus_peaks(x, hw, cfg.scale_min, cfg.scale_max, cfg.scale_hypotheses + 1, 0.0025, core,
                                    8.0 * core))
      if (std::abs(std::log(c / s_hat)) > core) alternatives.push_back(c);
    if (alternatives.size() > cfg.scale_hypotheses) alternatives.resize(cfg.scale_hypotheses);
  }
  return true;
}

/// 2. + 3. The inlier graph at each scale hypothesis and its max clique; the largest wins (and sets
/// s_hat; a tie keeps the earlier hypothesis, the TLS estimate first).
CliqueResult largest_clique(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, const RobustSolverConfig& cfg,
                            double pair_bound, double& s_hat, const std::vector<double>& alternatives,
                            RegistrationResult& res) {
  const std::size_t N = src.size();
  std::vector<double> scales{s_hat};
  scales.insert(scales.end(), alternatives.begin(), alternatives.end());
  // Every hypothesis's graph in one pass over the pairs: each pair length is computed once, and
  // each row's upper bits are set a word at a time, then mirrored.
  Stopwatch gw;
  std::vector<BitGraph> graphs(scales.size(), BitGraph(N));
  detail::PairRows rows(src, dst);
  for (std::size_t i = 0; i + 1 < N; ++i) {
    rows.row(i);
    for (std::size_t h = 0; h < scales.size(); ++h)
      for (std::size_t w0 = (i + 1) & ~std::size_t{63}; w0 < N; w0 += 64)
        graphs[h].or_row_word(i, w0 >> 6, rows.edge_word(i, w0, scales[h], pair_bound));
  }
  for (BitGraph& g : graphs) g.mirror_upper();
  res.timings.graph_ms += gw.elapsed_ms();
  // The largest clique wins, a tie goes to the earlier hypothesis. The graphs are searched in
  // decreasing order of their core bound, so that a graph that cannot beat the incumbent (by its
  // bound) is not searched at all; the answer is the one of searching them all in order.
  Stopwatch cw;
  std::vector<std::vector<int>> cores(graphs.size());
  std::vector<std::size_t> order(graphs.size());
  std::vector<int> bound(graphs.size(), 0);
  for (std::size_t h = 0; h < graphs.size(); ++h) {
    cores[h] = core_numbers(graphs[h]);
    bound[h] = cores[h].empty() ? 0 : *std::max_element(cores[h].begin(), cores[h].end()) + 1;
    order[h] = h;
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return bound[a] > bound[b]; });
  CliqueResult best;
  std::size_t best_h = graphs.size();
  for (std::size_t h : order) {
    CliqueConfig cc = cfg.clique;
    if (best_h < graphs.size() && !best.vertices.empty())
      cc.must_exceed = best.vertices.size() - (h < best_h ? 1 : 0);
    CliqueResult cr = max_clique(graphs[h], cc, cores[h]);
    const bool wins = best_h == graphs.size() || cr.vertices.size() > best.vertices.size() ||
                      (cr.vertices.size() == best.vertices.size() && h < best_h && !cr.vertices.empty());
    if (wins) {
      best = std::move(cr);
      best_h = h;
    }
  }
  s_hat = scales[best_h];
  res.timings.clique_ms += cw.elapsed_ms();
  return best;
}

/// Least-squares similarity on a subset; in known-scale mode the scale is fixed and t recomputed for it.
bool fit_subset(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, const RobustSolverConfig& cfg,
                const std::vector<int>& idx, Similarity3& out) {
  if (!fit_similarity(src, dst, idx, nullptr, cfg.estimate_scale, out)) return false;
  if (!cfg.estimate_scale) {
    Vec3 ma = Vec3::Zero(), mb = Vec3::Zero();
    for (int i : idx) {
      ma += src[static_cast<std::size_t>(i)];
      mb += dst[static_cast<std::size_t>(i)];
    }
    ma /= static_cast<double>(idx.size());
    mb /= static_cast<double>(idx.size());
    out.s = cfg.known_scale;
    out.t = mb - cfg.known_scale * (out.R * ma);
  }
  return true;
}

/// 6. LS polish on the inliers, then re-selection of every pair within the gate until it settles.
void polish_and_reselect(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, const RobustSolverConfig& cfg,
                         std::vector<int>& inl, Similarity3& T) {
  if (!cfg.polish || inl.size() < 3) return;
  Similarity3 Tp;
  if (fit_subset(src, dst, cfg, inl, Tp)) T = Tp;
  const double gate2 = cfg.noise_bound * cfg.noise_bound * cfg.cbar2;
  for (int it = 0; it < cfg.reselect_iterations; ++it) {
    std::vector<int> sel;
    for (std::size_t i = 0; i < src.size(); ++i)
      if ((dst[i] - T * src[i]).squaredNorm() <= gate2) sel.push_back(static_cast<int>(i));
    if (sel.size() < 3) break;
    const bool same = sel == inl;
    Similarity3 Tn;
    if (!fit_subset(src, dst, cfg, sel, Tn)) break;
    T = Tn;
    inl = sel;
    if (same) break;
  }
}

}  // namespace

RegistrationResult solve_robust(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                                const RobustSolverConfig& cfg) {
  RegistrationResult res;
  Stopwatch total;
  auto fail = [&](RegistrationStatus st, std::string why) {
    res.status = st;
    res.reason = std::move(why);
    res.inliers.clear();
    res.T_target_source = Similarity3::identity();
    res.A_target_source = Affine3::Identity();
    res.scale = 1.0;
    res.timings.total_ms = total.elapsed_ms();
    return res;
  };
  {
    RegistrationStatus st = RegistrationStatus::InvalidInput;
    if (std::string why = check_input(src, dst, cfg, st); !why.empty()) return fail(st, std::move(why));
  }
  const std::size_t N = src.size();
  const double beta = cfg.noise_bound;
  const double cbar = std::sqrt(cfg.cbar2);
  const double pair_bound = 2.0 * beta * cbar;  // bound on | |b_ij| - s|a_ij| |

  // --- 1. scale ---
  Stopwatch sw;
  double s_hat = cfg.estimate_scale ? 1.0 : cfg.known_scale;
  std::vector<double> alternatives;  // other scales to judge by their max clique
  if (cfg.estimate_scale) {
    const bool ok = vote_scale(src, dst, cfg, pair_bound, s_hat, alternatives);
    res.timings.scale_ms = sw.elapsed_ms();
    if (!ok) return fail(RegistrationStatus::ScaleOutOfPrior, "no consistent pair scale inside the prior interval");
  }
  res.voted_scale = s_hat;

  // --- 2. inlier graph and 3. max clique ---
  sw.reset();
  std::vector<int> clique;
  if (cfg.use_clique) {
    CliqueResult best = largest_clique(src, dst, cfg, pair_bound, s_hat, alternatives, res);
    clique = std::move(best.vertices);
    res.clique_optimal = best.optimal;
  } else {
    clique.resize(N);
    std::iota(clique.begin(), clique.end(), 0);
    res.clique_optimal = false;
  }
  res.clique_size = clique.size();
  if (clique.size() < std::max<std::size_t>(3, cfg.min_inliers))
    return fail(RegistrationStatus::NoConsensus,
                "largest consistent set has " + std::to_string(clique.size()) + " correspondences");

  // --- 4. rotation (GNC-TLS on the clique's chain TIMs, targets divided by s) ---
  sw.reset();
  std::vector<Vec3> ta, tb;
  const std::size_t Kc = clique.size();
  ta.reserve(Kc);
  tb.reserve(Kc);
  for (std::size_t k = 0; k < Kc; ++k) {
    const auto i = static_cast<std::size_t>(clique[k]), j = static_cast<std::size_t>(clique[(k + 1) % Kc]);
    ta.push_back(src[j] - src[i]);
    tb.push_back((dst[j] - dst[i]) / s_hat);
  }
  const RotationResult rr = gnc_tls_rotation(ta, tb, 2.0 * beta / s_hat, cfg.gnc_factor, cfg.gnc_max_iterations,
                                             cfg.gnc_cost_threshold);
  res.timings.rotation_ms = sw.elapsed_ms();
  if (!rr.valid) return fail(RegistrationStatus::Degenerate, "rotation estimation failed");

  // --- 5. translation (component-wise TLS on the clique) ---
  sw.reset();
  std::vector<Vec3> ca(Kc), cb(Kc);
  for (std::size_t k = 0; k < Kc; ++k) {
    ca[k] = src[static_cast<std::size_t>(clique[k])];
    cb[k] = dst[static_cast<std::size_t>(clique[k])];
  }
  const TranslationResult tr = tls_translation(ca, cb, s_hat, rr.R, beta * cbar);
  res.timings.translation_ms = sw.elapsed_ms();
  if (!tr.valid) return fail(RegistrationStatus::NoConsensus, "translation estimation failed");
  std::vector<int> inl;
  for (int k : tr.inliers) inl.push_back(clique[static_cast<std::size_t>(k)]);
  Similarity3 T{s_hat, rr.R, tr.t};

  // --- 6. polish and re-selection ---
  sw.reset();
  polish_and_reselect(src, dst, cfg, inl, T);
  res.timings.polish_ms = sw.elapsed_ms();
  std::sort(inl.begin(), inl.end());
  if (inl.size() < std::max<std::size_t>(3, cfg.min_inliers))
    return fail(RegistrationStatus::NoConsensus, "only " + std::to_string(inl.size()) + " final inliers");
  if (collinearity_ratio(src, inl) < cfg.collinear_tolerance)
    return fail(RegistrationStatus::Degenerate, "final inliers are collinear: rotation about their line unobservable");
  if (cfg.estimate_scale && (T.s < cfg.scale_min || T.s > cfg.scale_max))
    return fail(RegistrationStatus::ScaleOutOfPrior, "polished scale " + std::to_string(T.s) + " outside the prior");
  double ss = 0;
  for (int i : inl) ss += (dst[static_cast<std::size_t>(i)] - T * src[static_cast<std::size_t>(i)]).squaredNorm();
  res.rms_residual = std::sqrt(ss / static_cast<double>(inl.size()));
  res.status = RegistrationStatus::Ok;
  res.T_target_source = T;
  res.A_target_source = T.affine();
  res.scale = T.s;
  res.inliers = std::move(inl);
  res.timings.total_ms = total.elapsed_ms();
  return res;
}

}  // namespace frdac::registration
