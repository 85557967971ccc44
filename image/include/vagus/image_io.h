// Image files: PNG (libpng, lossless, RGBA) and JPEG (turbojpeg, RGB) for rendered frames.
//
//   std::string error;
//   if (!vagus::write_png("still.png", frame, &error)) log(error);
//
// Images are RGBA8, sRGB-encoded, top row first (vagus/image.h). Sizes up to
// kMaxFrameWidth x kMaxFrameHeight; anything larger, empty or inconsistent is refused with a
// message, never written half.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "vagus/image.h"

namespace vagus {

inline constexpr int kDefaultJpegQuality = 90;

// PNG, 8-bit RGBA (alpha kept), zlib level `compression` 0..9 (default 6; 1 is 3-5x faster).
bool write_png(const std::filesystem::path& file, const Image& frame, std::string* error,
               int compression = 6);
std::vector<std::uint8_t> encode_png(const Image& frame, std::string* error, int compression = 6);
// Reads any 8-bit or 16-bit PNG into RGBA8 (gray, palette and RGB are expanded).
std::optional<Image> read_png(const std::filesystem::path& file, std::string* error);

// JPEG, 4:2:0, quality 1..100; alpha is dropped.
std::vector<std::uint8_t> encode_jpeg(const Image& frame, int quality, std::string* error);
bool write_jpeg(const std::filesystem::path& file, const Image& frame, int quality,
                std::string* error);
std::optional<Image> decode_jpeg(const std::vector<std::uint8_t>& data, std::string* error);

// Whether an image's size and buffer are consistent and within the limits.
bool valid_image(const Image& frame, std::string* error);

// The same encoders on pixels held elsewhere (a shared buffer, a mapped file): `rgba` is
// width * height * 4 bytes, top row first. The Image overloads above call these.
bool valid_rgba(std::span<const std::uint8_t> rgba, int width, int height, std::string* error);
std::vector<std::uint8_t> encode_png(std::span<const std::uint8_t> rgba, int width, int height,
                                     std::string* error, int compression = 6);
std::vector<std::uint8_t> encode_jpeg(std::span<const std::uint8_t> rgba, int width, int height,
                                      int quality, std::string* error);

}  // namespace vagus
