#pragma once
/// @file units.hpp
/// Named unit conversions used at the edges of the control stage. The paper (Sec. III-F) quotes the
/// controller parameters in N/mm, N s/mm and degrees; everything inside frdac is SI (m, s, N, rad).
/// Each conversion is exact up to one floating-point rounding and has an inverse (test C15,
/// docs/control.md "Tests").

#include <numbers>

namespace frdac::control::units {

[[nodiscard]] constexpr double mm_to_m(double mm) { return mm * 1e-3; }
[[nodiscard]] constexpr double m_to_mm(double m) { return m * 1e3; }
/// Stiffness: N/mm -> N/m (0.7 N/mm = 700 N/m).
[[nodiscard]] constexpr double n_per_mm_to_n_per_m(double k) { return k * 1e3; }
[[nodiscard]] constexpr double n_per_m_to_n_per_mm(double k) { return k * 1e-3; }
/// Viscous coefficient: N s/mm -> N s/m (0.01 N s/mm = 10 N s/m).
[[nodiscard]] constexpr double ns_per_mm_to_ns_per_m(double b) { return b * 1e3; }
[[nodiscard]] constexpr double ns_per_m_to_ns_per_mm(double b) { return b * 1e-3; }
[[nodiscard]] constexpr double deg_to_rad(double deg) { return deg * (std::numbers::pi / 180.0); }
[[nodiscard]] constexpr double rad_to_deg(double rad) { return rad * (180.0 / std::numbers::pi); }

}  // namespace frdac::control::units
