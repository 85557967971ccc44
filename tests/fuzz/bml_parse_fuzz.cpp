// The BML parser (vagus::bml::parse_block) on arbitrary bytes: it must never crash, throw,
// or read outside its input, whatever the document.
// fuzz-link: vagus_realizer
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "vagus/bml/ast.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto result = vagus::bml::parse_block(std::string_view(reinterpret_cast<const char*>(data), size));
  // Documented bound: never more than kMaxWarnings warnings plus one summary.
  if (result.warnings.size() > vagus::bml::kMaxWarnings + 1) __builtin_trap();
  return 0;
}
