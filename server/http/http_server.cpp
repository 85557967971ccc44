#include "vagus/http/http_server.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <string_view>
#include <unordered_map>

#include <boost/beast/core.hpp>
#include <nlohmann/json.hpp>

#include "vagus/http/audio_chunk.h"
#include "vagus/image_io.h"
#include "vagus/http/raw_frame.h"
#include "vagus/http/request.h"
#include "vagus/http/websocket.h"

namespace vagus::http {
namespace {

constexpr std::string_view kBoundary = "vagusframe";
// After the last answer byte, how long a closing connection waits for the peer to hang up.
constexpr double kLingerSeconds = 1.0;
// One read from a socket before the request is whole; the request reader bounds the total.
constexpr std::size_t kReadChunkBytes = 4096;

namespace bhttp = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

using Bytes = std::shared_ptr<const std::string>;
using Blob = std::shared_ptr<const std::vector<std::uint8_t>>;

// One buffer of an answer and what keeps it alive: frames are sent as a header piece and the
// payload shared by every viewer, never copied per viewer.
struct Piece {
  std::shared_ptr<const void> owner;
  asio::const_buffer buffer;
};
Piece piece(Bytes b) {
  const asio::const_buffer buf = asio::buffer(*b);
  return {std::move(b), buf};
}
Piece piece(Blob b) {
  const asio::const_buffer buf = asio::buffer(*b);
  return {std::move(b), buf};
}
Blob blob(std::vector<std::uint8_t> v) {
  return std::make_shared<const std::vector<std::uint8_t>>(std::move(v));
}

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

const char* format_name(FrameFormat f) {
  return f == FrameFormat::Jpeg ? "jpeg" : f == FrameFormat::Rgba ? "rgba" : "";
}

std::optional<FrameFormat> parse_frame_format(const std::string& s) {
  if (s == "jpeg") return FrameFormat::Jpeg;
  if (s == "rgba") return FrameFormat::Rgba;
  if (s.empty() || s == "0" || s == "none") return FrameFormat::None;
  return std::nullopt;
}

// ---- static files (HttpOptions::web_root) ----------------------------------------------

// The types served; any other file is refused (404), so a web root holding other things
// (sources, backups) does not publish them.
const char* static_content_type(const std::filesystem::path& file) {
  static const std::map<std::string, const char*> kTypes = {
      {".html", "text/html; charset=utf-8"},     {".htm", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"}, {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},       {".json", "application/json"},
      {".map", "application/json"},              {".svg", "image/svg+xml"},
      {".png", "image/png"},                     {".ico", "image/x-icon"},
      {".jpg", "image/jpeg"},                    {".jpeg", "image/jpeg"},
      {".webp", "image/webp"},                   {".txt", "text/plain; charset=utf-8"},
      {".wasm", "application/wasm"},             {".woff2", "font/woff2"},
  };
  std::string ext = file.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const auto it = kTypes.find(ext);
  return it == kTypes.end() ? nullptr : it->second;
}

struct StaticFile {
  int status = 404;
  const char* type = nullptr;
  std::string body;
};

// Whether `path` is `root` or lies under it, component by component (both canonical).
bool inside(const std::filesystem::path& root, const std::filesystem::path& path) {
  auto r = root.begin(), p = path.begin();
  for (; r != root.end(); ++r, ++p) {
    if (p == path.end() || *r != *p) return false;
  }
  return true;
}

// The file for a request path under `root`. Refused (404, never saying why, so nothing
// outside the root can be probed): '..' or '.' segments, hidden names (a leading '.'),
// empty segments (an absolute path after the first '/'), backslashes, anything whose
// canonical path (symlinks resolved) leaves the canonical root, directories, other types.
// A malformed %-escape or a NUL is 400; a file over `max_bytes` is 403.
StaticFile load_static(const std::string& root, std::string_view target, std::size_t max_bytes) {
  namespace fs = std::filesystem;
  StaticFile out;
  const auto decoded = percent_decode(target, false);
  if (!decoded) return out.status = 400, out;
  std::string_view rel(*decoded);
  rel.remove_prefix(1);  // the leading '/' (parse_request checked it)
  std::string relative = rel.empty() ? std::string("index.html") : std::string(rel);
  if (relative.find('\\') != std::string::npos) return out;
  fs::path path;
  std::string_view rest(relative);
  while (true) {
    const auto slash = rest.find('/');
    const std::string_view segment = rest.substr(0, slash);
    if (segment.empty() || segment.front() == '.') return out;
    path /= std::string(segment);
    if (slash == std::string_view::npos) break;
    rest.remove_prefix(slash + 1);
  }
  std::error_code ec;
  const fs::path base = fs::canonical(root, ec);
  if (ec) return out;
  const fs::path file = fs::canonical(base / path, ec);
  if (ec || !inside(base, file) || !fs::is_regular_file(file, ec)) return out;
  out.type = static_content_type(file);
  if (!out.type) return out;
  const auto size = fs::file_size(file, ec);
  if (ec) return out;
  if (size > max_bytes) return out.status = 403, out;
  std::ifstream in(file, std::ios::binary);
  if (!in) return out;
  out.body.resize(static_cast<std::size_t>(size));
  in.read(out.body.data(), static_cast<std::streamsize>(size));
  out.body.resize(static_cast<std::size_t>(in.gcount()));
  out.status = 200;
  return out;
}

const char* reason(int status) {
  switch (status) {
    case 101: return "Switching Protocols";
    case 200: return "OK";
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 411: return "Length Required";
    case 413: return "Content Too Large";
    case 415: return "Unsupported Media Type";
    case 421: return "Misdirected Request";
    case 426: return "Upgrade Required";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    case 503: return "Service Unavailable";
    case 504: return "Gateway Timeout";
    case 505: return "HTTP Version Not Supported";
    default: return "Unknown";
  }
}

// Status line and headers of an answer whose body of `length` bytes follows.
std::string response_head(int status, std::string_view type, std::size_t length,
                          std::string_view extra_headers = {}) {
  std::string out = "HTTP/1.1 " + std::to_string(status) + " " + reason(status) + "\r\n";
  out += "Content-Type: ";
  out += type;
  out += "\r\nContent-Length: " + std::to_string(length) + "\r\n";
  out += "Cache-Control: no-store\r\nConnection: close\r\n";
  out += extra_headers;
  out += "\r\n";
  return out;
}

Bytes response(int status, std::string_view type, std::string_view body,
               std::string_view extra_headers = {}) {
  std::string out = response_head(status, type, body.size(), extra_headers);
  out += body;
  return std::make_shared<const std::string>(std::move(out));
}

Bytes error_response(int status, std::string_view extra_headers = {}) {
  return response(status, "text/plain; charset=utf-8",
                  std::to_string(status) + " " + reason(status) + "\n", extra_headers);
}

// An encoded still and the pixel buffer it was made from. The buffer is immutable and kept
// alive here, so pointer equality means the same pixels (no address reuse while cached).
struct EncodedStill {
  std::shared_ptr<const std::vector<std::uint8_t>> source;
  Blob data;
  bool of(const HttpFrame& frame) const { return data && source && source == frame.rgba; }
};

std::string format_time(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

}  // namespace

class Connection;

struct HttpServer::Impl : std::enable_shared_from_this<HttpServer::Impl> {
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

  void start_accept();
  void on_publish(const PublishedFrame& frame);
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
  void on_audio(const PublishedAudio& audio);
  nlohmann::json status_object();
  std::string status_body() { return status_object().dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); }
  std::optional<std::string> state_message();
  void update_viewer(const ViewerStats& v);
  void remove_viewer(std::uint64_t id);
};

class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(std::shared_ptr<HttpServer::Impl> server, tcp::socket socket, std::uint64_t id)
      : server_(std::move(server)), socket_(std::move(socket)), timer_(server_->io),
        state_timer_(server_->io), watch_timer_(server_->io), id_(id) {}

