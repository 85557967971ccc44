// VideoWriter: frames placed by time at a constant rate, audio muxed in sync, errors as values.
// ffmpeg and ffprobe read the files back.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <filesystem>
#include <vector>

#include "media_test_support.h"
#include "temp_dir.h"
#include "vagus/media/video_writer.h"

namespace vagus::media {
namespace {

namespace fs = std::filesystem;

constexpr int kW = 64, kH = 48;

class VideoWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::unique_temp_dir("vagus-video-" +
                                 std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  VideoOptions options(double fps = 10.0) const {
    VideoOptions o;
    o.width = kW;
    o.height = kH;
    o.fps = fps;
    o.preset = "ultrafast";
    o.crf = 10;
    return o;
  }
  bool add(VideoWriter& w, std::uint8_t level, double time) {
    const auto rgba = test::solid_rgba(kW, kH, level);
    return w.add_frame(rgba.data(), rgba.size(), time);
  }
  // Nothing but the output is left beside it.
  void expect_no_temporaries() const {
    for (const auto& entry : fs::directory_iterator(dir_))
      EXPECT_EQ(entry.path().string().find(".part"), std::string::npos) << entry.path();
  }
  fs::path dir_;
};

TEST_F(VideoWriterTest, FramesArePlacedByTheirTime) {
  VideoWriter w;
  const fs::path file = dir_ / "placed.mp4";
  ASSERT_TRUE(w.open(file, options(10.0)).ok());
  // Slot k shows time k / 10. Gray levels name the frames.
  EXPECT_TRUE(add(w, 40, 0.0));    // slot 0
  EXPECT_TRUE(add(w, 80, 0.1));    // slot 1
  EXPECT_TRUE(add(w, 120, 0.42));  // slot 4: slots 2, 3 repeat level 80
  EXPECT_TRUE(add(w, 250, 0.44));  // slot 4 again: early, dropped
  EXPECT_TRUE(add(w, 160, 0.51));  // slot 5
  const VideoResult r = w.finish(1.0);  // slots 6..9 repeat level 160
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.frames, 10u);
  EXPECT_EQ(r.framesGiven, 5u);
  EXPECT_EQ(r.duplicated, 6u);
  EXPECT_EQ(r.dropped, 1u);
  EXPECT_DOUBLE_EQ(r.duration, 1.0);
  EXPECT_FALSE(r.audio);

  const ProbedStream v = probe_stream(file, "v:0");
  ASSERT_TRUE(v.present);
  EXPECT_EQ(v.codec, "h264");
  EXPECT_EQ(v.width, kW);
  EXPECT_EQ(v.height, kH);
  EXPECT_EQ(v.frames, 10u);
  EXPECT_NEAR(v.duration, 1.0, 0.1 + 1e-6);
  EXPECT_FALSE(probe_stream(file, "a:0").present);

  const std::vector<double> expected = {40, 80, 80, 80, 120, 160, 160, 160, 160, 160};
  const auto levels = test::decoded_frame_levels(file, kW, kH, dir_);
  ASSERT_EQ(levels.size(), expected.size());
  for (std::size_t i = 0; i < levels.size(); ++i)
    EXPECT_NEAR(levels[i], expected[i], 4.0) << "frame " << i;
  fs::remove(dir_ / "decoded.gray");
  expect_no_temporaries();
}

TEST_F(VideoWriterTest, TheOriginShiftsEverySlotAndFirstFramesStandForTheStart) {
  VideoWriter w;
  VideoOptions o = options(10.0);
  o.timeOrigin = 5.0;
  const fs::path file = dir_ / "origin.mp4";
  ASSERT_TRUE(w.open(file, o).ok());
  EXPECT_TRUE(add(w, 30, 4.0));   // before the origin: dropped
  EXPECT_TRUE(add(w, 90, 5.3));   // first frame at slot 3: slots 0..2 show it too
  EXPECT_TRUE(add(w, 200, 5.4));
  const VideoResult r = w.finish();  // NaN: ends after the last frame
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.frames, 5u);
  EXPECT_EQ(r.dropped, 1u);
  const auto levels = test::decoded_frame_levels(file, kW, kH, dir_);
  ASSERT_EQ(levels.size(), 5u);
  EXPECT_NEAR(levels[0], 90, 4.0);
  EXPECT_NEAR(levels[3], 90, 4.0);
  EXPECT_NEAR(levels[4], 200, 4.0);
}

TEST_F(VideoWriterTest, AudioIsMuxedWithTheVideosDuration) {
  VideoWriter w;
  const fs::path file = dir_ / "talk.mp4";
  ASSERT_TRUE(w.open(file, options(25.0)).ok());
  for (int k = 0; k < 50; ++k) ASSERT_TRUE(add(w, static_cast<std::uint8_t>(k * 4), k / 25.0));
  // 1.5 s of a 440 Hz tone for a 2 s video: padded with silence to 2 s.
  std::vector<std::int16_t> tone(static_cast<std::size_t>(1.5 * 22050));
  for (std::size_t i = 0; i < tone.size(); ++i)
    tone[i] = static_cast<std::int16_t>(8000 * std::sin(2 * M_PI * 440.0 * static_cast<double>(i) / 22050));
  w.set_audio(tone, 22050);
  const VideoResult r = w.finish(2.0);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(r.audio);
  EXPECT_DOUBLE_EQ(r.duration, 2.0);
  EXPECT_DOUBLE_EQ(r.audioDuration, 2.0);

  const ProbedStream v = probe_stream(file, "v:0");
  const ProbedStream a = probe_stream(file, "a:0");
  ASSERT_TRUE(v.present);
  ASSERT_TRUE(a.present);
  EXPECT_EQ(v.frames, 50u);
  EXPECT_EQ(a.codec, "aac");
  EXPECT_EQ(a.sampleRate, kDefaultAacRate);
  EXPECT_NEAR(a.duration, v.duration, 1.0 / 25.0) << "audio and video end together";

  // The tone is where it was put: loud in the first 1.5 s, silent after.
  const WavAudio decoded = test::decoded_audio(file, 22050, dir_);
  ASSERT_GT(decoded.samples.size(), 0u);
  EXPECT_GT(test::rms(decoded.samples, 22050, 0.1, 1.4), 4000.0);
  EXPECT_LT(test::rms(decoded.samples, 22050, 1.6, 1.95), 50.0);
  fs::remove(dir_ / "decoded.wav");
  expect_no_temporaries();
}

