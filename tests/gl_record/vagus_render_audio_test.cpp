// vagus-render of BML with speech: the MP4 has an H.264 video stream and an AAC stream of the
// speech, and both last as long as the rendering.
#include "vagus_paths.h"  // generated: where the tree lies
#include "vagus_tool_paths.h"  // generated: the programs built
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "temp_dir.h"
#include "vagus/media/video_writer.h"
#include "vagus/media/wav.h"

namespace vagus {
namespace {

namespace fs = std::filesystem;

class VagusRenderAudio : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::unique_temp_dir("vagus-gl-record-" +
                                 std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  int render(const std::string& bml, const fs::path& out, const std::string& extra = "") {
    const std::string cmd = std::string("'") + VAGUS_RENDER_PATH + "' -q --character builtin --size 96x72 --fps 15 " +
                            extra + " -o '" + out.string() + "' '" + bml + "'";
    return std::system(cmd.c_str());
  }
  fs::path dir_;
};

TEST_F(VagusRenderAudio, SpeechGivesAnAudioStreamAsLongAsTheVideo) {
  const fs::path out = dir_ / "speech.mp4";
  ASSERT_EQ(render(std::string(VAGUS_EXAMPLES_DIR) + "/speech.bml", out), 0);
  const media::ProbedStream v = media::probe_stream(out, "v:0");
  const media::ProbedStream a = media::probe_stream(out, "a:0");
  ASSERT_TRUE(v.present);
  ASSERT_TRUE(a.present) << "no audio stream";
  EXPECT_EQ(v.codec, "h264");
  EXPECT_EQ(v.width, 96);
  EXPECT_EQ(v.height, 72);
  EXPECT_EQ(a.codec, "aac");
  EXPECT_GT(v.duration, 1.0) << "the sentence and the tail";
  EXPECT_NEAR(a.duration, v.duration, 1.0 / 15.0) << "durations within one frame";
  EXPECT_NEAR(v.duration, static_cast<double>(v.frames) / 15.0, 1.0 / 15.0);

  // The speech is audible, from the start (the sentence starts at 0).
  const fs::path wav = dir_ / "decoded.wav";
  const std::string cmd = "ffmpeg -v error -y -i '" + out.string() + "' -vn -ac 1 -ar 22050 -c:a pcm_s16le '" +
                          wav.string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  media::WavAudio audio;
  std::string error;
  ASSERT_TRUE(media::read_wav(wav, audio, error)) << error;
  double sum = 0;
  const std::size_t n = std::min<std::size_t>(audio.samples.size(), 22050);
  for (std::size_t i = 0; i < n; ++i) sum += static_cast<double>(audio.samples[i]) * audio.samples[i];
  ASSERT_GT(n, 0u);
  EXPECT_GT(std::sqrt(sum / static_cast<double>(n)), 300.0) << "speech in the first second";
}

TEST_F(VagusRenderAudio, NoSpeechNoAudioStream) {
  const fs::path out = dir_ / "nod.mp4";
  ASSERT_EQ(render(std::string(VAGUS_EXAMPLES_DIR) + "/nod.bml", out, "--duration 1"), 0);
  const media::ProbedStream v = media::probe_stream(out, "v:0");
  ASSERT_TRUE(v.present);
  EXPECT_EQ(v.frames, 15u);
  EXPECT_FALSE(media::probe_stream(out, "a:0").present);
}

}  // namespace
}  // namespace vagus
