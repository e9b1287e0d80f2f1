/// @file phantom_study.cpp
#include "frdac/bench/phantom_study.hpp"

#include <algorithm>
#include <numeric>
#include <random>

#include "frdac/core/mesh_ops.hpp"
#include "frdac/core/rng.hpp"
#include "frdac/core/timer.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/phantom.hpp"
#include "frdac/registration/affine.hpp"
#include "frdac/registration/features.hpp"
#include "frdac/registration/robust_solver.hpp"
#include "frdac/registration/spatial_grid.hpp"

namespace frdac::bench {

using namespace frdac::nonrigid;

namespace reg = frdac::registration;

StudyModels make_study_models(std::size_t triangles) {
  Stopwatch w;
  StudyModels m;
  phantom::PhantomConfig pc;
  pc.triangles = triangles;
  m.rest = phantom::generate_phantom(pc);
  m.rest_normals = m.rest.vertex_normals.size() == m.rest.vertices.size() ? m.rest.vertex_normals
                                                                          : area_weighted_vertex_normals(m.rest);
  auto state = [&](phantom::Level level, std::vector<Vec3>& v, std::vector<Vec3>& n) {
    phantom::DeformationConfig dc;
    dc.level = level;
    const phantom::Deformation def(m.rest, dc);
    TriangleMesh mesh = def.mesh_at(0.0);
    v = mesh.vertices;
    n = area_weighted_vertex_normals(mesh);
  };
  state(phantom::Level::Inspiration, m.inspiration, m.inspiration_normals);
  state(phantom::Level::Expiration, m.expiration, m.expiration_normals);
  m.generate_ms = w.elapsed_ms();
  return m;
}

namespace {
std::vector<std::size_t> random_subset(std::size_t size, std::size_t n, Rng& rng) {
  std::vector<std::size_t> all(size);
  std::iota(all.begin(), all.end(), std::size_t{0});
  n = std::min(n, size);
  for (std::size_t k = 0; k < n; ++k) {
    std::uniform_int_distribution<std::size_t> U(k, size - 1);
    std::swap(all[k], all[U(rng)]);
  }
  all.resize(n);
  std::sort(all.begin(), all.end());
  return all;
}
}  // namespace

Scenario make_scenario(std::size_t vertices, std::size_t n_s, std::size_t n_m, std::uint64_t seed) {
  Scenario s;
  Rng rng(derive_seed(seed, 11));
  s.model_idx = random_subset(vertices, n_s, rng);
  Rng rng2(derive_seed(seed, 12));
  s.target_idx = random_subset(vertices, n_m, rng2);
  Rng rng3(derive_seed(seed, 13));
  std::normal_distribution<double> G(0.0, 1.0);
  const Vec3 axis = Vec3(G(rng3), G(rng3), G(rng3)).normalized();
  s.T_camera_world.linear() = Eigen::AngleAxisd(0.17 * (0.5 + 0.5 * std::abs(G(rng3))), axis).toRotationMatrix();
  s.T_camera_world.translation() = 0.02 * Vec3(G(rng3), G(rng3), G(rng3)).normalized();
  return s;
}

PointCloud make_cloud(const std::vector<Vec3>& v, const std::vector<Vec3>& n, const std::vector<std::size_t>& idx,
                      const Affine3& T) {
  PointCloud c;
  c.points.reserve(idx.size());
  c.normals.reserve(idx.size());
  for (std::size_t i : idx) {
    c.points.push_back(T * v[i]);
    c.normals.push_back((T.linear() * n[i]).normalized());
  }
  return c;
}

double mean_vertex_error_mm(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  if (a.empty() || a.size() != b.size()) return std::nan("");
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]).norm();
  return 1e3 * s / static_cast<double>(a.size());
}

AffineRun run_affine_pipeline(const PointCloud& model, const PointCloud& target,
                              const std::vector<std::pair<int, int>>* reuse, const AffinePipelineConfig& config) {
  AffineRun r;
  reg::FeatureConfig mf;
  mf.points = reg::FeaturePoints::All;
  mf.normal_radius = config.normal_radius;
  mf.feature_radius = config.feature_radius;
  reg::FeatureConfig tf = mf;
  tf.points = reg::FeaturePoints::Surface;
  Stopwatch online;
  if (reuse) {
    r.pairs = *reuse;  // FPFH_old: no features at all on this round
  } else {
    Stopwatch w;
    const reg::FeatureSet mfeat = reg::compute_fpfh(model.points, &model.normals, mf);
    r.model_features_ms = w.elapsed_ms();
    if (mfeat.size() < 3) {
      r.reason = "model features: " + mfeat.reason;
      return r;
    }
    online.reset();
    Stopwatch wf;
    const reg::FeatureSet tfeat = reg::compute_fpfh(target.points, &target.normals, tf);
    r.target_features_ms = wf.elapsed_ms();
    if (tfeat.size() < 3) {
      r.reason = "target features: " + tfeat.reason;
      return r;
    }
    Stopwatch wm;
    reg::FeatureMatcher matcher;
    matcher.set_model(mfeat);
    const reg::MatchResult m = matcher.match(tfeat, reg::MatchConfig{}, &model.points, &target.points);
    r.match_ms = wm.elapsed_ms();
    for (const auto& c : m.correspondences) r.pairs.emplace_back(c.source, c.target);
  }
  std::vector<Vec3> pa, pb;
  for (const auto& [i, j] : r.pairs) {
    if (i < 0 || j < 0 || static_cast<std::size_t>(i) >= model.size() || static_cast<std::size_t>(j) >= target.size())
      continue;
    pa.push_back(model.points[static_cast<std::size_t>(i)]);
    pb.push_back(target.points[static_cast<std::size_t>(j)]);
  }
  Stopwatch ws;
  const reg::RegistrationResult sr = reg::solve_robust(pa, pb, reg::RobustSolverConfig{});
  r.solve_ms = ws.elapsed_ms();
  if (!sr.ok()) {
    r.reason = std::string("robust solve: ") + reg::to_string(sr.status) + ": " + sr.reason;
    r.online_ms = online.elapsed_ms();
    return r;
  }
  r.S = sr.T_target_source;
  r.A = sr.T_target_source.affine();
  r.inliers = sr.inliers.size();
  if (config.refine_affine) {
    Stopwatch wi;
    reg::SpatialGrid grid;
    grid.build(target.points, 0.01);
    reg::IcpConfig ic;
    ic.iterations = 10;
    ic.gate_start = 0.010;
    ic.gate_end = 0.003;
    ic.back_face_cull = false;
    std::vector<int> idx(model.size());
    std::iota(idx.begin(), idx.end(), 0);
    if (idx.size() > 2000) {
      std::vector<int> sub;
      const double stride = static_cast<double>(idx.size()) / 2000.0;
      for (std::size_t k = 0; k < 2000; ++k) sub.push_back(idx[static_cast<std::size_t>(static_cast<double>(k) * stride)]);
      idx = std::move(sub);
    }
    const reg::IcpResult icp = reg::affine_icp(model.points, model.normals, idx, target.points, grid, r.A, r.S, ic);
    if (icp.ok && reg::check_affine(icp.A, r.S.s, reg::AffineConfig{}).empty()) {
      r.A = icp.A;
      r.affine_applied = true;
    }
    r.icp_ms = wi.elapsed_ms();
  }
  r.ok = true;
  r.online_ms = online.elapsed_ms();
  return r;
}


}  // namespace frdac::bench