  ~Connection() {
    close();  // a no-op unless the connection is dropped with its I/O (io_context teardown)
    server_->connections.erase(id_);
    std::lock_guard lock(server_->stats_mutex);
    --server_->stats_.connections;
  }

  void start() {
    arm_timer(timer_, server_->options.request_timeout_s, [](Connection& c) {
      if (c.state_ == State::Reading) c.reply_and_close(error_response(408));
    });
    reader_.emplace(server_->options.max_header_bytes, server_->options.max_body_bytes);
    read_request();
  }

  void close() {
    if (state_ == State::Closed) return;
    state_ = State::Closed;
    timer_.cancel();
    state_timer_.cancel();
    watch_timer_.cancel();
    auto keep = std::move(self_);  // released when close() returns
    boost::system::error_code ignored;
    lowest().shutdown(tcp::socket::shutdown_both, ignored);
    lowest().close(ignored);
    unsubscribe();
    if (websocket_) {
      if (server_->hooks.owner_gone) server_->hooks.owner_gone("ws:" + std::to_string(id_));
      server_->websockets.erase(id_);
      std::lock_guard lock(server_->stats_mutex);
      --server_->stats_.websockets;
    }
  }

  // A published frame: queued in this viewer's format unless it already has its quota of
  // frames waiting (then dropped and counted: drop, not delay).
  void offer_frame(const PublishedFrame& f) {
    if (state_ == State::Closed || format_ == FrameFormat::None) return;
    const Blob& payload = format_ == FrameFormat::Jpeg ? f.jpeg : f.rgba;
    // Null when this viewer came after publish() looked at who watches: nothing to send yet.
    if (!payload || (carrier_ == Carrier::Mjpeg && !f.mjpeg_head)) return;
    if (frames_queued_ >= server_->options.viewer_queue_frames) {
      ++stats_.framesDropped;
    } else {
      Pending p;
      p.kind = Sends::Image;
      if (carrier_ == Carrier::Mjpeg)
        p.pieces = {piece(f.mjpeg_head), piece(payload), piece(crlf())};
      else  // raw frames back to back, or one binary WebSocket message each
        p.pieces = {piece(format_ == FrameFormat::Jpeg ? f.raw_jpeg_head : f.raw_rgba_head),
                    piece(payload)};
      ++frames_queued_;
      send(std::move(p));
    }
    server_->update_viewer(stats_);
  }

  void offer_audio(const PublishedAudio& a) {
    if (state_ == State::Closed || !stats_.audio) return;
    // Bytes, not chunks: a daemon may publish an utterance's chunks all at once, ahead of
    // their time. One chunk is always taken, however large.
    const std::size_t bytes = a.message->size();
    if (audio_queued_ > 0 && audio_queued_ + bytes > server_->options.audio_queue_bytes) {
      ++stats_.audioDropped;
    } else {
      Pending p;
      p.kind = Sends::Audio;
      p.bytes = bytes;
      p.pieces.push_back(piece(a.message));
      audio_queued_ += bytes;
      send(std::move(p));
    }
    server_->update_viewer(stats_);
  }

 private:
  enum class State { Reading, Waiting, Streaming, Upgrading, WebSocket, Closing, Closed };
  // How frames reach this connection: MJPEG parts, raw VGFR frames, WebSocket messages.
  enum class Carrier { Mjpeg, Raw, Ws };
  // What a queued write is, for the bookkeeping once it is written.
  enum class Sends { Other, Image, Audio, State, Status };
  struct Pending {
    std::vector<Piece> pieces;
    Sends kind = Sends::Other;
    std::size_t bytes = 0;  // an audio chunk's message size
    bool text = false;      // a WebSocket text message (else binary)
    std::size_t counted = 0;  // bytes counted against max_output_bytes
  };

