#include "vagus/face_channels.h"

#include <algorithm>
#include <cmath>
#include <string_view>

namespace vagus {

const std::array<const char*, kArkitShapeCount> kArkitShapeNames = {
    "eyeBlinkLeft",     "eyeLookDownLeft",  "eyeLookInLeft",     "eyeLookOutLeft",
    "eyeLookUpLeft",    "eyeSquintLeft",    "eyeWideLeft",       "eyeBlinkRight",
    "eyeLookDownRight", "eyeLookInRight",   "eyeLookOutRight",   "eyeLookUpRight",
    "eyeSquintRight",   "eyeWideRight",     "jawForward",        "jawLeft",
    "jawRight",         "jawOpen",          "mouthClose",        "mouthFunnel",
    "mouthPucker",      "mouthLeft",        "mouthRight",        "mouthSmileLeft",
    "mouthSmileRight",  "mouthFrownLeft",   "mouthFrownRight",   "mouthDimpleLeft",
    "mouthDimpleRight", "mouthStretchLeft", "mouthStretchRight", "mouthRollLower",
    "mouthRollUpper",   "mouthShrugLower",  "mouthShrugUpper",   "mouthPressLeft",
    "mouthPressRight",  "mouthLowerDownLeft", "mouthLowerDownRight", "mouthUpperUpLeft",
    "mouthUpperUpRight", "browDownLeft",    "browDownRight",     "browInnerUp",
    "browOuterUpLeft",  "browOuterUpRight", "cheekPuff",         "cheekSquintLeft",
    "cheekSquintRight", "noseSneerLeft",    "noseSneerRight",    "tongueOut",
};

namespace {

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() > suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// The mapping's name of an ARKit shape: `eyeBlinkLeft` -> `eyeBlink_L`. jawLeft/Right and
// mouthLeft/Right are single shapes that move toward a side: their names stay.
std::string mapping_name(std::string_view arkit) {
  if (arkit == "jawLeft" || arkit == "jawRight" || arkit == "mouthLeft" || arkit == "mouthRight")
    return std::string(arkit);
  if (ends_with(arkit, "Left")) return std::string(arkit.substr(0, arkit.size() - 4)) + "_L";
  if (ends_with(arkit, "Right")) return std::string(arkit.substr(0, arkit.size() - 5)) + "_R";
  return std::string(arkit);
}

// Mapping names that are not ARKit shapes, and the ARKit shape each folds into.
struct Fold {
  const char* from;
  const char* into;
};
constexpr Fold kFolds[] = {
    {"browInnerUp_L", "browInnerUp"},      {"browInnerUp_R", "browInnerUp"},
    {"cheekPuff_L", "cheekPuff"},          {"cheekPuff_R", "cheekPuff"},
    {"cheekRaiser_L", "cheekSquintLeft"},  {"cheekRaiser_R", "cheekSquintRight"},
};

float unit(float v) { return std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.0f; }

}  // namespace

FaceChannelMapper::FaceChannelMapper() {
  std::string log;
  Character arkitNamed;
  arkitNamed.name = "arkit";
  if (auto m = default_au_mapping(arkitNamed, &log)) {
    build(std::move(*m));
  } else {
    error_ = log;
  }
}

FaceChannelMapper::FaceChannelMapper(AuMapping mapping) { build(std::move(mapping)); }

void FaceChannelMapper::build(AuMapping mapping) {
  standIn_ = Character{};
  standIn_.name = "face-channels";
  auto add = [&](std::string name) {
    MorphTarget t;
    t.name = std::move(name);
    standIn_.expressions.push_back(std::move(t));
    return static_cast<int>(standIn_.expressions.size()) - 1;
  };
  for (std::size_t i = 0; i < kArkitShapeNames.size(); ++i)
    sources_[i] = {add(mapping_name(kArkitShapeNames[i]))};
  for (const Fold& f : kFolds) {
    const int from = add(f.from);
    for (std::size_t i = 0; i < kArkitShapeNames.size(); ++i)
      if (std::string_view(kArkitShapeNames[i]) == f.into) sources_[i].push_back(from);
  }
  rig_ = Rig(standIn_, std::move(mapping));
  ok_ = true;
}

FaceChannels FaceChannelMapper::map(const FaceState& state) const {
  FaceChannels c;
  if (ok_) {
    const RigPose pose = rig_.evaluate(state);
    for (std::size_t i = 0; i < kArkitShapeNames.size(); ++i) {
      float v = 0.0f;
      for (int s : sources_[i]) v = std::max(v, pose.expressionWeights[static_cast<std::size_t>(s)]);
      c.arkit[i] = unit(v);
    }
    c.head = pose.head;
    c.leftEyeYaw = pose.leftEye.yaw;
    c.leftEyePitch = pose.leftEye.pitch;
    c.rightEyeYaw = pose.rightEye.yaw;
    c.rightEyePitch = pose.rightEye.pitch;
  }
  const Effectors& e = state.effectors;
  c.skinTone = unit(e.skinTone);
  c.pupil = unit(e.pupil);
  c.pupilDiameterMm = std::isfinite(state.pupilDiameterMm) ? state.pupilDiameterMm : 0.0f;
  c.scleraRedness = unit(e.scleraRedness);
  c.sweat = unit(e.sweat);
  c.tearLine = unit(e.tearLine);
  c.sympathetic = std::isfinite(state.sympathetic) ? state.sympathetic : 0.0f;
  c.parasympathetic = std::isfinite(state.parasympathetic) ? state.parasympathetic : 0.0f;
  return c;
}

const std::vector<std::string>& face_channel_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n(kArkitShapeNames.begin(), kArkitShapeNames.end());
    for (const char* extra :
         {"headYaw", "headPitch", "headRoll", "leftEyeYaw", "leftEyePitch", "rightEyeYaw",
          "rightEyePitch", "vagusSkinTone", "vagusPupil", "vagusPupilDiameterMm",
          "vagusScleraRedness", "vagusSweat", "vagusTearLine", "vagusSympathetic",
          "vagusParasympathetic"})
      n.emplace_back(extra);
    return n;
  }();
  return names;
}

std::vector<float> face_channel_values(const FaceChannels& c) {
  std::vector<float> v(c.arkit.begin(), c.arkit.end());
  for (float x : {c.head.yaw, c.head.pitch, c.head.roll, c.leftEyeYaw, c.leftEyePitch,
                  c.rightEyeYaw, c.rightEyePitch, c.skinTone, c.pupil, c.pupilDiameterMm,
                  c.scleraRedness, c.sweat, c.tearLine, c.sympathetic, c.parasympathetic})
    v.push_back(x);
  return v;
}

}  // namespace vagus
