#pragma once
/// @file method.hpp
/// The two compared FRDAC methods (paper Sec. III-D2: Exp_ours and Exp_Rydén) and their names in
/// files and on the command line.

#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace frdac::pipeline {

enum class Method : std::uint8_t {
  Ours,   ///< mesh FRDAC: registration (FPFH + TEASER-style robust solver) + DIBS proximity
  Ryden,  ///< Rydén & Chizeck proxy on the downsampled point cloud
};
inline constexpr std::array<Method, 2> kAllMethods{Method::Ours, Method::Ryden};

/// "ours" / "ryden".
[[nodiscard]] constexpr std::string_view method_name(Method m) { return m == Method::Ours ? "ours" : "ryden"; }

/// Parses "ours" / "ryden"; nullopt otherwise.
[[nodiscard]] constexpr std::optional<Method> parse_method(std::string_view name) {
  if (name == "ours") return Method::Ours;
  if (name == "ryden") return Method::Ryden;
  return std::nullopt;
}

}  // namespace frdac::pipeline
