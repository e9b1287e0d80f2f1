#include "frdac/ros/cloud.hpp"

#include <algorithm>
#include <array>
#include <utility>
#include <cmath>
#include <cstring>

#include <fmt/format.h>

namespace frdac::ros1 {

namespace {
constexpr bool kHostBigEndian = __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__;  // C++17 (no <bit>)
}  // namespace

const char* to_string(CloudParseResult::Status s) {
  switch (s) {
    case CloudParseResult::Status::Ok: return "ok";
    case CloudParseResult::Status::Empty: return "empty";
    case CloudParseResult::Status::MissingField: return "missing_field";
    case CloudParseResult::Status::BadDatatype: return "bad_datatype";
    case CloudParseResult::Status::BadLayout: return "bad_layout";
    case CloudParseResult::Status::TooFewPoints: return "too_few_points";
  }
  return "unknown";
}

namespace {

struct Field {
  std::size_t offset = 0;
  std::size_t size = 0;  // 4 (float32) or 8 (float64)
};

// Reads one coordinate with memcpy (no aliasing or alignment assumptions), swapping if needed.
inline double read_coordinate(const std::uint8_t* p, const Field& f, bool swap) {
  if (f.size == 4) {
    std::uint8_t b[4];
    std::memcpy(b, p + f.offset, 4);
    if (swap) {
      std::swap(b[0], b[3]);
      std::swap(b[1], b[2]);
    }
    float v;
    std::memcpy(&v, b, 4);
    return static_cast<double>(v);
  }
  std::uint8_t b[8];
  std::memcpy(b, p + f.offset, 8);
  if (swap)
    for (int i = 0; i < 4; ++i) std::swap(b[i], b[7 - i]);
  double v;
  std::memcpy(&v, b, 8);
  return v;
}

}  // namespace

CloudParseResult parse_point_cloud2(const sensor_msgs::PointCloud2& msg, PointCloud& out, std::size_t min_points) {
  CloudParseResult r;
  out.points.clear();
  out.normals.clear();
  out.stamp = msg.header.stamp.toSec();
  auto fail = [&](CloudParseResult::Status s, std::string reason) {
    r.status = s;
    r.reason = std::move(reason);
    out.points.clear();
    r.kept = 0;
    return r;
  };
  r.total = static_cast<std::size_t>(msg.width) * static_cast<std::size_t>(msg.height);
  if (r.total == 0) return fail(CloudParseResult::Status::Empty, "cloud has width * height = 0");

  std::array<Field, 3> xyz{};
  const char* names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    const auto it = std::find_if(msg.fields.begin(), msg.fields.end(), [&](const sensor_msgs::PointField& f) { return f.name == names[a]; });
    if (it == msg.fields.end()) return fail(CloudParseResult::Status::MissingField, fmt::format("no field named '{}'", names[a]));
    if (it->datatype == sensor_msgs::PointField::FLOAT32) xyz[a].size = 4;
    else if (it->datatype == sensor_msgs::PointField::FLOAT64) xyz[a].size = 8;
    else return fail(CloudParseResult::Status::BadDatatype,
                     fmt::format("field '{}' has datatype {} (only FLOAT32 = 7 and FLOAT64 = 8 are supported)", names[a], it->datatype));
    if (it->count < 1) return fail(CloudParseResult::Status::BadDatatype, fmt::format("field '{}' has count 0", names[a]));
    xyz[a].offset = it->offset;
    if (xyz[a].offset + xyz[a].size > msg.point_step)
      return fail(CloudParseResult::Status::BadLayout,
                  fmt::format("field '{}' (offset {}, {} bytes) does not fit in point_step {}", names[a], it->offset, xyz[a].size, msg.point_step));
  }
  const std::size_t point_step = msg.point_step, row_step = msg.row_step;
  if (row_step < static_cast<std::size_t>(msg.width) * point_step)
    return fail(CloudParseResult::Status::BadLayout,
                fmt::format("row_step {} is smaller than width {} * point_step {}", row_step, msg.width, point_step));
  // The last row needs only width * point_step bytes; require that much (some drivers trim padding).
  const std::size_t needed = (static_cast<std::size_t>(msg.height) - 1) * row_step + static_cast<std::size_t>(msg.width) * point_step;
  if (msg.data.size() < needed)
    return fail(CloudParseResult::Status::BadLayout,
                fmt::format("data has {} bytes, height {} * row_step {} needs {}", msg.data.size(), msg.height, row_step, needed));

  const bool host_big = kHostBigEndian;
  const bool swap = static_cast<bool>(msg.is_bigendian) != host_big;
  out.points.reserve(r.total);
  const std::uint8_t* base = msg.data.data();
  for (std::size_t row = 0; row < msg.height; ++row) {
    const std::uint8_t* rp = base + row * row_step;
    for (std::size_t col = 0; col < msg.width; ++col) {
      const std::uint8_t* p = rp + col * point_step;
      const Vec3 v(read_coordinate(p, xyz[0], swap), read_coordinate(p, xyz[1], swap), read_coordinate(p, xyz[2], swap));
      if (!v.allFinite()) {
        ++r.non_finite;
        continue;
      }
      out.points.push_back(v);
    }
  }
  r.kept = out.points.size();
  if (r.kept < min_points)
    return fail(CloudParseResult::Status::TooFewPoints,
                fmt::format("{} finite points of {} (need {}; {} non-finite dropped)", r.kept, r.total, min_points, r.non_finite));
  r.status = CloudParseResult::Status::Ok;
  return r;
}

void to_point_cloud2(const PointCloud& cloud, sensor_msgs::PointCloud2& msg) {
  msg.height = 1;
  msg.width = static_cast<std::uint32_t>(cloud.size());
  msg.fields.resize(3);
  const char* names[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    msg.fields[a].name = names[a];
    msg.fields[a].offset = static_cast<std::uint32_t>(4 * a);
    msg.fields[a].datatype = sensor_msgs::PointField::FLOAT32;
    msg.fields[a].count = 1;
  }
  msg.is_bigendian = kHostBigEndian;
  msg.point_step = 16;
  msg.row_step = msg.point_step * msg.width;
  msg.is_dense = true;
  msg.data.assign(static_cast<std::size_t>(msg.row_step), 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float v[3] = {static_cast<float>(cloud.points[i].x()), static_cast<float>(cloud.points[i].y()),
                        static_cast<float>(cloud.points[i].z())};
    std::memcpy(msg.data.data() + i * 16, v, sizeof v);
  }
}

}  // namespace frdac::ros1
