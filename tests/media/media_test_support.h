// Helpers for the media tests: synthetic utterances, solid frames, and reading an MP4 back
// through ffmpeg (decoded gray frames, decoded audio).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "vagus/media/wav.h"
#include "vagus/realizer.h"
#include "vagus/speech.h"

namespace vagus::test {

// An utterance of `seconds` of a constant sample value (easy to find in a mix).
inline std::shared_ptr<const speech::SpeechUtterance> constant_utterance(double seconds,
                                                                         std::int16_t value,
                                                                         int rate = 22050) {
  auto u = std::make_shared<speech::SpeechUtterance>();
  u->sampleRate = rate;
  u->samples.assign(static_cast<std::size_t>(seconds * rate + 0.5), value);
  u->duration = static_cast<double>(u->samples.size()) / rate;
  return u;
}

inline SpeechAudio listed(std::shared_ptr<const speech::SpeechUtterance> u, double start,
                          const std::string& block = "b1", const std::string& behaviour = "s1") {
  SpeechAudio a;
  a.client = 1;
  a.block = block;
  a.behaviour = behaviour;
  a.start = start;
  a.utterance = std::move(u);
  return a;
}

// A solid RGBA frame of one gray level.
inline std::vector<std::uint8_t> solid_rgba(int width, int height, std::uint8_t level) {
  std::vector<std::uint8_t> rgba(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4, level);
  for (std::size_t i = 3; i < rgba.size(); i += 4) rgba[i] = 255;
  return rgba;
}

// Runs a command (test inputs only: paths under the test's own temp folder, no quotes).
inline int run_command(const std::string& command) { return std::system(command.c_str()); }

// The mean gray level of every decoded video frame of `file`.
inline std::vector<double> decoded_frame_levels(const std::filesystem::path& file, int width,
                                                int height, const std::filesystem::path& scratch) {
  const std::filesystem::path raw = scratch / "decoded.gray";
  const std::string cmd = "ffmpeg -v error -y -i '" + file.string() + "' -f rawvideo -pix_fmt gray '" +
                          raw.string() + "'";
  if (run_command(cmd) != 0) return {};
  std::vector<double> levels;
  FILE* f = std::fopen(raw.c_str(), "rb");
  if (!f) return {};
  std::vector<std::uint8_t> frame(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  while (std::fread(frame.data(), 1, frame.size(), f) == frame.size()) {
    double sum = 0;
    for (auto v : frame) sum += v;
    levels.push_back(sum / static_cast<double>(frame.size()));
  }
  std::fclose(f);
  return levels;
}

// The audio of `file` decoded to mono PCM16 at `rate`.
inline media::WavAudio decoded_audio(const std::filesystem::path& file, int rate,
                                     const std::filesystem::path& scratch) {
  const std::filesystem::path wav = scratch / "decoded.wav";
  media::WavAudio audio;
  const std::string cmd = "ffmpeg -v error -y -i '" + file.string() + "' -vn -ac 1 -ar " +
                          std::to_string(rate) + " -c:a pcm_s16le '" + wav.string() + "'";
  if (run_command(cmd) != 0) return audio;
  std::string error;
  media::read_wav(wav, audio, error);
  return audio;
}

// Root mean square of samples [from, to) seconds.
inline double rms(const std::vector<std::int16_t>& pcm, int rate, double from, double to) {
  auto a = static_cast<std::size_t>(std::max(0.0, from * rate));
  auto b = std::min(pcm.size(), static_cast<std::size_t>(std::max(0.0, to * rate)));
  if (b <= a) return 0.0;
  double sum = 0;
  for (std::size_t i = a; i < b; ++i) sum += static_cast<double>(pcm[i]) * pcm[i];
  return std::sqrt(sum / static_cast<double>(b - a));
}

}  // namespace vagus::test
