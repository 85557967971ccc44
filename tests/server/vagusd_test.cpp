// Integration tests: the real vagusd binary on a free port, driven over TCP.
#include "vagus_paths.h"  // generated: where the tree lies
#include "vagus_tool_paths.h"  // generated: the programs built
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "daemon_process.h"
#include "temp_dir.h"

using vagus::testing::Clock;
using vagus::testing::Connection;
using vagus::testing::DaemonProcess;
using vagus::testing::example;
using vagus::testing::Feedback;
using vagus::testing::status_value;

namespace {

constexpr double kFrame = 1.0 / 60.0;  // one frame at the default tick rate

const char* kNs = "xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\"";

std::string wait_block(const std::string& id, double start, double end) {
  return "<bml " + std::string(kNs) + " id=\"" + id + "\"><wait id=\"w\" start=\"" +
         std::to_string(start) + "\" end=\"" + std::to_string(end) + "\"/></bml>\n";
}

std::vector<Feedback> only(const std::vector<Feedback>& all, const std::string& element) {
  std::vector<Feedback> out;
  for (auto& f : all)
    if (f.element == element) out.push_back(f);
  return out;
}

const Feedback* find(const std::vector<Feedback>& all, const std::string& id) {
  for (auto& f : all)
    if (f.id == id) return &f;
  return nullptr;
}

// Replays an example in a fresh virtual-time daemon and returns every line until the block
// ends (advancing the clock in steps of `step`).
std::vector<Feedback> replay(const std::string& file, const std::string& lastId,
                             double step = 0.1) {
  DaemonProcess daemon({"--virtual-time"});
  Connection c(daemon.port());
  c.send(example(file));
  std::vector<Feedback> all = c.barrier();
  for (int i = 0; i < 1000 && !find(all, lastId); ++i) {
    auto more = c.advance(step);
    all.insert(all.end(), more.begin(), more.end());
  }
  all.erase(std::remove_if(all.begin(), all.end(), [](auto& f) { return f.element == "?"; }),
            all.end());
  return all;
}

}  // namespace

TEST(Vagusd, VirtualTimeGivesExactFeedbackTimes) {
  auto all = replay("nod.bml", "nod1:end", 0.05);
  ASSERT_GE(all.size(), 3u);
  EXPECT_EQ(all.front().element, "predictionFeedback");
  EXPECT_EQ(all.front().blockId, "nod1");
  // The head behaviour's sync points in the standard's order, at exactly their times.
  std::vector<std::string> expected = {"nod1:start",          "nod1:h1:start",
                                       "nod1:h1:ready",       "nod1:h1:strokeStart",
                                       "nod1:h1:stroke",      "nod1:h1:strokeEnd",
                                       "nod1:h1:relax",       "nod1:h1:end",
                                       "nod1:end"};
  std::vector<std::string> got;
  for (auto& f : all)
    if (f.element == "blockProgress" || f.element == "syncPointProgress") got.push_back(f.id);
  EXPECT_EQ(got, expected);
  EXPECT_EQ(find(all, "nod1:start")->globalTime, 0.0);
  EXPECT_EQ(find(all, "nod1:h1:start")->globalTime, 0.5);
  EXPECT_EQ(find(all, "nod1:h1:start")->time, 0.5);
  EXPECT_EQ(find(all, "nod1:h1:end")->globalTime, 1.5);
  EXPECT_EQ(find(all, "nod1:end")->globalTime, 1.5);
  double last = 0.0;
  for (auto& f : only(all, "syncPointProgress")) {
    EXPECT_GE(f.globalTime, last) << f.raw;
    EXPECT_NEAR(f.time, f.globalTime, 1e-6) << "block started at 0: " << f.raw;
    last = f.globalTime;
  }
}

TEST(Vagusd, SameBmlGivesSameFeedback) {
  for (auto [file, last] : {std::pair{"demo.bml", "demo:end"}, std::pair{"ans.bml", "ans1:end"},
                            std::pair{"speech.bml", "talk1:end"}}) {
    auto a = replay(file, last, 0.25);
    auto b = replay(file, last, 0.07);  // other step sizes, same event times
    ASSERT_EQ(a.size(), b.size()) << file;
    for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].raw, b[i].raw) << file;
    EXPECT_TRUE(find(a, last)) << file;
  }
}

