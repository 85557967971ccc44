#include "vagus/http/raw_frame.h"

#include <cstring>

#include "little_endian.h"

namespace vagus::http {
using detail::fail;
using detail::get;
using detail::put;

std::vector<std::uint8_t> encode_raw_frame(RawFrameFormat format, std::uint32_t width,
                                           std::uint32_t height, double timestamp,
                                           std::uint64_t sequence,
                                           std::span<const std::uint8_t> payload,
                                           std::string* error) {
  if (format == RawFrameFormat::Rgba8 &&
      payload.size() != std::uint64_t{width} * height * 4) {
    fail(error, "RGBA8 payload is not width*height*4 bytes");
    return {};
  }
  if (format == RawFrameFormat::Jpeg && payload.empty()) {
    fail(error, "empty JPEG payload");
    return {};
  }
  if (format != RawFrameFormat::Rgba8 && format != RawFrameFormat::Jpeg) {
    fail(error, "unknown frame format");
    return {};
  }
  const auto header =
      encode_raw_frame_header(format, width, height, timestamp, sequence, payload.size());
  std::vector<std::uint8_t> out;
  out.reserve(kRawFrameHeaderBytes + payload.size());
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), payload.begin(), payload.end());
  return out;
}

std::array<std::uint8_t, kRawFrameHeaderBytes> encode_raw_frame_header(
    RawFrameFormat format, std::uint32_t width, std::uint32_t height, double timestamp,
    std::uint64_t sequence, std::uint64_t payload_bytes) {
  std::vector<std::uint8_t> out;
  out.reserve(kRawFrameHeaderBytes);
  out.insert(out.end(), kRawFrameMagic, kRawFrameMagic + 4);
  put(out, kRawFrameVersion, 2);
  put(out, static_cast<std::uint16_t>(format), 2);
  put(out, width, 4);
  put(out, height, 4);
  std::uint64_t bits = 0;
  static_assert(sizeof bits == sizeof timestamp);
  std::memcpy(&bits, &timestamp, sizeof bits);
  put(out, bits, 8);
  put(out, sequence, 8);
  put(out, payload_bytes, 8);
  std::array<std::uint8_t, kRawFrameHeaderBytes> header{};
  std::memcpy(header.data(), out.data(), kRawFrameHeaderBytes);
  return header;
}

std::optional<RawFrameHeader> decode_raw_frame_header(std::span<const std::uint8_t> data,
                                                      std::string* error) {
  if (data.size() < kRawFrameHeaderBytes) return fail(error, "short header"), std::nullopt;
  if (std::memcmp(data.data(), kRawFrameMagic, 4) != 0)
    return fail(error, "bad magic"), std::nullopt;
  RawFrameHeader h;
  h.version = static_cast<std::uint16_t>(get(data, 4, 2));
  if (h.version != kRawFrameVersion) return fail(error, "unknown version"), std::nullopt;
  const auto format = get(data, 6, 2);
  if (format != 1 && format != 2) return fail(error, "unknown format"), std::nullopt;
  h.format = static_cast<RawFrameFormat>(format);
  h.width = static_cast<std::uint32_t>(get(data, 8, 4));
  h.height = static_cast<std::uint32_t>(get(data, 12, 4));
  const std::uint64_t bits = get(data, 16, 8);
  std::memcpy(&h.timestamp, &bits, sizeof bits);
  h.sequence = get(data, 24, 8);
  h.payloadBytes = get(data, 32, 8);
  if (h.format == RawFrameFormat::Rgba8 &&
      h.payloadBytes != std::uint64_t{h.width} * h.height * 4)
    return fail(error, "RGBA8 length does not match the size"), std::nullopt;
  return h;
}

}  // namespace vagus::http
