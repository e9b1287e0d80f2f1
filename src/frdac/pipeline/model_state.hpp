#pragma once
/// @file model_state.hpp
/// Private to the pipeline (pipeline.cpp, pipeline_bound.cpp): one published model version, the
/// state the camera half hands to the haptic side. Not installed API.

#include <chrono>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "frdac/pipeline/pipeline.hpp"

namespace frdac::pipeline {

/// One published model version (immutable once published).
struct FrdacPipeline::ModelState {
  std::uint64_t version = 0;
  double t_capture = 0.0;
  double registration_ms = 0.0;
  std::chrono::steady_clock::time_point published;
  Affine3 T_psmbase_model = Affine3::Identity();
  std::vector<Vec3> reference_R;
  std::vector<Vec3> cloud_R;  // Rydén: downsampled camera cloud in R
  std::shared_ptr<const Prediction> prediction;  // ours, similarity models, prediction enabled
  std::uint64_t dibs_version = 0;  // ours: the DIBS snapshot this state goes with (0 = not checked)
  // Error bound inputs measured on this frame (ours, bound.enabled).
  ResidualStats residual;                 // camera points near the tool vs the registered model [m]; bias = b_reg
  double local_offset = 0.0;              // [m] o_k, subtracted from the model's clearance (local_correction)
  double ahead_horizon = 0.0;             // [s] how far ahead e_k was measured (0: not measured)
  double motion_speed = 0.0;              // [m/s] fastest control point between the last two frames
  double prediction_error_rms = std::numeric_limits<double>::quiet_NaN();  // [m] recent one-frame-ahead errors
};

}  // namespace frdac::pipeline
