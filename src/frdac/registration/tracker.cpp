#include "frdac/registration/tracker.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/SVD>

#include "frdac/core/timer.hpp"

namespace frdac::registration {

TrackerConfig::TrackerConfig() {
  model_features.points = FeaturePoints::All;
  camera_features.points = FeaturePoints::Surface;
  first_icp.iterations = 10;
  first_icp.gate_start = 0.010;
  first_icp.gate_end = 0.003;
  frame_icp.iterations = 3;
  frame_icp.gate_start = 0.004;
  frame_icp.gate_end = 0.003;
}

const char* to_string(TrackStatus s) {
  switch (s) {
    case TrackStatus::Initialized: return "initialized";
    case TrackStatus::Tracked: return "tracked";
    case TrackStatus::ReExtracted: return "re_extracted";
    case TrackStatus::Failed: return "failed";
  }
  return "unknown";
}

RegistrationTracker::RegistrationTracker(const PointCloud& model, TrackerConfig config) : cfg_(std::move(config)) {
  cfg_.model_features.points = FeaturePoints::All;
  if (model.empty()) {
    model_reason_ = "empty model cloud";
    return;
  }
  if (!all_finite(model.points)) {
    model_reason_ = "non-finite model points";
    return;
  }
  if (model.size() < 10) {
    model_reason_ = "model cloud has fewer than 10 points";
    return;
  }
  model_pts_ = model.points;
  Stopwatch sw;
  if (cfg_.model_views <= 0) {
    model_feat_ = compute_fpfh(model_pts_, model.has_normals() ? &model.normals : nullptr, cfg_.model_features);
  } else {
    // Normals first (for the culling): the mesh normals, or one PCA pass on the whole model.
    std::vector<Vec3> nrm;
    if (model.has_normals()) {
      nrm = model.normals;
    } else {
      FeatureConfig nc = cfg_.model_features;
      const FeatureSet tmp = compute_fpfh(model_pts_, nullptr, nc);
      nrm.assign(model_pts_.size(), Vec3::Zero());
      for (std::size_t k = 0; k < tmp.size(); ++k) nrm[static_cast<std::size_t>(tmp.indices[k])] = tmp.normals[k];
    }
    std::vector<Vec3> dirs;
    for (int x = -1; x <= 1; ++x)
      for (int y = -1; y <= 1; ++y)
        for (int z = -1; z <= 1; ++z)
          if (x || y || z) dirs.push_back(Vec3(x, y, z).normalized());
    dirs.resize(std::min<std::size_t>(dirs.size(), static_cast<std::size_t>(cfg_.model_views)));
    FeatureConfig vc = cfg_.model_features;
    vc.points = cfg_.camera_features.points;  // keypoints like the camera side
    vc.surface_spacing = cfg_.camera_features.surface_spacing;
    std::vector<Vec3> sub, subn;
    std::vector<int> map;
    for (const Vec3& d : dirs) {
      sub.clear();
      subn.clear();
      map.clear();
      for (std::size_t i = 0; i < model_pts_.size(); ++i)
        if (nrm[i].dot(-d) > cfg_.view_cos) {
          sub.push_back(model_pts_[i]);
          subn.push_back(nrm[i]);
          map.push_back(static_cast<int>(i));
        }
      if (sub.size() < 10) continue;
      const FeatureSet f = compute_fpfh(sub, &subn, vc);
      for (std::size_t k = 0; k < f.size(); ++k) {
        model_feat_.indices.push_back(map[static_cast<std::size_t>(f.indices[k])]);
        model_feat_.normals.push_back(f.normals[k]);
      }
      model_feat_.data.insert(model_feat_.data.end(), f.data.begin(), f.data.end());
      model_feat_.normals_ms += f.normals_ms;
      model_feat_.fpfh_ms += f.fpfh_ms;
    }
    if (model_feat_.indices.empty()) model_feat_.reason = "no view produced features";
  }
  model_features_ms_ = sw.elapsed_ms();
  if (model_feat_.size() == 0) {
    model_reason_ = "no model features: " + model_feat_.reason;
    return;
  }
  if (model.has_normals()) {
    model_nrm_ = model.normals;
  } else {
    model_nrm_.assign(model_pts_.size(), Vec3::Zero());
    for (std::size_t k = 0; k < model_feat_.size(); ++k)
      model_nrm_[static_cast<std::size_t>(model_feat_.indices[k])] = model_feat_.normals[k];
  }
  matcher_.set_model(model_feat_);
  const std::size_t n = std::min(cfg_.icp_model_points, model_pts_.size());
  icp_idx_.resize(n);
  for (std::size_t k = 0; k < n; ++k) icp_idx_[k] = static_cast<int>(k * model_pts_.size() / n);
}

RegistrationTracker::~RegistrationTracker() = default;

void RegistrationTracker::reset() {
  has_model_ = false;
  force_reextract_ = false;
  T_camera_model_ = Affine3::Identity();
  S_camera_model_ = Similarity3::identity();
  reuse_model_.clear();
  reuse_ref_count_ = 0;
}

double RegistrationTracker::coverage(const std::vector<Vec3>& cam, const Affine3& A) {
  model_tf_.resize(model_pts_.size());
  for (std::size_t i = 0; i < model_pts_.size(); ++i) model_tf_[i] = A * model_pts_[i];
  model_grid_.build(model_tf_, cfg_.coverage_gate);
  const std::size_t n = std::min(cfg_.coverage_samples, cam.size());
  if (n == 0) return 0.0;
  std::size_t hit = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3& q = cam[k * cam.size() / n];
    if (model_grid_.nearest(q, cfg_.coverage_gate) >= 0) ++hit;
  }
  return static_cast<double>(hit) / static_cast<double>(n);
}

