// The pieces of RFC 6455 the HTTP server needs: SHA-1 (RFC 3174), base64 (RFC 4648), the
// Sec-WebSocket-Accept key and frame encoding/decoding for text, close, ping and pong.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace vagus::http {

std::array<std::uint8_t, 20> sha1(std::string_view data);
std::string base64_encode(std::span<const std::uint8_t> data);
// base64(sha1(key + "258EAFA5-E914-47DA-95CA-C5AB0DC85B11")), RFC 6455 section 4.2.2.
std::string websocket_accept_key(std::string_view client_key);

enum class WsOpcode : std::uint8_t { Continuation = 0, Text = 1, Binary = 2, Close = 8,
                                     Ping = 9, Pong = 10 };

// A single unfragmented server frame (FIN set, unmasked, as servers must send).
std::vector<std::uint8_t> websocket_frame(WsOpcode opcode, std::string_view payload);

// The header of such a frame (2, 4 or 10 bytes) for a payload of `payload_bytes` sent after it
// from elsewhere, so a large binary payload is never copied into the frame.
std::vector<std::uint8_t> websocket_frame_header(WsOpcode opcode, std::uint64_t payload_bytes);

struct WsFrame {
  bool fin = true;
  WsOpcode opcode = WsOpcode::Text;
  std::string payload;  // unmasked
  std::size_t frameBytes = 0;  // how much of the input the frame took
};

// Decodes one frame from the start of `data`. nullopt with *incomplete = true when more bytes
// are needed; nullopt with *incomplete = false for a protocol error (an unmasked client frame
// when `require_mask`, a payload over `max_payload`, a reserved opcode or RSV bit).
std::optional<WsFrame> decode_websocket_frame(std::span<const std::uint8_t> data,
                                              bool require_mask, std::size_t max_payload,
                                              bool* incomplete);

}  // namespace vagus::http
