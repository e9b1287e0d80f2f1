#pragma once
/// @file regions.hpp
/// Anatomical region labels of the aorta phantom (one per vertex, `TriangleMesh::labels`).

#include <array>
#include <cstdint>
#include <string_view>

namespace frdac::phantom {

/// Region of a vertex (docs/phantom.md, step 1 of the generation). The numeric values are stored in files.
enum class Region : std::uint8_t {
  AA = 0,       ///< ascending aorta (incl. root)
  ARCH = 1,     ///< aortic arch
  BCA = 2,      ///< brachiocephalic trunk
  LCCA = 3,     ///< left common carotid
  LSA = 4,      ///< left subclavian
  DTA = 5,      ///< descending thoracic aorta
  ABD = 6,      ///< abdominal aorta
  CELIAC = 7,   ///< celiac trunk
  SMA = 8,      ///< superior mesenteric artery
  RENAL_L = 9,  ///< left renal artery
  RENAL_R = 10, ///< right renal artery
  UNKNOWN = 255 ///< a loaded mesh without labels
};

inline constexpr std::array<std::string_view, 11> kRegionNames{
    "AA", "ARCH", "BCA", "LCCA", "LSA", "DTA", "ABD", "CELIAC", "SMA", "RENAL_L", "RENAL_R"};

[[nodiscard]] constexpr std::string_view region_name(Region r) {
  const auto i = static_cast<std::size_t>(r);
  return i < kRegionNames.size() ? kRegionNames[i] : std::string_view("UNKNOWN");
}

}  // namespace frdac::phantom
