// In-process clients (Daemon::submit, used by the HTTP side), the speech hook of TickSink,
// and the StateTap's JSON.
#include <gtest/gtest.h>

#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon_process.h"
#include "vagus/server/daemon.h"
#include "vagus/server/options.h"
#include "vagus/server/state_tap.h"

namespace {

constexpr const char* kNs = "xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\"";

// Collects what one submit() gets, and waits for done.
struct Answer {
  std::mutex m;
  std::condition_variable cv;
  std::vector<std::string> lines;
  int calls = 0, doneCalls = 0;
  bool done = false;
  vagus::server::ExternalCallback callback() {
    return [this](std::vector<std::string> got, bool isDone) {
      std::lock_guard lock(m);
      ++calls;
      for (auto& l : got) lines.push_back(std::move(l));
      if (isDone) ++doneCalls, done = true;
      cv.notify_all();
    };
  }
  bool wait(double seconds) {
    std::unique_lock lock(m);
    return cv.wait_for(lock, std::chrono::duration<double>(seconds), [this] { return done; });
  }
  bool has(const std::string& needle) {
    std::lock_guard lock(m);
    for (auto& l : lines)
      if (l.find(needle) != std::string::npos) return true;
    return false;
  }
};

struct Running {
  explicit Running(vagus::server::DaemonOptions o) : daemon(o) {
    EXPECT_TRUE(daemon.listen().ok());
  }
  void start() {
    io = std::thread([this] { rc = daemon.run(); });
  }
  ~Running() {
    daemon.request_shutdown();
    if (io.joinable()) io.join();
  }
  vagus::server::Daemon daemon;
  std::thread io;
  int rc = -1;
};

vagus::server::DaemonOptions real_time() {
  vagus::server::DaemonOptions o;
  o.bmlPort = 0;
  o.handleSignals = false;
  return o;
}

}  // namespace

TEST(DaemonSubmit, ADocumentsFeedbackEndsWithDoneAfterItsBlockEnds) {
  Running r(real_time());
  r.start();
  Answer a;
  r.daemon.submit(std::string("<bml ") + kNs + " id=\"s1\"><wait id=\"w\" start=\"0\" end=\"0.2\"/></bml>",
                  a.callback());
  ASSERT_TRUE(a.wait(10.0));
  EXPECT_TRUE(a.has("id=\"s1:start\""));
  EXPECT_TRUE(a.has("id=\"s1:end\""));
  std::lock_guard lock(a.m);
  EXPECT_EQ(a.doneCalls, 1);
  EXPECT_TRUE(a.lines.back().find("s1:end") != std::string::npos) << a.lines.back();
}

TEST(DaemonSubmit, InstructionsAreAnsweredLikeATcpClients) {
  auto o = real_time();
  o.virtualTime = true;
  Running r(o);
  r.start();
  Answer a;
  r.daemon.submit("<?vagus advance 1.5?>", a.callback());
  ASSERT_TRUE(a.wait(10.0));
  EXPECT_TRUE(a.has("<?vagus time 1.5"));
  Answer b;
  r.daemon.submit("<?vagus status?>", b.callback());
  ASSERT_TRUE(b.wait(10.0));
  EXPECT_TRUE(b.has("time=1.5"));
}

TEST(DaemonSubmit, MalformedAndIncompleteInputGetWarningsAndDone) {
  Running r(real_time());
  r.start();
  Answer a;
  r.daemon.submit(std::string("<bml ") + kNs + " id=\"x\"><gaze", a.callback());
  ASSERT_TRUE(a.wait(10.0));
  EXPECT_TRUE(a.has("incomplete document"));
  Answer b;
  r.daemon.submit(std::string("<bml ") + kNs + " id=\"y\"><nonsense id=\"n\"/></bml>",
                  b.callback());
  ASSERT_TRUE(b.wait(10.0));
  EXPECT_TRUE(b.has("warningFeedback"));
}

TEST(DaemonSubmit, TcpClientsAreServedAlongsideAndNothingIsCrossed) {
  auto o = real_time();
  o.virtualTime = true;
  Running r(o);
  r.start();
  vagus::testing::Connection c(r.daemon.bml_port());
  Answer a;
  r.daemon.submit(std::string("<bml ") + kNs + " id=\"ext\"><wait id=\"w\" start=\"0\" end=\"0.5\"/></bml>",
                  a.callback());
  c.send(std::string("<bml ") + kNs + " id=\"tcp\"><wait id=\"w\" start=\"0\" end=\"0.25\"/></bml>");
  auto got = c.advance(1.0);
  bool tcpEnd = false, extSeen = false;
  for (auto& f : got) {
    tcpEnd |= f.id == "tcp:end";
    extSeen |= f.raw.find("ext") != std::string::npos;
  }
  EXPECT_TRUE(tcpEnd);
  EXPECT_FALSE(extSeen);
  ASSERT_TRUE(a.wait(10.0));
  EXPECT_TRUE(a.has("ext:end"));
  EXPECT_FALSE(a.has("tcp"));
  EXPECT_EQ(r.daemon.stats().droppedLines, 0u);
}

