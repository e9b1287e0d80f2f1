/// `frdac calibrate`: simulated hand-eye calibration (camera -> PSM base) with two fiducial spheres
/// on the instrument shaft (paper Sec. III-D1; docs/sim.md, "Hand-eye calibration"). JSON on stdout.
#include <cmath>
#include <memory>
#include <numbers>

#include "command.hpp"
#include "frdac/sim/hand_eye.hpp"

namespace {

struct Options {
  int pairs = 50;
  std::uint64_t seed = 1;
  double noise_scale = 1.0;
  std::string refine = "lsq";
  int width = 1280, height = 800;
};

void add(frdac::cli::Parents& p) {
  auto* c = p.root.add_subcommand("calibrate", "Simulated hand-eye calibration T_psmbase_camera from fiducial spheres");
  auto o = std::make_shared<Options>();
  c->add_option("--pairs", o->pairs, "robot poses / point pairs (paper: 50)")->check(frdac::cli::in_range<int>(3, 100000));
  c->add_option("--seed", o->seed, "seed for poses, camera noise and robot error")->check(frdac::cli::seed_range());
  c->add_option("--noise-scale", o->noise_scale, "multiplies camera noise and robot bias/jitter (0 = exact)")->check(frdac::cli::in_range<double>(0.0, 100.0));
  c->add_option("--refine", o->refine, "refinement after Kabsch: none|lsq|huber")
      ->check(CLI::IsMember({"none", "lsq", "huber"}));
  c->add_option("--width", o->width, "calibration render width [px]")->check(frdac::cli::in_range<int>(16, 8192));
  c->add_option("--height", o->height, "calibration render height [px]")->check(frdac::cli::in_range<int>(16, 8192));
  c->callback([o] {
    using namespace frdac::sim;
    const SceneConfig scene = SceneConfig::default_scene();
    CameraConfig cam;
    cam.seed = frdac::derive_seed(o->seed, 1);
    cam.scale_noise(o->noise_scale);
    PsmConfig psm;
    psm.seed = frdac::derive_seed(o->seed, 2);
    psm.scale_noise(o->noise_scale);
    CalibrationConfig cc;
    cc.pairs = o->pairs;
    cc.seed = o->seed;
    cc.camera_width = o->width;
    cc.camera_height = o->height;
    cc.estimator.refine = o->refine == "none" ? HandEyeConfig::Refine::None
                          : o->refine == "huber" ? HandEyeConfig::Refine::Huber
                                                 : HandEyeConfig::Refine::LeastSquares;
    frdac::cli::progress("calibrate: " + std::to_string(o->pairs) + " poses at " + std::to_string(o->width) + "x" +
                         std::to_string(o->height));
    CalibrationReport rep;
    try {
      rep = simulate_hand_eye_calibration(scene, cam, psm, cc);
    } catch (const std::exception& e) {
      frdac::cli::progress(std::string("calibrate: ") + e.what());
      throw CLI::RuntimeError(1);
    }
    nlohmann::json j;
    j["status"] = to_string(rep.estimate.status);
    if (!rep.estimate.ok()) j["reason"] = rep.estimate.reason;
    j["pairs_requested"] = o->pairs;
    j["pairs_used"] = rep.estimate.pairs;
    j["poses_rejected"] = rep.rejected;
    j["noise_scale"] = o->noise_scale;
    j["seed"] = o->seed;
    j["refine"] = o->refine;
    if (rep.estimate.ok()) {
      j["rotation_error_deg"] = rep.error.rotation * 180.0 / std::numbers::pi;
      j["translation_error_mm"] = rep.error.translation * 1e3;
      j["camera_origin_error_mm"] = rep.error.camera_origin * 1e3;
      j["tre_roi_mm"] = rep.tre_roi * 1e3;
      j["rms_residual_mm"] = rep.estimate.rms_residual * 1e3;
      j["max_residual_mm"] = rep.estimate.max_residual * 1e3;
    } else {
      for (const char* k : {"rotation_error_deg", "translation_error_mm", "camera_origin_error_mm", "tre_roi_mm",
                            "rms_residual_mm", "max_residual_mm"})
        j[k] = nullptr;
    }
    j["mean_centre_error_mm"] = rep.mean_centre_error * 1e3;
    j["mean_tip_error_camera_mm"] = rep.mean_tip_error_camera * 1e3;
    j["gauss_newton_iterations"] = rep.estimate.iterations;
    auto matrix = [](const frdac::Rigid3& T) {
      nlohmann::json m = nlohmann::json::array();
      for (int r = 0; r < 4; ++r) {
        nlohmann::json row = nlohmann::json::array();
        for (int k = 0; k < 4; ++k) row.push_back(T.matrix()(r, k));
        m.push_back(row);
      }
      return m;
    };
    if (rep.estimate.ok()) j["T_psmbase_camera"] = matrix(rep.estimate.T_psmbase_camera);
    j["T_psmbase_camera_true"] = matrix(rep.T_psmbase_camera_true);
    nlohmann::json rej = nlohmann::json::array();
    for (const auto& pose : rep.poses)
      if (!pose.used) rej.push_back(pose.rejection);
    j["rejections"] = rej;
    j["ms"] = rep.wall_ms;
    frdac::cli::print_json(j);
    if (!rep.estimate.ok()) {
      frdac::cli::progress("calibrate: " + rep.estimate.reason);
      throw CLI::RuntimeError(1);
    }
  });
}

}  // namespace
FRDAC_REGISTER_COMMAND(add);
