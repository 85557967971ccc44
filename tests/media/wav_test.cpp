// WAV: PCM16 files written and read back, and the files a reader must cope with.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "temp_dir.h"
#include "vagus/media/wav.h"

namespace vagus::media {
namespace {

std::vector<std::int16_t> test_signal(std::size_t n) {
  std::vector<std::int16_t> s(n);
  for (std::size_t i = 0; i < n; ++i) s[i] = static_cast<std::int16_t>((i * 7919) % 65536 - 32768);
  return s;
}

TEST(Wav, FileRoundTrip) {
  const auto dir = test::unique_temp_dir("vagus-wav");
  std::filesystem::create_directories(dir);
  const auto samples = test_signal(22050);
  const auto file = dir / "round.wav";
  ASSERT_EQ(write_wav(file, samples, 22050), "");
  EXPECT_FALSE(std::filesystem::exists(dir / "round.wav.part"));
  EXPECT_EQ(std::filesystem::file_size(file), 44u + 2u * samples.size());
  WavAudio back;
  std::string error;
  ASSERT_TRUE(read_wav(file, back, error)) << error;
  EXPECT_EQ(back.sampleRate, 22050);
  EXPECT_EQ(back.channels, 1);
  EXPECT_EQ(back.samples, samples);
  EXPECT_DOUBLE_EQ(back.duration(), 1.0);
  std::filesystem::remove_all(dir);
}

TEST(Wav, StereoAndEmpty) {
  const auto stereo = test_signal(200);
  const auto bytes = encode_wav(stereo, 48000, 2);
  WavAudio back;
  std::string error;
  ASSERT_TRUE(decode_wav(bytes.data(), bytes.size(), back, error)) << error;
  EXPECT_EQ(back.channels, 2);
  EXPECT_EQ(back.samples, stereo);
  EXPECT_DOUBLE_EQ(back.duration(), 100.0 / 48000.0);

  const auto empty = encode_wav({}, 22050);
  ASSERT_EQ(empty.size(), 44u);
  ASSERT_TRUE(decode_wav(empty.data(), empty.size(), back, error)) << error;
  EXPECT_TRUE(back.samples.empty());
}

TEST(Wav, InvalidParametersWriteNothing) {
  EXPECT_TRUE(encode_wav({1, 2}, 0).empty());
  EXPECT_TRUE(encode_wav({1, 2}, 22050, 0).empty());
  EXPECT_TRUE(encode_wav({1, 2}, 22050, 17).empty());
  const auto dir = test::unique_temp_dir("vagus-wav-bad");
  EXPECT_NE(write_wav(dir / "missing-folder" / "x.wav", {1}, 22050), "");
}

// A chunk the reader does not know (LIST) before the data, and an odd-length one.
TEST(Wav, UnknownChunksAreSkipped) {
  auto bytes = encode_wav({10, -20, 30}, 16000);
  std::vector<std::uint8_t> list = {'L', 'I', 'S', 'T', 5, 0, 0, 0, 'I', 'N', 'F', 'O', 'x', 0};
  bytes.insert(bytes.begin() + 36, list.begin(), list.end());  // after fmt, before data
  WavAudio back;
  std::string error;
  ASSERT_TRUE(decode_wav(bytes.data(), bytes.size(), back, error)) << error;
  EXPECT_EQ(back.sampleRate, 16000);
  EXPECT_EQ(back.samples, (std::vector<std::int16_t>{10, -20, 30}));
}

TEST(Wav, ExtensiblePcmIsRead) {
  // WAVE_FORMAT_EXTENSIBLE: 40-byte fmt with the PCM sub-format GUID.
  std::vector<std::uint8_t> b = {'R', 'I', 'F', 'F', 0, 0, 0, 0, 'W', 'A', 'V', 'E',
                                 'f', 'm', 't', ' ', 40, 0, 0, 0,
                                 0xFE, 0xFF, 1, 0, 0x22, 0x56, 0, 0, 0x44, 0xAC, 0, 0, 2, 0, 16, 0,
                                 22, 0, 16, 0, 4, 0, 0, 0,
                                 1, 0, 0, 0, 0, 0, 0x10, 0, 0x80, 0, 0, 0xAA, 0, 0x38, 0x9B, 0x71,
                                 'd', 'a', 't', 'a', 4, 0, 0, 0, 0x34, 0x12, 0xFF, 0xFF};
  WavAudio back;
  std::string error;
  ASSERT_TRUE(decode_wav(b.data(), b.size(), back, error)) << error;
  EXPECT_EQ(back.sampleRate, 22050);
  EXPECT_EQ(back.samples, (std::vector<std::int16_t>{0x1234, -1}));
}

TEST(Wav, BrokenFilesAreErrorsNotCrashes) {
  WavAudio back;
  std::string error;
  const std::vector<std::uint8_t> junk = {'n', 'o', 'p', 'e'};
  EXPECT_FALSE(decode_wav(junk.data(), junk.size(), back, error));
  EXPECT_NE(error, "");

  auto floatWav = encode_wav({1, 2}, 22050);
  floatWav[20] = 3;  // WAVE_FORMAT_IEEE_FLOAT
  EXPECT_FALSE(decode_wav(floatWav.data(), floatWav.size(), back, error));
  EXPECT_NE(error.find("PCM16"), std::string::npos) << error;

  auto noData = encode_wav({}, 22050);
  noData.resize(36);
  EXPECT_FALSE(decode_wav(noData.data(), noData.size(), back, error));

  // A header that promises more than the file holds: the samples present are kept.
  auto truncated = encode_wav({1, 2, 3, 4}, 22050);
  truncated.resize(truncated.size() - 3);
  ASSERT_TRUE(decode_wav(truncated.data(), truncated.size(), back, error)) << error;
  EXPECT_EQ(back.samples, (std::vector<std::int16_t>{1, 2}));

  // Every prefix of a valid file: never reads out of bounds (ASan checks).
  const auto whole = encode_wav({5, 6, 7}, 8000);
  for (std::size_t n = 0; n <= whole.size(); ++n) {
    std::vector<std::uint8_t> prefix(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(n));
    WavAudio p;
    decode_wav(prefix.data(), prefix.size(), p, error);
  }
  EXPECT_FALSE(read_wav("/nonexistent/file.wav", back, error));
}

}  // namespace
}  // namespace vagus::media
