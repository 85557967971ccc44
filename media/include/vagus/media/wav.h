// WAV files: RIFF/WAVE with PCM16 samples (what speech synthesis makes and what ffmpeg reads
// for the recording's audio track). Errors are values, never exceptions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace vagus::media {

// RIFF sizes are 32-bit: the data chunk holds at most this many bytes.
inline constexpr std::uint64_t kMaxWavDataBytes = 0xFFFFFFFFull - 36;

struct WavAudio {
  int sampleRate = 0;
  int channels = 1;
  std::vector<std::int16_t> samples;  // interleaved when channels > 1

  double duration() const;  // seconds: frames / sampleRate
};

// The 44-byte canonical header followed by the samples (little-endian). Empty when the
// arguments are invalid (rate <= 0, channels outside 1..16, too many samples).
std::vector<std::uint8_t> encode_wav(const std::vector<std::int16_t>& samples, int sampleRate,
                                     int channels = 1);

// Writes the file; "" or why not. The file is written under a temporary name beside `path`
// and renamed, so a reader never sees half a file.
std::string write_wav(const std::filesystem::path& path, const std::vector<std::int16_t>& samples,
                      int sampleRate, int channels = 1);

// Reads a PCM16 WAV: walks the chunks (fmt before data, unknown chunks such as LIST skipped,
// WAVE_FORMAT_EXTENSIBLE with the PCM sub-format accepted). false and `error` for anything
// else: another sample format, a truncated or inconsistent file. A data chunk longer than the
// file (a header written before streaming ended) keeps the samples present.
bool decode_wav(const std::uint8_t* data, std::size_t size, WavAudio& out, std::string& error);
bool read_wav(const std::filesystem::path& path, WavAudio& out, std::string& error);

}  // namespace vagus::media