TEST(DaemonSubmit, ShutdownReleasesEveryWaitingCaller) {
  Answer a;
  {
    Running r(real_time());
    r.start();
    r.daemon.submit(std::string("<bml ") + kNs + " id=\"long\"><wait id=\"w\" start=\"0\" end=\"100\"/></bml>",
                    a.callback());
    // Wait until it has started, then stop the daemon.
    for (int i = 0; i < 200 && !a.has("long:start"); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(a.wait(5.0));
  EXPECT_TRUE(a.has("long:end"));  // end_all gives the end feedback before done
}

TEST(DaemonSubmit, ShutdownHooksRunBeforeRunReturns) {
  Running r(real_time());
  bool ran = false;
  r.daemon.on_shutdown([&] { ran = true; });
  r.start();
  r.daemon.request_shutdown();
  r.io.join();
  EXPECT_TRUE(ran);
  EXPECT_EQ(r.rc, 0);
}

namespace {
class SpeechSink : public vagus::server::TickSink {
 public:
  void tick(double, const vagus::FaceState&) override {}
  bool wants_speech() const override { return true; }
  void speech(double time, const std::vector<vagus::SpeechAudio>& u) override {
    std::lock_guard lock(m);
    calls.push_back({time, u.size()});
  }
  std::mutex m;
  std::vector<std::pair<double, std::size_t>> calls;
};
}  // namespace

TEST(DaemonSpeechHook, SinksThatWantSpeechSeeUtterancesAtEveryStep) {
  auto o = real_time();
  o.virtualTime = true;
  o.tickRate = 10.0;
  Running r(o);
  auto sink = std::make_shared<SpeechSink>();
  r.daemon.add_tick_sink(sink);
  r.start();
  Answer a;
  r.daemon.submit(std::string("<bml ") + kNs +
                      " id=\"sp\"><speech id=\"s\"><text>hello there friend</text></speech></bml>"
                      "<?vagus advance 5?>",
                  a.callback());
  ASSERT_TRUE(a.wait(10.0));
  std::lock_guard lock(sink->m);
  ASSERT_GE(sink->calls.size(), 10u);  // every tick at least, and the events between
  std::size_t withSpeech = 0;
  for (std::size_t i = 1; i < sink->calls.size(); ++i) {
    EXPECT_GE(sink->calls[i].first, sink->calls[i - 1].first);
    withSpeech += sink->calls[i].second == 1 ? 1 : 0;
  }
  EXPECT_GT(withSpeech, 3u);                     // the utterance while it plays
  EXPECT_EQ(sink->calls.back().second, 0u);      // and gone once the block ended
}

TEST(StateTap, JsonHasTheStateAndIsRateLimited) {
  vagus::FaceState s;
  s.time = 1.25;
  s.sympathetic = 40.0f;
  s.actionUnits.set(12, vagus::Side::Left, 0.5f);
  s.character = "q\"uote";
  auto j = nlohmann::json::parse(vagus::server::state_json(s));
  EXPECT_EQ(j["type"], "state");
  EXPECT_DOUBLE_EQ(j["time"].get<double>(), 1.25);
  EXPECT_DOUBLE_EQ(j["sympathetic"].get<double>(), 40.0);
  EXPECT_DOUBLE_EQ(j["actionUnits"]["12"][0].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["actionUnits"]["12"][1].get<double>(), 0.0);
  EXPECT_FALSE(j["actionUnits"].contains("6"));
  EXPECT_EQ(j["effectors"].size(), 5u);
  EXPECT_EQ(j["character"], "q\"uote");

  vagus::server::StateTap tap(10.0);
  EXPECT_EQ(tap.latest(), "{}");
  s.time = 0.0;
  tap.tick(0.0, s);
  s.time = 0.05;
  tap.tick(0.05, s);  // within 1/10 s: not taken
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(tap.latest())["time"].get<double>(), 0.0);
  s.time = 0.1;
  tap.tick(0.1, s);
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(tap.latest())["time"].get<double>(), 0.1);
}

TEST(DaemonOptions, HttpAndRecordOptions) {
  vagus::server::CommandLine cl;
  std::vector<const char*> args = {"vagusd", "--http-port", "0", "--web-root", "/srv/panel",
                                   "--record", "take.mp4"};
  ASSERT_EQ(vagus::server::parse_command_line(static_cast<int>(args.size()), args.data(), cl),
            vagus::server::CommandLineResult::Run)
      << cl.message;
  EXPECT_TRUE(cl.http.enabled);
  EXPECT_EQ(cl.http.port, 0);
  EXPECT_EQ(cl.http.webRoot, "/srv/panel");
  EXPECT_EQ(cl.record, "take.mp4");
  vagus::server::CommandLine d;
  std::vector<const char*> off = {"vagusd", "--no-http"};
  ASSERT_EQ(vagus::server::parse_command_line(2, off.data(), d),
            vagus::server::CommandLineResult::Run);
  EXPECT_FALSE(d.http.enabled);
  EXPECT_EQ(vagus::server::CommandLine{}.http.port, vagus::server::kDefaultHttpPort);
  std::vector<const char*> bad = {"vagusd", "--http-port", "70000"};
  vagus::server::CommandLine e;
  EXPECT_EQ(vagus::server::parse_command_line(3, bad.data(), e),
            vagus::server::CommandLineResult::Error);
}
