#pragma once
/// @file io_detail.hpp
/// Private to core I/O (io.cpp and one file per format: io_ply.cpp, io_stl_obj.cpp, io_pcd.cpp):
/// bounds-checked text and binary cursors, the write checks, and each format's reader and writer.
/// Not installed API.

#include <fmt/format.h>
#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string_view>
#include <unordered_map>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "frdac/core/io.hpp"

namespace frdac::io_detail {

// ============================================================================ common helpers

[[noreturn]] inline void fail(const std::string& path, const std::string& what) {
  throw IoError(fmt::format("{}: {}", path, what));
}

inline std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  return true;
}

inline std::string extension_of(const std::string& path) { return lower(std::filesystem::path(path).extension().string()); }

inline void write_file(const std::string& path, const std::string& data) { write_file_atomic(path, data); }

template <typename T>
inline void append_raw(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));  // files are little endian
  out.append(b, sizeof(T));
}

/// Checks a mesh before writing (writers must not emit files that the readers reject).
inline void check_mesh_for_write(const std::string& path, const TriangleMesh& mesh) {
  const auto n = static_cast<long long>(mesh.vertices.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    if (!mesh.vertices[i].allFinite()) fail(path, fmt::format("cannot write: vertex {} is not finite", i));
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k)
      if (mesh.triangles[f][k] < 0 || mesh.triangles[f][k] >= n)
        fail(path, fmt::format("cannot write: triangle {} has vertex index {} out of range [0, {})", f,
                               mesh.triangles[f][k], n));
  if (!mesh.vertex_normals.empty() && mesh.vertex_normals.size() != mesh.vertices.size())
    fail(path, "cannot write: vertex normal count differs from vertex count");
  if (!mesh.labels.empty() && mesh.labels.size() != mesh.vertices.size())
    fail(path, "cannot write: label count differs from vertex count");
  for (std::size_t i = 0; i < mesh.vertex_normals.size(); ++i)
    if (!mesh.vertex_normals[i].allFinite()) fail(path, fmt::format("cannot write: normal {} is not finite", i));
}

inline void check_cloud_for_write(const std::string& path, const PointCloud& cloud) {
  if (const std::string why = validate(cloud); !why.empty()) fail(path, "cannot write: " + why);
}

/// Parses a floating-point token (accepts a leading '+', "nan", "inf"); false when malformed.
inline bool parse_double(std::string_view tok, double& v) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (ec == std::errc::result_out_of_range) {  // overflow/underflow: keep the sign, let checks decide
    v = (tok.front() == '-') ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
    return ptr == tok.data() + tok.size();
  }
  return ec == std::errc() && ptr == tok.data() + tok.size();
}

inline bool parse_int(std::string_view tok, long long& v) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  return ec == std::errc() && ptr == tok.data() + tok.size();
}

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f'; }

/// Whitespace tokenizer over a byte range; counts lines for error messages.
struct TextScanner {
  const char* p;
  const char* end;
  std::size_t line = 1;

  /// Next token, or empty at end of data.
  std::string_view next() {
    while (p < end && is_space(*p)) {
      if (*p == '\n') ++line;
      ++p;
    }
    const char* s = p;
    while (p < end && !is_space(*p)) ++p;
    return {s, static_cast<std::size_t>(p - s)};
  }
  [[nodiscard]] bool at_end() {
    while (p < end && is_space(*p)) {
      if (*p == '\n') ++line;
      ++p;
    }
    return p >= end;
  }
};

/// Splits a header/line-oriented text into the next line (without the line break).
inline bool next_line(const char*& p, const char* end, std::string_view& line) {
  if (p >= end) return false;
  const char* s = p;
  while (p < end && *p != '\n') ++p;
  const char* e = p;
  if (p < end) ++p;  // consume '\n'
  if (e > s && e[-1] == '\r') --e;
  line = {s, static_cast<std::size_t>(e - s)};
  return true;
}

inline std::vector<std::string_view> split_ws(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t s = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > s) out.push_back(line.substr(s, i - s));
  }
  return out;
}

