// WAV encoding and PCM chunking of synthesised speech.
#include <algorithm>
#include <cmath>
#include <fstream>

#include "vagus/speech.h"

namespace vagus::speech {
namespace {

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFu));
}
void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v & 0xFFu));
  out.push_back(static_cast<std::uint8_t>((v >> 8) & 0xFFu));
}
void put_tag(std::vector<std::uint8_t>& out, const char* tag) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(tag[i]));
}

}  // namespace

std::vector<std::uint8_t> encode_wav(const std::vector<std::int16_t>& samples, int sampleRate) {
  // RIFF sizes are 32-bit: longer audio is cut to what the header can describe.
  const std::size_t maxSamples = (0xFFFFFFFFu - 36u) / 2u;
  const std::size_t n = std::min(samples.size(), maxSamples);
  const std::uint32_t dataBytes = static_cast<std::uint32_t>(n * 2u);
  const std::uint32_t rate = sampleRate > 0 ? static_cast<std::uint32_t>(sampleRate) : 0u;
  std::vector<std::uint8_t> out;
  out.reserve(44u + dataBytes);
  put_tag(out, "RIFF");
  put_u32(out, 36u + dataBytes);
  put_tag(out, "WAVE");
  put_tag(out, "fmt ");
  put_u32(out, 16u);         // PCM fmt chunk size
  put_u16(out, 1u);          // PCM
  put_u16(out, 1u);          // mono
  put_u32(out, rate);
  put_u32(out, rate * 2u);   // byte rate
  put_u16(out, 2u);          // block align
  put_u16(out, 16u);         // bits per sample
  put_tag(out, "data");
  put_u32(out, dataBytes);
  for (std::size_t i = 0; i < n; ++i) put_u16(out, static_cast<std::uint16_t>(samples[i]));
  return out;
}

bool write_wav(const std::string& path, const SpeechUtterance& utterance) {
  const std::vector<std::uint8_t> bytes = encode_wav(utterance.samples, utterance.sampleRate);
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) return false;
  file.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return static_cast<bool>(file);
}

std::vector<PcmChunk> split_pcm(const SpeechUtterance& utterance, double chunkSeconds) {
  std::vector<PcmChunk> chunks;
  const std::size_t total = utterance.samples.size();
  if (total == 0 || utterance.sampleRate <= 0) return chunks;
  std::size_t step = total;
  if (std::isfinite(chunkSeconds) && chunkSeconds > 0.0) {
    const double s = std::ceil(chunkSeconds * utterance.sampleRate);
    step = s >= static_cast<double>(total) ? total : std::max<std::size_t>(1, static_cast<std::size_t>(s));
  }
  for (std::size_t first = 0; first < total; first += step) {
    const std::size_t last = std::min(total, first + step);
    PcmChunk c;
    c.firstSample = first;
    c.start = static_cast<double>(first) / utterance.sampleRate;
    c.samples.assign(utterance.samples.begin() + static_cast<std::ptrdiff_t>(first),
                     utterance.samples.begin() + static_cast<std::ptrdiff_t>(last));
    chunks.push_back(std::move(c));
  }
  return chunks;
}

}  // namespace vagus::speech
