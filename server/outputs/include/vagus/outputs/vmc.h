// The VMC protocol (Virtual Motion Capture's OSC over UDP, port 39539): one OSC bundle a frame,
// encoded by liblo, for VSeeFace, Virtual Motion Capture, Warudo and VRM viewers.
// docs/OUTPUTS.md has the messages and the names.
//
//   vagus::outputs::VmcOutput out({"127.0.0.1", 39539}, vagus::outputs::VmcNames::Vrm0, 0.0);
//   out.send(time, mapper.map(state));
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/face_channels.h"
#include "vagus/outputs/face_output_sink.h"
#include "vagus/outputs/udp_sender.h"

namespace vagus::outputs {

inline constexpr std::uint16_t kDefaultVmcPort = 39539;
// A bundle larger than this is not sent (counted as a send error): VMC receivers read one
// datagram into a buffer of about this size, and a frame is about 4 KB.
inline constexpr std::size_t kVmcMaxBundleBytes = 8192;

// Blend shape names: VRM 0.x presets (Blink_L, A, I, U, E, O), VRM 1.0 presets (blinkLeft,
// aa, ih, ou, ee, oh), or ARKit's names alone. Where no preset exists, ARKit's name.
enum class VmcNames { Vrm0, Vrm1, Arkit };
std::optional<VmcNames> parse_vmc_names(std::string_view text);

struct VmcBlend {
  std::string name;
  float value = 0.0f;
};

// Every channel once (the ARKit shapes under their preset name where one exists, the head,
// eye and Vagus channels under their table names), then the VRM vowels.
std::vector<VmcBlend> vmc_blends(const FaceChannels& c, VmcNames names);

// A humanoid bone in Unity's space (left-handed: +X right, +Y up, +Z forward), local to
// its parent, as /VMC/Ext/Bone/Pos sends it.
struct VmcBone {
  const char* name = "";
  std::array<float, 3> position{};
  std::array<float, 4> rotation{0.0f, 0.0f, 0.0f, 1.0f};  // x y z w
};
// Head, Neck, LeftEye, RightEye.
std::array<VmcBone, 4> vmc_bones(const FaceChannels& c);

// The frame's bundle, serialised by liblo: Blend/Val for every blend, Blend/Apply, Bone/Pos,
// OK 1, T time. Empty when liblo fails or the bundle exceeds kVmcMaxBundleBytes.
std::vector<std::uint8_t> encode_vmc_bundle(const std::vector<VmcBlend>& blends,
                                            const std::array<VmcBone, 4>& bones, double time);

class VmcOutput : public FaceOutput {
 public:
  VmcOutput(const HostPort& to, VmcNames names, double sendFps);
  std::string name() const override { return "vmc"; }
  std::string destination() const override { return udp_.destination(); }
  double fps() const override { return sendFps_; }
  bool send(double time, const FaceChannels& channels) override;

 private:
  UdpSender udp_;
  VmcNames names_;
  double sendFps_;
};

}  // namespace vagus::outputs
