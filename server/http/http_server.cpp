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

#include <nlohmann/json.hpp>

#include "vagus/http/audio_chunk.h"
#include "vagus/image_io.h"
#include "vagus/http/raw_frame.h"
#include "vagus/http/websocket.h"

namespace vagus::http {
namespace {

constexpr std::string_view kBoundary = "vagusframe";
// After the last answer byte, how long a closing connection waits for the peer to hang up.
constexpr double kLingerSeconds = 1.0;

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
  Blob raw_jpeg_head, raw_rgba_head; // VGFR headers
  Blob ws_jpeg_head, ws_rgba_head;   // a WebSocket binary frame header + the VGFR header
};

struct PublishedAudio {
  Blob message;  // VGAU header + samples
  Blob ws_head;  // a WebSocket binary frame header for it
};

// What a /stream.raw viewer or a /ws socket takes of each frame.
enum class FrameFormat { None, Jpeg, Rgba };

const char* format_name(FrameFormat f) {
  return f == FrameFormat::Jpeg ? "jpeg" : f == FrameFormat::Rgba ? "rgba" : "";
}

// %XX decoding of a path or a query part; nullopt for a malformed escape or a NUL byte.
std::optional<std::string> percent_decode(std::string_view s, bool plus_is_space) {
  std::string out;
  out.reserve(s.size());
  auto hexval = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  for (std::size_t i = 0; i < s.size(); ++i) {
    char c = s[i];
    if (c == '%') {
      if (i + 2 >= s.size()) return std::nullopt;
      const int hi = hexval(s[i + 1]), lo = hexval(s[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      c = static_cast<char>(hi * 16 + lo);
      i += 2;
    } else if (c == '+' && plus_is_space) {
      c = ' ';
    }
    if (c == '\0') return std::nullopt;
    out += c;
  }
  return out;
}

// key=value pairs of a query string (the last of a repeated key wins); nullopt: malformed.
std::optional<std::map<std::string, std::string>> parse_query(std::string_view q) {
  std::map<std::string, std::string> out;
  while (!q.empty()) {
    const auto amp = q.find('&');
    const std::string_view part = q.substr(0, amp);
    q = amp == std::string_view::npos ? std::string_view() : q.substr(amp + 1);
    if (part.empty()) continue;
    const auto eq = part.find('=');
    auto key = percent_decode(part.substr(0, eq), true);
    auto value = percent_decode(
        eq == std::string_view::npos ? std::string_view() : part.substr(eq + 1), true);
    if (!key || !value) return std::nullopt;
    out[*key] = *value;
  }
  return out;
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

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

const char* reason(int status) {
  switch (status) {
    case 101: return "Switching Protocols";
    case 200: return "OK";
    case 400: return "Bad Request";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 411: return "Length Required";
    case 413: return "Content Too Large";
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

struct Request {
  std::string method, target, version;
  std::string query;  // after '?', still %-encoded
  std::multimap<std::string, std::string> headers;  // names lower-cased
  std::string header(const std::string& name) const {
    auto it = headers.find(name);
    return it == headers.end() ? std::string() : it->second;
  }
};

// Parses the request line and headers (up to and including the blank line). nullopt: 400.
std::optional<Request> parse_request(std::string_view head) {
  Request req;
  auto eol = head.find("\r\n");
  if (eol == std::string_view::npos) return std::nullopt;
  std::string_view line = head.substr(0, eol);
  const auto sp1 = line.find(' ');
  const auto sp2 = sp1 == std::string_view::npos ? sp1 : line.find(' ', sp1 + 1);
  if (sp1 == std::string_view::npos || sp2 == std::string_view::npos ||
      line.find(' ', sp2 + 1) != std::string_view::npos)
    return std::nullopt;
  req.method = std::string(line.substr(0, sp1));
  req.target = std::string(line.substr(sp1 + 1, sp2 - sp1 - 1));
  req.version = std::string(line.substr(sp2 + 1));
  if (req.method.empty() || req.target.empty() || req.target.front() != '/') return std::nullopt;
  for (char c : req.method)
    if (!std::isupper(static_cast<unsigned char>(c))) return std::nullopt;
  if (req.version.rfind("HTTP/", 0) != 0) return std::nullopt;
  head.remove_prefix(eol + 2);
  while (true) {
    eol = head.find("\r\n");
    if (eol == std::string_view::npos) return std::nullopt;
    line = head.substr(0, eol);
    head.remove_prefix(eol + 2);
    if (line.empty()) break;
    const auto colon = line.find(':');
    if (colon == std::string_view::npos || colon == 0) return std::nullopt;
    req.headers.emplace(lower(line.substr(0, colon)), std::string(trim(line.substr(colon + 1))));
  }
  if (auto q = req.target.find('?'); q != std::string::npos) {
    req.query = req.target.substr(q + 1);
    req.target.resize(q);
  }
  return req;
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
  std::string status_body() { return status_object().dump(); }
  std::optional<std::string> state_message();
  void update_viewer(const ViewerStats& v);
  void remove_viewer(std::uint64_t id);
};

class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(std::shared_ptr<HttpServer::Impl> server, asio::ip::tcp::socket socket,
             std::uint64_t id)
      : server_(std::move(server)), socket_(std::move(socket)), timer_(server_->io),
        state_timer_(server_->io), inbuf_(server_->options.max_header_bytes), id_(id) {}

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
    auto self = shared_from_this();
    read_pending_ = true;
    asio::async_read_until(socket_, inbuf_, "\r\n\r\n", [self](boost::system::error_code ec, std::size_t n) {
      if (self->read_done(ec)) self->on_head(ec, n);
    });
  }

  void close() {
    if (state_ == State::Closed) return;
    state_ = State::Closed;
    timer_.cancel();
    state_timer_.cancel();
    auto keep = std::move(self_);  // released when close() returns
    boost::system::error_code ignored;
    socket_.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
    socket_.close(ignored);
    unsubscribe();
    if (websocket_) {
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
      p.kind = Sends::Frame;
      switch (carrier_) {
        case Carrier::Mjpeg:
          p.pieces = {piece(f.mjpeg_head), piece(payload), piece(crlf())};
          break;
        case Carrier::Raw:
          p.pieces = {piece(format_ == FrameFormat::Jpeg ? f.raw_jpeg_head : f.raw_rgba_head),
                      piece(payload)};
          break;
        case Carrier::Ws:
          p.pieces = {piece(format_ == FrameFormat::Jpeg ? f.ws_jpeg_head : f.ws_rgba_head),
                      piece(payload)};
          break;
      }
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
      if (carrier_ == Carrier::Ws) p.pieces.push_back(piece(a.ws_head));
      p.pieces.push_back(piece(a.message));
      audio_queued_ += bytes;
      send(std::move(p));
    }
    server_->update_viewer(stats_);
  }

  void send_ws_text(std::string_view text, bool status = false) {
    auto frame = websocket_frame(WsOpcode::Text, text);
    send(Pending{{piece(blob(std::move(frame)))}, status ? Sends::Status : Sends::Other});
  }

 private:
  enum class State { Reading, Waiting, Streaming, WebSocket, Closing, Closed };
  // How frames reach this connection: MJPEG parts, raw VGFR frames, WebSocket messages.
  enum class Carrier { Mjpeg, Raw, Ws };
  // What a queued write is, for the bookkeeping once it is written.
  enum class Sends { Other, Frame, Audio, State, Status };
  struct Pending {
    std::vector<Piece> pieces;
    Sends kind = Sends::Other;
    std::size_t bytes = 0;  // an audio chunk's message size
  };

  static Bytes crlf() {
    static const Bytes kCrlf = std::make_shared<const std::string>("\r\n");
    return kCrlf;
  }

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

  // Every read handler starts here: false when the connection is closing or closed (a closing
  // one goes on draining), true when the handler should go on.
  bool read_done(boost::system::error_code ec) {
    read_pending_ = false;
    if (state_ == State::Closed) return false;
    if (state_ == State::Closing) {
      if (ec && ec != asio::error::not_found) peer_gone();
      else drain();
      return false;
    }
    return true;
  }

  // Reads and discards until the peer closes (or the linger timer fires): closing a socket
  // with unread input makes the kernel send RST, which can destroy the answer in flight
  // (a 413 to a client still sending its body).
  void drain() {
    if (read_pending_ || state_ == State::Closed) return;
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
    if (peer_gone_) return close();
    boost::system::error_code ignored;
    socket_.shutdown(asio::ip::tcp::socket::shutdown_send, ignored);
    arm_timer(timer_, kLingerSeconds, [](Connection& c) { c.close(); });
    drain();
  }

  void on_head(boost::system::error_code ec, std::size_t n) {
    if (ec == asio::error::not_found) return reply_and_close(error_response(431));
    if (ec) return close();
    std::string head(asio::buffers_begin(inbuf_.data()), asio::buffers_begin(inbuf_.data()) + n);
    inbuf_.consume(n);
    auto req = parse_request(head);
    if (!req) return reply_and_close(error_response(400));
    if (req->version != "HTTP/1.1" && req->version != "HTTP/1.0")
      return reply_and_close(error_response(505));
    request_ = std::move(*req);
    {
      std::lock_guard lock(server_->stats_mutex);
      ++server_->stats_.requests;
    }
    if (!request_.header("transfer-encoding").empty())
      return reply_and_close(error_response(411));
    std::uint64_t length = 0;
    if (auto cl = request_.header("content-length"); !cl.empty()) {
      auto [end, err] = std::from_chars(cl.data(), cl.data() + cl.size(), length);
      if (err != std::errc() || end != cl.data() + cl.size())
        return reply_and_close(error_response(400));
    }
    if (length > server_->options.max_body_bytes) return reply_and_close(error_response(413));
    // What the header read already took of the body stays in inbuf_; read the rest into it.
    const std::size_t have = inbuf_.size();
    if (have >= length) return on_body(length);
    body_buf_.resize(length - have);
    auto self = shared_from_this();
    read_pending_ = true;
    asio::async_read(socket_, asio::buffer(body_buf_),
                     [self, length](boost::system::error_code e, std::size_t) {
                       if (!self->read_done(e)) return;
                       if (e) return self->close();
                       self->on_body(length);
                     });
  }

  void on_body(std::uint64_t length) {
    std::string body(asio::buffers_begin(inbuf_.data()), asio::buffers_end(inbuf_.data()));
    inbuf_.consume(inbuf_.size());
    body.append(body_buf_.begin(), body_buf_.end());
    body_buf_.clear();
    body.resize(std::min<std::size_t>(body.size(), length));
    timer_.cancel();
    route(std::move(body));
  }

  void route(std::string body) {
    const std::string& t = request_.target;
    const std::string& m = request_.method;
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
                                 "<img src=\"/stream.mjpg\" alt=\"live face\">\n"));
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
      if (only("POST")) start_bml(std::move(body));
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
    const StaticFile f = load_static(server_->options.web_root, request_.target,
                                     server_->options.max_static_file_bytes);
    if (f.status != 200) return reply_and_close(error_response(f.status));
    reply_and_close(response(200, f.type, f.body, "X-Content-Type-Options: nosniff\r\n"));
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
    const auto query = parse_query(request_.query);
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
      socket_.set_option(asio::socket_base::send_buffer_size(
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
  void start_bml(std::string body) {
    if (!server_->hooks.perform_bml) return reply_and_close(error_response(503));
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
          if (c->state_ == State::WebSocket)
            for (const auto& line : lines) c->send_ws_text(line);
          return;
        }
        if (c->state_ != State::Waiting) return;
        for (auto& line : lines) {
          c->feedback_ += line;
          c->feedback_ += '\n';
        }
        if (done) c->finish_bml(200);
      });
    };
  }

  void finish_bml(int status) {
    timer_.cancel();
    reply_and_close(response(status, "text/xml; charset=utf-8", feedback_));
  }

  void start_websocket() {
    const std::string key = request_.header("sec-websocket-key");
    if (lower(request_.header("upgrade")) != "websocket" ||
        lower(request_.header("connection")).find("upgrade") == std::string::npos ||
        key.empty())
      return reply_and_close(error_response(400));
    if (request_.header("sec-websocket-version") != "13")
      return reply_and_close(error_response(426, "Sec-WebSocket-Version: 13\r\n"));
    // The channels: ?state=N&frames=jpeg|rgba&audio=1 (docs/HTTP.md). A bad value is 400.
    const auto query = parse_query(request_.query);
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
    state_ = State::WebSocket;
    websocket_ = true;
    server_->websockets[id_] = weak_from_this();
    {
      std::lock_guard lock(server_->stats_mutex);
      ++server_->stats_.websockets;
    }
    send(Pending{{piece(std::make_shared<const std::string>(
                     "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\n"
                     "Connection: Upgrade\r\nSec-WebSocket-Accept: " +
                     websocket_accept_key(key) + "\r\n\r\n"))},
                 Sends::Other});
    carrier_ = Carrier::Ws;
    subscribe("ws", *frames, audio == "1");
    send_status();
    schedule_ws_status();
    if (state_rate > 0.0 && server_->hooks.state_json) {
      state_period_ = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(1.0 / state_rate));
      state_timer_.expires_after(std::chrono::steady_clock::duration::zero());
      wait_timer(state_timer_, &Connection::on_state_tick);
    }
    // Bytes that came after the handshake are the first frames.
    ws_in_.assign(asio::buffers_begin(inbuf_.data()), asio::buffers_end(inbuf_.data()));
    inbuf_.consume(inbuf_.size());
    ws_read();
  }

