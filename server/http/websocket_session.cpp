// /ws, on the I/O thread: the upgrade and its channels (?state=N&frames=...&audio=1), status
// and state messages (at most one of each unsent), each message in as one submission, and the
// close that Beast does not time.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <system_error>
#include <utility>

#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <nlohmann/json.hpp>

#include "answer.h"
#include "connection.h"
#include "server_impl.h"
#include "vagus/http/request.h"
#include "vagus/http/websocket.h"

namespace vagus::http {

using detail::error_response;
using detail::kLingerSeconds;
using detail::parse_frame_format;
using detail::piece;

namespace bhttp = beast::http;

void Connection::send_ws_text(std::string text, Sends kind) {
  Pending p;
  p.kind = kind;
  p.text = true;
  p.pieces.push_back(piece(std::make_shared<const std::string>(std::move(text))));
  send(std::move(p));
}

void Connection::start_websocket() {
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

void Connection::on_ws_open(FrameFormat frames, bool audio, double state_rate) {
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
void Connection::watch_ws_close() {
  arm_timer(watch_timer_, kLingerSeconds / 2, [](Connection& c) {
    if (c.state_ != State::WebSocket) return;
    if (!c.ws_->is_open()) {
      if (c.closing_seen_) return c.close();
      c.closing_seen_ = true;
    }
    c.watch_ws_close();
  });
}

void Connection::send_status() {
  if (status_pending_) return;  // the one still unsent will be as fresh
  auto j = server_->status_object();
  j["type"] = "status";
  status_pending_ = true;
  send_ws_text(j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace), Sends::Status);
}

void Connection::schedule_ws_status() {
  arm_timer(timer_, server_->options.ws_status_interval_s, [](Connection& c) {
    if (c.state_ != State::WebSocket) return;
    c.send_status();
    c.schedule_ws_status();
  });
}

// State messages keep their rate on the steady clock (no drift from handler latency). A
// snapshot supersedes the last: while one is still unsent the next is skipped, so a slow
// client gets fewer, never stale ones queued.
void Connection::on_state_tick(Connection& c) {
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
void Connection::ws_read() {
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

}  // namespace vagus::http
