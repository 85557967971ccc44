// The Daemon library in-process: command-line options, the TickSink hook, the clock.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "daemon_process.h"
#include "vagus/server/daemon.h"
#include "vagus/server/options.h"
#include "vagus/server/token.h"

using vagus::server::CommandLine;
using vagus::server::CommandLineResult;
using vagus::server::parse_command_line;

namespace {

CommandLineResult parse(std::vector<const char*> args, CommandLine& cl) {
  args.insert(args.begin(), "vagusd");
  return parse_command_line(static_cast<int>(args.size()), args.data(), cl);
}

// Records what the clock thread shows it.
class RecordingSink : public vagus::server::TickSink {
 public:
  void start() override {
    std::lock_guard lock(m);
    events.push_back("start");
    thread = std::this_thread::get_id();
  }
  void tick(double t, const vagus::FaceState&) override {
    std::lock_guard lock(m);
    times.push_back(t);
    if (std::this_thread::get_id() != thread) wrongThread = true;
  }
  void between_ticks(double t, const vagus::FaceState& state) override {
    std::lock_guard lock(m);
    eventTimes.push_back(t);
    eventJaw.push_back(state.actionUnits.get(26));
    if (std::this_thread::get_id() != thread) wrongThread = true;
  }
  void stop() override {
    std::lock_guard lock(m);
    events.push_back("stop");
  }
  std::mutex m;
  std::vector<std::string> events;
  std::vector<double> times;
  std::vector<double> eventTimes;  // between_ticks()
  std::vector<float> eventJaw;     // AU26 there
  std::thread::id thread;
  bool wrongThread = false;
};

}  // namespace

TEST(DaemonOptions, DefaultsAreTheDocumentedOnes) {
  CommandLine cl;
  ASSERT_EQ(parse({}, cl), CommandLineResult::Run);
  EXPECT_EQ(cl.daemon.bindAddress, "127.0.0.1");
  EXPECT_EQ(cl.daemon.bmlPort, 7500);
  EXPECT_FALSE(cl.daemon.virtualTime);
  EXPECT_EQ(cl.daemon.maxDocumentBytes, std::size_t{1} << 20);
  EXPECT_EQ(cl.daemon.maxClients, 64u);
  EXPECT_EQ(cl.daemon.tickRate, 60.0);
}

TEST(DaemonOptions, EveryLimitIsAnOption) {
  CommandLine cl;
  ASSERT_EQ(parse({"--bml-port", "0", "--virtual-time", "--max-document-bytes=4096",
                   "--max-clients", "3", "--max-output-queue", "65536",
                   "--max-behaviours-per-block", "12", "--max-active-blocks=7",
                   "--tick-rate", "25", "--max-advance", "5", "--shutdown-timeout", "0.5",
                   "--character", "ict", "--seed", "99", "--instant-physiology",
                   "--bind", "0.0.0.0", "--log-connections", "--token", "tok-123_X.~",
                   "--max-input-queue", "8192", "--max-total-input=65536",
                   "--max-blocks-per-client", "3", "--max-clients-per-address", "2",
                   "--idle-timeout", "1.5", "--allow-host", "face.lab", "--allow-host=b.lab",
                   "--allow-origin", "http://face.lab:7580", "--allow-foreign-stop"},
                  cl),
            CommandLineResult::Run)
      << cl.message;
  const auto& d = cl.daemon;
  EXPECT_EQ(d.bmlPort, 0);
  EXPECT_TRUE(d.virtualTime);
  EXPECT_EQ(d.maxDocumentBytes, 4096u);
  EXPECT_EQ(d.maxClients, 3u);
  EXPECT_EQ(d.maxOutputQueueBytes, 65536u);
  EXPECT_EQ(d.realizer.maxBehavioursPerBlock, 12u);
  EXPECT_EQ(d.realizer.maxActiveBlocks, 7u);
  EXPECT_EQ(d.tickRate, 25.0);
  EXPECT_EQ(d.maxAdvance, 5.0);
  EXPECT_EQ(d.shutdownTimeout, 0.5);
  EXPECT_EQ(d.realizer.characterId, "ict");
  EXPECT_EQ(d.realizer.seed, 99u);
  EXPECT_TRUE(d.realizer.instantPhysiology);
  EXPECT_EQ(d.bindAddress, "0.0.0.0");
  EXPECT_TRUE(d.logConnections);
  EXPECT_EQ(d.token, "tok-123_X.~");
  EXPECT_EQ(d.maxInputQueueBytes, 8192u);
  EXPECT_EQ(d.maxTotalInputBytes, 65536u);
  EXPECT_EQ(d.maxBlocksPerClient, 3u);
  EXPECT_EQ(d.maxClientsPerAddress, std::optional<std::size_t>(2));
  EXPECT_EQ(d.idleTimeout, std::optional<double>(1.5));
  EXPECT_TRUE(d.allowForeignStop);
  EXPECT_EQ(cl.http.allowHosts, (std::vector<std::string>{"face.lab", "b.lab"}));
  EXPECT_EQ(cl.http.allowOrigins, (std::vector<std::string>{"http://face.lab:7580"}));
}

