// Mesh and cloud I/O: round trips for every format and encoding, unit conversion, rejection of
// malformed input with messages naming the file and the problem, and a no-crash fuzz pass.

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <Eigen/Geometry>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "frdac/core/io.hpp"
#include "frdac/core/rng.hpp"
#include "frdac_test/temp_dir.hpp"

namespace frdac {
namespace {

namespace fs = std::filesystem;

// ---------------------------------------------------------------- fixtures and helpers
class Io : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = frdac::test::fresh_temp_dir("io");
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  [[nodiscard]] std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void write_text(const std::string& p, const std::string& content) const {
    std::ofstream f(p, std::ios::binary);
    f << content;
  }
  static std::string slurp(const std::string& p) {
    std::ifstream f(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
  }
  fs::path dir_;
};

/// Expects `fn` to throw IoError whose message contains the path and every fragment.
template <typename F>
void expect_io_error(F fn, const std::string& path, std::initializer_list<const char*> fragments) {
  try {
    fn();
    ADD_FAILURE() << "no IoError for " << path;
  } catch (const IoError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << "message does not name the file: " << msg;
    for (const char* f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "message lacks '" << f << "': " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type for " << path << ": " << e.what();
  }
}

/// Icosphere-like closed test mesh: subdivided octahedron with irrational-looking coordinates,
/// vertex normals and labels.
TriangleMesh test_mesh(int subdiv = 2) {
  TriangleMesh m;
  m.vertices = {Vec3(1, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0), Vec3(0, -1, 0), Vec3(0, 0, 1), Vec3(0, 0, -1)};
  m.triangles = {Tri(0, 2, 4), Tri(2, 1, 4), Tri(1, 3, 4), Tri(3, 0, 4), Tri(2, 0, 5), Tri(1, 2, 5), Tri(3, 1, 5), Tri(0, 3, 5)};
  for (int s = 0; s < subdiv; ++s) {
    std::vector<Tri> next;
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized());
      return mid[key] = static_cast<int>(m.vertices.size()) - 1;
    };
    for (const Tri& t : m.triangles) {
      const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      next.emplace_back(t[0], ab, ca), next.emplace_back(ab, t[1], bc), next.emplace_back(ca, bc, t[2]), next.emplace_back(ab, bc, ca);
    }
    m.triangles = next;
  }
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  for (std::size_t i = 0; i < m.vertices.size(); ++i) {
    m.vertex_normals.push_back(R * m.vertices[i]);
    m.vertices[i] = 0.0123456789 * (R * m.vertices[i]) + Vec3(0.1, -0.2, 0.3);
    m.labels.push_back(static_cast<std::uint8_t>((i * 37) % 11));
  }
  return m;
}

PointCloud test_cloud(std::size_t n, bool normals) {
  Rng rng(derive_seed(9, n));
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  PointCloud c;
  for (std::size_t i = 0; i < n; ++i) {
    c.points.emplace_back(u(rng), u(rng), u(rng));
    if (normals) c.normals.push_back(Vec3(u(rng), u(rng), u(rng)).normalized());
  }
  return c;
}

void expect_same_mesh(const TriangleMesh& a, const TriangleMesh& b, bool normals, bool labels) {
  ASSERT_EQ(a.vertices.size(), b.vertices.size());
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (std::size_t i = 0; i < a.vertices.size(); ++i) ASSERT_EQ(a.vertices[i], b.vertices[i]) << i;
  for (std::size_t i = 0; i < a.triangles.size(); ++i) ASSERT_EQ(a.triangles[i], b.triangles[i]) << i;
  if (normals) {
    ASSERT_EQ(b.vertex_normals.size(), a.vertex_normals.size());
    for (std::size_t i = 0; i < a.vertex_normals.size(); ++i) ASSERT_EQ(a.vertex_normals[i], b.vertex_normals[i]);
  }
  if (labels) {
    EXPECT_EQ(a.labels, b.labels);
  }
}

/// Geometric comparison of meshes whose vertex order may differ (STL re-welds): same triangles as
/// corner position triples, to a tolerance.
void expect_same_geometry(const TriangleMesh& a, const TriangleMesh& b, double tol) {
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  for (std::size_t f = 0; f < a.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k)
      ASSERT_LE((a.vertices[a.triangles[f][k]] - b.vertices[b.triangles[f][k]]).norm(), tol) << f;
}

// Big-endian byte writer for the hand-made PLY.
template <typename T>
void put_be(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::little) std::reverse(b, b + sizeof(T));
  out.append(b, sizeof(T));
}
template <typename T>
void put_le(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
  out.append(b, sizeof(T));
}

// ---------------------------------------------------------------- round trips
TEST_F(Io, PlyRoundTripBinaryAndAsciiWithNormalsAndLabels) {
  const TriangleMesh m = test_mesh();
  for (const Encoding enc : {Encoding::Binary, Encoding::Ascii}) {
    const std::string p = path(enc == Encoding::Binary ? "m_bin.ply" : "m_ascii.ply");
    write_mesh(p, m, enc);
    const TriangleMesh r = read_mesh(p);
    expect_same_mesh(m, r, true, true);
    // Without optional attributes nothing extra appears.
    TriangleMesh bare = m;
    bare.vertex_normals.clear();
    bare.labels.clear();
    write_mesh(p, bare, enc);
    const TriangleMesh rb = read_mesh(p);
    expect_same_mesh(bare, rb, false, false);
    EXPECT_TRUE(rb.vertex_normals.empty());
    EXPECT_TRUE(rb.labels.empty());
  }
  // The binary file is little endian as declared.
  EXPECT_NE(slurp(path("m_bin.ply")).find("format binary_little_endian 1.0"), std::string::npos);
}

