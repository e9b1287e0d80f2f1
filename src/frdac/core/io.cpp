#include "frdac/core/io.hpp"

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

// Design notes
//  - Every reader loads the whole file into memory and parses it with bounds-checked cursors; no
//    read can go past the buffer, and element counts from headers are checked against the bytes
//    that follow before anything is allocated, so a corrupt count cannot trigger a huge allocation.
//  - Errors are `IoError("<path>: <problem>")`, with the element index / line number where useful.
//  - Writers build the file in memory and write it atomically (write_file_atomic): a failed write
//    (full disk, no permission) never leaves a truncated file in place of a good one. PLY/PCD store doubles (exact round trip); binary STL is
//    float by definition of the format.

namespace frdac {
namespace {

// ============================================================================ common helpers

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw IoError(fmt::format("{}: {}", path, what));
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(a[i])) != std::tolower(static_cast<unsigned char>(b[i]))) return false;
  return true;
}

std::string extension_of(const std::string& path) { return lower(std::filesystem::path(path).extension().string()); }

void write_file(const std::string& path, const std::string& data) { write_file_atomic(path, data); }

template <typename T>
void append_raw(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));  // files are little endian
  out.append(b, sizeof(T));
}

/// Checks a mesh before writing (writers must not emit files that the readers reject).
void check_mesh_for_write(const std::string& path, const TriangleMesh& mesh) {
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

void check_cloud_for_write(const std::string& path, const PointCloud& cloud) {
  if (const std::string why = validate(cloud); !why.empty()) fail(path, "cannot write: " + why);
}

/// Parses a floating-point token (accepts a leading '+', "nan", "inf"); false when malformed.
bool parse_double(std::string_view tok, double& v) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  if (tok.empty()) return false;
  const auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
  if (ec == std::errc::result_out_of_range) {  // overflow/underflow: keep the sign, let checks decide
    v = (tok.front() == '-') ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
    return ptr == tok.data() + tok.size();
  }
  return ec == std::errc() && ptr == tok.data() + tok.size();
}

