#include "vagus/http/websocket.h"

namespace vagus::http {
namespace {

std::uint32_t rotl(std::uint32_t x, int n) { return (x << n) | (x >> (32 - n)); }

}  // namespace

std::array<std::uint8_t, 20> sha1(std::string_view data) {
  std::uint32_t h[5] = {0x67452301, 0xEFCDAB89, 0x98BADCFE, 0x10325476, 0xC3D2E1F0};
  std::vector<std::uint8_t> msg(data.begin(), data.end());
  const std::uint64_t bits = std::uint64_t{data.size()} * 8;
  msg.push_back(0x80);
  while (msg.size() % 64 != 56) msg.push_back(0);
  for (int i = 7; i >= 0; --i) msg.push_back(static_cast<std::uint8_t>(bits >> (8 * i)));
  for (std::size_t chunk = 0; chunk < msg.size(); chunk += 64) {
    std::uint32_t w[80];
    for (int i = 0; i < 16; ++i) {
      const std::uint8_t* p = &msg[chunk + 4 * i];
      w[i] = std::uint32_t{p[0]} << 24 | std::uint32_t{p[1]} << 16 | std::uint32_t{p[2]} << 8 | p[3];
    }
    for (int i = 16; i < 80; ++i) w[i] = rotl(w[i - 3] ^ w[i - 8] ^ w[i - 14] ^ w[i - 16], 1);
    std::uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4];
    for (int i = 0; i < 80; ++i) {
      std::uint32_t f, k;
      if (i < 20) { f = (b & c) | (~b & d); k = 0x5A827999; }
      else if (i < 40) { f = b ^ c ^ d; k = 0x6ED9EBA1; }
      else if (i < 60) { f = (b & c) | (b & d) | (c & d); k = 0x8F1BBCDC; }
      else { f = b ^ c ^ d; k = 0xCA62C1D6; }
      const std::uint32_t t = rotl(a, 5) + f + e + k + w[i];
      e = d; d = c; c = rotl(b, 30); b = a; a = t;
    }
    h[0] += a; h[1] += b; h[2] += c; h[3] += d; h[4] += e;
  }
  std::array<std::uint8_t, 20> out{};
  for (int i = 0; i < 20; ++i) out[i] = static_cast<std::uint8_t>(h[i / 4] >> (24 - 8 * (i % 4)));
  return out;
}

std::string base64_encode(std::span<const std::uint8_t> data) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((data.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < data.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, data.size() - i);
    std::uint32_t v = std::uint32_t{data[i]} << 16;
    if (n > 1) v |= std::uint32_t{data[i + 1]} << 8;
    if (n > 2) v |= data[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += n > 1 ? kAlphabet[(v >> 6) & 63] : '=';
    out += n > 2 ? kAlphabet[v & 63] : '=';
  }
  return out;
}

std::string websocket_accept_key(std::string_view client_key) {
  std::string joined(client_key);
  joined += "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";
  const auto digest = sha1(joined);
  return base64_encode(digest);
}

std::vector<std::uint8_t> websocket_frame(WsOpcode opcode, std::string_view payload) {
  std::vector<std::uint8_t> out = websocket_frame_header(opcode, payload.size());
  out.insert(out.end(), payload.begin(), payload.end());
  return out;
}

std::vector<std::uint8_t> websocket_frame_header(WsOpcode opcode, std::uint64_t n) {
  std::vector<std::uint8_t> out;
  out.push_back(static_cast<std::uint8_t>(0x80 | static_cast<std::uint8_t>(opcode)));
  if (n < 126) {
    out.push_back(static_cast<std::uint8_t>(n));
  } else if (n <= 0xFFFF) {
    out.push_back(126);
    out.push_back(static_cast<std::uint8_t>(n >> 8));
    out.push_back(static_cast<std::uint8_t>(n));
  } else {
    out.push_back(127);
    for (int i = 7; i >= 0; --i) out.push_back(static_cast<std::uint8_t>(n >> (8 * i)));
  }
  return out;
}

std::optional<WsFrame> decode_websocket_frame(std::span<const std::uint8_t> data,
                                              bool require_mask, std::size_t max_payload,
                                              bool* incomplete) {
  *incomplete = false;
  if (data.size() < 2) return *incomplete = true, std::nullopt;
  WsFrame frame;
  frame.fin = (data[0] & 0x80) != 0;
  if ((data[0] & 0x70) != 0) return std::nullopt;  // RSV bits: no extension was negotiated
  const std::uint8_t op = data[0] & 0x0F;
  if (!(op <= 2 || (op >= 8 && op <= 10))) return std::nullopt;
  frame.opcode = static_cast<WsOpcode>(op);
  const bool masked = (data[1] & 0x80) != 0;
  if (require_mask && !masked) return std::nullopt;
  std::uint64_t n = data[1] & 0x7F;
  std::size_t at = 2;
  if (n == 126 || n == 127) {
    const std::size_t bytes = n == 126 ? 2 : 8;
    if (data.size() < at + bytes) return *incomplete = true, std::nullopt;
    n = 0;
    for (std::size_t i = 0; i < bytes; ++i) n = n << 8 | data[at + i];
    at += bytes;
  }
  if (n > max_payload) return std::nullopt;
  std::uint8_t mask[4] = {0, 0, 0, 0};
  if (masked) {
    if (data.size() < at + 4) return *incomplete = true, std::nullopt;
    for (int i = 0; i < 4; ++i) mask[i] = data[at + i];
    at += 4;
  }
  if (data.size() < at + n) return *incomplete = true, std::nullopt;
  frame.payload.resize(n);
  for (std::size_t i = 0; i < n; ++i) frame.payload[i] = static_cast<char>(data[at + i] ^ mask[i % 4]);
  frame.frameBytes = at + n;
  return frame;
}

}  // namespace vagus::http