TEST_F(Io, StlRoundTripBinaryAndAsciiWelds) {
  const TriangleMesh m = test_mesh();
  write_mesh(path("m.stl"), m, Encoding::Binary);
  const TriangleMesh rb = read_mesh(path("m.stl"));
  EXPECT_EQ(rb.num_vertices(), m.num_vertices());  // welded back to the shared vertices
  EXPECT_EQ(rb.num_triangles(), m.num_triangles());
  expect_same_geometry(m, rb, 1e-7);              // float precision
  EXPECT_EQ(slurp(path("m.stl")).size(), 84 + 50 * m.num_triangles());
  write_mesh(path("a.stl"), m, Encoding::Ascii);
  const TriangleMesh ra = read_mesh(path("a.stl"));
  EXPECT_EQ(ra.num_vertices(), m.num_vertices());
  expect_same_geometry(m, ra, 0.0);                // shortest round-trip decimal: exact
  // Welding is by exact coordinates: first-occurrence order, -0 == +0.
  write_text(path("w.stl"), "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n"
                            "facet normal 0 0 1\nouter loop\nvertex -0 0 0\nvertex 0 1 0\nvertex 1e-300 1 0\nendloop\nendfacet\nendsolid t\n");
  const TriangleMesh w = read_mesh(path("w.stl"));
  EXPECT_EQ(w.num_vertices(), 4u);
  EXPECT_EQ(w.triangles[1], Tri(0, 2, 3));
}

TEST_F(Io, ObjRoundTripAndForms) {
  const TriangleMesh m = test_mesh();
  write_mesh(path("m.obj"), m);
  const TriangleMesh r = read_mesh(path("m.obj"));
  expect_same_mesh(m, r, true, false);
  EXPECT_TRUE(r.labels.empty());
  // v, v/vt, v//vn, v/vt/vn, negative indices, quads and pentagons (fan), comments and groups.
  write_text(path("forms.obj"),
             "# comment\nmtllib x.mtl\no thing\ng group\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0 1.0\n"
             "vt 0 0\nvt 1 0\nvt 1 1\nvn 0 0 1\nusemtl m\ns off\n"
             "f 1 2 3\nf 1/1 2/2 3/3\nf 1//1 3//1 4//1\nf 1/1/1 2/2/1 3/3/1\nf -5 -4 -3\nf 1 2 3 4\nf 1 2 3 5 4\n");
  const TriangleMesh f = read_mesh(path("forms.obj"));
  EXPECT_EQ(f.num_vertices(), 5u);
  ASSERT_EQ(f.num_triangles(), 5u + 2u + 3u);
  EXPECT_EQ(f.triangles[2], Tri(0, 2, 3));
  EXPECT_EQ(f.triangles[4], Tri(0, 1, 2));  // negative indices
  EXPECT_EQ(f.triangles[5], Tri(0, 1, 2));
  EXPECT_EQ(f.triangles[6], Tri(0, 2, 3));
  EXPECT_EQ(f.triangles[9], Tri(0, 4, 3));
  EXPECT_TRUE(f.vertex_normals.empty());    // 1 normal for 5 vertices: not per-vertex
}

TEST_F(Io, CloudRoundTripsPlyAndPcd) {
  for (const bool normals : {false, true}) {
    const PointCloud c = test_cloud(1000, normals);
    for (const char* ext : {".ply", ".pcd"})
      for (const Encoding enc : {Encoding::Binary, Encoding::Ascii}) {
        const std::string p = path(std::string("c") + (enc == Encoding::Binary ? "_b" : "_a") + ext);
        write_cloud(p, c, enc);
        const PointCloud r = read_cloud(p);
        ASSERT_EQ(r.size(), c.size()) << p;
        EXPECT_EQ(r.has_normals(), normals) << p;
        for (std::size_t i = 0; i < c.size(); ++i) {
          ASSERT_EQ(r.points[i], c.points[i]) << p;
          if (normals) {
            ASSERT_EQ(r.normals[i], c.normals[i]) << p;
          }
        }
      }
  }
  // A mesh PLY read as a cloud gives its vertices (faces skipped).
  const TriangleMesh m = test_mesh(1);
  write_mesh(path("m.ply"), m);
  const PointCloud v = read_cloud(path("m.ply"));
  ASSERT_EQ(v.size(), m.num_vertices());
  EXPECT_EQ(v.points[3], m.vertices[3]);
  EXPECT_TRUE(v.has_normals());
}

