/// @file summary.cpp
/// StudySummary: the runs of a study gathered into summary.json (per scenario and method, the
/// per-run arrays, the checks of the paper's claims and ours, the costs like for like).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iterator>
#include <limits>
#include <span>

#include "frdac/experiment/metrics.hpp"
#include "frdac/experiment/metrics_json.hpp"

namespace frdac::experiment {
using detail::finite_or_null;
using detail::kInf;
using detail::stat;
using detail::write_text;
using nlohmann::json;
namespace fs = std::filesystem;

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

// One method's runs of one scenario (sorted by run): its summary object, and the per-run means the
// scenario's tests compare.
struct MethodAggregate {
  json j;
  std::vector<double> d_traj, d_phantom, run_time;
};

// The per-run arrays of one method (`per_run` in summary.json), in run order.
json per_run_arrays(const std::vector<const RunMetrics*>& runs) {
  constexpr double mm = 1e3;
  constexpr double ms = 1e3;
  json per_run = {{"run", json::array()},           {"completed", json::array()},
                  {"termination", json::array()},   {"d_traj_mm", json::array()},
                  {"d_phantom_mm", json::array()},  {"run_time_s", json::array()},
                  {"n_points", json::array()},      {"targets_reached", json::array()},
                  {"targets_reached_blocked", json::array()},
                  {"violations_true_surface", json::array()}, {"min_clearance_true_mm", json::array()},
                  {"false_constraint_ticks", json::array()}, {"constrained_ticks", json::array()},
                  {"ac_eval_ms_median", json::array()}, {"frequency_hz", json::array()},
                  {"seed", json::array()}};
  for (const RunMetrics* r : runs) {
    const RunMetrics& m = *r;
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
  return per_run;
}

MethodAggregate method_aggregate(const std::vector<const RunMetrics*>& runs, bool ryden) {
  constexpr double mm = 1e3;
  constexpr double ms = 1e3;
  MethodAggregate out;
  std::size_t completed = 0, violations = 0, penetrations = 0, constrained = 0, false_constrained = 0;
  double min_clear = kInf;
  std::vector<double> ac_med, ac_mean, rate, lat_med, freq, npts, reg_mean, fpfh, d_safe;
  std::size_t ac_size = 0;
  for (const RunMetrics* r : runs) {
    const RunMetrics& m = *r;
    completed += m.completed ? 1 : 0;
    violations += m.violations_true_surface;
    penetrations += m.penetration_ticks;
    constrained += m.constrained_ticks;
    false_constrained += m.false_constraint_ticks;
    if (m.clearance_true.n) min_clear = std::min(min_clear, m.clearance_true.min);
    if (m.d_traj.n) out.d_traj.push_back(m.d_traj.mean);
    if (m.d_phantom.n) out.d_phantom.push_back(m.d_phantom.mean);
    out.run_time.push_back(m.end.run_time_s);
    if (m.ac_eval.n) { ac_med.push_back(m.ac_eval.median); ac_mean.push_back(m.ac_eval.mean); }
    if (m.haptic_rate_hz > 0.0) rate.push_back(m.haptic_rate_hz);
    if (m.update_latency.n) lat_med.push_back(m.update_latency.median);
    if (m.registration.n) reg_mean.push_back(m.registration.mean);
    if (std::isfinite(m.info.fpfh_s)) fpfh.push_back(m.info.fpfh_s);
    freq.push_back(m.frequency_hz);
    npts.push_back(static_cast<double>(m.n_points));
    d_safe.push_back(m.info.d_safe);
    ac_size = std::max(ac_size, m.info.ac_model_size);
  }
  const bool any = !runs.empty();
  auto mean_or_null = [&](const std::vector<double>& v, double scale) {
    return v.empty() ? json(nullptr) : json(mean(v) * scale);
  };
  auto sd_or_null = [&](const std::vector<double>& v, double scale) {
    return v.size() < 2 ? json(nullptr) : json(sd(v) * scale);
  };
  auto median_or_null = [&](const std::vector<double>& v, double scale) {
    return v.empty() ? json(nullptr) : json(median(v) * scale);
  };
  json& mj = out.j;
  mj["runs"] = runs.size();
  mj["completed"] = completed;
  mj["violations_true_surface"] = violations;
  mj["penetration_ticks"] = penetrations;
  mj["constrained_ticks"] = constrained;
  mj["false_constraint_ticks"] = false_constrained;
  mj["min_clearance_true_mm"] = std::isfinite(min_clear) ? json(min_clear * mm) : json(nullptr);
  mj["d_traj_mm"] = mean_or_null(out.d_traj, mm);
  mj["d_traj_mm_sd"] = sd_or_null(out.d_traj, mm);
  mj["d_phantom_mm"] = mean_or_null(out.d_phantom, mm);
  mj["d_phantom_mm_sd"] = sd_or_null(out.d_phantom, mm);
  mj["run_time_s"] = any ? json(mean(out.run_time)) : json(nullptr);
  mj["run_time_s_sd"] = sd_or_null(out.run_time, 1.0);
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
  json per_run = per_run_arrays(runs);
  add_phase_fields(mj, per_run, runs);
  add_teleop_fields(mj, per_run, runs);
  if (ryden) {
    const auto unc = over_runs(runs, [](const RunMetrics& m) -> const Description& { return m.ac_eval_uncapped; });
    mj["ac_eval_uncapped_ms_mean"] = mean_or_null(unc, ms);
  }
  mj["per_run"] = std::move(per_run);
  return out;
}

// Welch tests of one scenario, ours minus Rydén, into sj: on the per-run means when both methods
// have >= 2 runs, else on the per-tick samples of the first run (`ticks[method][0 traj, 1 phantom]`).
void add_scenario_tests(json& sj, const MethodAggregate pm[2], const std::span<const double> ticks[2][2]) {
  constexpr double mm = 1e3;
  const bool per_run_basis = pm[0].d_traj.size() >= 2 && pm[1].d_traj.size() >= 2;
  TTestResult traj_test, phantom_test;
  std::string basis;
  if (per_run_basis) {
    basis = "per_run_means";
    traj_test = welch_t_test(pm[0].d_traj, pm[1].d_traj);
    phantom_test = welch_t_test(pm[0].d_phantom, pm[1].d_phantom);
  } else {
    basis = "per_tick_samples_first_run";
    traj_test = welch_t_test(ticks[0][0], ticks[1][0]);
    phantom_test = welch_t_test(ticks[0][1], ticks[1][1]);
  }
  sj["p_value_d_traj"] = p_or_null(traj_test);
  sj["t_test_d_traj"] = test_json(traj_test, basis, mm);
  sj["p_value_d_phantom"] = p_or_null(phantom_test);
  sj["t_test_d_phantom"] = test_json(phantom_test, basis, mm);
  const TTestResult time_test = welch_t_test(pm[0].run_time, pm[1].run_time);
  sj["p_value_run_time"] = p_or_null(time_test);
  sj["t_test_run_time"] = test_json(time_test, "per_run", 1.0);
}

}  // namespace

nlohmann::json StudySummary::to_json() const {
  json scenarios = json::object();
  for (const auto& name : order_) {
    json sj = json::object();
    std::vector<const RunMetrics*> rm[2];
    std::span<const double> ticks[2][2];  // the lowest-numbered run's samples, per method
    for (int mi = 0; mi < 2; ++mi) {
      const Method method = mi == 0 ? Method::Ours : Method::Ryden;
      bool found = false;
      for (const auto& e : runs_) {
        if (e.metrics.info.scenario != name || e.metrics.info.method != method) continue;
        rm[mi].push_back(&e.metrics);
        if (e.holds_samples && !found) {
          found = true;
          ticks[mi][0] = e.d_traj_ticks;
          ticks[mi][1] = e.d_phantom_ticks;
        }
      }
      std::sort(rm[mi].begin(), rm[mi].end(),
                [](const RunMetrics* a, const RunMetrics* b) { return a->info.run < b->info.run; });
    }
    MethodAggregate pm[2];
    for (int mi = 0; mi < 2; ++mi) {
      pm[mi] = method_aggregate(rm[mi], mi == 1);
      sj[std::string(method_name(mi == 0 ? Method::Ours : Method::Ryden))] = std::move(pm[mi].j);
    }
    add_scenario_tests(sj, pm, ticks);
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
