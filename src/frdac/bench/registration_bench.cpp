#include "frdac/bench/registration_bench.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <random>
#include <stdexcept>

#include "frdac/core/downsample.hpp"
#include "frdac/core/mesh_ops.hpp"
#include "frdac/core/rng.hpp"
#include "frdac/core/simd.hpp"
#include "frdac/core/stats.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/phantom.hpp"
#include "frdac/registration/affine.hpp"
#include "frdac/registration/open3d_baselines.hpp"
#include "frdac/registration/spatial_grid.hpp"
#include "frdac/registration/tracker.hpp"
#include "frdac/sim/scene.hpp"
#include "frdac/study/world.hpp"

namespace frdac::bench {

namespace {

namespace reg = frdac::registration;

double maxv(const std::vector<double>& v) { return v.empty() ? std::nan("") : *std::max_element(v.begin(), v.end()); }

double vertex_error_mm(const Affine3& A, const std::vector<Vec3>& rest, const std::vector<Vec3>& gt) {
  double s = 0;
  for (std::size_t i = 0; i < rest.size(); ++i) s += (A * rest[i] - gt[i]).norm();
  return 1e3 * s / static_cast<double>(rest.size());
}

Affine3 affine_of(const Mat4& M) {
  Affine3 A = Affine3::Identity();
  A.matrix() = M;
  return A;
}

struct MethodStats {
  std::vector<double> frame_ms, frame_err;
  std::size_t failures = 0;
};

nlohmann::json summary(const MethodStats& s) {
  nlohmann::json j;
  j["frame_solve_ms"] = median(s.frame_ms);
  j["frame_solve_ms_max"] = maxv(s.frame_ms);
  j["frame_error_mm_mean"] = mean(s.frame_err);
  j["frame_error_mm_max"] = maxv(s.frame_err);
  j["frame_failures"] = s.failures;
  return j;
}

/// The default scene's camera, perturbed by a seeded small motion about the ROI (~6 deg, ~1 cm).
Rigid3 perturbed_camera(const sim::SceneConfig& scene, std::uint64_t seed) {
  Rng rng(derive_seed(seed, 2));
  std::normal_distribution<double> G(0.0, 1.0);
  const Vec3 axis = Vec3(G(rng), G(rng), G(rng)).normalized();
  const double ang = 0.10 * G(rng);  // ~6 deg
  Rigid3 d = Rigid3::Identity();
  d.linear() = Eigen::AngleAxisd(ang, axis).toRotationMatrix();
  d.translation() = scene.roi_world - d.linear() * scene.roi_world + 0.01 * Vec3(G(rng), G(rng), G(rng));
  return d * scene.T_world_camera;
}

/// The per-frame ground truth and its oracles.
struct FrameTruth {
  std::vector<Vec3> gt;  // the true deformed vertices in the camera frame
  double oracle_mm = 0.0, oracle_visible_mm = 0.0, max_displacement_mm = 0.0;
};

/// The oracles of one frame: the best (LS) affine from every ground-truth vertex pair, and from the
/// vertices the camera saw (within 1.5 mm of a cloud point), both evaluated on every vertex: the
/// floor for an affine fitted to a one-sided view.
void frame_truth(const std::vector<Vec3>& rest, const std::vector<Vec3>& v_world, const Rigid3& T_camera_world,
                 const PointCloud& seen, FrameTruth& ft) {
  ft.gt.resize(rest.size());
  for (std::size_t i = 0; i < rest.size(); ++i) ft.gt[i] = T_camera_world * v_world[i];
  Affine3 oracle;
  ft.oracle_mm = reg::fit_affine_ls(rest, ft.gt, oracle) ? vertex_error_mm(oracle, rest, ft.gt) : std::nan("");
  reg::SpatialGrid vis_grid;
  vis_grid.build(seen.points, 0.0015);
  std::vector<Vec3> vis_rest, vis_gt;
  for (std::size_t i = 0; i < rest.size(); ++i)
    if (vis_grid.nearest(ft.gt[i], 0.0015) >= 0) {
      vis_rest.push_back(rest[i]);
      vis_gt.push_back(ft.gt[i]);
    }
  Affine3 oracle_vis;
  ft.oracle_visible_mm =
      reg::fit_affine_ls(vis_rest, vis_gt, oracle_vis) ? vertex_error_mm(oracle_vis, rest, ft.gt) : std::nan("");
  double disp = 0.0;
  for (std::size_t i = 0; i < rest.size(); ++i) disp = std::max(disp, (v_world[i] - rest[i]).norm());
  ft.max_displacement_mm = 1e3 * disp;
}

/// The first round's figures: ours (features, matching, solver stages, error) and, with Open3D, its
/// RANSAC and FGR on our features.
void first_round(const reg::TrackingResult& r, const reg::RegistrationTracker& tracker, const PointCloud& model,
                 const PointCloud& cloud, const std::vector<Vec3>& rest, const std::vector<Vec3>& gt, double err,
                 double err_sim, bool o3d, const reg::baselines::RansacParams& rp, nlohmann::json& jf,
                 nlohmann::json& jr, nlohmann::json& jg) {
  jf["fpfh_ms"] = r.timings.features_ms;
  jf["model_fpfh_ms_offline"] = tracker.model_features_ms();
  jf["match_ms"] = r.timings.match_ms;
  jf["first_solve_ms"] = r.frame_ms - r.timings.features_ms - r.timings.match_ms;
  jf["first_round_ms"] = r.frame_ms;
  jf["first_solver_stages_ms"] = {{"scale", r.timings.scale_ms},       {"graph", r.timings.graph_ms},
                                  {"clique", r.timings.clique_ms},     {"rotation", r.timings.rotation_ms},
                                  {"translation", r.timings.translation_ms}, {"polish", r.timings.polish_ms},
                                  {"affine_icp", r.timings.affine_ms}};
  jf["first_correspondences"] = r.correspondences;
  jf["first_inliers"] = r.inliers;
  jf["camera_features"] = tracker.last_camera_features().size();
  jf["first_frame_error_mm"] = err;
  jf["first_frame_similarity_error_mm"] = err_sim;
  jf["first_status"] = reg::to_string(r.status);
  jf["first_reason"] = r.reason;
  jf["affine_applied_first"] = r.affine_applied;
  if (!o3d) return;
  const auto& mf = tracker.model_features();
  const auto& cf = tracker.last_camera_features();
  const auto a = reg::baselines::ransac_features(model.points, mf, cloud.points, cf, rp);
  jr["first_solve_ms"] = a.ms;
  jr["first_frame_error_mm"] = a.ok ? vertex_error_mm(affine_of(a.T_target_source), rest, gt) : std::nan("");
  jr["first_ok"] = a.ok;
  const auto b = reg::baselines::fgr_features(model.points, mf, cloud.points, cf);
  jg["first_solve_ms"] = b.ms;
  jg["first_frame_error_mm"] = b.ok ? vertex_error_mm(affine_of(b.T_target_source), rest, gt) : std::nan("");
  jg["first_ok"] = b.ok;
}

/// A later frame of Open3D's RANSAC and FGR on our reused correspondences.
void baselines_frame(const reg::RegistrationTracker& tracker, const PointCloud& model, const std::vector<Vec3>& rest,
                     const std::vector<Vec3>& gt, const reg::baselines::RansacParams& rp, MethodStats& sr,
                     MethodStats& sg) {
  const auto& pairs = tracker.last_pairs();
  const auto a = reg::baselines::ransac_correspondences(model.points, tracker.last_camera_points(), pairs, rp);
  sr.frame_ms.push_back(a.ms);
  if (a.ok) sr.frame_err.push_back(vertex_error_mm(affine_of(a.T_target_source), rest, gt));
  else ++sr.failures;
  const auto b = reg::baselines::fgr_correspondences(model.points, tracker.last_camera_points(), pairs);
  sg.frame_ms.push_back(b.ms);
  if (b.ok) sg.frame_err.push_back(vertex_error_mm(affine_of(b.T_target_source), rest, gt));
  else ++sg.failures;
}

/// Mean over every frame (frame 0 included) of the per-frame vertex error.
double sequence_error(double first, const std::vector<double>& later) {
  std::vector<double> all{first};
  all.insert(all.end(), later.begin(), later.end());
  return mean(all);
}

/// An Open3D method's record: its frame statistics, first round and sequence error.
nlohmann::json baseline_json(const MethodStats& s, const nlohmann::json& first, double oracle_mean, const char* inputs) {
  nlohmann::json r = summary(s);
  r.update(first);
  r["mean_vertex_error_mm"] = first["first_ok"].get<bool>()
                                  ? sequence_error(first["first_frame_error_mm"].get<double>(), s.frame_err)
                                  : std::nan("");
  r["oracle_affine_error_mm"] = oracle_mean;
  r["inputs"] = inputs;
  return r;
}

/// The tracker's config: the defaults, or the paper's literal radii; affine unless --similarity-only.
reg::TrackerConfig tracker_config(const RegistrationBenchConfig& o) {
  reg::TrackerConfig tcfg;
  if (o.paper_literal_radii) {
    const auto lit = reg::FeatureConfig::paper_literal();
    tcfg.model_features.normal_radius = tcfg.camera_features.normal_radius = lit.normal_radius;
    tcfg.model_features.feature_radius = tcfg.camera_features.feature_radius = lit.feature_radius;
  }
  tcfg.refine_affine = !o.similarity_only;
  return tcfg;
}

/// The bench's "config" record: what ran.
nlohmann::json config_json(const RegistrationBenchConfig& o, phantom::Level level, double period, std::size_t model_points,
                           double camera_points_mean, std::size_t vertices, double max_disp_mm,
                           const reg::TrackerConfig& tcfg) {
  return {{"seed", o.seed},
          {"noise_scale", o.noise_scale}, {"flying_blend_probability", o.flying_blend},
          {"level", phantom::level_name(level)},
          {"frames", o.frames},
          {"frame_period_s", period},
          {"model_points", model_points},
          {"camera_points", o.camera_points},
          {"camera_cloud_points_mean", camera_points_mean},
          {"phantom_vertices", vertices},
          {"max_vertex_displacement_mm", max_disp_mm},
          {"camera_source", "frdac::sim::DepthCamera (Embree ray casting, noise, dropouts)"},
          {"normal_radius_m", tcfg.camera_features.normal_radius},
          {"feature_radius_m", tcfg.camera_features.feature_radius},
          {"feature_surface_spacing_m", tcfg.camera_features.surface_spacing},
          {"noise_bound_m", tcfg.solver.noise_bound},
          {"max_correspondences", tcfg.match.max_correspondences},
          {"affine_refinement", tcfg.refine_affine}};
}

nlohmann::json matrix_json(const Mat4& M) {
  nlohmann::json T = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) T.push_back({M(i, 0), M(i, 1), M(i, 2), M(i, 3)});
  return T;
}

}  // namespace

