// The audio chunk format (docs/HTTP.md): speech audio as self-describing messages, the audio
// counterpart of raw_frame.h. A fixed 32-byte little-endian header, then the samples. Sent
// back to back on GET /stream.audio and one per binary message on /ws?audio=1.
//
//   offset size field
//   0      4    magic "VGAU"
//   4      2    version (kAudioChunkVersion)
//   6      2    channels (1..kMaxAudioChannels)
//   8      4    sample rate, Hz (1..kMaxAudioSampleRate)
//   12     4    sample count: frames, samples per channel (0..kMaxAudioChunkFrames)
//   16     8    start timestamp (IEEE-754 double, seconds on the realizer clock): when the
//               first sample plays
//   24     8    sequence: 1, 2, 3 ... per chunk published, so a gap means chunks were dropped
//   32     ...  samples: count*channels signed 16-bit little-endian, channels interleaved
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace vagus::http {

inline constexpr std::uint16_t kAudioChunkVersion = 1;
inline constexpr std::size_t kAudioChunkHeaderBytes = 32;
inline constexpr char kAudioChunkMagic[4] = {'V', 'G', 'A', 'U'};
inline constexpr int kMaxAudioChannels = 8;
inline constexpr int kMaxAudioSampleRate = 384000;
// 10 s at 48 kHz: a chunk is a piece of a stream, not a whole recording.
inline constexpr std::uint32_t kMaxAudioChunkFrames = 480000;

struct AudioChunkHeader {
  std::uint16_t version = kAudioChunkVersion;
  std::uint16_t channels = 1;
  std::uint32_t sampleRate = 0;
  std::uint32_t frames = 0;  // samples per channel
  double start = 0.0;
  std::uint64_t sequence = 0;
  std::size_t payloadBytes() const { return std::size_t{frames} * channels * 2; }
};

// Header + samples. `samples` holds frames*channels interleaved values; a channel count or
// rate out of range, or a sample count that is not a whole number of frames or over
// kMaxAudioChunkFrames, gives an empty result and `error` says why.
std::vector<std::uint8_t> encode_audio_chunk(int sampleRate, int channels, double start,
                                             std::uint64_t sequence,
                                             std::span<const std::int16_t> samples,
                                             std::string* error = nullptr);

// Reads a header from the first kAudioChunkHeaderBytes of `data`; nullopt (with `error`) for a
// short buffer, a wrong magic, an unknown version, or a field out of range.
std::optional<AudioChunkHeader> decode_audio_chunk_header(std::span<const std::uint8_t> data,
                                                          std::string* error = nullptr);

// The samples of a whole chunk (header included in `data`); nullopt when the header is bad or
// `data` is shorter than the header says.
std::optional<std::vector<std::int16_t>> decode_audio_chunk_samples(
    std::span<const std::uint8_t> data, std::string* error = nullptr);

}  // namespace vagus::http
