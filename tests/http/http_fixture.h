// The HTTP tests' shared pieces: an HttpServer in-process with fake hooks on its own I/O
// thread, blocking asio clients, and readers for HTTP answers and WebSocket frames.
#pragma once

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "vagus/http/http_server.h"
#include "vagus/http/websocket.h"

namespace vagus::http::test {

using namespace std::chrono_literals;
using asio::ip::tcp;

inline std::shared_ptr<HttpFrame> make_frame(int w, int h, std::uint64_t seq, bool noise = false) {
  auto f = std::make_shared<HttpFrame>();
  f->width = w;
  f->height = h;
  f->sequence = seq;
  f->time = 0.5 * static_cast<double>(seq);
  std::vector<std::uint8_t> rgba(static_cast<std::size_t>(w) * h * 4);
  std::uint32_t state = 12345u + static_cast<std::uint32_t>(seq);
  for (std::size_t i = 0; i < rgba.size(); ++i) {
    state = state * 1664525u + 1013904223u;
    rgba[i] = noise ? static_cast<std::uint8_t>(state >> 24) : static_cast<std::uint8_t>(i);
  }
  f->rgba = share_pixels(std::move(rgba));
  return f;
}

class Client {
 public:
  explicit Client(std::uint16_t port, int receive_buffer = 0) : socket_(io_) {
    socket_.open(tcp::v4());
    if (receive_buffer > 0)
      socket_.set_option(asio::socket_base::receive_buffer_size(receive_buffer));
    socket_.connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
  }
  void write(std::string_view data) { asio::write(socket_, asio::buffer(data)); }
  // Everything until the server closes.
  std::string read_all() {
    boost::system::error_code ec;
    asio::read(socket_, buf_, asio::transfer_all(), ec);
    std::string out(asio::buffers_begin(buf_.data()), asio::buffers_end(buf_.data()));
    buf_.consume(buf_.size());
    return out;
  }
  std::string read_until(std::string_view delim) {
    const std::size_t n = asio::read_until(socket_, buf_, delim);
    std::string out(asio::buffers_begin(buf_.data()), asio::buffers_begin(buf_.data()) + n);
    buf_.consume(n);
    return out;
  }
  std::string read_exactly(std::size_t n) {
    if (buf_.size() < n) asio::read(socket_, buf_, asio::transfer_exactly(n - buf_.size()));
    std::string out(asio::buffers_begin(buf_.data()), asio::buffers_begin(buf_.data()) + n);
    buf_.consume(n);
    return out;
  }
  tcp::socket& socket() { return socket_; }

 private:
  asio::io_context io_;
  tcp::socket socket_;
  asio::streambuf buf_;
};

inline int status_of(const std::string& response) {
  if (response.size() < 12 || response.rfind("HTTP/1.1 ", 0) != 0) return -1;
  return std::stoi(response.substr(9, 3));
}

inline std::string body_of(const std::string& response) {
  const auto at = response.find("\r\n\r\n");
  return at == std::string::npos ? std::string() : response.substr(at + 4);
}

inline std::string header_of(const std::string& head, const std::string& name) {
  const auto at = head.find("\r\n" + name + ": ");
  if (at == std::string::npos) return {};
  const auto start = at + name.size() + 4;
  return head.substr(start, head.find("\r\n", start) - start);
}

// An HttpServer on its own I/O thread with fake hooks; a suite with other hooks overrides
// set_hooks() (tests/security/http_test.cpp).
class HttpServerTest : public ::testing::Test {
 protected:
  void start(HttpOptions options = {}) {
    set_hooks();
    server_ = std::make_unique<HttpServer>(io_, hooks_, options);
    guard_.emplace(io_.get_executor());
    thread_ = std::thread([this] { io_.run(); });
  }
  virtual void set_hooks() {
    hooks_.latest_frame = [this]() -> std::shared_ptr<const HttpFrame> {
      std::lock_guard lock(mutex_);
      return frame_;
    };
    hooks_.status_json = [this] { return status_; };
    hooks_.state_json = [this] {
      std::lock_guard lock(mutex_);
      return std::string(R"({"time":)") + std::to_string(0.25 * ++state_calls_) +
             R"(,"tones":{"sympathetic":40}})";
    };
    if (!state_hook_) hooks_.state_json = nullptr;
    hooks_.perform_bml = [this](std::string xml, std::string /*owner*/, FeedbackCallback cb) {
      performed_.push_back(xml);
      if (never_end_) return cb({"<blockProgress id=\"b1:start\" globalTime=\"0.000000\"/>"}, false);
      // The realizer answers from its own thread, in several calls.
      std::thread([cb, xml] {
        cb({"<blockProgress id=\"b1:start\" globalTime=\"0.000000\"/>"}, false);
        std::this_thread::sleep_for(10ms);
        cb({"<syncPointProgress id=\"b1:h1:stroke\"/>",
            "<blockProgress id=\"b1:end\" globalTime=\"1.000000\"/>"},
           true);
      }).detach();
    };
  }
  void TearDown() override {
    if (!server_) return;
    asio::post(io_, [this] { server_->stop(); guard_.reset(); });
    thread_.join();
    server_.reset();
  }
  std::string get(const std::string& raw) {
    Client c(server_->port());
    c.write(raw);
    return c.read_all();
  }
  template <class Pred>
  bool eventually(Pred pred, std::chrono::milliseconds limit = 5000ms) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < end) {
      if (pred()) return true;
      std::this_thread::sleep_for(2ms);
    }
    return pred();
  }

  asio::io_context io_;
  std::optional<asio::executor_work_guard<asio::io_context::executor_type>> guard_;
  std::thread thread_;
  HttpHooks hooks_;
  std::unique_ptr<HttpServer> server_;
  std::mutex mutex_;
  std::shared_ptr<const HttpFrame> frame_;
  std::string status_ = R"({"time":1.5,"clients":2})";
  std::vector<std::string> performed_;
  int state_calls_ = 0;
  bool state_hook_ = true;
  bool never_end_ = false;
};

