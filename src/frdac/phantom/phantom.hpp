#pragma once
/// @file phantom.hpp
/// Procedural aorta phantom (assumed anatomy [A], docs/phantom.md): ascending aorta, arch, descending
/// thoracic and abdominal aorta with BCA, LCCA, LSA, celiac, SMA and both renals, generated as the
/// zero level set of a smooth signed distance field and decimated to an exact triangle count.
///
/// Guarantees of `generate_phantom` (each tested): exactly `triangles` triangles (even, >= 1000),
/// closed, edge- and vertex-manifold, outward-oriented, genus 0 (V = F/2 + 2), no self-intersections,
/// vertices within 0.1 mm of the implicit surface, a region label per vertex, unit area-weighted
/// vertex normals, deterministic for a seed (single-threaded). Units: metres, in the world/phantom
/// frame W (+x patient left, +y posterior, +z cranial; origin at the aortic valve).
/// Pipeline (docs/phantom.md): centrelines -> round-cone SDF with smooth-min -> block-sparse
/// manifold surface nets -> Newton snap + Taubin -> exact-count edge-collapse decimation.
/// Cost: seconds at the paper's size, single-threaded; measured numbers in docs/phantom.md.

#include <cstdint>
#include <type_traits>
#include <stdexcept>

#include "frdac/core/config_fields.hpp"
#include "frdac/core/types.hpp"
#include "frdac/phantom/regions.hpp"

namespace frdac::phantom {

struct PhantomConfig {
  std::size_t triangles = 122806;  ///< exact output count; must be even (a closed mesh needs it)
  std::uint64_t seed = 0;          ///< seeds the small anatomical jitter (0 = nominal anatomy)
  double grid_spacing = 0.0;       ///< [m] SDF grid step; 0 = chosen from `triangles` (<= 1.2 mm)
  double fillet_radius = 0.005;    ///< [m] smooth-min blend k at branch origins, in (0, 0.05]
                                   ///<     (concave fillet radius ~0.7 k at a right-angled junction)
  bool operator==(const PhantomConfig&) const = default;
};

/// The procedural phantom's parameters (core/config_fields.hpp), as the study's `phantom` section
/// reads them.
template <class Config, class Visitor>
  requires std::is_same_v<std::remove_const_t<Config>, PhantomConfig>
void visit_fields(Config& c, Visitor&& v) {
  v("triangles", c.triangles, "AC mesh polygons");  // even, >= 4 (validate)
}

/// Thrown for an invalid request (odd, < 1000 or > 2e7 triangles, fillet out of range, or a
/// grid_spacing too coarse for the requested count). The message names the offending value.
struct PhantomError : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

/// Generates the phantom at rest, with vertex normals and labels filled in. Throws PhantomError for
/// invalid requests and std::runtime_error if an internal check fails (never observed in tests).
[[nodiscard]] TriangleMesh generate_phantom(const PhantomConfig& config = {});

}  // namespace frdac::phantom
