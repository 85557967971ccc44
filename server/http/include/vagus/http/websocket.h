// The WebSocket side of the HTTP server on Boost.Beast (RFC 6455, version 13, no extensions):
// the stream type and the one configuration both the server and the fuzz target use. Beast
// does the handshake, the framing, masking, control-frame rules (a fragmented control frame
// or one over 125 bytes fails the connection with 1002), UTF-8 validation of text messages
// (1007), the message limit (1009), and answers pings itself: a pong waits for the write in
// progress and the next frame is not read before it is sent, so unread pings cost nothing.
#pragma once

#include <chrono>
#include <cstddef>

#include <boost/beast/http/field.hpp>
#include <boost/beast/websocket.hpp>

namespace vagus::http {

// How long a WebSocket's opening handshake may take. (Beast does not time the closing one:
// the server closes a WebSocket that has stopped being open within a second, see
// websocket_session.cpp.)
inline constexpr double kWsHandshakeSeconds = 2.0;

// No permessage-deflate: nothing negotiates it, and it is less code to trust.
template <class NextLayer>
using WsStream = boost::beast::websocket::stream<NextLayer, false>;

template <class NextLayer>
void configure_websocket(WsStream<NextLayer>& ws, std::size_t max_message_bytes) {
  namespace websocket = boost::beast::websocket;
  ws.read_message_max(max_message_bytes);
  // Each message goes out as one frame, its payload straight from the shared buffer.
  ws.auto_fragment(false);
  websocket::stream_base::timeout t{};
  t.handshake_timeout = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(kWsHandshakeSeconds));
  t.idle_timeout = websocket::stream_base::none();
  t.keep_alive_pings = false;
  ws.set_option(t);
  ws.set_option(websocket::stream_base::decorator([](websocket::response_type& r) {
    r.set(boost::beast::http::field::server, "vagusd");
  }));
}

}  // namespace vagus::http
