// StompClient (vagus/stomp/client.h): connect, subscribe, heart-beats, reconnect with backoff.
#include "vagus/stomp/client.h"

#include <algorithm>
#include <charconv>
#include <utility>

namespace vagus::stomp {
namespace {

using ms = std::chrono::milliseconds;

// "cx,cy" of a heart-beat header; {0,0} when absent or malformed (no heart-beats).
std::pair<long long, long long> parse_heartbeat(std::string_view v) {
  std::size_t comma = v.find(',');
  if (comma == std::string_view::npos) return {0, 0};
  long long a = 0, b = 0;
  auto ra = std::from_chars(v.data(), v.data() + comma, a);
  auto rb = std::from_chars(v.data() + comma + 1, v.data() + v.size(), b);
  if (ra.ec != std::errc{} || ra.ptr != v.data() + comma || rb.ec != std::errc{} ||
      rb.ptr != v.data() + v.size() || a < 0 || b < 0)
    return {0, 0};
  return {a, b};
}

std::string seconds(ms d) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f s", static_cast<double>(d.count()) / 1000.0);
  return b;
}

}  // namespace

StompClient::StompClient(asio::io_context& io, ClientOptions options, ClientHandlers handlers)
    : io_(io), options_(std::move(options)), handlers_(std::move(handlers)), resolver_(io),
      socket_(io), retryTimer_(io), connectTimer_(io), sendBeat_(io), recvWatch_(io),
      parser_(options_.limits), readBuf_(kReadChunk), backoff_(options_.initialBackoff) {
  if (options_.subscriptions.size() > kMaxSubscriptions)
    options_.subscriptions.resize(kMaxSubscriptions);
}

StompClient::~StompClient() = default;

std::string StompClient::where() const {
  return options_.host + ":" + std::to_string(options_.port);
}

void StompClient::log(const std::string& line) {
  if (handlers_.log) handlers_.log(line);
}

void StompClient::start() {
  if (running_) return;
  running_ = true;
  connect();
}

void StompClient::stop() {
  if (!running_) return;
  running_ = false;
  resolver_.cancel();
  connectTimer_.cancel();
  sendBeat_.cancel();
  recvWatch_.cancel();
  retryTimer_.cancel();
  if (!socketOpen_ || !ready_) return close_now();
  // What is queued still goes out, then DISCONNECT; at most kStopLinger, so that a broker
  // that does not read cannot hold the shutdown.
  closing_ = true;
  const std::uint64_t session = session_;
  auto self = shared_from_this();
  retryTimer_.expires_after(kStopLinger);
  retryTimer_.async_wait([this, self, session](boost::system::error_code ec) {
    if (ec || session != session_) return;
    close_now();
  });
  write();
}

void StompClient::close_now() {
  ++session_;  // every handler in flight now belongs to a past connection
  boost::system::error_code ec;
  socket_.close(ec);
  socketOpen_ = false;
  ready_ = false;
  writing_ = false;
  closing_ = false;
  retryTimer_.cancel();
  stats_.connected = false;
  stats_.dropped += pending_.size();
  pending_.clear();
  pendingBytes_ = 0;
}

void StompClient::connect() {
  const std::uint64_t session = ++session_;
  byeSent_ = false;
  parser_.reset();
  control_.clear();
  writing_ = false;
  ready_ = false;
  auto self = shared_from_this();
  resolver_.async_resolve(
      options_.host, std::to_string(options_.port),
      [this, self, session](boost::system::error_code ec,
                            asio::ip::tcp::resolver::results_type results) {
        if (session != session_ || !running_) return;
        if (ec) return drop("cannot resolve " + options_.host + ": " + ec.message());
        asio::async_connect(
            socket_, results,
            [this, self, session](boost::system::error_code connected,
                                  const asio::ip::tcp::endpoint&) {
              if (session != session_ || !running_) return;
              if (connected) return drop(connected.message());
              socketOpen_ = true;
              boost::system::error_code ignored;
              socket_.set_option(asio::ip::tcp::no_delay(true), ignored);
              Frame c{"CONNECT", {}, {}};
              c.add("accept-version", "1.2");
              c.add("host", options_.virtualHost.empty() ? options_.host : options_.virtualHost);
              if (!options_.login.empty()) {
                c.add("login", options_.login);
                c.add("passcode", options_.passcode);
              }
              const auto hb = std::to_string(options_.heartbeat.count());
              c.add("heart-beat", hb + "," + hb);
              queue_control(encode(c));
              connectTimer_.expires_after(kConnectTimeout);
              connectTimer_.async_wait([this, self, session](boost::system::error_code waited) {
                if (waited || session != session_ || ready_) return;
                drop("no CONNECTED within " + seconds(kConnectTimeout));
              });
              lastRead_ = std::chrono::steady_clock::now();
              read();
            });
      });
}

