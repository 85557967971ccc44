// The YAML grid reader (vagus::grid::parse_grid) on arbitrary text; a grid it accepts is
// expanded, which must stay within kMaxGridItems.
// fuzz-link: vagus_grid
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "grid.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto read = vagus::grid::parse_grid(text, "fuzz.yaml", vagus::grid::GridSyntax::Yaml);
  if (read.grid && vagus::grid::expand(*read.grid).size() > vagus::grid::kMaxGridItems) __builtin_trap();
  return 0;
}
