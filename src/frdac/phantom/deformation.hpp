#pragma once
/// @file deformation.hpp
/// Respiratory / pump deformation of a mesh (docs/phantom.md, "Deformation"):
///   x_i(t) = x_i^0 + A_level * s(t) * w_i * n_i^0
/// with per-region weights w (Sailer et al. 2015), rest normals n^0, and a time profile s(t) in [0, 1].
/// Vertex correspondence is kept, so the true surface at any time is known exactly.
/// Works on any mesh: without region labels the weights default to 1 (uniform inflation).
/// On labelled phantom meshes the weights pass the fold guard (`unfolded_weights`) at the largest
/// amplitude of the level, so no deformed state intersects itself; `weights()` returns the guarded
/// weights. Unlabelled meshes (a user's scan) are deformed as given.
///
/// Levels (all testbed assumptions [A], documented in docs/phantom.md):
///  - Slow / Fast / SuperFast: sine (default) at 1.0 / 1.5 / 2.0 Hz with the amplitudes
///    kAmplitudeSlow/Fast/SuperFast, calibrated so that `measure_deformation_range` (measure.hpp)
///    gives the paper's 2.43 / 3.64 / 4.80 mm on the default phantom.
///  - Mixed: slow -> fast -> super fast. Each switch happens at a rest phase (s = 0) of the
///    profile, so the surface, and for the sine its velocity, are continuous across it. The
///    switches come either from the clock (`mixed_segment_s` > 0: at the first rest phase at or
///    after seg and after the fast segment's own seg) or, with `mixed_segment_s` = 0, from the
///    caller (`request_level`, e.g. at a third and two thirds of a run's progress).
///  - Inspiration / Expiration: static states (time-independent) for the registration study:
///    +kAmplitudeRespiratory (inflation) and -kAmplitudeRespiratory (deflation) along the rest
///    normals with the same Sailer weights.
///  - Static: no displacement.
/// Units: metres, seconds; the mesh's frame is kept.

#include <array>
#include <atomic>
#include <cstdint>
#include <type_traits>
#include <limits>
#include <string>
#include <vector>

#include "frdac/core/config_fields.hpp"
#include "frdac/core/types.hpp"