void StompClient::read() {
  const std::uint64_t session = session_;
  auto self = shared_from_this();
  socket_.async_read_some(
      asio::buffer(readBuf_), [this, self, session](boost::system::error_code ec, std::size_t n) {
        if (session != session_ || !running_) return;
        if (ec) return drop(ec == asio::error::eof ? "the broker closed the connection"
                                                   : ec.message());
        lastRead_ = std::chrono::steady_clock::now();
        frames_.clear();
        const std::size_t beatsBefore = parser_.heartbeats();
        bool ok = parser_.feed(std::string_view(readBuf_.data(), n), frames_);
        stats_.heartbeatsIn += parser_.heartbeats() - beatsBefore;
        for (const Frame& f : frames_) {
          handle(f);
          if (session != session_ || !running_) return;  // dropped, or stopped by a handler
        }
        if (!ok) return drop("protocol error: " + parser_.error());
        read();
      });
}

void StompClient::handle(const Frame& f) {
  if (f.command == "CONNECTED") {
    if (!ready_) on_connected(f);
    return;
  }
  if (f.command == "ERROR") {
    auto m = f.header("message");
    std::string why(m ? *m : std::string_view("no message"));
    return drop("the broker sent ERROR: " + why.substr(0, 200));
  }
  if (!ready_) return drop("the broker sent " + f.command + " before CONNECTED");
  if (f.command == "MESSAGE") {
    ++stats_.received;
    auto sub = f.header("subscription");
    std::size_t index = 0;
    if (!sub) return;
    auto r = std::from_chars(sub->data(), sub->data() + sub->size(), index);
    if (r.ec != std::errc{} || r.ptr != sub->data() + sub->size() ||
        index >= options_.subscriptions.size())
      return;  // not one of ours: ignored
    if (handlers_.on_message) handlers_.on_message(f, index, session_);
  }
  if (f.command == "RECEIPT" && f.header("receipt-id") == kSubscribedReceipt) {
    std::string list;
    for (const auto& d : options_.subscriptions) list += (list.empty() ? "" : ", ") + d;
    log("stomp: subscribed to " + list);
  }
  // Anything else is ignored, as the specification allows.
}

void StompClient::on_connected(const Frame& f) {
  ready_ = true;
  connectTimer_.cancel();
  backoff_ = options_.initialBackoff;
  ++stats_.connects;
  stats_.connected = true;
  // Heart-beats: each side sends at the larger of what it offers and the other wants.
  auto [sx, sy] = parse_heartbeat(f.header("heart-beat").value_or("0,0"));
  const long long ours = options_.heartbeat.count();
  sendInterval_ = ms((ours > 0 && sy > 0) ? std::max(ours, sy) : 0);
  recvInterval_ = ms((ours > 0 && sx > 0) ? std::max(ours, sx) : 0);
  log("stomp: connected to " + where() + (everConnected_ ? " again" : ""));
  everConnected_ = true;
  for (std::size_t i = 0; i < options_.subscriptions.size(); ++i) {
    Frame s{"SUBSCRIBE", {}, {}};
    s.add("id", std::to_string(i));
    s.add("destination", options_.subscriptions[i]);
    s.add("ack", "client-individual");
    s.add("activemq.prefetchSize", std::to_string(std::max<std::size_t>(1, options_.prefetch)));
    // The broker confirms the last one: from then on, nothing published is missed.
    if (i + 1 == options_.subscriptions.size()) s.add("receipt", std::string(kSubscribedReceipt));
    queue_control(encode(s));
  }
  arm_heartbeats();
  if (handlers_.on_connected) handlers_.on_connected();
  write();
}

void StompClient::arm_heartbeats() {
  if (sendInterval_.count() > 0) beat();
  if (recvInterval_.count() > 0) watch();
}