  void send_ws_text(std::string text, Sends kind = Sends::Other) {
    Pending p;
    p.kind = kind;
    p.text = true;
    p.pieces.push_back(piece(std::make_shared<const std::string>(std::move(text))));
    send(std::move(p));
  }


  static Bytes crlf() {
    static const Bytes kCrlf = std::make_shared<const std::string>("\r\n");
    return kCrlf;
  }

  tcp::socket& lowest() { return ws_ ? ws_->next_layer() : socket_; }

  void arm_timer(asio::steady_timer& timer, double seconds, void (*fire)(Connection&)) {
    if (seconds <= 0) return;
    timer.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(seconds)));
    wait_timer(timer, fire);
  }

  void wait_timer(asio::steady_timer& timer, void (*fire)(Connection&)) {
    std::weak_ptr<Connection> weak = shared_from_this();
    timer.async_wait([weak, fire](boost::system::error_code ec) {
      if (ec) return;
      if (auto c = weak.lock()) fire(*c);
    });
  }

  // Every read handler of the HTTP side starts here: false when the connection is closing or
  // closed (a closing one goes on draining), true when the handler should go on.
  bool read_done(boost::system::error_code ec) {
    read_pending_ = false;
    if (state_ == State::Closed) return false;
    if (state_ == State::Closing) {
      if (ec) peer_gone();
      else drain();
      return false;
    }
    return true;
  }

  // Reads and discards until the peer closes (or the linger timer fires): closing a socket
  // with unread input makes the kernel send RST, which can destroy the answer in flight
  // (a 413 to a client still sending its body).
  void drain() {
    if (read_pending_ || state_ == State::Closed || ws_) return;
    inbuf_.consume(inbuf_.size());
    read_pending_ = true;
    auto self = shared_from_this();
    socket_.async_read_some(asio::buffer(scratch_), [self](boost::system::error_code ec, std::size_t) {
      self->read_pending_ = false;
      if (self->state_ == State::Closed) return;
      if (ec) return self->peer_gone();
      self->drain();
    });
  }

  // The peer stopped sending (or the connection broke) while an answer is being written:
  // close once it is written, not before, so a half-closing client still gets it.
  void peer_gone() {
    if (out_.empty()) return close();
    peer_gone_ = true;
  }

  void linger_close() {
    if (peer_gone_ || ws_) return close();
    boost::system::error_code ignored;
    socket_.shutdown(tcp::socket::shutdown_send, ignored);
    arm_timer(timer_, kLingerSeconds, [](Connection& c) { c.close(); });
    drain();
  }

  // The request, read into a bounded buffer and fed to the reader as it arrives.
  void read_request() {
    auto self = shared_from_this();
    read_pending_ = true;
    socket_.async_read_some(inbuf_.prepare(kReadChunkBytes),
                            [self](boost::system::error_code ec, std::size_t n) {
                              if (!self->read_done(ec)) return;
                              if (ec) return self->close();
                              self->inbuf_.commit(n);
                              self->on_input();
                            });
  }

  void on_input() {
    const auto data = inbuf_.data();
    const bool had_header = reader_->header_done();
    inbuf_.consume(reader_->feed(
        std::string_view(static_cast<const char*>(data.data()), data.size())));
    if (reader_->header_done() && !had_header) {
      std::lock_guard lock(server_->stats_mutex);
      ++server_->stats_.requests;
    }
    if (reader_->failed()) return reply_and_close(error_response(reader_->error_status()));
    if (reader_->header_done() && !had_header) {
      // Refused before the body is read, so a refused POST performs nothing.
      if (auto refusal = screen_request(reader_->request(), server_->options,
                                        server_->bound_port)) {
        {
          std::lock_guard lock(server_->stats_mutex);
          ++server_->stats_.refusedRequests;
        }
        return reply_and_close(response(refusal->status, "text/plain; charset=utf-8",
                                        refusal->text, refusal->headers));
      }
    }
    if (!reader_->done()) return read_request();
    timer_.cancel();
    request_ = reader_->release();
    reader_.reset();
    target_ = split_target(sv(request_.target()));
    // A browser that opened a page with ?token= keeps it in a cookie for the page's own
    // requests (modules, style sheets): SameSite=Strict, so other sites' requests lack it.
    if (!server_->options.token.empty() &&
        presented_token(request_, server_->options.token, server_->bound_port) ==
            TokenPresented::Query)
      cookie_ = "Set-Cookie: " + token_cookie_name(server_->bound_port) + "=" +
                server_->options.token + "; Path=/; HttpOnly; SameSite=Strict\r\n";
    route();
  }

  void route() {
    const std::string& t = target_.path;
    const std::string m(request_.method_string());
    auto only = [&](const char* method) {
      if (m == method) return true;
      reply_and_close(error_response(405, std::string("Allow: ") + method + "\r\n"));
      return false;
    };
    const bool has_root = !server_->options.web_root.empty();
    if (t == "/" && !has_root) {
      if (only("GET"))
        reply_and_close(response(200, "text/html; charset=utf-8",
                                 "<!doctype html><title>Vagus</title>"
                                 "<img src=\"/stream.mjpg\" alt=\"live face\">\n",
                                 cookie_));
    } else if (t == "/frame.jpg" || t == "/frame.png") {
      if (only("GET")) serve_still(t == "/frame.png");
    } else if (t == "/stream.mjpg") {
      if (only("GET")) start_stream(Carrier::Mjpeg, FrameFormat::Jpeg, false);
    } else if (t == "/stream.raw") {
      if (only("GET")) start_raw_stream();
    } else if (t == "/stream.audio") {
      if (only("GET")) start_stream(Carrier::Raw, FrameFormat::None, true);
    } else if (t == "/status") {
      if (only("GET")) reply_and_close(response(200, "application/json", server_->status_body()));
    } else if (t == "/bml") {
      if (only("POST")) start_bml();
    } else if (t == "/ws") {
      if (only("GET")) start_websocket();
    } else if (has_root) {
      if (only("GET")) serve_static();
    } else {
      reply_and_close(error_response(404));
    }
  }

  // Read on the I/O thread: the panel's files are few and small (max_static_file_bytes).
  void serve_static() {
    const StaticFile f = load_static(server_->options.web_root, target_.path,
                                     server_->options.max_static_file_bytes);
    if (f.status != 200) return reply_and_close(error_response(f.status));
    reply_and_close(response(200, f.type, f.body, "X-Content-Type-Options: nosniff\r\n" + cookie_));
  }

  // Encoded at most once per frame, however many stills are asked for, straight from the
  // shared pixels; the answer's body is the cached image itself, not a copy.
  void serve_still(bool png) {
    auto frame = server_->hooks.latest_frame ? server_->hooks.latest_frame() : nullptr;
    if (!frame) return reply_and_close(error_response(503));
    Blob image;
    if (png) {
      if (!server_->png_still.of(*frame)) {
        auto data = vagus::encode_png(frame->pixels(), frame->width, frame->height, nullptr,
                                      server_->options.png_compression);
        if (data.empty()) return reply_and_close(error_response(500));
        server_->png_still = {frame->rgba, blob(std::move(data))};
      }
      image = server_->png_still.data;
    } else {
      image = server_->cached_jpeg(*frame);
      if (!image) {
        auto data = vagus::encode_jpeg(frame->pixels(), frame->width, frame->height,
                                       server_->options.jpeg_quality, nullptr);
        if (data.empty()) return reply_and_close(error_response(500));
        image = blob(std::move(data));
        server_->keep_jpeg(*frame, image);
      }
    }
    const std::string headers = "X-Vagus-Sequence: " + std::to_string(frame->sequence) +
                                "\r\nX-Vagus-Time: " + format_time(frame->time) + "\r\n";
    reply_and_close({piece(std::make_shared<const std::string>(response_head(
                         200, png ? "image/png" : "image/jpeg", image->size(), headers))),
                     piece(std::move(image))});
  }

  void start_raw_stream() {
    const auto query = parse_query(target_.query);
    if (!query) return reply_and_close(error_response(400));
    const auto it = query->find("format");
    const auto format = parse_frame_format(it == query->end() ? "jpeg" : it->second);
    if (!format || *format == FrameFormat::None) return reply_and_close(error_response(400));
    start_stream(Carrier::Raw, *format, false);
  }

  // An HTTP stream: MJPEG parts, raw frames or audio chunks, until the viewer hangs up.
  void start_stream(Carrier carrier, FrameFormat format, bool audio) {
    state_ = State::Streaming;
    carrier_ = carrier;
    std::string type;
    if (carrier == Carrier::Mjpeg)
      type = "multipart/x-mixed-replace; boundary=" + std::string(kBoundary);
    else if (audio)
      type = "application/x-vagus-audio";
    else
      type = std::string("application/x-vagus-frames\r\nX-Vagus-Format: ") + format_name(format);
    send(Pending{{piece(std::make_shared<const std::string>(
                     "HTTP/1.1 200 OK\r\nContent-Type: " + type +
                     "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n"))},
                 Sends::Other});
    subscribe(carrier == Carrier::Mjpeg ? "mjpeg" : audio ? "audio" : "raw", format, audio);
    watch_for_close();
  }

  // Joins the viewers: publish() prepares what this connection takes from now on.
  void subscribe(const char* kind, FrameFormat format, bool audio) {
    if (format == FrameFormat::None && !audio) return;
    format_ = format;
    stats_.id = id_;
    stats_.kind = kind;
    stats_.format = format_name(format);
    stats_.audio = audio;
    if (format != FrameFormat::None && server_->options.viewer_send_buffer_bytes > 0) {
      boost::system::error_code ignored;
      lowest().set_option(asio::socket_base::send_buffer_size(
                              static_cast<int>(server_->options.viewer_send_buffer_bytes)),
                          ignored);
    }
    if (carrier_ == Carrier::Mjpeg) server_->mjpeg_viewers.fetch_add(1);
    else if (format == FrameFormat::Jpeg) server_->jpeg_takers.fetch_add(1);
    else if (format == FrameFormat::Rgba) server_->rgba_takers.fetch_add(1);
    if (audio) server_->audio_listeners.fetch_add(1);
    server_->viewers[id_] = weak_from_this();
    subscribed_ = true;
    server_->update_viewer(stats_);
  }

  void unsubscribe() {
    if (!subscribed_) return;
    subscribed_ = false;
    server_->viewers.erase(id_);
    if (carrier_ == Carrier::Mjpeg) server_->mjpeg_viewers.fetch_sub(1);
    else if (format_ == FrameFormat::Jpeg) server_->jpeg_takers.fetch_sub(1);
    else if (format_ == FrameFormat::Rgba) server_->rgba_takers.fetch_sub(1);
    if (stats_.audio) server_->audio_listeners.fetch_sub(1);
    server_->remove_viewer(id_);
  }

  // Viewers and POST /bml clients send nothing more after their request: bytes are ignored,
  // an error or end of stream means the client went away.
  void watch_for_close() {
    auto self = shared_from_this();
    read_pending_ = true;
    socket_.async_read_some(asio::buffer(scratch_), [self](boost::system::error_code ec, std::size_t) {
      if (!self->read_done(ec)) return;
      // A POST /bml client may half-close after its body; its answer is still due.
      // With no read pending nothing else holds the connection: it holds itself until closed.
      if (ec == asio::error::eof && self->state_ == State::Waiting) {
        self->self_ = self;
        return;
      }
      if (ec) return self->close();
      self->watch_for_close();
    });
  }

  // The body goes to the hook unchanged: a BML document or <?vagus ...?> instructions alike.
  void start_bml() {
    if (!server_->hooks.perform_bml) return reply_and_close(error_response(503));
    std::string body = std::move(request_.body());
    if (body.empty()) return reply_and_close(error_response(400));
    state_ = State::Waiting;
    arm_timer(timer_, server_->options.bml_timeout_s, [](Connection& c) {
      if (c.state_ == State::Waiting) c.finish_bml(504);
    });
    server_->hooks.perform_bml(std::move(body), "http:" + std::to_string(id_),
                               feedback_callback(false));
    watch_for_close();  // keeps the connection alive while the block runs; notices a hang-up
  }

  // The hook may call back from any thread after the connection, or the server, is gone: it
  // then reaches nothing (the server's I/O context is only used while the server exists).
  FeedbackCallback feedback_callback(bool websocket) {
    std::weak_ptr<Connection> weak = shared_from_this();
    std::weak_ptr<HttpServer::Impl> server = server_;
    return [weak, server, websocket](std::vector<std::string> lines, bool done) {
      auto impl = server.lock();
      if (!impl || impl->stopped) return;
      asio::post(impl->io, [weak, lines = std::move(lines), done, websocket]() mutable {
        auto c = weak.lock();
        if (!c) return;
        if (websocket) {
          for (auto& line : lines) {
            if (c->state_ != State::WebSocket) return;
            c->send_ws_text(std::move(line));
          }
          return;
        }
        if (c->state_ != State::Waiting) return;
        for (auto& line : lines) c->add_feedback(line);
        if (done) c->finish_bml(200);
      });
    };
  }

  // The POST answer holds at most max_bml_answer_bytes of feedback: the rest is counted and
  // said in a last line.
  void add_feedback(const std::string& line) {
    if (left_out_ == 0 && feedback_.size() + line.size() + 1 <= server_->options.max_bml_answer_bytes) {
      feedback_ += line;
      feedback_ += '\n';
    } else {
      ++left_out_;
    }
  }

  void finish_bml(int status) {
    timer_.cancel();
    if (left_out_ > 0)
      feedback_ += "<warningFeedback xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"\" "
                   "type=\"CANNOT_CREATE_BEHAVIOR\">http: answer truncated at " +
                   std::to_string(server_->options.max_bml_answer_bytes) +
                   " bytes (max_bml_answer_bytes): " + std::to_string(left_out_) +
                   " feedback lines left out</warningFeedback>\n";
    reply_and_close(response(status, "text/xml; charset=utf-8", feedback_));
  }

  void start_websocket() {
    const auto& r = request_;
    auto header = [&](bhttp::field f) { return r[f]; };
    // What Beast's handshake checks, answered here so that every refusal has this server's
    // form (RFC 6455 4.2.1: version 1.1, the upgrade tokens, a key, a Host).
    if (r.version() != 11 ||
        !bhttp::token_list{header(bhttp::field::upgrade)}.exists("websocket") ||
        !bhttp::token_list{header(bhttp::field::connection)}.exists("upgrade") ||
        header(bhttp::field::sec_websocket_key).empty() ||
        header(bhttp::field::sec_websocket_key).size() > kWsMaxKeyChars)
      return reply_and_close(error_response(400));
    if (sv(header(bhttp::field::sec_websocket_version)) != "13")
      return reply_and_close(error_response(426, "Sec-WebSocket-Version: 13\r\n"));
    if (r.count(bhttp::field::host) == 0) return reply_and_close(error_response(400));
    // RFC 6455 4.1: a client waits for the handshake's answer before it sends frames.
    if (inbuf_.size() > 0) return reply_and_close(error_response(400));
    // The channels: ?state=N&frames=jpeg|rgba&audio=1 (docs/HTTP.md). A bad value is 400.
    const auto query = parse_query(target_.query);
    if (!query) return reply_and_close(error_response(400));
    auto value = [&](const char* name) {
      const auto it = query->find(name);
      return it == query->end() ? std::string() : it->second;
    };
    double state_rate = 0.0;
    if (const std::string rate = value("state"); !rate.empty()) {
      auto [end, err] = std::from_chars(rate.data(), rate.data() + rate.size(), state_rate);
      if (err != std::errc() || end != rate.data() + rate.size() || !(state_rate >= 0.0))
        return reply_and_close(error_response(400));
      state_rate = std::min(state_rate, server_->options.ws_max_state_rate);
    }
    const auto frames = parse_frame_format(value("frames"));
    const std::string audio = value("audio");
    if (!frames || !(audio.empty() || audio == "0" || audio == "1"))
      return reply_and_close(error_response(400));
    state_ = State::Upgrading;
    ws_.emplace(std::move(socket_));
    configure_websocket(*ws_, server_->options.ws_max_message_bytes);
    auto self = shared_from_this();
    ws_->async_accept(request_, [self, frames = *frames, audio = audio == "1",
                                 state_rate](boost::system::error_code ec) {
      if (self->state_ != State::Upgrading) return;
      if (ec) return self->close();
      self->on_ws_open(frames, audio, state_rate);
    });
  }

  void on_ws_open(FrameFormat frames, bool audio, double state_rate) {
    state_ = State::WebSocket;
    websocket_ = true;
    server_->websockets[id_] = weak_from_this();
    {
      std::lock_guard lock(server_->stats_mutex);
      ++server_->stats_.websockets;
    }
    carrier_ = Carrier::Ws;
    subscribe("ws", frames, audio);
    send_status();
    schedule_ws_status();
    if (state_rate > 0.0 && server_->hooks.state_json) {
      state_period_ = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(1.0 / state_rate));
      state_timer_.expires_after(std::chrono::steady_clock::duration::zero());
      wait_timer(state_timer_, &Connection::on_state_tick);
    }
    ws_read();
    watch_ws_close();
  }

  // Beast's closing handshake (after a close from either side or a protocol error) waits for
  // the peer to hang up, with no time limit of its own: once the stream has stopped being
  // open for a whole period, it is closed here, within kLingerSeconds.
  void watch_ws_close() {
    arm_timer(watch_timer_, kLingerSeconds / 2, [](Connection& c) {
      if (c.state_ != State::WebSocket) return;
      if (!c.ws_->is_open()) {
        if (c.closing_seen_) return c.close();
        c.closing_seen_ = true;
      }
      c.watch_ws_close();
    });
  }

  void send_status() {
    if (status_pending_) return;  // the one still unsent will be as fresh
    auto j = server_->status_object();
    j["type"] = "status";
    status_pending_ = true;
    send_ws_text(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), Sends::Status);
  }

  void schedule_ws_status() {
    arm_timer(timer_, server_->options.ws_status_interval_s, [](Connection& c) {
      if (c.state_ != State::WebSocket) return;
      c.send_status();
      c.schedule_ws_status();
    });
  }

  // State messages keep their rate on the steady clock (no drift from handler latency). A
  // snapshot supersedes the last: while one is still unsent the next is skipped, so a slow
  // client gets fewer, never stale ones queued.
  static void on_state_tick(Connection& c) {
    if (c.state_ != State::WebSocket) return;
    if (!c.state_pending_) {
      if (auto message = c.server_->state_message()) {
        c.state_pending_ = true;
        c.send_ws_text(std::move(*message), Sends::State);
      }
    }
    const auto now = std::chrono::steady_clock::now();
    auto next = c.state_timer_.expiry() + c.state_period_;
    if (next < now) next = now + c.state_period_;  // fell behind: restart, no burst
    c.state_timer_.expires_at(next);
    c.wait_timer(c.state_timer_, &Connection::on_state_tick);
  }

  // One message at a time. Beast answers pings and closes, and fails the connection on a
  // protocol error (1002), invalid UTF-8 in a text message (1007) or a message over
  // ws_max_message_bytes (1009), before this handler sees the error.
  void ws_read() {
    auto self = shared_from_this();
    ws_->async_read(ws_in_, [self](boost::system::error_code ec, std::size_t) {
      if (self->state_ != State::WebSocket) return;
      if (ec) return self->close();
      std::string message = beast::buffers_to_string(self->ws_in_.data());
      self->ws_in_.consume(self->ws_in_.size());
      // One message is one submission, passed unchanged (BML or <?vagus ...?>).
      if (self->server_->hooks.perform_bml && !message.empty())
        self->server_->hooks.perform_bml(std::move(message), "ws:" + std::to_string(self->id_),
                                         self->feedback_callback(true));
      if (self->state_ == State::WebSocket) self->ws_read();
    });
  }

  void reply_and_close(Bytes data) { reply_and_close(std::vector<Piece>{piece(std::move(data))}); }

  void reply_and_close(std::vector<Piece> pieces) {
    if (state_ == State::Closed || state_ == State::Closing) return;
    state_ = State::Closing;
    timer_.cancel();
    state_timer_.cancel();
    unsubscribe();  // nothing more is offered to a closing connection
    // A client that does not read its answer does not hold the connection.
    arm_timer(timer_, server_->options.answer_timeout_s, [](Connection& c) { c.close(); });
    send(Pending{std::move(pieces), Sends::Other});
  }

  // Queues a write. Bytes other than frames and audio count against max_output_bytes while
  // the connection streams (a one-off answer has its own bound): beyond it, it is closed.
  void send(Pending p) {
    if (state_ == State::Closed) return;
    if (p.kind != Sends::Image && p.kind != Sends::Audio && state_ != State::Closing) {
      for (const auto& piece : p.pieces) p.counted += piece.buffer.size();
      queued_output_ += p.counted;
      if (queued_output_ > server_->options.max_output_bytes) {
        {
          std::lock_guard lock(server_->stats_mutex);
          ++server_->stats_.outputOverflows;
        }
        return close();
      }
    }
    out_.push_back(std::move(p));
    if (out_.size() == 1) write_next();
  }

  void write_next() {
    auto self = shared_from_this();
    std::vector<asio::const_buffer> buffers;
    buffers.reserve(out_.front().pieces.size());
    for (const auto& p : out_.front().pieces) buffers.push_back(p.buffer);
    auto done = [self](boost::system::error_code ec, std::size_t) {
      if (self->state_ == State::Closed) return;
      if (ec) return self->close();
      self->written();
    };
    if (ws_) {
      ws_->text(out_.front().text);
      ws_->async_write(buffers, std::move(done));
    } else {
      asio::async_write(socket_, buffers, std::move(done));
    }
  }

  void written() {
    Pending& p = out_.front();
    queued_output_ -= p.counted;
    switch (p.kind) {
      case Sends::Image:
        --frames_queued_;
        ++stats_.framesSent;
        server_->update_viewer(stats_);
        break;
      case Sends::Audio:
        audio_queued_ -= p.bytes;
        ++stats_.audioSent;
        server_->update_viewer(stats_);
        break;
      case Sends::State: state_pending_ = false; break;
      case Sends::Status: status_pending_ = false; break;
      case Sends::Other: break;
    }
    out_.pop_front();
    if (!out_.empty()) return write_next();
    if (state_ == State::Closing) linger_close();
  }

  // Sec-WebSocket-Key is base64 of 16 bytes: 24 characters (Beast refuses longer ones).
  static constexpr std::size_t kWsMaxKeyChars = 24;

  std::shared_ptr<HttpServer::Impl> server_;
  tcp::socket socket_;  // until the upgrade; then the WebSocket's next layer
  std::optional<WsStream<tcp::socket>> ws_;
  asio::steady_timer timer_;        // request timeout, BML timeout, status interval, linger
  asio::steady_timer state_timer_;  // /ws state messages
  asio::steady_timer watch_timer_;  // /ws: a closing WebSocket's time limit
  bool closing_seen_ = false;
  beast::flat_buffer inbuf_;        // request bytes not yet taken by the reader
  std::optional<RequestReader> reader_;
  std::array<char, 4096> scratch_{};
  std::uint64_t id_;
  State state_ = State::Reading;
  Request request_;
  Target target_;
  std::string cookie_;  // a Set-Cookie line for page answers, when the token came by query
  std::string feedback_;
  std::size_t left_out_ = 0;  // POST feedback lines beyond max_bml_answer_bytes
  std::deque<Pending> out_;
  std::size_t queued_output_ = 0;  // bytes counted against max_output_bytes, unwritten
  bool websocket_ = false;
  bool read_pending_ = false;  // asio allows one read at a time on a socket
  bool peer_gone_ = false;
  std::shared_ptr<Connection> self_;  // set only while a half-closed POST /bml waits
  // Frames and audio (a viewer, a listener or a /ws socket that asked for them).
  bool subscribed_ = false;
  Carrier carrier_ = Carrier::Raw;
  FrameFormat format_ = FrameFormat::None;
  ViewerStats stats_;
  std::size_t frames_queued_ = 0;
  std::size_t audio_queued_ = 0;  // bytes of audio chunks not yet written
  // /ws state and status messages: at most one of each unsent.
  std::chrono::steady_clock::duration state_period_{};
  bool state_pending_ = false, status_pending_ = false;
  beast::flat_buffer ws_in_;
};

