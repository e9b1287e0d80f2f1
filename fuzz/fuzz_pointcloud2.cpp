// libFuzzer harness: the ROS sensor_msgs/PointCloud2 parser (frdac::ros1::parse_point_cloud2).
// The message is built from the fuzz bytes (all integers little endian):
//   u32 height, u32 width, u32 point_step, u32 row_step,
//   u8 flags (bit 0 is_bigendian, bit 1 is_dense, bits 2-3 min_points 0..3),
//   u32 stamp.sec, u32 stamp.nsec, u8 field count (mod 9), then per field
//   u8 name length (mod 16), the name, u32 offset, u8 datatype, u32 count;
//   every remaining byte is `data`.
// Inputs too short for the header are skipped. The parser never throws; its status is the
// expected outcome. Invariants: on success the points are finite, kept + non_finite == total and
// kept >= min_points; on failure `out` is empty and the reason is given; a parsed, non-empty
// FLOAT32 cloud survives to_point_cloud2 -> parse_point_cloud2 unchanged.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>

#include "frdac/ros/cloud.hpp"
#include "fuzz_common.hpp"

namespace {

/// Little-endian reader over the fuzz bytes; false once the bytes run out.
struct Bytes {
  const std::uint8_t* p;
  std::size_t left;
  bool u8(std::uint8_t& v) {
    if (left < 1) return false;
    v = *p++;
    --left;
    return true;
  }
  bool u32(std::uint32_t& v) {
    if (left < 4) return false;
    v = static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 | static_cast<std::uint32_t>(p[2]) << 16 |
        static_cast<std::uint32_t>(p[3]) << 24;
    p += 4;
    left -= 4;
    return true;
  }
};

/// Datatype of the first field called `name` (as the parser finds it), or 0 when absent.
std::uint8_t datatype_of(const sensor_msgs::PointCloud2& msg, const char* name) {
  const auto it = std::find_if(msg.fields.begin(), msg.fields.end(), [&](const sensor_msgs::PointField& f) { return f.name == name; });
  return it == msg.fields.end() ? 0 : it->datatype;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in{data, size};
  sensor_msgs::PointCloud2 msg;
  std::uint8_t flags = 0, nfields = 0;
  std::uint32_t sec = 0, nsec = 0;
  if (!in.u32(msg.height) || !in.u32(msg.width) || !in.u32(msg.point_step) || !in.u32(msg.row_step) || !in.u8(flags) ||
      !in.u32(sec) || !in.u32(nsec) || !in.u8(nfields))
    return 0;
  msg.is_bigendian = flags & 1u;
  msg.is_dense = (flags >> 1) & 1u;
  const std::size_t min_points = (flags >> 2) & 3u;
  msg.header.stamp.sec = sec;
  msg.header.stamp.nsec = nsec;
  msg.header.frame_id = "camera";
  for (int f = 0; f < nfields % 9; ++f) {
    sensor_msgs::PointField field;
    std::uint8_t len = 0;
    if (!in.u8(len)) return 0;
    len %= 16;
    if (in.left < len) return 0;
    field.name.assign(reinterpret_cast<const char*>(in.p), len);
    in.p += len;
    in.left -= len;
    if (!in.u32(field.offset) || !in.u8(field.datatype) || !in.u32(field.count)) return 0;
    msg.fields.push_back(field);
  }
  msg.data.assign(in.p, in.p + in.left);

  frdac::PointCloud out;
  out.points.emplace_back(1.0, 2.0, 3.0);  // the parser must clear what was there
  const frdac::ros1::CloudParseResult r = frdac::ros1::parse_point_cloud2(msg, out, min_points);
  FRDAC_FUZZ_CHECK(frdac::ros1::to_string(r.status) != nullptr);
  FRDAC_FUZZ_CHECK(r.total == static_cast<std::size_t>(msg.width) * msg.height);
  if (!r.ok()) {
    FRDAC_FUZZ_CHECK(out.points.empty() && r.kept == 0 && !r.reason.empty());
    return 0;
  }
  FRDAC_FUZZ_CHECK(r.reason.empty());
  FRDAC_FUZZ_CHECK(r.kept == out.points.size() && r.kept >= min_points && r.kept + r.non_finite == r.total);
  for (const frdac::Vec3& p : out.points) FRDAC_FUZZ_CHECK(p.allFinite());
  FRDAC_FUZZ_CHECK(out.normals.empty());

  constexpr std::uint8_t kF32 = sensor_msgs::PointField::FLOAT32;
  if (!out.points.empty() && datatype_of(msg, "x") == kF32 && datatype_of(msg, "y") == kF32 && datatype_of(msg, "z") == kF32) {
    sensor_msgs::PointCloud2 again;
    frdac::ros1::to_point_cloud2(out, again);
    frdac::PointCloud back;
    const frdac::ros1::CloudParseResult r2 = frdac::ros1::parse_point_cloud2(again, back, min_points);
    FRDAC_FUZZ_CHECK(r2.ok() && back.points == out.points);
  }
  return 0;
}
