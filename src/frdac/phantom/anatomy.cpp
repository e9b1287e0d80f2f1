#include "frdac/phantom/anatomy.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>

#include "frdac/core/rng.hpp"

namespace frdac::phantom {

namespace {


// Control points (mm) of the main aorta, valve -> bifurcation, and the radius at each (half the
// published mean CT diameters) [A]; docs/phantom.md, "What the paper gives".
constexpr std::array<std::array<double, 3>, 11> kControl{{{0, 0, 0},
                                                         {-10, -5, 30},
                                                         {-12, 0, 55},     // BCA origin
                                                         {0, 15, 75},      // arch top, LCCA
                                                         {15, 35, 70},     // LSA
                                                         {22, 50, 50},     // isthmus
                                                         {20, 55, 0},
                                                         {12, 50, -100},
                                                         {5, 40, -180},    // hiatus / celiac
                                                         {2, 35, -230},    // renals
                                                         {0, 35, -310}}};  // bifurcation
constexpr std::array<double, 11> kControlRadius{14.9, 15.45, 14.7, 13.5, 13.05, 12.35,
                                                11.6, 11.15, 10.8, 9.7,  7.9};
constexpr int kCpBca = 2, kCpLcca = 3, kCpLsa = 4, kCpIsthmus = 5, kCpHiatus = 8;
constexpr double kT10z = -124.0;
constexpr double kCentrelineSmoothingFwhm = 40.0;  // [mm] [A]; kT10z: hiatus (T12, z = -180) + 2 vertebrae of ~28 mm

struct DenseSample {
  Vec3 p;
  double q;  // control-point parameter: span index + fraction
};

// Centripetal Catmull-Rom (Barry-Goldman) through the control points, densely sampled.
std::vector<DenseSample> catmull_rom(const std::vector<Vec3>& cp, int per_span) {
  const int n = static_cast<int>(cp.size());
  std::vector<Vec3> P;
  P.reserve(cp.size() + 2);
  P.push_back(2.0 * cp[0] - cp[1]);
  P.insert(P.end(), cp.begin(), cp.end());
  P.push_back(2.0 * cp[static_cast<std::size_t>(n - 1)] - cp[static_cast<std::size_t>(n - 2)]);
  std::vector<DenseSample> out;
  for (int s = 0; s < n - 1; ++s) {
    const Vec3& p0 = P[static_cast<std::size_t>(s)];
    const Vec3& p1 = P[static_cast<std::size_t>(s + 1)];
    const Vec3& p2 = P[static_cast<std::size_t>(s + 2)];
    const Vec3& p3 = P[static_cast<std::size_t>(s + 3)];
    const double t0 = 0.0;
    const double t1 = t0 + std::sqrt((p1 - p0).norm());
    const double t2 = t1 + std::sqrt((p2 - p1).norm());
    const double t3 = t2 + std::sqrt((p3 - p2).norm());
    for (int i = 0; i < per_span; ++i) {
      const double u = static_cast<double>(i) / per_span;
      const double t = t1 + u * (t2 - t1);
      const Vec3 a1 = (t1 - t) / (t1 - t0) * p0 + (t - t0) / (t1 - t0) * p1;
      const Vec3 a2 = (t2 - t) / (t2 - t1) * p1 + (t - t1) / (t2 - t1) * p2;
      const Vec3 a3 = (t3 - t) / (t3 - t2) * p2 + (t - t2) / (t3 - t2) * p3;
      const Vec3 b1 = (t2 - t) / (t2 - t0) * a1 + (t - t0) / (t2 - t0) * a2;
      const Vec3 b2 = (t3 - t) / (t3 - t1) * a2 + (t - t1) / (t3 - t1) * a3;
      const Vec3 c = (t2 - t) / (t2 - t1) * b1 + (t - t1) / (t2 - t1) * b2;
      out.push_back({c, s + u});
    }
  }
  out.push_back({cp.back(), static_cast<double>(n - 1)});
  return out;
}

double lerp_table(const std::vector<double>& table, double q) {
  const double qc = std::clamp(q, 0.0, static_cast<double>(table.size() - 1));
  const auto i = std::min(static_cast<std::size_t>(qc), table.size() - 2);
  const double f = qc - static_cast<double>(i);
  return (1.0 - f) * table[i] + f * table[i + 1];
}

double piecewise(const std::vector<std::pair<double, double>>& anchors, double s) {
  if (s <= anchors.front().first) return anchors.front().second;
  if (s >= anchors.back().first) return anchors.back().second;
  for (std::size_t i = 1; i < anchors.size(); ++i)
    if (s <= anchors[i].first) {
      const double len = anchors[i].first - anchors[i - 1].first;
      const double f = len > 0.0 ? (s - anchors[i - 1].first) / len : 1.0;
      return (1.0 - f) * anchors[i - 1].second + f * anchors[i].second;
    }
  return anchors.back().second;
}

// Gaussian smoothing (FWHM) of a sampled function of arc length; ends extended constant.
std::vector<double> smooth_along(const std::vector<double>& values, double step, double fwhm) {
  if (fwhm <= 0.0) return values;
  const double sigma = fwhm / 2.35482;
  const int half = static_cast<int>(std::ceil(3.0 * sigma / step));
  std::vector<double> kernel(static_cast<std::size_t>(2 * half + 1));
  double sum = 0.0;
  for (int i = -half; i <= half; ++i) {
    const double x = i * step / sigma;
    kernel[static_cast<std::size_t>(i + half)] = std::exp(-0.5 * x * x);
    sum += kernel[static_cast<std::size_t>(i + half)];
  }
  const int n = static_cast<int>(values.size());
  std::vector<double> out(values.size());
  for (int j = 0; j < n; ++j) {
    double acc = 0.0;
    for (int i = -half; i <= half; ++i)
      acc += kernel[static_cast<std::size_t>(i + half)] * values[static_cast<std::size_t>(std::clamp(j + i, 0, n - 1))];
    out[static_cast<std::size_t>(j)] = acc / sum;
  }
  return out;
}

std::size_t nearest_sample_with_z(const Vessel& v, double z, std::size_t from) {
  std::size_t best = from;
  double bd = std::numeric_limits<double>::infinity();
  for (std::size_t i = from; i < v.points.size(); ++i) {
    const double d = std::abs(v.points[i].z() - z);
    if (d < bd) {
      bd = d;
      best = i;
    }
  }
  return best;
}

Vessel straight_branch(Region region, const Vec3& a, const Vec3& b, double ra, double rb, double origin_s, double step) {
  Vessel v;
  v.region = region;
  v.origin_arclen = origin_s;
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
  for (int i = 0; i <= n; ++i) {
    const double f = static_cast<double>(i) / n;
    v.points.push_back(a + f * (b - a));
    v.radii.push_back(ra + f * (rb - ra));
    v.arclen.push_back(f * len);
    v.regions.push_back(region);
  }
  return v;
}

double smin(double a, double b, double k, double* wb) {
  const double h = std::max(k - std::abs(a - b), 0.0) / k;
  // Weight of the larger argument in the gradient blend is h/2.
  if (a <= b) {
    *wb = 0.5 * h;
    return a - h * h * k * 0.25;
  }
  *wb = 1.0 - 0.5 * h;
  return b - h * h * k * 0.25;
}

/// The main aorta's dense centreline: the spline through the control points, re-parametrised
/// uniformly at 0.25 mm and smoothed by a Gaussian with odd reflection at the ends (keeps the end
/// points and end tangents).
std::vector<DenseSample> smoothed_centreline(const std::vector<Vec3>& cp) {
  const auto dense = catmull_rom(cp, 400);
  std::vector<double> cum0(dense.size(), 0.0);
  for (std::size_t i = 1; i < dense.size(); ++i) cum0[i] = cum0[i - 1] + (dense[i].p - dense[i - 1].p).norm();
  const double ds = 0.25;
  std::vector<DenseSample> uni;
  std::size_t jj = 0;
  for (double s = 0.0; s <= cum0.back(); s += ds) {
    while (jj + 2 < dense.size() && cum0[jj + 1] < s) ++jj;
    const double seg = cum0[jj + 1] - cum0[jj];
    const double f = seg > 0.0 ? std::clamp((s - cum0[jj]) / seg, 0.0, 1.0) : 0.0;
    uni.push_back({(1.0 - f) * dense[jj].p + f * dense[jj + 1].p, (1.0 - f) * dense[jj].q + f * dense[jj + 1].q});
  }
  const double sigma = kCentrelineSmoothingFwhm / 2.35482;
  const int half = static_cast<int>(std::ceil(3.0 * sigma / ds));
  const int n = static_cast<int>(uni.size());
  std::vector<DenseSample> sm(uni.size());
  for (int i = 0; i < n; ++i) {
    Vec3 acc = Vec3::Zero();
    double wsum = 0.0;
    for (int k = -half; k <= half; ++k) {
      const double w = std::exp(-0.5 * std::pow(k * ds / sigma, 2));
      int j2 = i + k;
      Vec3 p;
      if (j2 < 0) p = 2.0 * uni.front().p - uni[static_cast<std::size_t>(std::min(-j2, n - 1))].p;
      else if (j2 >= n) p = 2.0 * uni.back().p - uni[static_cast<std::size_t>(std::max(2 * (n - 1) - j2, 0))].p;
      else p = uni[static_cast<std::size_t>(j2)].p;
      acc += w * p;
      wsum += w;
    }
    sm[static_cast<std::size_t>(i)] = {acc / wsum, uni[static_cast<std::size_t>(i)].q};
  }
  return sm;
}

}  // namespace

Anatomy build_anatomy(std::uint64_t seed, double step) {
  std::vector<Vec3> cp;
  std::vector<double> cr;
  for (std::size_t i = 0; i < kControl.size(); ++i) {
    cp.emplace_back(kControl[i][0], kControl[i][1], kControl[i][2]);
    cr.push_back(kControlRadius[i]);
  }
  std::array<Vec3, 3> arch_ends{Vec3(-25, 5, 120), Vec3(5, 20, 135), Vec3(30, 40, 125)};
  if (seed != 0) {
    Rng rng(derive_seed(seed, 0x5a17));
    std::normal_distribution<double> n01(0.0, 1.0);
    for (std::size_t i = 1; i < cp.size(); ++i) cp[i] += 1.5 * Vec3(n01(rng), n01(rng), n01(rng));
    for (auto& r : cr) r *= 1.0 + 0.03 * n01(rng);
    for (auto& e : arch_ends) e += 3.0 * Vec3(n01(rng), n01(rng), n01(rng));
  }

  // Main aorta: spline, smoothed (the control points make a tight kink at the arch top,
  // bend radius ~17 mm for a 13.6 mm lumen, which would fold under outward offsets), then
  // arc-length resampling.
  auto dense = smoothed_centreline(cp);
  std::vector<double> cum(dense.size(), 0.0);
  for (std::size_t i = 1; i < dense.size(); ++i) cum[i] = cum[i - 1] + (dense[i].p - dense[i - 1].p).norm();
  Vessel main;
  main.region = Region::AA;
  std::vector<double> qs;
  const double total = cum.back();
  std::size_t j = 0;
  for (double s = 0.0;; s += step) {
    const double sc = std::min(s, total);
    while (j + 1 < dense.size() - 1 && cum[j + 1] < sc) ++j;
    const double seg = cum[j + 1] - cum[j];
    const double f = seg > 0.0 ? (sc - cum[j]) / seg : 0.0;
    main.points.push_back((1.0 - f) * dense[j].p + f * dense[j + 1].p);
    qs.push_back((1.0 - f) * dense[j].q + f * dense[j + 1].q);
    main.arclen.push_back(sc);
    if (sc >= total) break;
  }
  std::vector<double> raw_r(qs.size());
  for (std::size_t i = 0; i < qs.size(); ++i) raw_r[i] = lerp_table(cr, qs[i]);
  main.radii = smooth_along(raw_r, step, 10.0);

  auto sample_of_cp = [&](int c) {
    std::size_t best = 0;
    double bd = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < qs.size(); ++i)
      if (std::abs(qs[i] - c) < bd) {
        bd = std::abs(qs[i] - c);
        best = i;
      }
    return best;
  };
  const std::size_t i_bca = sample_of_cp(kCpBca), i_lcca = sample_of_cp(kCpLcca), i_lsa = sample_of_cp(kCpLsa);
  const std::size_t i_isth = sample_of_cp(kCpIsthmus), i_hiatus = sample_of_cp(kCpHiatus);
  const std::size_t i_t10 = nearest_sample_with_z(main, kT10z, i_isth);
  const std::size_t i_celiac = nearest_sample_with_z(main, -190.0, i_isth);
  const std::size_t i_sma = nearest_sample_with_z(main, -210.0, i_isth);
  const std::size_t i_renal = nearest_sample_with_z(main, -225.0, i_isth);
  const double s_arch_end = main.arclen[i_lsa] + 10.0;
  for (std::size_t i = 0; i < main.points.size(); ++i) {
    const double s = main.arclen[i];
    Region r = Region::ABD;
    if (i < i_bca) r = Region::AA;
    else if (s < s_arch_end) r = Region::ARCH;
    else if (i < i_hiatus) r = Region::DTA;
    main.regions.push_back(r);
  }

