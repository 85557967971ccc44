// HttpServer::Impl, the server's state shared by its connections, and what travels from
// publish() to them; internal to vagus_http (vagus/http/http_server.h is the API).
//
//   http_server.cpp        the API: accepting, publish() and publish_audio(), viewers, stop()
//   status_json.cpp        the status and state JSON (GET /status, /ws)
//   connection.cpp         one connection: its request, routing, timers, bounded output
//   streams.cpp            stills, MJPEG, raw frame and audio streams (frames and audio out)
//   bml_post.cpp           POST /bml and the feedback of a submission
//   websocket_session.cpp  /ws: the upgrade, its channels and messages
//   answer.cpp             status lines, headers and shared buffers of answers
//   static_files.cpp       the web panel's files
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "answer.h"
#include "vagus/asio.h"
#include "vagus/http/http_server.h"

namespace vagus::http {
namespace detail {

constexpr std::string_view kBoundary = "vagusframe";

// One published frame as the I/O thread hands it out: each piece is made once on the
// publishing thread, null when nobody takes it.
struct PublishedFrame {
  Bytes mjpeg_head;                  // the multipart part's boundary and headers
  Blob jpeg, rgba;                   // payloads
  Blob raw_jpeg_head, raw_rgba_head; // VGFR headers (also a WebSocket message's start)
};

struct PublishedAudio {
  Blob message;  // VGAU header + samples
};

// What a /stream.raw viewer or a /ws socket takes of each frame.
enum class FrameFormat { None, Jpeg, Rgba };

inline const char* format_name(FrameFormat f) {
  return f == FrameFormat::Jpeg ? "jpeg" : f == FrameFormat::Rgba ? "rgba" : "";
}

inline std::optional<FrameFormat> parse_frame_format(const std::string& s) {
  if (s == "jpeg") return FrameFormat::Jpeg;
  if (s == "rgba") return FrameFormat::Rgba;
  if (s.empty() || s == "0" || s == "none") return FrameFormat::None;
  return std::nullopt;
}

// An encoded still and the pixel buffer it was made from. The buffer is immutable and kept
// alive here, so pointer equality means the same pixels (no address reuse while cached).
struct EncodedStill {
  std::shared_ptr<const std::vector<std::uint8_t>> source;
  Blob data;
  bool of(const HttpFrame& frame) const { return data && source && source == frame.rgba; }
};

}  // namespace detail

class Connection;

struct HttpServer::Impl : std::enable_shared_from_this<HttpServer::Impl> {
  using Blob = detail::Blob;
  using EncodedStill = detail::EncodedStill;
  using PublishedAudio = detail::PublishedAudio;
  using PublishedFrame = detail::PublishedFrame;

  Impl(asio::io_context& context, HttpHooks h, HttpOptions o)
      : io(context), hooks(std::move(h)), options(std::move(o)), acceptor(context) {}

  asio::io_context& io;
  HttpHooks hooks;
  HttpOptions options;
  asio::ip::tcp::acceptor acceptor;
  std::uint16_t bound_port = 0;
  std::atomic<bool> stopped{false};  // read by hook callbacks on any thread

  // I/O thread only.
  std::uint64_t next_id = 1;
  std::unordered_map<std::uint64_t, std::weak_ptr<Connection>> connections;
  std::map<std::uint64_t, std::weak_ptr<Connection>> viewers;  // take frames or audio
  std::map<std::uint64_t, std::weak_ptr<Connection>> websockets;
  EncodedStill png_still;  // the last /frame.png answer's image
  // The last JPEG made, by publish() (render thread) or /frame.jpg (I/O thread): a frame is
  // encoded once whether streams, stills or both want it.
  mutable std::mutex jpeg_still_mutex;
  EncodedStill jpeg_still;
  std::string last_state_in;                 // the state hook's last answer
  std::optional<std::string> last_state_out;  // and the message made of it

  // What publish() must prepare, kept by the I/O thread as viewers come and go.
  std::atomic<int> mjpeg_viewers{0}, jpeg_takers{0}, rgba_takers{0}, audio_listeners{0};
  std::atomic<int> publish_backlog{0};   // frames posted to the I/O thread, not yet handed out
  std::atomic<std::uint64_t> audio_sequence{0};
  mutable std::mutex stats_mutex;  // guards `stats_`
  HttpStats stats_;

  // http_server.cpp
  void start_accept();
  void on_publish(const PublishedFrame& frame);
  void on_audio(const PublishedAudio& audio);
  void update_viewer(const ViewerStats& v);
  void remove_viewer(std::uint64_t id);
  // The JPEG of `frame` if the last one made is of its pixels, else null. Any thread.
  Blob cached_jpeg(const HttpFrame& frame) const {
    std::lock_guard lock(jpeg_still_mutex);
    return jpeg_still.of(frame) ? jpeg_still.data : nullptr;
  }
  void keep_jpeg(const HttpFrame& frame, Blob jpeg) {
    EncodedStill replaced{frame.rgba, std::move(jpeg)};
    std::lock_guard lock(jpeg_still_mutex);
    std::swap(jpeg_still, replaced);  // the old pixels are released after the lock
  }

  // status_json.cpp
  nlohmann::json status_object();
  std::string status_body() { return status_object().dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); }
  std::optional<std::string> state_message();
};

}  // namespace vagus::http
