#include "vagus/outputs/vmc.h"

#include <lo/lo.h>

#include <algorithm>
#include <cmath>
#include <memory>

namespace vagus::outputs {
namespace {

int arkit_index(std::string_view name) {
  for (int i = 0; i < kArkitShapeCount; ++i)
    if (name == kArkitShapeNames[static_cast<std::size_t>(i)]) return i;
  return -1;
}

float shape(const FaceChannels& c, std::string_view name) {
  const int i = arkit_index(name);
  return i < 0 ? 0.0f : c.arkit[static_cast<std::size_t>(i)];
}

using Quat = std::array<float, 4>;  // x y z w

Quat multiply(const Quat& a, const Quat& b) {
  return {a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
          a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
          a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
          a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2]};
}

Quat axis(int which, float radians) {
  Quat q{0.0f, 0.0f, 0.0f, std::cos(radians / 2)};
  q[static_cast<std::size_t>(which)] = std::sin(radians / 2);
  return q;
}

float finite(float v) { return std::isfinite(v) ? v : 0.0f; }

// Character space is right-handed with +X the character's left; Unity's +X is its right. So
// a turn to the character's left is a negative Unity yaw, looking up a negative Unity pitch,
// and a roll of the crown toward the left shoulder a positive Unity roll. Unity composes
// Euler angles as Z, then X, then Y.
Quat unity_rotation(float yaw, float pitch, float roll) {
  return multiply(axis(1, -finite(yaw)), multiply(axis(0, -finite(pitch)), axis(2, finite(roll))));
}

struct LoBundleDeleter {
  void operator()(void* b) const { lo_bundle_free_recursive(b); }
};

}  // namespace

std::optional<VmcNames> parse_vmc_names(std::string_view text) {
  if (text == "vrm0") return VmcNames::Vrm0;
  if (text == "vrm1") return VmcNames::Vrm1;
  if (text == "arkit") return VmcNames::Arkit;
  return std::nullopt;
}

std::vector<VmcBlend> vmc_blends(const FaceChannels& c, VmcNames names) {
  const auto& all = face_channel_names();
  const std::vector<float> values = face_channel_values(c);
  std::vector<VmcBlend> out;
  out.reserve(all.size() + 5);
  for (std::size_t i = 0; i < all.size(); ++i) {
    std::string name = all[i];
    if (names == VmcNames::Vrm0 && name == "eyeBlinkLeft") name = "Blink_L";
    if (names == VmcNames::Vrm0 && name == "eyeBlinkRight") name = "Blink_R";
    if (names == VmcNames::Vrm1 && name == "eyeBlinkLeft") name = "blinkLeft";
    if (names == VmcNames::Vrm1 && name == "eyeBlinkRight") name = "blinkRight";
    out.push_back({std::move(name), finite(values[i])});
  }
  if (names == VmcNames::Arkit) return out;
  // The vowels from the mouth the visemes made (they reach the face as AUs): open jaw "a",
  // spread lips "i", spread and open "e", funnel "o", pucker "u".
  const float jaw = shape(c, "jawOpen");
  const float spread = (shape(c, "mouthStretchLeft") + shape(c, "mouthStretchRight")) / 2;
  const float vowels[] = {jaw, spread, shape(c, "mouthPucker"), std::min(jaw, spread),
                          shape(c, "mouthFunnel")};
  static constexpr const char* kVrm0[] = {"A", "I", "U", "E", "O"};
  static constexpr const char* kVrm1[] = {"aa", "ih", "ou", "ee", "oh"};
  for (int i = 0; i < 5; ++i)
    out.push_back({names == VmcNames::Vrm0 ? kVrm0[i] : kVrm1[i], vowels[i]});
  return out;
}

std::array<VmcBone, 4> vmc_bones(const FaceChannels& c) {
  // Local positions of an adult's head bones (metres): receivers that drive a humanoid take
  // the rotations; the positions only keep a skeleton that applies them in shape.
  std::array<VmcBone, 4> b;
  b[0] = {"Head", {0.0f, 0.09f, 0.01f}, unity_rotation(c.head.yaw, c.head.pitch, c.head.roll)};
  b[1] = {"Neck", {0.0f, 0.11f, 0.0f}, {0.0f, 0.0f, 0.0f, 1.0f}};
  b[2] = {"LeftEye", {-0.031f, 0.065f, 0.08f}, unity_rotation(c.leftEyeYaw, c.leftEyePitch, 0)};
  b[3] = {"RightEye", {0.031f, 0.065f, 0.08f}, unity_rotation(c.rightEyeYaw, c.rightEyePitch, 0)};
  return b;
}

std::vector<std::uint8_t> encode_vmc_bundle(const std::vector<VmcBlend>& blends,
                                            const std::array<VmcBone, 4>& bones, double time) {
  std::unique_ptr<void, LoBundleDeleter> bundle(lo_bundle_new(LO_TT_IMMEDIATE));
  if (!bundle) return {};
  auto add = [&](const char* path, lo_message m) {
    if (!m) return false;
    if (lo_bundle_add_message(bundle.get(), path, m) != 0) {
      lo_message_free(m);
      return false;
    }
    return true;
  };
  for (const VmcBlend& b : blends) {
    lo_message m = lo_message_new();
    if (m) {
      lo_message_add_string(m, b.name.c_str());
      lo_message_add_float(m, b.value);
    }
    if (!add("/VMC/Ext/Blend/Val", m)) return {};
  }
  if (!add("/VMC/Ext/Blend/Apply", lo_message_new())) return {};
  for (const VmcBone& b : bones) {
    lo_message m = lo_message_new();
    if (m) {
      lo_message_add_string(m, b.name);
      for (float p : b.position) lo_message_add_float(m, p);
      for (float q : b.rotation) lo_message_add_float(m, q);
    }
    if (!add("/VMC/Ext/Bone/Pos", m)) return {};
  }
  lo_message ok = lo_message_new();
  if (ok) lo_message_add_int32(ok, 1);
  if (!add("/VMC/Ext/OK", ok)) return {};
  lo_message t = lo_message_new();
  if (t) lo_message_add_float(t, static_cast<float>(time));
  if (!add("/VMC/Ext/T", t)) return {};

  const std::size_t length = lo_bundle_length(bundle.get());
  if (length == 0 || length > kVmcMaxBundleBytes) return {};
  std::vector<std::uint8_t> out(length);
  std::size_t written = length;
  if (!lo_bundle_serialise(bundle.get(), out.data(), &written) || written != length) return {};
  return out;
}

VmcOutput::VmcOutput(const HostPort& to, VmcNames names, double sendFps)
    : udp_(to), names_(names), sendFps_(sendFps) {}

bool VmcOutput::send(double time, const FaceChannels& channels) {
  const auto bundle = encode_vmc_bundle(vmc_blends(channels, names_), vmc_bones(channels), time);
  return !bundle.empty() && udp_.send(bundle.data(), bundle.size());
}

}  // namespace vagus::outputs