nlohmann::json run_registration_bench(const RegistrationBenchConfig& o, const Progress& progress) {
  auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  const phantom::Level level = phantom::parse_level(o.level);
  say("bench registration: phantom (" + std::to_string(o.triangles) + " triangles)");
  phantom::PhantomConfig pcfg;
  pcfg.triangles = o.triangles;
  const TriangleMesh mesh = phantom::generate_phantom(pcfg);
  phantom::DeformationConfig dcfg;
  dcfg.level = level;
  dcfg.profile = phantom::Profile::Sine;
  const std::vector<Vec3>& rest = mesh.vertices;

  // Model cloud (model frame = phantom frame W at rest).
  const PointCloud model = sample_surface(mesh, o.model_points, derive_seed(o.seed, 1));
  const Rigid3 T_world_camera = perturbed_camera(sim::SceneConfig::default_scene(), o.seed);
  const Rigid3 T_camera_world = T_world_camera.inverse();
  sim::CameraConfig ccfg;
  ccfg.seed = derive_seed(o.seed, 3);
  ccfg.scale_noise(o.noise_scale);
  ccfg.flying_blend_probability = o.flying_blend;
  study::SimulatedTissue tissue;
  try {
    tissue = study::make_simulated_tissue(mesh, dcfg, ccfg, T_world_camera);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("bench registration: ") + e.what());
  }
  const phantom::Deformation& def = *tissue.deform;
  sim::DepthCamera& camera = *tissue.camera;

  // Tracker (model features computed here: offline cost).
  const reg::TrackerConfig tcfg = tracker_config(o);
  say("bench registration: model features");
  reg::RegistrationTracker tracker(model, tcfg);
  if (!tracker.model_reason().empty()) throw std::runtime_error("bench registration: model unusable: " + tracker.model_reason());
  reg::baselines::set_open3d_threads(1);
  const bool o3d = o.open3d && reg::baselines::open3d_available();

  nlohmann::json jf, jr, jg;
  MethodStats sf, sr, sg, s_sim;
  std::vector<double> oracle_err, oracle_vis_err, camera_sizes, max_disp;
  std::size_t reextractions = 0, tracked = 0;
  std::vector<std::string> statuses, reasons;
  const double period = 0.1;
  reg::baselines::RansacParams rp;
  rp.max_correspondence_distance = 2.0 * tcfg.solver.noise_bound;
  FrameTruth ft;
  sim::CameraFrame frame;
  for (int k = 0; k < o.frames; ++k) {
    const double t = period * k;
    const std::vector<Vec3> v_world = def.vertices_at(t);
    camera.update_tissue(v_world);
    camera.capture(t, static_cast<std::uint64_t>(k), frame);
    const PointCloud cloud = downsample_uniform(frame.cloud, o.camera_points);
    camera_sizes.push_back(static_cast<double>(frame.cloud.size()));
    frame_truth(rest, v_world, T_camera_world, frame.cloud, ft);
    oracle_err.push_back(ft.oracle_mm);
    oracle_vis_err.push_back(ft.oracle_visible_mm);
    max_disp.push_back(ft.max_displacement_mm);

    const reg::TrackingResult r = tracker.update(cloud);
    statuses.emplace_back(reg::to_string(r.status));
    reasons.emplace_back(r.reason);
    const double err = vertex_error_mm(r.T_camera_model, rest, ft.gt);
    const double err_sim = vertex_error_mm(r.S_camera_model.affine(), rest, ft.gt);
    if (k == 0) {
      first_round(r, tracker, model, cloud, rest, ft.gt, err, err_sim, o3d, rp, jf, jr, jg);
    } else {
      sf.frame_ms.push_back(r.frame_ms);
      sf.frame_err.push_back(err);
      s_sim.frame_err.push_back(err_sim);
      if (r.status == reg::TrackStatus::Failed) ++sf.failures;
      if (r.status == reg::TrackStatus::ReExtracted) ++reextractions;
      if (r.status == reg::TrackStatus::Tracked) ++tracked;
      if (o3d && tracker.last_pairs().size() >= 3) baselines_frame(tracker, model, rest, ft.gt, rp, sr, sg);
    }
    say("frame " + std::to_string(k) + ": " + reg::to_string(r.status) + " " + std::to_string(r.frame_ms) +
                  " ms, err " + std::to_string(err) + " mm (sim " + std::to_string(err_sim) + "), oracle " +
                  std::to_string(ft.oracle_mm) + " mm, max disp " + std::to_string(max_disp.back()) + " mm" +
                  (r.reason.empty() ? "" : " | " + r.reason));
  }
  const double oracle_mean = mean(oracle_err);
  nlohmann::json f = summary(sf);
  f.update(jf);
  f["mean_vertex_error_mm"] = sequence_error(jf["first_frame_error_mm"].get<double>(), sf.frame_err);
  f["similarity_only_error_mm"] = sequence_error(jf["first_frame_similarity_error_mm"].get<double>(), s_sim.frame_err);
  f["oracle_affine_error_mm"] = oracle_mean;
  f["oracle_visible_affine_error_mm"] = mean(oracle_vis_err);
  f["error_over_visible_oracle"] = f["mean_vertex_error_mm"].get<double>() / mean(oracle_vis_err);
  f["error_over_oracle"] = f["mean_vertex_error_mm"].get<double>() / oracle_mean;
  f["tracked_frames"] = tracked;
  f["reextracted_frames"] = reextractions;
  f["frame_statuses"] = statuses;
  f["frame_reasons"] = reasons;   // why a frame was re-extracted or failed (empty when tracked)
  f["solver"] = "frdac TEASER-style (scale TLS vote, exact max clique, GNC-TLS, TLS translation, LS polish) + "
                "guarded affine ICP; frames: reused first-round inlier model indices re-associated by gated NN";
  nlohmann::json methods;
  methods["frdac"] = f;
  if (o3d) {
    methods["open3d_ransac"] = baseline_json(
        sr, jr, oracle_mean,
        "first round: our FPFH features (RegistrationRANSACBasedOnFeatureMatching, mutual filter, "
        "with_scaling=true); frames: our reused correspondences (RegistrationRANSACBasedOnCorrespondence)");
    methods["open3d_fgr"] = baseline_json(
        sg, jg, oracle_mean,
        "first round: our FPFH features (FastGlobalRegistrationBasedOnFeatureMatching, default options, rigid); "
        "frames: our reused correspondences (FastGlobalRegistrationBasedOnCorrespondence)");
  }
  nlohmann::json j;
  j["simd"] = simd::to_string(simd::active());  // the kernel path in use (core/simd.hpp)
  j["bench"] = "registration";
  j["config"] = config_json(o, level, period, model.size(), mean(camera_sizes), rest.size(), maxv(max_disp), tcfg);
  j["methods"] = methods;
  return j;
}


