#pragma once
/// @file cloud.hpp
/// sensor_msgs/PointCloud2 <-> frdac::PointCloud, validated at the boundary.
///
/// Parsing contract (`parse_point_cloud2`):
///  - x, y, z are found by name (any order, any offset, padding and extra fields such as a packed
///    `rgb` are skipped); each must be FLOAT32 or FLOAT64 with count >= 1.
///  - `point_step` and `row_step` are honoured: point (r, c) starts at r * row_step + c * point_step.
///    Organized (height > 1) and unorganized (height == 1) clouds are both accepted.
///  - `is_bigendian` is honoured (bytes are swapped when it differs from the host's).
///  - Points with any non-finite coordinate are dropped (counted); `is_dense` is not trusted.
///  - A malformed message (missing field, bad datatype, field outside point_step, row_step too
///    small, data shorter than height * row_step) gives a status and a one-line reason, and `out`
///    is left empty. Nothing throws.
///  - Units are taken as metres (REP 103); the frame is the message's (the camera optical frame).

#include <cstddef>
#include <string>

#include <sensor_msgs/PointCloud2.h>

#include "frdac/core/types.hpp"

namespace frdac::ros1 {

struct CloudParseResult {
  enum class Status { Ok, Empty, MissingField, BadDatatype, BadLayout, TooFewPoints };
  Status status = Status::Empty;
  std::string reason;             ///< empty when Ok
  std::size_t total = 0;          ///< width * height
  std::size_t kept = 0;           ///< finite points written to `out`
  std::size_t non_finite = 0;     ///< dropped points
  [[nodiscard]] bool ok() const { return status == Status::Ok; }
};
[[nodiscard]] const char* to_string(CloudParseResult::Status s);

/// Parses `msg` into `out` (camera frame, metres; `out.stamp` = header stamp in ROS seconds).
/// Needs at least `min_points` finite points (else TooFewPoints). Reuses `out`'s storage.
CloudParseResult parse_point_cloud2(const sensor_msgs::PointCloud2& msg, PointCloud& out,
                                    std::size_t min_points = 3);

/// An unorganized FLOAT32 x, y, z cloud (point_step 16: x, y, z and 4 bytes of padding, as many
/// drivers emit), little-endian, is_dense true. The header is left to the caller.
void to_point_cloud2(const PointCloud& cloud, sensor_msgs::PointCloud2& msg);

}  // namespace frdac::ros1