TEST_F(Io, MillimetreConversion) {
  const TriangleMesh m = test_mesh(1);
  for (const char* name : {"mm.ply", "mm.stl", "mm.obj"}) {
    write_mesh(path(name), m, Encoding::Ascii, LengthUnit::Millimetre);
    const TriangleMesh in_mm = read_mesh(path(name), LengthUnit::Millimetre);
    const TriangleMesh as_m = read_mesh(path(name), LengthUnit::Metre);
    ASSERT_EQ(in_mm.num_triangles(), m.num_triangles());
    expect_same_geometry(m, in_mm, 1e-15);
    for (std::size_t i = 0; i < as_m.num_vertices(); ++i)
      ASSERT_NEAR((as_m.vertices[i] - 1000.0 * in_mm.vertices[i]).norm(), 0.0, 1e-12) << name;
  }
  const PointCloud c = test_cloud(50, true);
  write_cloud(path("mm.pcd"), c, Encoding::Binary, LengthUnit::Millimetre);
  const PointCloud r = read_cloud(path("mm.pcd"), LengthUnit::Millimetre);
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_NEAR((r.points[i] - c.points[i]).norm(), 0.0, 1e-16);  // one rounding of x * 1000 * 1e-3
    EXPECT_EQ(r.normals[i], c.normals[i]);  // directions are not scaled
  }
  const PointCloud raw = read_cloud(path("mm.pcd"));
  EXPECT_NEAR(raw.points[0].x(), 1000.0 * c.points[0].x(), 1e-12);
}

TEST(IoPly, FaceCountFromTheHeader) {
  const std::string cloud = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                            "property float z\nend_header\n0 0 0\n";
  EXPECT_EQ(ply_face_count(cloud), 0u);
  const std::string mesh = "ply\nformat ascii 1.0\ncomment element face 9 (not an element)\nelement vertex 3\n"
                           "property float x\nproperty float y\nproperty float z\nelement face 1\n"
                           "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  EXPECT_EQ(ply_face_count(mesh), 1u);
  EXPECT_THROW((void)ply_face_count("not a ply\n", "x.ply"), IoError);
}

TEST(IoUnits, ParseLengthUnit) {
  EXPECT_EQ(parse_length_unit("m"), LengthUnit::Metre);
  EXPECT_EQ(parse_length_unit("mm"), LengthUnit::Millimetre);
  EXPECT_EQ(parse_length_unit("MM"), LengthUnit::Millimetre);
  EXPECT_THROW((void)parse_length_unit("cm"), std::invalid_argument);
  EXPECT_THROW((void)parse_length_unit(""), std::invalid_argument);
  EXPECT_EQ(metres_per(LengthUnit::Millimetre), 1e-3);
}

TEST_F(Io, ReadsBigEndianPlyAndForeignLayouts) {
  // Hand-made big-endian PLY: float coordinates, extra colour properties, a uchar label, a quad,
  // an extra face property and an unknown extra element.
  std::string b =
      "ply\r\nformat binary_big_endian 1.0\r\ncomment hand made\r\nelement vertex 4\r\nproperty float x\r\nproperty float y\r\n"
      "property float z\r\nproperty uchar red\r\nproperty uchar label\r\nelement face 2\r\n"
      "property list uchar uint vertex_indices\r\nproperty short flags\r\nelement edge 1\r\nproperty int a\r\n"
      "property list int int b\r\nend_header\r\n";
  const float xs[4][3] = {{0, 0, 0}, {1.5f, 0, 0}, {1.5f, 2, 0}, {0, 2, -0.25f}};
  for (int i = 0; i < 4; ++i) {
    for (const float x : xs[i]) put_be(b, x);
    put_be(b, static_cast<std::uint8_t>(200));
    put_be(b, static_cast<std::uint8_t>(i + 3));
  }
  put_be(b, static_cast<std::uint8_t>(3));
  for (const std::uint32_t v : {0u, 1u, 2u}) put_be(b, v);
  put_be(b, static_cast<std::int16_t>(-1));
  put_be(b, static_cast<std::uint8_t>(4));
  for (const std::uint32_t v : {0u, 1u, 2u, 3u}) put_be(b, v);
  put_be(b, static_cast<std::int16_t>(7));
  put_be(b, static_cast<std::int32_t>(1));
  put_be(b, static_cast<std::int32_t>(2));
  put_be(b, static_cast<std::int32_t>(5)), put_be(b, static_cast<std::int32_t>(6));
  write_text(path("be.ply"), b);
  const TriangleMesh m = read_mesh(path("be.ply"));
  ASSERT_EQ(m.num_vertices(), 4u);
  ASSERT_EQ(m.num_triangles(), 3u);
  EXPECT_EQ(m.vertices[3], Vec3(0, 2, -0.25));
  EXPECT_EQ(m.triangles[2], Tri(0, 2, 3));
  EXPECT_EQ(m.labels, (std::vector<std::uint8_t>{3, 4, 5, 6}));
  EXPECT_TRUE(m.vertex_normals.empty());
  // ASCII with vertex_index name, normals named nx, extra tokens per line.
  write_text(path("a.ply"),
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
             "property float nx\nproperty float ny\nproperty float nz\nproperty uchar alpha\nelement face 1\n"
             "property list uchar int vertex_index\nend_header\n0 0 0 0 0 1 255\n1 0 0 0 0 1 255\n0 1 0 0 0 1 255\n3 0 1 2\n");
  const TriangleMesh a = read_mesh(path("a.ply"));
  EXPECT_EQ(a.num_triangles(), 1u);
  ASSERT_EQ(a.vertex_normals.size(), 3u);
  EXPECT_EQ(a.vertex_normals[2], Vec3(0, 0, 1));
}

