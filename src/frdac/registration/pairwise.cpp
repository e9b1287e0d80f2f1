#include "frdac/registration/pairwise.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <functional>
#include <numbers>
#include <nlohmann/json.hpp>
#include <tuple>
#include <utility>

#include "frdac/core/downsample.hpp"
#include "frdac/core/timer.hpp"
#include "frdac/registration/features.hpp"
#include "frdac/registration/open3d_baselines.hpp"
#include "frdac/registration/spatial_grid.hpp"

namespace frdac::registration {
namespace {

bool positive_or_zero(double x) { return std::isfinite(x) && x >= 0.0; }

PointCloud downsampled(const PointCloud& in, double voxel) {
  if (voxel <= 0.0) return in;
  const std::vector<int> keep = grid_subsample(in.points, voxel);
  return select(in, std::vector<std::size_t>(keep.begin(), keep.end()));  // normals follow
}

TrackerConfig tracker_config(const PairwiseConfig& c) {
  TrackerConfig t;
  if (c.length_scale > 0.0) {  // the study's geometry, scaled to the user's
    const double k = c.length_scale / kStudyLength;
    for (FeatureConfig* f : {&t.model_features, &t.camera_features}) {
      f->normal_radius *= k;
      f->feature_radius *= k;
      f->surface_spacing *= k;
    }
    t.solver.noise_bound *= k;
    for (IcpConfig* icp : {&t.first_icp, &t.frame_icp}) {
      icp->gate_start *= k;
      icp->gate_end *= k;
    }
    t.affine_guard.gate *= k;
    t.reuse_gate *= k;
    t.reuse_inlier_bound *= k;
    t.max_rms *= k;
    t.coverage_gate *= k;
  }
  if (c.normal_radius > 0.0) t.model_features.normal_radius = t.camera_features.normal_radius = c.normal_radius;
  if (c.fpfh_radius > 0.0) t.model_features.feature_radius = t.camera_features.feature_radius = c.fpfh_radius;
  if (c.noise_bound > 0.0) t.solver.noise_bound = c.noise_bound;
  t.solver.estimate_scale = c.scale;
  t.solver.known_scale = 1.0;
  t.solver.scale_min = c.scale_min;
  t.solver.scale_max = c.scale_max;
  t.solver.seed = c.seed;
  t.match.seed = c.seed;
  t.refine_affine = c.affine;
  t.model_views = c.model_views;
  t.camera_features.viewpoint = c.viewpoint;
  t.first_icp.viewpoint = c.viewpoint;
  t.frame_icp.viewpoint = c.viewpoint;
  return t;
}

/// Fitness and RMSE of the map T over the (downsampled) source against the target (feature mode):
/// the share of source points whose nearest target point lies within `bound`, and their RMS.
std::pair<double, double> fitness_rmse(const Affine3& T, const PointCloud& source, const PointCloud& target,
                                       double bound) {
  SpatialGrid grid;
  grid.build(target.points, bound);
  std::size_t within = 0;
  double sum2 = 0.0;
  for (const Vec3& p : source.points) {
    double d2 = 0.0;
    if (grid.nearest(T * p, bound, &d2) >= 0) {
      ++within;
      sum2 += d2;
    }
  }
  const double fitness = source.empty() ? 0.0 : static_cast<double>(within) / static_cast<double>(source.size());
  return {fitness, within > 0 ? std::sqrt(sum2 / static_cast<double>(within)) : 0.0};
}

/// The same over pairs i -> i (correspondence mode).
std::pair<double, double> pair_fitness_rmse(const Affine3& T, const std::vector<Vec3>& src,
                                            const std::vector<Vec3>& dst, double bound) {
  std::size_t within = 0;
  double sum2 = 0.0;
  for (std::size_t i = 0; i < src.size(); ++i) {
    const double d2 = (T * src[i] - dst[i]).squaredNorm();
    if (d2 <= bound * bound) {
      ++within;
      sum2 += d2;
    }
  }
  const double fitness = src.empty() ? 0.0 : static_cast<double>(within) / static_cast<double>(src.size());
  return {fitness, within > 0 ? std::sqrt(sum2 / static_cast<double>(within)) : 0.0};
}

}  // namespace

std::string validate(const PairwiseConfig& c) {
  if (!positive_or_zero(c.voxel)) return "voxel must be finite and >= 0";
  if (!positive_or_zero(c.normal_radius)) return "normal_radius must be finite and >= 0";
  if (!positive_or_zero(c.fpfh_radius)) return "fpfh_radius must be finite and >= 0";
  if (!positive_or_zero(c.noise_bound)) return "noise_bound must be finite and >= 0";
  if (!(std::isfinite(c.scale_min) && std::isfinite(c.scale_max) && c.scale_min > 0.0 && c.scale_min <= c.scale_max))
    return "the scale prior must satisfy 0 < scale_min <= scale_max (finite)";
  if (!c.viewpoint.allFinite()) return "viewpoint must be finite";
  if (!positive_or_zero(c.length_scale)) return "length_scale must be finite and >= 0";
  if (c.model_views < 0 || c.model_views > 26) return "model_views must be in [0, 26]";
  return {};
}

namespace {

PairwiseResult register_correspondences(const std::vector<Vec3>& src, const std::vector<Vec3>& dst,
                                        const PairwiseConfig& c, const Stopwatch& total) {
  PairwiseResult out;
  out.source_points = src.size();
  out.target_points = dst.size();
  out.correspondences = src.size();
  if (src.size() != dst.size()) {
    out.reason = "correspondence mode needs as many target points as source points (" + std::to_string(src.size()) +
                 " vs " + std::to_string(dst.size()) + ")";
    out.timing_ms.total = total.elapsed_ms();
    return out;
  }
  RobustSolverConfig sc = tracker_config(c).solver;
  const RegistrationResult r = solve_robust(src, dst, sc);
  out.timing_ms.solve = r.timings.total_ms;
  out.timing_ms.solver = r.timings;
  out.inliers = r.inliers.size();
  out.max_clique = r.clique_size;
  out.status = to_string(r.status);
  out.reason = r.reason;
  out.ok = r.ok();
  if (out.ok) {
    out.similarity = r.T_target_source;
    out.T_target_source = r.T_target_source.affine();
    std::tie(out.fitness, out.rmse_m) = pair_fitness_rmse(out.T_target_source, src, dst, sc.noise_bound);
  }
  out.timing_ms.total = total.elapsed_ms();
  return out;
}

}  // namespace

namespace {

/// What a bench of the same run needs from the feature mode: the downsampled clouds and the tracker
/// (its features and putative pairs).
using AfterFeatureRound =
    std::function<void(const PointCloud& source, const PointCloud& target, const RegistrationTracker& tracker)>;

PairwiseResult register_pair_impl(const PointCloud& source_in, const PointCloud& target_in,
                                  const PairwiseConfig& config, const AfterFeatureRound& after) {
  if (const std::string why = validate(config); !why.empty()) throw std::invalid_argument("register: " + why);
  Stopwatch total;
  PairwiseResult out;
  auto fail = [&](const std::string& status, const std::string& why) {
    out.ok = false;
    out.status = status;
    out.reason = why;
    out.timing_ms.total = total.elapsed_ms();
    return out;
  };
  if (const std::string why = validate(source_in); !why.empty()) return fail("invalid_input", "source: " + why);
  if (const std::string why = validate(target_in); !why.empty()) return fail("invalid_input", "target: " + why);
  if (config.correspondences) return register_correspondences(source_in.points, target_in.points, config, total);
  const PointCloud source = downsampled(source_in, config.voxel);
  const PointCloud target = downsampled(target_in, config.voxel);
  out.source_points = source.size();
  out.target_points = target.size();
  const TrackerConfig tcfg = tracker_config(config);
  if (source.size() < tcfg.min_camera_points || target.size() < tcfg.min_camera_points)
    return fail("invalid_input", "too few points after downsampling (source " + std::to_string(source.size()) +
                                     ", target " + std::to_string(target.size()) + "; at least " +
                                     std::to_string(tcfg.min_camera_points) + " each)");

  // FPFH radii are absolute lengths: two clouds' features match only near scale 1. With the scale
  // estimated, a failed round is tried again on the source scaled by k (its radii, relative to its
  // shape, change by 1/k), nearest k first; the first that registers is composed with its k.
  std::vector<double> ks{1.0};
  if (config.scale && config.scale_search)
    ks.insert(ks.end(), {std::numbers::sqrt2, 1.0 / std::numbers::sqrt2, 2.0, 0.5});
  std::string first_status, first_reason;
  std::tuple<std::size_t, std::size_t, double> first_counts{0, 0, 0.0};
  for (const double k : ks) {
    PointCloud src_k = source;
    for (Vec3& p : src_k.points) p *= k;
    TrackerConfig tk = tcfg;
    tk.solver.scale_min = tcfg.solver.scale_min / k;
    tk.solver.scale_max = tcfg.solver.scale_max / k;
    RegistrationTracker tracker(src_k, tk);
    if (!tracker.model_reason().empty()) {
      if (k == 1.0) return fail("invalid_input", "source: " + tracker.model_reason());
      continue;
    }
    const TrackingResult r = tracker.update(target);
    const FeatureSet& mf = tracker.model_features();
    const FeatureSet& cf = tracker.last_camera_features();
    out.timing_ms.normals += mf.normals_ms + cf.normals_ms;
    out.timing_ms.fpfh += mf.fpfh_ms + cf.fpfh_ms;
    out.timing_ms.matching += r.timings.match_ms;
    const StageTimings& t = r.timings;
    out.timing_ms.solve += t.scale_ms + t.graph_ms + t.clique_ms + t.rotation_ms + t.translation_ms + t.polish_ms;
    out.timing_ms.solver = t;
    out.timing_ms.refine += t.affine_ms;
    out.correspondences = r.correspondences;
    out.inliers = r.inliers;
    out.icp_rms_m = r.icp_rms;
    out.source_scale_tried = k;
    if (k == 1.0 && after) after(source, target, tracker);  // the baselines see the plain problem
    if (r.status == TrackStatus::Failed) {
      if (k == 1.0) {
        first_status = to_string(r.detail);
        first_reason = r.reason;
        first_counts = {r.correspondences, r.inliers, r.icp_rms};
      }
      continue;
    }
    out.ok = true;
    out.status = to_string(RegistrationStatus::Ok);
    out.T_target_source = r.T_camera_model * Eigen::Scaling(k);
    out.similarity = r.S_camera_model;
    out.similarity.s *= k;
    out.affine_applied = r.affine_applied;
    break;
  }
  if (!out.ok) {  // report the round at scale 1 (the search's times stay summed)
    std::tie(out.correspondences, out.inliers, out.icp_rms_m) = first_counts;
    out.source_scale_tried = 1.0;
    return fail(first_status, first_reason + (ks.size() > 1 ? " (also at source scales 1.41, 0.71, 2, 0.5)" : ""));
  }

  std::tie(out.fitness, out.rmse_m) = fitness_rmse(out.T_target_source, source, target, tcfg.solver.noise_bound);
  out.timing_ms.total = total.elapsed_ms();
  return out;
}

/// The rotation part of an affine map (the polar factor of its linear part).
Mat3 rotation_of(const Affine3& A) {
  Eigen::JacobiSVD<Mat3> svd(A.linear(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

/// A baseline's answer, held to ours' rules: finite, and its scale inside the prior (a collapsed
/// map, scale ~0, would otherwise score a perfect fitness).
PairwiseBaseline baseline_entry(const std::string& method, const baselines::BaselineResult& b,
                                const std::function<std::pair<double, double>(const Affine3&)>& score,
                                const PairwiseConfig& config) {
  PairwiseBaseline e;
  e.method = method;
  const double s = std::cbrt(b.T_target_source.topLeftCorner<3, 3>().determinant());
  const bool finite = b.T_target_source.allFinite();
  const bool in_prior = !config.scale || (s >= config.scale_min && s <= config.scale_max);
  e.ok = b.ok && finite && in_prior;
  e.reason = !b.ok ? b.reason : !finite ? "non-finite transform" : !in_prior ? "scale " + std::to_string(s) + " outside the prior" : "";
  e.solve_ms = b.ms;
  if (e.ok) {
    e.T_target_source.matrix() = b.T_target_source;
    std::tie(e.fitness, e.rmse_m) = score(e.T_target_source);
  }
  return e;
}

}  // namespace

PairwiseResult register_pair(const PointCloud& source, const PointCloud& target, const PairwiseConfig& config) {
  return register_pair_impl(source, target, config, {});
}

PairwiseBench bench_pair(const PointCloud& source_in, const PointCloud& target_in, const PairwiseConfig& config) {
  PairwiseBench bench;
  bench.open3d = baselines::open3d_available();
  const TrackerConfig tcfg = tracker_config(config);
  const double bound = tcfg.solver.noise_bound;
  baselines::RansacParams rp;
  rp.max_correspondence_distance = 2.0 * bound;
  rp.with_scaling = config.scale;
  if (bench.open3d) baselines::set_open3d_threads(1);
  const int seed = static_cast<int>(config.seed % 2147483647u);
  if (config.correspondences) {
    bench.ours = register_pair(source_in, target_in, config);
    if (bench.open3d && source_in.size() == target_in.size() && source_in.size() >= 3) {
      std::vector<std::pair<int, int>> pairs;
      for (std::size_t i = 0; i < source_in.size(); ++i) pairs.emplace_back(static_cast<int>(i), static_cast<int>(i));
      auto score = [&](const Affine3& T) { return pair_fitness_rmse(T, source_in.points, target_in.points, bound); };
      rp.mutual_filter = false;
      baselines::set_open3d_seed(seed);
      bench.baselines.push_back(baseline_entry(
          "open3d_ransac_correspondences",
          baselines::ransac_correspondences(source_in.points, target_in.points, pairs, rp), score, config));
      bench.baselines.push_back(baseline_entry(
          "open3d_fgr_correspondences", baselines::fgr_correspondences(source_in.points, target_in.points, pairs),
          score, config));
    }
  } else {
    // What the baselines get, copied from ours' run; they run after it, so ours' times are its own.
    PointCloud source, target;
    std::vector<Vec3> cam;
    FeatureSet mf, cf;
    std::vector<std::pair<int, int>> pairs;
    bench.ours = register_pair_impl(source_in, target_in, config,
                                    [&](const PointCloud& s, const PointCloud& t, const RegistrationTracker& tracker) {
                                      source = s;
                                      target = t;
                                      cam = tracker.last_camera_points();
                                      mf = tracker.model_features();
                                      cf = tracker.last_camera_features();
                                      pairs = tracker.last_pairs();
                                    });
    if (bench.open3d && !source.empty()) {
      auto score = [&](const Affine3& T) { return fitness_rmse(T, source, target, bound); };
      baselines::BaselineResult none;
      none.reason = "fewer than 3 features or pairs on a side: not run";
      const bool features = mf.size() >= 3 && cf.size() >= 3;
      baselines::set_open3d_seed(seed);
      bench.baselines.push_back(baseline_entry(
          "open3d_ransac_features", features ? baselines::ransac_features(source.points, mf, cam, cf, rp) : none,
          score, config));
      bench.baselines.push_back(baseline_entry(
          "open3d_fgr_features", features ? baselines::fgr_features(source.points, mf, cam, cf) : none, score, config));
      baselines::RansacParams rc = rp;
      rc.mutual_filter = false;
      baselines::set_open3d_seed(seed);
      bench.baselines.push_back(baseline_entry(
          "open3d_ransac_correspondences",
          pairs.size() >= 3 ? baselines::ransac_correspondences(source.points, cam, pairs, rc) : none, score, config));
    }
  }
  if (!bench.open3d) bench.open3d_reason = "the Open3D baselines are not in this build (FRDAC_WITH_BASELINES, Open3D)";
  const Mat3 R_ours = rotation_of(bench.ours.T_target_source);
  for (PairwiseBaseline& e : bench.baselines)
    if (e.ok && bench.ours.ok) {
      e.rotation_to_ours_deg = rotation_angle(rotation_of(e.T_target_source) * R_ours.transpose()) * 180.0 / std::numbers::pi;
      e.translation_to_ours_m = (e.T_target_source.translation() - bench.ours.T_target_source.translation()).norm();
    }
  return bench;
}

std::string to_json(const PairwiseResult& r, const PairwiseConfig& c) {
  nlohmann::json j;
  j["ok"] = r.ok;
  j["status"] = r.status;
  j["reason"] = r.reason;
  nlohmann::json T = nlohmann::json::array();
  const Mat4 M = r.T_target_source.matrix();
  for (int i = 0; i < 4; ++i) T.push_back({M(i, 0), M(i, 1), M(i, 2), M(i, 3)});
  j["T_target_source"] = T;
  j["scale"] = r.similarity.s;
  const Eigen::Quaterniond q(r.similarity.R);
  j["rotation_quat_wxyz"] = {q.w(), q.x(), q.y(), q.z()};
  j["translation_m"] = {r.T_target_source.translation().x(), r.T_target_source.translation().y(),
                        r.T_target_source.translation().z()};
  j["affine_applied"] = r.affine_applied;
  j["source_points"] = r.source_points;
  j["target_points"] = r.target_points;
  j["correspondences"] = r.correspondences;
  j["inliers"] = r.inliers;
  j["max_clique"] = r.max_clique;
  j["fitness"] = r.fitness;
  j["rmse_m"] = r.rmse_m;
  j["icp_rms_m"] = r.icp_rms_m;
  j["source_scale_tried"] = r.source_scale_tried;
  j["timing_ms"] = {{"normals", r.timing_ms.normals}, {"fpfh", r.timing_ms.fpfh},   {"matching", r.timing_ms.matching},
                    {"solve", r.timing_ms.solve},     {"refine", r.timing_ms.refine}, {"total", r.timing_ms.total}};
  const StageTimings& st = r.timing_ms.solver;
  j["timing_ms"]["solve_stages"] = {{"scale", st.scale_ms},         {"graph", st.graph_ms},
                                    {"clique", st.clique_ms},       {"rotation", st.rotation_ms},
                                    {"translation", st.translation_ms}, {"polish", st.polish_ms}};
  const TrackerConfig t = tracker_config(c);
  j["parameters"] = {{"mode", c.correspondences ? "correspondences" : "features"},
                     {"scale", c.scale},
                     {"affine", c.affine},
                     {"voxel_m", c.voxel},
                     {"normal_radius_m", t.camera_features.normal_radius},
                     {"fpfh_radius_m", t.camera_features.feature_radius},
                     {"noise_bound_m", t.solver.noise_bound},
                     {"scale_min", c.scale_min},
                     {"scale_max", c.scale_max},
                     {"length_scale_m", c.length_scale > 0.0 ? c.length_scale : kStudyLength},
                     {"model_views", c.model_views},
                     {"scale_search", c.scale && c.scale_search && !c.correspondences},
                     {"seed", c.seed}};
  return j.dump();
}

}  // namespace frdac::registration