bool RegistrationTracker::refine_and_verify(const std::vector<Vec3>& cam, Similarity3& S, const Affine3& init,
                                            const IcpConfig& icp_cfg, TrackingResult& r, Affine3& A_out) {
  Stopwatch sw;
  A_out = S.affine();
  r.affine_applied = false;
  if (cfg_.refine_affine) {
    IcpConfig c = icp_cfg;
    const IcpResult icp = affine_icp(model_pts_, model_nrm_, icp_idx_, cam, cam_grid_, init, S, c, &icp_scratch_);
    r.icp_rms = icp.rms;
    if (icp.ok) {
      const std::string why = check_affine(icp.A, S.s, cfg_.affine_guard);
      if (why.empty()) {
        A_out = icp.A;
        r.affine_applied = true;
      } else {
        r.affine_reason = why;
      }
    } else {
      r.affine_reason = icp.reason;
    }
  } else if (cfg_.refine_similarity) {
    IcpConfig c = icp_cfg;
    c.affine = false;
    const IcpResult icp = affine_icp(model_pts_, model_nrm_, icp_idx_, cam, cam_grid_, init, S, c, &icp_scratch_);
    r.icp_rms = icp.rms;
    if (icp.ok) {
      // The similarity ICP returns s R exactly (up to rounding): recover (s, R) by the polar part.
      const Mat3 L = icp.A.linear();
      const double det = L.determinant();
      const double s = det > 0.0 ? std::cbrt(det) : 0.0;
      const bool in_prior = !cfg_.solver.estimate_scale ||
                            (s >= cfg_.solver.scale_min && s <= cfg_.solver.scale_max);
      if (s > 0.0 && in_prior && icp.A.matrix().allFinite()) {
        Eigen::JacobiSVD<Mat3> svd(L / s, Eigen::ComputeFullU | Eigen::ComputeFullV);
        Similarity3 Sn;
        Sn.s = cfg_.solver.estimate_scale ? s : 1.0;
        Sn.R = svd.matrixU() * svd.matrixV().transpose();
        Sn.t = icp.A.translation();
        S = Sn;
        A_out = S.affine();
      } else {
        r.affine_reason = "similarity ICP: scale outside the prior";
      }
    } else {
      r.affine_reason = icp.reason;
    }
  }
  r.timings.affine_ms = sw.elapsed_ms();
  r.coverage = coverage(cam, A_out);
  if (r.coverage < cfg_.min_coverage) {
    r.detail = RegistrationStatus::LowOverlap;
    r.reason = "registered model explains only " + std::to_string(r.coverage) + " of the camera points";
    return false;
  }
  return true;
}