nlohmann::json pair_bench_methods(const reg::PairwiseBench& b, const reg::PairwiseConfig& cfg) {
  nlohmann::json methods;
  nlohmann::json ours = nlohmann::json::parse(reg::to_json(b.ours, cfg));
  // Like for like with the baselines, which are given our features (feature mode) or pairs: ours
  // without the features either.
  ours["comparable_ms"] = b.ours.timing_ms.matching + b.ours.timing_ms.solve + b.ours.timing_ms.refine;
  methods["frdac"] = ours;
  for (const reg::PairwiseBaseline& e : b.baselines) {
    nlohmann::json j;
    j["ok"] = e.ok;
    j["reason"] = e.reason;
    j["T_target_source"] = matrix_json(e.T_target_source.matrix());
    j["solve_ms"] = e.solve_ms;
    j["fitness"] = e.fitness;
    j["rmse_m"] = e.rmse_m;
    j["rotation_to_ours_deg"] = std::isfinite(e.rotation_to_ours_deg) ? nlohmann::json(e.rotation_to_ours_deg) : nlohmann::json();
    j["translation_to_ours_m"] =
        std::isfinite(e.translation_to_ours_m) ? nlohmann::json(e.translation_to_ours_m) : nlohmann::json();
    methods[e.method] = j;
  }
  return methods;
}

}  // namespace frdac::bench
