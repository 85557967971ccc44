// Enums named by a table of their values' names, in order (kCameraViewNames, the hair styles,
// the light presets): one lookup each way.
#pragma once

#include <array>
#include <cstddef>
#include <string>

namespace vagus::detail {

// The name of `value`; the first name for a value past the table.
template <class Enum, std::size_t N>
const char* enum_name(const std::array<const char*, N>& names, Enum value) {
  const auto i = static_cast<std::size_t>(value);
  return i < N ? names[i] : names[0];
}

// false (and `value` untouched) for a name not in the table.
template <class Enum, std::size_t N>
bool parse_enum_name(const std::array<const char*, N>& names, const std::string& text,
                     Enum& value) {
  for (std::size_t i = 0; i < N; ++i)
    if (text == names[i]) {
      value = static_cast<Enum>(i);
      return true;
    }
  return false;
}

}  // namespace vagus::detail
