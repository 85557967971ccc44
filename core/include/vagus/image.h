// Image: RGBA8 pixels, sRGB-encoded, top row first. What the renderer draws (a frame of the
// face), what image files hold (vagus/image_io.h) and what HTTP serves.
#pragma once

#include <cstdint>
#include <vector>

namespace vagus {

// The largest image any renderer backend draws and any codec takes (4K UHD).
inline constexpr int kMaxFrameWidth = 3840;
inline constexpr int kMaxFrameHeight = 2160;

// rgba: width * height * 4 bytes.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
  // A renderer's draws count 1, 2, ...; 0 for an image that was not drawn (read from a file).
  std::uint64_t sequence = 0;
};

}  // namespace vagus
