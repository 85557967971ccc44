// AudioOut: the speech written to a player process in real time, cut where it was interrupted.
// The player here is `sh -c 'cat > FILE'`, so the test needs no sound device.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>
#include <vector>

#include "media_test_support.h"
#include "temp_dir.h"
#include "vagus/media/audio_out.h"
#include "vagus/server/audio_out_sink.h"

namespace vagus::media {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr int kRate = 22050;

AudioOutOptions capture_to(const fs::path& file) {
  AudioOutOptions o;
  o.enabled = true;
  o.player = "sh";
  o.arguments = {"-c", "cat > '" + file.string() + "'"};
  o.sampleRate = kRate;
  return o;
}

std::vector<std::int16_t> read_pcm(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::int16_t> pcm(bytes.size() / 2);
  std::memcpy(pcm.data(), bytes.data(), pcm.size() * 2);
  return pcm;
}

std::size_t count_of(const std::vector<std::int16_t>& pcm, std::int16_t value) {
  return static_cast<std::size_t>(std::count(pcm.begin(), pcm.end(), value));
}

// Drives `out` like the clock thread for `seconds` of real time; `listed(t)` says what the
// realizer lists at t.
template <class Listed>
void drive(AudioOut& out, double seconds, Listed listed) {
  const auto begin = Clock::now();
  ASSERT_TRUE(out.start(0.0).ok());
  for (;;) {
    const double t = std::chrono::duration<double>(Clock::now() - begin).count();
    if (t >= seconds) break;
    out.observe(t, listed(t));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  out.stop();
}

class AudioOutTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::unique_temp_dir("vagus-audio-out-" +
                                 std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(AudioOutTest, SpeechIsWrittenAtItsTimeInRealTime) {
  const fs::path file = dir_ / "played.raw";
  AudioOut out(capture_to(file));
  auto u = test::constant_utterance(0.3, 1000);
  drive(out, 0.8, [&](double t) {
    return t < 0.5 ? std::vector<SpeechAudio>{test::listed(u, 0.1)} : std::vector<SpeechAudio>{};
  });
  const auto stats = out.stats();
  EXPECT_EQ(stats.error, "");
  const auto pcm = read_pcm(file);
  EXPECT_EQ(pcm.size(), stats.samplesWritten);
  // The clock ran 0.8 s and the writer stays `lead` ahead of it. Wall-clock bounds: a loaded
  // machine can hold the writer thread back for a while, so the lower bound leaves room.
  EXPECT_GE(pcm.size(), static_cast<std::size_t>(0.5 * kRate));
  EXPECT_LE(pcm.size(), static_cast<std::size_t>((0.8 + 0.1 + 0.06) * kRate));
  // Every sample of the utterance once, but for those a loaded machine made the writer jump
  // over: the skipped samples are counted, so the accounting is exact either way.
  EXPECT_EQ(stats.skips == 0, stats.skippedSamples == 0);
  const std::size_t heard = count_of(pcm, 1000);
  EXPECT_LE(heard, u->samples.size());
  EXPECT_GE(heard + stats.skippedSamples, u->samples.size());
  // The first sample written is time 0 (start(0.0)), so the utterance begins 0.1 s into the
  // stream, less whatever was skipped before it (exactly 0.1 s without a skip).
  const std::ptrdiff_t at = std::find(pcm.begin(), pcm.end(), 1000) - pcm.begin();
  const auto due = static_cast<std::ptrdiff_t>(0.1 * kRate + 0.5);
  EXPECT_LE(at, due);
  EXPECT_GE(at + static_cast<std::ptrdiff_t>(stats.skippedSamples), due);
}

TEST_F(AudioOutTest, AnInterruptionStopsTheAudioWithinTheLead) {
  const fs::path file = dir_ / "cut.raw";
  AudioOut out(capture_to(file));
  auto u = test::constant_utterance(2.0, 1000);
  drive(out, 0.9, [&](double t) {
    return t < 0.3 ? std::vector<SpeechAudio>{test::listed(u, 0.0)} : std::vector<SpeechAudio>{};
  });
  const std::size_t heard = count_of(read_pcm(file), 1000);
  // Written ahead by at most lead + one block, plus the observation period.
  EXPECT_LE(heard, static_cast<std::size_t>((0.3 + 0.1 + 0.02 + 0.03) * kRate));
  // Until the interruption everything is heard, or counted as skipped.
  EXPECT_GE(heard + out.stats().skippedSamples, static_cast<std::size_t>(0.25 * kRate));
}

TEST_F(AudioOutTest, NoPlayerIsAnErrorNotAFailure) {
  AudioOutOptions o = capture_to(dir_ / "never.raw");
  o.player = "vagus-no-such-player";
  AudioOut out(o);
  EXPECT_NE(out.start(0.0).message().find("not found"), std::string::npos);
  out.observe(0.1, {test::listed(test::constant_utterance(0.1, 5), 0.0)});
  EXPECT_FALSE(out.stats().running);
  out.stop();

  AudioOut off(AudioOutOptions{});  // enabled = false
  EXPECT_FALSE(off.start(0.0).ok());
  off.stop();

  server::AudioOutSink sink(o);
  EXPECT_TRUE(sink.wants_speech());
  sink.speech(0.0, {});
  EXPECT_EQ(sink.status(), " audioOut=0");
  sink.stop();
}

}  // namespace
}  // namespace vagus::media