TEST_F(Io, ReadsForeignPcd) {
  // Float fields, extra rgb (4 bytes) and a COUNT 3 field, binary.
  std::string b = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb hist normal_x normal_y normal_z\nSIZE 4 4 4 4 2 4 4 4\n"
                  "TYPE F F F U I F F F\nCOUNT 1 1 1 1 3 1 1 1\nWIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA binary\n";
  for (int i = 0; i < 2; ++i) {
    put_le(b, 0.5f * i), put_le(b, 1.0f), put_le(b, -2.0f);
    put_le(b, static_cast<std::uint32_t>(0xFF00FF));
    for (int k = 0; k < 3; ++k) put_le(b, static_cast<std::int16_t>(k));
    put_le(b, 0.0f), put_le(b, 1.0f), put_le(b, 0.0f);
  }
  write_text(path("f.pcd"), b);
  const PointCloud c = read_cloud(path("f.pcd"));
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.points[1], Vec3(0.5, 1, -2));
  ASSERT_TRUE(c.has_normals());
  EXPECT_EQ(c.normals[0], Vec3(0, 1, 0));
  // ASCII without COUNT and without normals, organized 2 x 2.
  write_text(path("o.pcd"), "VERSION .7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 4\n"
                            "DATA ascii\n1 2 3 9\n4 5 6 9\n7 8 9 9\n1e-3 -2.5e2 +3 0\n");
  const PointCloud o = read_cloud(path("o.pcd"));
  ASSERT_EQ(o.size(), 4u);
  EXPECT_FALSE(o.has_normals());
  EXPECT_EQ(o.points[3], Vec3(1e-3, -250, 3));
}

// ---------------------------------------------------------------- rejection
TEST_F(Io, MissingFileAndUnknownExtension) {
  const std::string p = path("does_not_exist.ply");
  expect_io_error([&] { (void)read_mesh(p); }, p, {"no such file"});
  expect_io_error([&] { (void)read_cloud(path("nope.pcd")); }, path("nope.pcd"), {"no such file"});
  write_text(path("x.xyz"), "1 2 3\n");
  expect_io_error([&] { (void)read_mesh(path("x.xyz")); }, path("x.xyz"), {"unknown", ".xyz"});
  expect_io_error([&] { (void)read_cloud(path("x.xyz")); }, path("x.xyz"), {"unknown", ".xyz"});
  expect_io_error([&] { write_mesh(path("x.xyz"), test_mesh(0)); }, path("x.xyz"), {"unknown", ".xyz"});
  expect_io_error([&] { (void)read_mesh(dir_.string() + "/sub.ply"); }, dir_.string() + "/sub.ply", {"no such file"});
  fs::create_directories(dir_ / "d.ply");
  expect_io_error([&] { (void)read_mesh(path("d.ply")); }, path("d.ply"), {"directory"});
  expect_io_error([&] { write_mesh(path("no_dir/m.ply"), test_mesh(0)); }, path("no_dir/m.ply"), {"cannot open file for writing"});
}

TEST_F(Io, EmptyFilesAndNoData) {
  for (const char* name : {"e.ply", "e.stl", "e.obj"}) {
    write_text(path(name), "");
    expect_io_error([&] { (void)read_mesh(path(name)); }, path(name), {"empty"});
  }
  write_text(path("e.pcd"), "");
  expect_io_error([&] { (void)read_cloud(path("e.pcd")); }, path("e.pcd"), {"empty"});
  // Valid structure but no content.
  write_text(path("nv.ply"), "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n"
                             "element face 0\nproperty list uchar int vertex_indices\nend_header\n");
  expect_io_error([&] { (void)read_mesh(path("nv.ply")); }, path("nv.ply"), {"no data", "no vertices"});
  write_text(path("nf.ply"), "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
                             "end_header\n1 2 3\n");
  expect_io_error([&] { (void)read_mesh(path("nf.ply")); }, path("nf.ply"), {"no data", "no faces"});
  EXPECT_EQ(read_cloud(path("nf.ply")).size(), 1u);  // but it is a valid cloud
  write_text(path("z.stl"), std::string(80, ' ') + std::string(4, '\0'));
  expect_io_error([&] { (void)read_mesh(path("z.stl")); }, path("z.stl"), {"no data", "0 triangles"});
  write_text(path("z2.stl"), "solid empty\nendsolid empty\n");
  expect_io_error([&] { (void)read_mesh(path("z2.stl")); }, path("z2.stl"), {"no data"});
  write_text(path("nf.obj"), "v 0 0 0\nv 1 0 0\n");
  expect_io_error([&] { (void)read_mesh(path("nf.obj")); }, path("nf.obj"), {"no data", "no faces"});
  write_text(path("comments.obj"), "# only a comment\n\n");
  expect_io_error([&] { (void)read_mesh(path("comments.obj")); }, path("comments.obj"), {"no data", "no vertices"});
  write_text(path("z.pcd"), "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA ascii\n");
  expect_io_error([&] { (void)read_cloud(path("z.pcd")); }, path("z.pcd"), {"no data", "no points"});
}

