// vagus::http::HttpServer: the daemon's HTTP side. Frames out (still JPEG/PNG, MJPEG stream),
// the daemon's status as JSON, BML in (POST /bml answers with the block's feedback lines) and
// a WebSocket at /ws carrying feedback and status lines. docs/HTTP.md is the reference.
//
//   asio::io_context io;                       // the daemon's I/O thread runs it
//   vagus::http::HttpHooks hooks;
//   hooks.latest_frame = [&] { return last_frame; };
//   hooks.perform_bml = [&](std::string xml, vagus::http::FeedbackCallback cb) { ... };
//   hooks.status_json = [&] { return std::string("{}"); };
//   vagus::http::HttpServer http(io, hooks, {.port = 0});
//   http.publish(frame);                       // from the clock or render thread
//
// The server knows no realizer and no GL: everything reaches it through the hooks. It binds
// loopback by default; every limit is an option below.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <asio.hpp>

namespace vagus::http {

// One picture as the server sees it: RGBA8, sRGB, top row first (as vagus::Frame).
struct HttpFrame {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
  std::uint64_t sequence = 0;
  double time = 0.0;  // seconds on the realizer clock
};

// Called with feedback lines (each a complete element or <?vagus ...?> answer, no '\n') as
// they happen, from any thread, any number of times; the last call has done = true (the
// block has ended, or was refused). Safe to call after the request is gone.
using FeedbackCallback = std::function<void(std::vector<std::string> lines, bool done)>;

struct HttpHooks {
  // The latest rendered frame, or null when none has been drawn (GET /frame.* answer 503).
  std::function<std::shared_ptr<const HttpFrame>()> latest_frame;
  // Performs one BML document; feedback flows to the callback. Null: POST /bml answers 503.
  std::function<void(std::string xml, FeedbackCallback)> perform_bml;
  // The daemon's status as a JSON object; null or invalid JSON is reported as null.
  std::function<std::string()> status_json;
};

struct HttpOptions {
  std::string bind = "127.0.0.1";
  std::uint16_t port = 0;                        // 0: pick a free one (port() says which)
  int jpeg_quality = 85;                         // /frame.jpg and the MJPEG stream, 1..100
  int png_compression = 1;                       // /frame.png zlib level 0..9 (1: fast)
  std::size_t max_header_bytes = 16 * 1024;      // request line + headers; more: 431
  std::size_t max_body_bytes = 1024 * 1024;      // POST /bml body; more: 413
  std::size_t max_connections = 64;              // at once, viewers included; more: 503
  std::size_t viewer_queue_frames = 2;           // MJPEG frames waiting per viewer; more: dropped
  // SO_SNDBUF of a viewer's socket; 0 keeps the system's (autotuned, up to megabytes). Frames
  // in the kernel's buffer are frames the viewer sees late, so a small one keeps it live.
  std::size_t viewer_send_buffer_bytes = 256 * 1024;
  double request_timeout_s = 10.0;               // to receive a whole request; then 408
  double bml_timeout_s = 300.0;                  // POST /bml waits this long for the end; then 504
  double ws_status_interval_s = 1.0;             // status JSON lines on /ws; 0: only on connect
  std::size_t ws_max_message_bytes = 1024 * 1024;  // client message on /ws; more: close 1009
};

struct ViewerStats {
  std::uint64_t id = 0;
  std::uint64_t framesSent = 0;
  std::uint64_t framesDropped = 0;
};

struct HttpStats {
  std::uint64_t connections = 0;   // open now
  std::uint64_t requests = 0;      // served since start
  std::uint64_t refused = 0;       // over max_connections
  std::uint64_t framesPublished = 0;
  std::uint64_t framesEncoded = 0;  // JPEG encodes for the stream (0 while nobody watches)
  std::vector<ViewerStats> viewers;
  std::uint64_t websockets = 0;    // open now
};

class HttpServer {
 public:
  // Binds and starts accepting on `io` (throws asio::system_error when it cannot bind).
  HttpServer(asio::io_context& io, HttpHooks hooks, HttpOptions options = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  std::uint16_t port() const;

  // Thread-safe. Encodes the frame to JPEG once (only while someone watches /stream.mjpg) on
  // the calling thread and hands it to every viewer's queue on the I/O thread.
  void publish(const HttpFrame& frame);

  // Thread-safe snapshot (the viewers are read on the I/O thread's last update).
  HttpStats stats() const;

  // Stops accepting and closes every connection; on the I/O thread or before io.run() ends.
  void stop();

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace vagus::http