void HttpServer::Impl::start_accept() {
  auto self = shared_from_this();
  acceptor.async_accept([self](boost::system::error_code ec, asio::ip::tcp::socket socket) {
    if (self->stopped) return;
    if (!ec) {
      bool refuse = false;
      {
        std::lock_guard lock(self->stats_mutex);
        refuse = self->stats_.connections >= self->options.max_connections;
        if (refuse) ++self->stats_.refused;
        else ++self->stats_.connections;
      }
      if (refuse) {
        // Answered with a blocking write: the 503 is small and the socket is fresh.
        boost::system::error_code ignored;
        const Bytes busy = error_response(503);
        asio::write(socket, asio::buffer(*busy), ignored);
        socket.close(ignored);
      } else {
        const std::uint64_t id = self->next_id++;
        auto c = std::make_shared<Connection>(self, std::move(socket), id);
        self->connections[id] = c;
        c->start();
      }
    }
    self->start_accept();
  });
}

void HttpServer::Impl::on_publish(const PublishedFrame& frame) {
  for (auto it = viewers.begin(); it != viewers.end();) {
    auto c = it->second.lock();
    ++it;  // offer_frame may close the viewer, which erases its entry
    if (c) c->offer_frame(frame);
  }
}

void HttpServer::Impl::on_audio(const PublishedAudio& audio) {
  for (auto it = viewers.begin(); it != viewers.end();) {
    auto c = it->second.lock();
    ++it;
    if (c) c->offer_audio(audio);
  }
}

