#pragma once
/// @file phantom_options.hpp
/// What `frdac phantom` and `frdac deformation` share: the phantom and its deformation named by
/// --triangles / --seed / --level / --profile, and the phantom generated at rest.

#include <cstdint>
#include <exception>
#include <string>

#include "command.hpp"
#include "frdac/core/timer.hpp"
#include "frdac/core/types.hpp"
#include "frdac/phantom/deformation.hpp"
#include "frdac/phantom/phantom.hpp"

namespace frdac::cli {

struct PhantomRun {
  phantom::PhantomConfig config;
  phantom::DeformationConfig deformation;  ///< level, profile and anatomy seed of the options
  TriangleMesh rest;                       ///< the generated phantom at rest
  double generate_ms = 0.0;
};

/// Reads the options and generates the phantom (a progress line "<command>: generating ..."). A
/// bad --level / --profile or a failed generation goes to `fail` with the reason (it does not return).
template <class Fail>
[[nodiscard]] PhantomRun generate_phantom_for(const char* command, const std::string& level, const std::string& profile,
                                              std::uint64_t seed, std::size_t triangles, double fillet, Fail&& fail) {
  PhantomRun r;
  r.config.triangles = triangles;
  r.config.seed = seed;
  r.config.fillet_radius = fillet;
  r.deformation.anatomy_seed = seed;
  try {
    r.deformation.level = phantom::parse_level(level);
    r.deformation.profile = phantom::parse_profile(profile);
    progress(std::string(command) + ": generating the phantom (" + std::to_string(triangles) + " triangles, seed " +
             std::to_string(seed) + ")");
    Stopwatch gen;
    r.rest = phantom::generate_phantom(r.config);
    r.generate_ms = gen.elapsed_ms();
  } catch (const std::exception& e) {
    fail(e.what());
  }
  return r;
}

}  // namespace frdac::cli