bool RegistrationTracker::global_round(const std::vector<Vec3>& cam, TrackingResult& r) {
  FeatureConfig fc = cfg_.camera_features;
  fc.points = FeaturePoints::Surface;
  cam_feat_ = compute_fpfh(cam, nullptr, fc);
  r.timings.features_ms = cam_feat_.normals_ms + cam_feat_.fpfh_ms;
  if (cam_feat_.size() < 3) {
    r.detail = RegistrationStatus::TooFewCorrespondences;
    r.reason = "camera features: " + (cam_feat_.reason.empty() ? std::string("fewer than 3") : cam_feat_.reason);
    return false;
  }
  const MatchResult m = matcher_.match(cam_feat_, cfg_.match, &model_pts_, &cam);
  r.timings.match_ms = m.ms;
  r.correspondences = m.correspondences.size();
  pa_.clear();
  pb_.clear();
  last_pairs_.clear();
  for (const auto& c : m.correspondences) {
    pa_.push_back(model_pts_[static_cast<std::size_t>(c.source)]);
    pb_.push_back(cam[static_cast<std::size_t>(c.target)]);
    last_pairs_.emplace_back(c.source, c.target);
  }
  const RegistrationResult sr = solve_robust(pa_, pb_, cfg_.solver);
  const double f = r.timings.features_ms, mm = r.timings.match_ms;
  r.timings = sr.timings;
  r.timings.features_ms = f;
  r.timings.match_ms = mm;
  if (!sr.ok()) {
    r.detail = sr.status;
    r.reason = std::string("global solve: ") + sr.reason;
    return false;
  }
  r.inliers = sr.inliers.size();
  Affine3 A;
  Similarity3 S_ref = sr.T_target_source;
  if (!refine_and_verify(cam, S_ref, sr.T_target_source.affine(), cfg_.first_icp, r, A)) return false;
  // Commit.
  reuse_model_.clear();
  for (int k : sr.inliers) reuse_model_.push_back(m.correspondences[static_cast<std::size_t>(k)].source);
  reuse_ref_count_ = reuse_model_.size();
  S_camera_model_ = S_ref;
  T_camera_model_ = A;
  r.S_camera_model = S_camera_model_;
  r.inlier_ratio = 1.0;
  r.detail = RegistrationStatus::Ok;
  return true;
}

bool RegistrationTracker::track_round(const std::vector<Vec3>& cam, TrackingResult& r) {
  Stopwatch sw;
  // Map the reused model indices onto the new cloud (gated NN after the previous transform).
  pa_.clear();
  pb_.clear();
  last_pairs_.clear();
  for (int i : reuse_model_) {
    const Vec3 p = T_camera_model_ * model_pts_[static_cast<std::size_t>(i)];
    const int j = cam_grid_.nearest(p, cfg_.reuse_gate);
    if (j < 0) continue;
    pa_.push_back(p);  // already in the camera frame: solve for the frame-to-frame increment
    pb_.push_back(cam[static_cast<std::size_t>(j)]);
    last_pairs_.emplace_back(i, j);
  }
  r.correspondences = pa_.size();
  // TLS re-weighted similarity increment, warm-started at the identity (= previous pose).
  Similarity3 dS = Similarity3::identity();
  const double b2 = cfg_.reuse_inlier_bound * cfg_.reuse_inlier_bound;
  sel_.clear();
  for (int it = 0; it < std::max(1, cfg_.reuse_iterations); ++it) {
    std::vector<int>& sel = sel_;
    const std::size_t before = sel.size();
    sel.clear();
    for (std::size_t k = 0; k < pa_.size(); ++k)
      if ((pb_[k] - dS * pa_[k]).squaredNorm() <= b2) sel.push_back(static_cast<int>(k));
    if (sel.size() < 3) break;
    Similarity3 n;
    if (!fit_similarity(pa_, pb_, sel, nullptr, cfg_.solver.estimate_scale, n)) break;
    if (!cfg_.solver.estimate_scale) n.s = 1.0;
    dS = n;
    if (it > 0 && sel.size() == before) break;
  }
  r.timings.polish_ms = sw.elapsed_ms();
  r.inliers = sel_.size();
  r.inlier_ratio = reuse_ref_count_ ? static_cast<double>(sel_.size()) / static_cast<double>(reuse_ref_count_) : 0.0;
  if (sel_.size() < cfg_.min_reuse_inliers || r.inlier_ratio < cfg_.min_reuse_ratio) {
    r.detail = RegistrationStatus::NoConsensus;
    r.reason = "reused correspondences degraded: " + std::to_string(sel_.size()) + " of " +
               std::to_string(reuse_ref_count_) + " still consistent";
    return false;
  }
  Similarity3 S = dS * S_camera_model_;
  if (cfg_.solver.estimate_scale && (S.s < cfg_.solver.scale_min || S.s > cfg_.solver.scale_max)) {
    r.detail = RegistrationStatus::ScaleOutOfPrior;
    r.reason = "tracked scale outside the prior";
    return false;
  }
  Affine3 A;
  const Affine3 init = dS.affine() * T_camera_model_;
  if (!refine_and_verify(cam, S, init, cfg_.frame_icp, r, A)) return false;
  if (cfg_.refine_affine && r.icp_rms > cfg_.max_rms) {
    r.detail = RegistrationStatus::NoConsensus;
    r.reason = "tracking residual " + std::to_string(r.icp_rms) + " m above max_rms";
    return false;
  }
  S_camera_model_ = S;
  T_camera_model_ = A;
  r.S_camera_model = S;
  r.detail = RegistrationStatus::Ok;
  return true;
}

