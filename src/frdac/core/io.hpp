#pragma once
/// @file io.hpp
/// Mesh and point-cloud file I/O (own parsers; no third-party reader, so errors are precise).
///
/// Formats (chosen from the file extension, case-insensitive):
///  - meshes: PLY (read ASCII / binary little / binary big endian; written ASCII or binary little
///    endian with double x y z, optional double nx ny nz and uchar `label` vertex properties, and
///    `list uchar int vertex_indices` faces), STL (ASCII and binary; binary is float by format),
///    OBJ (v / vn / vt and f with v, v/vt, v//vn, v/vt/vn corners, negative indices, polygons
///    fan-triangulated; other statements ignored).
///  - clouds: PLY (the vertex element; faces are skipped) and PCD (DATA ascii / binary, any field
///    layout with x y z and optional normal_x normal_y normal_z; binary_compressed is rejected).
/// Round trips: PLY/PCD/OBJ/ASCII STL are exact for doubles (shortest round-trip decimal or raw
/// doubles); binary STL keeps float precision. Vertex normals round-trip through PLY and OBJ
/// (OBJ normals are taken as per-vertex only when every corner uses vn i with v i), labels through
/// PLY only.
/// STL triangle soups are welded on read: vertices with exactly equal coordinates (-0 == +0) are
/// merged in first-occurrence order. Readers keep faces that repeat a vertex index (they occur in
/// real STL files); call `validate()` where such faces are not acceptable.
///
/// Errors: every reader throws `IoError` whose message is "<path>: <problem>" and names the problem
/// (missing file, unknown extension, empty file, bad/unsupported header, truncated data, count
/// mismatch / trailing data, index out of range, NaN/Inf coordinate, no vertices / faces / points),
/// with the element index or line number where it helps. Header counts are checked against the
/// bytes present before anything is allocated. Readers never crash on malformed input (fuzz-tested).
/// Files: only regular files are read (a directory, FIFO, device or socket is refused before it is
/// opened, so a FIFO cannot hang a reader). Every writer is atomic (`write_file_atomic`).
/// Writers throw IoError when the file cannot be written or the data would not read back
/// (non-finite coordinates, indices out of range, attribute counts that differ from vertex counts).
/// Units: files are converted to metres with `LengthUnit` (files from CT/CAD are often in mm);
/// normals are directions and are never scaled. Not thread-hostile: no global state.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "frdac/core/types.hpp"

namespace frdac {

struct IoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class LengthUnit { Metre, Millimetre };
/// Metres per file unit.
[[nodiscard]] constexpr double metres_per(LengthUnit u) { return u == LengthUnit::Millimetre ? 1e-3 : 1.0; }
/// Parses "m" or "mm" (also "metre(s)", "meter(s)", "millimetre(s)", "millimeter(s)", any case);
/// throws std::invalid_argument otherwise.
[[nodiscard]] LengthUnit parse_length_unit(const std::string& text);

enum class Encoding { Ascii, Binary };

/// The bytes of a regular file. Throws IoError for a missing, empty or special file (directory,
/// FIFO, device, socket) and for read errors.
[[nodiscard]] std::string read_file_bytes(const std::string& path);
/// Writes `data` to `path` atomically: a temporary file in the same directory, fsync, rename over
/// `path`. On any failure (full disk, no permission, file-size limit) the temporary is removed,
/// `path` keeps its previous content, and IoError names the path and the system's reason. Why:
/// a full disk must never replace a good result with a truncated one.
void write_file_atomic(const std::string& path, std::string_view data);

/// Parses a mesh held in memory; `format` is "ply", "stl" or "obj" (any case); `name` prefixes
/// error messages. The same parsers and errors as `read_mesh` (used by the fuzz targets).
[[nodiscard]] TriangleMesh parse_mesh(const std::string& data, const std::string& format,
                                      LengthUnit unit = LengthUnit::Metre, const std::string& name = "<memory>");
/// Parses a cloud held in memory; `format` is "ply" or "pcd".
[[nodiscard]] PointCloud parse_cloud(const std::string& data, const std::string& format,
                                     LengthUnit unit = LengthUnit::Metre, const std::string& name = "<memory>");

/// The face count a PLY header declares (0 for a cloud), from the same header parser as the readers;
/// throws IoError for a bad header. Why: a .ply file is a mesh or a cloud, and a caller must know which.
[[nodiscard]] std::uint64_t ply_face_count(const std::string& data, const std::string& name = "<memory>");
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
