// Attacks on output paths and on takes, against the real vagusd (no rendering: clip takes)
// and the daemon library (the ownership rule with and without --allow-foreign-stop).
// Stills and recordings, which need rendering, are in tests/gl_security/paths_test.cpp.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <condition_variable>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "daemon_process.h"
#include "vagus/server/daemon.h"
#include "scratch.h"

namespace {

namespace fs = std::filesystem;
using vagus::test::file_text;
using vagus::testing::Connection;
using vagus::testing::DaemonProcess;
using vagus::testing::Feedback;

fs::path scratch(const std::string& name) {
  const fs::path dir = vagus::test::fresh_temp_dir("vagus_security_paths_" + name);
  fs::create_directories(dir / "out");
  return dir;
}

bool answered(const Feedback& f, const std::string& prefix) {
  return (f.element == "?" && f.id.starts_with(prefix)) || f.element == "warningFeedback";
}

Feedback ask(Connection& c, const std::string& text, const std::string& answer) {
  c.send("<?vagus " + text + "?>\n");
  auto got = c.until([&](const Feedback& f) { return answered(f, answer); });
  if (got.empty()) return {};
  return got.back();
}

// A take from start to stop on one connection: the stop's answer.
Feedback take(Connection& c, const std::string& path) {
  Feedback started = ask(c, "clip start " + path, "clip start");
  if (started.element != "?") return started;
  c.advance(0.2);
  return ask(c, "clip stop", "clip stop");
}

void expect_refused(const Feedback& f, const std::string& rule) {
  EXPECT_EQ(f.element, "warningFeedback") << f.raw;
  EXPECT_NE(f.raw.find(rule), std::string::npos) << "the warning should name the rule: " << f.raw;
}

void expect_still_serving(Connection& c) {
  const std::string s = c.status();
  EXPECT_NE(s.find("status time="), std::string::npos) << s;
}

std::vector<std::string> daemon_args(const fs::path& dir) {
  return {"--virtual-time", "--output-dir", (dir / "out").string()};
}

TEST(SecurityPaths, ClipPathsOutsideTheOutputDirAreRefused) {
  const fs::path dir = scratch("outside");
  DaemonProcess d(daemon_args(dir));
  Connection c(d.port());
  expect_refused(ask(c, "clip start ../escape.json", "clip start"), "(..)");
  expect_refused(ask(c, "clip start a/../../escape.json", "clip start"), "(..)");
  expect_refused(ask(c, "clip start " + (dir / "abs.json").string(), "clip start"), "absolute");
  expect_refused(ask(c, "clip start ./x.json", "clip start"), "(.)");
  expect_refused(ask(c, "clip start a//x.json", "clip start"), "empty component");
  expect_refused(ask(c, "clip start " + std::string(2000, 'a') + ".json", "clip start"), "longer");
  std::string deep;
  for (int i = 0; i < 40; ++i) deep += "d/";
  expect_refused(ask(c, "clip start " + deep + "x.json", "clip start"), "components");
  EXPECT_FALSE(fs::exists(dir / "escape.json"));
  EXPECT_FALSE(fs::exists(dir / "abs.json"));
  EXPECT_TRUE(fs::is_empty(dir / "out"));
  expect_still_serving(c);
}

TEST(SecurityPaths, MalformedUtf8AndControlCharactersAreRefused) {
  const fs::path dir = scratch("utf8");
  DaemonProcess d(daemon_args(dir));
  Connection c(d.port());
  expect_refused(ask(c, "clip start \xff.json", "clip start"), "UTF-8");
  expect_refused(ask(c, "clip start a\xc0\xae\xc0\xae/x.json", "clip start"), "UTF-8");
  expect_refused(ask(c, "clip start a\x01" "b.json", "clip start"), "control");
  EXPECT_TRUE(fs::is_empty(dir / "out"));
  // The daemon goes on serving, this client and a fresh one.
  expect_still_serving(c);
  Connection other(d.port());
  expect_still_serving(other);
}

TEST(SecurityPaths, SymlinkedFolderInsideTheOutputDirIsNotFollowed) {
  const fs::path dir = scratch("linked_folder");
  fs::create_directories(dir / "elsewhere");
  fs::create_directory_symlink(dir / "elsewhere", dir / "out/link");
  DaemonProcess d(daemon_args(dir));
  Connection c(d.port());
  expect_refused(take(c, "link/x.json"), "symlink");
  expect_refused(take(c, "link/deeper/x.json"), "symlink");
  EXPECT_TRUE(fs::is_empty(dir / "elsewhere"));
}

TEST(SecurityPaths, PlantedPartSymlinkRedirectsNothing) {
  const fs::path dir = scratch("planted");
  std::ofstream(dir / "victim") << "precious";
  fs::create_symlink(dir / "victim", dir / "out/take.json.part");
  DaemonProcess d(daemon_args(dir));
  Connection c(d.port());
  Feedback stopped = take(c, "take.json");
  ASSERT_EQ(stopped.element, "?") << stopped.raw;
  EXPECT_EQ(file_text(dir / "victim"), "precious");
  EXPECT_FALSE(fs::is_symlink(dir / "out/take.json"));
  EXPECT_NE(file_text(dir / "out/take.json").find("\"tracks\""), std::string::npos);
}

TEST(SecurityPaths, SymlinkOrFolderDestinationIsRefusedAndLeftAlone) {
  const fs::path dir = scratch("destination");
  std::ofstream(dir / "victim") << "precious";
  fs::create_symlink(dir / "victim", dir / "out/link.json");
  fs::create_directories(dir / "out/folder.json");
  DaemonProcess d(daemon_args(dir));
  Connection c(d.port());
  expect_refused(take(c, "link.json"), "symlink");
  expect_refused(take(c, "folder.json"), "folder");
  EXPECT_EQ(file_text(dir / "victim"), "precious");
  EXPECT_TRUE(fs::is_symlink(dir / "out/link.json"));
  EXPECT_TRUE(fs::is_directory(dir / "out/folder.json"));
}

TEST(SecurityPaths, ReusedNamesReplaceRegularFiles) {
  const fs::path dir = scratch("reuse");
  DaemonProcess d(daemon_args(dir));
  Connection c(d.port());
  ASSERT_EQ(take(c, "panel/take.json").element, "?");
  ASSERT_EQ(take(c, "panel/take.json").element, "?");
  std::size_t names = 0;
  for (const auto& e : fs::directory_iterator(dir / "out/panel")) {
    ++names;
    EXPECT_EQ(e.path().filename(), "take.json") << "no temporary left behind";
  }
  EXPECT_EQ(names, 1u);
}

TEST(SecurityPaths, AnotherClientCannotStopATake) {
  const fs::path dir = scratch("foreign_stop");
  DaemonProcess d(daemon_args(dir));
  Connection a(d.port()), b(d.port());
  ASSERT_EQ(ask(a, "clip start mine.json", "clip start").element, "?");
  expect_refused(ask(b, "clip stop", "clip stop"), "only the client that started a take may stop it");
  // The take goes on, and its owner stops it.
  a.advance(0.2);
  Feedback stopped = ask(a, "clip stop", "clip stop");
  ASSERT_EQ(stopped.element, "?") << stopped.raw;
  EXPECT_TRUE(fs::exists(dir / "out/mine.json"));
}

// The daemon library: ownership across in-process clients and the operator's switch.
struct InProcess {
  explicit InProcess(const fs::path& out, bool allowForeignStop) {
    vagus::server::DaemonOptions o;
    o.bmlPort = 0;
    o.virtualTime = true;
    o.handleSignals = false;
    o.outputDir = out.string();
    o.allowForeignStop = allowForeignStop;
    o.realizer.synthesizeSpeech = false;
    daemon = std::make_unique<vagus::server::Daemon>(o);
    EXPECT_TRUE(daemon->listen().ok());
    io = std::thread([this] { daemon->run(); });
  }
  ~InProcess() {
    daemon->request_shutdown();
    io.join();
  }
  // One submission with `owner`, as the HTTP side makes them; every line until done.
  std::vector<std::string> submit(const std::string& text, const std::string& owner) {
    // Shared with the callback, which may outlive a wait that timed out.
    struct State {
      std::mutex m;
      std::condition_variable cv;
      bool done = false;
      std::vector<std::string> lines;
    };
    auto state = std::make_shared<State>();
    daemon->submit(
        text,
        [state](std::vector<std::string> lines, bool last) {
          std::lock_guard lock(state->m);
          state->lines.insert(state->lines.end(), lines.begin(), lines.end());
          if (last) state->done = true;
          state->cv.notify_all();
        },
        owner);
    std::unique_lock lock(state->m);
    state->cv.wait_for(lock, std::chrono::seconds(10), [&] { return state->done; });
    return state->lines;
  }
  std::unique_ptr<vagus::server::Daemon> daemon;
  std::thread io;
};

bool has(const std::vector<std::string>& lines, const std::string& text) {
  for (const auto& l : lines)
    if (l.find(text) != std::string::npos) return true;
  return false;
}

TEST(SecurityPaths, ATakeWhoseClientLeftMayBeStoppedByAnother) {
  const fs::path dir = scratch("owner_gone");
  DaemonProcess d(daemon_args(dir));
  Connection b(d.port());
  {
    Connection a(d.port());
    ASSERT_EQ(ask(a, "clip start left.json", "clip start").element, "?");
    a.advance(0.2);
  }  // a disconnects; its take goes on, with nobody left to stop it but another client
  Feedback stopped;
  for (int i = 0; i < 100; ++i) {  // the daemon sees the close a moment later
    stopped = ask(b, "clip stop", "clip stop");
    if (stopped.element == "?") break;
    ASSERT_NE(stopped.raw.find("started by another client (tcp:"), std::string::npos) << stopped.raw;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(stopped.element, "?") << stopped.raw;
  EXPECT_TRUE(fs::exists(dir / "out/left.json"));
}

TEST(SecurityPaths, AWebSocketTakeIsStoppedOnlyByThatWebSocket) {
  const fs::path dir = scratch("ws_owner");
  InProcess d(dir / "out", false);
  ASSERT_TRUE(has(d.submit("<?vagus clip start ws.json?>", "ws:1"), "<?vagus clip start "));
  auto foreign = d.submit("<?vagus clip stop?>", "ws:2");
  EXPECT_TRUE(has(foreign, "started by another client (ws:1)"))
      << (foreign.empty() ? std::string("no answer") : foreign.front());
  EXPECT_TRUE(has(d.submit("<?vagus clip stop?>", "ws:1"), "<?vagus clip stop "));
}

TEST(SecurityPaths, AWebSocketThatClosedLeavesItsTakeToOthers) {
  const fs::path dir = scratch("ws_gone");
  InProcess d(dir / "out", false);
  ASSERT_TRUE(has(d.submit("<?vagus clip start gone.json?>", "ws:1"), "<?vagus clip start "));
  d.daemon->owner_gone("ws:9");  // someone else's close changes nothing
  EXPECT_TRUE(has(d.submit("<?vagus clip stop?>", "ws:2"), "started by another client (ws:1)"));
  d.daemon->owner_gone("ws:1");  // as the HTTP server reports a closed WebSocket
  EXPECT_TRUE(has(d.submit("<?vagus clip stop?>", "ws:2"), "<?vagus clip stop "));
}

TEST(SecurityPaths, APostTakeMayBeStoppedByTheNextPost) {
  // The panel's fallback without a WebSocket: each POST is its own connection, answered
  // and gone, so the take it started can be stopped by the next one.
  const fs::path dir = scratch("post_owner");
  InProcess d(dir / "out", false);
  ASSERT_TRUE(has(d.submit("<?vagus clip start post.json?>", "http:1"), "<?vagus clip start "));
  EXPECT_TRUE(has(d.submit("<?vagus clip stop?>", "http:2"), "<?vagus clip stop "));
}

TEST(SecurityPaths, AllowForeignStopLetsAnyClientStop) {
  const fs::path dir = scratch("allow_foreign");
  InProcess d(dir / "out", true);
  ASSERT_TRUE(has(d.submit("<?vagus clip start t.json?>", "tcp:7"), "<?vagus clip start "));
  EXPECT_TRUE(has(d.submit("<?vagus clip stop?>", "ws:3"), "<?vagus clip stop "));
}

}  // namespace