bool parse_int(std::string_view tok, long long& v) {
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
bool next_line(const char*& p, const char* end, std::string_view& line) {
  if (p >= end) return false;
  const char* s = p;
  while (p < end && *p != '\n') ++p;
  const char* e = p;
  if (p < end) ++p;  // consume '\n'
  if (e > s && e[-1] == '\r') --e;
  line = {s, static_cast<std::size_t>(e - s)};
  return true;
}

std::vector<std::string_view> split_ws(std::string_view line) {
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

std::string printable(std::string_view s, std::size_t max = 40) {
  std::string out;
  for (const char c : s.substr(0, max)) out += (c >= 32 && c < 127) ? c : '?';
  if (s.size() > max) out += "...";
  return out;
}

// ============================================================================ binary scalars

enum class ScalarType { I8, U8, I16, U16, I32, U32, I64, U64, F32, F64 };

std::size_t scalar_size(ScalarType t) {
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

// ============================================================================ PLY

struct PlyProperty {
  std::string name;
  ScalarType type = ScalarType::F32;
  bool is_list = false;
  ScalarType count_type = ScalarType::U8;
};
struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> props;
};
enum class PlyFormat { Ascii, BinaryLittle, BinaryBig };
struct PlyHeader {
  PlyFormat format = PlyFormat::Ascii;
  std::vector<PlyElement> elements;
  std::size_t body_offset = 0;
};

bool ply_type(std::string_view s, ScalarType& t) {
  static const std::pair<std::string_view, ScalarType> kTypes[] = {
      {"char", ScalarType::I8},    {"int8", ScalarType::I8},     {"uchar", ScalarType::U8},
      {"uint8", ScalarType::U8},   {"short", ScalarType::I16},   {"int16", ScalarType::I16},
      {"ushort", ScalarType::U16}, {"uint16", ScalarType::U16},  {"int", ScalarType::I32},
      {"int32", ScalarType::I32},  {"uint", ScalarType::U32},    {"uint32", ScalarType::U32},
      {"float", ScalarType::F32},  {"float32", ScalarType::F32}, {"double", ScalarType::F64},
      {"float64", ScalarType::F64}};
  for (const auto& [name, type] : kTypes)
    if (s == name) {
      t = type;
      return true;
    }
  return false;
}

PlyHeader parse_ply_header(const std::string& path, const std::string& data) {
  PlyHeader h;
  const char* p = data.data();
  const char* end = data.data() + data.size();
  std::string_view line;
  std::size_t line_no = 0;
  auto bad = [&](const std::string& what) { fail(path, fmt::format("bad PLY header (line {}): {}", line_no, what)); };
  if (!next_line(p, end, line) || line != "ply") fail(path, "not a PLY file (first line is not 'ply')");
  line_no = 1;
  bool have_format = false, have_end = false;
  while (next_line(p, end, line)) {
    ++line_no;
    const auto tok = split_ws(line);
    if (tok.empty()) continue;
    if (tok[0] == "comment" || tok[0] == "obj_info") continue;
    if (tok[0] == "format") {
      if (tok.size() != 3) bad("expected 'format <type> 1.0'");
      if (tok[1] == "ascii") h.format = PlyFormat::Ascii;
      else if (tok[1] == "binary_little_endian") h.format = PlyFormat::BinaryLittle;
      else if (tok[1] == "binary_big_endian") h.format = PlyFormat::BinaryBig;
      else bad(fmt::format("unsupported format '{}'", printable(tok[1])));
      if (tok[2] != "1.0" && tok[2] != "1") bad(fmt::format("unsupported version '{}'", printable(tok[2])));
      have_format = true;
    } else if (tok[0] == "element") {
      long long count = 0;
      if (tok.size() != 3 || !parse_int(tok[2], count) || count < 0) bad("expected 'element <name> <count>'");
      h.elements.push_back({std::string(tok[1]), static_cast<std::uint64_t>(count), {}});
    } else if (tok[0] == "property") {
      if (h.elements.empty()) bad("property before any element");
      PlyProperty prop;
      if (tok.size() == 5 && tok[1] == "list") {
        prop.is_list = true;
        if (!ply_type(tok[2], prop.count_type) || !ply_type(tok[3], prop.type))
          bad(fmt::format("unknown list types '{} {}'", printable(tok[2]), printable(tok[3])));
        if (prop.count_type == ScalarType::F32 || prop.count_type == ScalarType::F64) bad("list count type must be an integer");
        prop.name = std::string(tok[4]);
      } else if (tok.size() == 3) {
        if (!ply_type(tok[1], prop.type)) bad(fmt::format("unknown property type '{}'", printable(tok[1])));
        prop.name = std::string(tok[2]);
      } else {
        bad("expected 'property <type> <name>' or 'property list <count type> <item type> <name>'");
      }
      h.elements.back().props.push_back(prop);
    } else if (tok[0] == "end_header") {
      have_end = true;
      break;
    } else {
      bad(fmt::format("unknown keyword '{}'", printable(tok[0])));
    }
  }
  if (!have_end) fail(path, "bad PLY header: missing 'end_header' (truncated header?)");
  if (!have_format) fail(path, "bad PLY header: missing 'format' line");
  h.body_offset = static_cast<std::size_t>(p - data.data());
  // Guard against absurd counts before anything is allocated: every element instance needs at
  // least its fixed-size bytes (binary; an empty list still stores its count) or one token plus a
  // separator per property (ASCII).
  const std::size_t body = data.size() - h.body_offset;
  const bool ascii = h.format == PlyFormat::Ascii;
  double need = 0.0;
  for (const auto& e : h.elements) {
    std::size_t min_bytes = 0;
    for (const auto& pr : e.props) min_bytes += ascii ? 2 : scalar_size(pr.is_list ? pr.count_type : pr.type);
    if (min_bytes == 0) {
      if (e.count > 0) fail(path, fmt::format("bad PLY header: element '{}' has no properties", printable(e.name)));
      continue;
    }
    need += static_cast<double>(e.count) * static_cast<double>(min_bytes);
    if (need > static_cast<double>(body) + (ascii ? 1.0 : 0.0))
      fail(path, fmt::format("truncated data: header declares {} '{}' elements (with the elements before, at least {:.0f} "
                             "bytes) but only {} bytes follow the header",
                             e.count, printable(e.name), need, body));
  }
  return h;
}

struct PlyData {
  std::vector<Vec3> vertices;
  std::vector<Vec3> normals;
  std::vector<std::uint8_t> labels;
  std::vector<Tri> triangles;
  bool has_faces_element = false;
};

PlyData read_ply(const std::string& path, const std::string& data, bool want_faces, double scale) {
  const PlyHeader h = parse_ply_header(path, data);
  BodyReader r;
  const auto* base = reinterpret_cast<const unsigned char*>(data.data());
  if (h.format == PlyFormat::Ascii) {
    r.ascii = true;
    r.ts = TextScanner{data.data() + h.body_offset, data.data() + data.size()};
    r.ts.line = 1 + static_cast<std::size_t>(std::count(data.data(), data.data() + h.body_offset, '\n'));
  } else {
    r.p = base + h.body_offset;
    r.end = base + data.size();
    r.swap = (h.format == PlyFormat::BinaryBig) != (std::endian::native == std::endian::big);
  }

  PlyData out;
  const PlyElement* vertex_el = nullptr;
  std::uint64_t nverts = 0;
  for (const auto& e : h.elements)
    if (e.name == "vertex") {
      vertex_el = &e;
      nverts = e.count;
    }
  if (!vertex_el) fail(path, "bad PLY header: no 'vertex' element");

  auto value_error = [&](ReadStatus st, const PlyElement& e, std::uint64_t i, const PlyProperty& pr) {
    if (st == ReadStatus::Eof)
      fail(path, fmt::format("truncated data: end of file in {} {} of {} (property '{}')", e.name, i, e.count, pr.name));
    fail(path, fmt::format("bad value '{}' in {} {} (property '{}', line {})", printable(r.last_token), e.name, i,
                           pr.name, r.ts.line));
  };

  std::vector<long long> poly;
  for (const auto& e : h.elements) {
    const bool is_vertex = &e == vertex_el;
    const bool is_face = (e.name == "face") && want_faces;
    int ix = -1, iy = -1, iz = -1, inx = -1, iny = -1, inz = -1, ilabel = -1, iindices = -1;
    for (int k = 0; k < static_cast<int>(e.props.size()); ++k) {
      const auto& pr = e.props[static_cast<std::size_t>(k)];
      if (is_vertex && !pr.is_list) {
        if (pr.name == "x") ix = k;
        else if (pr.name == "y") iy = k;
        else if (pr.name == "z") iz = k;
        else if (pr.name == "nx" || pr.name == "normal_x") inx = k;
        else if (pr.name == "ny" || pr.name == "normal_y") iny = k;
        else if (pr.name == "nz" || pr.name == "normal_z") inz = k;
        else if (pr.name == "label") ilabel = k;
      }
      if (is_face && pr.is_list && (pr.name == "vertex_indices" || pr.name == "vertex_index")) iindices = k;
    }
    if (is_vertex && (ix < 0 || iy < 0 || iz < 0)) fail(path, "bad PLY header: vertex element lacks x, y or z");
    const bool normals = is_vertex && inx >= 0 && iny >= 0 && inz >= 0;
    if (is_face) {
      out.has_faces_element = true;
      if (iindices < 0) fail(path, "bad PLY header: face element has no 'vertex_indices' list");
    }
    if (is_vertex) {
      out.vertices.reserve(e.count);
      if (normals) out.normals.reserve(e.count);
      if (ilabel >= 0) out.labels.reserve(e.count);
    }
    if (is_face) out.triangles.reserve(e.count);
    if (is_vertex && std::max({ix, iy, iz, inx, iny, inz, ilabel}) >= 16)
      fail(path, "unsupported PLY layout: x/y/z/normals/label must be among the first 16 vertex properties");

    double vals[16];
    for (std::uint64_t i = 0; i < e.count; ++i) {
      for (int k = 0; k < static_cast<int>(e.props.size()); ++k) {
        const auto& pr = e.props[static_cast<std::size_t>(k)];
        double v = 0.0;
        if (!pr.is_list) {
          if (const ReadStatus st = r.read(pr.type, v); st != ReadStatus::Ok) value_error(st, e, i, pr);
          if (k < 16) vals[k] = v;
          continue;
        }
        double cnt_d = 0.0;
        if (const ReadStatus st = r.read(pr.count_type, cnt_d); st != ReadStatus::Ok) value_error(st, e, i, pr);
        if (!(cnt_d >= 0.0) || cnt_d != std::floor(cnt_d))
          fail(path, fmt::format("bad list length {} in {} {} (property '{}')", cnt_d, e.name, i, pr.name));
        const double min_item = r.ascii ? 2.0 : static_cast<double>(scalar_size(pr.type));
        if (cnt_d * min_item > static_cast<double>(r.remaining()) + 1.0)
          fail(path, fmt::format("truncated data: list of {} items in {} {} exceeds the remaining {} bytes", cnt_d, e.name, i,
                                 r.remaining()));
        const auto cnt = static_cast<std::size_t>(cnt_d);
        const bool indices = is_face && k == iindices;
        if (indices) poly.clear();
        for (std::size_t j = 0; j < cnt; ++j) {
          if (const ReadStatus st = r.read(pr.type, v); st != ReadStatus::Ok) value_error(st, e, i, pr);
          if (indices) {
            if (v != std::floor(v) || !(v >= 0.0) || !(v < static_cast<double>(nverts)))
              fail(path, fmt::format("index out of range: face {} has vertex index {} (the file has {} vertices)", i, v, nverts));
            poly.push_back(static_cast<long long>(v));
          }
        }
        if (indices) {
          if (poly.size() < 3) fail(path, fmt::format("face {} has {} vertices (at least 3 needed)", i, poly.size()));
          for (std::size_t j = 1; j + 1 < poly.size(); ++j)  // fan triangulation
            out.triangles.emplace_back(static_cast<int>(poly[0]), static_cast<int>(poly[j]), static_cast<int>(poly[j + 1]));
        }
      }
      if (is_vertex) {
        const Vec3 x(vals[ix], vals[iy], vals[iz]);
        if (!x.allFinite()) fail(path, fmt::format("vertex {} has a non-finite coordinate (NaN or Inf)", i));
        out.vertices.push_back(scale * x);
        if (normals) {
          const Vec3 n(vals[inx], vals[iny], vals[inz]);
          if (!n.allFinite()) fail(path, fmt::format("vertex {} has a non-finite normal (NaN or Inf)", i));
          out.normals.push_back(n);
        }
        if (ilabel >= 0) {
          const double l = vals[ilabel];
          if (!(l >= 0.0 && l <= 255.0) || l != std::floor(l))
            fail(path, fmt::format("vertex {} has label {} outside 0..255", i, l));
          out.labels.push_back(static_cast<std::uint8_t>(l));
        }
      }
    }
  }
  if (!r.exhausted())
    fail(path, fmt::format("count mismatch: {} bytes of data follow the last element declared in the header",
                           r.remaining()));
  if (out.vertices.empty()) fail(path, "no data: the file contains no vertices");
  return out;
}

std::string ply_header(std::size_t nverts, bool normals, bool labels, std::size_t nfaces, bool faces, Encoding enc) {
  std::string h = "ply\n";
  h += enc == Encoding::Ascii ? "format ascii 1.0\n" : "format binary_little_endian 1.0\n";
  h += "comment written by frdac\n";
  h += fmt::format("element vertex {}\nproperty double x\nproperty double y\nproperty double z\n", nverts);
  if (normals) h += "property double nx\nproperty double ny\nproperty double nz\n";
  if (labels) h += "property uchar label\n";
  if (faces) h += fmt::format("element face {}\nproperty list uchar int vertex_indices\n", nfaces);
  h += "end_header\n";
  return h;
}

void write_ply(const std::string& path, const std::vector<Vec3>& pts, const std::vector<Vec3>* normals,
               const std::vector<std::uint8_t>* labels, const std::vector<Tri>* tris, Encoding enc, double inv_scale) {
  const bool has_n = normals && !normals->empty();
  const bool has_l = labels && !labels->empty();
  std::string out = ply_header(pts.size(), has_n, has_l, tris ? tris->size() : 0, tris != nullptr, enc);
  if (enc == Encoding::Binary) {
    out.reserve(out.size() + pts.size() * (24 + (has_n ? 24 : 0) + (has_l ? 1 : 0)) + (tris ? tris->size() * 13 : 0));
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Vec3 x = pts[i] * inv_scale;
      append_raw(out, x.x()), append_raw(out, x.y()), append_raw(out, x.z());
      if (has_n) {
        const Vec3& n = (*normals)[i];
        append_raw(out, n.x()), append_raw(out, n.y()), append_raw(out, n.z());
      }
      if (has_l) append_raw(out, (*labels)[i]);
    }
    if (tris)
      for (const Tri& t : *tris) {
        append_raw(out, static_cast<std::uint8_t>(3));
        append_raw(out, static_cast<std::int32_t>(t[0])), append_raw(out, static_cast<std::int32_t>(t[1])),
            append_raw(out, static_cast<std::int32_t>(t[2]));
      }
  } else {
    auto it = std::back_inserter(out);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const Vec3 x = pts[i] * inv_scale;
      fmt::format_to(it, "{} {} {}", x.x(), x.y(), x.z());
      if (has_n) fmt::format_to(it, " {} {} {}", (*normals)[i].x(), (*normals)[i].y(), (*normals)[i].z());
      if (has_l) fmt::format_to(it, " {}", static_cast<int>((*labels)[i]));
      out += '\n';
    }
    if (tris)
      for (const Tri& t : *tris) fmt::format_to(it, "3 {} {} {}\n", t[0], t[1], t[2]);
  }
  write_file(path, out);
}

