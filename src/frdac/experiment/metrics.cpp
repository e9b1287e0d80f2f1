#include "frdac/experiment/metrics.hpp"
#include "frdac/core/closest_point.hpp"
#include "frdac/core/io.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>

namespace frdac::experiment {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// A statistic scaled for JSON, or null when the sample was empty.
json stat(const Description& d, double Description::*field, double scale) {
  if (d.n == 0) return nullptr;
  return d.*field * scale;
}

json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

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

void ensure_parent(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw MetricsError(path + ": cannot create directory " + parent.string() + ": " + ec.message());
}

void write_text(const std::string& path, const std::string& text) {
  ensure_parent(path);
  try {
    write_file_atomic(path, text);
  } catch (const IoError& e) {
    throw MetricsError(e.what());
  }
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
                              ? engage_distance(config, scenario, method) + (config.ours.error_bound ? config.ours.error_bound_max : 0.0)
                              : config.ryden.rf + std::max(config.ryden.r1, config.ryden.r2) - config.ours.ctg_radius;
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

StudySummary::StudySummary(std::vector<std::string> scenario_order) : order_(std::move(scenario_order)) {}

void StudySummary::add(const RunLog& log) {
  const RunMetrics m = log.metrics();
  add(m, log.d_traj_samples(), log.d_phantom_samples());
}

void StudySummary::add(const RunMetrics& metrics, std::span<const double> d_traj_samples,
                       std::span<const double> d_phantom_samples) {
  Entry e;
  e.metrics = metrics;
  // Keep per-tick samples only for the lowest-numbered run of each scenario/method (bounded memory,
  // and the same result whatever order the runs are added in).
  Entry* holder = nullptr;
  for (auto& r : runs_) {
    if (r.metrics.info.scenario == metrics.info.scenario && r.metrics.info.method == metrics.info.method &&
        r.holds_samples) {
      holder = &r;
    }
  }
  if (holder == nullptr || metrics.info.run < holder->metrics.info.run) {
    if (holder != nullptr) {
      holder->d_traj_ticks = {};
      holder->d_phantom_ticks = {};
      holder->holds_samples = false;
    }
    e.d_traj_ticks.assign(d_traj_samples.begin(), d_traj_samples.end());
    e.d_phantom_ticks.assign(d_phantom_samples.begin(), d_phantom_samples.end());
    e.holds_samples = true;
  }
  if (std::find(order_.begin(), order_.end(), metrics.info.scenario) == order_.end()) {
    order_.push_back(metrics.info.scenario);
  }
  runs_.push_back(std::move(e));
}

namespace {

json test_json(const TTestResult& r, std::string_view basis, double scale) {
  json j;
  j["test"] = "welch";
  j["basis"] = std::string(basis);
  j["status"] = std::string(to_string(r.status));
  j["t"] = finite_or_null(r.t);
  j["df"] = r.df;
  j["p"] = r.p;
  j["significance"] = std::string(significance_label(r.p));
  j["n_ours"] = r.n1;
  j["n_ryden"] = r.n2;
  j["mean_ours"] = r.mean1 * scale;
  j["mean_ryden"] = r.mean2 * scale;
  j["sd_ours"] = r.sd1 * scale;
  j["sd_ryden"] = r.sd2 * scale;
  return j;
}

json p_or_null(const TTestResult& r) {
  return r.status == TestStatus::Ok || r.status == TestStatus::ZeroVariance ? json(r.p) : json(nullptr);
}

json mean_json(const std::vector<double>& v, double scale) { return v.empty() ? json(nullptr) : json(mean(v) * scale); }
json sd_json(const std::vector<double>& v, double scale) { return v.size() < 2 ? json(nullptr) : json(sd(v) * scale); }

/// Values of one per-run statistic over runs (runs where it is empty are skipped).
std::vector<double> over_runs(const std::vector<const RunMetrics*>& runs,
                              const std::function<const Description&(const RunMetrics&)>& d,
                              double Description::*field = &Description::mean) {
  std::vector<double> v;
  for (const RunMetrics* m : runs)
    if (const Description& x = d(*m); x.n) v.push_back(x.*field);
  return v;
}

/// The tracking / approach split, the model error at the tool and the levels seen, per method.
/// Teleoperated runs: the energy at the MTM port (max over runs: one non-passive run fails the
/// scenario), the operator's work, the force command rate (mean and the slowest run).
void add_teleop_fields(json& mj, json& per_run, const std::vector<const RunMetrics*>& runs) {
  double max_prefix = -kInf, rate_min = kInf;
  std::vector<double> work, rate;
  std::size_t backstop = 0, n = 0;
  for (const RunMetrics* m : runs) {
    const TeleopRunStats& t = m->end.teleop;
    if (!t.teleop) continue;
    ++n;
    if (std::isfinite(t.mtm_port_max_prefix_energy)) max_prefix = std::max(max_prefix, t.mtm_port_max_prefix_energy);
    if (std::isfinite(t.operator_work_against_constraint)) work.push_back(t.operator_work_against_constraint);
    if (std::isfinite(t.servo_cf_rate_hz)) {
      rate.push_back(t.servo_cf_rate_hz);
      rate_min = std::min(rate_min, t.servo_cf_rate_hz);
    }
    backstop += t.backstop_ticks;
    per_run["mtm_port_max_prefix_energy_J"].push_back(finite_or_null(t.mtm_port_max_prefix_energy));
    per_run["operator_work_against_constraint_J"].push_back(finite_or_null(t.operator_work_against_constraint));
    per_run["servo_cf_rate_hz"].push_back(finite_or_null(t.servo_cf_rate_hz));
  }
  if (n == 0) return;
  mj["mtm_port_max_prefix_energy_J"] = std::isfinite(max_prefix) ? json(max_prefix) : json(nullptr);
  mj["operator_work_against_constraint_J"] = work.empty() ? json(nullptr) : json(mean(work));
  mj["servo_cf_rate_hz"] = rate.empty() ? json(nullptr) : json(mean(rate));
  mj["servo_cf_rate_hz_min"] = std::isfinite(rate_min) ? json(rate_min) : json(nullptr);
  mj["backstop_ticks"] = backstop;
}

void add_phase_fields(json& mj, json& per_run, const std::vector<const RunMetrics*>& runs) {
  constexpr double mm = 1e3;
  const auto trk = [](const RunMetrics& m) -> const PhaseMetrics& { return m.tracking; };
  const auto app = [](const RunMetrics& m) -> const PhaseMetrics& { return m.approach; };
  auto phase_stat = [&](auto phase, Description PhaseMetrics::*d, double Description::*field) {
    return over_runs(runs, [&](const RunMetrics& m) -> const Description& { return phase(m).*d; }, field);
  };
  std::vector<double> trk_time, app_time;
  std::size_t below = 0, reached = 0, miss = 0, margin_ticks = 0;
  std::vector<std::string> levels;
  for (const RunMetrics* m : runs) {
    if (m->reached_first_target) {
      ++reached;
      trk_time.push_back(m->tracking.run_time_s);
    }
    app_time.push_back(m->approach.run_time_s);
    miss += m->margin_miss_ticks;
    margin_ticks += m->margin_ticks;
    per_run["margin_coverage_miss_fraction"].push_back(
        m->margin_ticks ? json(static_cast<double>(m->margin_miss_ticks) / static_cast<double>(m->margin_ticks)) : json(nullptr));
    below += m->tracking.ticks_below_d_safe_true;
    for (const auto& l : m->levels_seen)
      if (std::find(levels.begin(), levels.end(), l) == levels.end()) levels.push_back(l);
    per_run["tracking_d_traj_mm"].push_back(stat(m->tracking.d_traj, &Description::mean, mm));
    per_run["tracking_d_traj_curve_mm"].push_back(stat(m->tracking.d_traj_curve, &Description::mean, mm));
    per_run["tracking_run_time_s"].push_back(m->reached_first_target ? json(m->tracking.run_time_s) : json(nullptr));
    per_run["approach_run_time_s"].push_back(m->approach.run_time_s);
    per_run["model_error_at_tool_mm"].push_back(stat(m->model_error, &Description::mean, mm));
    per_run["levels_seen"].push_back(m->levels_seen);
  }
  const auto trk_min = phase_stat(trk, &PhaseMetrics::clearance_true, &Description::min);
  json t;
  t["runs"] = reached;
  t["d_traj_mm"] = mean_json(phase_stat(trk, &PhaseMetrics::d_traj, &Description::mean), mm);
  t["d_traj_mm_sd"] = sd_json(phase_stat(trk, &PhaseMetrics::d_traj, &Description::mean), mm);
  t["d_traj_curve_mm"] = mean_json(phase_stat(trk, &PhaseMetrics::d_traj_curve, &Description::mean), mm);
  t["d_traj_curve_mm_sd"] = sd_json(phase_stat(trk, &PhaseMetrics::d_traj_curve, &Description::mean), mm);
  t["d_phantom_mm"] = mean_json(phase_stat(trk, &PhaseMetrics::d_phantom, &Description::mean), mm);
  t["min_clearance_true_mm"] = trk_min.empty() ? json(nullptr) : json(*std::min_element(trk_min.begin(), trk_min.end()) * mm);
  t["ticks_below_d_safe_true"] = below;
  t["run_time_s"] = mean_json(trk_time, 1.0);
  t["run_time_s_sd"] = sd_json(trk_time, 1.0);
  mj["tracking"] = std::move(t);
  json a;
  a["run_time_s"] = mean_json(app_time, 1.0);
  a["d_traj_mm"] = mean_json(phase_stat(app, &PhaseMetrics::d_traj, &Description::mean), mm);
  mj["approach"] = std::move(a);
  const auto err = [](const RunMetrics& m) -> const Description& { return m.model_error; };
  mj["model_error_at_tool_mm"] = mean_json(over_runs(runs, err), mm);
  mj["model_error_at_tool_p95_mm"] = mean_json(over_runs(runs, err, &Description::p95), mm);
  mj["levels_seen"] = levels;
  // Pooled over the ticks of every run: the share where the model error exceeded the margin.
  mj["margin_coverage_miss_fraction"] =
      margin_ticks ? json(static_cast<double>(miss) / static_cast<double>(margin_ticks)) : json(nullptr);
  mj["margin_mm_mean"] = mean_json(over_runs(runs, [](const RunMetrics& m) -> const Description& { return m.margin; }), mm);
}

/// A comparison of the paper: ours - Rydén over per-run values, Welch, against the claimed sign.
json comparison_check(const std::string& claim, const std::string& metric, const std::string& unit,
                      const std::vector<double>& ours, const std::vector<double>& ryden, int claimed_sign,
                      double scale) {
  const TTestResult r = welch_t_test(ours, ryden);
  const CheckStatus status = check_status(r, claimed_sign);
  const Interval ci = mean_difference_ci(r);
  json j;
  j["claim"] = claim;
  j["metric"] = metric;
  j["unit"] = unit;
  j["method"] = nullptr;
  j["status"] = std::string(to_string(status));
  j["basis"] = "per_run_means";
  j["n_ours"] = ours.size();
  j["n_ryden"] = ryden.size();
  j["mean_ours"] = ours.empty() ? json(nullptr) : json(mean(ours) * scale);
  j["mean_ryden"] = ryden.empty() ? json(nullptr) : json(mean(ryden) * scale);
  const bool tested = status != CheckStatus::Untestable;
  j["effect"] = tested ? json((r.mean1 - r.mean2) * scale) : json(nullptr);
  j["ci95"] = tested && std::isfinite(ci.lo) ? json::array({ci.lo * scale, ci.hi * scale}) : json(nullptr);
  j["p"] = tested ? json(r.p) : json(nullptr);
  j["test_status"] = std::string(to_string(r.status));
  return j;
}

/// Safety on the true surface over every tick of every run: a failed check, never an omitted one.
json safety_check(Method method, const std::vector<const RunMetrics*>& runs) {
  std::size_t below = 0;
  double min_clear = kInf, d_safe = 0.0;
  for (const RunMetrics* m : runs) {
    below += m->violations_true_surface;
    if (m->clearance_true.n) min_clear = std::min(min_clear, m->clearance_true.min);
    d_safe = m->info.d_safe;
  }
  json j;
  j["claim"] = fmt::format("{} keeps the true clearance >= its d_safe ({:.1f} mm) on every tick", method_name(method),
                           d_safe * 1e3);
  j["metric"] = "ticks_below_d_safe_true";
  j["unit"] = "ticks";
  j["method"] = std::string(method_name(method));
  j["status"] = runs.empty() ? "untestable" : (below == 0 ? "passed" : "failed");
  j["basis"] = "every tick of every run";
  j["effect"] = below;
  j["ci95"] = nullptr;
  j["p"] = nullptr;
  j["runs"] = runs.size();
  j["min_clearance_true_mm"] = std::isfinite(min_clear) ? json(min_clear * 1e3) : json(nullptr);
  return j;
}

/// Teleoperation (beyond the paper): the controller never delivers energy to the operator at the
/// MTM port (max prefix energy <= 1e-9 J in every run), and the force is commanded at >= 1 kHz.
void add_teleop_checks(json& checks, Method method, const std::vector<const RunMetrics*>& runs) {
  double worst = -kInf, rate_min = kInf;
  std::size_t n = 0, not_passive = 0;
  for (const RunMetrics* m : runs) {
    const TeleopRunStats& t = m->end.teleop;
    if (!t.teleop) continue;
    ++n;
    const double e = t.mtm_port_max_prefix_energy;
    if (!std::isfinite(e) || e > 1e-9) ++not_passive;
    if (std::isfinite(e)) worst = std::max(worst, e);
    rate_min = std::min(rate_min, std::isfinite(t.servo_cf_rate_hz) ? t.servo_cf_rate_hz : 0.0);
  }
  if (n == 0) return;
  const std::string name(method_name(method));
  json c;
  c["claim"] = name + " is passive at the MTM port: the energy it delivers to the operator is <= 0 at every prefix of "
                      "every run (beyond the paper)";
  c["metric"] = "mtm_port_max_prefix_energy_J";
  c["unit"] = "J";
  c["method"] = name;
  c["status"] = not_passive == 0 ? "passed" : "failed";
  c["basis"] = "every tick of every run, with the one-sample hold and the device's damping";
  c["effect"] = std::isfinite(worst) ? json(worst) : json(nullptr);
  c["ci95"] = nullptr;
  c["p"] = nullptr;
  c["runs"] = n;
  c["runs_not_passive"] = not_passive;
  checks.push_back(c);
  json r;
  r["claim"] = name + " renders the force on the hand at >= 1,000 Hz in every run (beyond the paper)";
  r["metric"] = "servo_cf_rate_hz";
  r["unit"] = "Hz";
  r["method"] = name;
  r["status"] = rate_min >= 1000.0 - 1e-6 ? "passed" : "failed";
  r["basis"] = "force commands per second of run time, the slowest run";
  r["effect"] = rate_min;
  r["ci95"] = nullptr;
  r["p"] = nullptr;
  r["runs"] = n;
  checks.push_back(r);
}

/// The paper's claims, per scenario (Sec. IV): tracking-phase d_traj lower for ours (static and
/// dynamic); d_phantom lower for ours (static); run time shorter for ours (dynamic); both methods
/// keep d_safe. The curve distance (beyond the paper) is checked in d_traj's direction.
json scenario_checks(const std::string& scenario, const std::vector<const RunMetrics*>& ours,
                     const std::vector<const RunMetrics*>& ryden) {
  (void)scenario;
  auto deforming = [](const RunMetrics* m) {
    return std::any_of(m->levels_seen.begin(), m->levels_seen.end(), [](const std::string& l) { return l != "static"; });
  };
  const bool dynamic = std::any_of(ours.begin(), ours.end(), deforming) || std::any_of(ryden.begin(), ryden.end(), deforming);
  auto trk = [](Description PhaseMetrics::*d) {
    return [d](const RunMetrics& m) -> const Description& { return m.tracking.*d; };
  };
  auto trk_time = [](const std::vector<const RunMetrics*>& runs) {
    std::vector<double> v;
    for (const RunMetrics* m : runs)
      if (m->reached_first_target) v.push_back(m->tracking.run_time_s);
    return v;
  };
  json checks = json::array();
  checks.push_back(comparison_check("tracking d_traj (tip to its current target): ours < Rydén", "d_traj", "mm",
                                    over_runs(ours, trk(&PhaseMetrics::d_traj)),
                                    over_runs(ryden, trk(&PhaseMetrics::d_traj)), -1, 1e3));
  checks.push_back(comparison_check("tracking tip-to-reference-curve distance (beyond the paper): ours < Rydén",
                                    "d_traj_curve", "mm", over_runs(ours, trk(&PhaseMetrics::d_traj_curve)),
                                    over_runs(ryden, trk(&PhaseMetrics::d_traj_curve)), -1, 1e3));
  if (!dynamic)
    checks.push_back(comparison_check("tracking d_phantom: ours < Rydén (static, Sec. IV-A)", "d_phantom", "mm",
                                      over_runs(ours, trk(&PhaseMetrics::d_phantom)),
                                      over_runs(ryden, trk(&PhaseMetrics::d_phantom)), -1, 1e3));
  else
    checks.push_back(comparison_check("tracking run time: ours < Rydén (Tables II-III)", "run_time", "s", trk_time(ours),
                                      trk_time(ryden), -1, 1.0));
  if (!ours.empty()) checks.push_back(safety_check(Method::Ours, ours));
  std::size_t miss = 0, ticks = 0;
  for (const RunMetrics* m : ours) {
    miss += m->margin_miss_ticks;
    ticks += m->margin_ticks;
  }
  if (ticks > 0) {  // beyond the paper: does ours' margin cover its own model error at the tool?
    const double f = static_cast<double>(miss) / static_cast<double>(ticks);
    json c;
    c["claim"] = "ours' margin covers its model error at the tool on >= 99.9 % of the ticks within 30 mm (beyond the paper)";
    c["metric"] = "margin_coverage_miss_fraction";
    c["unit"] = "fraction";
    c["method"] = "ours";
    c["status"] = f <= 0.001 ? "passed" : "failed";
    c["basis"] = "every tick within 30 mm of the true surface, every run";
    c["effect"] = f;
    c["ci95"] = nullptr;
    c["p"] = nullptr;
    c["ticks"] = ticks;
    checks.push_back(std::move(c));
  }
  if (!ryden.empty()) checks.push_back(safety_check(Method::Ryden, ryden));
  add_teleop_checks(checks, Method::Ours, ours);
  add_teleop_checks(checks, Method::Ryden, ryden);
  return checks;
}

/// Table I like for like, over every run of the study: each method charged what it really does.
json costs_json(const std::vector<const RunMetrics*>& ours, const std::vector<const RunMetrics*>& ryden) {
  constexpr double ms = 1e3;
  const auto reg = [](const RunMetrics& m) -> const Description& { return m.registration; };
  const auto ac = [](const RunMetrics& m) -> const Description& { return m.ac_eval; };
  const auto unc = [](const RunMetrics& m) -> const Description& { return m.ac_eval_uncapped; };
  const auto prep = [](const RunMetrics& m) -> const Description& { return m.cloud_prep; };
  auto fpfh = [](const std::vector<const RunMetrics*>& runs, double RunInfo::*f) {
    std::vector<double> v;
    for (const RunMetrics* m : runs)
      if (std::isfinite(m->info.*f)) v.push_back(m->info.*f);
    return v;
  };
  auto max_of = [](const std::vector<double>& v) { return v.empty() ? json(nullptr) : json(*std::max_element(v.begin(), v.end()) * 1e3); };
  auto min_of = [](const std::vector<double>& v) { return v.empty() ? json(nullptr) : json(*std::min_element(v.begin(), v.end()) * 1e3); };
  json j;
  {
    json o;
    const auto r = over_runs(ours, reg), a = over_runs(ours, ac);
    o["runs"] = ours.size();
    o["registration_ms_mean"] = mean_json(r, ms);
    o["fpfh_ms"] = mean_json(fpfh(ours, &RunInfo::fpfh_s), ms);
    o["fpfh_model_ms"] = mean_json(fpfh(ours, &RunInfo::fpfh_model_s), ms);
    o["ac_eval_ms_mean"] = mean_json(a, ms);
    o["ac_eval_ms_median"] = mean_json(over_runs(ours, ac, &Description::median), ms);
    o["ac_eval_ms_p99"] = mean_json(over_runs(ours, ac, &Description::p99), ms);
    o["frequency_hz"] = r.empty() && a.empty() ? json(nullptr)
                                               : json(paper_frequency_hz(r.empty() ? 0.0 : mean(r), a.empty() ? 0.0 : mean(a)));
    o["ac_model_size"] = ours.empty() ? 0 : ours.front()->info.ac_model_size;
    o["registration_size"] = ours.empty() ? json::array({0, 0})
                                          : json::array({ours.front()->info.registration_source,
                                                         ours.front()->info.registration_target});
    j["ours"] = std::move(o);
  }
  {
    json y;
    const auto u = over_runs(ryden, unc), a = over_runs(ryden, ac), p = over_runs(ryden, prep);
    std::size_t sampled = 0;
    for (const RunMetrics* m : ryden) sampled += m->ac_eval_uncapped.n;
    y["runs"] = ryden.size();
    y["registration_ms_mean"] = nullptr;
    y["fpfh_ms"] = nullptr;
    y["ac_eval_ms_mean"] = mean_json(u, ms);
    y["ac_eval_ms_median"] = mean_json(over_runs(ryden, unc, &Description::median), ms);
    y["ac_eval_ms_p99"] = mean_json(over_runs(ryden, unc, &Description::p99), ms);
    y["ac_eval_ms_max"] = max_of(over_runs(ryden, unc, &Description::max));
    y["ac_eval_ms_min"] = min_of(over_runs(ryden, unc, &Description::min));
    y["ac_evaluations_sampled"] = sampled;
    y["ac_eval_capped_ms_mean"] = mean_json(a, ms);
    y["max_iterations_capped"] = ryden.empty() ? 0 : ryden.front()->info.proxy_max_iterations;
    y["max_iterations_uncapped"] = ryden.empty() ? 0 : ryden.front()->info.proxy_max_iterations_uncapped;
    y["cloud_prep_ms_mean"] = mean_json(p, ms);
    y["frequency_hz"] = u.empty() ? json(nullptr) : json(paper_frequency_hz(0.0, mean(u)));
    y["frequency_capped_hz"] = a.empty() ? json(nullptr) : json(paper_frequency_hz(0.0, mean(a)));
    y["ac_model_size"] = ryden.empty() ? 0 : ryden.front()->info.ac_model_size;
    j["ryden"] = std::move(y);
  }
  j["note"] = "Means over runs of per-run means, every scenario. Ours: registration (downsample + tracker) + DIBS "
              "query. Rydén: no registration (its runs register the mesh only to move the reference, the virtual "
              "surgeon's harness) and the uncapped proxy, sampled beside the loop; the loop itself runs the capped "
              "variant (ac_eval_capped_ms_mean). frequency_hz = 1 / (registration + mean AC evaluation), the paper's "
              "definition; cloud_prep_ms_mean (downsample to 1,000 points + k-d tree, once per frame) is listed apart.";
  return j;
}

}  // namespace

nlohmann::json StudySummary::to_json() const {
  constexpr double mm = 1e3;
  constexpr double ms = 1e3;
  json scenarios = json::object();
  for (const auto& name : order_) {
    json sj = json::object();
    struct PerMethod {
      std::vector<const Entry*> runs;
      std::vector<double> d_traj, d_phantom, run_time;
    };
    PerMethod pm[2];
    for (const auto& e : runs_) {
      if (e.metrics.info.scenario != name) continue;
      auto& p = pm[e.metrics.info.method == Method::Ours ? 0 : 1];
      p.runs.push_back(&e);
    }
    for (int mi = 0; mi < 2; ++mi) {
      auto& p = pm[mi];
      std::sort(p.runs.begin(), p.runs.end(),
                [](const Entry* a, const Entry* b) { return a->metrics.info.run < b->metrics.info.run; });
      json mj;
      json per_run = {{"run", json::array()},           {"completed", json::array()},
                      {"termination", json::array()},   {"d_traj_mm", json::array()},
                      {"d_phantom_mm", json::array()},  {"run_time_s", json::array()},
                      {"n_points", json::array()},      {"targets_reached", json::array()},
                      {"targets_reached_blocked", json::array()},
                      {"violations_true_surface", json::array()}, {"min_clearance_true_mm", json::array()},
                      {"false_constraint_ticks", json::array()}, {"constrained_ticks", json::array()},
                      {"ac_eval_ms_median", json::array()}, {"frequency_hz", json::array()},
                      {"seed", json::array()}};
      std::size_t completed = 0, violations = 0, penetrations = 0, constrained = 0, false_constrained = 0;
      double min_clear = kInf;
      std::vector<double> ac_med, ac_mean, rate, lat_med, freq, npts, reg_mean, fpfh, d_safe;
      std::size_t ac_size = 0;
      for (const Entry* e : p.runs) {
        const RunMetrics& m = e->metrics;
        completed += m.completed ? 1 : 0;
        violations += m.violations_true_surface;
        penetrations += m.penetration_ticks;
        constrained += m.constrained_ticks;
        false_constrained += m.false_constraint_ticks;
        if (m.clearance_true.n) min_clear = std::min(min_clear, m.clearance_true.min);
        if (m.d_traj.n) p.d_traj.push_back(m.d_traj.mean);
        if (m.d_phantom.n) p.d_phantom.push_back(m.d_phantom.mean);
        p.run_time.push_back(m.end.run_time_s);
        if (m.ac_eval.n) { ac_med.push_back(m.ac_eval.median); ac_mean.push_back(m.ac_eval.mean); }
        if (m.haptic_rate_hz > 0.0) rate.push_back(m.haptic_rate_hz);
        if (m.update_latency.n) lat_med.push_back(m.update_latency.median);
        if (m.registration.n) reg_mean.push_back(m.registration.mean);
        if (std::isfinite(m.info.fpfh_s)) fpfh.push_back(m.info.fpfh_s);
        freq.push_back(m.frequency_hz);
        npts.push_back(static_cast<double>(m.n_points));
        d_safe.push_back(m.info.d_safe);
        ac_size = std::max(ac_size, m.info.ac_model_size);
        per_run["run"].push_back(m.info.run);
        per_run["seed"].push_back(m.info.seed);
        per_run["completed"].push_back(m.completed);
        per_run["termination"].push_back(std::string(termination_name(m.end.termination)));
        per_run["d_traj_mm"].push_back(stat(m.d_traj, &Description::mean, mm));
        per_run["d_phantom_mm"].push_back(stat(m.d_phantom, &Description::mean, mm));
        per_run["run_time_s"].push_back(m.end.run_time_s);
        per_run["n_points"].push_back(m.n_points);
        per_run["targets_reached"].push_back(m.end.targets_reached);
        per_run["targets_reached_blocked"].push_back(m.end.targets_reached_blocked);
        per_run["violations_true_surface"].push_back(m.violations_true_surface);
        per_run["false_constraint_ticks"].push_back(m.false_constraint_ticks);
        per_run["constrained_ticks"].push_back(m.constrained_ticks);
        per_run["min_clearance_true_mm"].push_back(stat(m.clearance_true, &Description::min, mm));
        per_run["ac_eval_ms_median"].push_back(stat(m.ac_eval, &Description::median, ms));
        per_run["frequency_hz"].push_back(m.frequency_hz);
      }
      const bool any = !p.runs.empty();
      auto mean_or_null = [&](const std::vector<double>& v, double scale) {
        return v.empty() ? json(nullptr) : json(mean(v) * scale);
      };
      auto sd_or_null = [&](const std::vector<double>& v, double scale) {
        return v.size() < 2 ? json(nullptr) : json(sd(v) * scale);
      };
      auto median_or_null = [&](const std::vector<double>& v, double scale) {
        return v.empty() ? json(nullptr) : json(median(v) * scale);
      };
      mj["runs"] = p.runs.size();
      mj["completed"] = completed;
      mj["violations_true_surface"] = violations;
      mj["penetration_ticks"] = penetrations;
      mj["constrained_ticks"] = constrained;
      mj["false_constraint_ticks"] = false_constrained;
      mj["min_clearance_true_mm"] = std::isfinite(min_clear) ? json(min_clear * mm) : json(nullptr);
      mj["d_traj_mm"] = mean_or_null(p.d_traj, mm);
      mj["d_traj_mm_sd"] = sd_or_null(p.d_traj, mm);
      mj["d_phantom_mm"] = mean_or_null(p.d_phantom, mm);
      mj["d_phantom_mm_sd"] = sd_or_null(p.d_phantom, mm);
      mj["run_time_s"] = any ? json(mean(p.run_time)) : json(nullptr);
      mj["run_time_s_sd"] = sd_or_null(p.run_time, 1.0);
      mj["n_points"] = any ? json(mean(npts)) : json(nullptr);
      mj["ac_eval_ms_median"] = median_or_null(ac_med, ms);
      mj["ac_eval_ms_mean"] = mean_or_null(ac_mean, ms);
      mj["registration_ms_mean"] = mean_or_null(reg_mean, ms);
      mj["fpfh_ms"] = mean_or_null(fpfh, ms);
      mj["ac_model_size"] = ac_size;
      mj["frequency_hz"] = any ? json(mean(freq)) : json(nullptr);
      mj["haptic_rate_hz"] = mean_or_null(rate, 1.0);
      mj["haptic_rate_hz_min"] = rate.empty() ? json(nullptr) : json(*std::min_element(rate.begin(), rate.end()));
      mj["update_latency_ms_median"] = median_or_null(lat_med, ms);
      mj["d_safe_mm"] = mean_or_null(d_safe, mm);
      std::vector<const RunMetrics*> rm;
      for (const Entry* e : p.runs) rm.push_back(&e->metrics);
      add_phase_fields(mj, per_run, rm);
      add_teleop_fields(mj, per_run, rm);
      if (mi == 1) {
        const auto unc = over_runs(rm, [](const RunMetrics& m) -> const Description& { return m.ac_eval_uncapped; });
        mj["ac_eval_uncapped_ms_mean"] = mean_or_null(unc, ms);
      }
      mj["per_run"] = std::move(per_run);
      sj[std::string(method_name(mi == 0 ? Method::Ours : Method::Ryden))] = std::move(mj);
    }

    // Welch tests, ours minus Rydén.
    const bool per_run_basis = pm[0].d_traj.size() >= 2 && pm[1].d_traj.size() >= 2;
    auto first_ticks = [&](int mi, bool traj) -> std::span<const double> {
      if (pm[mi].runs.empty()) return {};
      // the entry that holds the samples: the lowest-numbered run of this scenario/method
      for (const auto& e : runs_) {
        if (e.holds_samples && e.metrics.info.scenario == name &&
            e.metrics.info.method == (mi == 0 ? Method::Ours : Method::Ryden)) {
          return traj ? std::span<const double>(e.d_traj_ticks) : std::span<const double>(e.d_phantom_ticks);
        }
      }
      return {};
    };
    TTestResult traj_test, phantom_test;
    std::string basis;
    if (per_run_basis) {
      basis = "per_run_means";
      traj_test = welch_t_test(pm[0].d_traj, pm[1].d_traj);
      phantom_test = welch_t_test(pm[0].d_phantom, pm[1].d_phantom);
    } else {
      basis = "per_tick_samples_first_run";
      traj_test = welch_t_test(first_ticks(0, true), first_ticks(1, true));
      phantom_test = welch_t_test(first_ticks(0, false), first_ticks(1, false));
    }
    sj["p_value_d_traj"] = p_or_null(traj_test);
    sj["t_test_d_traj"] = test_json(traj_test, basis, mm);
    sj["p_value_d_phantom"] = p_or_null(phantom_test);
    sj["t_test_d_phantom"] = test_json(phantom_test, basis, mm);
    const TTestResult time_test = welch_t_test(pm[0].run_time, pm[1].run_time);
    sj["p_value_run_time"] = p_or_null(time_test);
    sj["t_test_run_time"] = test_json(time_test, "per_run", 1.0);
    std::vector<const RunMetrics*> rm[2];
    for (int mi = 0; mi < 2; ++mi)
      for (const Entry* e : pm[mi].runs) rm[mi].push_back(&e->metrics);
    sj["checks"] = scenario_checks(name, rm[0], rm[1]);
    scenarios[name] = std::move(sj);
  }
  std::vector<const RunMetrics*> all[2];
  for (const auto& e : runs_) all[e.metrics.info.method == Method::Ours ? 0 : 1].push_back(&e.metrics);
  for (auto& v : all)  // report order, then run: the same sums whatever order the runs were added in
    std::sort(v.begin(), v.end(), [&](const RunMetrics* a, const RunMetrics* b) {
      const auto ia = std::find(order_.begin(), order_.end(), a->info.scenario) - order_.begin();
      const auto ib = std::find(order_.begin(), order_.end(), b->info.scenario) - order_.begin();
      return ia != ib ? ia < ib : a->info.run < b->info.run;
    });
  json j;
  j["scenarios"] = std::move(scenarios);
  j["costs"] = costs_json(all[0], all[1]);
  for (const auto& [k, v] : extra_.items()) j[k] = v;
  return j;
}

void StudySummary::write(const std::string& study_dir) const {
  write_text((fs::path(study_dir) / "summary.json").string(), to_json().dump(2) + "\n");
}

}  // namespace frdac::experiment
