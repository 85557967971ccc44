// What an HTTP answer is made of: shared buffers written without a copy, and the status line
// and headers every plain answer has. Internal to vagus_http.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "vagus/asio.h"

namespace vagus::http::detail {

using Bytes = std::shared_ptr<const std::string>;
using Blob = std::shared_ptr<const std::vector<std::uint8_t>>;

// One buffer of an answer and what keeps it alive: frames are sent as a header piece and the
// payload shared by every viewer, never copied per viewer.
struct Piece {
  std::shared_ptr<const void> owner;
  asio::const_buffer buffer;
};
inline Piece piece(Bytes b) {
  const asio::const_buffer buf = asio::buffer(*b);
  return {std::move(b), buf};
}
inline Piece piece(Blob b) {
  const asio::const_buffer buf = asio::buffer(*b);
  return {std::move(b), buf};
}
inline Blob blob(std::vector<std::uint8_t> v) {
  return std::make_shared<const std::vector<std::uint8_t>>(std::move(v));
}

const char* reason(int status);

// Status line and headers of an answer whose body of `length` bytes follows.
std::string response_head(int status, std::string_view type, std::size_t length,
                          std::string_view extra_headers = {});

Bytes response(int status, std::string_view type, std::string_view body,
               std::string_view extra_headers = {});

Bytes error_response(int status, std::string_view extra_headers = {});

// Seconds on the realizer clock as the X-Vagus-Time header writes them.
std::string format_time(double t);

}  // namespace vagus::http::detail
