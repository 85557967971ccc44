// Little-endian field writing and reading for the binary stream formats (raw_frame.h,
// audio_chunk.h). Internal to vagus_http.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vagus::http::detail {

inline void put(std::vector<std::uint8_t>& out, std::uint64_t value, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<std::uint8_t>(value >> (8 * i)));
}

inline std::uint64_t get(std::span<const std::uint8_t> data, std::size_t at, int bytes) {
  std::uint64_t value = 0;
  for (int i = 0; i < bytes; ++i) value |= std::uint64_t{data[at + i]} << (8 * i);
  return value;
}

inline bool fail(std::string* error, const char* message) {
  if (error) *error = message;
  return false;
}

}  // namespace vagus::http::detail
