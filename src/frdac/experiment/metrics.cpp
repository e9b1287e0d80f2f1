#include "frdac/experiment/metrics.hpp"
#include "frdac/core/closest_point.hpp"
#include "frdac/core/io.hpp"
#include "frdac/experiment/metrics_json.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>

namespace frdac::experiment {
using detail::finite_or_null;
using detail::kInf;
using detail::stat;
using detail::write_text;

namespace {

namespace fs = std::filesystem;
using nlohmann::json;


std::vector<double> finite_values(const std::vector<TickRecord>& ticks, double TickRecord::*field) {
  std::vector<double> v;
  v.reserve(ticks.size());
  for (const auto& t : ticks) {
    if (std::isfinite(t.*field)) v.push_back(t.*field);
  }
  return v;
}

/// d_traj, the curve distance, d_phantom, the true clearance and the d_safe count over ticks [b, e).
PhaseMetrics phase_metrics(std::span<const TickRecord> ticks, double d_safe, double start_s, double end_s) {
  PhaseMetrics p;
  p.n_points = ticks.size();
  p.start_s = start_s;
  p.run_time_s = std::max(0.0, end_s - start_s);
  std::vector<double> traj, curve, phantom, clear;
  traj.reserve(ticks.size());
  for (const auto& t : ticks) {
    traj.push_back((t.tip_R - t.target_R).norm());
    if (std::isfinite(t.d_traj_polyline_m)) curve.push_back(t.d_traj_polyline_m);
    if (std::isfinite(t.d_phantom_m)) phantom.push_back(t.d_phantom_m);
    if (std::isfinite(t.clearance_true_m)) {
      clear.push_back(t.clearance_true_m);
      if (t.clearance_true_m < d_safe) ++p.ticks_below_d_safe_true;
    }
  }
  p.d_traj = describe(traj);
  p.d_traj_curve = describe(curve);
  p.d_phantom = describe(phantom);
  p.clearance_true = describe(clear);
  return p;
}


}  // namespace

std::string_view level_code_name(std::uint8_t level) {
  switch (level) {
    case 0: return "static";
    case 1: return "slow";
    case 2: return "fast";
    case 3: return "super-fast";
    default: return "unknown";
  }
}

std::string_view tick_state_name(TickState s) {
  switch (s) {
    case TickState::Free: return "free";
    case TickState::Constrained: return "constrained";
    case TickState::Holding: return "holding";
    case TickState::Stopped: return "stopped";
  }
  return "unknown";
}

std::string_view termination_name(Termination t) {
  switch (t) {
    case Termination::Completed: return "completed";
    case Termination::Timeout: return "timeout";
    case Termination::Stopped: return "stopped";
    case Termination::Error: return "error";
  }
  return "error";
}

RunInfo make_run_info(const StudyConfig& config, const ScenarioConfig& scenario, Method method, int run) {
  RunInfo info;
  info.scenario = scenario.name;
  info.method = method;
  info.run = run;
  info.seed = run_seed(config, scenario, run);
  info.d_safe = effective_d_safe(config, scenario, method);
  info.n_full = scenario.n_full;
  info.epsilon = scenario.epsilon;
  info.clock = "simulated";  // the study runs in simulated time; wall-clock runs: bench pipeline, the ROS node
  info.loop_mode = config.loop.paper_faithful_single_loop ? "single-loop" : "multi-rate";
  // Ours with the error bound engages at d_safe + m(t) <= d_safe + error_bound_max: its widest reach.
  info.engage_clearance = method == Method::Ours
                              ? engage_distance(config, scenario, method) + (config.ours.bound.enabled ? config.ours.bound.max_bound : 0.0)
                              : config.ryden.proxy.rf + std::max(config.ryden.proxy.r1, config.ryden.proxy.r2) - config.ours.ctg_radius;
  if (method == Method::Ours) {
    info.registration_source = static_cast<std::size_t>(config.registration.n_s);
    info.registration_target = static_cast<std::size_t>(config.registration.n_m);
  }
  return info;
}

double paper_frequency_hz(double mean_registration_s, double mean_ac_eval_s) {
  const double total = (std::isfinite(mean_registration_s) ? mean_registration_s : 0.0) +
                       (std::isfinite(mean_ac_eval_s) ? mean_ac_eval_s : 0.0);
  return total > 0.0 ? 1.0 / total : 0.0;
}

double distance_to_closed_polyline(const Vec3& p, std::span<const Vec3> ref) {
  return frdac::distance_to_closed_polyline(p, ref);
}

double nearest_point_distance(const Vec3& p, std::span<const Vec3> cloud) {
  double best2 = kInf;
  for (const auto& q : cloud) best2 = std::min(best2, (p - q).squaredNorm());
  return std::sqrt(best2);
}

// ------------------------------------------------------------------------------------------------

RunLog::RunLog(RunInfo info, std::size_t reserve_ticks) : info_(std::move(info)) {
  ticks_.reserve(reserve_ticks);
}

std::vector<double> RunLog::d_traj_samples() const {
  std::vector<double> v;
  v.reserve(ticks_.size());
  for (const auto& t : ticks_) v.push_back((t.tip_R - t.target_R).norm());
  return v;
}

std::vector<double> RunLog::d_phantom_samples() const { return finite_values(ticks_, &TickRecord::d_phantom_m); }

RunMetrics RunLog::metrics() const {
  RunMetrics m;
  m.info = info_;
  m.end = end_;
  if (!finished_) {
    m.end.termination = Termination::Error;
    m.end.reason = "run log not finished";
    if (!ticks_.empty()) m.end.run_time_s = ticks_.back().t_s;
  }
  m.completed = finished_ && end_.termination == Termination::Completed;
  m.n_points = ticks_.size();
  m.d_traj = describe(d_traj_samples());
  m.d_traj_polyline = describe(finite_values(ticks_, &TickRecord::d_traj_polyline_m));
  m.d_phantom = describe(d_phantom_samples());
  m.clearance_true = describe(finite_values(ticks_, &TickRecord::clearance_true_m));
  m.ac_eval = describe(finite_values(ticks_, &TickRecord::ac_eval_s));
  m.registration = describe(finite_values(ticks_, &TickRecord::registration_s));
  m.update_latency = describe(finite_values(ticks_, &TickRecord::update_latency_s));
  m.tick_cost = describe(finite_values(ticks_, &TickRecord::tick_cost_s));

  std::vector<double> dt;
  dt.reserve(ticks_.size());
  for (std::size_t i = 0; i < ticks_.size(); ++i) {
    const auto& t = ticks_[i];
    double interval = 0.0;  // the time this tick's state lasted
    if (i + 1 < ticks_.size()) {
      interval = ticks_[i + 1].t_s - t.t_s;
      dt.push_back(interval);
    } else {
      interval = std::max(0.0, m.end.run_time_s - t.t_s);
    }
    if (std::isfinite(t.clearance_true_m)) {
      if (t.clearance_true_m < info_.d_safe) {
        ++m.violations_true_surface;
        m.below_d_safe_duration_s += interval;
      }
      if (t.clearance_true_m < 0.0) {
        ++m.penetration_ticks;
        m.penetration_duration_s += interval;
      }
    }
    if (t.violation) {
      ++m.constrained_ticks;
      if (std::isfinite(info_.engage_clearance) && std::isfinite(t.clearance_true_m) &&
          t.clearance_true_m > info_.engage_clearance + kFalseConstraintSlack)
        ++m.false_constraint_ticks;
    }
    if (t.state == TickState::Holding) ++m.holding_ticks;
    if (t.state == TickState::Stopped) ++m.stopped_ticks;
  }
  m.tick_interval = describe(dt);

  // Approach (target 0) and tracking (from the first target reached on): target_index never
  // decreases, so the first tick with index >= 1 splits the run.
  const auto split = std::find_if(ticks_.begin(), ticks_.end(), [](const TickRecord& t) { return t.target_index >= 1; });
  const std::size_t k = static_cast<std::size_t>(split - ticks_.begin());
  const double t_split = split != ticks_.end() ? split->t_s : m.end.run_time_s;
  const std::span<const TickRecord> all(ticks_);
  m.approach = phase_metrics(all.subspan(0, k), info_.d_safe, 0.0, t_split);
  m.tracking = phase_metrics(all.subspan(k), info_.d_safe, t_split, m.end.run_time_s);
  m.reached_first_target = split != ticks_.end();

  std::vector<double> err, unc, prep, it, it_unc;
  for (const auto& t : ticks_) {
    if (std::isfinite(t.clearance_true_m) && t.clearance_true_m < kModelErrorWindow && std::isfinite(t.model_clearance_m)) {
      const double e = std::abs(t.model_clearance_m - t.clearance_true_m);
      err.push_back(e);
      if (std::isfinite(t.margin_m)) {
        ++m.margin_ticks;
        if (e > t.margin_m) ++m.margin_miss_ticks;
      }
    }
    if (std::isfinite(t.ac_eval_uncapped_s)) {
      unc.push_back(t.ac_eval_uncapped_s);
      it_unc.push_back(static_cast<double>(t.proxy_iterations_uncapped));
    }
    if (std::isfinite(t.cloud_prep_s)) prep.push_back(t.cloud_prep_s);
    if (info_.method == Method::Ryden && std::isfinite(t.ac_eval_s)) it.push_back(static_cast<double>(t.proxy_iterations));
    const std::string_view level = level_code_name(t.level);
    if (std::find(m.levels_seen.begin(), m.levels_seen.end(), level) == m.levels_seen.end())
      m.levels_seen.emplace_back(level);
  }
  m.model_error = describe(err);
  m.margin = describe(finite_values(ticks_, &TickRecord::margin_m));
  m.ac_eval_uncapped = describe(unc);
  m.cloud_prep = describe(prep);
  m.proxy_iterations = describe(it);
  m.proxy_iterations_uncapped = describe(it_unc);

  // Each method is charged what it does (Table I): Rydén registers nothing of its own.
  const bool ours = info_.method == Method::Ours;
  const double ac_mean = m.ac_eval.n ? m.ac_eval.mean : 0.0;
  const double reg_mean = ours && m.registration.n ? m.registration.mean : 0.0;
  m.frequency_capped_hz = paper_frequency_hz(reg_mean, ac_mean);
  m.frequency_hz = !ours && m.ac_eval_uncapped.n ? paper_frequency_hz(0.0, m.ac_eval_uncapped.mean) : m.frequency_capped_hz;
  if (std::isfinite(m.end.haptic_rate_hz) && m.end.haptic_rate_hz > 0.0) {
    m.haptic_rate_hz = m.end.haptic_rate_hz;
  } else if (ticks_.size() >= 2) {
    const double span = ticks_.back().t_s - ticks_.front().t_s;
    if (span > 0.0) m.haptic_rate_hz = static_cast<double>(ticks_.size() - 1) / span;
  }
  if (m.n_points > 0) m.time_per_point_s = m.end.run_time_s / static_cast<double>(m.n_points);
  return m;
}

nlohmann::json PhaseMetrics::to_json() const {
  constexpr double mm = 1e3;
  json j;
  j["n_points"] = n_points;
  j["start_s"] = start_s;
  j["run_time_s"] = run_time_s;
  j["d_traj_mm"] = stat(d_traj, &Description::mean, mm);
  j["d_traj_curve_mm"] = stat(d_traj_curve, &Description::mean, mm);
  j["d_phantom_mm"] = stat(d_phantom, &Description::mean, mm);
  j["min_clearance_true_mm"] = stat(clearance_true, &Description::min, mm);
  j["ticks_below_d_safe_true"] = ticks_below_d_safe_true;
  return j;
}

nlohmann::json RunMetrics::to_json() const {
  constexpr double mm = 1e3;
  constexpr double ms = 1e3;
  constexpr double us = 1e6;
  json j;
  j["scenario"] = info.scenario;
  j["method"] = std::string(method_name(info.method));
  j["run"] = info.run;
  j["seed"] = info.seed;
  j["clock"] = info.clock;
  j["loop_mode"] = info.loop_mode;
  j["completed"] = completed;
  j["termination"] = std::string(termination_name(end.termination));
  j["reason"] = end.reason;
  j["run_time_s"] = end.run_time_s;
  j["run_time_wall_s"] = end.wall_time_s;
  j["n_points"] = n_points;
  j["targets_reached"] = end.targets_reached;
  j["targets_reached_blocked"] = end.targets_reached_blocked;
  j["n_full"] = info.n_full;
  j["d_safe_mm"] = info.d_safe * mm;
  j["epsilon_mm"] = info.epsilon * mm;
  j["time_per_point_s"] = time_per_point_s;

  j["d_traj_mm"] = stat(d_traj, &Description::mean, mm);
  j["d_traj_sd_mm"] = stat(d_traj, &Description::sd, mm);
  j["d_traj_median_mm"] = stat(d_traj, &Description::median, mm);
  j["d_traj_max_mm"] = stat(d_traj, &Description::max, mm);
  j["d_traj_polyline_mm"] = stat(d_traj_polyline, &Description::mean, mm);
  j["d_traj_polyline_sd_mm"] = stat(d_traj_polyline, &Description::sd, mm);
  j["d_traj_polyline_max_mm"] = stat(d_traj_polyline, &Description::max, mm);
  j["d_phantom_mm"] = stat(d_phantom, &Description::mean, mm);
  j["d_phantom_sd_mm"] = stat(d_phantom, &Description::sd, mm);
  j["d_phantom_min_mm"] = stat(d_phantom, &Description::min, mm);
  j["d_phantom_n"] = d_phantom.n;

  j["min_clearance_true_mm"] = stat(clearance_true, &Description::min, mm);
  j["mean_clearance_true_mm"] = stat(clearance_true, &Description::mean, mm);
  j["clearance_true_n"] = clearance_true.n;
  j["violations_true_surface"] = violations_true_surface;
  j["below_d_safe_duration_s"] = below_d_safe_duration_s;
  j["penetration_ticks"] = penetration_ticks;
  j["penetration_duration_s"] = penetration_duration_s;
  j["constrained_ticks"] = constrained_ticks;
  j["false_constraint_ticks"] = false_constraint_ticks;
  j["engage_clearance_mm"] = std::isfinite(info.engage_clearance) ? json(info.engage_clearance * mm) : json(nullptr);
  j["holding_ticks"] = holding_ticks;
  j["stopped_ticks"] = stopped_ticks;

  j["ac_eval_ms_median"] = stat(ac_eval, &Description::median, ms);
  j["ac_eval_ms_mean"] = stat(ac_eval, &Description::mean, ms);
  j["ac_eval_ms_sd"] = stat(ac_eval, &Description::sd, ms);
  j["ac_eval_ms_p99"] = stat(ac_eval, &Description::p99, ms);
  j["ac_eval_ms_max"] = stat(ac_eval, &Description::max, ms);
  j["ac_eval_n"] = ac_eval.n;
  j["ac_model_size"] = info.ac_model_size;
  j["registration_ms_mean"] = stat(registration, &Description::mean, ms);
  j["registration_ms_median"] = stat(registration, &Description::median, ms);
  j["registrations"] = registration.n;
  j["registration_size"] = json::array({info.registration_source, info.registration_target});
  j["fpfh_ms"] = finite_or_null(info.fpfh_s * ms);
  j["frequency_hz"] = frequency_hz;

  j["haptic_rate_hz"] = haptic_rate_hz;
  j["haptic_ticks"] = end.haptic_ticks > 0 ? end.haptic_ticks : n_points;
  j["tick_interval_us_sd"] = stat(tick_interval, &Description::sd, us);
  j["tick_interval_us_p99"] = stat(tick_interval, &Description::p99, us);
  j["tick_cost_us_median"] = stat(tick_cost, &Description::median, us);
  j["tick_cost_us_p99"] = stat(tick_cost, &Description::p99, us);
  j["update_latency_ms_median"] = stat(update_latency, &Description::median, ms);
  j["update_latency_ms_p99"] = stat(update_latency, &Description::p99, ms);
  j["updates"] = update_latency.n;

  j["approach"] = approach.to_json();
  j["tracking"] = tracking.to_json();
  j["reached_first_target"] = reached_first_target;
  j["model_error_at_tool_mm"] = stat(model_error, &Description::mean, mm);
  j["model_error_at_tool_p95_mm"] = stat(model_error, &Description::p95, mm);
  j["model_error_at_tool_max_mm"] = stat(model_error, &Description::max, mm);
  j["model_error_n"] = model_error.n;
  j["levels_seen"] = levels_seen;
  j["fpfh_model_ms"] = finite_or_null(info.fpfh_model_s * ms);
  j["frequency_capped_hz"] = frequency_capped_hz;
  j["margin_coverage_miss_fraction"] =
      margin_ticks ? json(static_cast<double>(margin_miss_ticks) / static_cast<double>(margin_ticks)) : json(nullptr);
  j["margin_ticks"] = margin_ticks;
  if (const TeleopRunStats& t = end.teleop; t.teleop) {
    j["mtm_port_max_prefix_energy_J"] = finite_or_null(t.mtm_port_max_prefix_energy);
    j["mtm_port_net_energy_J"] = finite_or_null(t.mtm_port_net_energy);
    j["operator_work_against_constraint_J"] = finite_or_null(t.operator_work_against_constraint);
    j["servo_cf_rate_hz"] = finite_or_null(t.servo_cf_rate_hz);
    j["servo_cf_commands"] = t.servo_cf_commands;
    j["backstop_ticks"] = t.backstop_ticks;
    j["max_force_mtm_N"] = t.max_force_mtm;
    j["mtm_damping_bound_ratio"] = finite_or_null(t.damping_bound_ratio);
  }
  j["margin_mm_mean"] = stat(margin, &Description::mean, mm);
  j["margin_mm_max"] = stat(margin, &Description::max, mm);
  if (info.method == Method::Ryden) {
    j["ac_eval_uncapped_ms_mean"] = stat(ac_eval_uncapped, &Description::mean, ms);
    j["ac_eval_uncapped_ms_median"] = stat(ac_eval_uncapped, &Description::median, ms);
    j["ac_eval_uncapped_ms_p99"] = stat(ac_eval_uncapped, &Description::p99, ms);
    j["ac_eval_uncapped_ms_max"] = stat(ac_eval_uncapped, &Description::max, ms);
    j["ac_eval_uncapped_ms_min"] = stat(ac_eval_uncapped, &Description::min, ms);
    j["ac_eval_uncapped_n"] = ac_eval_uncapped.n;
    j["cloud_prep_ms_mean"] = stat(cloud_prep, &Description::mean, ms);
    j["proxy_iterations_mean"] = stat(proxy_iterations, &Description::mean, 1.0);
    j["proxy_iterations_max"] = stat(proxy_iterations, &Description::max, 1.0);
    j["proxy_iterations_uncapped_mean"] = stat(proxy_iterations_uncapped, &Description::mean, 1.0);
    j["proxy_iterations_uncapped_max"] = stat(proxy_iterations_uncapped, &Description::max, 1.0);
    j["proxy_max_iterations"] = info.proxy_max_iterations;
    j["proxy_max_iterations_uncapped"] = info.proxy_max_iterations_uncapped;
  }
  return j;
}

const std::vector<std::string_view>& csv_columns() {
  static const std::vector<std::string_view> cols{
      "t_s",          "wall_s",          "target_index",      "tip_x_m",       "tip_y_m",
      "tip_z_m",      "target_x_m",      "target_y_m",        "target_z_m",    "d_traj_m",
      "d_traj_polyline_m", "d_phantom_m", "clearance_true_m", "below_d_safe_true", "violation",
      "ac_eval_us",   "registration_ms", "update_latency_ms", "tick_cost_us",  "force_x_n",
      "force_y_n",    "force_z_n",       "state",             "level",         "deform_s",
      "region",       "model_clearance_m", "ac_eval_uncapped_us", "proxy_iterations", "proxy_iterations_uncapped",
      "cloud_prep_ms", "margin_m", "margin_reg_bias_m", "margin_reg_m", "margin_cal_m", "margin_motion_m",
      "margin_robot_m", "margin_give_m", "force_gain", "force_mtm_x_n", "force_mtm_y_n", "force_mtm_z_n",
      "mtm_port_energy_j", "margin_local_offset_m"};
  return cols;
}

void RunLog::write_csv(const std::string& path) const {
  fmt::memory_buffer buf;
  auto out = std::back_inserter(buf);
  const auto& cols = csv_columns();
  for (std::size_t i = 0; i < cols.size(); ++i) fmt::format_to(out, "{}{}", i ? "," : "", cols[i]);
  fmt::format_to(out, "\n");
  for (const auto& t : ticks_) {
    const double d_traj = (t.tip_R - t.target_R).norm();
    const int below = std::isfinite(t.clearance_true_m) && t.clearance_true_m < info_.d_safe ? 1 : 0;
    fmt::format_to(out, "{:.10g},{:.10g},{},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},{:.10g},", t.t_s,
                   t.wall_s, t.target_index, t.tip_R.x(), t.tip_R.y(), t.tip_R.z(), t.target_R.x(), t.target_R.y(),
                   t.target_R.z(), d_traj);
    fmt::format_to(out, "{:.10g},{:.10g},{:.10g},{},{},{:.6g},{:.6g},{:.6g},{:.6g},", t.d_traj_polyline_m,
                   t.d_phantom_m, t.clearance_true_m, below, t.violation ? 1 : 0, t.ac_eval_s * 1e6,
                   t.registration_s * 1e3, t.update_latency_s * 1e3, t.tick_cost_s * 1e6);
    fmt::format_to(out, "{:.8g},{:.8g},{:.8g},{},{},{:.6g},{},", t.force_R.x(), t.force_R.y(), t.force_R.z(),
                   tick_state_name(t.state), static_cast<int>(t.level), t.deform_s, static_cast<int>(t.region));
    fmt::format_to(out, "{:.10g},{:.6g},{},{},{:.6g},", t.model_clearance_m, t.ac_eval_uncapped_s * 1e6,
                   t.proxy_iterations, t.proxy_iterations_uncapped, t.cloud_prep_s * 1e3);
    fmt::format_to(out, "{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},", t.margin_m, t.margin_registration_bias_m,
                   t.margin_registration_m, t.margin_calibration_m, t.margin_motion_m, t.margin_robot_m, t.margin_give_m);
    fmt::format_to(out, "{:.6g},{:.8g},{:.8g},{:.8g},{:.8g},{:.6g}\n", t.force_gain, t.force_mtm.x(), t.force_mtm.y(),
                   t.force_mtm.z(), t.mtm_port_energy_J, t.local_offset_m);
  }
  write_text(path, std::string(buf.data(), buf.size()));
}

void RunLog::write_json(const std::string& path) const { write_text(path, metrics().to_json().dump(2) + "\n"); }

std::string run_file_stem(const std::string& study_dir, std::string_view scenario, Method method, int run) {
  return (fs::path(study_dir) / "runs" / std::string(scenario) / std::string(method_name(method)) /
          ("run" + std::to_string(run)))
      .string();
}

void RunLog::write_files(const std::string& study_dir) const {
  const std::string stem = run_file_stem(study_dir, info_.scenario, info_.method, info_.run);
  write_csv(stem + ".csv");
  write_json(stem + ".json");
}

void write_reference_csv(const std::string& study_dir, std::string_view scenario, std::span<const Vec3> ref_R) {
  fmt::memory_buffer buf;
  auto out = std::back_inserter(buf);
  fmt::format_to(out, "index,x_m,y_m,z_m\n");
  for (std::size_t i = 0; i < ref_R.size(); ++i) {
    fmt::format_to(out, "{},{:.10g},{:.10g},{:.10g}\n", i, ref_R[i].x(), ref_R[i].y(), ref_R[i].z());
  }
  write_text((fs::path(study_dir) / "runs" / std::string(scenario) / "reference.csv").string(),
             std::string(buf.data(), buf.size()));
}

// ------------------------------------------------------------------------------------------------

}  // namespace frdac::experiment