  Anatomy an;
  an.weight_anchors = {{0.0, 0.74},
                       {main.arclen[sample_of_cp(1)], 0.74},
                       {main.arclen[i_bca], 1.00},
                       {main.arclen[i_lcca], 0.96},
                       {main.arclen[i_lsa], 0.93},
                       {main.arclen[i_t10], 0.41},
                       {main.arclen[i_hiatus], 0.11},
                       {main.arclen[i_renal], 0.11},
                       {total, 0.08}};
  an.vessels.reserve(8);
  an.vessels.push_back(main);
  const Vessel& m = main;
  auto r_at = [&](std::size_t i) { return m.radii[i]; };
  const double bstep = 2.0;
  an.vessels.push_back(straight_branch(Region::BCA, m.points[i_bca], arch_ends[0], 6.05, 5.6, m.arclen[i_bca], bstep));
  an.vessels.push_back(straight_branch(Region::LCCA, m.points[i_lcca], arch_ends[1], 4.15, 3.9, m.arclen[i_lcca], bstep));
  an.vessels.push_back(straight_branch(Region::LSA, m.points[i_lsa], arch_ends[2], 5.2, 4.8, m.arclen[i_lsa], bstep));
  const Vec3 ant(0, -1, 0);
  an.vessels.push_back(straight_branch(Region::CELIAC, m.points[i_celiac], m.points[i_celiac] + (r_at(i_celiac) + 15.0) * ant,
                                       3.3, 3.1, m.arclen[i_celiac], bstep));
  const Vec3 sma_dir = Vec3(0, -1, -0.6).normalized();
  an.vessels.push_back(straight_branch(Region::SMA, m.points[i_sma], m.points[i_sma] + (r_at(i_sma) + 35.0) * sma_dir, 3.5,
                                       3.2, m.arclen[i_sma], bstep));
  an.vessels.push_back(straight_branch(Region::RENAL_L, m.points[i_renal], m.points[i_renal] + (r_at(i_renal) + 35.0) * Vec3(1, 0, 0),
                                       2.75, 2.5, m.arclen[i_renal], bstep));
  an.vessels.push_back(straight_branch(Region::RENAL_R, m.points[i_renal], m.points[i_renal] + (r_at(i_renal) + 35.0) * Vec3(-1, 0, 0),
                                       2.75, 2.5, m.arclen[i_renal], bstep));
  return an;
}