// ============================================================================ STL

/// Welds exactly coincident vertices (bitwise equal after mapping -0 to +0) of a triangle soup.
struct Welder {
  struct Key {
    double x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {
      std::uint64_t h = 0xcbf29ce484222325ull;
      for (const double d : {k.x, k.y, k.z}) {
        std::uint64_t b;
        std::memcpy(&b, &d, 8);
        h ^= b + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
      }
      return static_cast<std::size_t>(h);
    }
  };
  std::unordered_map<Key, int, Hash> map;
  std::vector<Vec3>* vertices;
  int index(double x, double y, double z) {
    const Key k{x + 0.0, y + 0.0, z + 0.0};  // -0.0 + 0.0 == +0.0
    const auto [it, inserted] = map.try_emplace(k, static_cast<int>(vertices->size()));
    if (inserted) vertices->emplace_back(k.x, k.y, k.z);
    return it->second;
  }
};

TriangleMesh read_stl_binary(const std::string& path, const std::string& data, double scale) {
  const auto* b = reinterpret_cast<const unsigned char*>(data.data());
  const std::uint32_t n = load<std::uint32_t>(b + 80, std::endian::native == std::endian::big);
  const unsigned long long need = 84ull + 50ull * n;
  if (data.size() < need)
    fail(path, fmt::format("truncated data: binary STL header declares {} triangles ({} bytes) but the file has {} bytes",
                           n, need, data.size()));
  if (data.size() > need)
    fail(path, fmt::format("count mismatch: binary STL header declares {} triangles ({} bytes) but the file has {} bytes",
                           n, need, data.size()));
  if (n == 0) fail(path, "no data: binary STL with 0 triangles");
  TriangleMesh m;
  m.triangles.reserve(n);
  m.vertices.reserve(n / 2 + 3);
  Welder w;
  w.map.reserve(n);
  w.vertices = &m.vertices;
  const bool swap = std::endian::native == std::endian::big;
  for (std::uint32_t f = 0; f < n; ++f) {
    const unsigned char* rec = b + 84 + 50ull * f + 12;  // skip the facet normal
    Tri t;
    for (int k = 0; k < 3; ++k) {
      const double x = load<float>(rec + 12 * k, swap), y = load<float>(rec + 12 * k + 4, swap),
                   z = load<float>(rec + 12 * k + 8, swap);
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        fail(path, fmt::format("triangle {} has a non-finite vertex coordinate (NaN or Inf)", f));
      t[k] = w.index(x, y, z);
    }
    m.triangles.push_back(t);
  }
  for (auto& v : m.vertices) v *= scale;
  return m;
}

