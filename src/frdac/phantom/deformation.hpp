#pragma once
/// @file deformation.hpp
/// Respiratory / pump deformation of a mesh (specs/simulator.md section 2):
///   x_i(t) = x_i^0 + A_level * s(t) * w_i * n_i^0
/// with per-region weights w (Sailer et al. 2015), rest normals n^0, and a time profile s(t) in [0, 1].
/// Vertex correspondence is kept, so the true surface at any time is known exactly.
/// Works on any mesh: without region labels the weights default to 1 (uniform inflation).

#include <string>
#include <vector>

#include "frdac/core/types.hpp"

namespace frdac::phantom {

enum class Profile { Sine, Breathing, Pump };
enum class Level { Static, Slow, Fast, SuperFast, Mixed, Inspiration, Expiration };

/// Parses "static|slow|fast|super-fast|mixed|inspiration|expiration"; throws std::invalid_argument.
[[nodiscard]] Level parse_level(const std::string& name);
[[nodiscard]] std::string level_name(Level level);

struct DeformationConfig {
  Level level = Level::Static;
  Profile profile = Profile::Sine;
  double amplitude = -1.0;     ///< [m] A_level; < 0 = the calibrated value of `level`
  double frequency = -1.0;     ///< [Hz]; < 0 = the level's default (slow 1.0, fast 1.5, super fast 2.0)
  double mixed_segment_s = 100.0; ///< [s] duration of each of slow -> fast -> super fast in Mixed
  double phase = 0.0;          ///< [rad]
};

/// A deforming tissue: rest mesh + model. Thread-safe for concurrent `vertices_at` calls.
class Deformation {
 public:
  Deformation(TriangleMesh rest, DeformationConfig config);
  /// Vertex positions at time t [s] (same order as the rest mesh).
  [[nodiscard]] std::vector<Vec3> vertices_at(double t) const;
  /// The mesh at time t (topology and labels of the rest mesh).
  [[nodiscard]] TriangleMesh mesh_at(double t) const;
  /// The level active at time t (differs from config().level only for Mixed).
  [[nodiscard]] Level level_at(double t) const;
  [[nodiscard]] const TriangleMesh& rest() const { return rest_; }
  [[nodiscard]] const DeformationConfig& config() const { return config_; }
  /// Per-vertex displacement weight w_i.
  [[nodiscard]] const std::vector<double>& weights() const { return weights_; }

 private:
  TriangleMesh rest_;
  DeformationConfig config_;
  std::vector<double> weights_;
  std::vector<Vec3> normals_;
};

}  // namespace frdac::phantom