double main_weight(const Anatomy& anatomy, double s, double smoothing_mm) {
  const auto& a = anatomy.weight_anchors;
  if (smoothing_mm <= 0.0) return piecewise(a, s);
  const double sigma = smoothing_mm / 2.35482;
  const double lo = a.front().first, hi = a.back().first;
  double acc = 0.0, sum = 0.0;
  for (int i = -24; i <= 24; ++i) {
    const double x = i / 8.0;  // in sigmas, +-3
    const double g = std::exp(-0.5 * x * x);
    acc += g * piecewise(a, std::clamp(s + x * sigma, lo, hi));
    sum += g;
  }
  return acc / sum;
}

// -----------------------------------------------------------------------------------------------

AortaSdf::AortaSdf(const Anatomy& anatomy, double fillet_mm, double band_mm, double segment_step_mm)
    : num_vessels_(static_cast<int>(anatomy.vessels.size())), k_(fillet_mm), band_(band_mm) {
  double rmax = 0.0;
  for (int vi = 0; vi < num_vessels_; ++vi) {
    const Vessel& v = anatomy.vessels[static_cast<std::size_t>(vi)];
    std::vector<std::size_t> idx{0};
    double last = 0.0;
    for (std::size_t i = 1; i + 1 < v.points.size(); ++i)
      if (v.arclen[i] - last >= segment_step_mm - 1e-9) {
        idx.push_back(i);
        last = v.arclen[i];
      }
    idx.push_back(v.points.size() - 1);
    for (std::size_t s = 0; s + 1 < idx.size(); ++s) {
      const std::size_t i0 = idx[s], i1 = idx[s + 1];
      Segment g;
      g.a = v.points[i0];
      g.ab = v.points[i1] - v.points[i0];
      g.ra = v.radii[i0];
      g.dr = v.radii[i1] - v.radii[i0];
      const double l2 = g.ab.squaredNorm();
      g.inv_len2 = l2 > 0.0 ? 1.0 / l2 : 0.0;
      g.vessel = vi;
      g.region_a = v.regions[i0];
      g.region_b = v.regions[i1];
      segments_.push_back(g);
    }
    for (std::size_t i = 0; i < v.points.size(); ++i) {
      bounds_.extend(v.points[i] - Vec3::Constant(v.radii[i]));
      bounds_.extend(v.points[i] + Vec3::Constant(v.radii[i]));
      rmax = std::max(rmax, v.radii[i]);
    }
  }
  const double reach = band_ + k_;
  origin_ = bounds_.min - Vec3::Constant(reach + cell_);
  const Vec3 ext = bounds_.max + Vec3::Constant(reach + cell_) - origin_;
  nx_ = static_cast<int>(std::ceil(ext.x() / cell_));
  ny_ = static_cast<int>(std::ceil(ext.y() / cell_));
  nz_ = static_cast<int>(std::ceil(ext.z() / cell_));
  const std::size_t ncell = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_) * static_cast<std::size_t>(nz_);
  std::vector<std::vector<std::uint32_t>> lists(ncell);
  for (std::size_t si = 0; si < segments_.size(); ++si) {
    const Segment& g = segments_[si];
    const double r = std::max(g.ra, g.ra + g.dr) + reach;
    const Vec3 lo = g.a.cwiseMin(g.a + g.ab) - Vec3::Constant(r);
    const Vec3 hi = g.a.cwiseMax(g.a + g.ab) + Vec3::Constant(r);
    auto ci = [&](double v, double o, int n) { return std::clamp(static_cast<int>(std::floor((v - o) / cell_)), 0, n - 1); };
    for (int z = ci(lo.z(), origin_.z(), nz_); z <= ci(hi.z(), origin_.z(), nz_); ++z)
      for (int y = ci(lo.y(), origin_.y(), ny_); y <= ci(hi.y(), origin_.y(), ny_); ++y)
        for (int x = ci(lo.x(), origin_.x(), nx_); x <= ci(hi.x(), origin_.x(), nx_); ++x)
          lists[static_cast<std::size_t>(x) + static_cast<std::size_t>(nx_) * (static_cast<std::size_t>(y) + static_cast<std::size_t>(ny_) * static_cast<std::size_t>(z))]
              .push_back(static_cast<std::uint32_t>(si));
  }
  cell_start_.assign(ncell + 1, 0);
  for (std::size_t c = 0; c < ncell; ++c) cell_start_[c + 1] = cell_start_[c] + static_cast<std::uint32_t>(lists[c].size());
  cell_items_.reserve(cell_start_.back());
  for (const auto& l : lists) cell_items_.insert(cell_items_.end(), l.begin(), l.end());
  (void)rmax;
}

