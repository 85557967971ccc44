// A broker's side of STOMP for the client's tests: one connection at a time on a loopback
// port, the frames it receives queued for the test, whatever it is told written back.
#pragma once

#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "vagus/asio.h"
#include "vagus/stomp/frame.h"

namespace vagus::test {

class FakeBroker {
 public:
  FakeBroker() : acceptor_(io_, {asio::ip::make_address("127.0.0.1"), 0}) {
    port_ = acceptor_.local_endpoint().port();
    thread_ = std::thread([this] { serve(); });
  }
  ~FakeBroker() {
    {
      std::lock_guard lock(m_);
      stopping_ = true;
    }
    close();  // wakes a blocked read
    {
      // Wakes a blocked accept, which then sees stopping_.
      asio::io_context io;
      asio::ip::tcp::socket poke(io);
      boost::system::error_code ec;
      poke.connect({asio::ip::make_address("127.0.0.1"), port_}, ec);
      if (thread_.joinable()) thread_.join();
    }
    boost::system::error_code ec;
    acceptor_.close(ec);
  }
  std::uint16_t port() const { return port_; }

  // The next frame the client sent (heart-beats are counted, not queued).
  std::optional<stomp::Frame> next(double seconds = 5.0) {
    std::unique_lock lock(m_);
    if (!cv_.wait_for(lock, std::chrono::duration<double>(seconds),
                      [this] { return !frames_.empty(); }))
      return std::nullopt;
    stomp::Frame f = std::move(frames_.front());
    frames_.pop_front();
    return f;
  }
  // The next frame with this command, skipping others.
  std::optional<stomp::Frame> next_of(const std::string& command, double seconds = 5.0) {
    auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < until) {
      double left = std::chrono::duration<double>(until - std::chrono::steady_clock::now()).count();
      auto f = next(left);
      if (!f) return std::nullopt;
      if (f->command == command) return f;
    }
    return std::nullopt;
  }
  void send(const std::string& wire) {
    std::lock_guard lock(m_);
    if (!socket_) return;
    boost::system::error_code ec;
    asio::write(*socket_, asio::buffer(wire), ec);
  }
  void send(const stomp::Frame& f) { send(stomp::encode(f)); }
  // The client's CONNECT answered.
  void connected(const std::string& heartbeat = "0,0") {
    stomp::Frame c{"CONNECTED", {{"version", "1.2"}, {"heart-beat", heartbeat}}, ""};
    send(c);
  }
  // Drops the connection in progress; the next one is accepted.
  void close() {
    std::lock_guard lock(m_);
    if (socket_) {
      boost::system::error_code ec;
      socket_->shutdown(asio::ip::tcp::socket::shutdown_both, ec);
    }
  }
  int accepted() {
    std::lock_guard lock(m_);
    return accepted_;
  }
  std::size_t heartbeats() {
    std::lock_guard lock(m_);
    return heartbeats_;
  }
  bool wait_accepted(int n, double seconds) {
    std::unique_lock lock(m_);
    return cv_.wait_for(lock, std::chrono::duration<double>(seconds),
                        [&] { return accepted_ >= n; });
  }

 private:
  void serve() {
    for (;;) {
      auto s = std::make_shared<asio::ip::tcp::socket>(io_);
      boost::system::error_code ec;
      acceptor_.accept(*s, ec);
      if (ec) return;
      {
        std::lock_guard lock(m_);
        if (stopping_) return;
        socket_ = s;
        ++accepted_;
      }
      cv_.notify_all();
      stomp::FrameParser parser;
      char buf[4096];
      for (;;) {
        std::size_t n = s->read_some(asio::buffer(buf), ec);
        if (ec) break;
        std::vector<stomp::Frame> got;
        const std::size_t before = parser.heartbeats();
        if (!parser.feed(std::string_view(buf, n), got)) break;
        std::lock_guard lock(m_);
        heartbeats_ += parser.heartbeats() - before;
        for (auto& f : got) frames_.push_back(std::move(f));
        cv_.notify_all();
      }
      std::lock_guard lock(m_);
      boost::system::error_code ignored;
      s->close(ignored);
      socket_.reset();
      if (stopping_) return;
    }
  }

  asio::io_context io_;
  asio::ip::tcp::acceptor acceptor_;
  std::uint16_t port_ = 0;
  std::thread thread_;
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<stomp::Frame> frames_;
  std::shared_ptr<asio::ip::tcp::socket> socket_;
  int accepted_ = 0;
  std::size_t heartbeats_ = 0;
  bool stopping_ = false;
};

}  // namespace vagus::test
