// The sidecar: a JSON file beside every rendered still, sequence or video listing every
// parameter that made the frame, so a stimulus can be reproduced and reported.
//
//   nlohmann::json j = vagus::make_sidecar(state, info);
//   vagus::write_sidecar("still.json", j, &error);
//
// Format (docs/RENDERING.md): {"format": "vagus-sidecar", "formatVersion": 1,
//   "software": {"name", "version"}, "renderer": {"backend", "device", "glVersion",
//   "samples"}, "image": {"width", "height", "file", "frameRate", "frames"},
//   "character": {"name", "identity": [..]}, "time", "seed", "source",
//   "actionUnits": [{"au", "side", "intensity"}], "autonomic": {"sympathetic",
//   "parasympathetic"}, "effectors": {skinTone, pupil, scleraRedness, sweat, tearLine},
//   "pupilDiameterMm", "luminance", "gaze": {"target", "leftEye", "rightEye"},
//   "head": {"yaw", "pitch", "roll"}, "camera": {...}, "light": {...}, "skin": {...}}
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "vagus/face_state.h"
#include "vagus/renderer.h"

namespace vagus {

inline constexpr int kSidecarFormatVersion = 1;

struct SidecarInfo {
  RendererInfo renderer;
  int width = 0, height = 0;
  std::string imageFile;      // the still, first frame pattern or video it describes
  double frameRate = 0.0;     // 0 for a still
  std::uint64_t frames = 1;
  std::string source;         // the BML file (or other input) rendered
  std::string characterSource;  // where the character was loaded from (Character::source)
  Camera camera;
  std::string view;           // camera preset name, or "custom"
  LightRig light;             // as given (zeros mean the documented defaults)
  SkinDesc skin;
  HairDesc hair;
};

// Action Units: every AU whose left or right intensity is non-zero, "both" when the sides
// agree, else one entry per non-zero side. Angles in radians (as in FaceState).
nlohmann::json make_sidecar(const FaceState& state, const SidecarInfo& info);
bool write_sidecar(const std::filesystem::path& file, const nlohmann::json& sidecar,
                   std::string* error);
// The sidecar's text as write_sidecar() writes it. Never throws on text from a client (a
// still's path): malformed UTF-8 is replaced by U+FFFD.
std::string sidecar_text(const nlohmann::json& sidecar);

}  // namespace vagus
