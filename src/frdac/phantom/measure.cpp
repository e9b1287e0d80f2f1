#include "frdac/phantom/measure.hpp"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include "frdac/core/mesh_ops.hpp"

namespace frdac::phantom {

namespace {

// Uniform-grid nearest neighbour (exact): rings of cells until the best is certified.
class NearestGrid {
 public:
  NearestGrid(const std::vector<Vec3>& pts, double cell) : pts_(pts), cell_(cell) {
    for (const auto& p : pts) box_.extend(p);
    dims_ = ((box_.extent() / cell_).array().floor().cast<long>() + 1).matrix();
    const auto n = static_cast<std::size_t>(dims_.prod());
    start_.assign(n + 1, 0);
    std::vector<std::size_t> ids(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      ids[i] = index(cell_of(pts[i]));
      ++start_[ids[i] + 1];
    }
    for (std::size_t c = 0; c < n; ++c) start_[c + 1] += start_[c];
    items_.resize(pts.size());
    std::vector<std::size_t> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < pts.size(); ++i) items_[fill[ids[i]]++] = static_cast<std::uint32_t>(i);
  }

  double nearest(const Vec3& q) const {
    Eigen::Matrix<long, 3, 1> c = ((q - box_.min) / cell_).array().floor().cast<long>().matrix();
    double best2 = std::numeric_limits<double>::infinity();
    // Distance from q to the grid box (cells outside the box are empty).
    const Vec3 outside = (box_.min - q).cwiseMax(q - box_.max).cwiseMax(0.0);
    const long max_ring = dims_.maxCoeff() + 2 + static_cast<long>(std::ceil(outside.norm() / cell_));
    for (long r = 0; r <= max_ring; ++r) {
      for (long z = c.z() - r; z <= c.z() + r; ++z) {
        if (z < 0 || z >= dims_.z()) continue;
        for (long y = c.y() - r; y <= c.y() + r; ++y) {
          if (y < 0 || y >= dims_.y()) continue;
          const bool yz_edge = std::abs(z - c.z()) == r || std::abs(y - c.y()) == r;
          for (long x = c.x() - r; x <= c.x() + r; x += (yz_edge ? 1 : std::max<long>(1, 2 * r))) {
            if (x < 0 || x >= dims_.x()) continue;
            const std::size_t id = index({x, y, z});
            for (std::size_t k = start_[id]; k < start_[id + 1]; ++k)
              best2 = std::min(best2, (pts_[items_[k]] - q).squaredNorm());
          }
        }
      }
      // Everything not yet visited is at least r * cell away from q (q inside its cell).
      if (std::isfinite(best2) && std::sqrt(best2) <= r * cell_) break;
    }
    return std::sqrt(best2);
  }

 private:
  Eigen::Matrix<long, 3, 1> cell_of(const Vec3& p) const {
    Eigen::Matrix<long, 3, 1> c = ((p - box_.min) / cell_).array().floor().cast<long>().matrix();
    return c.cwiseMax(0L).cwiseMin(dims_ - Eigen::Matrix<long, 3, 1>::Ones());
  }
  std::size_t index(const Eigen::Matrix<long, 3, 1>& c) const {
    return static_cast<std::size_t>(c.x() + dims_.x() * (c.y() + dims_.y() * c.z()));
  }
  const std::vector<Vec3>& pts_;
  double cell_;
  Aabb box_;
  Eigen::Matrix<long, 3, 1> dims_;
  std::vector<std::size_t> start_;
  std::vector<std::uint32_t> items_;
};

double mean_nn(const std::vector<Vec3>& obs, const NearestGrid& ref) {
  if (obs.empty()) return 0.0;
  double s = 0.0;
  for (const auto& p : obs) s += ref.nearest(p);
  return s / static_cast<double>(obs.size());
}

}  // namespace

