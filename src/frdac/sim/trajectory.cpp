#include "frdac/sim/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <set>

#include "frdac/core/closest_point.hpp"
#include "frdac/core/mesh_ops.hpp"
#include "frdac/core/rng.hpp"

namespace frdac::sim {

const char* to_string(ReferenceTrajectory::Status s) {
  switch (s) {
    case ReferenceTrajectory::Status::Ok: return "ok";
    case ReferenceTrajectory::Status::BadConfig: return "bad_config";
    case ReferenceTrajectory::Status::NoCandidates: return "no_candidates";
    case ReferenceTrajectory::Status::TooFewRegions: return "too_few_regions";
    case ReferenceTrajectory::Status::FitFailed: return "fit_failed";
    case ReferenceTrajectory::Status::TooCloseToTissue: return "too_close_to_tissue";
  }
  return "unknown";
}

TrajectoryConfig TrajectoryConfig::ref1() {
  TrajectoryConfig c;
  c.ring_centre = Vec3(-0.030, 0.0, 0.050);
  c.ring_radius = 0.020;
  c.offset = 0.010;
  c.min_clearance = 0.0075;
  c.seed = 1;
  return c;
}

TrajectoryConfig TrajectoryConfig::ref2() {
  TrajectoryConfig c;
  c.ring_centre = Vec3(0.035, 0.0, 0.065);
  c.ring_radius = 0.030;
  c.offset = 0.020;
  c.min_clearance = 0.015;
  c.seed = 2;
  return c;
}

namespace {
ReferenceTrajectory attempt(const TriangleMesh& mesh, const std::vector<Vec3>& normals, const TrajectoryConfig& cfg) {
  ReferenceTrajectory res;
  res.offset = cfg.offset;
  if (!validate(mesh).empty() || cfg.n_raw < 3 || cfg.n_full < 1 || !(cfg.ring_radius > 0.0) ||
      !(cfg.view_direction.norm() > 0.0) || !std::isfinite(cfg.offset)) {
    res.reason = "invalid mesh or trajectory config (n_raw >= 3, n_full >= 1, radius > 0, view != 0)";
    return res;
  }
  const Vec3 view = cfg.view_direction.normalized();
  Vec3 e1 = cfg.ring_reference - cfg.ring_reference.dot(view) * view;
  if (!(e1.norm() > 1e-9)) {
    res.reason = "ring_reference is parallel to view_direction";
    return res;
  }
  e1.normalize();
  const Vec3 e2 = view.cross(e1);
  const double cos_face = std::cos(cfg.max_facing_angle_deg * std::numbers::pi / 180.0);
  std::vector<std::size_t> cand;
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    if (-normals[i].dot(view) >= cos_face) cand.push_back(i);
  if (cand.empty()) {
    res.status = ReferenceTrajectory::Status::NoCandidates;
    res.reason = "no vertex faces the view direction";
    return res;
  }
  Rng rng(derive_seed(cfg.seed, 0x7EF));
  std::normal_distribution<double> g(0.0, 1.0);
  std::set<std::size_t> used;
  for (int k = 0; k < cfg.n_raw; ++k) {
    const double ph = 2.0 * std::numbers::pi * k / cfg.n_raw;
    const Vec3 q = cfg.ring_centre + cfg.ring_radius * (std::cos(ph) * e1 + std::sin(ph) * e2) +
                   cfg.selection_jitter * (g(rng) * e1 + g(rng) * e2);
    double best = std::numeric_limits<double>::infinity(), best_depth = 0.0;
    std::size_t best_i = cand.front();
    bool found = false;
    for (std::size_t i : cand) {
      if (used.count(i)) continue;
      const Vec3 d = mesh.vertices[i] - q;
      const double lat = (d - d.dot(view) * view).squaredNorm();
      const double depth = mesh.vertices[i].dot(view);
      if (lat < best - 1e-15 || (std::abs(lat - best) <= 1e-15 && depth < best_depth)) {
        best = lat;
        best_depth = depth;
        best_i = i;
        found = true;
      }
    }
    if (!found) break;
    used.insert(best_i);
    res.raw_vertices.push_back(best_i);
    res.raw_points.push_back(mesh.vertices[best_i]);
    res.raw_labels.push_back(mesh.labels.size() == mesh.vertices.size() ? mesh.labels[best_i] : std::uint8_t{255});
  }
  res.regions = std::set<std::uint8_t>(res.raw_labels.begin(), res.raw_labels.end()).size();
  if (static_cast<int>(res.regions) < cfg.min_regions) {
    res.status = ReferenceTrajectory::Status::TooFewRegions;
    res.reason = "picked vertices cover " + std::to_string(res.regions) + " region(s), need " + std::to_string(cfg.min_regions);
    return res;
  }
  res.circle = fit_circle_3d(res.raw_points);
  if (!res.circle.ok()) {
    res.status = ReferenceTrajectory::Status::FitFailed;
    res.reason = "circle fit failed: " + res.circle.reason;
    return res;
  }
  Vec3 mean_n = Vec3::Zero();
  for (std::size_t i : res.raw_vertices) mean_n += normals[i];
  if (mean_n.dot(res.circle.normal) < 0.0) res.circle.flip_normal();
  res.points_model = sample_circle(res.circle, cfg.n_full, cfg.offset, cfg.repeat_first);
  res.ring_radius = cfg.ring_radius;
  res.status = ReferenceTrajectory::Status::Ok;
  return res;
}
}  // namespace

ReferenceTrajectory make_reference_trajectory(const TriangleMesh& mesh, const TrajectoryConfig& cfg) {
  if (!validate(mesh).empty()) {
    ReferenceTrajectory bad;
    bad.reason = "invalid mesh: " + validate(mesh);
    return bad;
  }
  const std::vector<Vec3> normals =
      mesh.vertex_normals.size() == mesh.vertices.size() ? mesh.vertex_normals : area_weighted_vertex_normals(mesh);
  ReferenceTrajectory last;
  const int n_att = std::max(cfg.max_attempts, 1);
  for (int a = 0; a < n_att; ++a) {
    TrajectoryConfig c = cfg;
    if (a > 0) {
      c.seed = derive_seed(cfg.seed, static_cast<std::uint64_t>(a));
      const int step = (a + 1) / 2;
      c.ring_radius = cfg.ring_radius * (1.0 + ((a % 2) ? -0.1 : 0.1) * step);
      if (!(c.ring_radius > 0.0)) continue;
    }
    ReferenceTrajectory t = attempt(mesh, normals, c);
    t.attempts = a + 1;
    if (!t.ok()) {
      if (t.status == ReferenceTrajectory::Status::BadConfig || t.status == ReferenceTrajectory::Status::NoCandidates) return t;
      last = std::move(t);
      continue;
    }
    const SurfaceDistance sd = surface_distance(t.points_model, mesh);
    t.min_signed_distance = sd.min_signed;
    if (sd.min_signed >= cfg.min_clearance) return t;
    last = std::move(t);
    last.status = ReferenceTrajectory::Status::TooCloseToTissue;
    last.reason = "the circle comes within " + std::to_string(sd.min_signed * 1e3) + " mm of the tissue (clearance " +
                  std::to_string(cfg.min_clearance * 1e3) + " mm) after " + std::to_string(a + 1) + " attempt(s)";
  }
  return last;
}

SurfaceDistance surface_distance(const std::vector<Vec3>& points, const TriangleMesh& mesh) {
  SurfaceDistance out;
  if (points.empty() || mesh.empty()) return out;
  std::vector<Aabb> boxes(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k) boxes[f].extend(mesh.vertices[static_cast<std::size_t>(mesh.triangles[f][k])]);
  const std::vector<Vec3> normals =
      mesh.vertex_normals.size() == mesh.vertices.size() ? mesh.vertex_normals : area_weighted_vertex_normals(mesh);
  out.per_point.resize(points.size());
  out.signed_per_point.resize(points.size());
  out.min = std::numeric_limits<double>::infinity();
  out.min_signed = std::numeric_limits<double>::infinity();
  double sum = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Vec3& p = points[i];
    double best = std::numeric_limits<double>::infinity();
    Vec3 best_q = p, best_n = Vec3::Zero();
    for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
      const Vec3 d = (boxes[f].min - p).cwiseMax(p - boxes[f].max).cwiseMax(0.0);
      if (d.squaredNorm() >= best) continue;
      const Tri& t = mesh.triangles[f];
      const auto r = closest_point_triangle(p, mesh.vertices[static_cast<std::size_t>(t[0])],
                                            mesh.vertices[static_cast<std::size_t>(t[1])],
                                            mesh.vertices[static_cast<std::size_t>(t[2])]);
      if (r.sq_distance < best) {
        best = r.sq_distance;
        best_q = r.point;
        best_n = r.barycentric.x() * normals[static_cast<std::size_t>(t[0])] +
                 r.barycentric.y() * normals[static_cast<std::size_t>(t[1])] +
                 r.barycentric.z() * normals[static_cast<std::size_t>(t[2])];
      }
    }
    const double dist = std::sqrt(best);
    const double sgn = (p - best_q).dot(best_n) < 0.0 ? -1.0 : 1.0;
    out.per_point[i] = dist;
    out.signed_per_point[i] = sgn * dist;
    out.min_signed = std::min(out.min_signed, sgn * dist);
    if (sgn < 0.0) ++out.inside;
    out.min = std::min(out.min, dist);
    out.max = std::max(out.max, dist);
    sum += dist;
  }
  out.mean = sum / static_cast<double>(points.size());
  return out;
}

}  // namespace frdac::sim
