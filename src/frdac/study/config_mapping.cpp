// How a StudyConfig maps onto the simulator's and the pipeline's configs (config_mapping.hpp).
#include "frdac/study/config_mapping.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "frdac/core/downsample.hpp"
#include "frdac/core/mesh_ops.hpp"
#include "frdac/experiment/config.hpp"
#include "frdac/nonrigid/bcpd.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/measure.hpp"
#include "frdac/sim/mtm.hpp"

namespace frdac::study {

namespace mapping {

using experiment::Method;

sim::CameraConfig camera_config(const experiment::StudyConfig& c, std::uint64_t seed) {
  sim::CameraConfig cc = c.camera.sensor;
  cc.seed = seed;
  cc.scale_noise(c.noise_scale);
  return cc;
}

sim::PsmConfig psm_config(const experiment::StudyConfig& c, std::uint64_t seed) {
  sim::PsmConfig pc = c.robot.arm;
  pc.dt = c.loop.world_dt;
  pc.tool_radius = c.ours.ctg_radius;
  pc.seed = seed;
  pc.scale_noise(c.noise_scale);
  return pc;
}

sim::TrajectoryConfig trajectory_config(const experiment::StudyConfig& c, const experiment::ScenarioConfig& s) {
  sim::TrajectoryConfig t = (s.reference == "ref2") ? sim::TrajectoryConfig::ref2() : sim::TrajectoryConfig::ref1();
  t.offset = s.d_n;
  t.n_full = s.n_full;
  // The reference's own clearance rule scales with the offset: Ref1 and Ref2 keep every point
  // >= 0.75 d_n outside the tissue, so every target is reachable from the engagement distance [A].
  (void)c;
  const sim::TrajectoryConfig base = t;
  t.min_clearance = base.min_clearance * (s.d_n / base.offset);
  return t;
}

pipeline::PipelineConfig pipeline_config(const experiment::StudyConfig& c, const experiment::ScenarioConfig& s,
                                         Method m) {
  pipeline::PipelineConfig p;
  p.method = m;
  p.registration = c.registration.tracker;
  p.camera_points = static_cast<std::size_t>(c.registration.n_m);
  // The paper lists "FPFH search radius = 0.02 m, normal radius = 0.06 m"; we read
  // the labels as swapped (normals on the smaller neighbourhood), see docs/pipeline.md.
  const double r_small = std::min(c.registration.fpfh_search_radius, c.registration.fpfh_normal_radius);
  const double r_large = std::max(c.registration.fpfh_search_radius, c.registration.fpfh_normal_radius);
  for (auto* f : {&p.registration.model_features, &p.registration.camera_features}) {
    f->normal_radius = r_small;
    f->feature_radius = r_large;
  }
  p.supervisor = c.loop.supervisor;
  p.nonrigid.enabled = c.registration.nonrigid;
  // Latency compensation belongs to our method, not to the loop: it runs in the paper's single loop
  // too (each iteration uses the model predicted at its own time); ours.predict_motion: false is
  // the paper's method.
  p.prediction.enabled = m == Method::Ours && c.ours.predict_motion;
  p.nonrigid.bcpp = nonrigid::phantom_bcpp_config();
  p.dibs.tree.stretch_factor = c.ours.dibs_stretch_factor;
  p.ctg_radius = c.ours.ctg_radius;
  p.ctg_length = c.ours.ctg_length;
  p.controller = c.controller.dissipative;
  // The constraint engages `engage_margin` before d_safe so that the *true* clearance stays above
  // d_safe despite registration, calibration and robot-tracking errors and the tissue's own motion
  // (a passive controller cannot push a still tool away from approaching tissue). The paper's
  // dynamic results quote "d_safe = 15 mm" (Sec. IV-B), i.e. a 5 mm margin. The margin has to cover
  // a model that is 60-160 ms old when used and a similarity that cannot follow the radial
  // pulsation; the margin sweep with and without motion prediction is in docs/BENCHMARKS.md (the
  // pipeline). 10 mm remains the safety distance the metrics check.
  // The margin applies to the deforming scenarios (the static trials are paper-faithful: engage at d_safe).
  p.controller.d_safe = experiment::engage_distance(c, s, m);
  p.bound = c.ours.bound;
  p.bound.enabled = m == Method::Ours && c.ours.bound.enabled;
  if (!(c.ours.bound.robot_tip_rms > 0.0)) p.bound.robot_tip_rms = c.robot.arm.bias_rms * c.noise_scale;
  p.bound.give = c.controller.dissipative.transition;  // the dissipative controller reaches full force over its transition region
  p.ryden = c.ryden.proxy;
  p.ryden_cloud_points = static_cast<std::size_t>(c.ryden.cloud_points);
  p.ryden_uncapped_every = static_cast<std::size_t>(c.ryden.uncapped_sample_every);
  p.surgeon = c.surgeon.virtual_surgeon;
  p.surgeon.epsilon = s.epsilon;
  p.surgeon.reach_when_blocked = s.reach_when_blocked;
  p.surgeon.hybrid.compliance = Vec3(c.controller.compliance[0], c.controller.compliance[1], c.controller.compliance[2]);
  p.surgeon.latch_violation = !c.surgeon.reset_violation_each_iteration;
  p.tick_period = experiment::loop_period(c, m);
  // The paper's stride_max is per loop iteration of its 43.48 Hz loop. Multi-rate: the virtual
  // surgeon's speed is that stride per camera period, so the same stride gives the same hand speed at
  // any haptic rate. Single loop (paper-faithful): one stride per iteration, so the hand speed follows
  // the method's loop rate as it did on the paper's hardware (Algorithm 1, line "send dx to PSM1").
  p.surgeon_speed = c.loop.paper_faithful_single_loop ? c.surgeon.virtual_surgeon.stride_max / p.tick_period
                                                      : c.surgeon.virtual_surgeon.stride_max * c.loop.camera_rate_hz;
  // Teleoperation: the console's mapping; its rotation (the camera view) is set per placement.
  p.teleop = c.teleop.console;
  p.teleop.enabled = s.mode == "teleop";
  return p;
}

phantom::DeformationConfig deformation_config(const experiment::StudyConfig& c, const experiment::ScenarioConfig& s,
                                              const TriangleMesh& rest) {
  phantom::DeformationConfig d = c.deformation.model;
  d.level = phantom::parse_level(s.deformation);
  // Progress-driven: the runner asks for each level (Deformation::request_level); time-driven: the clock.
  if (c.deformation.mixed_switch == "progress") d.mixed_segment_s = 0.0;
  const experiment::DeformationLevelConfig* lc = nullptr;
  double paper = 0.0;
  switch (d.level) {
    case phantom::Level::Slow: lc = &c.deformation.slow; paper = phantom::kPaperRangeSlow; break;
    case phantom::Level::Fast: lc = &c.deformation.fast; paper = phantom::kPaperRangeFast; break;
    case phantom::Level::SuperFast: lc = &c.deformation.super_fast; paper = phantom::kPaperRangeSuperFast; break;
    default: break;
  }
  if (lc) {
    d.frequency = lc->frequency_hz;
    // The calibrated amplitudes reproduce the paper's magnitudes on the procedural phantom; any
    // other magnitude (or mesh) is calibrated here by the same measurement.
    if (std::abs(lc->magnitude - paper) > 1e-9 || c.phantom.source != "procedural" || d.profile != phantom::Profile::Sine)
      d.amplitude = phantom::calibrate_amplitude(rest, d.level, lc->magnitude, {}, d.profile);
  }
  return d;
}

registration::TrackerConfig tracker_config(const experiment::StudyConfig& c) {
  const experiment::ScenarioConfig s = c.scenarios.empty() ? experiment::ScenarioConfig{} : c.scenarios.front();
  return pipeline_config(c, s, Method::Ours).registration;
}

std::pair<std::unique_ptr<sim::MtmDevice>, std::unique_ptr<sim::SimulatedOperator>> make_master_side(
    const experiment::StudyConfig& c, std::uint64_t seed) {
  const sim::MtmDeviceConfig& dc = c.teleop.mtm;
  sim::OperatorConfig oc = c.teleop.hand;
  oc.period = c.loop.world_dt;
  oc.seed = seed;
  return {std::make_unique<sim::MtmDevice>(dc, Vec3::Zero()), std::make_unique<sim::SimulatedOperator>(oc, Vec3::Zero())};
}

PointCloud model_cloud(const experiment::StudyConfig& c, const TriangleMesh& mesh) {
  PointCloud all = vertices_as_cloud(mesh);
  if (all.normals.size() != all.points.size()) all.normals = area_weighted_vertex_normals(mesh);
  return downsample_farthest(all, static_cast<std::size_t>(c.registration.n_s));
}

}  // namespace mapping

}  // namespace frdac::study