std::vector<Vec3> visible_vertices(const TriangleMesh& mesh, const Aabb& box, const MeasureConfig& cfg) {
  const Vec3 f = cfg.view_direction.normalized();
  const Vec3 helper = std::abs(f.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitX();
  const Vec3 right = f.cross(helper).normalized();
  const Vec3 up = right.cross(f);
  const Vec3 centre = 0.5 * (box.min + box.max);
  // Half extent of the box along f.
  const Vec3 e = 0.5 * box.extent();
  const double half = std::abs(f.x()) * e.x() + std::abs(f.y()) * e.y() + std::abs(f.z()) * e.z();
  const Vec3 cam = centre - (half + cfg.camera_distance) * f;
  const double focal = cfg.camera_distance / cfg.pixel_size;  // [px]
  const std::size_t nv = mesh.vertices.size();
  std::vector<Eigen::Vector3d> proj(nv);  // (u, v, depth)
  double umin = std::numeric_limits<double>::infinity(), vmin = umin, umax = -umin, vmax = -umin;
  for (std::size_t i = 0; i < nv; ++i) {
    const Vec3 d = mesh.vertices[i] - cam;
    const double z = d.dot(f);
    const double u = z > 0.0 ? focal * d.dot(right) / z : 0.0;
    const double v = z > 0.0 ? focal * d.dot(up) / z : 0.0;
    proj[i] = {u, v, z};
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
  }
  const long W = static_cast<long>(std::ceil(umax - umin)) + 3;
  const long H = static_cast<long>(std::ceil(vmax - vmin)) + 3;
  if (W <= 0 || H <= 0 || W * H > 64'000'000L) throw std::invalid_argument("visible_vertices: unreasonable image size");
  std::vector<float> zbuf(static_cast<std::size_t>(W * H), std::numeric_limits<float>::infinity());
  auto px = [&](double u) { return u - umin + 1.0; };
  auto py = [&](double v) { return v - vmin + 1.0; };
  for (const Tri& t : mesh.triangles) {
    const auto& a = proj[static_cast<std::size_t>(t[0])];
    const auto& b = proj[static_cast<std::size_t>(t[1])];
    const auto& c = proj[static_cast<std::size_t>(t[2])];
    if (a.z() <= 0.0 || b.z() <= 0.0 || c.z() <= 0.0) continue;
    const double ax = px(a.x()), ay = py(a.y()), bx = px(b.x()), by = py(b.y()), cx = px(c.x()), cy = py(c.y());
    const double area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
    if (area == 0.0) continue;
    const long x0 = std::max(0L, static_cast<long>(std::floor(std::min({ax, bx, cx}))));
    const long x1 = std::min(W - 1, static_cast<long>(std::ceil(std::max({ax, bx, cx}))));
    const long y0 = std::max(0L, static_cast<long>(std::floor(std::min({ay, by, cy}))));
    const long y1 = std::min(H - 1, static_cast<long>(std::ceil(std::max({ay, by, cy}))));
    for (long y = y0; y <= y1; ++y)
      for (long x = x0; x <= x1; ++x) {
        const double qx = x + 0.5, qy = y + 0.5;
        const double w0 = ((bx - qx) * (cy - qy) - (by - qy) * (cx - qx)) / area;
        const double w1 = ((cx - qx) * (ay - qy) - (cy - qy) * (ax - qx)) / area;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < 0.0 || w1 < 0.0 || w2 < 0.0) continue;
        const auto depth = static_cast<float>(w0 * a.z() + w1 * b.z() + w2 * c.z());
        float& zb = zbuf[static_cast<std::size_t>(y * W + x)];
        zb = std::min(zb, depth);
      }
  }
  const auto normals = area_weighted_vertex_normals(mesh);
  std::vector<Vec3> out;
  out.reserve(nv / 2);
  for (std::size_t i = 0; i < nv; ++i) {
    if (proj[i].z() <= 0.0) continue;
    if (normals[i].dot(cam - mesh.vertices[i]) <= 0.0) continue;  // back-facing
    // Nearest depth in the vertex's pixel and its 4-neighbours (the vertex sits on pixel edges).
    const long x = static_cast<long>(std::floor(px(proj[i].x())));
    const long y = static_cast<long>(std::floor(py(proj[i].y())));
    float zmin = std::numeric_limits<float>::infinity();
    for (long dy = -1; dy <= 1; ++dy)
      for (long dx = -1; dx <= 1; ++dx) {
        if (std::abs(dx) + std::abs(dy) > 1) continue;
        const long xx = x + dx, yy = y + dy;
        if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
        zmin = std::min(zmin, zbuf[static_cast<std::size_t>(yy * W + xx)]);
      }
    if (proj[i].z() <= static_cast<double>(zmin) + cfg.depth_tolerance) out.push_back(mesh.vertices[i]);
  }
  return out;
}