TrackingResult RegistrationTracker::update(const PointCloud& camera) {
  Stopwatch total;
  TrackingResult r;
  auto finish = [&](bool ok, TrackStatus st) {
    if (ok) {
      has_model_ = true;
      r.status = st;
    } else {
      r.status = TrackStatus::Failed;
      r.holding_last_good = has_model_;
      if (has_model_) r.reason += " (holding the last good model)";
    }
    r.has_model = has_model_;
    r.T_camera_model = T_camera_model_;
    r.S_camera_model = S_camera_model_;
    r.frame_ms = total.elapsed_ms();
    r.timings.total_ms = r.frame_ms;
    return r;
  };
  if (!model_reason_.empty()) {
    r.detail = RegistrationStatus::InvalidInput;
    r.reason = "model unusable: " + model_reason_;
    return finish(false, TrackStatus::Failed);
  }
  if (camera.empty()) {
    r.detail = RegistrationStatus::InvalidInput;
    r.reason = "empty camera cloud";
    return finish(false, TrackStatus::Failed);
  }
  if (!all_finite(camera.points)) {
    r.detail = RegistrationStatus::InvalidInput;
    r.reason = "non-finite camera points";
    return finish(false, TrackStatus::Failed);
  }
  if (camera.size() < cfg_.min_camera_points) {
    r.detail = RegistrationStatus::TooFewCorrespondences;
    r.reason = "camera cloud has only " + std::to_string(camera.size()) + " points";
    return finish(false, TrackStatus::Failed);
  }
  const std::size_t n = camera.size();
  if (cfg_.max_camera_points > 0 && n > cfg_.max_camera_points) {
    const std::size_t m = cfg_.max_camera_points;
    cam_ds_.resize(m);
    for (std::size_t k = 0; k < m; ++k) cam_ds_[k] = camera.points[k * n / m];
    r.downsampled = true;
  } else {
    cam_ds_.assign(camera.points.begin(), camera.points.end());
  }
  cam_pts_ = &cam_ds_;
  const std::vector<Vec3>& cam = cam_ds_;
  cam_grid_.build(cam, cfg_.reuse_gate);

  if (has_model_ && !force_reextract_ && cfg_.reuse_correspondences) {
    if (track_round(cam, r)) return finish(true, TrackStatus::Tracked);
    if (!cfg_.auto_reextract) return finish(false, TrackStatus::Failed);
    const std::string why = r.reason;
    TrackingResult g;
    g.downsampled = r.downsampled;
    if (global_round(cam, g)) {
      g.reason = "re-extracted: " + why;
      r = g;
      return finish(true, TrackStatus::ReExtracted);
    }
    g.reason = why + "; re-extraction failed: " + g.reason;
    r = g;
    return finish(false, TrackStatus::Failed);
  }
  const bool had = has_model_;
  force_reextract_ = false;
  const bool ok = global_round(cam, r);
  return finish(ok, had ? TrackStatus::ReExtracted : TrackStatus::Initialized);
}

}  // namespace frdac::registration
