#include "vagus/media/wav.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <system_error>

namespace vagus::media {
namespace {

void put_u16(std::vector<std::uint8_t>& out, std::uint32_t v) {
  out.push_back(static_cast<std::uint8_t>(v & 0xff));
  out.push_back(static_cast<std::uint8_t>((v >> 8) & 0xff));
}
void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  put_u16(out, v & 0xffff);
  put_u16(out, v >> 16);
}
void put_tag(std::vector<std::uint8_t>& out, const char* tag) { out.insert(out.end(), tag, tag + 4); }

std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(get_u16(p)) | (static_cast<std::uint32_t>(get_u16(p + 2)) << 16);
}

constexpr std::uint16_t kFormatPcm = 1;
constexpr std::uint16_t kFormatExtensible = 0xFFFE;
constexpr int kMaxChannels = 16;

}  // namespace

double WavAudio::duration() const {
  if (sampleRate <= 0 || channels <= 0) return 0.0;
  return static_cast<double>(samples.size() / static_cast<std::size_t>(channels)) / sampleRate;
}

std::vector<std::uint8_t> encode_wav(const std::vector<std::int16_t>& samples, int sampleRate,
                                     int channels) {
  if (sampleRate <= 0 || channels < 1 || channels > kMaxChannels) return {};
  const std::uint64_t dataBytes = static_cast<std::uint64_t>(samples.size()) * 2;
  if (dataBytes > kMaxWavDataBytes) return {};
  std::vector<std::uint8_t> out;
  out.reserve(44 + static_cast<std::size_t>(dataBytes));
  const auto ch = static_cast<std::uint32_t>(channels);
  put_tag(out, "RIFF");
  put_u32(out, static_cast<std::uint32_t>(36 + dataBytes));
  put_tag(out, "WAVE");
  put_tag(out, "fmt ");
  put_u32(out, 16);
  put_u16(out, kFormatPcm);
  put_u16(out, ch);
  put_u32(out, static_cast<std::uint32_t>(sampleRate));
  put_u32(out, static_cast<std::uint32_t>(sampleRate) * ch * 2);  // byte rate
  put_u16(out, ch * 2);                                            // block align
  put_u16(out, 16);                                                // bits per sample
  put_tag(out, "data");
  put_u32(out, static_cast<std::uint32_t>(dataBytes));
  for (std::int16_t s : samples) put_u16(out, static_cast<std::uint16_t>(s));
  return out;
}

std::string write_wav(const std::filesystem::path& path, const std::vector<std::int16_t>& samples,
                      int sampleRate, int channels) {
  const std::vector<std::uint8_t> bytes = encode_wav(samples, sampleRate, channels);
  if (bytes.empty()) return "invalid WAV parameters (rate, channels or length)";
  std::filesystem::path tmp = path;
  tmp += ".part";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return "cannot write " + tmp.string();
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    if (!out) return "write failed: " + tmp.string();
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    return "cannot rename to " + path.string();
  }
  return {};
}

bool decode_wav(const std::uint8_t* data, std::size_t size, WavAudio& out, std::string& error) {
  if (size < 12 || std::memcmp(data, "RIFF", 4) != 0 || std::memcmp(data + 8, "WAVE", 4) != 0) {
    error = "not a RIFF/WAVE file";
    return false;
  }
  bool haveFmt = false;
  std::uint16_t format = 0, channels = 0, bits = 0;
  std::uint32_t rate = 0;
  std::size_t pos = 12;
  while (pos + 8 <= size) {
    const std::uint8_t* chunk = data + pos;
    const std::uint32_t length = get_u32(chunk + 4);
    const std::size_t body = pos + 8;
    const std::size_t available = size - body;
    if (std::memcmp(chunk, "fmt ", 4) == 0) {
      if (length < 16 || available < 16) {
        error = "truncated fmt chunk";
        return false;
      }
      format = get_u16(data + body);
      channels = get_u16(data + body + 2);
      rate = get_u32(data + body + 4);
      bits = get_u16(data + body + 14);
      if (format == kFormatExtensible) {
        // cbSize, valid bits, channel mask, then the sub-format GUID whose first two bytes
        // are the format tag.
        if (length < 40 || available < 40) {
          error = "truncated WAVE_FORMAT_EXTENSIBLE fmt chunk";
          return false;
        }
        format = get_u16(data + body + 24);
      }
      haveFmt = true;
    } else if (std::memcmp(chunk, "data", 4) == 0) {
      if (!haveFmt) {
        error = "data chunk before the fmt chunk";
        return false;
      }
      if (format != kFormatPcm || bits != 16) {
        error = "not PCM16 (format " + std::to_string(format) + ", " + std::to_string(bits) +
                " bits)";
        return false;
      }
      if (channels < 1 || channels > kMaxChannels || rate == 0) {
        error = "invalid channel count or sample rate";
        return false;
      }
      std::size_t bytes = std::min<std::size_t>(length, available);
      bytes -= bytes % (2u * channels);  // whole frames only
      out.sampleRate = static_cast<int>(rate);
      out.channels = channels;
      out.samples.resize(bytes / 2);
      for (std::size_t i = 0; i < out.samples.size(); ++i)
        out.samples[i] = static_cast<std::int16_t>(get_u16(data + body + 2 * i));
      return true;
    }
    // Chunks are word-aligned: an odd length has one pad byte.
    const std::uint64_t next = static_cast<std::uint64_t>(body) + length + (length & 1u);
    if (next > size) break;
    pos = static_cast<std::size_t>(next);
  }
  error = haveFmt ? "no data chunk" : "no fmt chunk";
  return false;
}

bool read_wav(const std::filesystem::path& path, WavAudio& out, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = "cannot read " + path.string();
    return false;
  }
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return decode_wav(bytes.data(), bytes.size(), out, error);
}

}  // namespace vagus::media
