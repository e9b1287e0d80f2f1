#pragma once
/// @file synthetic_meshes.hpp
/// Procedural meshes for the proximity tests and benchmarks (not anatomy models):
///  - `procedural_aorta`: a benchmark aorta (the fallback mesh of `frdac bench proximity`; ascending
///    limb 60 mm, arch radius 55 mm, descending limb 260 mm, radius 14 -> 10 mm with a +6 mm bulge
///    at 72 % of the arclength, ripple 4 % (5 theta) + 2 % (11 theta)), an open S x R ring grid;
///  - `icosphere`, `tube`: simple closed / open test surfaces.
/// All in metres, triangles counter-clockwise seen from outside.

#include <Eigen/Geometry>
#include <cstddef>

#include "frdac/core/types.hpp"

namespace frdac::proximity {

/// Aorta-like open tube with `segments` vertices per ring and enough rings to reach about
/// `target_triangles` (2 * segments * (rings - 1) triangles). 256 segments and 122,806 requested
/// give 241 rings = 122,880 triangles.
[[nodiscard]] TriangleMesh procedural_aorta(std::size_t target_triangles, int segments = 256);

/// Unit-radius sphere (scaled by `radius` [m]) from `subdivisions` loop subdivisions of an
/// icosahedron: 20 * 4^subdivisions triangles.
[[nodiscard]] TriangleMesh icosphere(int subdivisions, double radius = 0.05);

/// Open straight tube along z: radius [m], length [m], `segments` around, `rings` along.
[[nodiscard]] TriangleMesh tube(double radius, double length, int segments, int rings);

}  // namespace frdac::proximity
