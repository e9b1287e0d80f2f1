/// `frdac deformation`: measures the deformation range of a level the way the paper did
/// (Sec. III-E, our reading [A]: docs/phantom.md): range over 10 Hz frames of the mean nearest-neighbour
/// distance between the observed surface and the rest surface. Optionally re-calibrates A.
#include <memory>

#include "command.hpp"
#include "phantom_options.hpp"
#include "frdac/core/timer.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/measure.hpp"
#include "frdac/phantom/phantom.hpp"

namespace {

struct Options {
  std::string level = "slow";
  std::string profile = "sine";
  std::uint64_t seed = 0;
  std::size_t triangles = 122806;
  double rate = 10.0, duration = 10.0, start = 0.0;
  double amplitude = -1.0;
  bool calibrate = false;
};

[[noreturn]] void fail(const std::string& why) {
  frdac::cli::progress(why.rfind("deformation: ", 0) == 0 ? why : "deformation: " + why);
  throw CLI::RuntimeError(1);
}

double paper_target(frdac::phantom::Level l) {
  using frdac::phantom::Level;
  if (l == Level::Slow) return frdac::phantom::kPaperRangeSlow;
  if (l == Level::Fast) return frdac::phantom::kPaperRangeFast;
  if (l == Level::SuperFast) return frdac::phantom::kPaperRangeSuperFast;
  return -1.0;
}

void add(frdac::cli::Parents& p) {
  auto* c = p.root.add_subcommand("deformation", "Measure the deformation range of a level (paper Sec. III-E)");
  auto o = std::make_shared<Options>();
  c->add_option("--level", o->level, "static|slow|fast|super-fast|mixed|inspiration|expiration")->required();
  c->add_option("--profile", o->profile, "sine|breathing|pump");
  c->add_option("--seed", o->seed, "phantom anatomy seed (0 = nominal)")->check(frdac::cli::seed_range());
  c->add_option("--triangles", o->triangles, "phantom triangle count")->check(frdac::cli::in_range<std::size_t>(1000, frdac::cli::kMaxTriangles));
  c->add_option("--rate", o->rate, "camera rate [Hz]")->check(frdac::cli::in_range<double>(0.01, 10000.0));
  c->add_option("--duration", o->duration, "capture window [s]")->check(frdac::cli::in_range<double>(0.0, 100000.0));
  c->add_option("--start", o->start, "time of the first frame [s] (mixed: 100 = fast, 200 = super fast)")->check(frdac::cli::in_range<double>(0.0, 10000000.0));
  c->add_option("--amplitude", o->amplitude, "override A [m] (default: the calibrated value)")->check(frdac::cli::in_range<double>(0.0, 0.1));
  c->add_flag("--calibrate", o->calibrate, "re-run the bisection calibration of A against the paper's range");
  c->callback([o] {
    using namespace frdac;
    cli::PhantomRun run = cli::generate_phantom_for("deformation", o->level, o->profile, o->seed, o->triangles,
                                                    phantom::PhantomConfig{}.fillet_radius, fail);
    phantom::DeformationConfig dc = run.deformation;
    dc.amplitude = o->amplitude;
    const TriangleMesh rest = std::move(run.rest);
    phantom::MeasureConfig mc;
    mc.rate = o->rate;
    mc.duration = o->duration;
    mc.start = o->start;
    const double target = paper_target(dc.level);
    nlohmann::json j;
    if (o->calibrate) {
      if (target < 0.0) fail("--calibrate needs slow, fast or super-fast");
      frdac::cli::progress("deformation: calibrating A by bisection");
      Stopwatch cal;
      try {
        dc.amplitude = phantom::calibrate_amplitude(rest, dc.level, target, mc, dc.profile);
      } catch (const std::exception& e) {
        fail(e.what());
      }
      j["calibrated_amplitude_mm"] = 1e3 * dc.amplitude;
      j["calibration_ms"] = cal.elapsed_ms();
    }
    Stopwatch sw;
    phantom::DeformationMeasurement m;
    double amplitude = 0.0;
    double frequency = 0.0;
    try {
      const phantom::Deformation def(rest, dc);
      frdac::cli::progress("deformation: measuring " + std::to_string(static_cast<int>(o->rate * o->duration)) + " frames");
      m = phantom::measure_deformation_range(def, mc);
      const phantom::Level active = def.level_at(o->start);
      amplitude = dc.amplitude >= 0.0 && dc.level != phantom::Level::Mixed ? dc.amplitude : phantom::nominal_amplitude(active);
      frequency = dc.frequency > 0.0 ? dc.frequency : phantom::nominal_frequency(active);
    } catch (const std::exception& e) {
      fail(e.what());
    }
    j["level"] = phantom::level_name(dc.level);
    j["profile"] = phantom::profile_name(dc.profile);
    j["range_mm"] = 1e3 * m.range;
    j["true_peak_to_peak_mm"] = 1e3 * m.true_peak_to_peak;
    j["amplitude_mm"] = 1e3 * amplitude;
    j["frequency_hz"] = frequency;
    j["max_displacement_mm"] = 1e3 * m.max_displacement;
    j["min_mean_distance_mm"] = 1e3 * m.min_mean;
    j["max_mean_distance_mm"] = 1e3 * m.max_mean;
    j["frames"] = m.frames;
    j["distinct_states"] = m.distinct_states;
    j["reference_points"] = m.reference_points;
    j["paper_range_mm"] = target > 0.0 ? nlohmann::json(1e3 * target) : nlohmann::json(nullptr);
    j["error_mm"] = target > 0.0 ? nlohmann::json(1e3 * (m.range - target)) : nlohmann::json(nullptr);
    j["seed"] = o->seed;
    j["triangles"] = rest.num_triangles();
    j["observation"] = "visible vertices, anterior view (camera on -y looking +y, 0.55 m)";
    j["measure_ms"] = sw.elapsed_ms();
    frdac::cli::print_json(j);
  });
}

}  // namespace

FRDAC_REGISTER_COMMAND(add);