TriangleMesh read_stl_ascii(const std::string& path, const std::string& data, double scale) {
  TextScanner ts{data.data(), data.data() + data.size()};
  auto expect = [&](std::string_view want) {
    const std::string_view tok = ts.next();
    if (tok.empty()) fail(path, fmt::format("truncated data: end of file where '{}' was expected (line {})", want, ts.line));
    if (!iequals(tok, want))
      fail(path, fmt::format("bad ASCII STL: expected '{}' but found '{}' (line {})", want, printable(tok), ts.line));
  };
  auto number = [&](const char* what) {
    const std::string_view tok = ts.next();
    if (tok.empty()) fail(path, fmt::format("truncated data: end of file in {} (line {})", what, ts.line));
    double v;
    if (!parse_double(tok, v)) fail(path, fmt::format("bad number '{}' in {} (line {})", printable(tok), what, ts.line));
    return v;
  };
  expect("solid");
  // The solid name runs to the end of the line.
  while (ts.p < ts.end && *ts.p != '\n') ++ts.p;
  TriangleMesh m;
  Welder w;
  w.vertices = &m.vertices;
  bool ended = false;
  std::size_t f = 0;
  for (;;) {
    const std::string_view tok = ts.next();
    if (tok.empty()) break;
    if (iequals(tok, "endsolid")) {
      ended = true;
      break;
    }
    if (!iequals(tok, "facet")) fail(path, fmt::format("bad ASCII STL: expected 'facet' or 'endsolid' but found '{}' (line {})", printable(tok), ts.line));
    expect("normal");
    for (int k = 0; k < 3; ++k) (void)number("facet normal");
    expect("outer");
    expect("loop");
    Tri t;
    for (int k = 0; k < 3; ++k) {
      expect("vertex");
      const double x = number("vertex"), y = number("vertex"), z = number("vertex");
      if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
        fail(path, fmt::format("triangle {} has a non-finite vertex coordinate (NaN or Inf) (line {})", f, ts.line));
      t[k] = w.index(x, y, z);
    }
    expect("endloop");
    expect("endfacet");
    m.triangles.push_back(t);
    ++f;
  }
  if (!ended) fail(path, fmt::format("truncated data: ASCII STL ends without 'endsolid' after {} triangles", f));
  if (m.triangles.empty()) fail(path, "no data: ASCII STL contains no triangles");
  for (auto& v : m.vertices) v *= scale;
  return m;
}

TriangleMesh read_stl(const std::string& path, const std::string& data, double scale) {
  if (data.size() >= 84) {
    const std::uint32_t n = load<std::uint32_t>(reinterpret_cast<const unsigned char*>(data.data()) + 80,
                                                std::endian::native == std::endian::big);
    if (data.size() == 84ull + 50ull * n) return read_stl_binary(path, data, scale);
  }
  // ASCII when it starts with "solid" and the first facet keyword follows (binary headers may start
  // with "solid" too, but then the size matched above or the content is not text).
  std::string_view head(data.data(), std::min<std::size_t>(data.size(), 512));
  std::size_t i = 0;
  while (i < head.size() && is_space(head[i])) ++i;
  const bool starts_solid = lower(std::string(head.substr(i, 5))) == "solid";
  bool text = true;
  for (const char c : head)
    if (static_cast<unsigned char>(c) < 9 || (static_cast<unsigned char>(c) > 13 && static_cast<unsigned char>(c) < 32)) text = false;
  if (starts_solid && text) return read_stl_ascii(path, data, scale);
  if (data.size() < 84) fail(path, fmt::format("truncated data: {} bytes is too short for a binary STL and it is not ASCII STL", data.size()));
  return read_stl_binary(path, data, scale);  // reports the size mismatch
}

