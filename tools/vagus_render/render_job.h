// One offline rendering job: BML in, frames (still, PNG sequence or MP4) and a sidecar out.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "vagus/face_state.h"
#include "vagus/renderer.h"

namespace vagus::render_tool {

inline constexpr double kMaxDuration = 600.0;    // seconds of virtual time per job
inline constexpr double kDefaultTail = 0.5;      // seconds rendered after the last event
inline constexpr double kMaxFrameRate = 240.0;

struct AuOverride {
  int au = 0;
  Side side = Side::Both;
  float intensity = 0.0f;
};

struct Job {
  std::string bmlFile;            // empty: no behaviour, the neutral face (plus overrides)
  std::string output;             // .png (still or a %d pattern), .mp4, or .jpg
  double stillTime = -1.0;        // >= 0: one still at this time
  double duration = 0.0;          // 0: until nothing is scheduled, plus kDefaultTail
  double frameRate = 30.0;
  std::uint64_t seed = 1;
  // User clip and expression-bundle directories (vg:animation, vg:emotion), after the built-in.
  std::vector<std::string> clipDirectories, expressionDirectories;
  std::string character;          // empty: the default (ICT-FaceKit, else the built-in head)
  RendererDesc renderer;
  std::vector<AuOverride> actionUnits;                 // applied after the realizer
  std::vector<std::pair<Effector, float>> effectors;   // applied after the realizer
  float zoom = 1.0f;              // > 1 moves the camera closer to its target
  bool haveTarget = false;        // aim the camera at `target` (character space, metres)
  float target[3] = {0.0f, 0.0f, 0.0f};
  bool sidecar = true;
  std::string channels;           // non-empty: the face channels of every frame as CSV (docs/OUTPUTS.md)
  int crf = 18;                   // libx264 constant rate factor for MP4
  bool audio = true;              // MP4: the speech audio as an AAC track (when there is speech)
  bool quiet = false;
};

// Runs the job; returns 0 on success, prints why on failure and returns non-zero.
int run(const Job& job);
// Prints how the AU rig drives the job's character (explain_character): 0, or 2 when the
// character cannot be loaded.
int explain(const Job& job);

// "12=1", "12L=0.5", "R12=0.5" -> AuOverride; false when malformed or out of range.
bool parse_au_override(const std::string& text, AuOverride& out);
// "pupil=0.8" -> Effector::Pupil, 0.8.
bool parse_effector_override(const std::string& text, std::pair<Effector, float>& out);
// "1280x720".
bool parse_size(const std::string& text, int& width, int& height);
// Replaces the first printf-style %d / %0Nd in a pattern with the frame number.
std::string frame_path(const std::string& pattern, std::uint64_t frame);

}  // namespace vagus::render_tool
