#pragma once
/// @file config_fields.hpp
/// The vocabulary of a config struct's field list, so that each parameter is declared once, in its
/// stage's own struct.
///
/// A stage's config struct `C` lists its parameters with a free function next to it:
///
///     template <class Config, class Visitor>
///       requires std::is_same_v<std::remove_const_t<Config>, C>
///     void visit_fields(Config& c, Visitor&& v) {
///       v("key_m", c.member, "[m] comment", kPositive);   // ...one call per parameter
///     }
///
/// A reader of that list (e.g. the study's YAML loader, writer and range checks,
/// experiment/config.hpp) then handles the parameter with no further code. Calls:
///  - v(key, member, comment) for a flag, a free string or a nested section (a struct with its own
///    `visit_fields`, written as a nested map);
///  - v(key, member, comment, FieldRange) for a number (each element of an array);
///  - v(key, member, comment, Degrees) for an angle kept in radians and written in degrees;
///  - v(key, member, comment, Choices) for a string restricted to names;
///  - v(key, member, comment, EnumNames<E>) for an enum spelled by names (enum_names of the enum's
///    NameTable, declared once next to the enum).
/// A list may also call another struct's `visit_fields(c.part, v)` to splice that struct's
/// parameters into the same map. Only parameters are listed: fields a caller derives (seeds, time
/// steps) are not. Keys carry their unit as a suffix (`d_safe_m`).

#include <array>
#include <cstddef>
#include <limits>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace frdac {

/// A numeric field's valid range: lo < v (lo_open) or lo <= v, and v <= hi.
struct FieldRange {
  double lo, hi;
  bool lo_open = false;
};
inline constexpr double kUnbounded = std::numeric_limits<double>::infinity();
inline constexpr FieldRange kPositive{0.0, kUnbounded, true};      ///< > 0
inline constexpr FieldRange kNonNegative{0.0, kUnbounded, false};  ///< >= 0

/// An angle member in radians whose key, value and range are in degrees (rad = deg * pi / 180).
struct Degrees {
  FieldRange range;
};

/// The names a string field may take.
struct Choices {
  std::vector<std::string_view> names;
};

/// The names of an enum field's values.
template <class E>
struct EnumNames {
  std::vector<std::pair<E, std::string_view>> names;
};

/// An enum's name table, declared once next to the enum: the field list, the enum's own to-name and
/// parse functions all read it (enum_names, name_of, value_of).
template <class E, std::size_t N>
using NameTable = std::array<std::pair<E, std::string_view>, N>;

template <class E, std::size_t N>
[[nodiscard]] EnumNames<E> enum_names(const NameTable<E, N>& table) {
  return {{table.begin(), table.end()}};
}
/// The name of `e` in `table`; `fallback` when it is not listed.
template <class E, std::size_t N>
[[nodiscard]] constexpr std::string_view name_of(const NameTable<E, N>& table, E e, std::string_view fallback) {
  for (const auto& [value, name] : table)
    if (value == e) return name;
  return fallback;
}
/// The value named `name` in `table`; false when no value has that name.
template <class E, std::size_t N>
[[nodiscard]] constexpr bool value_of(const NameTable<E, N>& table, std::string_view name, E& out) {
  for (const auto& [value, n] : table)
    if (n == name) {
      out = value;
      return true;
    }
  return false;
}

/// True for a struct with a field list.
template <class T>
concept ConfigSection = requires(T& t) { visit_fields(t, [](const char*, auto&, const char*, auto&&...) {}); };

}  // namespace frdac