TEST(Vagusd, DemoShowsEveryLayerAndHoldsItsConstraint) {
  auto all = replay("demo.bml", "demo:end", 0.25);
  EXPECT_TRUE(only(all, "warningFeedback").empty()) << all.front().raw;
  auto stress = find(all, "demo:say:stress");
  auto stroke = find(all, "demo:nod:stroke");
  auto peak = find(all, "demo:joy:attackPeak");
  ASSERT_TRUE(stress && stroke && peak);
  EXPECT_EQ(stress->globalTime, stroke->globalTime);
  EXPECT_EQ(stress->globalTime, peak->globalTime);
  EXPECT_TRUE(find(all, "demo:cheeks:attackPeak"));
  EXPECT_TRUE(find(all, "demo:look:ready"));
}

TEST(Vagusd, AppendWaitsMergeDoesNot) {
  auto all = replay("sequence.bml", "seq2:end", 0.1);
  auto s1 = find(all, "seq1:start"), e1 = find(all, "seq1:end");
  auto s2 = find(all, "seq2:start"), s3 = find(all, "seq3:start");
  ASSERT_TRUE(s1 && e1 && s2 && s3);
  EXPECT_EQ(s2->globalTime, e1->globalTime);
  EXPECT_EQ(s3->globalTime, s1->globalTime);
  EXPECT_EQ(find(all, "seq2:end")->globalTime, e1->globalTime + 0.5);
}

TEST(Vagusd, WarningsAreFeedbackAndTheRestRuns) {
  auto all = replay("warnings.bml", "warn1:end", 0.25);
  auto warnings = only(all, "warningFeedback");
  ASSERT_GE(warnings.size(), 3u);
  EXPECT_EQ(warnings[0].type, "PARSING_FAILURE");  // the block without an id
  EXPECT_TRUE(find(all, "warn1:foreign"));
  EXPECT_EQ(find(all, "warn1:foreign")->type, "CUSTOM_BEHAVIOUR_NOT_SUPPORTED");
  EXPECT_TRUE(find(all, "warn1:ok:end"));
}

// Sends one real-time block and returns the worst gap, in seconds, between when each of its
// lines arrived (relative to its start line's arrival) and when the daemon's clock says it
// happened (relative to the block's start).
static double worst_wire_deviation(Connection& c, const std::string& id) {
  c.send("<bml " + std::string(kNs) + " id=\"" + id +
         "\"><head id=\"h\" lexeme=\"NOD\" start=\"0.05\" end=\"0.45\"/>"
         "<wait id=\"w\" start=\"0.2\" end=\"0.6\"/></bml>");
  double start = -1.0, worst = 0.0;
  Clock::time_point startArrival;
  while (auto line = c.line(5.0)) {
    auto f = vagus::testing::parse_feedback(*line);
    if (f.id == id + ":start") {
      start = f.globalTime;
      startArrival = c.last_arrival();
    }
    if (start >= 0.0 && (f.element == "syncPointProgress" || f.id == id + ":end")) {
      double onClock = f.globalTime - start;
      double onWire = std::chrono::duration<double>(c.last_arrival() - startArrival).count();
      worst = std::max(worst, std::abs(onWire - onClock));
    }
    if (f.id == id + ":end") return worst;
  }
  return 1e9;  // the block never ended
}

