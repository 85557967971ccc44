// The clip reader (vagus::read_clip) on arbitrary text; a clip it accepts is sampled across
// its duration, which must not crash either.
// fuzz-link: vagus_realizer
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "vagus/clip.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto read = vagus::read_clip(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.json");
  if (read.clip) {
    const double d = read.clip->duration();
    for (int k = 0; k <= 8; ++k) (void)read.clip->sample(d * k / 8.0, 1.0f);
  }
  return 0;
}