TEST_F(Io, MalformedHeaders) {
  struct Case {
    const char* name;
    std::string content;
    const char* frag;
  };
  const std::string v3 = "element vertex 1\nproperty float x\nproperty float y\nproperty float z\n";
  const std::vector<Case> cases = {
      {"magic.ply", "plx\nformat ascii 1.0\nend_header\n", "not a PLY file"},
      {"fmt.ply", "ply\nformat binary_middle_endian 1.0\n" + v3 + "end_header\n", "unsupported format"},
      {"ver.ply", "ply\nformat ascii 2.0\n" + v3 + "end_header\n", "unsupported version"},
      {"noend.ply", "ply\nformat ascii 1.0\n" + v3, "missing 'end_header'"},
      {"nofmt.ply", "ply\n" + v3 + "end_header\n1 2 3\n", "missing 'format'"},
      {"type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n", "unknown property type"},
      {"kw.ply", "ply\nformat ascii 1.0\nbogus line\n" + v3 + "end_header\n", "unknown keyword"},
      {"cnt.ply", "ply\nformat ascii 1.0\nelement vertex -4\nend_header\n", "bad PLY header"},
      {"noxyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nend_header\n1 2\n", "lacks x, y or z"},
      {"nov.ply", "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n", "no 'vertex' element"},
      {"noidx.ply", "ply\nformat ascii 1.0\n" + v3 + "element face 1\nproperty list uchar int corners\nend_header\n0 0 0\n3 0 0 0\n", "no 'vertex_indices'"},
      {"floatlist.ply", "ply\nformat ascii 1.0\n" + v3 + "element face 1\nproperty list float int vertex_indices\nend_header\n0 0 0\n3 0 0 0\n", "list count type"},
      {"bad.stl", "this is not an stl file, just some text that is long enough to not be too short for binary. yes.", "binary STL header declares"},
      {"short.stl", "abc", "too short"},
  };
  for (const Case& c : cases) {
    write_text(path(c.name), c.content);
    expect_io_error([&] { (void)read_mesh(path(c.name)); }, path(c.name), {c.frag});
  }
  const std::vector<Case> pcd = {
      {"nodata.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\n", "missing DATA"},
      {"comp.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA binary_compressed\n", "unsupported PCD data encoding"},
      {"mism.pcd", "FIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n", "SIZE 2"},
      {"noxyz.pcd", "FIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2\n", "x, y, z"},
      {"type.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F Q\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n", "unknown TYPE"},
      {"size.pcd", "FIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n", "unsupported SIZE"},
      {"wh.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n1 2 3\n1 2 3\n1 2 3\n", "count mismatch"},
      {"kw.pcd", "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIBBLE 2\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 2 3\n", "unknown keyword"},
  };
  for (const Case& c : pcd) {
    write_text(path(c.name), c.content);
    expect_io_error([&] { (void)read_cloud(path(c.name)); }, path(c.name), {c.frag});
  }
}

TEST_F(Io, TruncatedBinaryAndAscii) {
  const TriangleMesh m = test_mesh();
  const PointCloud c = test_cloud(200, true);
  // Binary: cut in the vertex block, in the face block and one byte short.
  for (const char* name : {"t.ply", "t.stl"}) {
    write_mesh(path(name), m, Encoding::Binary);
    const std::string full = slurp(path(name));
    for (const std::size_t keep : {full.size() / 3, full.size() - 20, full.size() - 1}) {
      write_text(path(name), full.substr(0, keep));
      expect_io_error([&] { (void)read_mesh(path(name)); }, path(name), {"truncated"});
    }
  }
  write_cloud(path("t.pcd"), c, Encoding::Binary);
  const std::string pcd = slurp(path("t.pcd"));
  write_text(path("t.pcd"), pcd.substr(0, pcd.size() - 5));
  expect_io_error([&] { (void)read_cloud(path("t.pcd")); }, path("t.pcd"), {"truncated"});
  // ASCII: cut at the end of a line in the middle of the data.
  for (const char* name : {"ta.ply", "ta.stl"}) {
    write_mesh(path(name), m, Encoding::Ascii);
    const std::string full = slurp(path(name));
    const std::size_t cut = full.rfind('\n', full.size() / 2) + 1;
    write_text(path(name), full.substr(0, cut));
    expect_io_error([&] { (void)read_mesh(path(name)); }, path(name), {"truncated"});
    write_text(path(name), full.substr(0, cut + 3));  // mid-token
    expect_io_error([&] { (void)read_mesh(path(name)); }, path(name), {});
  }
  write_cloud(path("ta.pcd"), c, Encoding::Ascii);
  const std::string apcd = slurp(path("ta.pcd"));
  write_text(path("ta.pcd"), apcd.substr(0, apcd.rfind('\n', apcd.size() / 2) + 1));
  expect_io_error([&] { (void)read_cloud(path("ta.pcd")); }, path("ta.pcd"), {"truncated"});
  // Absurd header counts are caught before allocating.
  write_text(path("huge.ply"), "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000000000000\nproperty double x\n"
                               "property double y\nproperty double z\nend_header\n0123456789");
  expect_io_error([&] { (void)read_mesh(path("huge.ply")); }, path("huge.ply"), {"truncated", "4000000000000000000"});
  write_text(path("huge_a.ply"), "ply\nformat ascii 1.0\nelement vertex 1\nproperty double x\nproperty double y\nproperty double z\n"
                                 "element face 1\nproperty list uint int vertex_indices\nend_header\n1 2 3\n4000000000 1 2 3\n");
  expect_io_error([&] { (void)read_mesh(path("huge_a.ply")); }, path("huge_a.ply"), {"truncated", "list"});
  std::string hs(80, ' ');
  put_le(hs, static_cast<std::uint32_t>(0xFFFFFFFFu));
  hs += std::string(100, '\0');
  write_text(path("huge.stl"), hs);
  expect_io_error([&] { (void)read_mesh(path("huge.stl")); }, path("huge.stl"), {"truncated", "4294967295"});
  write_text(path("huge.pcd"), "FIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nWIDTH 100000000000\nHEIGHT 1\nPOINTS 100000000000\nDATA binary\nxyz");
  expect_io_error([&] { (void)read_cloud(path("huge.pcd")); }, path("huge.pcd"), {"truncated", "100000000000"});
  // ASCII STL without endsolid.
  write_text(path("noend.stl"), "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\n");
  expect_io_error([&] { (void)read_mesh(path("noend.stl")); }, path("noend.stl"), {"truncated", "endsolid"});
}

