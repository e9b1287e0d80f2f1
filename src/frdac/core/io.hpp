#pragma once
/// @file io.hpp
/// Mesh and point-cloud file I/O.
///
/// Formats: meshes PLY (ASCII, binary little/big endian), STL (ASCII, binary), OBJ (v/f, polygons
/// fan-triangulated, negative indices); clouds PLY and PCD (ascii, binary; x y z [normal_x ..]).
/// The format is chosen from the file extension (case-insensitive).
///
/// Errors: every reader throws `IoError` whose message names the file and the problem (missing
/// file, bad header, truncated data, index out of range, NaN/Inf coordinates, empty content).
/// Readers never crash on malformed input. Writers throw IoError when the file cannot be written.
/// Units: files are converted to metres with `LengthUnit` (files from CT/CAD are often in mm).

#include <stdexcept>
#include <string>

#include "frdac/core/types.hpp"

namespace frdac {

struct IoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class LengthUnit { Metre, Millimetre };
/// Metres per file unit.
[[nodiscard]] constexpr double metres_per(LengthUnit u) { return u == LengthUnit::Millimetre ? 1e-3 : 1.0; }
/// Parses "m" or "mm"; throws std::invalid_argument otherwise.
[[nodiscard]] LengthUnit parse_length_unit(const std::string& text);

enum class Encoding { Ascii, Binary };

/// Reads a mesh (.ply/.stl/.obj). STL triangle soups are welded (exactly coincident vertices merged).
[[nodiscard]] TriangleMesh read_mesh(const std::string& path, LengthUnit unit = LengthUnit::Metre);
/// Writes a mesh (.ply/.stl/.obj). PLY/STL are written binary unless `encoding` is Ascii. Vertex
/// labels are written to PLY as a uchar vertex property `label`.
void write_mesh(const std::string& path, const TriangleMesh& mesh, Encoding encoding = Encoding::Binary,
                LengthUnit unit = LengthUnit::Metre);

/// Reads a cloud (.ply/.pcd). Normals are read when present.
[[nodiscard]] PointCloud read_cloud(const std::string& path, LengthUnit unit = LengthUnit::Metre);
/// Writes a cloud (.ply/.pcd), with normals when the cloud has them.
void write_cloud(const std::string& path, const PointCloud& cloud, Encoding encoding = Encoding::Binary,
                 LengthUnit unit = LengthUnit::Metre);

}  // namespace frdac