// A client frame with any first byte (FIN, opcode), masked as clients must.
inline std::string masked_frame(std::uint8_t first, const std::string& payload) {
  std::string out(1, static_cast<char>(first));
  if (payload.size() < 126) {
    out += static_cast<char>(0x80 | payload.size());
  } else if (payload.size() <= 0xFFFF) {
    out += static_cast<char>(0x80 | 126);
    out += static_cast<char>(payload.size() >> 8);
    out += static_cast<char>(payload.size() & 0xFF);
  } else {
    out += static_cast<char>(0x80 | 127);
    for (int i = 7; i >= 0; --i) out += static_cast<char>((payload.size() >> (8 * i)) & 0xFF);
  }
  const std::uint8_t mask[4] = {0x12, 0x34, 0x56, 0x78};
  for (auto m : mask) out += static_cast<char>(m);
  for (std::size_t i = 0; i < payload.size(); ++i)
    out += static_cast<char>(payload[i] ^ mask[i % 4]);
  return out;
}

inline std::string masked_text_frame(const std::string& payload) { return masked_frame(0x81, payload); }

struct WsMessage {
  std::uint8_t opcode = 0;
  std::string payload;
};

// One unfragmented server frame (servers here never fragment).
inline WsMessage read_ws_message(Client& c) {
  const std::string head = c.read_exactly(2);
  WsMessage m;
  EXPECT_TRUE(static_cast<std::uint8_t>(head[0]) & 0x80) << "FIN";
  m.opcode = static_cast<std::uint8_t>(head[0]) & 0x0F;
  EXPECT_FALSE(static_cast<std::uint8_t>(head[1]) & 0x80) << "server frames are unmasked";
  std::size_t n = static_cast<std::uint8_t>(head[1]) & 0x7F;
  if (n == 126) {
    const std::string ext = c.read_exactly(2);
    n = static_cast<std::uint8_t>(ext[0]) << 8 | static_cast<std::uint8_t>(ext[1]);
  } else if (n == 127) {
    const std::string ext = c.read_exactly(8);
    n = 0;
    for (char ch : ext) n = n << 8 | static_cast<std::uint8_t>(ch);
  }
  m.payload = c.read_exactly(n);
  return m;
}

// The upgrade request for /ws with `query` ("" or "?state=20..."), `extra` header lines.
inline std::string ws_upgrade(const std::string& query, const std::string& extra = {}) {
  return "GET /ws" + query + " HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
         "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
         "Sec-WebSocket-Version: 13\r\n" + extra + "\r\n";
}

// Opens /ws with `query`, returns the handshake answer's head.
inline std::string ws_connect(Client& c, const std::string& query) {
  c.write(ws_upgrade(query));
  return c.read_until("\r\n\r\n");
}

inline std::string read_ws_text(Client& c) {
  WsMessage m = read_ws_message(c);
  EXPECT_EQ(m.opcode, 0x1) << "a text frame";
  return std::move(m.payload);
}

}  // namespace vagus::http::test