  void send_status() {
    if (status_pending_) return;  // the one still unsent will be as fresh
    auto j = server_->status_object();
    j["type"] = "status";
    status_pending_ = true;
    send_ws_text(j.dump(), true);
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
        auto frame = websocket_frame(WsOpcode::Text, *message);
        c.state_pending_ = true;
        c.send(Pending{{piece(blob(std::move(frame)))}, Sends::State});
      }
    }
    const auto now = std::chrono::steady_clock::now();
    auto next = c.state_timer_.expiry() + c.state_period_;
    if (next < now) next = now + c.state_period_;  // fell behind: restart, no burst
    c.state_timer_.expires_at(next);
    c.wait_timer(c.state_timer_, &Connection::on_state_tick);
  }

  void ws_read() {
    if (!ws_process()) return;
    auto self = shared_from_this();
    read_pending_ = true;
    socket_.async_read_some(asio::buffer(scratch_), [self](boost::system::error_code ec, std::size_t n) {
      if (!self->read_done(ec)) return;
      if (ec) return self->close();
      self->ws_in_.insert(self->ws_in_.end(), self->scratch_.begin(), self->scratch_.begin() + n);
      self->ws_read();
    });
  }

  // Handles every complete frame in ws_in_; false once the connection is closing.
  bool ws_process() {
    const std::size_t limit = server_->options.ws_max_message_bytes;
    while (state_ == State::WebSocket) {
      bool incomplete = false;
      auto frame = decode_websocket_frame(ws_in_, true, limit, &incomplete);
      if (!frame) {
        if (incomplete) return true;
        ws_close(1002);
        return false;
      }
      ws_in_.erase(ws_in_.begin(), ws_in_.begin() + static_cast<std::ptrdiff_t>(frame->frameBytes));
      switch (frame->opcode) {
        case WsOpcode::Ping: {
          auto pong = websocket_frame(WsOpcode::Pong, frame->payload);
          send(Pending{{piece(blob(std::move(pong)))}, Sends::Other});
          break;
        }
        case WsOpcode::Pong: break;
        case WsOpcode::Close: ws_close(1000); return false;
        case WsOpcode::Text:
        case WsOpcode::Binary:
        case WsOpcode::Continuation:
          if (ws_message_.size() + frame->payload.size() > limit) {
            ws_close(1009);
            return false;
          }
          ws_message_ += frame->payload;
          // One message is one submission, passed unchanged (BML or <?vagus ...?>).
          if (frame->fin) {
            if (server_->hooks.perform_bml && !ws_message_.empty())
              server_->hooks.perform_bml(std::move(ws_message_), "ws:" + std::to_string(id_),
                                         feedback_callback(true));
            ws_message_.clear();
          }
          break;
      }
    }
    return false;
  }

  void ws_close(std::uint16_t code) {
    std::string payload{static_cast<char>(code >> 8), static_cast<char>(code & 0xFF)};
    auto frame = websocket_frame(WsOpcode::Close, payload);
    reply_and_close(std::make_shared<const std::string>(frame.begin(), frame.end()));
  }

  void reply_and_close(Bytes data) { reply_and_close(std::vector<Piece>{piece(std::move(data))}); }

  void reply_and_close(std::vector<Piece> pieces) {
    if (state_ == State::Closed || state_ == State::Closing) return;
    state_ = State::Closing;
    timer_.cancel();
    state_timer_.cancel();
    unsubscribe();  // nothing more is offered to a closing connection
    send(Pending{std::move(pieces), Sends::Other});
  }

  void send(Pending p) {
    if (state_ == State::Closed) return;
    out_.push_back(std::move(p));
    if (out_.size() == 1) write_next();
  }

  void write_next() {
    auto self = shared_from_this();
    std::vector<asio::const_buffer> buffers;
    buffers.reserve(out_.front().pieces.size());
    for (const auto& p : out_.front().pieces) buffers.push_back(p.buffer);
    asio::async_write(socket_, buffers, [self](boost::system::error_code ec, std::size_t) {
      if (self->state_ == State::Closed) return;
      if (ec) return self->close();
      switch (self->out_.front().kind) {
        case Sends::Frame:
          --self->frames_queued_;
          ++self->stats_.framesSent;
          self->server_->update_viewer(self->stats_);
          break;
        case Sends::Audio:
          self->audio_queued_ -= self->out_.front().bytes;
          ++self->stats_.audioSent;
          self->server_->update_viewer(self->stats_);
          break;
        case Sends::State: self->state_pending_ = false; break;
        case Sends::Status: self->status_pending_ = false; break;
        case Sends::Other: break;
      }
      self->out_.pop_front();
      if (!self->out_.empty()) return self->write_next();
      if (self->state_ == State::Closing) self->linger_close();
    });
  }

  std::shared_ptr<HttpServer::Impl> server_;
  asio::ip::tcp::socket socket_;
  asio::steady_timer timer_;        // request timeout, BML timeout, status interval, linger
  asio::steady_timer state_timer_;  // /ws state messages
  asio::streambuf inbuf_;
  std::vector<char> body_buf_;
  std::array<char, 4096> scratch_{};
  std::uint64_t id_;
  State state_ = State::Reading;
  Request request_;
  std::string feedback_;
  std::deque<Pending> out_;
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
  std::vector<std::uint8_t> ws_in_;
  std::string ws_message_;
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
    last_state_out = j.dump();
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
  auto heads = [&](RawFrameFormat format, std::size_t payload, Blob& raw, Blob& ws) {
    const auto header = encode_raw_frame_header(format, w, h, frame.time, frame.sequence, payload);
    raw = blob({header.begin(), header.end()});
    auto ws_head = websocket_frame_header(WsOpcode::Binary, kRawFrameHeaderBytes + payload);
    ws_head.insert(ws_head.end(), header.begin(), header.end());
    ws = blob(std::move(ws_head));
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
      heads(RawFrameFormat::Jpeg, size, out->raw_jpeg_head, out->ws_jpeg_head);
    }
  }
  if (rgba) {
    out->rgba = frame.rgba;  // the shared pixels themselves
    heads(RawFrameFormat::Rgba8, out->rgba->size(), out->raw_rgba_head, out->ws_rgba_head);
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
  out->ws_head = blob(websocket_frame_header(WsOpcode::Binary, message.size()));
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