DeformationMeasurement measure_deformation_range(const Deformation& def, const MeasureConfig& cfg) {
  if (!(cfg.rate > 0.0) || !(cfg.duration > 0.0)) throw std::invalid_argument("measure_deformation_range: rate and duration must be > 0");
  if (!(cfg.camera_distance > 0.0) || !(cfg.pixel_size > 0.0)) throw std::invalid_argument("measure_deformation_range: bad camera");
  const TriangleMesh& rest = def.rest();
  const Aabb box = bounding_box(rest.vertices);
  TriangleMesh work;
  work.triangles = rest.triangles;
  auto observe = [&](double c) {
    work.vertices = def.vertices_at_scale(c);
    return cfg.observe ? cfg.observe(work) : visible_vertices(work, box, cfg);
  };
  const std::vector<Vec3> reference = observe(0.0);
  if (reference.empty()) throw std::invalid_argument("measure_deformation_range: the rest surface is not observed");
  // NN grid cell ~ 2x the mean vertex spacing.
  const double cell = std::max(1e-4, 2.0 * std::sqrt(surface_area(rest) / std::max<std::size_t>(1, rest.vertices.size())));
  const NearestGrid grid(reference, cell);
  constexpr double kQuantum = 1e-10;  // [m]
  std::map<long long, double> cache;
  auto D = [&](double c) {
    const long long key = std::llround(c / kQuantum);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    const double d = mean_nn(observe(static_cast<double>(key) * kQuantum), grid);
    cache.emplace(key, d);
    return d;
  };
  DeformationMeasurement m;
  m.reference_points = reference.size();
  m.frames = static_cast<std::size_t>(std::floor(cfg.duration * cfg.rate + 1e-9));
  if (m.frames == 0) m.frames = 1;
  double wmax = 0.0;
  for (double w : def.weights()) wmax = std::max(wmax, std::abs(w));
  m.min_mean = std::numeric_limits<double>::infinity();
  m.max_mean = -m.min_mean;
  for (std::size_t k = 0; k < m.frames; ++k) {
    const double t = cfg.start + static_cast<double>(k) / cfg.rate;
    const double c = def.scale_at(t);
    const double d = D(c);
    m.series.push_back(d);
    m.min_mean = std::min(m.min_mean, d);
    m.max_mean = std::max(m.max_mean, d);
    m.max_displacement = std::max(m.max_displacement, std::abs(c) * wmax);
  }
  m.range = m.max_mean - m.min_mean;
  // Continuous time: the extremes of the scale over the window, sampled at 2 kHz.
  double cmin = std::numeric_limits<double>::infinity(), cmax = -cmin;
  const auto fine = static_cast<std::size_t>(std::ceil(cfg.duration * 2000.0));
  for (std::size_t k = 0; k <= fine; ++k) {
    const double c = def.scale_at(cfg.start + cfg.duration * static_cast<double>(k) / static_cast<double>(fine));
    cmin = std::min(cmin, c);
    cmax = std::max(cmax, c);
  }
  m.true_peak_to_peak = std::abs(D(cmax) - D(cmin));
  m.distinct_states = cache.size();
  return m;
}

double calibrate_amplitude(const TriangleMesh& rest, Level level, double target, const MeasureConfig& cfg, Profile profile,
                           double tolerance) {
  if (level != Level::Slow && level != Level::Fast && level != Level::SuperFast)
    throw std::invalid_argument("calibrate_amplitude: only slow, fast and super-fast are calibrated");
  if (!(target > 0.0)) throw std::invalid_argument("calibrate_amplitude: target must be > 0");
  const std::vector<double> weights = region_weights(rest, DeformationConfig{}.weight_smoothing);
  auto range_for = [&](double a) {
    DeformationConfig dc;
    dc.level = level;
    dc.profile = profile;
    dc.amplitude = a;
    const Deformation d(rest, dc, weights);
    return measure_deformation_range(d, cfg).range;
  };
  double lo = 0.0, hi = 2.0 * target;
  for (int i = 0; i < 20 && range_for(hi) < target; ++i) {
    lo = hi;
    hi *= 2.0;
  }
  while (hi - lo > tolerance) {
    const double mid = 0.5 * (lo + hi);
    if (range_for(mid) < target) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace frdac::phantom