namespace frdac::phantom {

enum class Profile { Sine, Breathing, Pump };
/// The profiles' names (the study's files, parse_profile, profile_name).
inline constexpr NameTable<Profile, 3> kProfileNames{
    {{Profile::Sine, "sine"}, {Profile::Breathing, "breathing"}, {Profile::Pump, "pump"}}};
enum class Level { Static, Slow, Fast, SuperFast, Mixed, Inspiration, Expiration };

/// Parses "static|slow|fast|super-fast|mixed|inspiration|expiration"; throws std::invalid_argument.
[[nodiscard]] Level parse_level(const std::string& name);
[[nodiscard]] std::string level_name(Level level);
/// Parses "sine|breathing|pump"; throws std::invalid_argument.
[[nodiscard]] Profile parse_profile(const std::string& name);
[[nodiscard]] std::string profile_name(Profile profile);

/// Calibrated amplitudes A_level [m] (see measure.hpp, `calibrate_amplitude`). Obtained by
/// bisection on the default phantom (122,806 triangles, seed 0) with the default MeasureConfig
/// (anterior view, 10 Hz over 10 s from t = 0) and the sine profile; the test
/// `Deformation.CalibratedRangesMatchPaper` re-measures them against 2.43 / 3.64 / 4.80 mm.
/// (Measured ranges: docs/phantom.md, calibration table. At 2 Hz a 10 Hz camera never sees the
/// peak, so super fast's continuous-time peak-to-peak is larger than its measured range.)
inline constexpr double kAmplitudeSlow = 0.004241488;
inline constexpr double kAmplitudeFast = 0.006414461;
inline constexpr double kAmplitudeSuperFast = 0.009415320;
/// Static inspiration (+) / expiration (-) offset scale [m] [A]: chosen so that the thinnest
/// heavily-weighted vessel (LCCA, r = 4.15 mm, w = 0.96) keeps a positive radius on expiration.
inline constexpr double kAmplitudeRespiratory = 0.003;
/// Paper's deformation magnitudes [m] (Sec. III-E).
inline constexpr double kPaperRangeSlow = 2.43e-3, kPaperRangeFast = 3.64e-3, kPaperRangeSuperFast = 4.80e-3;

/// The calibrated amplitude [m] of a level (Mixed: that of super fast, its largest; Static: 0).
[[nodiscard]] double nominal_amplitude(Level level);
/// The default frequency [Hz] of a level (slow 1.0, fast 1.5, super fast 2.0; 0 for static states).
[[nodiscard]] double nominal_frequency(Level level);

/// Per-vertex Sailer weights of a mesh: labelled phantom meshes get the weight of their region
/// and of their arc length along the (nominal) centreline, smoothed over `smoothing` [m] (FWHM);
/// branches take the weight at their origin. Unlabelled meshes (or UNKNOWN labels) get 1.
[[nodiscard]] std::vector<double> region_weights(const TriangleMesh& mesh, double smoothing = 0.010,
                                                std::uint64_t anatomy_seed = 0);

/// Displacement directions n_i^0 of a mesh (unit). Unlabelled meshes: the rest vertex normals
/// (given, or area-weighted). Labelled phantom meshes: the normalised gradient of the phantom's
/// SDF rebuilt with a wide smooth-min blend `blend` [m] between the vessels. Away from the branch
/// origins this is the surface normal; near them it turns smoothly out of the concave valleys, so
/// that large offsets (super fast peak, ~9 mm at the arch branches) do not fold the surface or
/// push neighbouring branches into each other. Directions facing against the surface normal fall
/// back to the normal.
[[nodiscard]] std::vector<Vec3> displacement_directions(const TriangleMesh& mesh, double blend = 0.040,
                                                        std::uint64_t anatomy_seed = 0);

/// The fold guard. Why: an offset along converging directions folds once it passes their focal
/// distance; at the super fast peak the inner curve of a tight arch did (anatomy seed 1: 4 pairs of
/// neighbouring triangles intersected). Returns `weights`, reduced only where the surface displaced
/// by `margin * amplitude * w` (signed, [m]) along `directions` intersects itself: each round
/// finds the intersecting triangles (`self_intersecting_pairs`) and lowers the weights 15 % at their
/// vertices, tapering (cosine) to 0 at `radius` [m] of edge path, until none is left. The margin
/// keeps the real deformation clear of the fold by more than rounding (the check is exact only up
/// to double rounding). Intersections the rest mesh already has (a real scan's folded slivers) are
/// not the deformation's and are ignored. Weights are never increased; without a fold they are
/// returned unchanged, bit for bit. After 60 rounds it stops and reports the pairs left in
/// `*unresolved` (0 on the phantom and the CT aorta; a user's mesh never makes it throw). Throws
/// std::invalid_argument for bad sizes or parameters.
[[nodiscard]] std::vector<double> unfolded_weights(const TriangleMesh& mesh, const std::vector<Vec3>& directions,
                                                   std::vector<double> weights, double amplitude,
                                                   double margin = 1.1, double radius = 0.004,
                                                   std::size_t* unresolved = nullptr);

struct DeformationConfig {
  Level level = Level::Static;
  Profile profile = Profile::Sine;
  double amplitude = -1.0;     ///< [m] A_level; < 0 = the calibrated value of `level`
  double frequency = -1.0;     ///< [Hz]; < 0 = the level's default (slow 1.0, fast 1.5, super fast 2.0)
  /// [s] Mixed: duration of the slow and of the fast segment (each switch waits for the next rest
  /// phase); 0 = the level changes only when `Deformation::request_level` asks for it.
  double mixed_segment_s = 100.0;
  double phase = 0.0;          ///< [rad]
  double breathing_n = 2.0;    ///< Breathing profile exponent: s = sin^{2n}(pi f t)
  double pump_rise = 0.35;     ///< Pump profile: fraction of the period of the half-sine rise
  double pump_tau = 0.15;      ///< [s] Pump profile: time constant of the exponential fall
  double weight_smoothing = 0.010; ///< [m] FWHM of the weight smoothing along the centreline
  /// Labelled phantom meshes: seed of the anatomy the mesh was generated with (its centrelines give
  /// the weights' arc lengths and the displacement directions, see `displacement_directions`).
  std::uint64_t anatomy_seed = 0;
  /// [m] smooth-min blend of the direction field (0 = use the plain rest normals everywhere).
  double direction_blend = 0.040;
  bool operator==(const DeformationConfig&) const = default;
};

/// The deformation model's parameters (core/config_fields.hpp), as the study's `deformation`
/// section reads them (level, frequency and amplitude are set per scenario).
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, DeformationConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("profile", c.profile, "sine | breathing | pump",
    enum_names(kProfileNames));
  v("mixed_segment_s", c.mixed_segment_s, "[s] mixed_switch: time: per slow / fast segment", kPositive);
}

