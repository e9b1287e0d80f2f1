#include "frdac/experiment/deviations.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace frdac::experiment {

nlohmann::json deviations(const StudyConfig& c) {
  nlohmann::json out = nlohmann::json::array();
  auto add = [&](std::string key, std::string value, std::string paper, std::string note) {
    out.push_back({{"key", std::move(key)}, {"value", std::move(value)}, {"paper", std::move(paper)}, {"note", std::move(note)}});
  };
  const bool ours = std::find(c.methods.begin(), c.methods.end(), Method::Ours) != c.methods.end();
  const bool ryden = std::find(c.methods.begin(), c.methods.end(), Method::Ryden) != c.methods.end();
  const bool single = c.loop.paper_faithful_single_loop;
  if (ours) {
    if (c.ours.bound.enabled)
      add("ours.error_bound", fmt::format("engage at d_safe + m(t), {:g} sigma", c.ours.bound.coverage_sigma),
          "engage at d_safe (Sec. IV-B quotes d_safe = 15 mm for the dynamic runs)",
          "an online bound on the model's clearance error at the tool keeps d_safe on the true surface");
    else if (c.ours.engage_margin > 0.0)
      add("ours.engage_margin_m", fmt::format("{:.1f} mm (deforming scenarios: engage at {:.1f} mm)", c.ours.engage_margin * 1e3,
                                               (c.ours.d_safe + c.ours.engage_margin) * 1e3),
          "0 (engage at d_safe; Sec. IV-B quotes d_safe = 15 mm for the dynamic runs)",
          "keeps the true clearance above d_safe under registration, calibration and robot error");
    if (c.ours.predict_motion)
      add("ours.predict_motion", "true", "false (the newest model as captured)",
          "latency compensation: each tick uses the model predicted at its own time from the recent registrations");
    if (c.registration.tracker.refine_similarity)
      add("registration.dense_refinement", "true", "false (the robust solver on the reused correspondences)",
          "dense similarity ICP on the whole visible surface after each frame's robust re-solve");
    if (c.registration.tracker.refine_affine)
      add("registration.affine_refinement", "true (12-dof affine after the similarity)",
          "TEASER++'s similarity with scale (the paper's \"affine registration\", T_4x4 and a scale)",
          "a general affine also follows anisotropic deformation");
    if (c.registration.nonrigid) add("registration.nonrigid", "true (BCPD++ every frame)", "none", "non-rigid AC generation");
    if (!c.registration.tracker.reuse_correspondences)
      add("registration.fpfh_first_round_only", "false (features every frame)", "true (FPFH once, correspondences reused)", "");
    add("ours.ctg (shape)", fmt::format("capsule: radius {:.1f} mm, length {:.1f} mm, hemispherical ends", c.ours.ctg_radius * 1e3,
                                        c.ours.ctg_length * 1e3),
        "cylinder of radius 5 mm, length not given", "a capsule has an exact, cheap distance to a triangle (docs/proximity.md)");
  }
  if (c.loop.supervisor.enabled)
    add("loop.supervisor", "true", "none", "hold on stale or failed frames, stop when it lasts, retreat on a breach");
  if (!single) {
    add("loop.paper_faithful_single_loop", fmt::format("false: constraint at {:.0f} Hz, registration at camera rate ({:.0f} Hz)",
                                                       c.loop.haptic_rate_hz, c.loop.camera_rate_hz),
        "one sequential loop per method (43.48 Hz ours, 35.71 Hz Rydén, Table I)",
        "haptic cues need >= 1 kHz; the loop never waits for the registration");
    add("surgeon hand speed", fmt::format("{:.0f} mm/s for both methods (stride_max x camera rate)",
                                          c.surgeon.virtual_surgeon.stride_max * c.loop.camera_rate_hz * 1e3),
        "one stride per loop iteration, so the faster loop moves faster",
        "the same hand for both methods: run time cannot favour the cheaper evaluation");
    if (ryden)
      add("ryden.max_iterations", fmt::format("{} per tick (the proxy carries over to the next tick)", c.ryden.proxy.max_iterations),
          "uncapped (an evaluation runs until the proxy converges)",
          "a 1 kHz loop cannot wait for a slow evaluation; the uncapped cost is measured beside the loop");
  } else if (!c.loop.single_loop_periods_from.empty()) {
    add("loop.single_loop_periods_from", c.loop.single_loop_periods_from, "the periods of Table I (23 ms / 28 ms)",
        "the iteration periods are this machine's measured costs");
  }
  if (c.surgeon.virtual_surgeon.hybrid.constrained_step != ConstrainedStep::unit_mm)
    add("surgeon.constrained_step", std::string(constrained_step_name(c.surgeon.virtual_surgeon.hybrid.constrained_step)),
        "unit-mm (the unit vector of S F_AC, read in mm)", "docs/control.md");
  if (c.surgeon.reset_violation_each_iteration)
    add("surgeon.reset_violation_each_iteration", "true", "false (Algorithm 1 never resets the flag)", "docs/control.md");
  if (c.camera.sensor.width != 1280 || c.camera.sensor.height != 800)
    add("camera resolution", fmt::format("{} x {} px", c.camera.sensor.width, c.camera.sensor.height), "1280 x 800 px (the sensor)",
        "keeps one simulated frame ~15 ms on one core");
  if (c.noise_scale != 1.0) add("noise_scale", fmt::format("{:g}", c.noise_scale), "1 (the testbed's nominal noise)", "");
  int dyn_runs = 0, static_runs = 0;
  for (const auto& s : c.scenarios) (s.deformation == "static" ? static_runs : dyn_runs) = effective_runs(c, s);
  if (dyn_runs && dyn_runs != 4)
    add("runs_per_level", std::to_string(dyn_runs), "4 runs per level", "enough runs for a Welch test per check");
  if (static_runs && static_runs != 1)
    add("scenarios.static.runs", std::to_string(static_runs), "1 trial (tested across its ticks)",
        "per-run means: the ticks of one trial are not independent samples");
  return out;
}

}  // namespace frdac::experiment
