#include "synthetic_study.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "frdac/core/rng.hpp"
#include "frdac/experiment/config.hpp"
#include "frdac/experiment/metrics.hpp"

namespace frdac::experiment::testing {
namespace {

constexpr double kPi = std::numbers::pi;

// Scene in the PSM base frame R [m]: a tube (radius 12 mm) arching along x below the reference.
constexpr double kTubeRadius = 0.012;
const Vec3 kArchCentre(0.0, 0.0, -0.20);
constexpr double kArchRadius = 0.06;

Vec3 arch_axis(double u) {  // u in [0, pi]: an arch in the x-z plane
  return kArchCentre + Vec3(kArchRadius * std::cos(u), 0.0, kArchRadius * std::sin(u));
}

void write_tube_ply(const std::string& path) {
  const int nu = 90, nv = 24;
  std::vector<Vec3> v;
  for (int i = 0; i < nu; ++i) {
    const double u = kPi * i / (nu - 1);
    const Vec3 c = arch_axis(u);
    const Vec3 radial(std::cos(u), 0.0, std::sin(u));
    const Vec3 ey(0, 1, 0);
    for (int j = 0; j < nv; ++j) {
      const double a = 2 * kPi * j / nv;
      v.push_back(c + kTubeRadius * (std::cos(a) * radial + std::sin(a) * ey));
    }
  }
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write");
  const int nf = 2 * (nu - 1) * nv;
  out << "ply\nformat ascii 1.0\ncomment synthetic test phantom (frame R, metres)\n"
      << "element vertex " << v.size() << "\nproperty float x\nproperty float y\nproperty float z\n"
      << "element face " << nf << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& p : v) out << p.x() << " " << p.y() << " " << p.z() << "\n";
  for (int i = 0; i + 1 < nu; ++i) {
    for (int j = 0; j < nv; ++j) {
      const int a = i * nv + j, b = i * nv + (j + 1) % nv, c = (i + 1) * nv + j, d = (i + 1) * nv + (j + 1) % nv;
      out << "3 " << a << " " << b << " " << d << "\n3 " << a << " " << d << " " << c << "\n";
    }
  }
}

/// 72 reference points: a circle of radius 45 mm in a tilted plane above the arch, lifted by d_n.
std::vector<Vec3> reference(double d_n) {
  std::vector<Vec3> ref;
  const Vec3 centre = kArchCentre + Vec3(0.0, 0.0, kArchRadius + kTubeRadius + d_n - 0.03);
  for (int k = 0; k < 72; ++k) {
    const double a = 2 * kPi * k / 72;
    ref.push_back(centre + Vec3(0.045 * std::cos(a), 0.03 * std::sin(a), 0.02 * std::cos(a)));
  }
  return ref;
}

struct Profile {
  double d_phantom_mean, d_phantom_sd;   // [m]
  double clearance_offset;               // [m] true clearance = d_phantom + offset + noise
  double ac_median_s, ac_tail;           // AC time: lognormal median and sigma
  double track_noise;                    // [m]
  double stride;                         // [m] per tick
};

RunLog synthetic_run(const std::string& scenario, Method method, int run, int level_code, double epsilon,
                     double d_safe, double d_n, double step, std::uint64_t seed) {
  const bool ours = method == Method::Ours;
  const bool mixed = level_code == 4;
  const double severity = level_code == 0 ? 0.0 : level_code == 1 ? 1.0 : level_code == 2 ? 1.5 : 1.8;
  Profile p{};
  if (ours) {
    p = {0.0112, 0.0010, 0.0005, 40e-6, 0.25, 0.0010 + 0.0004 * severity, 0.0022};
  } else {
    p = {0.0092 - 0.0006 * severity, 0.0022, -0.0012, 300e-6, 0.9, 0.0014 + 0.0009 * severity, 0.0019};
  }
  Rng rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  RunInfo info;
  info.scenario = scenario;
  info.method = method;
  info.run = run;
  info.seed = seed;
  info.d_safe = d_safe;
  info.epsilon = epsilon;
  info.ac_model_size = ours ? 122806 : 1000;
  info.registration_source = ours ? 8000 : 0;
  info.registration_target = ours ? 8000 : 0;
  info.fpfh_s = ours ? 0.028 : kNotMeasured;
  RunLog log(info, 1024);

  const auto ref = reference(d_n);
  Vec3 tip = ref[0] + Vec3(0.01, -0.01, 0.015);
  int target = 0;
  double t = 0.0;
  const double freq = level_code == 2 ? 1.5 : level_code == 3 ? 2.0 : 1.0;
  const double timeout = 600.0;
  const bool stuck = !ours && run == 3 && level_code >= 2;  // a baseline failure mode to show
  while (t < timeout) {
    const int level = mixed ? 1 + std::min(2, static_cast<int>(t / 30.0)) : level_code;
    const double sev = mixed ? (level == 1 ? 1.0 : level == 2 ? 1.5 : 1.8) : severity;
    const double s = level_code == 0 ? 0.0 : 0.5 * (1.0 - std::cos(2 * kPi * freq * t + 0.3 * run));
    const Vec3 breathing(0.0, 0.0, 0.0012 * sev * s);
    Vec3 q = ref[static_cast<std::size_t>(target)] + breathing;
    if ((q - tip).norm() < epsilon) {
      if (target == 71) break;
      ++target;
      q = ref[static_cast<std::size_t>(target)] + breathing;
    }
    TickRecord r;
    r.t_s = t;
    r.wall_s = t * 0.01;
    r.target_index = target;
    r.tip_R = tip;
    r.target_R = q;
    r.d_traj_polyline_m = distance_to_closed_polyline(tip, ref);
    r.d_phantom_m = std::max(0.0005, p.d_phantom_mean + p.d_phantom_sd * n01(rng));
    r.clearance_true_m = r.d_phantom_m + p.clearance_offset + 0.0008 * sev * n01(rng);
    r.violation = r.d_phantom_m <= d_safe;
    r.state = r.violation ? TickState::Constrained : TickState::Free;
    r.ac_eval_s = p.ac_median_s * std::exp(p.ac_tail * n01(rng)) * (1.0 + 0.3 * sev);
    r.tick_cost_s = r.ac_eval_s + 5e-6;
    if (ours && log.size() % 3 == 0) {
      r.registration_s = 0.016 * std::exp(0.1 * n01(rng));
      r.update_latency_s = 0.002 * std::exp(0.3 * n01(rng));
    } else if (!ours && log.size() % 3 == 0) {
      r.update_latency_s = 0.0008 * std::exp(0.3 * n01(rng));
    }
    if (r.violation) r.force_R = Vec3(0.0, 0.0, 8.0 + n01(rng));
    r.model_clearance_m = ours ? r.d_phantom_m : r.d_phantom_m - 0.005;
    if (ours) {  // the online error bound and its terms
      r.margin_robot_m = 0.00115;
      r.margin_calibration_m = 0.0002;
      r.margin_motion_m = 0.0004 + 0.0002 * std::abs(n01(rng));
      r.margin_registration_m = 0.0006;
      r.margin_registration_bias_m = 0.0003;
      r.margin_m = 0.0003 + 3.0 * std::sqrt(0.00115 * 0.00115 + 0.0002 * 0.0002 + r.margin_motion_m * r.margin_motion_m +
                                            0.0006 * 0.0006);
    }
    if (!ours) {  // the capped loop's evaluation; every 10th tick an uncapped one, timed beside it
      r.proxy_iterations = 1 + static_cast<std::uint32_t>(std::abs(3.0 * n01(rng)));
      if (log.size() % 10 == 0) {
        r.ac_eval_uncapped_s = r.ac_eval_s * std::exp(1.5 * std::abs(n01(rng)));
        r.proxy_iterations_uncapped = r.proxy_iterations + static_cast<std::uint32_t>(std::abs(40.0 * n01(rng)));
      }
      if (log.size() % 3 == 0) r.cloud_prep_s = 1e-4 * std::exp(0.2 * n01(rng));
    }
    r.level = static_cast<std::uint8_t>(level);
    r.deform_s = s;
    r.region = static_cast<std::uint8_t>(target < 24 ? 0 : target < 48 ? 1 : 5);
    log.add(r);
    // move: a stride towards the target with noise; the stuck baseline run wanders locally
    Vec3 step_dir = (q - tip);
    const double len = step_dir.norm();
    if (len > 0) step_dir /= len;
    Vec3 delta = std::min(len, p.stride) * step_dir;
    if (stuck && target > 40) delta = 0.3 * delta;  // stuck in a region after false guidance
    tip += delta + p.track_noise * Vec3(n01(rng), n01(rng), n01(rng)) * 0.5;
    t += step;
  }
  RunEnd end;
  const bool done = target == 71 && t < timeout;
  end.termination = done ? Termination::Completed : Termination::Timeout;
  end.reason = done ? "" : "timeout after 600 s";
  end.run_time_s = std::min(t, timeout);
  end.wall_time_s = end.run_time_s * 0.01;
  end.targets_reached = done ? 72 : target;
  log.finish(end);
  return log;
}

}  // namespace

