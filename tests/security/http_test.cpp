// Attacks on the HTTP side (docs/HTTP.md, "Who may ask" and "Limits"): an HttpServer
// in-process with hooks, spoken to the way a hostile page, a rebinding DNS name or a
// misbehaving WebSocket client would.
#include <gtest/gtest.h>

#include <fstream>

#include "../http/http_fixture.h"
#include "vagus/http/request.h"

namespace vagus::http {
namespace {

using namespace vagus::http::test;

// Hooks that record what was performed and answer each message with lines_per_message_
// lines of line_pad_ extra bytes, at once.
class HttpAttack : public HttpServerTest {
 protected:
  void set_hooks() override {
    hooks_.latest_frame = [this]() -> std::shared_ptr<const HttpFrame> { return frame_; };
    hooks_.status_json = [] { return std::string("{}"); };
    hooks_.perform_bml = [this](std::string xml, std::string, FeedbackCallback cb) {
      {
        std::lock_guard lock(mutex_);
        performed_.push_back(xml);
      }
      std::vector<std::string> lines;
      for (int i = 0; i < lines_per_message_; ++i)
        lines.push_back("<blockProgress id=\"b1:" + std::to_string(i) + "\" pad=\"" +
                        std::string(line_pad_, 'x') + "\"/>");
      cb(std::move(lines), true);
    };
    frame_ = make_frame(8, 8, 1);
  }
  std::string post_bml(const std::string& headers, const std::string& body = "<bml id=\"b1\"/>") {
    return get("POST /bml HTTP/1.1\r\nHost: 127.0.0.1\r\n" + headers + "Content-Length: " +
               std::to_string(body.size()) + "\r\n\r\n" + body);
  }
  std::size_t performed() {
    std::lock_guard lock(mutex_);
    return performed_.size();
  }

