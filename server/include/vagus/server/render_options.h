// What vagusd's live renderer does (server/render/, vagus/server/render_sink.h). Plain values
// only, so that the command line can be parsed without linking the renderer.
#pragma once

#include <string>

namespace vagus::server {

inline constexpr int kDefaultRenderWidth = 640;
inline constexpr int kDefaultRenderHeight = 480;
inline constexpr double kDefaultRenderFps = 30.0;  // frames per wall-clock second
inline constexpr double kMaxRenderFps = 240.0;
inline constexpr const char* kDefaultOutputDir = "out";
// Stills that could not be started yet (the renderer is busy) wait in a queue this long;
// more are answered with a warning at once, so one client cannot queue unbounded work.
inline constexpr int kDefaultMaxPendingStills = 16;
// The live tier's hair: half the still tier's shells (kDefaultHairShells), which costs about
// 6 ms a frame at 640x480 on llvmpipe where the full 16 cost 20 (bench_render BM_FrameHair).
inline constexpr int kDefaultLiveHairShells = 8;

struct LiveRenderOptions {
  bool enabled = true;      // --no-render (or --render-fps 0): no character, no GL
  int width = kDefaultRenderWidth, height = kDefaultRenderHeight;
  double fps = kDefaultRenderFps;
  bool window = false;      // a GLFW window (X11) instead of the offscreen EGL context
  std::string hair = "short";    // --hair: HairStyle by name (none, short)
  int hairShells = kDefaultLiveHairShells;  // --hair-shells
  std::string light = "studio";  // --light: LightPreset by name (studio, even)
  std::string outputDir = kDefaultOutputDir;  // where relative still paths go
  std::string stillOnExit;  // a still of the face as it was when shutdown began
  int maxPendingStills = kDefaultMaxPendingStills;
  // A character pack's camera framing (character.json "camera"): the target (character space,
  // metres) and the distance from it along the preset view's line of sight.
  bool haveCameraTarget = false;
  float cameraTarget[3] = {0.0f, 0.0f, 0.0f};
  float cameraDistance = 0.0f;  // 0: the preset's
};

}  // namespace vagus::server
