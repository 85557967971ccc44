// <?vagus clip start PATH?> / <?vagus clip stop?>: vagusd records what the realizer produced
// as a clip, writes it, and can play it back at once through vg:animation.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <thread>

#include "daemon_process.h"
#include "temp_dir.h"
#include "vagus/clip.h"
#include "vagus/server/daemon.h"

namespace {

namespace fs = std::filesystem;
using vagus::testing::Connection;
using vagus::testing::Feedback;

const char* kPerformance = R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0"
 xmlns:vg="urn:vagus:bml:1.0" id="live">
 <vg:emotion id="joy" name="happiness" amount="0.8" start="0" attackPeak="0.5" relax="1.5" end="2"/>
 <headDirectionShift id="turn" yaw="10" start="0.2" end="0.8"/>
</bml>)";

struct RunningDaemon {
  explicit RunningDaemon(const fs::path& out, double maxClipSeconds = 1800.0) {
    vagus::server::DaemonOptions o;
    o.bmlPort = 0;
    o.virtualTime = true;
    o.handleSignals = false;
    o.outputDir = out.string();
    o.maxClipSeconds = maxClipSeconds;
    o.realizer.synthesizeSpeech = false;
    daemon = std::make_unique<vagus::server::Daemon>(o);
    EXPECT_TRUE(daemon->listen().ok());
    io = std::thread([this] { daemon->run(); });
  }
  ~RunningDaemon() {
    daemon->request_shutdown();
    io.join();
  }
  int port() const { return daemon->bml_port(); }
  std::unique_ptr<vagus::server::Daemon> daemon;
  std::thread io;
};

bool is_answer(const Feedback& f, const std::string& prefix) {
  return f.element == "?" && f.id.starts_with(prefix);
}

std::vector<Feedback> instruction(Connection& c, const std::string& text, const std::string& answer) {
  c.send("<?vagus " + text + "?>\n");
  return c.until([&](const Feedback& f) {
    return is_answer(f, answer) || f.element == "warningFeedback";
  });
}

TEST(ClipRecording, RecordsWritesAndReplaysAtOnce) {
  const fs::path out = vagus::test::unique_temp_dir("vagus_clip_record");
  RunningDaemon d(out);
  Connection c(d.port());
  auto got = instruction(c, "clip start takes/take1.json", "clip start");
  ASSERT_TRUE(is_answer(got.back(), "clip start")) << got.back().raw;
  EXPECT_NE(got.back().raw.find((out / "takes/take1.json").string()), std::string::npos);
  c.send(kPerformance);
  c.advance(2.5);
  got = instruction(c, "clip stop", "clip stop");
  ASSERT_TRUE(is_answer(got.back(), "clip stop")) << got.back().raw;
  const std::string& answer = got.back().raw;
  EXPECT_NE(answer.find("name=take1"), std::string::npos) << answer;
  EXPECT_NE(answer.find("duration=2.500000"), std::string::npos) << answer;
  // 60 Hz ticks over 2.5 s plus the event steps.
  const auto frames = std::stoul(answer.substr(answer.find("frames=") + 7));
  EXPECT_GE(frames, 150u);

  // The file is a valid clip with the AUs, the head and the eyes of the performance.
  const auto read = vagus::load_clip(out / "takes/take1.json");
  ASSERT_TRUE(read.clip) << (read.issues.empty() ? "" : read.issues[0].to_string());
  bool au12 = false, head = false, eyes = false;
  for (const auto& t : read.clip->tracks) {
    au12 |= t.kind == vagus::TrackKind::ActionUnit && t.au == 12;
    head |= t.kind == vagus::TrackKind::Head && t.axis == vagus::HeadAxis::Yaw;
    eyes |= t.kind == vagus::TrackKind::Eye;  // drift and microsaccades at least
  }
  EXPECT_TRUE(au12);
  EXPECT_TRUE(head);
  EXPECT_TRUE(eyes);
  EXPECT_NEAR(read.clip->duration(), 2.5, 1e-9);
  EXPECT_FALSE(fs::exists(out / "takes/take1.json.part"));

  // Playable by name in the same daemon, without a restart.
  c.send(R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="again">
    <vg:animation id="take" name="take1" start="0"/></bml>)");
  got = c.advance(3.0);  // virtual time: the replay runs as the clock is advanced
  for (const auto& f : got) EXPECT_NE(f.element, "warningFeedback") << f.raw;
  bool ended = false;
  for (const auto& f : got) ended |= f.id == "again:end";
  EXPECT_TRUE(ended);
  fs::remove_all(out);
}

TEST(ClipRecording, BadRequestsAreWarningsAndTheTakeGoesOn) {
  const fs::path out = vagus::test::unique_temp_dir("vagus_clip_record_bad");
  RunningDaemon d(out);
  Connection c(d.port());
  auto warned = [&](const std::string& text, const std::string& why) {
    auto got = instruction(c, text, "clip");
    EXPECT_EQ(got.back().element, "warningFeedback") << text << ": " << got.back().raw;
    EXPECT_NE(got.back().raw.find(why), std::string::npos) << got.back().raw;
  };
  warned("clip stop", "no clip being recorded");
  warned("clip start take.txt", "must end in .json");
  warned("clip start", "needs a path");
  warned("clip rewind", "expected clip start PATH or clip stop");
  auto got = instruction(c, "clip start a.json", "clip start");
  ASSERT_TRUE(is_answer(got.back(), "clip start")) << got.back().raw;
  warned("clip start b.json", "already being recorded (a.json)");
  c.advance(0.5);
  got = instruction(c, "clip stop", "clip stop");
  EXPECT_TRUE(is_answer(got.back(), "clip stop")) << got.back().raw;
  EXPECT_TRUE(fs::exists(out / "a.json"));
  EXPECT_FALSE(fs::exists(out / "b.json"));
  fs::remove_all(out);
}

TEST(ClipRecording, ATakeStopsGrowingAtItsLimitAndShutdownKeepsAnOpenOne) {
  const fs::path out = vagus::test::unique_temp_dir("vagus_clip_record_limit");
  {
    RunningDaemon d(out, 1.0);
    Connection c(d.port());
    auto got = instruction(c, "clip start long.json", "clip start");
    ASSERT_TRUE(is_answer(got.back(), "clip start"));
    got = c.advance(3.0);
    bool full = false;
    for (const auto& f : got) full |= f.element == "warningFeedback" && f.raw.find("is full") != std::string::npos;
    EXPECT_TRUE(full);
    got = instruction(c, "clip stop", "clip stop");
    ASSERT_TRUE(is_answer(got.back(), "clip stop")) << got.back().raw;
    EXPECT_NE(got.back().raw.find("full=1"), std::string::npos);
    const auto read = vagus::load_clip(out / "long.json");
    ASSERT_TRUE(read.clip);
    EXPECT_LE(read.clip->duration(), 1.0 + 1e-9);

    got = instruction(c, "clip start open.json", "clip start");
    ASSERT_TRUE(is_answer(got.back(), "clip start"));
    c.advance(0.5);
  }  // shutdown with the take open
  const auto read = vagus::load_clip(out / "open.json");
  ASSERT_TRUE(read.clip) << "an open take is written at shutdown";
  fs::remove_all(out);
}

}  // namespace
