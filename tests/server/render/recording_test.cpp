// Recording in vagusd end to end: <?vagus record start/stop?> over TCP with speech, and
// --record finalized by SIGTERM. The MP4s play (ffprobe reads both streams) and their audio
// and video durations agree within one frame.
#include <gtest/gtest.h>

#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <string>
#include <thread>

#include "daemon_process.h"
#include "vagus/media/video_writer.h"

using vagus::testing::Connection;
using vagus::testing::DaemonProcess;
using vagus::testing::Feedback;
using vagus::testing::Rendering;

namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  fs::path dir = fs::temp_directory_path() /
                 ("vagus-record-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::vector<Feedback> answer_of(Connection& c, const std::string& what, double timeout) {
  return c.until([&](const Feedback& f) {
    return (f.element == "?" && f.id.starts_with(what)) ||
           (f.element == "warningFeedback" && f.id.empty());
  }, timeout);
}

constexpr const char* kSpeech = R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="say">
  <speech id="s"><text>Hello, I am recorded with my voice.</text></speech></bml>)";

}  // namespace

TEST(VagusdRecording, StartAndStopOverTcpGiveAnMp4WithSpeech) {
  auto out = scratch("tcp");
  DaemonProcess d({"--render-size", "160x120", "--output-dir", out.string()}, Rendering::On);
  Connection c(d.port());
  c.send("<?vagus record start take.mp4?>");
  auto started = answer_of(c, "record start", 60.0);
  ASSERT_FALSE(started.empty());
  ASSERT_EQ(started.back().element, "?") << started.back().raw;
  c.send(kSpeech);
  c.until_id("say:end", 60.0);
  c.send("<?vagus record stop?>");
  auto stopped = answer_of(c, "record stop", 120.0);
  ASSERT_FALSE(stopped.empty());
  ASSERT_EQ(stopped.back().element, "?") << stopped.back().raw;
  fs::path file = out / "take.mp4";
  ASSERT_TRUE(fs::exists(file)) << stopped.back().raw;
  auto video = vagus::media::probe_stream(file, "v:0");
  auto audio = vagus::media::probe_stream(file, "a:0");
  ASSERT_TRUE(video.present);
  ASSERT_TRUE(audio.present) << "the speech should be in the recording";
  EXPECT_EQ(video.width, 160);
  EXPECT_EQ(video.height, 120);
  EXPECT_GT(video.frames, 10u);
  EXPECT_NEAR(audio.duration, video.duration, 1.0 / 30.0 + 1e-3);
}

TEST(VagusdRecording, RecordFromStartUpIsFinalizedBySigterm) {
  auto out = scratch("sigterm");
  DaemonProcess d({"--render-size", "160x120", "--output-dir", out.string(), "--record",
                   "boot.mp4"},
                  Rendering::On);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  d.signal(SIGTERM);
  EXPECT_EQ(d.wait_exit(120.0), 0);
  fs::path file = out / "boot.mp4";
  ASSERT_TRUE(fs::exists(file));
  auto video = vagus::media::probe_stream(file, "v:0");
  ASSERT_TRUE(video.present) << "the file must be finalized and play";
  EXPECT_EQ(video.codec, "h264");
  EXPECT_GT(video.duration, 0.5);
}

TEST(VagusdRecording, RecordWithoutRenderingIsRefusedClearly) {
  DaemonProcess d({"--virtual-time"});  // --no-render
  Connection c(d.port());
  c.send("<?vagus record start x.mp4?>");
  auto got = answer_of(c, "record", 10.0);
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.back().element, "warningFeedback");
  EXPECT_NE(got.back().raw.find("live rendering"), std::string::npos) << got.back().raw;
}
