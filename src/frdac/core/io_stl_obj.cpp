/// @file io_stl_obj.cpp
/// STL (ascii / binary, vertices welded) and OBJ (triangles, polygons fanned) meshes.
#include "frdac/core/io_detail.hpp"

namespace frdac::io_detail {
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

}  // namespace frdac::io_detail