void write_stl(const std::string& path, const TriangleMesh& mesh, Encoding enc, double inv_scale) {
  std::string out;
  auto face_normal = [&](const Tri& t) {
    const Vec3 n = (mesh.vertices[t[1]] - mesh.vertices[t[0]]).cross(mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    const double len = n.norm();
    return len > 0.0 ? Vec3(n / len) : Vec3::Zero();
  };
  if (enc == Encoding::Binary) {
    if (mesh.triangles.size() > std::numeric_limits<std::uint32_t>::max()) fail(path, "cannot write: too many triangles for STL");
    out.reserve(84 + 50 * mesh.triangles.size());
    std::string header = "binary STL written by frdac";
    header.resize(80, ' ');
    out += header;
    append_raw(out, static_cast<std::uint32_t>(mesh.triangles.size()));
    for (const Tri& t : mesh.triangles) {
      const Vec3 n = face_normal(t);
      for (int k = 0; k < 3; ++k) append_raw(out, static_cast<float>(n[k]));
      for (int j = 0; j < 3; ++j) {
        const Vec3 x = mesh.vertices[t[j]] * inv_scale;
        for (int k = 0; k < 3; ++k) append_raw(out, static_cast<float>(x[k]));
      }
      append_raw(out, static_cast<std::uint16_t>(0));
    }
  } else {
    auto it = std::back_inserter(out);
    out += "solid frdac\n";
    for (const Tri& t : mesh.triangles) {
      const Vec3 n = face_normal(t);
      fmt::format_to(it, "facet normal {} {} {}\n outer loop\n", n.x(), n.y(), n.z());
      for (int j = 0; j < 3; ++j) {
        const Vec3 x = mesh.vertices[t[j]] * inv_scale;
        fmt::format_to(it, "  vertex {} {} {}\n", x.x(), x.y(), x.z());
      }
      out += " endloop\nendfacet\n";
    }
    out += "endsolid frdac\n";
  }
  write_file(path, out);
}

// ============================================================================ OBJ

TriangleMesh read_obj(const std::string& path, const std::string& data, double scale) {
  TriangleMesh m;
  std::vector<Vec3> vn;
  std::size_t nvt = 0;
  struct Corner {
    long long v, n;
  };
  std::vector<Corner> corners;            // per triangle corner, resolved 0-based (n = -1: none)
  std::vector<std::size_t> corner_lines;  // line of each triangle, for messages
  std::vector<Corner> poly;
  const char* p = data.data();
  const char* end = data.data() + data.size();
  std::string_view line;
  std::size_t line_no = 0;
  auto resolve = [&](std::string_view tok, std::size_t count, const char* kind) -> long long {
    long long i = 0;
    if (!parse_int(tok, i) || i == 0)
      fail(path, fmt::format("bad {} index '{}' (line {})", kind, printable(tok), line_no));
    const long long r = i > 0 ? i - 1 : static_cast<long long>(count) + i;  // negative: relative to the end
    if (r < 0) fail(path, fmt::format("index out of range: {} index {} (line {}) refers before the first {}", kind, i, line_no, kind));
    return r;
  };
  while (next_line(p, end, line)) {
    ++line_no;
    const auto tok = split_ws(line);
    if (tok.empty() || tok[0].front() == '#') continue;
    const std::string_view kw = tok[0];
    if (kw == "v" || kw == "vn") {
      if (tok.size() < 4) fail(path, fmt::format("bad '{}' line (line {}): expected 3 coordinates", kw, line_no));
      Vec3 x;
      for (int k = 0; k < 3; ++k)
        if (!parse_double(tok[static_cast<std::size_t>(k) + 1], x[k]))
          fail(path, fmt::format("bad number '{}' (line {})", printable(tok[static_cast<std::size_t>(k) + 1]), line_no));
      if (!x.allFinite())
        fail(path, fmt::format("{} {} has a non-finite coordinate (NaN or Inf) (line {})", kw == "v" ? "vertex" : "normal",
                               kw == "v" ? m.vertices.size() : vn.size(), line_no));
      (kw == "v" ? m.vertices : vn).push_back(kw == "v" ? Vec3(scale * x) : x);
    } else if (kw == "vt") {
      ++nvt;
    } else if (kw == "f") {
      if (tok.size() < 4) fail(path, fmt::format("face with {} vertices (at least 3 needed) (line {})", tok.size() - 1, line_no));
      poly.clear();
      for (std::size_t j = 1; j < tok.size(); ++j) {
        // v, v/vt, v//vn, v/vt/vn
        const std::string_view c = tok[j];
        const std::size_t s1 = c.find('/');
        Corner corner{resolve(c.substr(0, s1), m.vertices.size(), "vertex"), -1};
        if (s1 != std::string_view::npos) {
          const std::string_view rest = c.substr(s1 + 1);
          const std::size_t s2 = rest.find('/');
          const std::string_view t_tok = rest.substr(0, s2);
          if (!t_tok.empty()) {
            const long long ti = resolve(t_tok, nvt, "texture");
            if (ti >= static_cast<long long>(nvt)) fail(path, fmt::format("index out of range: texture index {} (line {})", ti + 1, line_no));
          }
          if (s2 != std::string_view::npos) corner.n = resolve(rest.substr(s2 + 1), vn.size(), "normal");
        }
        poly.push_back(corner);
      }
      for (std::size_t j = 1; j + 1 < poly.size(); ++j) {
        corners.push_back(poly[0]), corners.push_back(poly[j]), corners.push_back(poly[j + 1]);
        corner_lines.push_back(line_no);
      }
    }
    // Other statements (o, g, s, usemtl, mtllib, l, p, ...) carry nothing a TriangleMesh holds.
  }
  if (m.vertices.empty()) fail(path, "no data: OBJ contains no vertices");
  if (corners.empty()) fail(path, "no data: OBJ contains no faces");
  const auto nv = static_cast<long long>(m.vertices.size());
  const auto nn = static_cast<long long>(vn.size());
  bool normals_per_vertex = nn == nv;
  m.triangles.reserve(corners.size() / 3);
  for (std::size_t f = 0; f < corners.size() / 3; ++f) {
    Tri t;
    for (int k = 0; k < 3; ++k) {
      const Corner& c = corners[3 * f + static_cast<std::size_t>(k)];
      if (c.v >= nv)
        fail(path, fmt::format("index out of range: face on line {} uses vertex {} but the file has {} vertices",
                               corner_lines[f], c.v + 1, nv));
      if (c.n >= nn)
        fail(path, fmt::format("index out of range: face on line {} uses normal {} but the file has {} normals",
                               corner_lines[f], c.n + 1, nn));
      if (c.n != c.v) normals_per_vertex = false;
      t[k] = static_cast<int>(c.v);
    }
    m.triangles.push_back(t);
  }
  // Normals map onto TriangleMesh::vertex_normals only when they are per vertex (vn i with v i).
  if (normals_per_vertex && nn > 0) m.vertex_normals = std::move(vn);
  return m;
}

void write_obj(const std::string& path, const TriangleMesh& mesh, double inv_scale) {
  std::string out = "# written by frdac\n";
  auto it = std::back_inserter(out);
  for (const Vec3& v : mesh.vertices) {
    const Vec3 x = v * inv_scale;
    fmt::format_to(it, "v {} {} {}\n", x.x(), x.y(), x.z());
  }
  const bool normals = !mesh.vertex_normals.empty();
  for (const Vec3& n : mesh.vertex_normals) fmt::format_to(it, "vn {} {} {}\n", n.x(), n.y(), n.z());
  for (const Tri& t : mesh.triangles) {
    if (normals)
      fmt::format_to(it, "f {0}//{0} {1}//{1} {2}//{2}\n", t[0] + 1, t[1] + 1, t[2] + 1);
    else
      fmt::format_to(it, "f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
  }
  write_file(path, out);
}

// ============================================================================ PCD

PointCloud read_pcd(const std::string& path, const std::string& data, double scale) {
  const char* p = data.data();
  const char* end = data.data() + data.size();
  std::string_view line;
  std::size_t line_no = 0;
  std::vector<std::string> fields;
  std::vector<std::size_t> sizes, counts;
  std::vector<char> types;
  long long width = -1, height = 1, points = -1;
  std::string mode;
  auto bad = [&](const std::string& what) { fail(path, fmt::format("bad PCD header (line {}): {}", line_no, what)); };
  while (mode.empty() && next_line(p, end, line)) {
    ++line_no;
    const auto tok = split_ws(line);
    if (tok.empty() || tok[0].front() == '#') continue;
    const std::string kw = lower(std::string(tok[0]));
    auto ints = [&](std::vector<std::size_t>& v) {
      v.clear();
      for (std::size_t j = 1; j < tok.size(); ++j) {
        long long x;
        if (!parse_int(tok[j], x) || x <= 0 || x > 1 << 20) bad(fmt::format("bad {} value '{}'", kw, printable(tok[j])));
        v.push_back(static_cast<std::size_t>(x));
      }
    };
    auto one_int = [&](long long& v) {
      if (tok.size() != 2 || !parse_int(tok[1], v) || v < 0) bad(fmt::format("bad {} line", kw));
    };
    if (kw == "version" || kw == "viewpoint") continue;
    if (kw == "fields") {
      fields.clear();
      for (std::size_t j = 1; j < tok.size(); ++j) fields.emplace_back(tok[j]);
    } else if (kw == "size") {
      ints(sizes);
    } else if (kw == "count") {
      ints(counts);
    } else if (kw == "type") {
      types.clear();
      for (std::size_t j = 1; j < tok.size(); ++j) {
        if (tok[j].size() != 1 || (tok[j][0] != 'F' && tok[j][0] != 'I' && tok[j][0] != 'U'))
          bad(fmt::format("unknown TYPE '{}'", printable(tok[j])));
        types.push_back(tok[j][0]);
      }
    } else if (kw == "width") {
      one_int(width);
    } else if (kw == "height") {
      one_int(height);
    } else if (kw == "points") {
      one_int(points);
    } else if (kw == "data") {
      if (tok.size() != 2) bad("expected 'DATA ascii|binary'");
      mode = lower(std::string(tok[1]));
      if (mode != "ascii" && mode != "binary")
        fail(path, fmt::format("unsupported PCD data encoding '{}' (only ascii and binary are supported)", printable(tok[1])));
    } else {
      bad(fmt::format("unknown keyword '{}'", printable(tok[0])));
    }
  }
  if (mode.empty()) fail(path, "bad PCD header: missing DATA line (truncated header?)");
  if (fields.empty()) fail(path, "bad PCD header: missing FIELDS");
  if (counts.empty()) counts.assign(fields.size(), 1);
  if (sizes.size() != fields.size() || types.size() != fields.size() || counts.size() != fields.size())
    fail(path, fmt::format("bad PCD header: FIELDS has {} entries but SIZE {}, TYPE {}, COUNT {}", fields.size(),
                           sizes.size(), types.size(), counts.size()));
  if (width < 0) fail(path, "bad PCD header: missing WIDTH");
  // The product too, so that WIDTH x HEIGHT below cannot overflow.
  if (width > (1ll << 40) || height > (1ll << 40) || points > (1ll << 40) || (height > 0 && width > (1ll << 40) / height))
    fail(path, fmt::format("bad PCD header: absurd size WIDTH {} HEIGHT {} POINTS {}", width, height, points));
  if (points < 0) points = width * height;
  if (width * height != points)
    fail(path, fmt::format("count mismatch: WIDTH x HEIGHT = {} x {} but POINTS = {}", width, height, points));

  std::vector<ScalarType> st(fields.size());
  for (std::size_t j = 0; j < fields.size(); ++j) {
    const std::size_t s = sizes[j];
    const char t = types[j];
    bool ok = true;
    if (t == 'F') ok = (s == 4 || s == 8), st[j] = s == 4 ? ScalarType::F32 : ScalarType::F64;
    else if (t == 'I') ok = (s == 1 || s == 2 || s == 4 || s == 8),
         st[j] = s == 1 ? ScalarType::I8 : s == 2 ? ScalarType::I16 : s == 4 ? ScalarType::I32 : ScalarType::I64;
    else ok = (s == 1 || s == 2 || s == 4 || s == 8),
         st[j] = s == 1 ? ScalarType::U8 : s == 2 ? ScalarType::U16 : s == 4 ? ScalarType::U32 : ScalarType::U64;
    if (!ok) fail(path, fmt::format("bad PCD header: field '{}' has unsupported SIZE {} for TYPE {}", fields[j], s, t));
  }
  auto find = [&](const char* name) -> int {
    for (std::size_t j = 0; j < fields.size(); ++j)
      if (fields[j] == name) return counts[j] == 1 ? static_cast<int>(j) : -2;
    return -1;
  };
  const int ix = find("x"), iy = find("y"), iz = find("z");
  const int inx = find("normal_x"), iny = find("normal_y"), inz = find("normal_z");
  if (ix < 0 || iy < 0 || iz < 0) fail(path, "bad PCD header: fields x, y, z (with COUNT 1) are required");
  const bool normals = inx >= 0 && iny >= 0 && inz >= 0;

  std::size_t record = 0, values = 0;
  for (std::size_t j = 0; j < fields.size(); ++j) record += sizes[j] * counts[j], values += counts[j];
  const std::size_t body = static_cast<std::size_t>(end - p);
  const auto n = static_cast<unsigned long long>(points);
  // No points is refused before the record buffer is allocated, so every header passes the size
  // check below (a record larger than the body fails it): a header cannot make us allocate.
  if (n == 0) fail(path, "no data: the PCD file contains no points");
  if (mode == "binary" ? n > body / record : static_cast<double>(n) * 2.0 * static_cast<double>(values) > static_cast<double>(body) + 1.0)
    fail(path, fmt::format("truncated data: header declares {} points but only {} bytes follow", n, body));

  BodyReader r;
  if (mode == "ascii") {
    r.ascii = true;
    r.ts = TextScanner{p, end};
  } else {
    r.p = reinterpret_cast<const unsigned char*>(p);
    r.end = reinterpret_cast<const unsigned char*>(end);
    r.swap = std::endian::native == std::endian::big;
  }
  PointCloud c;
  c.points.reserve(n);
  if (normals) c.normals.reserve(n);
  std::vector<double> rec(values);
  std::vector<std::size_t> first(fields.size());
  for (std::size_t j = 0, o = 0; j < fields.size(); ++j) first[j] = o, o += counts[j];
  for (unsigned long long i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < fields.size(); ++j)
      for (std::size_t k = 0; k < counts[j]; ++k) {
        const ReadStatus s = r.read(st[j], rec[first[j] + k]);
        if (s == ReadStatus::Eof)
          fail(path, fmt::format("truncated data: end of file in point {} of {} (field '{}')", i, n, fields[j]));
        if (s == ReadStatus::Bad)
          fail(path, fmt::format("bad value '{}' in point {} (field '{}', line {})", printable(r.last_token), i, fields[j],
                                 line_no + r.ts.line));
      }
    const Vec3 x(rec[first[static_cast<std::size_t>(ix)]], rec[first[static_cast<std::size_t>(iy)]],
                 rec[first[static_cast<std::size_t>(iz)]]);
    if (!x.allFinite()) fail(path, fmt::format("point {} has a non-finite coordinate (NaN or Inf)", i));
    c.points.push_back(scale * x);
    if (normals) {
      const Vec3 nv(rec[first[static_cast<std::size_t>(inx)]], rec[first[static_cast<std::size_t>(iny)]],
                    rec[first[static_cast<std::size_t>(inz)]]);
      if (!nv.allFinite()) fail(path, fmt::format("point {} has a non-finite normal (NaN or Inf)", i));
      c.normals.push_back(nv);
    }
  }
  if (!r.exhausted())
    fail(path, fmt::format("count mismatch: data continues after the {} points declared in the header", n));
  if (c.points.empty()) fail(path, "no data: the PCD file contains no points");
  return c;
}

void write_pcd(const std::string& path, const PointCloud& cloud, Encoding enc, double inv_scale) {
  const bool normals = cloud.has_normals();
  std::string out = "# .PCD v0.7 - written by frdac\nVERSION 0.7\n";
  out += normals ? "FIELDS x y z normal_x normal_y normal_z\nSIZE 8 8 8 8 8 8\nTYPE F F F F F F\nCOUNT 1 1 1 1 1 1\n"
                 : "FIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\n";
  out += fmt::format("WIDTH {}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {}\nDATA {}\n", cloud.size(), cloud.size(),
                     enc == Encoding::Ascii ? "ascii" : "binary");
  auto it = std::back_inserter(out);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Vec3 x = cloud.points[i] * inv_scale;
    if (enc == Encoding::Binary) {
      append_raw(out, x.x()), append_raw(out, x.y()), append_raw(out, x.z());
      if (normals) append_raw(out, cloud.normals[i].x()), append_raw(out, cloud.normals[i].y()), append_raw(out, cloud.normals[i].z());
    } else {
      fmt::format_to(it, "{} {} {}", x.x(), x.y(), x.z());
      if (normals) fmt::format_to(it, " {} {} {}", cloud.normals[i].x(), cloud.normals[i].y(), cloud.normals[i].z());
      out += '\n';
    }
  }
  write_file(path, out);
}

}  // namespace