TEST(DaemonOptions, TrustDefaultsAreOpenOnLoopbackOnly) {
  CommandLine cl;
  ASSERT_EQ(parse({}, cl), CommandLineResult::Run);
  EXPECT_TRUE(cl.daemon.token.empty());
  EXPECT_FALSE(cl.daemon.maxClientsPerAddress.has_value());
  EXPECT_FALSE(cl.daemon.idleTimeout.has_value());
  EXPECT_FALSE(cl.daemon.allowForeignStop);
  EXPECT_EQ(cl.daemon.maxInputQueueBytes, vagus::server::kDefaultMaxInputQueueBytes);
  EXPECT_EQ(cl.daemon.maxTotalInputBytes, vagus::server::kDefaultMaxTotalInputBytes);
  EXPECT_EQ(cl.daemon.maxBlocksPerClient, 0u);  // max-active-blocks / 4

  // Protected mode: beyond loopback, a token is required.
  CommandLine open;
  EXPECT_EQ(parse({"--bind", "0.0.0.0"}, open), CommandLineResult::Error);
  EXPECT_NE(open.message.find("protected mode"), std::string::npos) << open.message;
  EXPECT_NE(open.message.find("--token"), std::string::npos) << open.message;
  CommandLine v6;
  EXPECT_EQ(parse({"--bind", "::"}, v6), CommandLineResult::Error);
  CommandLine loop6;
  EXPECT_EQ(parse({"--bind", "::1"}, loop6), CommandLineResult::Run) << loop6.message;

  // --token auto: a fresh random token each time.
  CommandLine a, b;
  ASSERT_EQ(parse({"--bind", "0.0.0.0", "--token", "auto"}, a), CommandLineResult::Run);
  ASSERT_EQ(parse({"--token=auto"}, b), CommandLineResult::Run);
  EXPECT_TRUE(a.tokenGenerated);
  EXPECT_EQ(a.daemon.token.size(), 2 * vagus::server::kAutoTokenBytes);
  EXPECT_NE(a.daemon.token, b.daemon.token);
}

TEST(DaemonOptions, TokenFileGivesTheFirstLine) {
  char dir[] = "/tmp/vagus-token-XXXXXX";
  ASSERT_NE(::mkdtemp(dir), nullptr);
  const std::string path = std::string(dir) + "/t";
  {
    std::ofstream(path) << "from-the-file\r\nsecond line ignored\n";
  }
  CommandLine cl;
  ASSERT_EQ(parse({"--bind", "0.0.0.0", "--token-file", path.c_str()}, cl),
            CommandLineResult::Run)
      << cl.message;
  EXPECT_EQ(cl.daemon.token, "from-the-file");
  EXPECT_EQ(cl.tokenFile, path);
  for (std::vector<const char*> bad :
       {std::vector<const char*>{"--token-file", "/nonexistent/vagus-token"},
        {"--token", "has space"}, {"--token", "a?>b"}, {"--token", ""},
        {"--token", "x", "--token-file", path.c_str()}, {"--idle-timeout", "-1"},
        {"--max-input-queue", "10"}, {"--max-clients-per-address", "x"}}) {
    CommandLine c;
    EXPECT_EQ(parse(bad, c), CommandLineResult::Error) << bad[0] << " " << bad[1];
    EXPECT_FALSE(c.message.empty());
  }
  std::ofstream(path) << "bad token\n";
  CommandLine c;
  EXPECT_EQ(parse({"--token-file", path.c_str()}, c), CommandLineResult::Error);
  std::filesystem::remove_all(dir);
}