/// A deforming tissue: rest mesh + model. Thread-safe for concurrent `vertices_at` calls, also
/// while one thread calls `request_level` (the schedule is two atomic switch times).
class Deformation {
 public:
  /// Throws std::invalid_argument for an invalid mesh (see validate) or config.
  Deformation(TriangleMesh rest, DeformationConfig config);
  /// Same with explicit per-vertex weights (size = vertex count).
  Deformation(TriangleMesh rest, DeformationConfig config, std::vector<double> weights);
  /// Vertex positions at time t [s] (same order as the rest mesh).
  [[nodiscard]] std::vector<Vec3> vertices_at(double t) const;
  /// The mesh at time t (topology and labels of the rest mesh).
  [[nodiscard]] TriangleMesh mesh_at(double t) const;
  /// The level active at time t (differs from config().level only for Mixed).
  [[nodiscard]] Level level_at(double t) const;
  /// Mixed only: asks for `next` (Fast or SuperFast) from time t on. The switch happens at the first
  /// rest phase (s = 0) at or after t, and after any earlier switch, so the surface never jumps;
  /// returns that time [s]. Asking for a level already scheduled returns its time unchanged;
  /// SuperFast before Fast schedules both (fast then lasts one whole cycle). Call it with
  /// the current time, never one before a time already evaluated. Throws std::invalid_argument for
  /// another level or when config().level is not Mixed.
  double request_level(Level next, double t);
  /// Mixed: the times [s] at which fast and super fast begin (+inf while not scheduled).
  [[nodiscard]] std::array<double, 2> switch_times() const;
  /// Profile value s(t) in [0, 1] (1 for the static inspiration/expiration states).
  [[nodiscard]] double profile_at(double t) const;
  /// Signed displacement scale c(t) = +-A * s(t) [m]: vertex i moves by c * w_i * n_i.
  [[nodiscard]] double scale_at(double t) const;
  /// Vertex positions for a given displacement scale c [m] (x_i = x_i0 + c w_i n_i).
  [[nodiscard]] std::vector<Vec3> vertices_at_scale(double c) const;
  /// Rest (displacement) normals n_i^0, unit.
  [[nodiscard]] const std::vector<Vec3>& normals() const { return normals_; }
  [[nodiscard]] const TriangleMesh& rest() const { return rest_; }
  [[nodiscard]] const DeformationConfig& config() const { return config_; }
  /// Per-vertex displacement weight w_i.
  [[nodiscard]] const std::vector<double>& weights() const { return weights_; }
  /// Self-intersections the fold guard could not remove (0 on every mesh tested; see unfolded_weights).
  [[nodiscard]] std::size_t unresolved_folds() const { return unresolved_folds_; }

 private:
  TriangleMesh rest_;
  DeformationConfig config_;
  std::vector<double> weights_;
  std::vector<Vec3> normals_;
  std::size_t unresolved_folds_ = 0;
  /// Mixed: start of fast and of super fast [s] (+inf = not yet scheduled).
  struct Schedule {
    std::atomic<double> t_fast{std::numeric_limits<double>::infinity()};
    std::atomic<double> t_super{std::numeric_limits<double>::infinity()};
    Schedule() = default;
    Schedule(const Schedule& o) : t_fast(o.t_fast.load()), t_super(o.t_super.load()) {}
    Schedule& operator=(const Schedule& o) {
      t_fast = o.t_fast.load();
      t_super = o.t_super.load();
      return *this;
    }
  } schedule_;
  /// Profile cycles elapsed at t, phase included (integer = rest phase), and the active frequency.
  [[nodiscard]] double cycles_at(double t, double* frequency) const;
  /// The first rest phase at or after t [s], under the current schedule.
  [[nodiscard]] double next_rest(double t) const;
};

}  // namespace frdac::phantom
