#include "vagus/http/http_server.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <string_view>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "vagus/http/websocket.h"
#include "vagus/image_io.h"

namespace vagus::http {
namespace {

constexpr std::string_view kBoundary = "vagusframe";
// After the last answer byte, how long a closing connection waits for the peer to hang up.
constexpr double kLingerSeconds = 1.0;

using Bytes = std::shared_ptr<const std::string>;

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

Bytes response(int status, std::string_view type, std::string_view body,
               std::string_view extra_headers = {}) {
  std::string out = "HTTP/1.1 " + std::to_string(status) + " " + reason(status) + "\r\n";
  out += "Content-Type: ";
  out += type;
  out += "\r\nContent-Length: " + std::to_string(body.size()) + "\r\n";
  out += "Cache-Control: no-store\r\nConnection: close\r\n";
  out += extra_headers;
  out += "\r\n";
  out += body;
  return std::make_shared<const std::string>(std::move(out));
}

Bytes error_response(int status, std::string_view extra_headers = {}) {
  return response(status, "text/plain; charset=utf-8",
                  std::to_string(status) + " " + reason(status) + "\n", extra_headers);
}

Frame to_frame(const HttpFrame& f) {
  Frame frame;
  frame.width = f.width;
  frame.height = f.height;
  frame.rgba = f.rgba;
  frame.sequence = f.sequence;
  return frame;
}

std::string format_time(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

struct Request {
  std::string method, target, version;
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
  if (auto q = req.target.find('?'); q != std::string::npos) req.target.resize(q);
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
  bool stopped = false;

  // I/O thread only.
  std::uint64_t next_id = 1;
  std::unordered_map<std::uint64_t, std::weak_ptr<Connection>> connections;
  std::map<std::uint64_t, std::weak_ptr<Connection>> viewers;
  std::map<std::uint64_t, std::weak_ptr<Connection>> websockets;
  std::uint64_t png_sequence = 0, jpeg_sequence = 0;  // what the still caches hold
  Bytes png_cache, jpeg_cache;

  std::atomic<std::size_t> viewer_count{0};
  mutable std::mutex stats_mutex;  // guards `stats_`
  HttpStats stats_;

  void start_accept();
  void on_publish(Bytes part);
  std::string status_body();
  void update_viewer(std::uint64_t id, std::uint64_t sent, std::uint64_t dropped, bool gone);
};

class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(std::shared_ptr<HttpServer::Impl> server, asio::ip::tcp::socket socket,
             std::uint64_t id)
      : server_(std::move(server)), socket_(std::move(socket)), timer_(server_->io),
        inbuf_(server_->options.max_header_bytes), id_(id) {}

  ~Connection() {
    close();  // a no-op unless the connection is dropped with its I/O (io_context teardown)
    server_->connections.erase(id_);
    std::lock_guard lock(server_->stats_mutex);
    --server_->stats_.connections;
  }

  void start() {
    arm_timer(server_->options.request_timeout_s, [](Connection& c) {
      if (c.state_ == State::Reading) c.reply_and_close(error_response(408));
    });
    auto self = shared_from_this();
    read_pending_ = true;
    asio::async_read_until(socket_, inbuf_, "\r\n\r\n", [self](std::error_code ec, std::size_t n) {
      if (self->read_done(ec)) self->on_head(ec, n);
    });
  }

  void close() {
    if (state_ == State::Closed) return;
    state_ = State::Closed;
    timer_.cancel();
    auto keep = std::move(self_);  // released when close() returns
    std::error_code ignored;
    socket_.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
    socket_.close(ignored);
    if (viewer_) {
      server_->viewers.erase(id_);
      server_->viewer_count.fetch_sub(1);
      server_->update_viewer(id_, sent_, dropped_, true);
    }
    if (websocket_) {
      server_->websockets.erase(id_);
      std::lock_guard lock(server_->stats_mutex);
      --server_->stats_.websockets;
    }
  }

  // A frame part for /stream.mjpg: queued unless the viewer already has its quota waiting.
  void offer_frame(const Bytes& part) {
    if (state_ == State::Closed) return;
    if (frames_queued_ >= server_->options.viewer_queue_frames) {
      ++dropped_;
    } else {
      ++frames_queued_;
      send(part, true);
    }
    server_->update_viewer(id_, sent_, dropped_, false);
  }

  void send_ws_text(std::string_view text) {
    auto frame = websocket_frame(WsOpcode::Text, text);
    send(std::make_shared<const std::string>(frame.begin(), frame.end()), false);
  }

 private:
  enum class State { Reading, Waiting, Streaming, WebSocket, Closing, Closed };

  void arm_timer(double seconds, void (*fire)(Connection&)) {
    if (seconds <= 0) return;
    timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(seconds)));
    std::weak_ptr<Connection> weak = shared_from_this();
    timer_.async_wait([weak, fire](std::error_code ec) {
      if (ec) return;
      if (auto c = weak.lock()) fire(*c);
    });
  }

