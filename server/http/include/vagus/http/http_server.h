// vagus::http::HttpServer: the daemon's HTTP side. Frames out (still JPEG/PNG, MJPEG stream,
// raw frame stream), speech audio out, the daemon's status and state as JSON, BML in (POST /bml
// answers with the block's feedback lines), a WebSocket at /ws carrying feedback, status,
// state, frames and audio, and optionally the files of a web panel. docs/HTTP.md is the
// reference.
//
//   asio::io_context io;                       // the daemon's I/O thread runs it
//   vagus::http::HttpHooks hooks;
//   hooks.latest_frame = [&] { return last_frame; };
//   hooks.perform_bml = [&](std::string xml, std::string owner, vagus::http::FeedbackCallback cb) { ... };
//   hooks.status_json = [&] { return std::string("{}"); };
//   vagus::http::HttpServer http(io, hooks, {.port = 0});
//   http.publish(frame);                       // from the clock or render thread (HttpFrame)
//   http.publish_audio(chunk);                 // from whoever produces speech audio
//
// The server knows no realizer and no GL: everything reaches it through the hooks. It binds
// loopback by default; every limit is an option below.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "vagus/asio.h"

namespace vagus::http {

// One picture as the server sees it: RGBA8, sRGB, top row first (as vagus::Image). The pixels
// are one immutable shared buffer: the latest-frame slot, the JPEG and PNG encoders and every
// viewer's queue hold the same bytes, never a copy (vagus/http/live_frame.h makes one from the
// renderer's Image without copying it).
struct HttpFrame {
  int width = 0, height = 0;
  std::shared_ptr<const std::vector<std::uint8_t>> rgba;  // width * height * 4 bytes, or null
  std::uint64_t sequence = 0;
  double time = 0.0;  // seconds on the realizer clock

  std::span<const std::uint8_t> pixels() const {
    return rgba ? std::span<const std::uint8_t>(*rgba) : std::span<const std::uint8_t>();
  }
};

// Wraps pixels in the shared buffer an HttpFrame holds (the vector is moved, not copied).
inline std::shared_ptr<const std::vector<std::uint8_t>> share_pixels(std::vector<std::uint8_t> rgba) {
  return std::make_shared<const std::vector<std::uint8_t>>(std::move(rgba));
}

// Called with feedback lines (each a complete element or <?vagus ...?> answer, no '\n') as
// they happen, from any thread, any number of times; the last call has done = true (the
// block has ended, or was refused). Safe to call after the request is gone.
using FeedbackCallback = std::function<void(std::vector<std::string> lines, bool done)>;

struct HttpHooks {
  // The latest rendered frame, or null when none has been drawn (GET /frame.* answer 503).
  std::function<std::shared_ptr<const HttpFrame>()> latest_frame;
  // Performs what a client sent, unchanged: BML documents and <?vagus ...?> instructions as a
  // TCP client would send them; feedback flows to the callback. Null: POST /bml answers 503.
  // `owner` names who sent it, for the ownership of takes: "ws:N" for the Nth WebSocket
  // (all of its messages), "http:N" for the Nth POST connection.
  std::function<void(std::string xml, std::string owner, FeedbackCallback)> perform_bml;
  // A WebSocket ("ws:N", as given to perform_bml) has closed, so the takes it started may be
  // stopped by others (Daemon::owner_gone). Null: nothing is told.
  std::function<void(std::string owner)> owner_gone;
  // The daemon's status as a JSON object; null or invalid JSON is reported as null.
  std::function<std::string()> status_json;
  // The face's state now (tones, effectors, AUs, gaze, head, time) as a JSON object, for /ws
  // clients that asked for state=N: called on the I/O thread once per state message per
  // socket, so it must be quick and thread-safe. Null, or not a JSON object: no state messages.
  std::function<std::string()> state_json;
};

// A piece of speech audio as the daemon's speech sink produces it: PCM16, interleaved when
// there are several channels, its first sample playing at `start` on the realizer clock.
struct HttpAudioChunk {
  int sampleRate = 0;     // Hz, 1..kMaxAudioSampleRate (vagus/http/audio_chunk.h)
  int channels = 1;       // 1..kMaxAudioChannels
  double start = 0.0;     // seconds on the realizer clock
  std::vector<std::int16_t> samples;  // size() / channels frames, at most kMaxAudioChunkFrames
};

inline constexpr double kDefaultWsMaxStateRate = 60.0;               // state messages a second
inline constexpr std::size_t kDefaultMaxStaticFileBytes = 16u << 20;  // web_root files
inline constexpr std::size_t kDefaultAudioQueueBytes = 4u << 20;  // per listener: ~95 s at 22 kHz
// Bytes queued for one connection and not yet written (feedback, status and state messages,
// answers); frames and audio are not counted, they are shared and bounded by their own
// queues. A client that lets more pile up is closed (Redis' client-output-buffer-limit):
// feedback is never dropped silently, and nobody grows the daemon's memory by not reading.
inline constexpr std::size_t kDefaultMaxOutputBytes = 4u << 20;
// The feedback a POST /bml answer holds; later lines are left out and the answer ends with a
// warningFeedback line saying so.
inline constexpr std::size_t kDefaultMaxBmlAnswerBytes = 1u << 20;
// Frames handed to publish() but not yet handed out on the I/O thread; beyond it publish()
// drops the frame at once (counted as framesSkipped), so a stalled I/O thread costs no memory
// and no encoding.
inline constexpr int kPublishBacklogFrames = 2;

struct HttpOptions {
  std::string bind = "127.0.0.1";
  std::uint16_t port = 0;                        // 0: pick a free one (port() says which)
  int jpeg_quality = 85;                         // /frame.jpg and every JPEG stream, 1..100
  int png_compression = 1;                       // /frame.png zlib level 0..9 (1: fast)
  std::size_t max_header_bytes = 16 * 1024;      // request line + headers; more: 431
  std::size_t max_body_bytes = 1024 * 1024;      // POST /bml body; more: 413
  std::size_t max_connections = 64;              // at once, viewers included; more: 503
  std::size_t viewer_queue_frames = 2;           // frames waiting per viewer; more: dropped
  // SO_SNDBUF of a viewer's socket; 0 keeps the system's (autotuned, up to megabytes). Frames
  // in the kernel's buffer are frames the viewer sees late, so a small one keeps it live.
  std::size_t viewer_send_buffer_bytes = 256 * 1024;
  double request_timeout_s = 10.0;               // to receive a whole request; then 408
  double bml_timeout_s = 300.0;                  // POST /bml waits this long for the end; then 504
  double ws_status_interval_s = 1.0;             // status JSON lines on /ws; 0: only on connect
  std::size_t ws_max_message_bytes = 1024 * 1024;  // client message on /ws; more: close 1009
  double ws_max_state_rate = kDefaultWsMaxStateRate;  // /ws?state=N is clamped to this (Hz)
  // A directory of static files (the web panel): GET / serves its index.html and GET /<path>
  // any listed file type under it (docs/HTTP.md). Empty: off, GET / is a one-line page.
  std::string web_root;
  std::size_t max_static_file_bytes = kDefaultMaxStaticFileBytes;  // larger files: 403
  // Audio chunk bytes waiting per listener (one chunk is always taken); more: dropped.
  std::size_t audio_queue_bytes = kDefaultAudioQueueBytes;
  // Queued unwritten bytes per connection (kDefaultMaxOutputBytes); more: the connection is
  // closed. A one-off answer (a file, a POST answer) is bounded by its own limit instead.
  std::size_t max_output_bytes = kDefaultMaxOutputBytes;
  std::size_t max_bml_answer_bytes = kDefaultMaxBmlAnswerBytes;  // POST /bml feedback; then cut
  double answer_timeout_s = 30.0;  // to write a one-off answer; then the connection is closed