TEST(DaemonLibrary, NonLoopbackBindWithoutTokenDoesNotListen) {
  vagus::server::Daemon daemon({.bindAddress = "0.0.0.0", .bmlPort = 0});
  EXPECT_NE(daemon.listen().message().find("protected mode"), std::string::npos);
}

TEST(DaemonOptions, BadValuesAreErrorsNotClamps) {
  for (std::vector<const char*> bad :
       {std::vector<const char*>{"--bml-port", "70000"}, {"--bml-port", "-1"},
        {"--max-clients", "0"}, {"--max-clients"}, {"--tick-rate", "fast"},
        {"--max-document-bytes", "10"}, {"--virtual-time=1"}, {"--frobnicate"},
        {"--character", ""}, {"--shutdown-timeout", "inf"}}) {
    CommandLine cl;
    EXPECT_EQ(parse(bad, cl), CommandLineResult::Error) << bad[0];
    EXPECT_FALSE(cl.message.empty());
  }
  CommandLine cl;
  EXPECT_EQ(parse({"--help"}, cl), CommandLineResult::Help);
  EXPECT_NE(cl.message.find("--max-document-bytes"), std::string::npos);
}

TEST(DaemonLibrary, BadBindAddressIsAnErrorValue) {
  vagus::server::Daemon daemon({.bindAddress = "not an address", .bmlPort = 0});
  EXPECT_FALSE(daemon.listen().ok());
}

namespace {
// A daemon in virtual time ticking at 10 Hz on a free port.
vagus::server::DaemonOptions virtual_ten_hertz() {
  vagus::server::DaemonOptions o;
  o.bmlPort = 0;
  o.virtualTime = true;
  o.tickRate = 10.0;
  o.handleSignals = false;
  return o;
}
}  // namespace

TEST(DaemonLibrary, TickSinkRunsOnTheClockThreadAtExactVirtualTicks) {
  vagus::server::Daemon daemon(virtual_ten_hertz());
  ASSERT_TRUE(daemon.listen().ok());
  auto sink = std::make_shared<RecordingSink>();
  daemon.add_tick_sink(sink);
  int rc = -1;
  std::thread io([&] { rc = daemon.run(); });
  {
    vagus::testing::Connection c(daemon.bml_port());
    c.send("<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"t\">"
           "<wait id=\"w\" start=\"0\" end=\"0.35\"/></bml>");
    auto got = c.advance(1.0);
    bool ended = false;
    for (auto& f : got) ended |= f.id == "t:end" && f.globalTime == 0.35;
    EXPECT_TRUE(ended);
    daemon.request_shutdown();
    EXPECT_TRUE(c.at_eof(5.0));
  }
  io.join();
  EXPECT_EQ(rc, 0);
  std::lock_guard lock(sink->m);
  ASSERT_EQ(sink->times.size(), 11u);  // 0, 0.1, ..., 1.0
  for (std::size_t i = 0; i < sink->times.size(); ++i)
    EXPECT_DOUBLE_EQ(sink->times[i], static_cast<double>(i) / 10.0);
  EXPECT_FALSE(sink->wrongThread);
  EXPECT_NE(sink->thread, std::this_thread::get_id());
  EXPECT_EQ(sink->events, (std::vector<std::string>{"start", "stop"}));
  EXPECT_EQ(daemon.stats().ticks, 11u);
}

