#include "frdac/core/io.hpp"
#include "frdac/core/io_detail.hpp"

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
using namespace io_detail;  // the helpers and the format readers / writers (io_detail.hpp)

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

std::uint64_t ply_face_count(const std::string& data, const std::string& name) {
  return io_detail::ply_face_count(name, data);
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
