// Face channels: every realized FaceState as named values another engine can take (Unreal's
// LiveLink, Unity, VRM, Blender, an analysis script). docs/OUTPUTS.md is the table, with its
// version (kFaceChannelTableVersion).
//
//   vagus::FaceChannelMapper mapper;               // reads renderer/data/au_mapping_arkit.json
//   vagus::FaceChannels c = mapper.map(state);     // the 52 ARKit shapes, head, eyes, Vagus
//   std::vector<float> row = face_channel_values(c);  // in face_channel_names() order
//
// The ARKit shapes come from the AUs through the ARKit AU mapping (the one the renderer uses for
// ARKit-named characters), with the eyelids from the oculomotor system (blinks, lid closure,
// eyeLook from gaze). The mapping names sides as `_L`/`_R`; ARKit has one `browInnerUp` and one
// `cheekPuff`, which take the larger of the two sides, and Vagus's `cheekRaiser_L/R` (AU13)
// folds into `cheekSquintLeft/Right` by the same rule (docs/OUTPUTS.md).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "vagus/face_state.h"
#include "vagus/rig.h"

namespace vagus {

// Bump when a channel is added, removed, renamed or changes meaning or unit.
inline constexpr int kFaceChannelTableVersion = 1;

// ARKit's 52 blendshapes in the order of ARFaceAnchor.BlendShapeLocation as the LiveLink Face
// app sends them.
inline constexpr int kArkitShapeCount = 52;
extern const std::array<const char*, kArkitShapeCount> kArkitShapeNames;

struct FaceChannels {
  std::array<float, kArkitShapeCount> arkit{};  // 0..1
  HeadPose head;                                // radians, FaceState head plus AU51-58
  float leftEyeYaw = 0.0f, leftEyePitch = 0.0f;    // radians, plus AU61-64
  float rightEyeYaw = 0.0f, rightEyePitch = 0.0f;
  // The Vagus channels ARKit lacks.
  float skinTone = 0.5f;        // effector: 0 pale, 0.5 neutral, 1 flushed
  float pupil = 0.0f;           // effector 0..1
  float pupilDiameterMm = 4.0f; // its physical diameter
  float scleraRedness = 0.0f;   // 0..1
  float sweat = 0.0f;           // 0..1
  float tearLine = 0.0f;        // 0..1, the lacrimal fluid's reflectivity
  float sympathetic = 0.0f;     // tones, 0..100
  float parasympathetic = 0.0f;
};

class FaceChannelMapper {
 public:
  // With the built-in ARKit mapping; `mapping` replaces it (an ARKit-named one).
  FaceChannelMapper();
  explicit FaceChannelMapper(AuMapping mapping);

  FaceChannels map(const FaceState& state) const;
  // false when the built-in mapping could not be read (every shape then stays 0); `error` says why.
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }

 private:
  void build(AuMapping mapping);

  Character standIn_;  // one empty target per mapping name: what the rig drives, by name
  Rig rig_;
  // Per ARKit shape, the stand-in targets folded into it (by max).
  std::array<std::vector<int>, kArkitShapeCount> sources_;
  bool ok_ = false;
  std::string error_;
};

// Column names: the 52 ARKit shapes, headYaw/headPitch/headRoll, leftEyeYaw/leftEyePitch,
// rightEyeYaw/rightEyePitch, then the Vagus channels (vagusSkinTone ... vagusParasympathetic).
const std::vector<std::string>& face_channel_names();
std::vector<float> face_channel_values(const FaceChannels& channels);

}  // namespace vagus
