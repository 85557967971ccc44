// ChannelTargets: what the timeline asks of the body at time t, before the body's own
// dynamics. The scheduler's evaluate(t) fills it; Physiology and Oculomotor turn it into the
// FaceState (effectors with latency, eyes with saccades, blinks, head motion).
#pragma once

#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "vagus/face_state.h"

namespace vagus {

inline constexpr float kNoOverride = std::numeric_limits<float>::quiet_NaN();

enum class GazeInfluence { Eyes, Head, Neck, Shoulder, Waist, Whole };

struct GazeRequest {
  Vec3f target;               // character space
  std::string targetName;     // for logs and sidecars
  GazeInfluence influence = GazeInfluence::Eyes;
  float offsetAngle = 0.0f;   // degrees
  std::string offsetDirection; // RIGHT, LEFT, UP, DOWN, UPRIGHT, ... (BML 1.0)
  double start = 0.0;         // global time the shift began
  double ready = 0.0;         // global time the motion should have arrived
};

enum class HeadLexeme { Nod, Shake, Tilt };

struct HeadGesture {
  HeadLexeme lexeme = HeadLexeme::Nod;
  float amount = 0.5f;       // 0..1
  int repetition = 1;
  // Global times of the behaviour's sync points.
  double start = 0.0, ready = 0.0, strokeStart = 0.0, stroke = 0.0, strokeEnd = 0.0,
         relax = 0.0, end = 0.0;
};

// Eye angles (radians) and lid closures (0..1) given directly, e.g. by a clip recorded from a
// live performance: the oculomotor system still runs (so the eyes continue from there when
// it ends), and its output is moved toward these values by `weight`. NaN: not given.
struct EyeOverride {
  std::array<float, kEyeChannelCount> value{kNoOverride, kNoOverride, kNoOverride,
                                            kNoOverride, kNoOverride, kNoOverride};
  float weight = 0.0f;            // 0..1
  std::optional<Vec3f> fixation;  // the fixation point that goes with the angles, if known
  bool any() const {
    for (float v : value)
      if (!std::isnan(v)) return true;
    return false;
  }
};

struct ChannelTargets {
  ActionUnits actionUnits;    // AUs from face, faceLexeme, faceFacs, vg:emotion (blended)
  float sympathetic = 0.0f;   // tone targets, 0..100
  float parasympathetic = 0.0f;
  // Effector values set directly (vg:effector / vg:effectorShift); NaN where not set.
  std::array<float, kEffectorCount> effectorOverride{kNoOverride, kNoOverride, kNoOverride,
                                                     kNoOverride, kNoOverride};
  float luminance = 100.0f;   // cd/m2
  float tearFrequency = 0.0f; // tears per second
  Side tearSide = Side::Both;
  std::optional<GazeRequest> gaze;      // the gaze behaviour in force, if any
  std::vector<HeadGesture> headGestures; // head behaviours running at t
  HeadPose headDirection;     // persistent head orientation (headDirectionShift)
  // Oculomotor run-time settings; NaN: keep the Oculomotor's own (OculomotorOptions/setters).
  float blinkRatePerMinute = kNoOverride;  // blinks per minute (17 rest, 26 conversation)
  float fixationPercentage = kNoOverride;  // 0..1 share of time on the gaze target
  float eyeSpeed = kNoOverride;            // saccade velocity factor, 0.25..4
  EyeOverride eyeOverride;                 // direct eye angles and lids (vg:animation)
};

}  // namespace vagus
