// Connection: one HTTP connection, from its request to its close: a one-off answer, a stream
// of frames or audio, a POST /bml waiting for its feedback, or a WebSocket. It lives on the
// I/O thread; what other threads hand it arrives through asio::post. Internal to vagus_http.
#pragma once

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <boost/beast/core.hpp>

#include "answer.h"
#include "server_impl.h"
#include "vagus/asio.h"
#include "vagus/http/http_server.h"
#include "vagus/http/request.h"
#include "vagus/http/websocket.h"

namespace vagus::http {
namespace detail {

// After the last answer byte, how long a closing connection waits for the peer to hang up.
constexpr double kLingerSeconds = 1.0;

}  // namespace detail

class Connection : public std::enable_shared_from_this<Connection> {
  using tcp = asio::ip::tcp;
  using Blob = detail::Blob;
  using Bytes = detail::Bytes;
  using FrameFormat = detail::FrameFormat;
  using Piece = detail::Piece;

 public:
  // connection.cpp
  Connection(std::shared_ptr<HttpServer::Impl> server, tcp::socket socket, std::uint64_t id);
  ~Connection();
  void start();
  void close();

  // streams.cpp
  void offer_frame(const detail::PublishedFrame& f);
  void offer_audio(const detail::PublishedAudio& a);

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

  // connection.cpp
  tcp::socket& lowest();
  void arm_timer(asio::steady_timer& timer, double seconds, void (*fire)(Connection&));
  void wait_timer(asio::steady_timer& timer, void (*fire)(Connection&));
  bool read_done(boost::system::error_code ec);
  void drain();
  void peer_gone();
  void linger_close();
  void read_request();
  void on_input();
  void route();
  void serve_static();
  void watch_for_close();
  void reply_and_close(Bytes data);
  void reply_and_close(std::vector<Piece> pieces);
  void send(Pending p);
  void write_next();
  void written();

  // streams.cpp
  static Bytes crlf();
  void serve_still(bool png);
  void start_raw_stream();
  void start_stream(Carrier carrier, FrameFormat format, bool audio);
  void subscribe(const char* kind, FrameFormat format, bool audio);
  void unsubscribe();

  // bml_post.cpp
  void start_bml();
  FeedbackCallback feedback_callback(bool websocket);
  void add_feedback(const std::string& line);
  void finish_bml(int status);

  // websocket_session.cpp
  void send_ws_text(std::string text, Sends kind = Sends::Other);
  void start_websocket();
  void on_ws_open(FrameFormat frames, bool audio, double state_rate);
  void watch_ws_close();
  void send_status();
  void schedule_ws_status();
  static void on_state_tick(Connection& c);
  void ws_read();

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

}  // namespace vagus::http
