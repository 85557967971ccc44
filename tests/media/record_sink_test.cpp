// RecordSink driven as the daemon's clock thread and render thread would drive it: a real
// Realizer's speech, fake frames, instructions, answers, and the MP4 read back with ffprobe.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include "media_test_support.h"
#include "temp_dir.h"
#include "vagus/media/video_writer.h"
#include "vagus/realizer.h"
#include "vagus/renderer.h"
#include "vagus/server/record_sink.h"
#include "vagus/speech.h"

namespace vagus::server {
namespace {

namespace fs = std::filesystem;

constexpr int kW = 64, kH = 48;
constexpr double kTick = 1.0 / 60.0;

struct Answers {
  std::mutex m;
  std::condition_variable cv;
  std::vector<std::string> lines;

  LineSender sender() {
    return [this](ClientId, std::string line) {
      std::lock_guard lock(m);
      lines.push_back(std::move(line));
      cv.notify_all();
    };
  }
  // The n-th answer (0-based), waiting up to a minute for it (ffmpeg on a busy machine).
  std::string wait(std::size_t n) {
    std::unique_lock lock(m);
    cv.wait_for(lock, std::chrono::seconds(60), [&] { return lines.size() > n; });
    return lines.size() > n ? lines[n] : std::string("(no answer)");
  }
};

vagus::Image frame_of(std::uint8_t level) {
  vagus::Image f;
  f.width = kW;
  f.height = kH;
  f.rgba = test::solid_rgba(kW, kH, level);
  return f;
}

std::string speech_block(const std::string& id, const std::string& text) {
  return "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"" + id +
         "\"><speech id=\"s1\"><text>" + text + "</text></speech></bml>";
}

class RecordSinkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::unique_temp_dir("vagus-record-" +
                                 std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  RecordOptions options() const {
    RecordOptions o;
    o.outputDir = (dir_ / "out").string();
    o.width = kW;
    o.height = kH;
    o.fps = 25.0;
    o.preset = "ultrafast";
    return o;
  }
  // One clock-thread step at t, as Daemon::advance_to does it, and a frame every other tick
  // (the renderer running slower than the tick, as it does).
  void step(RecordSink& sink, Realizer& realizer, double t, int k) {
    realizer.step(t);
    sink.speech(t, realizer.speech_audio());
    sink.tick(t, realizer.state());
    if (k % 2 == 0) sink.on_frame(frame_of(static_cast<std::uint8_t>(k % 200 + 20)), t);
  }
  fs::path dir_;
};

TEST_F(RecordSinkTest, RecordsVideoAndSpeechThatEndTogether) {
  speech::SpeechSynthesizer synth;
  if (!synth.available()) GTEST_SKIP() << "espeak-ng data not installed";
  Answers answers;
  RecordSink sink(options());
  sink.attach(answers.sender());
  sink.start();
  Realizer realizer;
  const double recordAt = 0.2, speakAt = 0.6, stopAt = 3.0;
  int k = 0;
  double t = 0.0;
  bool started = false, spoke = false;
  for (; t < stopAt - 1e-9; t = (++k) * kTick) {
    if (!started && t >= recordAt - 1e-9) {
      EXPECT_TRUE(sink.instruction(1, "tcp:1", "record", "start take/one.mp4", t, realizer.state()));
      started = true;
    }
    if (!spoke && t >= speakAt - 1e-9) {
      realizer.perform(speech_block("talk", "Hello there, this is a recording."), 1, t);
      spoke = true;
    }
    step(sink, realizer, t, k);
  }
  EXPECT_NE(sink.status().find("recording=1"), std::string::npos) << sink.status();
  EXPECT_TRUE(sink.instruction(1, "tcp:1", "record", "stop", t, realizer.state()));
  const fs::path file = dir_ / "out" / "take" / "one.mp4";
  EXPECT_EQ(answers.wait(0), "<?vagus record start " + file.lexically_normal().string() + "?>");
  const std::string stop = answers.wait(1);
  ASSERT_EQ(stop.rfind("<?vagus record stop frames=", 0), 0u) << stop;
  EXPECT_NE(stop.find(" " + file.lexically_normal().string() + "?>"), std::string::npos) << stop;
  EXPECT_NE(sink.status().find("recording=0"), std::string::npos) << sink.status();

  const double seconds = t - recordAt;
  const media::ProbedStream v = media::probe_stream(file, "v:0");
  const media::ProbedStream a = media::probe_stream(file, "a:0");
  ASSERT_TRUE(v.present);
  ASSERT_TRUE(a.present) << "the speech audio track";
  EXPECT_EQ(v.width, kW);
  EXPECT_EQ(v.height, kH);
  EXPECT_EQ(v.frames, static_cast<std::uint64_t>(std::llround(seconds * 25.0)));
  EXPECT_NEAR(a.duration, v.duration, 1.0 / 25.0) << "audio and video durations agree";
  EXPECT_NEAR(v.duration, seconds, 1.0 / 25.0 + 1e-6);

  // Silence before the speech began, speech after (file time = realizer time - recordAt).
  const media::WavAudio audio = test::decoded_audio(file, 22050, dir_);
  EXPECT_LT(test::rms(audio.samples, 22050, 0.0, speakAt - recordAt - 0.05), 30.0);
  EXPECT_GT(test::rms(audio.samples, 22050, speakAt - recordAt, seconds), 300.0);
  sink.stop();
  const RecordStats s = sink.stats();
  EXPECT_EQ(s.recordings, 1u);
  EXPECT_EQ(s.failed, 0u);
}

TEST_F(RecordSinkTest, InterruptedSpeechIsSilentInTheRecordingAfterTheInterruption) {
  speech::SpeechSynthesizer synth;
  if (!synth.available()) GTEST_SKIP() << "espeak-ng data not installed";
  Answers answers;
  RecordSink sink(options());
  sink.attach(answers.sender());
  sink.start();
  Realizer realizer;
  ASSERT_TRUE(sink.instruction(1, "tcp:1", "record", "start cut.mp4", 0.0, realizer.state()));
  realizer.perform(speech_block("talk", "This sentence is long enough to be interrupted well "
                                        "before its natural end arrives."), 1, 0.0);
  const double cutAt = 1.0, stopAt = 3.0;
  int k = 0;
  for (double t = 0.0; t < stopAt - 1e-9; t = (++k) * kTick) {
    if (k == static_cast<int>(std::lround(cutAt / kTick)))
      realizer.perform("<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"hush\" "
                       "composition=\"REPLACE\"><head id=\"h\" lexeme=\"NOD\"/></bml>",
                       1, t);
    step(sink, realizer, t, k);
  }
  ASSERT_TRUE(sink.instruction(1, "tcp:1", "record", "stop", stopAt, realizer.state()));
  answers.wait(1);
  const media::WavAudio audio = test::decoded_audio(dir_ / "out" / "cut.mp4", 22050, dir_);
  ASSERT_GT(audio.samples.size(), 0u);
  EXPECT_GT(test::rms(audio.samples, 22050, 0.1, cutAt - 0.05), 300.0);
  // AAC smears a cut over a frame or two (1024-sample blocks at 48 kHz): allow 50 ms.
  EXPECT_LT(test::rms(audio.samples, 22050, cutAt + 0.05, stopAt - 0.05), 30.0);
}

TEST_F(RecordSinkTest, StopAtShutdownFinishesAFileThatPlays) {
  Answers answers;
  RecordOptions o = options();
  o.recordPath = "boot.mp4";  // vagusd --record boot.mp4
  o.audio = false;
  RecordSink sink(o);
  sink.attach(answers.sender());
  sink.start();
  Realizer realizer;
  int k = 0;
  for (double t = 0.0; t < 1.0; t = (++k) * kTick) step(sink, realizer, t, k);
  sink.shutting_down(1.0, realizer.state());
  sink.stop();  // the SIGTERM path: no <?vagus record stop?> was sent
  const media::ProbedStream v = media::probe_stream(dir_ / "out" / "boot.mp4", "v:0");
  ASSERT_TRUE(v.present);
  EXPECT_EQ(v.frames, 25u);
  EXPECT_FALSE(media::probe_stream(dir_ / "out" / "boot.mp4", "a:0").present);
  EXPECT_TRUE(answers.lines.empty()) << "nothing is sent for the command line's recording";
}

TEST_F(RecordSinkTest, BadRequestsAreAnsweredWithWarnings) {
  Answers answers;
  RecordSink sink(options());
  sink.attach(answers.sender());
  sink.start();
  FaceState state;
  EXPECT_FALSE(sink.instruction(1, "tcp:1", "still", "x.png", 0.0, state));
  EXPECT_TRUE(sink.instruction(1, "tcp:1", "record", "stop", 0.0, state));
  EXPECT_TRUE(sink.instruction(1, "tcp:1", "record", "start clip.avi", 0.0, state));
  EXPECT_TRUE(sink.instruction(1, "tcp:1", "record", "start", 0.0, state));
  EXPECT_TRUE(sink.instruction(1, "tcp:1", "record", "pause", 0.0, state));
  EXPECT_TRUE(sink.instruction(1, "tcp:1", "record", "start a.mp4", 0.0, state));
  EXPECT_TRUE(sink.instruction(1, "tcp:1", "record", "start b.mp4", 0.1, state));  // one at a time
  for (std::size_t i : {0u, 1u, 2u, 3u})
    EXPECT_NE(answers.wait(i).find("warningFeedback"), std::string::npos) << answers.wait(i);
  EXPECT_NE(answers.wait(1).find(".mp4"), std::string::npos);
  EXPECT_NE(answers.wait(2).find("PARSING_FAILURE"), std::string::npos) << answers.wait(2);
  // The refusal of b.mp4 is sent at once; a.mp4's start comes from the encoder thread.
  std::vector<std::string> rest = {answers.wait(4), answers.wait(5)};
  std::sort(rest.begin(), rest.end());
  EXPECT_EQ(rest[0].rfind("<?vagus record start ", 0), 0u) << rest[0];
  EXPECT_NE(rest[1].find("already recording"), std::string::npos) << rest[1];
  sink.on_frame(frame_of(100), 0.05);
  EXPECT_TRUE(sink.instruction(1, "tcp:1", "record", "stop", 0.52, state));
  EXPECT_EQ(answers.wait(6).rfind("<?vagus record stop frames=13 ", 0), 0u) << answers.wait(6);
}

TEST_F(RecordSinkTest, AMissingEncoderIsAWarningAndRecordingStaysOff) {
  Answers answers;
  RecordOptions o = options();
  o.ffmpeg = "vagus-no-such-ffmpeg";
  RecordSink sink(o);
  sink.attach(answers.sender());
  sink.start();
  FaceState state;
  EXPECT_TRUE(sink.instruction(1, "tcp:1", "record", "start x.mp4", 0.0, state));
  const std::string answer = answers.wait(0);
  EXPECT_NE(answer.find("warningFeedback"), std::string::npos) << answer;
  EXPECT_NE(answer.find("not found"), std::string::npos) << answer;
  sink.tick(0.1, state);
  EXPECT_NE(sink.status().find("recording=0"), std::string::npos) << sink.status();
  // A later start is not refused as "already recording".
  EXPECT_TRUE(sink.instruction(1, "tcp:1", "record", "start y.mp4", 0.2, state));
  EXPECT_EQ(answers.wait(1).find("already recording"), std::string::npos) << answers.wait(1);
  EXPECT_EQ(sink.stats().failed, 2u);
}

TEST_F(RecordSinkTest, AFullQueueDropsFramesButKeepsTheDuration) {
  RecordOptions o = options();
  o.maxQueuedFrames = 1;
  o.audio = false;
  Answers answers;
  RecordSink sink(o);
  sink.attach(answers.sender());
  sink.start();
  FaceState state;
  ASSERT_TRUE(sink.instruction(1, "tcp:1", "record", "start flood.mp4", 0.0, state));
  // 100 frames in a burst: the encoder cannot take them as fast as they come.
  for (int k = 0; k < 100; ++k) sink.on_frame(frame_of(static_cast<std::uint8_t>(k * 2)), k / 25.0);
  ASSERT_TRUE(sink.instruction(1, "tcp:1", "record", "stop", 4.0, state));
  const std::string stop = answers.wait(1);
  ASSERT_EQ(stop.rfind("<?vagus record stop frames=100 duration=4.000 dropped=", 0), 0u) << stop;
  EXPECT_EQ(stop.find("dropped=0 "), std::string::npos) << stop;
  EXPECT_GT(sink.stats().framesDropped, 0u);
  EXPECT_EQ(media::probe_stream(dir_ / "out" / "flood.mp4", "v:0").frames, 100u);
}

}  // namespace
}  // namespace vagus::server
