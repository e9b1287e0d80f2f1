#pragma once
/// @file phantom.hpp
/// Procedural aorta phantom (specs/simulator.md section 1): ascending aorta, arch, descending
/// thoracic and abdominal aorta with BCA, LCCA, LSA, celiac, SMA and both renals, generated as the
/// zero level set of a smooth signed distance field and decimated to an exact triangle count.
///
/// Guarantees of `generate_phantom` (each tested): exactly `triangles` triangles (even, >= 1000),
/// closed, edge- and vertex-manifold, outward-oriented, genus 0 (V = F/2 + 2), no self-intersections,
/// a region label per vertex, deterministic for a seed. Units: metres, in the world/phantom frame W
/// (+x patient left, +y posterior, +z cranial; origin at the aortic valve).

#include <cstdint>
#include <stdexcept>

#include "frdac/core/types.hpp"
#include "frdac/phantom/regions.hpp"

namespace frdac::phantom {

struct PhantomConfig {
  std::size_t triangles = 122806;  ///< exact output count; must be even (a closed mesh needs it)
  std::uint64_t seed = 0;          ///< seeds the small anatomical jitter (0 = nominal anatomy)
  double grid_spacing = 0.0;       ///< [m] SDF grid step; 0 = chosen from `triangles`
  double fillet_radius = 0.005;    ///< [m] smooth-min blend at branch origins
};

/// Thrown for an invalid request (odd or too small triangle count).
struct PhantomError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

/// Generates the phantom at rest, with vertex normals and labels filled in.
[[nodiscard]] TriangleMesh generate_phantom(const PhantomConfig& config = {});

}  // namespace frdac::phantom