void HttpServer::Impl::update_viewer(const ViewerStats& viewer) {
  std::lock_guard lock(stats_mutex);
  auto& v = stats_.viewers;
  auto it = std::find_if(v.begin(), v.end(),
                         [&](const ViewerStats& s) { return s.id == viewer.id; });
  if (it == v.end()) v.push_back(viewer);
  else *it = viewer;
}

void HttpServer::Impl::remove_viewer(std::uint64_t id) {
  std::lock_guard lock(stats_mutex);
  auto& v = stats_.viewers;
  v.erase(std::remove_if(v.begin(), v.end(), [&](const ViewerStats& s) { return s.id == id; }),
          v.end());
}

nlohmann::json HttpServer::Impl::status_object() {
  nlohmann::json daemon = nullptr;
  if (hooks.status_json) {
    daemon = nlohmann::json::parse(hooks.status_json(), nullptr, false);
    if (daemon.is_discarded()) daemon = nullptr;
  }
  nlohmann::json http;
  {
    std::lock_guard lock(stats_mutex);
    http["connections"] = stats_.connections;
    http["requests"] = stats_.requests;
    http["refusedConnections"] = stats_.refused;
    http["framesPublished"] = stats_.framesPublished;
    http["framesEncoded"] = stats_.framesEncoded;
    http["framesSkipped"] = stats_.framesSkipped;
    http["audioPublished"] = stats_.audioPublished;
    http["audioRefused"] = stats_.audioRefused;
    http["websockets"] = stats_.websockets;
    http["outputOverflows"] = stats_.outputOverflows;
    http["refusedRequests"] = stats_.refusedRequests;
    http["viewers"] = nlohmann::json::array();
    for (const auto& v : stats_.viewers)
      http["viewers"].push_back({{"id", v.id},
                                 {"kind", v.kind},
                                 {"format", v.format},
                                 {"audio", v.audio},
                                 {"framesSent", v.framesSent},
                                 {"framesDropped", v.framesDropped},
                                 {"audioSent", v.audioSent},
                                 {"audioDropped", v.audioDropped}});
  }
  http["port"] = bound_port;
  return nlohmann::json{{"daemon", daemon}, {"http", http}};
}