// ============================================================================ public API

LengthUnit parse_length_unit(const std::string& text) {
  const std::string t = lower(text);
  if (t == "m" || t == "metre" || t == "meter" || t == "metres" || t == "meters") return LengthUnit::Metre;
  if (t == "mm" || t == "millimetre" || t == "millimeter" || t == "millimetres" || t == "millimeters")
    return LengthUnit::Millimetre;
  throw std::invalid_argument(fmt::format("unknown length unit '{}' (expected 'm' or 'mm')", text));
}

std::string read_file_bytes(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) fail(path, "cannot open file: no such file");
  if (std::filesystem::is_directory(status)) fail(path, "cannot open file: it is a directory");
  if (!std::filesystem::is_regular_file(status)) {
    const char* kind = std::filesystem::is_fifo(status)              ? "a FIFO"
                       : std::filesystem::is_character_file(status) ? "a character device"
                       : std::filesystem::is_block_file(status)     ? "a block device"
                       : std::filesystem::is_socket(status)         ? "a socket"
                                                                    : "not a regular file";
    fail(path, fmt::format("cannot open file: it is {} (only regular files are read)", kind));
  }
  // O_NONBLOCK: a path swapped for a FIFO after the check above must not block the open.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) fail(path, fmt::format("cannot open file: {}", std::strerror(errno)));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    fail(path, "cannot open file: not a regular file");
  }
  std::string data(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t got = 0;
  while (got < data.size()) {
    const ssize_t r = ::read(fd, data.data() + got, data.size() - got);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      const int e = errno;
      ::close(fd);
      fail(path, fmt::format("read error: {}", std::strerror(e)));
    }
    if (r == 0) break;  // the file shrank while being read: parse what is there
    got += static_cast<std::size_t>(r);
  }
  ::close(fd);
  data.resize(got);
  if (data.empty()) fail(path, "file is empty");
  return data;
}