// A change at an event between two ticks reaches the sinks there, not at the next tick: the
// live renderer draws a jaw drop at its attack's peak.
TEST(DaemonLibrary, TickSinkSeesTheStateAtEventsBetweenTicks) {
  vagus::server::Daemon daemon(virtual_ten_hertz());
  ASSERT_TRUE(daemon.listen().ok());
  auto sink = std::make_shared<RecordingSink>();
  daemon.add_tick_sink(sink);
  std::thread io([&] { daemon.run(); });
  {
    vagus::testing::Connection c(daemon.bml_port());
    c.send("<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" "
           "xmlns:bmlext=\"http://www.bml-initiative.org/bml/coreextensions-1.0\" id=\"j\">"
           "<bmlext:faceFacs id=\"jaw\" au=\"26\" amount=\"0.8\" start=\"0.125\" "
           "attackPeak=\"0.135\" relax=\"0.5\" end=\"0.55\"/></bml>");
    c.advance(1.0);
    daemon.request_shutdown();
    EXPECT_TRUE(c.at_eof(5.0));
  }
  io.join();
  std::lock_guard lock(sink->m);
  ASSERT_EQ(sink->times.size(), 11u);  // the ticks are unchanged
  auto at = [&](double t) {
    for (std::size_t i = 0; i < sink->eventTimes.size(); ++i)
      if (std::abs(sink->eventTimes[i] - t) < 1e-9) return static_cast<int>(i);
    return -1;
  };
  const int peak = at(0.135);
  ASSERT_GE(peak, 0) << "no step at the attack's peak reached the sink";
  EXPECT_NEAR(sink->eventJaw[static_cast<std::size_t>(peak)], 0.8f, 1e-4f);
  EXPECT_GE(at(0.125), 0);
  EXPECT_GE(at(0.55), 0);
  for (double t : sink->eventTimes)  // never at a tick: that is tick()'s
    EXPECT_GT(std::abs(t * 10.0 - std::round(t * 10.0)), 1e-6) << t;
  EXPECT_FALSE(sink->wrongThread);
}

TEST(DaemonLibrary, RealTimeClockStartsAtOrigin) {
  vagus::server::DaemonOptions o;
  o.bmlPort = 0;
  o.handleSignals = false;
  vagus::server::Daemon daemon(o);
  ASSERT_TRUE(daemon.listen().ok());
  std::thread io([&] { daemon.run(); });
  {
    vagus::testing::Connection c(daemon.bml_port());
    c.send("<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"o\"/>");
    auto got = c.until_id("o:start", 5.0);
    const double now =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - daemon.clock_origin())
            .count();
    EXPECT_LE(got.back().globalTime, now);
    EXPECT_GT(got.back().globalTime, now - 0.5);
  }
  daemon.request_shutdown();
  io.join();
}

TEST(DaemonOptions, LiveRenderingOptions) {
  CommandLine cl;
  ASSERT_EQ(parse({}, cl), CommandLineResult::Run);
  EXPECT_TRUE(cl.render.enabled);
  EXPECT_EQ(cl.render.width, 640);
  EXPECT_EQ(cl.render.height, 480);
  EXPECT_EQ(cl.render.fps, 30.0);
  EXPECT_FALSE(cl.render.window);
  EXPECT_EQ(cl.render.outputDir, "out");
  EXPECT_FALSE(cl.characterGiven);

  CommandLine a;
  ASSERT_EQ(parse({"--render-size", "160x120", "--render-fps=12.5", "--window", "--output-dir",
                   "/tmp/x", "--still-on-exit", "end.png", "--character", "ada"},
                  a),
            CommandLineResult::Run);
  EXPECT_EQ(a.render.width, 160);
  EXPECT_EQ(a.render.height, 120);
  EXPECT_EQ(a.render.fps, 12.5);
  EXPECT_TRUE(a.render.window);
  EXPECT_EQ(a.render.outputDir, "/tmp/x");
  EXPECT_EQ(a.render.stillOnExit, "end.png");
  EXPECT_TRUE(a.characterGiven);

  CommandLine off;
  ASSERT_EQ(parse({"--render-fps", "0"}, off), CommandLineResult::Run);
  EXPECT_FALSE(off.render.enabled);
  CommandLine none;
  ASSERT_EQ(parse({"--no-render"}, none), CommandLineResult::Run);
  EXPECT_FALSE(none.render.enabled);

  for (const char* bad : {"640", "0x480", "640x", "x480", "4000x480", "640x480x3", "-1x2"}) {
    CommandLine b;
    EXPECT_EQ(parse({"--render-size", bad}, b), CommandLineResult::Error) << bad;
  }
  CommandLine b1, b2, b3;
  EXPECT_EQ(parse({"--render-fps", "-1"}, b1), CommandLineResult::Error);
  EXPECT_EQ(parse({"--render-fps", "1000"}, b2), CommandLineResult::Error);
  EXPECT_EQ(parse({"--no-render=1"}, b3), CommandLineResult::Error);
}