// Sends an EOL every sendInterval_ (the broker counts any byte; an EOL is the cheapest).
void StompClient::beat() {
  const std::uint64_t session = session_;
  auto self = shared_from_this();
  sendBeat_.expires_after(sendInterval_);
  sendBeat_.async_wait([this, self, session](boost::system::error_code ec) {
    if (ec || session != session_ || !running_) return;
    if (!writing_ && control_.empty()) queue_control(std::string(kHeartbeat));
    beat();
  });
}

// Drops a broker that has sent nothing for twice its heart-beat interval plus a grace.
void StompClient::watch() {
  const std::uint64_t session = session_;
  auto self = shared_from_this();
  recvWatch_.expires_after(recvInterval_);
  recvWatch_.async_wait([this, self, session](boost::system::error_code ec) {
    if (ec || session != session_ || !running_) return;
    auto silent = std::chrono::steady_clock::now() - lastRead_;
    if (silent > 2 * recvInterval_ + kHeartbeatGrace)
      return drop("no heart-beat for " + seconds(std::chrono::duration_cast<ms>(silent)));
    watch();
  });
}

void StompClient::queue_control(std::string wire) {
  control_.push_back(std::move(wire));
  write();
}

bool StompClient::publish(std::string_view destination, std::string body) {
  if (pending_.size() >= kMaxPendingFrames || pendingBytes_ + body.size() > kMaxPendingBytes) {
    ++stats_.dropped;
    return false;
  }
  Frame s{"SEND", {}, std::move(body)};
  s.add("destination", std::string(destination));
  s.add("content-type", "text/plain;charset=utf-8");
  std::string wire = encode(s);
  pendingBytes_ += wire.size();
  pending_.push_back(std::move(wire));
  write();
  return true;
}

void StompClient::ack(std::string_view ackId, std::uint64_t session) {
  if (!running_ || !ready_ || session != session_) return;  // a new session redelivers
  Frame a{"ACK", {}, {}};
  a.add("id", std::string(ackId));
  queue_control(encode(a));
}

void StompClient::write() {
  if (writing_ || !socketOpen_ || (!running_ && !closing_)) return;
  if (!control_.empty()) {
    inFlight_ = std::move(control_.front());
    control_.pop_front();
    inFlightPublish_ = false;
  } else if (ready_ && !pending_.empty()) {
    inFlight_ = std::move(pending_.front());
    pending_.pop_front();
    pendingBytes_ -= inFlight_.size();
    inFlightPublish_ = true;
  } else if (closing_ && !byeSent_) {
    inFlight_ = encode(Frame{"DISCONNECT", {}, {}});
    inFlightPublish_ = false;
    byeSent_ = true;
  } else {
    if (closing_) close_now();  // the goodbye has gone
    return;
  }
  writing_ = true;
  const std::uint64_t session = session_;
  auto self = shared_from_this();
  asio::async_write(socket_, asio::buffer(inFlight_),
                    [this, self, session](boost::system::error_code ec, std::size_t) {
                      if (session != session_ || (!running_ && !closing_)) return;
                      writing_ = false;
                      if (ec) return drop(ec.message());
                      if (inFlightPublish_) ++stats_.published;
                      write();
                    });
}

void StompClient::drop(const std::string& why) {
  if (closing_) return close_now();  // stopping anyway: nothing to retry
  ++stats_.failures;
  ++session_;
  boost::system::error_code ec;
  socket_.close(ec);
  socketOpen_ = false;
  writing_ = false;
  ready_ = false;
  stats_.connected = false;
  control_.clear();
  connectTimer_.cancel();
  sendBeat_.cancel();
  recvWatch_.cancel();
  log("stomp: broker " + where() + ": " + why + "; retrying in " + seconds(backoff_));
  schedule_retry();
}

void StompClient::schedule_retry() {
  if (!running_) return;
  retryTimer_.expires_after(backoff_);
  backoff_ = std::min(backoff_ * 2, options_.maxBackoff);
  auto self = shared_from_this();
  retryTimer_.async_wait([this, self](boost::system::error_code ec) {
    if (ec || !running_) return;
    connect();
  });
}

ClientStats StompClient::stats() const {
  ClientStats s = stats_;
  s.pending = pending_.size();
  return s;
}

}  // namespace vagus::stomp