TEST_F(Io, CountMismatchAndTrailingData) {
  write_text(path("extra.ply"), "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 2\n");
  expect_io_error([&] { (void)read_mesh(path("extra.ply")); }, path("extra.ply"), {"count mismatch"});
  const TriangleMesh m = test_mesh(0);
  write_mesh(path("extra_b.ply"), m);
  write_text(path("extra_b.ply"), slurp(path("extra_b.ply")) + "xx");
  expect_io_error([&] { (void)read_mesh(path("extra_b.ply")); }, path("extra_b.ply"), {"count mismatch"});
  write_mesh(path("extra.stl"), m);
  write_text(path("extra.stl"), slurp(path("extra.stl")) + "x");
  expect_io_error([&] { (void)read_mesh(path("extra.stl")); }, path("extra.stl"), {"count mismatch"});
  write_text(path("extra.pcd"), "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n7 8 9\n");
  expect_io_error([&] { (void)read_cloud(path("extra.pcd")); }, path("extra.pcd"), {"count mismatch"});
}

TEST_F(Io, IndexOutOfRange) {
  const std::string hdr = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  write_text(path("oor.ply"), hdr + "3 0 1 3\n");
  expect_io_error([&] { (void)read_mesh(path("oor.ply")); }, path("oor.ply"), {"index out of range", "face 0"});
  write_text(path("neg.ply"), hdr + "3 0 -1 2\n");
  expect_io_error([&] { (void)read_mesh(path("neg.ply")); }, path("neg.ply"), {"index out of range"});
  write_text(path("frac.ply"), hdr + "3 0 1.5 2\n");
  expect_io_error([&] { (void)read_mesh(path("frac.ply")); }, path("frac.ply"), {"index out of range"});
  write_text(path("two.ply"), hdr + "2 0 1\n");
  expect_io_error([&] { (void)read_mesh(path("two.ply")); }, path("two.ply"), {"at least 3"});
  // Binary index out of range.
  TriangleMesh m = test_mesh(0);
  write_mesh(path("oor_b.ply"), m);
  std::string b = slurp(path("oor_b.ply"));
  const std::int32_t big = 1000;
  std::memcpy(&b[b.size() - 4], &big, 4);
  write_text(path("oor_b.ply"), b);
  expect_io_error([&] { (void)read_mesh(path("oor_b.ply")); }, path("oor_b.ply"), {"index out of range", "1000"});
  const std::string v3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  write_text(path("oor.obj"), v3 + "f 1 2 4\n");
  expect_io_error([&] { (void)read_mesh(path("oor.obj")); }, path("oor.obj"), {"index out of range", "line 4"});
  write_text(path("neg.obj"), v3 + "f -1 -2 -4\n");
  expect_io_error([&] { (void)read_mesh(path("neg.obj")); }, path("neg.obj"), {"index out of range"});
  write_text(path("zero.obj"), v3 + "f 0 1 2\n");
  expect_io_error([&] { (void)read_mesh(path("zero.obj")); }, path("zero.obj"), {"bad vertex index"});
  write_text(path("vn.obj"), v3 + "vn 0 0 1\nf 1//1 2//2 3//1\n");
  expect_io_error([&] { (void)read_mesh(path("vn.obj")); }, path("vn.obj"), {"index out of range", "normal"});
  write_text(path("vt.obj"), v3 + "f 1/1 2/1 3/1\n");
  expect_io_error([&] { (void)read_mesh(path("vt.obj")); }, path("vt.obj"), {"index out of range", "texture"});
  write_text(path("two.obj"), v3 + "f 1 2\n");
  expect_io_error([&] { (void)read_mesh(path("two.obj")); }, path("two.obj"), {"at least 3"});
  write_text(path("num.obj"), "v 0 0 zero\n");
  expect_io_error([&] { (void)read_mesh(path("num.obj")); }, path("num.obj"), {"bad number", "line 1"});
  // Writers refuse meshes the readers would reject.
  m.triangles[0][1] = 99;
  expect_io_error([&] { write_mesh(path("w.ply"), m); }, path("w.ply"), {"cannot write", "out of range"});
}

