// StompClient: a STOMP 1.2 client on Boost.Asio for one broker (ActiveMQ's STOMP connector).
//
//   auto client = std::make_shared<vagus::stomp::StompClient>(io, options, handlers);
//   client->start();                              // connects, subscribes, retries for ever
//   client->publish("/topic/asap.bml.feedback", xml);
//   client->stop();                               // sends what is queued (kStopLinger), closes
//
// Everything runs on the io_context's thread; the public calls must be made there too. A
// broker that is absent, refuses the CONNECT, sends an ERROR, breaks the protocol or stops
// sending heart-beats is logged and retried after a backoff that starts at
// kInitialBackoff and doubles up to kMaxBackoff (reset by a successful CONNECTED); nothing
// else stops. Subscriptions use ack:client-individual with activemq.prefetchSize, so the
// broker sends at most that many messages that have not been acknowledged (the flow control
// of the owner, StompBridge). Published messages wait in a queue of at most
// kMaxPendingFrames frames and kMaxPendingBytes bytes, across reconnects; beyond it they are
// dropped and counted. A message being written when the connection drops is lost: delivery is
// at most once, as the broker's non-persistent topics are.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/asio.h"
#include "vagus/stomp/frame.h"

namespace vagus::stomp {

inline constexpr std::uint16_t kDefaultStompPort = 61613;
inline constexpr std::chrono::milliseconds kInitialBackoff{500};
inline constexpr std::chrono::milliseconds kMaxBackoff{30000};
// Heart-beats asked for both ways; a broker silent for twice its interval plus
// kHeartbeatGrace is taken as gone.
inline constexpr std::chrono::milliseconds kDefaultHeartbeat{10000};
inline constexpr std::chrono::milliseconds kHeartbeatGrace{2000};
// From the TCP connection to the broker's CONNECTED.
inline constexpr std::chrono::milliseconds kConnectTimeout{10000};
// stop(): how long what is queued may take to go out before the socket is closed anyway.
inline constexpr std::chrono::milliseconds kStopLinger{1000};
inline constexpr std::size_t kMaxPendingFrames = 4096;
inline constexpr std::size_t kMaxPendingBytes = std::size_t{16} << 20;  // 16 MiB
inline constexpr std::size_t kDefaultPrefetch = 16;
inline constexpr std::size_t kMaxSubscriptions = 8;
inline constexpr std::size_t kReadChunk = 64 * 1024;
// The receipt asked for on the last SUBSCRIBE ("stomp: subscribed to ..." is logged on it).
inline constexpr std::string_view kSubscribedReceipt = "vagus-subscribed";

struct ClientOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = kDefaultStompPort;
  std::string login, passcode;  // empty login: none sent
  std::string virtualHost;      // the CONNECT host header; empty: `host`
  std::vector<std::string> subscriptions;  // destinations, e.g. /topic/asap.bml.request
  std::chrono::milliseconds heartbeat = kDefaultHeartbeat;  // 0: none
  std::chrono::milliseconds initialBackoff = kInitialBackoff;
  std::chrono::milliseconds maxBackoff = kMaxBackoff;
  std::size_t prefetch = kDefaultPrefetch;
  FrameLimits limits;
};

struct ClientStats {
  bool connected = false;
  std::uint64_t connects = 0;     // CONNECTED received
  std::uint64_t failures = 0;     // attempts that failed and connections that dropped
  std::uint64_t received = 0;     // MESSAGE frames
  std::uint64_t published = 0;    // SEND frames written
  std::uint64_t dropped = 0;      // publishes refused by a full queue
  std::uint64_t heartbeatsIn = 0;
  std::size_t pending = 0;        // publishes waiting
};

struct ClientHandlers {
  // A MESSAGE; `subscription` is the index into ClientOptions::subscriptions, `session`
  // identifies the connection (for ack()).
  std::function<void(const Frame& message, std::size_t subscription, std::uint64_t session)>
      on_message;
  std::function<void(const std::string& line)> log;  // one line, no newline
  std::function<void()> on_connected;                // after the subscriptions are sent
};

class StompClient : public std::enable_shared_from_this<StompClient> {
 public:
  StompClient(asio::io_context& io, ClientOptions options, ClientHandlers handlers);
  ~StompClient();
  StompClient(const StompClient&) = delete;
  StompClient& operator=(const StompClient&) = delete;

  void start();
  void stop();
  // Queues a text message (no content-length, so JMS sees a TextMessage). false: dropped.
  bool publish(std::string_view destination, std::string body);
  // Acknowledges a MESSAGE by its ack header, if its connection is still the current one.
  void ack(std::string_view ackId, std::uint64_t session);
  ClientStats stats() const;
  const ClientOptions& options() const { return options_; }

 private:
  void connect();
  void on_connected(const Frame& f);
  void read();
  void handle(const Frame& f);
  void write();
  void queue_control(std::string wire);
  void drop(const std::string& why);
  void close_now();
  void schedule_retry();
  void arm_heartbeats();
  void beat();
  void watch();
  void log(const std::string& line);
  std::string where() const;

  asio::io_context& io_;
  ClientOptions options_;
  ClientHandlers handlers_;
  asio::ip::tcp::resolver resolver_;
  asio::ip::tcp::socket socket_;
  asio::steady_timer retryTimer_, connectTimer_, sendBeat_, recvWatch_;
  FrameParser parser_;
  std::vector<Frame> frames_;
  std::vector<char> readBuf_;
  std::deque<std::string> control_;  // this connection's CONNECT, SUBSCRIBE, ACK, heart-beats
  std::deque<std::string> pending_;  // publishes, kept across reconnects
  std::size_t pendingBytes_ = 0;
  std::string inFlight_;
  bool writing_ = false;
  bool inFlightPublish_ = false;
  bool running_ = false;
  bool ready_ = false;         // CONNECTED received on this connection
  bool socketOpen_ = false;
  bool closing_ = false;       // stop() is sending what is queued, then DISCONNECT
  bool byeSent_ = false;
  std::uint64_t session_ = 0;  // bumped per connection attempt
  std::chrono::milliseconds backoff_;
  std::chrono::milliseconds sendInterval_{0}, recvInterval_{0};
  std::chrono::steady_clock::time_point lastRead_;
  bool everConnected_ = false;
  ClientStats stats_;
};

}  // namespace vagus::stomp
