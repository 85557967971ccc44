// One connection's life on the I/O thread: reading and screening its request (Host, token,
// Origin: request.h), routing it, its timers, the close that lets the answer arrive, and its
// bounded output queue (max_output_bytes).
#include "connection.h"

#include <chrono>
#include <cstddef>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "answer.h"
#include "static_files.h"
#include "vagus/asio.h"
#include "vagus/http/request.h"

namespace vagus::http {

using detail::error_response;
using detail::kLingerSeconds;
using detail::load_static;
using detail::piece;
using detail::response;
using detail::StaticFile;

namespace {

// One read from a socket before the request is whole; the request reader bounds the total.
constexpr std::size_t kReadChunkBytes = 4096;

}  // namespace

Connection::Connection(std::shared_ptr<HttpServer::Impl> server, tcp::socket socket,
                       std::uint64_t id)
    : server_(std::move(server)), socket_(std::move(socket)), timer_(server_->io),
      state_timer_(server_->io), watch_timer_(server_->io), id_(id) {}

Connection::~Connection() {
  close();  // a no-op unless the connection is dropped with its I/O (io_context teardown)
  server_->connections.erase(id_);
  std::lock_guard lock(server_->stats_mutex);
  --server_->stats_.connections;
}

void Connection::start() {
  arm_timer(timer_, server_->options.request_timeout_s, [](Connection& c) {
    if (c.state_ == State::Reading) c.reply_and_close(error_response(408));
  });
  reader_.emplace(server_->options.max_header_bytes, server_->options.max_body_bytes);
  read_request();
}

void Connection::close() {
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

asio::ip::tcp::socket& Connection::lowest() { return ws_ ? ws_->next_layer() : socket_; }

void Connection::arm_timer(asio::steady_timer& timer, double seconds, void (*fire)(Connection&)) {
  if (seconds <= 0) return;
  timer.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(seconds)));
  wait_timer(timer, fire);
}

void Connection::wait_timer(asio::steady_timer& timer, void (*fire)(Connection&)) {
  std::weak_ptr<Connection> weak = shared_from_this();
  timer.async_wait([weak, fire](boost::system::error_code ec) {
    if (ec) return;
    if (auto c = weak.lock()) fire(*c);
  });
}

// Every read handler of the HTTP side starts here: false when the connection is closing or
// closed (a closing one goes on draining), true when the handler should go on.
bool Connection::read_done(boost::system::error_code ec) {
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
void Connection::drain() {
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
void Connection::peer_gone() {
  if (out_.empty()) return close();
  peer_gone_ = true;
}

void Connection::linger_close() {
  if (peer_gone_ || ws_) return close();
  boost::system::error_code ignored;
  socket_.shutdown(tcp::socket::shutdown_send, ignored);
  arm_timer(timer_, kLingerSeconds, [](Connection& c) { c.close(); });
  drain();
}

// The request, read into a bounded buffer and fed to the reader as it arrives.
void Connection::read_request() {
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

void Connection::on_input() {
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

void Connection::route() {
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
void Connection::serve_static() {
  const StaticFile f = load_static(server_->options.web_root, target_.path,
                                   server_->options.max_static_file_bytes);
  if (f.status != 200) return reply_and_close(error_response(f.status));
  reply_and_close(response(200, f.type, f.body, "X-Content-Type-Options: nosniff\r\n" + cookie_));
}

// Viewers and POST /bml clients send nothing more after their request: bytes are ignored,
// an error or end of stream means the client went away.
void Connection::watch_for_close() {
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

void Connection::reply_and_close(Bytes data) {
  reply_and_close(std::vector<Piece>{piece(std::move(data))});
}

void Connection::reply_and_close(std::vector<Piece> pieces) {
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
void Connection::send(Pending p) {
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

void Connection::write_next() {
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

void Connection::written() {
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

}  // namespace vagus::http
