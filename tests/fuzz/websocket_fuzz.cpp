// libFuzzer target: WebSocket framing as the HTTP server reads it (Beast's stream with the
// server's configuration, vagus/http/websocket.h), on arbitrary bytes after a valid opening
// handshake, over Beast's in-memory test stream. Every message is read until the stream
// fails or ends.
// fuzz-link: vagus_http
#include <cstddef>
#include <cstdint>
#include <string_view>

#include <boost/beast/_experimental/test/stream.hpp>
#include <boost/beast/core/flat_buffer.hpp>

#include "vagus/http/http_server.h"
#include "vagus/http/websocket.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace beast = boost::beast;
  boost::asio::io_context io;
  beast::test::stream peer(io);
  vagus::http::WsStream<beast::test::stream> ws(io);
  ws.next_layer().connect(peer);
  ws.next_layer().append(
      "GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
  ws.next_layer().append(beast::string_view(reinterpret_cast<const char*>(data), size));
  peer.close();  // the input ends after the fuzz bytes
  // A small message limit, so that the 1009 path is reached as often as the others.
  vagus::http::configure_websocket(ws, 4096);
  beast::error_code ec;
  ws.accept(ec);
  if (ec) return 0;
  beast::flat_buffer buffer;
  for (int messages = 0; messages < 10000 && !ec; ++messages) {
    ws.read(buffer, ec);
    buffer.consume(buffer.size());
  }
  return 0;
}
