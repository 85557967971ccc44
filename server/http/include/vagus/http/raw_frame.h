// The raw frame stream format (docs/HTTP.md): a fixed 40-byte little-endian header, then the
// payload. A recorder or a viewer that wants exact pixels (no JPEG loss) reads these back to
// back from a file or a socket.
//
//   offset size field
//   0      4    magic "VGFR"
//   4      2    version (kRawFrameVersion)
//   6      2    format (RawFrameFormat: 1 RGBA8, 2 JPEG)
//   8      4    width  (pixels)
//   12     4    height (pixels)
//   16     8    timestamp (IEEE-754 double, seconds on the realizer clock)
//   24     8    sequence
//   32     8    payload length (bytes)
//   40     ...  payload (RGBA8: width*height*4 bytes, top row first; JPEG: a JFIF file)
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vagus::http {

inline constexpr std::uint16_t kRawFrameVersion = 1;
inline constexpr std::size_t kRawFrameHeaderBytes = 40;
inline constexpr char kRawFrameMagic[4] = {'V', 'G', 'F', 'R'};

enum class RawFrameFormat : std::uint16_t { Rgba8 = 1, Jpeg = 2 };

struct RawFrameHeader {
  std::uint16_t version = kRawFrameVersion;
  RawFrameFormat format = RawFrameFormat::Rgba8;
  std::uint32_t width = 0, height = 0;
  double timestamp = 0.0;
  std::uint64_t sequence = 0;
  std::uint64_t payloadBytes = 0;
};

// Header + payload. An RGBA8 payload must hold exactly width*height*4 bytes and a JPEG one
// must be non-empty; otherwise the result is empty and `error` says why.
std::vector<std::uint8_t> encode_raw_frame(RawFrameFormat format, std::uint32_t width,
                                           std::uint32_t height, double timestamp,
                                           std::uint64_t sequence,
                                           std::span<const std::uint8_t> payload,
                                           std::string* error = nullptr);

// The header alone, for a payload of `payload_bytes` sent from elsewhere (no copy of it).
std::array<std::uint8_t, kRawFrameHeaderBytes> encode_raw_frame_header(
    RawFrameFormat format, std::uint32_t width, std::uint32_t height, double timestamp,
    std::uint64_t sequence, std::uint64_t payload_bytes);

// Reads a header from the first kRawFrameHeaderBytes of `data`; nullopt (with `error`) for a
// short buffer, a wrong magic, an unknown version or format, or an RGBA8 length that does not
// match the size.
std::optional<RawFrameHeader> decode_raw_frame_header(std::span<const std::uint8_t> data,
                                                      std::string* error = nullptr);

}  // namespace vagus::http