TEST_F(VideoWriterTest, BadRequestsAreErrors) {
  VideoWriter w;
  VideoOptions odd = options();
  odd.width = 63;
  EXPECT_FALSE(w.open(dir_ / "odd.mp4", odd).ok());
  VideoOptions slow = options();
  slow.fps = 0.0;
  EXPECT_FALSE(w.open(dir_ / "slow.mp4", slow).ok());
  VideoOptions missing = options();
  missing.ffmpeg = "vagus-no-such-ffmpeg";
  const std::string error = w.open(dir_ / "missing.mp4", missing).message();
  EXPECT_NE(error.find("not found"), std::string::npos) << error;
  EXPECT_FALSE(w.is_open());
  EXPECT_FALSE(w.finish().ok);
  const std::string noFolder = w.open(dir_ / "no" / "such" / "folder.mp4", options()).message();
  EXPECT_NE(noFolder.find("does not exist"), std::string::npos) << noFolder;

  ASSERT_TRUE(w.open(dir_ / "sizes.mp4", options()).ok());
  const auto small = test::solid_rgba(32, 32, 10);
  EXPECT_FALSE(w.add_frame(small.data(), small.size(), 0.0));
  EXPECT_FALSE(add(w, 10, 1e9));  // beyond kMaxVideoDuration
  const VideoResult none = w.finish(1.0);
  EXPECT_FALSE(none.ok);
  EXPECT_EQ(none.rejected, 2u);
  EXPECT_NE(none.error.find("no frames"), std::string::npos) << none.error;
  EXPECT_FALSE(fs::exists(dir_ / "sizes.mp4"));
  expect_no_temporaries();
}

// An encoder that stops reading: EPIPE becomes an error value, the process lives on (no
// SIGPIPE handler is installed in this test).
TEST_F(VideoWriterTest, AnEncoderThatDiesIsAnErrorNotASignal) {
  VideoWriter w;
  VideoOptions o = options();
  o.ffmpeg = "false";  // exits at once without reading
  ASSERT_TRUE(w.open(dir_ / "dead.mp4", o).ok());
  bool failed = false;
  for (int k = 0; k < 200 && !failed; ++k) failed = !add(w, 50, k * 0.1);
  EXPECT_TRUE(failed);
  const VideoResult r = w.finish();
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.error, "");
  EXPECT_FALSE(fs::exists(dir_ / "dead.mp4"));
}

// Encoders that hang: one that never reads, one that reads everything and never exits. Both
// are stopped after their timeout and the file fails with a message that says so; neither
// add_frame() nor finish() blocks for ever.
TEST_F(VideoWriterTest, AHungEncoderIsStoppedAfterItsTimeout) {
  auto script = [&](const std::string& name, const std::string& body) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << "#!/bin/sh\n" << body << "\n";
    fs::permissions(p, fs::perms::owner_all);
    return p.string();
  };
  using Clock = std::chrono::steady_clock;
  {
    VideoWriter w;
    VideoOptions o = options();
    o.ffmpeg = script("deaf.sh", "exec sleep 60");  // never reads its input
    o.stallTimeout = 0.3;
    ASSERT_TRUE(w.open(dir_ / "deaf.mp4", o).ok());
    const auto t0 = Clock::now();
    bool failed = false;
    for (int k = 0; k < 200 && !failed; ++k) failed = !add(w, 50, k * 0.1);  // the pipe fills
    EXPECT_TRUE(failed);
    const VideoResult r = w.finish();
    const double took = std::chrono::duration<double>(Clock::now() - t0).count();
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("stalled"), std::string::npos) << r.error;
    EXPECT_LT(took, 10.0);
    EXPECT_FALSE(fs::exists(dir_ / "deaf.mp4"));
  }
  {
    VideoWriter w;
    VideoOptions o = options();
    o.ffmpeg = script("stuck.sh", "cat >/dev/null\nexec sleep 60");  // reads, never exits
    o.finishTimeout = 0.5;
    ASSERT_TRUE(w.open(dir_ / "stuck.mp4", o).ok());
    for (int k = 0; k < 5; ++k) ASSERT_TRUE(add(w, 50, k * 0.1));
    const auto t0 = Clock::now();
    const VideoResult r = w.finish();
    const double took = std::chrono::duration<double>(Clock::now() - t0).count();
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.error.find("did not finish within 0.5 s"), std::string::npos) << r.error;
    EXPECT_GE(took, 0.4);
    EXPECT_LT(took, 10.0);
    EXPECT_FALSE(fs::exists(dir_ / "stuck.mp4"));
  }
  expect_no_temporaries();
}

TEST_F(VideoWriterTest, AnAbandonedWriterLeavesNothing) {
  {
    VideoWriter w;
    ASSERT_TRUE(w.open(dir_ / "gone.mp4", options()).ok());
    ASSERT_TRUE(add(w, 50, 0.0));
  }  // destroyed without finish()
  EXPECT_FALSE(fs::exists(dir_ / "gone.mp4"));
  expect_no_temporaries();
}

}  // namespace
}  // namespace vagus::media