void write_file_atomic(const std::string& path, std::string_view data) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::string tmpl = dir.string();
  tmpl += "/.";
  tmpl += target.filename().string();
  tmpl += ".tmp-XXXXXX";
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) fail(path, fmt::format("cannot open file for writing: {}", std::strerror(errno)));
  auto abandon = [&](const std::string& what, int e) {
    ::close(fd);
    ::unlink(tmpl.c_str());
    fail(path, fmt::format("{}: {} (the previous file, if any, is unchanged)", what, std::strerror(e)));
  };
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t w = ::write(fd, data.data() + done, data.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w < 0) abandon("write error", errno);
    done += static_cast<std::size_t>(w);
  }
  if (::fsync(fd) != 0) abandon("write error (fsync)", errno);
  // mkstemp creates 0600; give the file the mode a plain create would (0666 & ~umask). umask can
  // only be read by setting it, so it is read once (the first write; later ones may run in threads).
  static const mode_t mask = [] {
    const mode_t m = ::umask(0);
    ::umask(m);
    return m;
  }();
  if (::fchmod(fd, 0666 & ~mask) != 0) abandon("cannot set the file mode", errno);
  if (::close(fd) != 0) {
    const int e = errno;
    ::unlink(tmpl.c_str());
    fail(path, fmt::format("write error (close): {} (the previous file, if any, is unchanged)", std::strerror(e)));
  }
  if (::rename(tmpl.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmpl.c_str());
    fail(path, fmt::format("cannot replace the file: {} (the previous file, if any, is unchanged)", std::strerror(e)));
  }
  // Make the rename itself durable (best effort: some file systems refuse fsync on a directory).
  if (const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dfd >= 0) {
    (void)::fsync(dfd);
    ::close(dfd);
  }
}

