// The raw frame and audio chunk formats, against hand-made vectors.
#include <gtest/gtest.h>

#include "vagus/http/audio_chunk.h"
#include "vagus/http/raw_frame.h"

namespace vagus::http {
namespace {

std::string hex(std::span<const std::uint8_t> data) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  for (auto b : data) {
    out += kDigits[b >> 4];
    out += kDigits[b & 15];
  }
  return out;
}

TEST(RawFrame, HeaderLayoutAndRoundTrip) {
  std::vector<std::uint8_t> rgba(3 * 2 * 4);
  for (std::size_t i = 0; i < rgba.size(); ++i) rgba[i] = static_cast<std::uint8_t>(i);
  const auto bytes = encode_raw_frame(RawFrameFormat::Rgba8, 3, 2, 1.25, 42, rgba);
  ASSERT_EQ(bytes.size(), kRawFrameHeaderBytes + rgba.size());
  EXPECT_EQ(std::string(bytes.begin(), bytes.begin() + 4), "VGFR");
  EXPECT_EQ(bytes[4], 1);  // version, little-endian
  EXPECT_EQ(bytes[6], 1);  // RGBA8
  EXPECT_EQ(bytes[8], 3);  // width
  EXPECT_EQ(bytes[12], 2); // height
  EXPECT_EQ(bytes[24], 42);  // sequence
  EXPECT_EQ(bytes[32], 24);  // payload length
  std::string error;
  auto h = decode_raw_frame_header(bytes, &error);
  ASSERT_TRUE(h) << error;
  EXPECT_EQ(h->format, RawFrameFormat::Rgba8);
  EXPECT_EQ(h->width, 3u);
  EXPECT_EQ(h->height, 2u);
  EXPECT_DOUBLE_EQ(h->timestamp, 1.25);
  EXPECT_EQ(h->sequence, 42u);
  EXPECT_EQ(h->payloadBytes, 24u);
  EXPECT_TRUE(std::equal(rgba.begin(), rgba.end(), bytes.begin() + kRawFrameHeaderBytes));
}

TEST(RawFrame, JpegPayloadKeepsItsLength) {
  const std::vector<std::uint8_t> jpeg = {0xFF, 0xD8, 0xFF, 0xD9};
  const auto bytes = encode_raw_frame(RawFrameFormat::Jpeg, 640, 480, 0.0, 1, jpeg);
  auto h = decode_raw_frame_header(bytes);
  ASSERT_TRUE(h);
  EXPECT_EQ(h->format, RawFrameFormat::Jpeg);
  EXPECT_EQ(h->payloadBytes, 4u);
}

TEST(RawFrame, RefusesInconsistentInput) {
  std::string error;
  EXPECT_TRUE(encode_raw_frame(RawFrameFormat::Rgba8, 2, 2, 0, 0,
                               std::vector<std::uint8_t>(15), &error).empty());
  EXPECT_FALSE(error.empty());
  EXPECT_TRUE(encode_raw_frame(RawFrameFormat::Jpeg, 2, 2, 0, 0, {}, &error).empty());
  auto good = encode_raw_frame(RawFrameFormat::Rgba8, 1, 1, 0, 0, std::vector<std::uint8_t>(4));
  EXPECT_FALSE(decode_raw_frame_header(std::span(good).first(39), &error));
  auto bad = good;
  bad[0] = 'X';
  EXPECT_FALSE(decode_raw_frame_header(bad, &error));
  bad = good;
  bad[4] = 9;
  EXPECT_FALSE(decode_raw_frame_header(bad, &error));
  bad = good;
  bad[6] = 7;
  EXPECT_FALSE(decode_raw_frame_header(bad, &error));
  bad = good;
  bad[32] = 5;
  EXPECT_FALSE(decode_raw_frame_header(bad, &error));
}

TEST(RawFrame, HeaderAloneMatchesTheWholeFrame) {
  const std::vector<std::uint8_t> payload = {1, 2, 3, 4, 5, 6, 7, 8};
  const auto whole = encode_raw_frame(RawFrameFormat::Rgba8, 2, 1, 1.25, 77, payload);
  const auto header = encode_raw_frame_header(RawFrameFormat::Rgba8, 2, 1, 1.25, 77, 8);
  ASSERT_EQ(whole.size(), kRawFrameHeaderBytes + payload.size());
  EXPECT_TRUE(std::equal(header.begin(), header.end(), whole.begin()));
}

TEST(AudioChunk, RoundTripAndLayout) {
  const std::vector<std::int16_t> samples = {0, 1, -2, 32767, -32768, 258};
  const auto chunk = encode_audio_chunk(22050, 2, 3.5, 42, samples);
  ASSERT_EQ(chunk.size(), kAudioChunkHeaderBytes + samples.size() * 2);
  // magic, version 1, channels 2, rate 22050 = 0x5622, 3 frames; all little-endian.
  EXPECT_EQ(hex(std::span(chunk).first(16)), "56474155" "0100" "0200" "22560000" "03000000");
  EXPECT_EQ(hex(std::span(chunk).subspan(24, 8)), "2a00000000000000");
  EXPECT_EQ(hex(std::span(chunk).subspan(32)), "0000" "0100" "feff" "ff7f" "0080" "0201");
  std::string error;
  const auto h = decode_audio_chunk_header(chunk, &error);
  ASSERT_TRUE(h) << error;
  EXPECT_EQ(h->version, kAudioChunkVersion);
  EXPECT_EQ(h->channels, 2);
  EXPECT_EQ(h->sampleRate, 22050u);
  EXPECT_EQ(h->frames, 3u);
  EXPECT_DOUBLE_EQ(h->start, 3.5);
  EXPECT_EQ(h->sequence, 42u);
  EXPECT_EQ(h->payloadBytes(), 12u);
  const auto back = decode_audio_chunk_samples(chunk, &error);
  ASSERT_TRUE(back) << error;
  EXPECT_EQ(*back, samples);
  // An empty chunk is valid (a marker at a time).
  const auto empty = encode_audio_chunk(16000, 1, 0.0, 1, {});
  ASSERT_EQ(empty.size(), kAudioChunkHeaderBytes);
  EXPECT_TRUE(decode_audio_chunk_samples(empty)->empty());
}

TEST(AudioChunk, RefusesInconsistentInput) {
  std::string error;
  const std::vector<std::int16_t> three(3);
  EXPECT_TRUE(encode_audio_chunk(22050, 0, 0, 1, three, &error).empty());
  EXPECT_FALSE(error.empty());
  EXPECT_TRUE(encode_audio_chunk(22050, kMaxAudioChannels + 1, 0, 1, three).empty());
  EXPECT_TRUE(encode_audio_chunk(0, 1, 0, 1, three).empty());
  EXPECT_TRUE(encode_audio_chunk(kMaxAudioSampleRate + 1, 1, 0, 1, three).empty());
  EXPECT_TRUE(encode_audio_chunk(22050, 2, 0, 1, three).empty());  // 1.5 frames
  EXPECT_TRUE(encode_audio_chunk(22050, 1, 0, 1,
                                 std::vector<std::int16_t>(kMaxAudioChunkFrames + 1)).empty());
  EXPECT_FALSE(encode_audio_chunk(22050, 1, 0, 1,
                                  std::vector<std::int16_t>(kMaxAudioChunkFrames)).empty());

  const auto good = encode_audio_chunk(22050, 1, 0, 1, three);
  EXPECT_FALSE(decode_audio_chunk_header(std::span(good).first(31), &error));
  auto bad = good;
  bad[3] = 'X';
  EXPECT_FALSE(decode_audio_chunk_header(bad, &error));
  bad = good;
  bad[4] = 2;  // version 2
  EXPECT_FALSE(decode_audio_chunk_header(bad, &error));
  bad = good;
  bad[6] = 0;  // no channels
  EXPECT_FALSE(decode_audio_chunk_header(bad, &error));
  bad = good;
  bad[8] = bad[9] = 0;  // rate 0
  EXPECT_FALSE(decode_audio_chunk_header(bad, &error));
  bad = good;
  bad[15] = 0x7F;  // frames far over the limit
  EXPECT_FALSE(decode_audio_chunk_header(bad, &error));
  // A header that promises more samples than the data holds.
  EXPECT_TRUE(decode_audio_chunk_header(std::span(good).first(36)));
  EXPECT_FALSE(decode_audio_chunk_samples(std::span(good).first(36), &error));
  EXPECT_EQ(error, "short payload");
}

}  // namespace
}  // namespace vagus::http