namespace {
class InstructionSink : public vagus::server::TickSink {
 public:
  void attach(vagus::server::LineSender s) override { send = std::move(s); }
  void tick(double, const vagus::FaceState&) override {}
  bool instruction(vagus::ClientId client, std::string_view /*owner*/, std::string_view command, std::string_view argument,
                   double time, const vagus::FaceState&) override {
    if (command != "echo") return false;
    // Answered later from another thread, as a renderer would.
    std::thread([s = send, client, a = std::string(argument), time] {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      s(client, "<?vagus echo " + a + " at " + std::to_string(time) + "?>");
    }).detach();
    return true;
  }
  std::string status() const override { return " sinkField=7"; }
  vagus::server::LineSender send;
};
}  // namespace

TEST(DaemonLibrary, SinkInstructionsAreAnsweredLaterAndKeepTheConnectionOpen) {
  vagus::server::DaemonOptions o;
  o.bmlPort = 0;
  o.virtualTime = true;
  o.handleSignals = false;
  vagus::server::Daemon daemon(o);
  ASSERT_TRUE(daemon.listen().ok());
  daemon.add_tick_sink(std::make_shared<InstructionSink>());
  std::thread io([&] { daemon.run(); });
  {
    vagus::testing::Connection c(daemon.bml_port());
    EXPECT_EQ(vagus::testing::status_value(c.status(), "sinkField"), 7);
    c.send("<?vagus advance 0.5?>\n<?vagus echo hello world?>\n");
    c.shutdown_write();  // the answer is owed: the daemon must not close before it is sent
    auto got = c.until([](const vagus::testing::Feedback& f) { return f.id.starts_with("echo"); });
    EXPECT_EQ(got.back().raw, "<?vagus echo hello world at 0.500000?>");
    EXPECT_TRUE(c.at_eof());
    vagus::testing::Connection d(daemon.bml_port());
    d.send("<?vagus nosuch?>\n");
    auto w = d.until([](const vagus::testing::Feedback& f) { return f.element == "warningFeedback"; });
    EXPECT_EQ(w.back().type, "PARSING_FAILURE");
  }
  daemon.request_shutdown();
  io.join();
}

TEST(DaemonOptions, LibrariesAndClipRecording) {
  CommandLine cl;
  ASSERT_EQ(parse({"--clips", "a", "--clips=b", "--expressions", "e", "--output-dir", "o",
                   "--max-clip-seconds", "60"},
                  cl),
            CommandLineResult::Run)
      << cl.message;
  EXPECT_EQ(cl.daemon.realizer.clipDirectories, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(cl.daemon.realizer.expressionDirectories, (std::vector<std::string>{"e"}));
  EXPECT_EQ(cl.daemon.outputDir, "o");
  EXPECT_EQ(cl.render.outputDir, "o");
  EXPECT_EQ(cl.daemon.maxClipSeconds, 60.0);
  for (std::vector<const char*> bad : {std::vector<const char*>{"--clips", ""}, {"--clips"},
                                       {"--max-clip-seconds", "0"}}) {
    CommandLine c2;
    EXPECT_EQ(parse(bad, c2), CommandLineResult::Error) << bad[0];
  }
}