TriangleMesh parse_mesh(const std::string& data, const std::string& format, LengthUnit unit, const std::string& name) {
  const std::string fmt_name = lower(format);
  if (fmt_name != "ply" && fmt_name != "stl" && fmt_name != "obj")
    fail(name, fmt::format("unknown mesh format '{}' (expected ply, stl or obj)", format));
  if (data.empty()) fail(name, "file is empty");
  const double scale = metres_per(unit);
  if (fmt_name == "stl") return read_stl(name, data, scale);
  if (fmt_name == "obj") return read_obj(name, data, scale);
  PlyData d = read_ply(name, data, true, scale);
  if (!d.has_faces_element || d.triangles.empty()) fail(name, "no data: the PLY file contains no faces (is it a point cloud?)");
  TriangleMesh m;
  m.vertices = std::move(d.vertices);
  m.triangles = std::move(d.triangles);
  m.vertex_normals = std::move(d.normals);
  m.labels = std::move(d.labels);
  return m;
}

PointCloud parse_cloud(const std::string& data, const std::string& format, LengthUnit unit, const std::string& name) {
  const std::string fmt_name = lower(format);
  if (fmt_name != "ply" && fmt_name != "pcd") fail(name, fmt::format("unknown point cloud format '{}' (expected ply or pcd)", format));
  if (data.empty()) fail(name, "file is empty");
  const double scale = metres_per(unit);
  if (fmt_name == "pcd") return read_pcd(name, data, scale);
  PlyData d = read_ply(name, data, false, scale);
  PointCloud c;
  c.points = std::move(d.vertices);
  c.normals = std::move(d.normals);
  return c;
}

TriangleMesh read_mesh(const std::string& path, LengthUnit unit) {
  const std::string ext = extension_of(path);
  if (ext != ".ply" && ext != ".stl" && ext != ".obj")
    fail(path, fmt::format("unknown mesh file extension '{}' (expected .ply, .stl or .obj)", ext));
  return parse_mesh(read_file_bytes(path), ext.substr(1), unit, path);
}

void write_mesh(const std::string& path, const TriangleMesh& mesh, Encoding encoding, LengthUnit unit) {
  const std::string ext = extension_of(path);
  if (ext != ".ply" && ext != ".stl" && ext != ".obj")
    fail(path, fmt::format("unknown mesh file extension '{}' (expected .ply, .stl or .obj)", ext));
  check_mesh_for_write(path, mesh);
  const double inv = 1.0 / metres_per(unit);
  if (ext == ".stl") return write_stl(path, mesh, encoding, inv);
  if (ext == ".obj") return write_obj(path, mesh, inv);
  write_ply(path, mesh.vertices, &mesh.vertex_normals, &mesh.labels, &mesh.triangles, encoding, inv);
}

PointCloud read_cloud(const std::string& path, LengthUnit unit) {
  const std::string ext = extension_of(path);
  if (ext != ".ply" && ext != ".pcd") fail(path, fmt::format("unknown point cloud file extension '{}' (expected .ply or .pcd)", ext));
  return parse_cloud(read_file_bytes(path), ext.substr(1), unit, path);
}

void write_cloud(const std::string& path, const PointCloud& cloud, Encoding encoding, LengthUnit unit) {
  const std::string ext = extension_of(path);
  if (ext != ".ply" && ext != ".pcd") fail(path, fmt::format("unknown point cloud file extension '{}' (expected .ply or .pcd)", ext));
  check_cloud_for_write(path, cloud);
  const double inv = 1.0 / metres_per(unit);
  if (ext == ".pcd") return write_pcd(path, cloud, encoding, inv);
  write_ply(path, cloud.points, cloud.has_normals() ? &cloud.normals : nullptr, nullptr, nullptr, encoding, inv);
}

}  // namespace frdac