TEST_F(Io, NanAndInfRejected) {
  const std::string hdr = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                          "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  write_text(path("nan.ply"), hdr + "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n");
  expect_io_error([&] { (void)read_mesh(path("nan.ply")); }, path("nan.ply"), {"vertex 1", "non-finite"});
  write_text(path("inf.ply"), hdr + "0 0 0\n1 0 0\n0 1 -inf\n3 0 1 2\n");
  expect_io_error([&] { (void)read_mesh(path("inf.ply")); }, path("inf.ply"), {"vertex 2", "non-finite"});
  write_text(path("ovf.ply"), hdr + "0 0 0\n1 0 0\n0 1 1e999\n3 0 1 2\n");
  expect_io_error([&] { (void)read_mesh(path("ovf.ply")); }, path("ovf.ply"), {"non-finite"});
  // Binary PLY with a NaN coordinate.
  TriangleMesh m = test_mesh(0);
  write_mesh(path("nan_b.ply"), m);
  std::string b = slurp(path("nan_b.ply"));
  const double q = std::numeric_limits<double>::quiet_NaN();
  std::memcpy(&b[b.find("end_header\n") + 11 + 8], &q, 8);
  write_text(path("nan_b.ply"), b);
  expect_io_error([&] { (void)read_mesh(path("nan_b.ply")); }, path("nan_b.ply"), {"vertex 0", "non-finite"});
  // Binary STL with NaN.
  write_mesh(path("nan.stl"), m);
  std::string s = slurp(path("nan.stl"));
  const float qf = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(&s[84 + 50 * 2 + 12 + 4], &qf, 4);
  write_text(path("nan.stl"), s);
  expect_io_error([&] { (void)read_mesh(path("nan.stl")); }, path("nan.stl"), {"triangle 2", "non-finite"});
  write_text(path("nan_a.stl"), "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex NaN 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n");
  expect_io_error([&] { (void)read_mesh(path("nan_a.stl")); }, path("nan_a.stl"), {"non-finite"});
  write_text(path("nan.obj"), "v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n");
  expect_io_error([&] { (void)read_mesh(path("nan.obj")); }, path("nan.obj"), {"vertex 1", "non-finite", "line 2"});
  write_text(path("nan.pcd"), "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA ascii\n1 2 3\nnan nan nan\n");
  expect_io_error([&] { (void)read_cloud(path("nan.pcd")); }, path("nan.pcd"), {"point 1", "non-finite"});
  PointCloud c = test_cloud(10, true);
  write_cloud(path("nan_b.pcd"), c);
  std::string pc = slurp(path("nan_b.pcd"));
  std::memcpy(&pc[pc.size() - 8], &q, 8);  // last normal component
  write_text(path("nan_b.pcd"), pc);
  expect_io_error([&] { (void)read_cloud(path("nan_b.pcd")); }, path("nan_b.pcd"), {"point 9", "normal"});
  write_text(path("bad.pcd"), "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n1 two 3\n");
  expect_io_error([&] { (void)read_cloud(path("bad.pcd")); }, path("bad.pcd"), {"bad value 'two'", "line 7"});
  c.points[4].y() = q;
  expect_io_error([&] { write_cloud(path("w.pcd"), c); }, path("w.pcd"), {"cannot write", "not finite"});
}

TEST_F(Io, FuzzedFilesNeverCrash) {
  // Every truncation point of small files, and random byte corruptions of each format: the reader
  // either returns a mesh that passes the basic index check or throws IoError naming the file.
  const TriangleMesh m = test_mesh(0);
  const PointCloud c = test_cloud(6, true);
  std::vector<std::pair<std::string, bool>> files;  // (path, is_mesh)
  for (const Encoding enc : {Encoding::Binary, Encoding::Ascii}) {
    const std::string tag = enc == Encoding::Binary ? "b" : "a";
    for (const char* ext : {".ply", ".stl"}) {
      write_mesh(path("f" + tag + ext), m, enc);
      files.emplace_back(path("f" + tag + ext), true);
    }
    for (const char* ext : {".ply", ".pcd"}) {
      write_cloud(path("c" + tag + ext), c, enc);
      files.emplace_back(path("c" + tag + ext), false);
    }
  }
  write_mesh(path("f.obj"), m);
  files.emplace_back(path("f.obj"), true);
  Rng rng(derive_seed(77, 0));
  std::size_t ok = 0, rejected = 0;
  for (const auto& [file, is_mesh] : files) {
    const std::string full = slurp(file);
    const std::string fuzz = file + ".fuzz" + fs::path(file).extension().string();
    const bool want_mesh = is_mesh;  // a copy: clang 14 cannot capture a structured binding
    auto attempt = [&](const std::string& content) {
      write_text(fuzz, content);
      try {
        if (want_mesh) {
          const TriangleMesh r = read_mesh(fuzz);
          for (const Tri& t : r.triangles)
            for (int k = 0; k < 3; ++k) ASSERT_TRUE(t[k] >= 0 && t[k] < static_cast<int>(r.num_vertices()));
          ASSERT_TRUE(all_finite(r.vertices));
        } else {
          ASSERT_TRUE(all_finite(read_cloud(fuzz).points));
        }
        ++ok;
      } catch (const IoError& e) {
        ASSERT_NE(std::string(e.what()).find(fuzz), std::string::npos);
        ++rejected;
      }
    };
    for (std::size_t keep = 0; keep < full.size(); keep += 1 + full.size() / 150) attempt(full.substr(0, keep));
    std::uniform_int_distribution<std::size_t> pos(0, full.size() - 1);
    for (int k = 0; k < 100; ++k) {
      std::string s = full;
      for (int j = 0; j < 3; ++j) s[pos(rng)] = static_cast<char>(rng() & 0xFF);
      attempt(s);
    }
  }
  EXPECT_GT(rejected, 1000u);
  EXPECT_GT(ok, 0u);
}