  // Who may ask (docs/HTTP.md, "Who may ask"). A token in force when not empty: every route
  // then needs it, as `Authorization: Bearer TOKEN`, `X-Vagus-Token: TOKEN`, `?token=TOKEN`
  // or the cookie a ?token= answer sets; otherwise 401.
  std::string token;
  // Host names served besides loopback (`localhost`, `127.0.0.1`, `[::1]`), any port unless
  // the entry names one; another Host gets 421 (DNS rebinding).
  std::vector<std::string> allow_hosts;
  // Origins that may POST /bml and open /ws besides the daemon's own (http://HOST:PORT with
  // an allowed HOST and this port), e.g. "http://localhost:3000"; another gets 403.
  std::vector<std::string> allow_origins;
};

// One connection that receives frames or audio: an MJPEG viewer, a raw-stream viewer, an
// audio listener or a WebSocket that asked for frames or audio.
struct ViewerStats {
  std::uint64_t id = 0;
  std::uint64_t framesSent = 0;
  std::uint64_t framesDropped = 0;
  std::string kind;    // "mjpeg", "raw", "audio" or "ws"
  std::string format;  // frames: "jpeg" or "rgba"; empty when it takes no frames
  bool audio = false;  // takes audio chunks
  std::uint64_t audioSent = 0;
  std::uint64_t audioDropped = 0;
};

struct HttpStats {
  std::uint64_t connections = 0;   // open now
  std::uint64_t requests = 0;      // served since start
  std::uint64_t refused = 0;       // over max_connections
  std::uint64_t framesPublished = 0;
  // JPEG encodes by publish() for the streams (0 while nobody watches; none for a frame whose
  // /frame.jpg was made already: that JPEG is reused).
  std::uint64_t framesEncoded = 0;
  std::vector<ViewerStats> viewers;
  std::uint64_t websockets = 0;    // open now
  std::uint64_t framesSkipped = 0;  // publish() calls dropped: kPublishBacklogFrames waiting
  std::uint64_t audioPublished = 0;  // publish_audio() calls
  std::uint64_t audioRefused = 0;    // chunks publish_audio() refused (invalid)
  std::uint64_t outputOverflows = 0;  // connections closed at max_output_bytes
  std::uint64_t refusedRequests = 0;  // refused by Host, token, Origin or Content-Type
};

class HttpServer {
 public:
  // Binds and starts accepting on `io` (throws boost::system::system_error when it cannot bind).
  HttpServer(asio::io_context& io, HttpHooks hooks, HttpOptions options = {});
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  std::uint16_t port() const;

  // Thread-safe. Encodes the frame to JPEG once (only while a viewer takes JPEG: /stream.mjpg,
  // /stream.raw?format=jpeg, /ws?frames=jpeg) on the calling thread and hands it, and the
  // shared RGBA buffer for RGBA viewers, to every viewer's queue on the I/O thread; no pixel
  // is copied. That JPEG also answers /frame.jpg while the frame is the latest one.
  void publish(const HttpFrame& frame);

  // Thread-safe. Hands one chunk of speech audio to every audio listener (/stream.audio,
  // /ws?audio=1) as a VGAU message (vagus/http/audio_chunk.h); with nobody listening it only
  // counts the chunk. An invalid chunk (rate, channels, size) is counted and dropped.
  void publish_audio(const HttpAudioChunk& chunk);

  // Thread-safe snapshot (the viewers are read on the I/O thread's last update).
  HttpStats stats() const;

  // Stops accepting and closes every connection; on the I/O thread or before io.run() ends.
  void stop();

  struct Impl;

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace vagus::http