std::optional<std::string> HttpServer::Impl::state_message() {
  if (!hooks.state_json) return std::nullopt;
  std::string json = hooks.state_json();
  // The daemon's snapshot changes at its own rate: several sockets, or a socket faster than
  // it, get the same text, checked and wrapped once.
  if (json == last_state_in) return last_state_out;
  auto j = nlohmann::json::parse(json, nullptr, false);
  last_state_in = std::move(json);
  if (!j.is_object()) {
    last_state_out.reset();
  } else {
    j["type"] = "state";
    last_state_out = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  }
  return last_state_out;
}

HttpServer::HttpServer(asio::io_context& io, HttpHooks hooks, HttpOptions options)
    : impl_(std::make_shared<Impl>(io, std::move(hooks), std::move(options))) {
  auto& o = impl_->options;
  o.jpeg_quality = std::clamp(o.jpeg_quality, 1, 100);
  o.png_compression = std::clamp(o.png_compression, 0, 9);
  o.viewer_queue_frames = std::max<std::size_t>(1, o.viewer_queue_frames);
  o.max_header_bytes = std::max<std::size_t>(256, o.max_header_bytes);
  if (!(o.ws_max_state_rate > 0.0)) o.ws_max_state_rate = kDefaultWsMaxStateRate;
  const asio::ip::tcp::endpoint endpoint(asio::ip::make_address(o.bind), o.port);
  impl_->acceptor.open(endpoint.protocol());
  impl_->acceptor.set_option(asio::ip::tcp::acceptor::reuse_address(true));
  impl_->acceptor.bind(endpoint);
  impl_->acceptor.listen();
  impl_->bound_port = impl_->acceptor.local_endpoint().port();
  impl_->start_accept();
}