  int lines_per_message_ = 1;
  std::size_t line_pad_ = 0;
};

// The close code the server sends once it fails the connection (messages before it skipped).
int close_code(Client& c) {
  for (int i = 0; i < 100; ++i) {
    const WsMessage m = read_ws_message(c);
    if (m.opcode != 0x8) continue;
    if (m.payload.size() < 2) return 0;
    return static_cast<std::uint8_t>(m.payload[0]) << 8 | static_cast<std::uint8_t>(m.payload[1]);
  }
  return -1;
}

std::size_t rss_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * 4096;
}

TEST_F(HttpAttack, ForeignHostIsRefusedOnStatusAndFrames) {  // DNS rebinding
  start();
  for (const char* path : {"/status", "/frame.png", "/stream.mjpg"}) {
    const auto r = get(std::string("GET ") + path + " HTTP/1.1\r\nHost: attacker.example:7580\r\n\r\n");
    EXPECT_EQ(status_of(r), 421) << path;
    EXPECT_EQ(r.find("{"), std::string::npos) << "no status leaks: " << r;
  }
  EXPECT_EQ(status_of(get("GET /frame.png HTTP/1.1\r\nHost: localhost:7580\r\n\r\n")), 200);
  EXPECT_EQ(status_of(get("GET /status HTTP/1.1\r\nHost: [::1]:1\r\n\r\n")), 200);
}

TEST_F(HttpAttack, AllowedHostIsServed) {
  HttpOptions o;
  o.allow_hosts = {"face.lan"};
  start(o);
  EXPECT_EQ(status_of(get("GET /status HTTP/1.1\r\nHost: face.lan:7580\r\n\r\n")), 200);
  EXPECT_EQ(status_of(get("GET /status HTTP/1.1\r\nHost: other.lan\r\n\r\n")), 421);
}

TEST_F(HttpAttack, CrossOriginTextPlainPostPerformsNothing) {
  start();
  EXPECT_EQ(status_of(post_bml("Origin: http://attacker.example\r\nContent-Type: text/plain\r\n")), 403);
  EXPECT_EQ(status_of(post_bml("Origin: null\r\nContent-Type: application/xml\r\n")), 403);
  // Same origin but a type a page may send without a preflight: refused too.
  const std::string own = "Origin: http://127.0.0.1:" + std::to_string(server_->port()) + "\r\n";
  EXPECT_EQ(status_of(post_bml(own + "Content-Type: text/plain;charset=UTF-8\r\n")), 415);
  EXPECT_EQ(performed(), 0u);
  EXPECT_EQ(status_of(post_bml(own + "Content-Type: text/xml\r\n")), 200);
  EXPECT_EQ(performed(), 1u);
}

TEST_F(HttpAttack, FormContentTypesAreRefused) {
  start();
  EXPECT_EQ(status_of(post_bml("Content-Type: application/x-www-form-urlencoded\r\n")), 415);
  EXPECT_EQ(status_of(post_bml("Content-Type: multipart/form-data; boundary=zz\r\n")), 415);
  EXPECT_EQ(performed(), 0u);
  // The preflight a foreign page would need gets no Access-Control-Allow-* header.
  const auto r = get("OPTIONS /bml HTTP/1.1\r\nHost: 127.0.0.1\r\nOrigin: http://attacker.example\r\n"
                     "Access-Control-Request-Method: POST\r\n\r\n");
  EXPECT_NE(status_of(r), 200);
  EXPECT_EQ(r.find("Access-Control-Allow"), std::string::npos);
}

TEST_F(HttpAttack, WebSocketFromAForeignOriginIsRefused) {
  start();
  Client c(server_->port());
  c.write(ws_upgrade("", "Origin: http://attacker.example\r\n"));
  EXPECT_EQ(status_of(c.read_all()), 403);
  EXPECT_EQ(server_->stats().websockets, 0u);
}

TEST_F(HttpAttack, NoOriginIsAllowed) {  // programs, not pages
  start();
  EXPECT_EQ(status_of(post_bml("Content-Type: application/xml\r\n")), 200);
  EXPECT_EQ(status_of(post_bml("")), 200);  // no Content-Type either (nc, scripts)
  Client c(server_->port());
  c.write(ws_upgrade(""));
  EXPECT_EQ(status_of(c.read_until("\r\n\r\n")), 101);
  const std::string own = "Origin: http://localhost:" + std::to_string(server_->port()) + "\r\n";
  Client d(server_->port());
  d.write(ws_upgrade("", own));
  EXPECT_EQ(status_of(d.read_until("\r\n\r\n")), 101);
}

TEST_F(HttpAttack, TokenIsRequiredWhenSet) {
  HttpOptions o;
  o.token = "s3cret-token";
  start(o);
  auto status = [&](const std::string& target, const std::string& headers = {}) {
    return status_of(get("GET " + target + " HTTP/1.1\r\nHost: 127.0.0.1\r\n" + headers + "\r\n"));
  };
  EXPECT_EQ(status("/status"), 401);                                       // missing
  EXPECT_EQ(status("/frame.png"), 401);
  EXPECT_EQ(status("/status", "Authorization: Bearer s3cret-tokeX\r\n"), 401);  // wrong
  EXPECT_EQ(status("/status?token=s3cret"), 401);
  EXPECT_EQ(status("/status", "X-Vagus-Token: \r\n"), 401);
  EXPECT_EQ(status("/status", "Authorization: Bearer s3cret-token\r\n"), 200);  // header
  EXPECT_EQ(status("/status", "X-Vagus-Token: s3cret-token\r\n"), 200);
  const auto r = get("GET /?token=s3cret-token HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");  // query
  EXPECT_EQ(status_of(r), 200);
  const std::string cookie = token_cookie_name(server_->port()) + "=s3cret-token";
  EXPECT_NE(header_of(r, "Set-Cookie").find(cookie), std::string::npos) << r;
  EXPECT_NE(header_of(r, "Set-Cookie").find("SameSite=Strict"), std::string::npos);
  EXPECT_EQ(status("/frame.png", "Cookie: a=b; " + cookie + "\r\n"), 200);  // the panel's files
  EXPECT_EQ(status_of(post_bml("Content-Type: application/xml\r\n")), 401);
  EXPECT_EQ(performed(), 0u);
  Client c(server_->port());
  c.write(ws_upgrade("?token=s3cret-token"));
  EXPECT_EQ(status_of(c.read_until("\r\n\r\n")), 101);
  Client d(server_->port());
  d.write(ws_upgrade(""));
  EXPECT_EQ(status_of(d.read_all()), 401);
}

TEST_F(HttpAttack, UnreadPingsDoNotQueuePongs) {
  HttpOptions o;
  o.ws_status_interval_s = 0;
  start(o);
  Client c(server_->port(), 4096);
  c.write(ws_upgrade(""));
  c.read_until("\r\n\r\n");
  c.socket().set_option(asio::socket_base::send_buffer_size(4096));
  c.socket().non_blocking(true);
  // Pings of the largest legal size, never reading a pong. The server answers each pong
  // before it reads the next frame, so once the pongs back up it stops reading: the pings
  // back up in the kernel and the writer is held off, instead of the server queueing pongs.
  const std::string ping = masked_frame(0x89, std::string(125, 'p'));
  constexpr std::size_t kPings = 200000;  // 26 MB of pings, 25 MB of pongs
  const std::size_t before = rss_bytes();
  std::size_t sent_bytes = 0;
  auto last_progress = std::chrono::steady_clock::now();
  std::string pending;
  for (std::size_t n = 0; n < kPings || !pending.empty();) {
    if (pending.empty()) {
      for (int i = 0; i < 64 && n < kPings; ++i, ++n) pending += ping;
    }
    boost::system::error_code ec;
    const std::size_t k = c.socket().write_some(asio::buffer(pending), ec);
    if (ec == asio::error::would_block) {
      if (std::chrono::steady_clock::now() - last_progress > 500ms) break;
      std::this_thread::sleep_for(1ms);
      continue;
    }
    ASSERT_FALSE(ec) << ec.message();
    pending.erase(0, k);
    sent_bytes += k;
    last_progress = std::chrono::steady_clock::now();
  }
  std::this_thread::sleep_for(200ms);
  const std::size_t growth = rss_bytes() > before ? rss_bytes() - before : 0;
  EXPECT_LT(sent_bytes, kPings * ping.size()) << "the server never stopped reading";
  EXPECT_LT(growth, std::size_t{16} << 20) << "pongs were queued";
  // The connection is still sound: the status message, then the pongs, in order.
  c.socket().non_blocking(false);
  EXPECT_EQ(read_ws_message(c).opcode, 0x1);
  for (int i = 0; i < 100; ++i) {
    const WsMessage m = read_ws_message(c);
    ASSERT_EQ(m.opcode, 0xA);
    ASSERT_EQ(m.payload, std::string(125, 'p'));
  }
}

TEST_F(HttpAttack, OverLongMessageClosesWith1009) {
  HttpOptions o;
  o.ws_max_message_bytes = 1000;
  o.ws_status_interval_s = 0;
  start(o);
  Client c(server_->port());
  c.write(ws_upgrade(""));
  c.read_until("\r\n\r\n");
  c.write(masked_frame(0x81, std::string(1001, 'a')));
  EXPECT_EQ(close_code(c), 1009);
  EXPECT_EQ(performed(), 0u);
  Client d(server_->port());  // in fragments, the whole message counts
  d.write(ws_upgrade(""));
  d.read_until("\r\n\r\n");
  d.write(masked_frame(0x01, std::string(600, 'a')) + masked_frame(0x80, std::string(600, 'a')));
  EXPECT_EQ(close_code(d), 1009);
  EXPECT_EQ(performed(), 0u);
}

TEST_F(HttpAttack, FragmentedOrOversizedPingFailsTheConnection) {  // RFC 6455 5.5
  HttpOptions o;
  o.ws_status_interval_s = 0;
  start(o);
  for (const std::string& frame : {masked_frame(0x09, "x"), masked_frame(0x89, std::string(126, 'p'))}) {
    Client c(server_->port());
    c.write(ws_upgrade(""));
    c.read_until("\r\n\r\n");
    c.write(frame);
    EXPECT_EQ(close_code(c), 1002);
    c.read_all();  // and the server hangs up
  }
  EXPECT_TRUE(eventually([&] { return server_->stats().websockets == 0; }));
}

TEST_F(HttpAttack, InvalidUtf8TextClosesWith1007) {
  HttpOptions o;
  o.ws_status_interval_s = 0;
  start(o);
  Client c(server_->port());
  c.write(ws_upgrade(""));
  c.read_until("\r\n\r\n");
  c.write(masked_frame(0x81, "<bml id=\"\xff\xfe\"/>"));
  EXPECT_EQ(close_code(c), 1007);
  EXPECT_EQ(performed(), 0u);
}

TEST_F(HttpAttack, PostAnswerBeyondTheCapIsCut) {
  HttpOptions o;
  o.max_bml_answer_bytes = 4096;
  lines_per_message_ = 200;
  line_pad_ = 100;
  start(o);
  const auto r = post_bml("Content-Type: application/xml\r\n");
  ASSERT_EQ(status_of(r), 200);
  const std::string body = body_of(r);
  EXPECT_LT(body.size(), 4096u + 300u);
  const auto last = body.rfind('\n', body.size() - 2);
  const std::string last_line = body.substr(last + 1);
  EXPECT_EQ(last_line.rfind("<warningFeedback", 0), 0u) << last_line;
  EXPECT_NE(last_line.find("truncated"), std::string::npos) << last_line;
}

TEST_F(HttpAttack, ClientThatNeverReadsIsClosedAtTheOutputCap) {
  HttpOptions o;
  o.max_output_bytes = 256 * 1024;
  o.ws_status_interval_s = 0;
  line_pad_ = 16 * 1024;
  start(o);
  Client c(server_->port(), 4096);
  c.write(ws_upgrade(""));
  c.read_until("\r\n\r\n");
  ASSERT_TRUE(eventually([&] { return server_->stats().websockets == 1; }));
  // Each message brings 16 KiB of feedback that is never read.
  const std::string message = masked_frame(0x81, "<bml id=\"b1\"/>");
  boost::system::error_code ec;
  for (int i = 0; i < 4000 && !ec; ++i) asio::write(c.socket(), asio::buffer(message), ec);
  EXPECT_TRUE(eventually([&] { return server_->stats().outputOverflows == 1; }));
  EXPECT_TRUE(eventually([&] { return server_->stats().websockets == 0; }));
}

}  // namespace
}  // namespace vagus::http