// ---------------------------------------------------------------- the real CT aorta
TEST_F(Io, PcdHeaderCannotMakeTheReaderAllocate) {
  // 400 fields with COUNT 2^20 and no points: 3.3 GB of record buffer before; now refused first.
  std::string fields = "x y z", sizes = "4 4 4", types = "F F F", counts = "1 1 1";
  for (int i = 0; i < 400; ++i) {
    fields += " f" + std::to_string(i);
    sizes += " 8";
    types += " F";
    counts += " 1048576";
  }
  const std::string header = "VERSION 0.7\nFIELDS " + fields + "\nSIZE " + sizes + "\nTYPE " + types + "\nCOUNT " + counts +
                             "\nWIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA binary\n";
  try {
    (void)parse_cloud(header, "pcd", LengthUnit::Metre, "huge.pcd");
    FAIL() << "accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("no points"), std::string::npos) << e.what();
  }
  std::string one = header;
  one.replace(one.find("WIDTH 0"), 7, "WIDTH 1");
  one.replace(one.find("POINTS 0"), 8, "POINTS 1");
  try {
    (void)parse_cloud(one + std::string(100, 'x'), "pcd", LengthUnit::Metre, "huge1.pcd");
    FAIL() << "accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
}

TEST_F(Io, SpecialFilesAreRefusedBeforeTheyAreOpened) {
  auto error_of = [](const std::string& p) {
    try {
      (void)read_mesh(p);
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  fs::create_directories(path("adir.ply"));
  EXPECT_NE(error_of(path("adir.ply")).find("is a directory"), std::string::npos);
  ASSERT_EQ(::mkfifo(path("fifo.ply").c_str(), 0600), 0);
  EXPECT_NE(error_of(path("fifo.ply")).find("is a FIFO"), std::string::npos);  // and it did not hang
  fs::create_symlink("/dev/urandom", path("random.stl"));
  EXPECT_NE(error_of(path("random.stl")).find("is a character device"), std::string::npos);
  EXPECT_THROW((void)read_file_bytes(path("fifo.ply")), IoError);
}

TEST_F(Io, AtomicWriteReplacesWholeOrNotAtAll) {
  const std::string p = path("out.txt");
  write_file_atomic(p, "first");
  write_file_atomic(p, "second, longer");
  EXPECT_EQ(read_file_bytes(p), "second, longer");
  // A write that cannot happen (its directory is missing) throws, names the path, leaves nothing.
  try {
    write_file_atomic(path("missing/out.txt"), "x");
    FAIL() << "accepted";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("missing/out.txt"), std::string::npos);
  }
  for (const auto& entry : fs::directory_iterator(dir_))
    EXPECT_EQ(entry.path().filename().string().find(".out.txt.tmp-"), std::string::npos) << entry.path();
  // (Full disks and file-size limits: tests/cli/full_disk.cmake.)
}

TEST(IoSharedData, AortaCtStl) {
  const std::string p = std::string(FRDAC_SHARED_DATA_DIR) + "/aorta-ct.stl";
  if (!fs::exists(p)) GTEST_SKIP() << "shared data not available: " << p << " is absent (only in the development setup)";
  const TriangleMesh mm = read_mesh(p, LengthUnit::Millimetre);
  EXPECT_EQ(mm.num_triangles(), 32466u);
  EXPECT_EQ(mm.num_vertices(), 16273u);
  const Vec3 ext = bounding_box(mm.vertices).extent();
  EXPECT_NEAR(ext.x(), 0.070, 0.0015) << ext.transpose();
  EXPECT_NEAR(ext.y(), 0.107, 0.0015) << ext.transpose();
  EXPECT_NEAR(ext.z(), 0.445, 0.0015) << ext.transpose();
  const TriangleMesh raw = read_mesh(p);  // metres requested: values are the file's millimetres
  EXPECT_NEAR(bounding_box(raw.vertices).extent().z(), 1000.0 * ext.z(), 1e-6);
}

}  // namespace
}  // namespace frdac
