// LiveLink Face: the UDP packet Epic's Live Link Face app sends and Unreal's Apple ARKit face
// plugin receives (port 11111), built from the face channels. docs/OUTPUTS.md has the byte
// layout and its sources.
//
//   vagus::outputs::LiveLinkOutput out({"127.0.0.1", 11111}, 60.0, "Vagus", "vagusd");
//   out.send(time, mapper.map(state));
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/face_channels.h"
#include "vagus/outputs/face_output_sink.h"
#include "vagus/outputs/udp_sender.h"

namespace vagus::outputs {

inline constexpr std::uint16_t kDefaultLiveLinkPort = 11111;
// Unreal's BLEND_SHAPE_PACKET_VER: 6 since the frame time became an FQualifiedFrameTime.
inline constexpr std::uint8_t kLiveLinkPacketVersion = 6;
// The 52 shapes, head yaw/pitch/roll, left eye yaw/pitch/roll, right eye yaw/pitch/roll.
inline constexpr int kLiveLinkValueCount = 61;
// Unreal's receive buffer holds 256 characters for each string; the names stay well inside.
inline constexpr std::size_t kLiveLinkMaxNameBytes = 64;
// 1 + 4 + 64 + 4 + 64 + 16 + 1 + 61 * 4
inline constexpr std::size_t kLiveLinkMaxPacketBytes =
    1 + 2 * (4 + kLiveLinkMaxNameBytes) + 16 + 1 + 4 * kLiveLinkValueCount;

// Unreal's FQualifiedFrameTime: frame number and sub-frame at the rate num/den.
struct LiveLinkFrameTime {
  std::int32_t frame = 0;
  float subFrame = 0.0f;
  std::int32_t rateNumerator = 60, rateDenominator = 1;
};

// `time` in seconds at `fps` (a fraction like 29.97 becomes 2997/100).
LiveLinkFrameTime livelink_frame_time(double time, double fps);

// The 61 values in packet order (eye roll 0: the oculomotor system has none).
std::array<float, kLiveLinkValueCount> livelink_values(const FaceChannels& c);

// The packet; names longer than kLiveLinkMaxNameBytes are cut there. `out` is reused.
void encode_livelink(const FaceChannels& c, const LiveLinkFrameTime& t, std::string_view deviceId,
                     std::string_view subject, std::vector<std::uint8_t>& out);

class LiveLinkOutput : public FaceOutput {
 public:
  // `fps`: packets a second and the rate in their frame times (the tick rate when no
  // --livelink-fps is given); `sendFps` 0: every tick.
  LiveLinkOutput(const HostPort& to, double fps, double sendFps, std::string subject,
                 std::string deviceId);
  std::string name() const override { return "livelink"; }
  std::string destination() const override { return udp_.destination(); }
  double fps() const override { return sendFps_; }
  bool send(double time, const FaceChannels& channels) override;

 private:
  UdpSender udp_;
  double rate_, sendFps_;
  std::string subject_, deviceId_;
  std::vector<std::uint8_t> packet_;
};

}  // namespace vagus::outputs
