// The glTF loader (vagus::load_gltf_memory) on arbitrary bytes, .gltf JSON or .glb: every
// accessor, view and image is checked before anything is allocated, so no input may crash it
// or make it allocate past the limits of character_io.h (-rss_limit_mb catches that).
// fuzz-link: vagus_renderer
#include <cstddef>
#include <cstdint>
#include <string>

#include "vagus/character_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string error;
  const auto c = vagus::load_gltf_memory(data, size, &error);
  if (c) {
    // What it returns is consistent: every index names a vertex.
    for (std::uint32_t i : c->indices)
      if (i >= c->positions.size()) __builtin_trap();
  } else if (error.empty()) {
    __builtin_trap();  // a refusal always says why
  }
  return 0;
}
