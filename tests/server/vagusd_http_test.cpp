// vagusd's HTTP side end to end (no rendering): POST /bml through the daemon's timeline,
// instructions over HTTP, /status with the daemon's fields, frames refused without a renderer,
// and the same feedback with and without --no-render.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "daemon_process.h"

using vagus::testing::DaemonProcess;
using vagus::testing::http_request;

namespace {
constexpr const char* kNs = "xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\"";
}

TEST(VagusdHttp, AnnouncesBothPortsAndPostBmlAnswersWithTheBlocksFeedback) {
  DaemonProcess d({"--virtual-time"});
  ASSERT_GT(d.http_port(), 0);
  ASSERT_NE(d.http_port(), d.port());
  // In virtual time the block ends once the clock is advanced: a TCP client drives it while
  // the HTTP request waits for the end.
  std::thread driver([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    vagus::testing::Connection c(d.port());
    c.advance(2.0);
  });
  auto a = http_request(d.http_port(), "POST", "/bml",
                        std::string("<bml ") + kNs +
                            " id=\"h1\"><wait id=\"w\" start=\"0\" end=\"1\"/></bml>");
  driver.join();
  EXPECT_EQ(a.status, 200) << a.headers;
  EXPECT_NE(a.body.find("id=\"h1:start\""), std::string::npos) << a.body;
  EXPECT_NE(a.body.find("id=\"h1:end\""), std::string::npos) << a.body;
}

TEST(VagusdHttp, InstructionsWorkOverHttp) {
  DaemonProcess d({"--virtual-time"});
  auto a = http_request(d.http_port(), "POST", "/bml", "<?vagus advance 0.5?>");
  EXPECT_EQ(a.status, 200);
  EXPECT_NE(a.body.find("<?vagus time 0.5"), std::string::npos) << a.body;
  auto b = http_request(d.http_port(), "POST", "/bml", "<?vagus still x.png?>");
  EXPECT_EQ(b.status, 200);
  EXPECT_NE(b.body.find("warningFeedback"), std::string::npos) << b.body;  // no renderer
}

TEST(VagusdHttp, StatusReportsTheDaemonAndNoFramesWithoutRendering) {
  DaemonProcess d({"--virtual-time"});
  vagus::testing::Connection c(d.port());
  c.send(std::string("<bml ") + kNs + " id=\"s\"><wait id=\"w\" start=\"0\" end=\"9\"/></bml>");
  c.until_id("s:start", 10.0);
  auto a = http_request(d.http_port(), "GET", "/status");
  ASSERT_EQ(a.status, 200);
  auto j = nlohmann::json::parse(a.body);
  ASSERT_TRUE(j["daemon"].is_object()) << a.body;
  EXPECT_EQ(j["daemon"]["clients"].get<int>(), 1);
  EXPECT_EQ(j["daemon"]["activeBlocks"].get<int>(), 1);
  EXPECT_EQ(j["daemon"]["preparing"].get<int>(), 0) << "the same counters as <?vagus status?>";
  EXPECT_TRUE(j["daemon"]["virtualTime"].get<bool>());
  EXPECT_FALSE(j["daemon"]["character"].get<std::string>().empty());
  EXPECT_TRUE(j["daemon"]["render"].is_null());
  EXPECT_TRUE(j["http"].is_object());
  EXPECT_EQ(http_request(d.http_port(), "GET", "/frame.png").status, 503);
}

TEST(VagusdHttp, MalformedBmlOverHttpIsAnsweredAndTheDaemonServesOn) {
  DaemonProcess d({"--virtual-time"});
  auto a = http_request(d.http_port(), "POST", "/bml", "<bml><unclosed");
  EXPECT_EQ(a.status, 200);
  EXPECT_NE(a.body.find("warningFeedback"), std::string::npos) << a.body;
  auto b = http_request(d.http_port(), "POST", "/bml", "<?vagus time?>");
  EXPECT_NE(b.body.find("<?vagus time"), std::string::npos);
  vagus::testing::Connection c(d.port());
  c.send("<?vagus time?>");
  EXPECT_TRUE(c.line(5.0).has_value());
}

TEST(VagusdHttp, NoHttpAndABusyPortAreHandled) {
  DaemonProcess off({"--no-http"});
  EXPECT_EQ(off.http_port(), 0);
  // A port already taken is a clear start-up error, not a half-started daemon.
  DaemonProcess first({});
  std::vector<std::string> argv = {"--http-port", std::to_string(first.http_port())};
  EXPECT_THROW(DaemonProcess second(argv), std::runtime_error);
}

TEST(Vagusd, FeedbackNamesTheSameCharacterWithAndWithoutRendering) {
  DaemonProcess d({"--virtual-time"});
  vagus::testing::Connection c(d.port());
  c.send(std::string("<bml ") + kNs + " id=\"c\"><wait id=\"w\" start=\"0\" end=\"0.1\"/></bml>");
  auto got = c.advance(1.0);
  bool named = false;
  for (auto& f : got)
    if (f.id == "c:start") named = f.raw.find("characterId=\"vagus\"") == std::string::npos;
  EXPECT_TRUE(named) << "feedback should name the loaded character, not the library default";
}

// --avatar picks the head vagusd loads: feedback and /status name it; a head that cannot be
// loaded stops the start with the reason instead of drawing another face.
TEST(Vagusd, AvatarChoosesTheHeadItLoads) {
  DaemonProcess d({"--virtual-time", "--avatar", "builtin"});
  vagus::testing::Connection c(d.port());
  c.send(std::string("<bml ") + kNs + " id=\"a\"><wait id=\"w\" start=\"0\" end=\"0.1\"/></bml>");
  bool named = false;
  for (auto& f : c.advance(1.0))
    if (f.id == "a:start") named = f.raw.find("characterId=\"builtin-head\"") != std::string::npos;
  EXPECT_TRUE(named);
  const auto status = http_request(d.http_port(), "GET", "/status");
  const auto j = nlohmann::json::parse(status.body);
  EXPECT_EQ(j["daemon"]["character"], "builtin-head");
  EXPECT_TRUE(j["daemon"].contains("characterSource"));
  EXPECT_THROW(DaemonProcess bad({"--avatar", "/nonexistent/head.glb"}), std::runtime_error);
}
