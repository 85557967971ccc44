#include "vagus/outputs/livelink.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <numeric>

namespace vagus::outputs {
namespace {

// Unreal's FNboSerializeToBuffer writes in network byte order.
void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(v >> shift));
}
void put_i32(std::vector<std::uint8_t>& out, std::int32_t v) {
  put_u32(out, static_cast<std::uint32_t>(v));
}
void put_f32(std::vector<std::uint8_t>& out, float v) {
  put_u32(out, std::bit_cast<std::uint32_t>(std::isfinite(v) ? v : 0.0f));
}
// An FString as the serializer writes it: int32 length, then the UTF-8 bytes, no terminator.
void put_string(std::vector<std::uint8_t>& out, std::string_view s) {
  if (s.size() > kLiveLinkMaxNameBytes) s = s.substr(0, kLiveLinkMaxNameBytes);
  put_i32(out, static_cast<std::int32_t>(s.size()));
  out.insert(out.end(), s.begin(), s.end());
}

}  // namespace

LiveLinkFrameTime livelink_frame_time(double time, double fps) {
  LiveLinkFrameTime t;
  if (!(fps > 0) || !std::isfinite(fps)) fps = 60.0;
  if (std::abs(fps - std::round(fps)) < 1e-9) {
    t.rateNumerator = static_cast<std::int32_t>(std::round(fps));
    t.rateDenominator = 1;
  } else {
    const auto num = static_cast<std::int32_t>(std::round(fps * 100.0));
    const std::int32_t g = std::gcd(num, 100);
    t.rateNumerator = num / g;
    t.rateDenominator = 100 / g;
  }
  if (!std::isfinite(time) || time < 0) time = 0;
  const double frames = time * t.rateNumerator / t.rateDenominator;
  // Within a microframe of a whole frame is that frame: tick times are k/rate in doubles.
  double whole = std::floor(frames + 1e-6);
  t.frame = static_cast<std::int32_t>(whole);
  t.subFrame = static_cast<float>(std::max(0.0, frames - whole));
  return t;
}

std::array<float, kLiveLinkValueCount> livelink_values(const FaceChannels& c) {
  std::array<float, kLiveLinkValueCount> v{};
  std::copy(c.arkit.begin(), c.arkit.end(), v.begin());
  const float rest[] = {c.head.yaw,  c.head.pitch,  c.head.roll,  c.leftEyeYaw, c.leftEyePitch,
                        0.0f,        c.rightEyeYaw, c.rightEyePitch, 0.0f};
  std::copy(std::begin(rest), std::end(rest), v.begin() + kArkitShapeCount);
  return v;
}

void encode_livelink(const FaceChannels& c, const LiveLinkFrameTime& t, std::string_view deviceId,
                     std::string_view subject, std::vector<std::uint8_t>& out) {
  out.clear();
  out.reserve(kLiveLinkMaxPacketBytes);
  out.push_back(kLiveLinkPacketVersion);
  put_string(out, deviceId);
  put_string(out, subject);
  put_i32(out, t.frame);
  put_f32(out, t.subFrame);
  put_i32(out, t.rateNumerator);
  put_i32(out, t.rateDenominator);
  out.push_back(static_cast<std::uint8_t>(kLiveLinkValueCount));
  for (float v : livelink_values(c)) put_f32(out, v);
}

LiveLinkOutput::LiveLinkOutput(const HostPort& to, double fps, double sendFps,
                               std::string subject, std::string deviceId)
    : udp_(to), rate_(fps), sendFps_(sendFps), subject_(std::move(subject)),
      deviceId_(std::move(deviceId)) {}

bool LiveLinkOutput::send(double time, const FaceChannels& channels) {
  encode_livelink(channels, livelink_frame_time(time, rate_), deviceId_, subject_, packet_);
  return udp_.send(packet_.data(), packet_.size());
}

}  // namespace vagus::outputs