TEST(Vagusd, RealTimeFeedbackWithinOneFrame) {
  DaemonProcess daemon({});
  Connection c(daemon.port());
  const auto sent = Clock::now();
  c.send("<bml " + std::string(kNs) +
         " id=\"rt\"><head id=\"h\" lexeme=\"NOD\" start=\"0.1\" end=\"0.4\"/>"
         "<wait id=\"w\" start=\"0\" end=\"0.5\"/></bml>");
  auto all = c.until_id("rt:end", 5.0);
  const double elapsed = std::chrono::duration<double>(Clock::now() - sent).count();
  // On the daemon's clock, sync points sit exactly at their times within the block.
  auto s = find(all, "rt:start"), h = find(all, "rt:h:start"), e = find(all, "rt:end");
  ASSERT_TRUE(s && h && e);
  EXPECT_NEAR(h->globalTime - s->globalTime, 0.1, 1e-6);
  EXPECT_NEAR(e->globalTime - s->globalTime, 0.5, 1e-6);
  EXPECT_GE(elapsed, 0.5 - kFrame);  // real time: the block took its length
  // On the wire, each line arrives within one frame of its time. A shared machine can stall
  // any process for longer than a frame now and then, so the measurement gets three tries
  // and must pass once; a daemon that is systematically late cannot.
  double best = 1e9;
  for (int attempt = 0; attempt < 3 && best > kFrame; ++attempt)
    best = std::min(best, worst_wire_deviation(c, "rt" + std::to_string(attempt + 2)));
  EXPECT_LE(best, kFrame);
}

TEST(Vagusd, ManyClientsEachGetOnlyTheirOwnFeedback) {
  DaemonProcess daemon({});
  constexpr int kClients = 16;
  std::vector<std::unique_ptr<Connection>> cs;
  for (int i = 0; i < kClients; ++i) cs.push_back(std::make_unique<Connection>(daemon.port()));
  for (int i = 0; i < kClients; ++i) {
    std::string id = "c" + std::to_string(i);
    cs[i]->send(wait_block(id + "a", 0, 0.2) + wait_block(id + "b", 0.1, 0.3));
  }
  std::vector<std::thread> readers;
  std::atomic<int> failures{0};
  for (int i = 0; i < kClients; ++i) {
    readers.emplace_back([&, i] {
      std::string id = "c" + std::to_string(i);
      try {
        std::set<std::string> ends;
        std::multiset<std::string> seen;
        auto got = cs[i]->until(
            [&](const Feedback& f) {
              if (f.id.ends_with(":end") && f.element == "blockProgress") ends.insert(f.id);
              return ends.size() == 2;
            },
            10.0);
        for (auto& f : got) {
          std::string block = f.element == "predictionFeedback" ? f.blockId : f.id;
          if (!(block.starts_with(id + "a") || block.starts_with(id + "b"))) ++failures;
          if (seen.contains(f.raw)) ++failures;  // nothing twice
          seen.insert(f.raw);
        }
        if (!seen.contains(find(got, id + "a:w:end")->raw)) ++failures;
      } catch (...) {
        ++failures;
      }
    });
  }
  for (auto& t : readers) t.join();
  EXPECT_EQ(failures.load(), 0);
}

TEST(Vagusd, ClientLeavingMidDocumentAffectsNobody) {
  DaemonProcess daemon({"--virtual-time"});
  {
    Connection a(daemon.port());
    // One whole block, then half of another, then gone (a reset, not a polite close).
    a.send(wait_block("a1", 0, 0.5));
    a.barrier();
    a.send("<bml " + std::string(kNs) + " id=\"a2\"><wait id=\"w\" en");
    a.abort();
  }
  Connection b(daemon.port());
  b.send(wait_block("b1", 0, 1.0));
  auto before = b.barrier();
  ASSERT_TRUE(find(before, "b1:start"));
  // a1 is performed although its client is gone; a2 never was.
  std::string s = b.status();
  EXPECT_EQ(status_value(s, "documents"), 2) << s;
  EXPECT_EQ(status_value(s, "activeBlocks"), 2) << s;
  EXPECT_EQ(status_value(s, "clients"), 1) << s;
  auto after = b.advance(1.0);
  EXPECT_TRUE(find(after, "b1:end"));
  for (auto& f : after) EXPECT_FALSE(f.id.starts_with("a")) << f.raw;
  s = b.status();
  EXPECT_EQ(status_value(s, "activeBlocks"), 0) << s;
  EXPECT_GE(status_value(s, "droppedLines"), 2) << "a1's end feedback was discarded: " << s;
}