  // Every read handler starts here: false when the connection is closing or closed (a closing
  // one goes on draining), true when the handler should go on.
  bool read_done(std::error_code ec) {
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
    socket_.async_read_some(asio::buffer(scratch_), [self](std::error_code ec, std::size_t) {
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
    std::error_code ignored;
    socket_.shutdown(asio::ip::tcp::socket::shutdown_send, ignored);
    arm_timer(kLingerSeconds, [](Connection& c) { c.close(); });
    drain();
  }

  void on_head(std::error_code ec, std::size_t n) {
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
                     [self, length](std::error_code e, std::size_t) {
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
    if (t == "/") {
      if (only("GET"))
        reply_and_close(response(200, "text/html; charset=utf-8",
                                 "<!doctype html><title>Vagus</title>"
                                 "<img src=\"/stream.mjpg\" alt=\"live face\">\n"));
    } else if (t == "/frame.jpg" || t == "/frame.png") {
      if (only("GET")) serve_still(t == "/frame.png");
    } else if (t == "/stream.mjpg") {
      if (only("GET")) start_stream();
    } else if (t == "/status") {
      if (only("GET")) reply_and_close(response(200, "application/json", server_->status_body()));
    } else if (t == "/bml") {
      if (only("POST")) start_bml(std::move(body));
    } else if (t == "/ws") {
      if (only("GET")) start_websocket();
    } else {
      reply_and_close(error_response(404));
    }
  }

  void serve_still(bool png) {
    auto frame = server_->hooks.latest_frame ? server_->hooks.latest_frame() : nullptr;
    if (!frame) return reply_and_close(error_response(503));
    Bytes& cache = png ? server_->png_cache : server_->jpeg_cache;
    std::uint64_t& cached = png ? server_->png_sequence : server_->jpeg_sequence;
    // Encoded at most once per frame, however many stills are asked for.
    if (!cache || cached != frame->sequence || frame->sequence == 0) {
      std::string error;
      const Frame f = to_frame(*frame);
      auto data = png ? encode_png(f, &error, server_->options.png_compression)
                      : encode_jpeg(f, server_->options.jpeg_quality, &error);
      if (data.empty()) return reply_and_close(error_response(500));
      cache = std::make_shared<const std::string>(data.begin(), data.end());
      cached = frame->sequence;
    }
    const std::string headers = "X-Vagus-Sequence: " + std::to_string(frame->sequence) +
                                "\r\nX-Vagus-Time: " + format_time(frame->time) + "\r\n";
    reply_and_close(response(200, png ? "image/png" : "image/jpeg", *cache, headers));
  }

  void start_stream() {
    state_ = State::Streaming;
    viewer_ = true;
    if (server_->options.viewer_send_buffer_bytes > 0) {
      std::error_code ignored;
      socket_.set_option(asio::socket_base::send_buffer_size(
                             static_cast<int>(server_->options.viewer_send_buffer_bytes)),
                         ignored);
    }
    server_->viewers[id_] = weak_from_this();
    server_->viewer_count.fetch_add(1);
    server_->update_viewer(id_, 0, 0, false);
    send(std::make_shared<const std::string>(
             "HTTP/1.1 200 OK\r\nContent-Type: multipart/x-mixed-replace; boundary=" +
             std::string(kBoundary) +
             "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n"),
         false);
    watch_for_close();
  }

  // Viewers and POST /bml clients send nothing more after their request: bytes are ignored,
  // an error or end of stream means the client went away.
  void watch_for_close() {
    auto self = shared_from_this();
    read_pending_ = true;
    socket_.async_read_some(asio::buffer(scratch_), [self](std::error_code ec, std::size_t) {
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

  void start_bml(std::string body) {
    if (!server_->hooks.perform_bml) return reply_and_close(error_response(503));
    if (body.empty()) return reply_and_close(error_response(400));
    state_ = State::Waiting;
    arm_timer(server_->options.bml_timeout_s, [](Connection& c) {
      if (c.state_ == State::Waiting) c.finish_bml(504);
    });
    server_->hooks.perform_bml(std::move(body), feedback_callback(false));
    watch_for_close();  // keeps the connection alive while the block runs; notices a hang-up
  }

  FeedbackCallback feedback_callback(bool websocket) {
    std::weak_ptr<Connection> weak = shared_from_this();
    asio::io_context& io = server_->io;
    return [weak, &io, websocket](std::vector<std::string> lines, bool done) {
      asio::post(io, [weak, lines = std::move(lines), done, websocket]() mutable {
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
    state_ = State::WebSocket;
    websocket_ = true;
    server_->websockets[id_] = weak_from_this();
    {
      std::lock_guard lock(server_->stats_mutex);
      ++server_->stats_.websockets;
    }
    send(std::make_shared<const std::string>(
             "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
             "Sec-WebSocket-Accept: " + websocket_accept_key(key) + "\r\n\r\n"),
         false);
    send_ws_text(server_->status_body());
    schedule_ws_status();
    // Bytes that came after the handshake are the first frames.
    ws_in_.assign(asio::buffers_begin(inbuf_.data()), asio::buffers_end(inbuf_.data()));
    inbuf_.consume(inbuf_.size());
    ws_read();
  }

  void schedule_ws_status() {
    arm_timer(server_->options.ws_status_interval_s, [](Connection& c) {
      if (c.state_ != State::WebSocket) return;
      c.send_ws_text(c.server_->status_body());
      c.schedule_ws_status();
    });
  }

  void ws_read() {
    if (!ws_process()) return;
    auto self = shared_from_this();
    read_pending_ = true;
    socket_.async_read_some(asio::buffer(scratch_), [self](std::error_code ec, std::size_t n) {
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
          send(std::make_shared<const std::string>(pong.begin(), pong.end()), false);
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
          if (frame->fin) {
            if (server_->hooks.perform_bml && !ws_message_.empty())
              server_->hooks.perform_bml(std::move(ws_message_), feedback_callback(true));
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

  void reply_and_close(Bytes data) {
    if (state_ == State::Closed || state_ == State::Closing) return;
    state_ = State::Closing;
    timer_.cancel();
    send(std::move(data), false);
  }

  void send(Bytes data, bool frame) {
    if (state_ == State::Closed) return;
    out_.push_back({std::move(data), frame});
    if (out_.size() == 1) write_next();
  }

  void write_next() {
    auto self = shared_from_this();
    asio::async_write(socket_, asio::buffer(*out_.front().data),
                      [self](std::error_code ec, std::size_t) {
                        if (self->state_ == State::Closed) return;
                        if (ec) return self->close();
                        if (self->out_.front().frame) {
                          --self->frames_queued_;
                          ++self->sent_;
                          self->server_->update_viewer(self->id_, self->sent_, self->dropped_,
                                                       false);
                        }
                        self->out_.pop_front();
                        if (!self->out_.empty()) return self->write_next();
                        if (self->state_ == State::Closing) self->linger_close();
                      });
  }

  struct Pending {
    Bytes data;
    bool frame;
  };

  std::shared_ptr<HttpServer::Impl> server_;
  asio::ip::tcp::socket socket_;
  asio::steady_timer timer_;
  asio::streambuf inbuf_;
  std::vector<char> body_buf_;
  std::array<char, 4096> scratch_{};
  std::uint64_t id_;
  State state_ = State::Reading;
  Request request_;
  std::string feedback_;
  std::deque<Pending> out_;
  bool viewer_ = false, websocket_ = false;
  bool read_pending_ = false;
  bool peer_gone_ = false;
  std::shared_ptr<Connection> self_;  // set only while a half-closed POST /bml waits  // asio allows one read at a time on a socket
  std::size_t frames_queued_ = 0;
  std::uint64_t sent_ = 0, dropped_ = 0;
  std::vector<std::uint8_t> ws_in_;
  std::string ws_message_;
};

void HttpServer::Impl::start_accept() {
  auto self = shared_from_this();
  acceptor.async_accept([self](std::error_code ec, asio::ip::tcp::socket socket) {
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
        std::error_code ignored;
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

void HttpServer::Impl::on_publish(Bytes part) {
  for (auto it = viewers.begin(); it != viewers.end();) {
    auto c = it->second.lock();
    ++it;  // offer_frame may close the viewer, which erases its entry
    if (c) c->offer_frame(part);
  }
}

void HttpServer::Impl::update_viewer(std::uint64_t id, std::uint64_t sent,
                                     std::uint64_t dropped, bool gone) {
  std::lock_guard lock(stats_mutex);
  auto& v = stats_.viewers;
  auto it = std::find_if(v.begin(), v.end(), [&](const ViewerStats& s) { return s.id == id; });
  if (gone) {
    if (it != v.end()) v.erase(it);
    return;
  }
  if (it == v.end()) it = v.insert(v.end(), ViewerStats{id, 0, 0});
  it->framesSent = sent;
  it->framesDropped = dropped;
}

std::string HttpServer::Impl::status_body() {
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
    http["websockets"] = stats_.websockets;
    http["viewers"] = nlohmann::json::array();
    for (const auto& v : stats_.viewers)
      http["viewers"].push_back(
          {{"id", v.id}, {"framesSent", v.framesSent}, {"framesDropped", v.framesDropped}});
  }
  http["port"] = bound_port;
  return nlohmann::json{{"daemon", daemon}, {"http", http}}.dump();
}

HttpServer::HttpServer(asio::io_context& io, HttpHooks hooks, HttpOptions options)
    : impl_(std::make_shared<Impl>(io, std::move(hooks), std::move(options))) {
  impl_->options.jpeg_quality = std::clamp(impl_->options.jpeg_quality, 1, 100);
  impl_->options.png_compression = std::clamp(impl_->options.png_compression, 0, 9);
  impl_->options.viewer_queue_frames = std::max<std::size_t>(1, impl_->options.viewer_queue_frames);
  impl_->options.max_header_bytes = std::max<std::size_t>(256, impl_->options.max_header_bytes);
  const asio::ip::tcp::endpoint endpoint(asio::ip::make_address(impl_->options.bind),
                                         impl_->options.port);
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
  {
    std::lock_guard lock(impl_->stats_mutex);
    ++impl_->stats_.framesPublished;
  }
  if (impl_->viewer_count.load() == 0) return;
  std::string error;
  const auto jpeg = encode_jpeg(to_frame(frame), impl_->options.jpeg_quality, &error);
  if (jpeg.empty()) return;
  {
    std::lock_guard lock(impl_->stats_mutex);
    ++impl_->stats_.framesEncoded;
  }
  std::string part = "--" + std::string(kBoundary) +
                     "\r\nContent-Type: image/jpeg\r\nContent-Length: " +
                     std::to_string(jpeg.size()) + "\r\nX-Vagus-Sequence: " +
                     std::to_string(frame.sequence) + "\r\nX-Vagus-Time: " +
                     format_time(frame.time) + "\r\n\r\n";
  part.append(jpeg.begin(), jpeg.end());
  part += "\r\n";
  Bytes shared = std::make_shared<const std::string>(std::move(part));
  std::weak_ptr<Impl> weak = impl_;
  asio::post(impl_->io, [weak, shared] {
    if (auto impl = weak.lock(); impl && !impl->stopped) impl->on_publish(shared);
  });
}

HttpStats HttpServer::stats() const {
  std::lock_guard lock(impl_->stats_mutex);
  return impl_->stats_;
}

void HttpServer::stop() {
  if (impl_->stopped) return;
  impl_->stopped = true;
  std::error_code ignored;
  impl_->acceptor.close(ignored);
  std::vector<std::shared_ptr<Connection>> open;
  for (auto& [id, weak] : impl_->connections)
    if (auto c = weak.lock()) open.push_back(c);
  for (auto& c : open) c->close();
}

}  // namespace vagus::http