HttpServer::~HttpServer() { stop(); }

std::uint16_t HttpServer::port() const { return impl_->bound_port; }

void HttpServer::publish(const HttpFrame& frame) {
  Impl& impl = *impl_;
  {
    std::lock_guard lock(impl.stats_mutex);
    ++impl.stats_.framesPublished;
  }
  const bool mjpeg = impl.mjpeg_viewers.load() > 0;
  const bool jpeg = mjpeg || impl.jpeg_takers.load() > 0;
  const bool rgba = impl.rgba_takers.load() > 0;
  if (!jpeg && !rgba) return;
  if (!vagus::valid_rgba(frame.pixels(), frame.width, frame.height, nullptr)) return;
  if (impl.publish_backlog.load() >= kPublishBacklogFrames) {
    std::lock_guard lock(impl.stats_mutex);
    ++impl.stats_.framesSkipped;
    return;
  }
  const auto w = static_cast<std::uint32_t>(frame.width);
  const auto h = static_cast<std::uint32_t>(frame.height);
  auto head = [&](RawFrameFormat format, std::size_t payload) {
    const auto header = encode_raw_frame_header(format, w, h, frame.time, frame.sequence, payload);
    return blob({header.begin(), header.end()});
  };
  auto out = std::make_shared<PublishedFrame>();
  if (jpeg) {
    // A /frame.jpg of this very frame may have been asked for already.
    out->jpeg = impl.cached_jpeg(frame);
    if (!out->jpeg) {
      auto data = vagus::encode_jpeg(frame.pixels(), frame.width, frame.height,
                                     impl.options.jpeg_quality, nullptr);
      if (!data.empty()) {
        out->jpeg = blob(std::move(data));
        impl.keep_jpeg(frame, out->jpeg);
        std::lock_guard lock(impl.stats_mutex);
        ++impl.stats_.framesEncoded;
      }
    }
    if (out->jpeg) {
      const std::size_t size = out->jpeg->size();
      if (mjpeg)
        out->mjpeg_head = std::make_shared<const std::string>(
            "--" + std::string(kBoundary) + "\r\nContent-Type: image/jpeg\r\nContent-Length: " +
            std::to_string(size) + "\r\nX-Vagus-Sequence: " + std::to_string(frame.sequence) +
            "\r\nX-Vagus-Time: " + format_time(frame.time) + "\r\n\r\n");
      out->raw_jpeg_head = head(RawFrameFormat::Jpeg, size);
    }
  }
  if (rgba) {
    out->rgba = frame.rgba;  // the shared pixels themselves
    out->raw_rgba_head = head(RawFrameFormat::Rgba8, out->rgba->size());
  }
  if (!out->jpeg && !out->rgba) return;
  impl.publish_backlog.fetch_add(1);
  std::weak_ptr<Impl> weak = impl_;
  asio::post(impl.io, [weak, out] {
    auto self = weak.lock();
    if (!self) return;
    self->publish_backlog.fetch_sub(1);
    if (!self->stopped) self->on_publish(*out);
  });
}