TEST(Vagusd, HalfClosedClientStillGetsItsFeedback) {
  DaemonProcess daemon({});
  Connection c(daemon.port());
  c.send(wait_block("half", 0, 0.2));
  c.shutdown_write();  // like `cat file | nc`: done sending, still reading
  auto got = c.until_id("half:end", 5.0);
  EXPECT_TRUE(find(got, "half:w:end"));
  EXPECT_TRUE(c.at_eof(5.0)) << "the daemon closes once the client's last block ended";
}

TEST(Vagusd, MalformedXmlIsAnsweredAndTheStreamGoesOn) {
  DaemonProcess daemon({"--virtual-time"});
  Connection c(daemon.port());
  c.send("<bml " + std::string(kNs) + " id=\"bad\"><gaze id=\"g\"></head></bml>\n" +
         "stray words \x01\xfe\n" + wait_block("good", 0, 0.1));
  auto got = c.barrier();
  auto warnings = only(got, "warningFeedback");
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0].type, "PARSING_FAILURE");
  EXPECT_EQ(warnings[1].type, "PARSING_FAILURE");
  EXPECT_NE(warnings[1].raw.find("stray words ??"), std::string::npos)
      << "quoted as printable ASCII, so the line stays XML: " << warnings[1].raw;
  EXPECT_TRUE(find(got, "good:start"));
  EXPECT_TRUE(find(c.advance(0.2), "good:end"));
}

TEST(Vagusd, OversizeDocumentIsRefusedAndTheConnectionResynchronises) {
  DaemonProcess daemon({"--virtual-time", "--max-document-bytes", "1024"});
  Connection c(daemon.port());
  std::string words;
  while (words.size() < 4000) words += "word ";
  c.send("<bml " + std::string(kNs) + " id=\"big\"><speech id=\"s\"><text>" + words +
         "</text></speech></bml>\n" + wait_block("small", 0, 0.1));
  auto got = c.barrier();
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got[0].element, "warningFeedback");
  EXPECT_EQ(got[0].id, "big");
  EXPECT_EQ(got[0].type, "PARSING_FAILURE");
  EXPECT_TRUE(find(got, "small:start"));
  // An endless document: refused once, and the next <bml is found again.
  c.send("<bml " + std::string(kNs) + " id=\"endless\"><speech id=\"s\"><text>");
  for (int i = 0; i < 50; ++i) c.send(words);
  c.send(wait_block("again", 0, 0.1));
  got = c.barrier();
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got[0].id, "endless");
  EXPECT_EQ(only(got, "warningFeedback").size(), 1u);
  EXPECT_TRUE(find(got, "again:start"));
}