double AortaSdf::eval(const Vec3& p, Vec3* gradient, int* vessel, Region* region) const {
  const int cx = static_cast<int>(std::floor((p.x() - origin_.x()) / cell_));
  const int cy = static_cast<int>(std::floor((p.y() - origin_.y()) / cell_));
  const int cz = static_cast<int>(std::floor((p.z() - origin_.z()) / cell_));
  auto outside = [&]() {
    if (gradient) {
      const Vec3 c = 0.5 * (bounds_.min + bounds_.max);
      *gradient = (p - c).normalized();
    }
    if (vessel) *vessel = -1;
    if (region) *region = Region::UNKNOWN;
    return band_;
  };
  if (cx < 0 || cy < 0 || cz < 0 || cx >= nx_ || cy >= ny_ || cz >= nz_) return outside();
  const std::size_t cid = static_cast<std::size_t>(cx) + static_cast<std::size_t>(nx_) * (static_cast<std::size_t>(cy) + static_cast<std::size_t>(ny_) * static_cast<std::size_t>(cz));
  const std::uint32_t b = cell_start_[cid], e = cell_start_[cid + 1];
  if (b == e) return outside();

  double acc = std::numeric_limits<double>::infinity();
  Vec3 acc_g = Vec3::Zero();
  int best_vessel = -1;
  double best_vessel_d = std::numeric_limits<double>::infinity();
  Region best_region = Region::UNKNOWN;

  int cur = -1;
  double vd = std::numeric_limits<double>::infinity();
  Vec3 vg = Vec3::Zero();
  Region vr = Region::UNKNOWN;
  auto flush = [&]() {
    if (cur < 0) return;
    if (vd < best_vessel_d) {
      best_vessel_d = vd;
      best_vessel = cur;
      best_region = vr;
    }
    if (!std::isfinite(acc)) {
      acc = vd;
      acc_g = vg;
    } else {
      double wb = 0.0;
      const double r = smin(acc, vd, k_, &wb);
      acc_g = (1.0 - wb) * acc_g + wb * vg;
      acc = r;
    }
  };
  for (std::uint32_t it = b; it < e; ++it) {
    const Segment& g = segments_[cell_items_[it]];
    if (g.vessel != cur) {
      flush();
      cur = g.vessel;
      vd = std::numeric_limits<double>::infinity();
    }
    const Vec3 ap = p - g.a;
    const double t = std::clamp(ap.dot(g.ab) * g.inv_len2, 0.0, 1.0);
    const Vec3 diff = ap - t * g.ab;
    const double dist = diff.norm();
    const double d = dist - (g.ra + t * g.dr);
    if (d < vd) {
      vd = d;
      if (gradient) {
        vg = dist > 0.0 ? Vec3(diff / dist) : Vec3::UnitX();
        if (t > 0.0 && t < 1.0) vg -= g.dr * g.inv_len2 * g.ab;
      }
      vr = t < 0.5 ? g.region_a : g.region_b;
    }
  }
  flush();
  if (gradient) *gradient = acc_g;
  if (vessel) *vessel = best_vessel;
  if (region) *region = best_region;
  return std::clamp(acc, -band_, band_);
}

Vec3 AortaSdf::project(const Vec3& p, int iterations) const {
  Vec3 x = p;
  for (int i = 0; i < iterations; ++i) {
    Vec3 g;
    const double d = eval(x, &g);
    const double g2 = g.squaredNorm();
    if (g2 < 1e-12 || std::abs(d) >= band_) break;
    x -= d * g / g2;
    if (std::abs(d) < 1e-7) break;
  }
  return x;
}

}  // namespace frdac::phantom
