// Oculomotor system: gaze (saccades, vergence, fixational drift, microsaccades), blinks and
// head motion (paper, section 3.2.2).
#pragma once

#include <cstdint>
#include <memory>

#include "vagus/channel_targets.h"
#include "vagus/face_state.h"

namespace vagus {

struct OculomotorOptions {
  std::uint64_t seed = 1;
  float blinkRatePerMinute = 17.0f;  // at rest (Bentivoglio 1997)
  float fixationPercentage = 1.0f;   // share of time the eyes stay on the target
  float eyeSpeed = 1.0f;             // scales saccade velocity
  // Eye rotation centres in character space (metres).
  Vec3f leftEyeCentre{0.032f, 0.0f, 0.0f};
  Vec3f rightEyeCentre{-0.032f, 0.0f, 0.0f};
};

class Oculomotor {
 public:
  explicit Oculomotor(OculomotorOptions options = {});
  ~Oculomotor();
  Oculomotor(Oculomotor&&) noexcept;
  Oculomotor& operator=(Oculomotor&&) noexcept;

  // Advances to time t. Reads gaze, head gestures and head direction from `targets` and the
  // lid AUs (43/45/46) from state.actionUnits; writes leftEye, rightEye, gazeTarget and head.
  void step(double t, const ChannelTargets& targets, FaceState& state);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vagus