inline std::string printable(std::string_view s, std::size_t max = 40) {
  std::string out;
  for (const char c : s.substr(0, max)) out += (c >= 32 && c < 127) ? c : '?';
  if (s.size() > max) out += "...";
  return out;
}

// ============================================================================ binary scalars

enum class ScalarType { I8, U8, I16, U16, I32, U32, I64, U64, F32, F64 };

inline std::size_t scalar_size(ScalarType t) {
  switch (t) {
    case ScalarType::I8: case ScalarType::U8: return 1;
    case ScalarType::I16: case ScalarType::U16: return 2;
    case ScalarType::I32: case ScalarType::U32: case ScalarType::F32: return 4;
    case ScalarType::I64: case ScalarType::U64: case ScalarType::F64: return 8;
  }
  return 1;
}

template <typename T>
inline T load(const unsigned char* p, bool swap) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

/// Reads one scalar of type t at p (caller checked the bounds) as double.
inline double load_scalar(const unsigned char* p, ScalarType t, bool swap) {
  switch (t) {
    case ScalarType::I8: return static_cast<double>(static_cast<std::int8_t>(*p));
    case ScalarType::U8: return static_cast<double>(*p);
    case ScalarType::I16: return static_cast<double>(load<std::int16_t>(p, swap));
    case ScalarType::U16: return static_cast<double>(load<std::uint16_t>(p, swap));
    case ScalarType::I32: return static_cast<double>(load<std::int32_t>(p, swap));
    case ScalarType::U32: return static_cast<double>(load<std::uint32_t>(p, swap));
    case ScalarType::I64: return static_cast<double>(load<std::int64_t>(p, swap));
    case ScalarType::U64: return static_cast<double>(load<std::uint64_t>(p, swap));
    case ScalarType::F32: return static_cast<double>(load<float>(p, swap));
    case ScalarType::F64: return load<double>(p, swap);
  }
  return 0.0;
}

// Scalar/list reader over a PLY or PCD body, ASCII or binary, bounds-checked.
enum class ReadStatus { Ok, Eof, Bad };

struct BodyReader {
  bool ascii = false;
  bool swap = false;
  const unsigned char* p = nullptr;
  const unsigned char* end = nullptr;
  TextScanner ts{nullptr, nullptr};
  std::string_view last_token;

  ReadStatus read(ScalarType t, double& v) {
    if (ascii) {
      last_token = ts.next();
      if (last_token.empty()) return ReadStatus::Eof;
      return parse_double(last_token, v) ? ReadStatus::Ok : ReadStatus::Bad;
    }
    const std::size_t n = scalar_size(t);
    if (static_cast<std::size_t>(end - p) < n) return ReadStatus::Eof;
    v = load_scalar(p, t, swap);
    p += n;
    return ReadStatus::Ok;
  }
  [[nodiscard]] std::size_t remaining() const {
    return ascii ? static_cast<std::size_t>(ts.end - ts.p) : static_cast<std::size_t>(end - p);
  }
  [[nodiscard]] bool exhausted() { return ascii ? ts.at_end() : p >= end; }
};

// ============================================================================ the formats

struct PlyData {
  std::vector<Vec3> vertices;
  std::vector<Vec3> normals;
  std::vector<std::uint8_t> labels;
  std::vector<Tri> triangles;
  bool has_faces_element = false;
};

PlyData read_ply(const std::string& path, const std::string& data, bool want_faces, double scale);
std::uint64_t ply_face_count(const std::string& path, const std::string& data);
void write_ply(const std::string& path, const std::vector<Vec3>& pts, const std::vector<Vec3>* normals,
               const std::vector<std::uint8_t>* labels, const std::vector<Tri>* tris, Encoding enc, double inv_scale);
TriangleMesh read_stl(const std::string& path, const std::string& data, double scale);
void write_stl(const std::string& path, const TriangleMesh& mesh, Encoding enc, double inv_scale);
TriangleMesh read_obj(const std::string& path, const std::string& data, double scale);
void write_obj(const std::string& path, const TriangleMesh& mesh, double inv_scale);
PointCloud read_pcd(const std::string& path, const std::string& data, double scale);
void write_pcd(const std::string& path, const PointCloud& cloud, Encoding enc, double inv_scale);

}  // namespace frdac::io_detail
