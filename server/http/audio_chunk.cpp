#include "vagus/http/audio_chunk.h"

#include <cstring>

#include "little_endian.h"

namespace vagus::http {
using detail::fail;
using detail::get;
using detail::put;

std::vector<std::uint8_t> encode_audio_chunk(int sampleRate, int channels, double start,
                                             std::uint64_t sequence,
                                             std::span<const std::int16_t> samples,
                                             std::string* error) {
  auto refuse = [error](const char* message) {
    fail(error, message);
    return std::vector<std::uint8_t>{};
  };
  if (channels < 1 || channels > kMaxAudioChannels) return refuse("channels out of range");
  if (sampleRate < 1 || sampleRate > kMaxAudioSampleRate) return refuse("sample rate out of range");
  if (samples.size() % static_cast<std::size_t>(channels) != 0)
    return refuse("sample count is not a whole number of frames");
  const std::size_t frames = samples.size() / static_cast<std::size_t>(channels);
  if (frames > kMaxAudioChunkFrames) return refuse("chunk over kMaxAudioChunkFrames");
  std::vector<std::uint8_t> out;
  out.reserve(kAudioChunkHeaderBytes + samples.size() * 2);
  out.insert(out.end(), kAudioChunkMagic, kAudioChunkMagic + 4);
  put(out, kAudioChunkVersion, 2);
  put(out, static_cast<std::uint64_t>(channels), 2);
  put(out, static_cast<std::uint64_t>(sampleRate), 4);
  put(out, frames, 4);
  std::uint64_t bits = 0;
  static_assert(sizeof bits == sizeof start);
  std::memcpy(&bits, &start, sizeof bits);
  put(out, bits, 8);
  put(out, sequence, 8);
  for (std::int16_t s : samples) put(out, static_cast<std::uint16_t>(s), 2);
  return out;
}

std::optional<AudioChunkHeader> decode_audio_chunk_header(std::span<const std::uint8_t> data,
                                                          std::string* error) {
  if (data.size() < kAudioChunkHeaderBytes) return fail(error, "short header"), std::nullopt;
  if (std::memcmp(data.data(), kAudioChunkMagic, 4) != 0)
    return fail(error, "bad magic"), std::nullopt;
  AudioChunkHeader h;
  h.version = static_cast<std::uint16_t>(get(data, 4, 2));
  if (h.version != kAudioChunkVersion) return fail(error, "unknown version"), std::nullopt;
  h.channels = static_cast<std::uint16_t>(get(data, 6, 2));
  if (h.channels < 1 || h.channels > kMaxAudioChannels)
    return fail(error, "channels out of range"), std::nullopt;
  h.sampleRate = static_cast<std::uint32_t>(get(data, 8, 4));
  if (h.sampleRate < 1 || h.sampleRate > static_cast<std::uint32_t>(kMaxAudioSampleRate))
    return fail(error, "sample rate out of range"), std::nullopt;
  h.frames = static_cast<std::uint32_t>(get(data, 12, 4));
  if (h.frames > kMaxAudioChunkFrames)
    return fail(error, "chunk over kMaxAudioChunkFrames"), std::nullopt;
  const std::uint64_t bits = get(data, 16, 8);
  std::memcpy(&h.start, &bits, sizeof bits);
  h.sequence = get(data, 24, 8);
  return h;
}

std::optional<std::vector<std::int16_t>> decode_audio_chunk_samples(
    std::span<const std::uint8_t> data, std::string* error) {
  const auto h = decode_audio_chunk_header(data, error);
  if (!h) return std::nullopt;
  if (data.size() < kAudioChunkHeaderBytes + h->payloadBytes())
    return fail(error, "short payload"), std::nullopt;
  std::vector<std::int16_t> out(std::size_t{h->frames} * h->channels);
  for (std::size_t i = 0; i < out.size(); ++i)
    out[i] = static_cast<std::int16_t>(
        static_cast<std::uint16_t>(get(data, kAudioChunkHeaderBytes + 2 * i, 2)));
  return out;
}

}  // namespace vagus::http
