#include "frdac/sim/hand_eye.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <random>

#include "frdac/core/rng.hpp"
#include "frdac/core/timer.hpp"

namespace frdac::sim {

const char* to_string(HandEyeResult::Status s) {
  switch (s) {
    case HandEyeResult::Status::Ok: return "ok";
    case HandEyeResult::Status::TooFewPairs: return "too_few_pairs";
    case HandEyeResult::Status::SizeMismatch: return "size_mismatch";
    case HandEyeResult::Status::NonFinite: return "non_finite";
    case HandEyeResult::Status::Collinear: return "collinear";
  }
  return "unknown";
}

namespace {

// Ratio of the 2nd to the 1st singular value of the centred point set (0 for collinear points).
double spread_ratio(const std::vector<Vec3>& p) {
  Vec3 m = Vec3::Zero();
  for (const auto& x : p) m += x;
  m /= static_cast<double>(p.size());
  Mat3 C = Mat3::Zero();
  for (const auto& x : p) C += (x - m) * (x - m).transpose();
  Eigen::SelfAdjointEigenSolver<Mat3> es(C);
  const Vec3 ev = es.eigenvalues().cwiseMax(0.0);   // ascending
  if (!(ev(2) > 0.0)) return 0.0;
  return std::sqrt(ev(1) / ev(2));
}

Mat3 skew(const Vec3& w) {
  Mat3 S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}

Mat3 so3_exp(const Vec3& w) {
  const double th = w.norm();
  if (th < 1e-12) return Mat3::Identity() + skew(w);
  return Eigen::AngleAxisd(th, w / th).toRotationMatrix();
}

}  // namespace

HandEyeResult estimate_hand_eye(const std::vector<Vec3>& pc, const std::vector<Vec3>& pr, const HandEyeConfig& cfg) {
  HandEyeResult res;
  res.pairs = pc.size();
  if (pc.size() != pr.size()) {
    res.status = HandEyeResult::Status::SizeMismatch;
    res.reason = "camera and robot point lists differ in size (" + std::to_string(pc.size()) + " vs " + std::to_string(pr.size()) + ")";
    return res;
  }
  if (pc.size() < 3) {
    res.status = HandEyeResult::Status::TooFewPairs;
    res.reason = "hand-eye calibration needs at least 3 point pairs, got " + std::to_string(pc.size());
    return res;
  }
  if (!all_finite(pc) || !all_finite(pr)) {
    res.status = HandEyeResult::Status::NonFinite;
    res.reason = "non-finite point in the calibration pairs";
    return res;
  }
  if (spread_ratio(pc) < cfg.collinear_tolerance || spread_ratio(pr) < cfg.collinear_tolerance) {
    res.status = HandEyeResult::Status::Collinear;
    res.reason = "calibration points are (nearly) collinear: the rotation about their line is unobservable";
    return res;
  }
  Similarity3 S;
  if (!umeyama(pc, pr, false, S)) {
    res.status = HandEyeResult::Status::Collinear;
    res.reason = "Umeyama/Kabsch reported a degenerate configuration";
    return res;
  }
  Mat3 R = S.R;
  Vec3 t = S.t;
  res.T_closed_form.linear() = R;
  res.T_closed_form.translation() = t;
  res.T_closed_form.makeAffine();

  if (cfg.refine != HandEyeConfig::Refine::None) {
    for (int it = 0; it < cfg.max_iterations; ++it) {
      Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
      Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
      for (std::size_t i = 0; i < pc.size(); ++i) {
        const Vec3 Rc = R * pc[i];
        const Vec3 Tc = Rc + t;
        const Vec3 r = Tc - pr[i];
        double w = 1.0;
        if (cfg.refine == HandEyeConfig::Refine::Huber) {
          const double rn = r.norm();
          w = rn <= cfg.huber_delta ? 1.0 : cfg.huber_delta / rn;
        }
        Eigen::Matrix<double, 3, 6> J;
        J.leftCols<3>() = -skew(Tc);
        J.rightCols<3>() = Mat3::Identity();
        H += w * J.transpose() * J;
        g += w * J.transpose() * r;
      }
      const Eigen::Matrix<double, 6, 1> d = H.ldlt().solve(-g);
      if (!d.allFinite()) break;
      const Mat3 dR = so3_exp(d.head<3>());
      R = dR * R;
      t = dR * t + d.tail<3>();   // left perturbation of the whole transform
      res.iterations = it + 1;
      if (d.norm() < 1e-14) break;
    }
    // Re-orthonormalise (guards rounding after many steps).
    Eigen::JacobiSVD<Mat3> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    R = svd.matrixU() * svd.matrixV().transpose();
  }
  res.T_psmbase_camera.linear() = R;
  res.T_psmbase_camera.translation() = t;
  res.T_psmbase_camera.makeAffine();
  double ss = 0.0;
  res.residuals.resize(pc.size());
  for (std::size_t i = 0; i < pc.size(); ++i) {
    const double e = (res.T_psmbase_camera * pc[i] - pr[i]).norm();
    res.residuals[i] = e;
    ss += e * e;
    res.max_residual = std::max(res.max_residual, e);
  }
  res.rms_residual = std::sqrt(ss / static_cast<double>(pc.size()));
  res.status = HandEyeResult::Status::Ok;
  return res;
}

TransformError transform_error(const Rigid3& T_est, const Rigid3& T_true) {
  TransformError e;
  const Rigid3 E = T_est * T_true.inverse();
  e.rotation = rotation_angle(E.linear());
  e.translation = E.translation().norm();
  e.camera_origin = (T_est.translation() - T_true.translation()).norm();
  return e;
}

CalibrationReport simulate_hand_eye_calibration(const SceneConfig& scene, CameraConfig camera, const PsmConfig& psm_cfg,
                                                const CalibrationConfig& cfg) {
  Stopwatch sw;
  CalibrationReport rep;
  rep.T_psmbase_camera_true = scene.T_psmbase_camera();
  camera.width = cfg.camera_width;
  camera.height = cfg.camera_height;
  DepthCamera cam(camera, scene.T_world_camera);   // throws CameraError for a bad config
  const Rigid3 T_psmbase_world = scene.T_world_psmbase.inverse();
  const Rigid3 T_camera_world = scene.T_world_camera.inverse();
  SimulatedPsm psm(psm_cfg, T_psmbase_world * scene.home_tip_world);

  Rng rng(derive_seed(cfg.seed, 0xCA11B));
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double cos_max = std::cos(cfg.cone_half_angle_deg * std::numbers::pi / 180.0);

  std::vector<Vec3> pc, pr;
  CameraFrame frame;
  std::vector<Vec3> near_pts, far_pts;
  constexpr std::uint8_t kNoLabel = 0xFF;
  std::vector<std::uint8_t> label;   // pixel -> source of its point (kNoLabel: no point)
  for (int k = 0; k < cfg.pairs; ++k) {
    CalibrationPose pose;
    // Uniform direction on the spherical cap around -z_R, uniform distance.
    const double cz = 1.0 - uni(rng) * (1.0 - cos_max);
    const double ph = 2.0 * std::numbers::pi * uni(rng);
    const double sz = std::sqrt(std::max(0.0, 1.0 - cz * cz));
    const Vec3 dir(sz * std::cos(ph), sz * std::sin(ph), -cz);
    const double dist = cfg.tip_distance_min + uni(rng) * (cfg.tip_distance_max - cfg.tip_distance_min);
    const auto cmd = psm.servo_cp(dist * dir);
    if (cmd.status != SimulatedPsm::CommandStatus::Accepted) {
      pose.rejection = std::string("robot refused the pose: ") + to_string(cmd.reason);
      rep.poses.push_back(pose);
      ++rep.rejected;
      continue;
    }
    const double t_end = psm.time() + cfg.settle_timeout;
    do psm.tick(); while (!psm.settled(1e-7) && psm.time() < t_end);
    pose.tip_psmbase_true = psm.true_tip();
    pose.tip_psmbase_reported = psm.measured_cp();

    // Render the fiducials on the true tool.
    ToolPose tool_w{scene.rcm_world(), scene.T_world_psmbase * psm.true_tip()};
    const auto spheres = fiducial_spheres(tool_w, cfg.fiducials);
    cam.set_tool(tool_w);
    cam.set_fiducials({spheres[0], spheres[1]});
    cam.capture(psm.time(), static_cast<std::uint64_t>(k), frame);
    near_pts.clear();
    far_pts.clear();
    if (cfg.erode_fiducial_blobs) {
      label.assign(static_cast<std::size_t>(camera.width) * static_cast<std::size_t>(camera.height), kNoLabel);
      for (std::size_t i = 0; i < frame.cloud.size(); ++i) label[frame.pixel[i]] = static_cast<std::uint8_t>(frame.source[i]);
    }
    auto interior = [&](std::size_t i) {
      if (!cfg.erode_fiducial_blobs) return true;
      const auto W = static_cast<std::size_t>(camera.width), H = static_cast<std::size_t>(camera.height);
      const std::size_t px = frame.pixel[i], r = px / W, c = px % W;
      if (r == 0 || c == 0 || r + 1 >= H || c + 1 >= W) return false;
      const std::uint8_t s = label[px];
      return label[px - 1] == s && label[px + 1] == s && label[px - W] == s && label[px + W] == s;
    };
    for (std::size_t i = 0; i < frame.cloud.size(); ++i) {
      if (frame.source[i] == HitSource::FiducialNear) {
        if (interior(i)) near_pts.push_back(frame.cloud.points[i]);
      } else if (frame.source[i] == HitSource::FiducialFar) {
        if (interior(i)) far_pts.push_back(frame.cloud.points[i]);
      }
    }
    pose.points_near = near_pts.size();
    pose.points_far = far_pts.size();
    SphereFitConfig fc = cfg.sphere_fit;
    fc.known_radius = spheres[0].radius;
    const SphereFitResult fn = fit_sphere(near_pts, fc);
    fc.known_radius = spheres[1].radius;
    const SphereFitResult ff = fit_sphere(far_pts, fc);
    if (!fn.ok() || !ff.ok()) {
      pose.rejection = std::string("sphere fit failed: near ") + to_string(fn.status) + " (" + std::to_string(near_pts.size()) +
                       " points), far " + to_string(ff.status) + " (" + std::to_string(far_pts.size()) + " points)";
      rep.poses.push_back(pose);
      ++rep.rejected;
      continue;
    }
    pose.centre_error_near = (fn.centre - T_camera_world * spheres[0].centre).norm();
    pose.centre_error_far = (ff.centre - T_camera_world * spheres[1].centre).norm();
    pose.tip_camera = tip_from_fiducials(fn.centre, ff.centre, cfg.fiducials);
    pose.used = true;
    pc.push_back(pose.tip_camera);
    pr.push_back(pose.tip_psmbase_reported);
    rep.poses.push_back(pose);
  }
  rep.estimate = estimate_hand_eye(pc, pr, cfg.estimator);
  double tip_err = 0.0, centre_err = 0.0;
  std::size_t used = 0;
  for (const auto& p : rep.poses) {
    if (!p.used) continue;
    ++used;
    tip_err += (p.tip_camera - rep.T_psmbase_camera_true.inverse() * p.tip_psmbase_true).norm();
    centre_err += 0.5 * (p.centre_error_near + p.centre_error_far);
  }
  if (used) {
    rep.mean_tip_error_camera = tip_err / static_cast<double>(used);
    rep.mean_centre_error = centre_err / static_cast<double>(used);
  }
  if (rep.estimate.ok()) {
    rep.error = transform_error(rep.estimate.T_psmbase_camera, rep.T_psmbase_camera_true);
    const Vec3 roi_c = T_camera_world * scene.roi_world;
    rep.tre_roi = (rep.estimate.T_psmbase_camera * roi_c - rep.T_psmbase_camera_true * roi_c).norm();
  }
  rep.wall_ms = sw.elapsed_ms();
  return rep;
}

}  // namespace frdac::sim
