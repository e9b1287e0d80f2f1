#pragma once
/// @file arrays.hpp
/// NumPy <-> frdac conversions at the Python boundary, with the validation the C++ core expects.
///
/// Contract:
///  - In: points/vertices are any array-like of shape (N, 3) convertible to float64 (every element
///    finite, else ValueError naming the argument and the first bad row); faces are an integer array
///    of shape (M, 3) with indices in [0, N) (a float array is refused: a silent truncation would
///    change the topology). A single point is shape (3,).
///  - Out: std::vector<Vec3> / std::vector<Tri> are moved into the returned array (no copy): Vec3
///    is 3 packed doubles and Tri 3 packed int32, so the vector's buffer is the array's.
/// Why here: a NaN or a wrong shape must never reach the core (docs/python.md, "Errors").
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <vector>

#include "frdac/core/types.hpp"

namespace frdac::python {

namespace py = pybind11;
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// (N, 3) float64 array -> points; ValueError for a wrong shape or a non-finite value.
std::vector<Vec3> to_points(const py::handle& obj, const char* name, bool allow_empty = true);
/// (3,) -> one finite point.
Vec3 to_point(const py::handle& obj, const char* name);
/// (3, 3) -> finite matrix.
Mat3 to_mat3(const py::handle& obj, const char* name);
/// (M, 3) integer array -> triangles with indices in [0, num_vertices).
std::vector<Tri> to_faces(const py::handle& obj, std::size_t num_vertices, const char* name);
/// (N,) unsigned 8-bit labels (or None -> empty); ValueError when the length is not num_vertices.
std::vector<std::uint8_t> to_labels(const py::handle& obj, std::size_t num_vertices, const char* name);
/// A finite float (ValueError otherwise), optionally >= 0.
double to_finite(double x, const char* name, bool non_negative = false);

/// Moves the vector into a (N, 3) float64 / int32 array without copying.
py::array_t<double> from_points(std::vector<Vec3>&& v);
py::array_t<std::int32_t> from_faces(std::vector<Tri>&& f);
py::array_t<std::uint8_t> from_labels(std::vector<std::uint8_t>&& l);
/// A (3,) float64 array (copy).
py::array_t<double> from_vec3(const Vec3& v);
py::array_t<double> from_mat(const Eigen::MatrixXd& m);

}  // namespace frdac::python
