/// @file io_ply.cpp
/// PLY (ascii / binary little and big endian, any scalar type) read and written with doubles.
#include "frdac/core/io_detail.hpp"

namespace frdac::io_detail {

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


namespace {

/// Where an element's properties of interest are (-1: absent): the vertex coordinates, normals and
/// label, or the face's index list.
struct PropertyLayout {
  int x = -1, y = -1, z = -1, nx = -1, ny = -1, nz = -1, label = -1, indices = -1;
};

PropertyLayout layout_of(const PlyElement& e, bool is_vertex, bool is_face) {
  PropertyLayout L;
  for (int k = 0; k < static_cast<int>(e.props.size()); ++k) {
    const auto& pr = e.props[static_cast<std::size_t>(k)];
    if (is_vertex && !pr.is_list) {
      if (pr.name == "x") L.x = k;
      else if (pr.name == "y") L.y = k;
      else if (pr.name == "z") L.z = k;
      else if (pr.name == "nx" || pr.name == "normal_x") L.nx = k;
      else if (pr.name == "ny" || pr.name == "normal_y") L.ny = k;
      else if (pr.name == "nz" || pr.name == "normal_z") L.nz = k;
      else if (pr.name == "label") L.label = k;
    }
    if (is_face && pr.is_list && (pr.name == "vertex_indices" || pr.name == "vertex_index")) L.indices = k;
  }
  return L;
}

/// Vertex i from its property values: finite coordinates (scaled), finite normals, a label in 0..255.
void store_vertex(const std::string& path, const double* vals, const PropertyLayout& L, bool normals, std::uint64_t i,
                  double scale, PlyData& out) {
  const Vec3 x(vals[L.x], vals[L.y], vals[L.z]);
  if (!x.allFinite()) fail(path, fmt::format("vertex {} has a non-finite coordinate (NaN or Inf)", i));
  out.vertices.push_back(scale * x);
  if (normals) {
    const Vec3 n(vals[L.nx], vals[L.ny], vals[L.nz]);
    if (!n.allFinite()) fail(path, fmt::format("vertex {} has a non-finite normal (NaN or Inf)", i));
    out.normals.push_back(n);
  }
  if (L.label >= 0) {
    const double l = vals[L.label];
    if (!(l >= 0.0 && l <= 255.0) || l != std::floor(l))
      fail(path, fmt::format("vertex {} has label {} outside 0..255", i, l));
    out.labels.push_back(static_cast<std::uint8_t>(l));
  }
}

}  // namespace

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
    const PropertyLayout L = layout_of(e, is_vertex, is_face);
    const int iindices = L.indices;
    if (is_vertex && (L.x < 0 || L.y < 0 || L.z < 0)) fail(path, "bad PLY header: vertex element lacks x, y or z");
    const bool normals = is_vertex && L.nx >= 0 && L.ny >= 0 && L.nz >= 0;
    if (is_face) {
      out.has_faces_element = true;
      if (iindices < 0) fail(path, "bad PLY header: face element has no 'vertex_indices' list");
    }
    if (is_vertex) {
      out.vertices.reserve(e.count);
      if (normals) out.normals.reserve(e.count);
      if (L.label >= 0) out.labels.reserve(e.count);
    }
    if (is_face) out.triangles.reserve(e.count);
    if (is_vertex && std::max({L.x, L.y, L.z, L.nx, L.ny, L.nz, L.label}) >= 16)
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
      if (is_vertex) store_vertex(path, vals, L, normals, i, scale, out);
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

std::uint64_t ply_face_count(const std::string& path, const std::string& data) {
  std::uint64_t n = 0;
  for (const PlyElement& e : parse_ply_header(path, data).elements)
    if (e.name == "face") n += e.count;
  return n;
}

}  // namespace frdac::io_detail
