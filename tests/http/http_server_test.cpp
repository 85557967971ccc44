// HttpServer in-process with fake hooks, spoken to by blocking asio clients.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "http_fixture.h"
#include "vagus/image_io.h"

namespace vagus::http {
namespace {

using namespace vagus::http::test;

TEST_F(HttpServerTest, PicksAFreePort) {
  start();
  EXPECT_NE(server_->port(), 0);
}

TEST_F(HttpServerTest, FrameJpgDecodesToTheLatestFrame) {
  start();
  frame_ = make_frame(64, 48, 7);
  const auto r = get("GET /frame.jpg HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  ASSERT_EQ(status_of(r), 200) << r.substr(0, 200);
  EXPECT_EQ(header_of(r, "Content-Type"), "image/jpeg");
  EXPECT_EQ(header_of(r, "X-Vagus-Sequence"), "7");
  EXPECT_EQ(header_of(r, "X-Vagus-Time"), "3.500000");
  const std::string body = body_of(r);
  EXPECT_EQ(std::to_string(body.size()), header_of(r, "Content-Length"));
  std::string error;
  auto decoded = decode_jpeg(std::vector<std::uint8_t>(body.begin(), body.end()), &error);
  ASSERT_TRUE(decoded) << error;
  EXPECT_EQ(decoded->width, 64);
  EXPECT_EQ(decoded->height, 48);
}

TEST_F(HttpServerTest, FramePngIsLossless) {
  start();
  frame_ = make_frame(16, 8, 3);
  const auto r = get("GET /frame.png HTTP/1.1\r\n\r\n");
  ASSERT_EQ(status_of(r), 200);
  EXPECT_EQ(header_of(r, "Content-Type"), "image/png");
  const std::string body = body_of(r);
  ASSERT_GT(body.size(), 8u);
  EXPECT_EQ(body.substr(1, 3), "PNG");
  // Asked again for the same frame: the same bytes (from the cache).
  EXPECT_EQ(body_of(get("GET /frame.png HTTP/1.1\r\n\r\n")), body);
}

TEST_F(HttpServerTest, NoFrameYetIs503) {
  start();
  EXPECT_EQ(status_of(get("GET /frame.jpg HTTP/1.1\r\n\r\n")), 503);
  EXPECT_EQ(status_of(get("GET /frame.png HTTP/1.1\r\n\r\n")), 503);
}

TEST_F(HttpServerTest, StatusCombinesTheHookAndTheViewers) {
  start();
  const auto r = get("GET /status HTTP/1.1\r\n\r\n");
  ASSERT_EQ(status_of(r), 200);
  EXPECT_EQ(header_of(r, "Content-Type"), "application/json");
  const auto j = nlohmann::json::parse(body_of(r));
  EXPECT_EQ(j["daemon"]["clients"], 2);
  EXPECT_EQ(j["http"]["viewers"].size(), 0u);
  EXPECT_EQ(j["http"]["port"], server_->port());
}

TEST_F(HttpServerTest, StatusWithInvalidHookJsonSaysNull) {
  status_ = "not json";
  start();
  const auto j = nlohmann::json::parse(body_of(get("GET /status HTTP/1.0\r\n\r\n")));
  EXPECT_TRUE(j["daemon"].is_null());
}

TEST_F(HttpServerTest, PostBmlAnswersWithTheFeedbackUntilTheEnd) {
  start();
  const std::string bml = R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b1"/>)";
  const auto r = get("POST /bml HTTP/1.1\r\nContent-Type: text/xml\r\nContent-Length: " +
                     std::to_string(bml.size()) + "\r\n\r\n" + bml);
  ASSERT_EQ(status_of(r), 200) << r;
  EXPECT_EQ(header_of(r, "Content-Type"), "text/xml; charset=utf-8");
  EXPECT_EQ(body_of(r),
            "<blockProgress id=\"b1:start\" globalTime=\"0.000000\"/>\n"
            "<syncPointProgress id=\"b1:h1:stroke\"/>\n"
            "<blockProgress id=\"b1:end\" globalTime=\"1.000000\"/>\n");
  ASSERT_EQ(performed_.size(), 1u);
  EXPECT_EQ(performed_[0], bml);
}

TEST_F(HttpServerTest, PostBmlBodyInSeveralWrites) {
  start();
  Client c(server_->port());
  c.write("POST /bml HTTP/1.1\r\nContent-Length: 14\r\n\r\n<bml");
  std::this_thread::sleep_for(20ms);
  c.write(" id=\"b\"/>");
  c.write("?");  // the 14th byte
  EXPECT_EQ(status_of(c.read_all()), 200);
  ASSERT_EQ(performed_.size(), 1u);
  EXPECT_EQ(performed_[0], "<bml id=\"b\"/>?");
}

TEST_F(HttpServerTest, HalfClosedClientStillGetsTheFeedback) {
  start();
  Client c(server_->port());
  c.write("POST /bml HTTP/1.1\r\nContent-Length: 13\r\n\r\n<bml id=\"b\"/>");
  c.socket().shutdown(tcp::socket::shutdown_send);  // as nc -N does
  const auto r = c.read_all();
  EXPECT_EQ(status_of(r), 200);
  EXPECT_NE(body_of(r).find("b1:end"), std::string::npos);
}

TEST_F(HttpServerTest, OversizedBodyStillSendingGets413NotReset) {
  HttpOptions o;
  o.max_body_bytes = 1000;
  start(o);
  Client c(server_->port());
  const std::string body(200000, 'x');
  c.write("POST /bml HTTP/1.1\r\nContent-Length: 200000\r\n\r\n");
  boost::system::error_code ec;
  asio::write(c.socket(), asio::buffer(body), ec);  // the server may stop reading; fine
  c.socket().shutdown(tcp::socket::shutdown_send, ec);
  EXPECT_EQ(status_of(c.read_all()), 413);
}

TEST_F(HttpServerTest, OversizedBodyIs413) {
  HttpOptions o;
  o.max_body_bytes = 100;
  start(o);
  EXPECT_EQ(status_of(get("POST /bml HTTP/1.1\r\nContent-Length: 101\r\n\r\n")), 413);
  EXPECT_TRUE(performed_.empty());
}

TEST_F(HttpServerTest, BmlTimeoutAnswers504WithTheLinesSoFar) {
  HttpOptions o;
  o.bml_timeout_s = 0.1;
  never_end_ = true;
  start(o);
  const auto r = get("POST /bml HTTP/1.1\r\nContent-Length: 3\r\n\r\nabc");
  EXPECT_EQ(status_of(r), 504);
  EXPECT_EQ(body_of(r), "<blockProgress id=\"b1:start\" globalTime=\"0.000000\"/>\n");
}

TEST_F(HttpServerTest, BadRequestsAreAnsweredNotCrashed) {
  start();
  EXPECT_EQ(status_of(get("GARBAGE\r\n\r\n")), 400);
  EXPECT_EQ(status_of(get("GET nopath HTTP/1.1\r\n\r\n")), 400);
  EXPECT_EQ(status_of(get("GET / HTTP/1.1\r\nno colon here\r\n\r\n")), 400);
  EXPECT_EQ(status_of(get("GET /status HTTP/2.0\r\n\r\n")), 505);
  EXPECT_EQ(status_of(get("POST /bml HTTP/1.1\r\nContent-Length: x1\r\n\r\n")), 400);
  EXPECT_EQ(status_of(get("POST /bml HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n")), 411);
  EXPECT_EQ(status_of(get("POST /bml HTTP/1.1\r\n\r\n")), 400);  // empty document
  EXPECT_EQ(status_of(get("GET /nothing HTTP/1.1\r\n\r\n")), 404);
  const auto r = get("GET /bml HTTP/1.1\r\n\r\n");
  EXPECT_EQ(status_of(r), 405);
  EXPECT_EQ(header_of(r, "Allow"), "POST");
  EXPECT_EQ(status_of(get("DELETE /frame.jpg HTTP/1.1\r\n\r\n")), 405);
  EXPECT_EQ(status_of(get("GET / HTTP/1.1\r\n\r\n")), 200);
}

TEST_F(HttpServerTest, OversizedHeaderIs431) {
  HttpOptions o;
  o.max_header_bytes = 1024;
  start(o);
  EXPECT_EQ(status_of(get("GET / HTTP/1.1\r\nX-Big: " + std::string(2000, 'a') + "\r\n\r\n")),
            431);
}

TEST_F(HttpServerTest, SilentClientTimesOutWith408) {
  HttpOptions o;
  o.request_timeout_s = 0.1;
  start(o);
  Client c(server_->port());
  c.write("GET /sta");
  EXPECT_EQ(status_of(c.read_all()), 408);
}

TEST_F(HttpServerTest, ConnectionsOverTheLimitGet503) {
  HttpOptions o;
  o.max_connections = 2;
  start(o);
  Client a(server_->port()), b(server_->port());
  ASSERT_TRUE(eventually([&] { return server_->stats().connections == 2; }));
  EXPECT_EQ(status_of(get("GET /status HTTP/1.1\r\n\r\n")), 503);
  EXPECT_EQ(server_->stats().refused, 1u);
}

struct Part {
  std::string head, jpeg;
};

Part read_part(Client& c) {
  Part p;
  p.head = c.read_until("\r\n\r\n");
  const auto length = std::stoul(header_of("\r\n" + p.head, "Content-Length"));
  p.jpeg = c.read_exactly(length);
  EXPECT_EQ(c.read_exactly(2), "\r\n");
  return p;
}

TEST_F(HttpServerTest, MjpegStreamCarriesEveryFrameBetweenBoundaries) {
  start();
  Client c(server_->port());
  c.write("GET /stream.mjpg HTTP/1.1\r\n\r\n");
  const auto head = c.read_until("\r\n\r\n");
  EXPECT_EQ(status_of(head), 200);
  EXPECT_EQ(header_of(head, "Content-Type"), "multipart/x-mixed-replace; boundary=vagusframe");
  ASSERT_TRUE(eventually([&] { return server_->stats().viewers.size() == 1; }));
  for (std::uint64_t seq = 1; seq <= 3; ++seq) {
    server_->publish(*make_frame(32, 24, seq));
    const Part p = read_part(c);
    EXPECT_EQ(p.head.rfind("--vagusframe\r\n", 0), 0u) << p.head;
    EXPECT_EQ(header_of("\r\n" + p.head, "Content-Type"), "image/jpeg");
    EXPECT_EQ(header_of("\r\n" + p.head, "X-Vagus-Sequence"), std::to_string(seq));
    std::string error;
    auto f = decode_jpeg(std::vector<std::uint8_t>(p.jpeg.begin(), p.jpeg.end()), &error);
    ASSERT_TRUE(f) << error;
    EXPECT_EQ(f->width, 32);
  }
  ASSERT_TRUE(eventually([&] {
    auto s = server_->stats();
    return s.viewers.size() == 1 && s.viewers[0].framesSent == 3;
  }));
  EXPECT_EQ(server_->stats().viewers[0].framesDropped, 0u);
  EXPECT_EQ(server_->stats().framesEncoded, 3u);
}

TEST_F(HttpServerTest, NobodyWatchingMeansNoEncoding) {
  start();
  server_->publish(*make_frame(32, 24, 1));
  EXPECT_EQ(server_->stats().framesPublished, 1u);
  EXPECT_EQ(server_->stats().framesEncoded, 0u);
}

TEST_F(HttpServerTest, SlowViewerDropsFramesWhileFastViewerGetsThemAll) {
  HttpOptions o;
  o.viewer_send_buffer_bytes = 64 * 1024;
  start(o);
  // A small receive window too, so the kernel buffers fill after a frame or two.
  Client slow(server_->port(), 4096);
  slow.write("GET /stream.mjpg HTTP/1.1\r\n\r\n");
  Client fast(server_->port());
  fast.write("GET /stream.mjpg HTTP/1.1\r\n\r\n");
  fast.read_until("\r\n\r\n");
  ASSERT_TRUE(eventually([&] { return server_->stats().viewers.size() == 2; }));
  constexpr int kFrames = 60;
  for (int seq = 1; seq <= kFrames; ++seq) {
    server_->publish(*make_frame(256, 256, static_cast<std::uint64_t>(seq), true));
    const Part p = read_part(fast);
    ASSERT_EQ(header_of("\r\n" + p.head, "X-Vagus-Sequence"), std::to_string(seq));
  }
  ASSERT_TRUE(eventually([&] {
    for (const auto& v : server_->stats().viewers)
      if (v.framesSent == kFrames) return true;
    return false;
  }));
  const auto stats = server_->stats();
  ASSERT_EQ(stats.viewers.size(), 2u);
  std::uint64_t fast_dropped = 1, slow_dropped = 0;
  for (const auto& v : stats.viewers) {
    if (v.framesSent == kFrames) fast_dropped = v.framesDropped;
    else slow_dropped = v.framesDropped;
  }
  EXPECT_EQ(fast_dropped, 0u);
  EXPECT_GT(slow_dropped, 0u);
  EXPECT_EQ(stats.framesEncoded, static_cast<std::uint64_t>(kFrames));  // once, not per viewer
  const auto j = nlohmann::json::parse(body_of(get("GET /status HTTP/1.1\r\n\r\n")));
  EXPECT_EQ(j["http"]["viewers"].size(), 2u);
}

TEST_F(HttpServerTest, DisconnectedViewerIsForgotten) {
  start();
  {
    Client c(server_->port());
    c.write("GET /stream.mjpg HTTP/1.1\r\n\r\n");
    c.read_until("\r\n\r\n");
    ASSERT_TRUE(eventually([&] { return server_->stats().viewers.size() == 1; }));
  }
  server_->publish(*make_frame(32, 24, 1));
  EXPECT_TRUE(eventually([&] { return server_->stats().viewers.empty(); }));
  EXPECT_TRUE(eventually([&] { return server_->stats().connections == 0; }));
  server_->publish(*make_frame(32, 24, 2));  // nobody left: no encoding, no crash
  EXPECT_EQ(status_of(get("GET /status HTTP/1.1\r\n\r\n")), 200);
}

TEST_F(HttpServerTest, WebSocketCarriesStatusAndFeedback) {
  HttpOptions o;
  o.ws_status_interval_s = 0;  // the status line on connect only, so the order is known
  start(o);
  Client c(server_->port());
  c.write("GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
          "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
  const auto head = c.read_until("\r\n\r\n");
  EXPECT_EQ(status_of(head), 101) << head;
  EXPECT_EQ(header_of(head, "Sec-WebSocket-Accept"), "s3pPLMBiTxaQ9kYGzzhZRbK+xOo=");
  const auto status = nlohmann::json::parse(read_ws_text(c));
  EXPECT_EQ(status["daemon"]["time"], 1.5);
  EXPECT_EQ(status["http"]["websockets"], 1);
  c.write(masked_text_frame("<bml id=\"b1\"/>"));
  EXPECT_EQ(read_ws_text(c), "<blockProgress id=\"b1:start\" globalTime=\"0.000000\"/>");
  EXPECT_EQ(read_ws_text(c), "<syncPointProgress id=\"b1:h1:stroke\"/>");
  EXPECT_EQ(read_ws_text(c), "<blockProgress id=\"b1:end\" globalTime=\"1.000000\"/>");
  // Close: the server echoes a close frame and hangs up.
  std::string close_frame = {static_cast<char>(0x88), static_cast<char>(0x80), 0, 0, 0, 0};
  c.write(close_frame);
  const auto rest = c.read_all();
  ASSERT_GE(rest.size(), 2u);
  EXPECT_EQ(static_cast<std::uint8_t>(rest[0]), 0x88);
  EXPECT_TRUE(eventually([&] { return server_->stats().websockets == 0; }));
}

TEST_F(HttpServerTest, WebSocketHandshakeRefusals) {
  start();
  EXPECT_EQ(status_of(get("GET /ws HTTP/1.1\r\n\r\n")), 400);
  EXPECT_EQ(status_of(get("GET /ws HTTP/1.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                          "Sec-WebSocket-Key: abc\r\nSec-WebSocket-Version: 8\r\n\r\n")),
            426);
}

TEST_F(HttpServerTest, UnmaskedClientFrameClosesWithProtocolError) {
  HttpOptions o;
  o.ws_status_interval_s = 0;
  start(o);
  Client c(server_->port());
  c.write("GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: keep-alive, Upgrade\r\n"
          "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n");
  c.read_until("\r\n\r\n");
  read_ws_text(c);
  c.write(std::string{static_cast<char>(0x81), 2, 'h', 'i'});
  const auto rest = c.read_all();
  ASSERT_GE(rest.size(), 4u);
  EXPECT_EQ(static_cast<std::uint8_t>(rest[0]), 0x88);
  EXPECT_EQ((static_cast<std::uint8_t>(rest[2]) << 8) | static_cast<std::uint8_t>(rest[3]), 1002);
  EXPECT_TRUE(performed_.empty());
}

}  // namespace
}  // namespace vagus::http
