/// @file io_pcd.cpp
/// PCD point clouds (ascii / binary; x y z and optional normals).
#include "frdac/core/io_detail.hpp"

namespace frdac::io_detail {

// ============================================================================ PCD

namespace {

// The header as declared (keywords up to and including DATA).
struct PcdHeader {
  std::vector<std::string> fields;
  std::vector<std::size_t> sizes, counts;
  std::vector<char> types;
  long long width = -1, height = 1, points = -1;
  std::string mode;        // "ascii" or "binary"
  std::size_t lines = 0;   // header lines read (for the body's line numbers)
};

// Reads the header lines from p (advanced to the first body byte); checks each keyword's syntax.
PcdHeader parse_pcd_header(const std::string& path, const char*& p, const char* end) {
  PcdHeader h;
  std::string_view line;
  auto bad = [&](const std::string& what) { fail(path, fmt::format("bad PCD header (line {}): {}", h.lines, what)); };
  while (h.mode.empty() && next_line(p, end, line)) {
    ++h.lines;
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
      h.fields.clear();
      for (std::size_t j = 1; j < tok.size(); ++j) h.fields.emplace_back(tok[j]);
    } else if (kw == "size") {
      ints(h.sizes);
    } else if (kw == "count") {
      ints(h.counts);
    } else if (kw == "type") {
      h.types.clear();
      for (std::size_t j = 1; j < tok.size(); ++j) {
        if (tok[j].size() != 1 || (tok[j][0] != 'F' && tok[j][0] != 'I' && tok[j][0] != 'U'))
          bad(fmt::format("unknown TYPE '{}'", printable(tok[j])));
        h.types.push_back(tok[j][0]);
      }
    } else if (kw == "width") {
      one_int(h.width);
    } else if (kw == "height") {
      one_int(h.height);
    } else if (kw == "points") {
      one_int(h.points);
    } else if (kw == "data") {
      if (tok.size() != 2) bad("expected 'DATA ascii|binary'");
      h.mode = lower(std::string(tok[1]));
      if (h.mode != "ascii" && h.mode != "binary")
        fail(path, fmt::format("unsupported PCD data encoding '{}' (only ascii and binary are supported)", printable(tok[1])));
    } else {
      bad(fmt::format("unknown keyword '{}'", printable(tok[0])));
    }
  }
  return h;
}

// Checks the header as a whole (completeness, consistent lists, sizes) and fills in the defaults
// (COUNT 1, POINTS = WIDTH x HEIGHT).
void check_pcd_header(const std::string& path, PcdHeader& h) {
  if (h.mode.empty()) fail(path, "bad PCD header: missing DATA line (truncated header?)");
  if (h.fields.empty()) fail(path, "bad PCD header: missing FIELDS");
  if (h.counts.empty()) h.counts.assign(h.fields.size(), 1);
  if (h.sizes.size() != h.fields.size() || h.types.size() != h.fields.size() || h.counts.size() != h.fields.size())
    fail(path, fmt::format("bad PCD header: FIELDS has {} entries but SIZE {}, TYPE {}, COUNT {}", h.fields.size(),
                           h.sizes.size(), h.types.size(), h.counts.size()));
  if (h.width < 0) fail(path, "bad PCD header: missing WIDTH");
  // The product too, so that WIDTH x HEIGHT below cannot overflow.
  if (h.width > (1ll << 40) || h.height > (1ll << 40) || h.points > (1ll << 40) ||
      (h.height > 0 && h.width > (1ll << 40) / h.height))
    fail(path, fmt::format("bad PCD header: absurd size WIDTH {} HEIGHT {} POINTS {}", h.width, h.height, h.points));
  if (h.points < 0) h.points = h.width * h.height;
  if (h.width * h.height != h.points)
    fail(path, fmt::format("count mismatch: WIDTH x HEIGHT = {} x {} but POINTS = {}", h.width, h.height, h.points));
}

// The scalar type of each field from its TYPE and SIZE.
std::vector<ScalarType> pcd_scalar_types(const std::string& path, const PcdHeader& h) {
  std::vector<ScalarType> st(h.fields.size());
  for (std::size_t j = 0; j < h.fields.size(); ++j) {
    const std::size_t s = h.sizes[j];
    const char t = h.types[j];
    bool ok = true;
    if (t == 'F') ok = (s == 4 || s == 8), st[j] = s == 4 ? ScalarType::F32 : ScalarType::F64;
    else if (t == 'I') ok = (s == 1 || s == 2 || s == 4 || s == 8),
         st[j] = s == 1 ? ScalarType::I8 : s == 2 ? ScalarType::I16 : s == 4 ? ScalarType::I32 : ScalarType::I64;
    else ok = (s == 1 || s == 2 || s == 4 || s == 8),
         st[j] = s == 1 ? ScalarType::U8 : s == 2 ? ScalarType::U16 : s == 4 ? ScalarType::U32 : ScalarType::U64;
    if (!ok) fail(path, fmt::format("bad PCD header: field '{}' has unsupported SIZE {} for TYPE {}", h.fields[j], s, t));
  }
  return st;
}

}  // namespace

PointCloud read_pcd(const std::string& path, const std::string& data, double scale) {
  const char* p = data.data();
  const char* end = data.data() + data.size();
  PcdHeader h = parse_pcd_header(path, p, end);
  check_pcd_header(path, h);
  const std::vector<ScalarType> st = pcd_scalar_types(path, h);
  const std::vector<std::string>& fields = h.fields;
  const std::vector<std::size_t>& counts = h.counts;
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
  for (std::size_t j = 0; j < fields.size(); ++j) record += h.sizes[j] * counts[j], values += counts[j];
  const std::size_t body = static_cast<std::size_t>(end - p);
  const auto n = static_cast<unsigned long long>(h.points);
  // No points is refused before the record buffer is allocated, so every header passes the size
  // check below (a record larger than the body fails it): a header cannot make us allocate.
  if (n == 0) fail(path, "no data: the PCD file contains no points");
  if (h.mode == "binary" ? n > body / record
                         : static_cast<double>(n) * 2.0 * static_cast<double>(values) > static_cast<double>(body) + 1.0)
    fail(path, fmt::format("truncated data: header declares {} points but only {} bytes follow", n, body));

  BodyReader r;
  if (h.mode == "ascii") {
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
  auto at = [&](int field) { return rec[first[static_cast<std::size_t>(field)]]; };
  for (unsigned long long i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < fields.size(); ++j)
      for (std::size_t k = 0; k < counts[j]; ++k) {
        const ReadStatus s = r.read(st[j], rec[first[j] + k]);
        if (s == ReadStatus::Eof)
          fail(path, fmt::format("truncated data: end of file in point {} of {} (field '{}')", i, n, fields[j]));
        if (s == ReadStatus::Bad)
          fail(path, fmt::format("bad value '{}' in point {} (field '{}', line {})", printable(r.last_token), i, fields[j],
                                 h.lines + r.ts.line));
      }
    const Vec3 x(at(ix), at(iy), at(iz));
    if (!x.allFinite()) fail(path, fmt::format("point {} has a non-finite coordinate (NaN or Inf)", i));
    c.points.push_back(scale * x);
    if (normals) {
      const Vec3 nv(at(inx), at(iny), at(inz));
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

}  // namespace frdac::io_detail