void write_synthetic_study(const std::string& dir, const SyntheticStudyOptions& options) {
  std::filesystem::create_directories(dir);
  StudyConfig config = default_study_config();
  config.runs_per_level = options.dynamic_runs;
  std::vector<std::string> order;
  for (const auto& s : config.scenarios) order.push_back(s.name);
  StudySummary summary(order);
  for (const auto& sc : config.scenarios) {
    const int level = sc.deformation == "static" ? 0 : sc.deformation == "slow" ? 1 : sc.deformation == "fast" ? 2 : 4;
    if (options.with_reference) write_reference_csv(dir, sc.name, reference(sc.d_n));
    for (Method m : config.methods) {
      for (int run = 1; run <= effective_runs(config, sc); ++run) {
        const auto seed = derive_seed(run_seed(config, sc, run), static_cast<std::uint64_t>(m) + options.seed);
        const RunLog log = synthetic_run(sc.name, m, run, level, sc.epsilon, effective_d_safe(config, sc, m), sc.d_n,
                                         options.step_period_s, seed);
        log.write_files(dir);
        summary.add(log);
      }
    }
  }
  summary.write(dir);
  if (options.with_config) save_yaml(config, (std::filesystem::path(dir) / "config.yaml").string());
  if (options.with_phantom) write_tube_ply((std::filesystem::path(dir) / "phantom.ply").string());
}

}  // namespace frdac::experiment::testing