void HttpServer::publish_audio(const HttpAudioChunk& chunk) {
  Impl& impl = *impl_;
  const bool valid = chunk.channels >= 1 && chunk.channels <= kMaxAudioChannels &&
                     chunk.sampleRate >= 1 && chunk.sampleRate <= kMaxAudioSampleRate &&
                     chunk.samples.size() % static_cast<std::size_t>(chunk.channels) == 0 &&
                     chunk.samples.size() / static_cast<std::size_t>(chunk.channels) <=
                         kMaxAudioChunkFrames;
  {
    std::lock_guard lock(impl.stats_mutex);
    ++(valid ? impl.stats_.audioPublished : impl.stats_.audioRefused);
  }
  if (!valid) return;
  const std::uint64_t sequence = impl.audio_sequence.fetch_add(1) + 1;
  if (impl.audio_listeners.load() == 0) return;
  auto message = encode_audio_chunk(chunk.sampleRate, chunk.channels, chunk.start, sequence,
                                    chunk.samples);
  if (message.empty()) return;
  auto out = std::make_shared<PublishedAudio>();
  out->message = blob(std::move(message));
  std::weak_ptr<Impl> weak = impl_;
  asio::post(impl.io, [weak, out] {
    if (auto self = weak.lock(); self && !self->stopped) self->on_audio(*out);
  });
}

HttpStats HttpServer::stats() const {
  std::lock_guard lock(impl_->stats_mutex);
  return impl_->stats_;
}

void HttpServer::stop() {
  if (impl_->stopped) return;
  impl_->stopped = true;
  boost::system::error_code ignored;
  impl_->acceptor.close(ignored);
  std::vector<std::shared_ptr<Connection>> open;
  for (auto& [id, weak] : impl_->connections)
    if (auto c = weak.lock()) open.push_back(c);
  for (auto& c : open) c->close();
}

}  // namespace vagus::http