TEST(Vagusd, MaxClientsRefusesWithAWarningLine) {
  DaemonProcess daemon({"--virtual-time", "--max-clients", "2"});
  Connection a(daemon.port()), b(daemon.port());
  a.barrier();
  b.barrier();
  Connection extra(daemon.port());
  auto line = extra.line(5.0);
  ASSERT_TRUE(line);
  auto f = vagus::testing::parse_feedback(*line);
  EXPECT_EQ(f.element, "warningFeedback");
  EXPECT_NE(f.raw.find("max-clients=2"), std::string::npos);
  EXPECT_TRUE(extra.at_eof(5.0));
  // A place that frees up can be taken again.
  a.close();
  bool admitted = false;
  for (int i = 0; i < 100 && !admitted; ++i) {
    Connection again(daemon.port());
    again.send("<?vagus time?>\n");
    auto l = again.line(2.0);
    admitted = l && l->starts_with("<?vagus time");
    if (!admitted) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(admitted);
  EXPECT_GE(status_value(b.status(), "refusedConnections"), 1);
}

TEST(Vagusd, SlowReaderIsDisconnectedAndOthersCarryOn) {
  DaemonProcess daemon({"--virtual-time", "--max-output-queue", "4096"});
  // A small receive buffer so that the daemon's queue, not the kernel, fills up.
  Connection slow(daemon.port(), 2048);
  std::string many;
  for (int i = 0; i < 400; ++i) many += wait_block("s" + std::to_string(i), 0, 0.1);
  slow.send(many);
  Connection other(daemon.port());
  other.send(wait_block("fine", 0, 0.1));
  other.barrier();
  other.advance(0.2);
  std::string s;
  for (int i = 0; i < 100; ++i) {
    s = other.status();
    if (status_value(s, "slowClients") >= 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(status_value(s, "slowClients"), 1) << s;
  EXPECT_EQ(status_value(s, "clients"), 1) << s;
  EXPECT_EQ(status_value(s, "activeBlocks"), 0) << "the slow client's blocks still ran: " << s;
}

TEST(Vagusd, RealizerLimitsArePassedThrough) {
  DaemonProcess daemon(
      {"--virtual-time", "--max-behaviours-per-block", "2", "--max-active-blocks", "1"});
  Connection c(daemon.port());
  c.send("<bml " + std::string(kNs) +
         " id=\"crowded\"><wait id=\"a\" end=\"1\"/><wait id=\"b\" end=\"1\"/>"
         "<wait id=\"c\" end=\"1\"/></bml>");
  auto got = c.barrier();
  ASSERT_FALSE(only(got, "warningFeedback").empty());
  EXPECT_EQ(only(got, "warningFeedback")[0].type, "PARSING_FAILURE");
  EXPECT_FALSE(find(got, "crowded:start")) << "refused, not performed";
  c.send(wait_block("first", 0, 1) + wait_block("second", 0, 1));
  got = c.barrier();
  EXPECT_TRUE(find(got, "first:start"));
  auto warnings = only(got, "warningFeedback");
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].type, "CANNOT_CREATE_BEHAVIOR");
  EXPECT_FALSE(find(got, "second:start"));
}

TEST(Vagusd, AdvanceNeedsVirtualTimeAndAValidStep) {
  {
    DaemonProcess daemon({});
    Connection c(daemon.port());
    c.send("<?vagus advance 1?>\n");
    auto f = vagus::testing::parse_feedback(*c.line(5.0));
    EXPECT_EQ(f.type, "PARSING_FAILURE");
  }
  DaemonProcess daemon({"--virtual-time", "--max-advance", "10"});
  Connection c(daemon.port());
  for (const char* bad : {"-1", "abc", "11", "", "nan"}) {
    c.send("<?vagus advance " + std::string(bad) + "?>\n");
    auto f = vagus::testing::parse_feedback(*c.line(5.0));
    EXPECT_EQ(f.type, "PARSING_FAILURE") << bad;
  }
  auto got = c.advance(2.5);
  EXPECT_EQ(got.back().raw, "<?vagus time 2.500000?>");
}

TEST(Vagusd, SigtermEndsEveryBlockAndExitsZero) {
  DaemonProcess daemon({});
  Connection c(daemon.port());
  c.send(example("long.bml"));
  c.until_id("long1:start", 5.0);
  daemon.signal(SIGTERM);
  auto got = c.until_id("long1:end", 5.0);
  EXPECT_EQ(got.back().element, "blockProgress");
  EXPECT_TRUE(c.at_eof(5.0));
  EXPECT_EQ(daemon.wait_exit(10.0), 0);
}

TEST(Vagusd, SigintToo) {
  DaemonProcess daemon({"--virtual-time"});
  Connection c(daemon.port());
  c.send(wait_block("pending", 1.0, 2.0));
  c.barrier();
  daemon.signal(SIGINT);
  auto got = c.until_id("pending:end", 5.0);
  EXPECT_TRUE(c.at_eof(5.0));
  EXPECT_EQ(daemon.wait_exit(10.0), 0);
}

namespace {
int run_send(const std::string& args, std::string* output = nullptr) {
  std::string cmd = std::string(VAGUS_SEND_PATH) + " " + args + " 2>/dev/null";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  std::string out;
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  int status = ::pclose(p);
  if (output) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}
}  // namespace

TEST(VagusSend, PlaysAFileAndWaitsForEveryBlockEnd) {
  DaemonProcess daemon({"--virtual-time"});
  std::string out;
  std::string ex = std::string(VAGUS_EXAMPLES_DIR);
  EXPECT_EQ(run_send("--port " + std::to_string(daemon.port()) + " --advance 0.5 --strict " +
                         ex + "/sequence.bml " + ex + "/nod.bml",
                     &out),
            0);
  for (const char* id : {"seq1:end", "seq2:end", "seq3:end", "nod1:end"})
    EXPECT_NE(out.find(std::string("id=\"") + id + "\""), std::string::npos) << id;
}

// A model-driven session recorded as a clip by one vagusd, replayed by another from --clips.
TEST(VagusSend, RecordsAClipThatASecondDaemonReplays) {
  const std::string dir = vagus::test::unique_temp_dir("vagus_send_clip").string();
  std::string out;
  std::string ex = std::string(VAGUS_EXAMPLES_DIR);
  {
    DaemonProcess daemon({"--virtual-time", "--output-dir", dir});
    EXPECT_EQ(run_send("--port " + std::to_string(daemon.port()) +
                           " --advance 0.5 --strict --clip session.json " + ex + "/sequence.bml",
                       &out),
              0)
        << out;
    EXPECT_NE(out.find("<?vagus clip stop frames="), std::string::npos) << out;
    EXPECT_NE(out.find("name=session"), std::string::npos) << out;
  }
  ASSERT_TRUE(std::filesystem::exists(dir + "/session.json"));
  DaemonProcess replay({"--virtual-time", "--clips", dir});
  const std::string bml = dir + "/replay.bml";
  {
    std::ofstream f(bml);
    f << "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" xmlns:vg=\"urn:vagus:bml:1.0\""
         " id=\"again\"><vg:animation id=\"take\" name=\"session\" start=\"0\"/></bml>\n";
  }
  EXPECT_EQ(run_send("--port " + std::to_string(replay.port()) + " --advance 0.5 --strict " + bml, &out), 0)
      << out;
  EXPECT_NE(out.find("again:end"), std::string::npos) << out;
  std::filesystem::remove_all(dir);
}

TEST(VagusSend, StrictFailsOnWarningsButStillWaits) {
  DaemonProcess daemon({"--virtual-time"});
  std::string out;
  std::string port = std::to_string(daemon.port());
  std::string ex = std::string(VAGUS_EXAMPLES_DIR);
  EXPECT_EQ(run_send("--port " + port + " --advance 0.5 --strict " + ex + "/warnings.bml", &out),
            1);
  EXPECT_NE(out.find("warn1:end"), std::string::npos);
  EXPECT_EQ(run_send("--port " + port + " --advance 0.5 " + ex + "/warnings.bml", &out), 0);
}

TEST(VagusSend, DoesNotWaitForARefusedBlock) {
  DaemonProcess daemon({"--virtual-time", "--max-behaviours-per-block", "1"});
  const std::string bml = std::string(VAGUS_EXAMPLES_DIR) + "/ans.bml";  // three behaviours
  const auto t0 = Clock::now();
  std::string out;
  EXPECT_EQ(run_send("--port " + std::to_string(daemon.port()) + " --timeout 5 --strict " + bml,
                     &out),
            1);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 4.0) << "no timeout";
  EXPECT_NE(out.find("PARSING_FAILURE"), std::string::npos);
}

TEST(VagusSend, ReadsStdin) {
  DaemonProcess daemon({"--virtual-time"});
  std::string out;
  EXPECT_EQ(run_send("--port " + std::to_string(daemon.port()) + " --advance 0.5 - < " +
                         std::string(VAGUS_EXAMPLES_DIR) + "/speech.bml",
                     &out),
            0);
  EXPECT_NE(out.find("talk1:s1:w2"), std::string::npos);
  EXPECT_NE(out.find("talk1:end"), std::string::npos);
}

TEST(VagusSend, TimesOutAndFailsToConnect) {
  DaemonProcess daemon({"--virtual-time"});
  std::string ex = std::string(VAGUS_EXAMPLES_DIR);
  // Virtual time that nobody advances: the block never ends.
  EXPECT_EQ(run_send("--port " + std::to_string(daemon.port()) + " --timeout 0.5 " + ex +
                     "/long.bml"),
            2);
  EXPECT_EQ(run_send("--port 1 " + ex + "/nod.bml"), 3);
}
