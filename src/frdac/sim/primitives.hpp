#pragma once
/// @file primitives.hpp
/// Small analytic triangle meshes used by the simulator (tool geometry) and by tests (planes,
/// spheres, cylinders, boxes). All meshes are outward-oriented (counter-clockwise seen from
/// outside); sizes in metres; the frame is that of the arguments.

#include "frdac/core/types.hpp"

namespace frdac::sim {

/// Square grid of (n x n) quads (2 n^2 triangles) centred at `centre`, spanning +-half_size along two
/// in-plane axes, front face towards `normal` (unit or not). `n` >= 1.
[[nodiscard]] TriangleMesh make_plane(const Vec3& centre, const Vec3& normal, double half_size, int n = 1);

/// Icosphere: 20 * 4^subdivisions triangles, vertices exactly on the sphere, outward normals filled.
[[nodiscard]] TriangleMesh make_icosphere(const Vec3& centre, double radius, int subdivisions);

/// Closed cylinder from `a` to `b` (caps included), `segments` >= 3 facets around. The facets are
/// inscribed in the true cylinder.
[[nodiscard]] TriangleMesh make_cylinder(const Vec3& a, const Vec3& b, double radius, int segments);

/// Closed box: centre, orthonormal `axes` (columns), half extents along each axis.
[[nodiscard]] TriangleMesh make_box(const Vec3& centre, const Mat3& axes, const Vec3& half_extents);

/// Appends `src` to `dst` (indices shifted; normals/labels are dropped from `dst` if either lacks them).
void append_mesh(TriangleMesh& dst, const TriangleMesh& src);

/// A unit vector perpendicular to `axis` (deterministic choice; `axis` need not be unit, must be non-zero).
[[nodiscard]] Vec3 any_perpendicular(const Vec3& axis);

}  // namespace frdac::sim
