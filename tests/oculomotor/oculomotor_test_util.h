// Helpers shared by the oculomotor tests: quiet options, target placement and the world-space
// geometry of the eyes (an independent re-derivation of the conventions in oculomotor.h).
#pragma once

#include <cmath>
#include <numbers>

#include "vagus/oculomotor.h"

namespace vagus::test {

inline constexpr double kDeg = std::numbers::pi / 180.0;

// No blinks, no drift, no microsaccades, no aversion: only the commanded motion.
inline OculomotorOptions quiet_options() {
  OculomotorOptions o;
  o.blinkRatePerMinute = 0.0f;
  o.microsaccadeRatePerSecond = 0.0f;
  o.driftDiffusion = 0.0f;
  o.gazeEvokedBlinkProbability = 0.0f;
  o.fixationPercentage = 1.0f;
  return o;
}

// A point at (yaw, pitch) degrees and `dist` metres from the midpoint of the eyes.
inline Vec3f at_angle(double yawDeg, double pitchDeg, double dist) {
  const double y = yawDeg * kDeg, p = pitchDeg * kDeg;
  return {static_cast<float>(dist * std::sin(y) * std::cos(p)),
          static_cast<float>(dist * std::sin(p)),
          static_cast<float>(dist * std::cos(y) * std::cos(p))};
}

struct V3 {
  double x, y, z;
};

// Head rotation R = Ry(yaw) Rx(-pitch) Rz(-roll) applied to v.
inline V3 rotate(const HeadPose& h, V3 v) {
  const double b = -h.roll, a = -h.pitch, c = h.yaw;
  V3 r{v.x * std::cos(b) - v.y * std::sin(b), v.x * std::sin(b) + v.y * std::cos(b), v.z};
  r = {r.x, r.y * std::cos(a) - r.z * std::sin(a), r.y * std::sin(a) + r.z * std::cos(a)};
  return {r.x * std::cos(c) + r.z * std::sin(c), r.y, -r.x * std::sin(c) + r.z * std::cos(c)};
}

// Angle (degrees) between where an eye points in character space and the direction from
// its (head-moved) centre to `target`.
inline double eye_error_deg(const EyeState& eye, const Vec3f& centre, const HeadPose& head,
                            const Vec3f& pivot, const Vec3f& target) {
  const double yaw = eye.yaw, pitch = eye.pitch;  // trigonometry in double precision
  const V3 local{std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch)};
  const V3 dir = rotate(head, local);
  const V3 c = rotate(head, {centre.x - pivot.x, centre.y - pivot.y, centre.z - pivot.z});
  const V3 cw{c.x + pivot.x, c.y + pivot.y, c.z + pivot.z};
  V3 to{target.x - cw.x, target.y - cw.y, target.z - cw.z};
  // atan2(|a x b|, a.b): accurate for small angles, where acos is not.
  const V3 cr{dir.y * to.z - dir.z * to.y, dir.z * to.x - dir.x * to.z, dir.x * to.y - dir.y * to.x};
  const double dot = dir.x * to.x + dir.y * to.y + dir.z * to.z;
  return std::atan2(std::sqrt(cr.x * cr.x + cr.y * cr.y + cr.z * cr.z), dot) / kDeg;
}

inline double gaze_error_deg(const FaceState& s, const OculomotorOptions& o, const Vec3f& target) {
  return std::fmax(eye_error_deg(s.leftEye, o.leftEyeCentre, s.head, o.headPivot, target),
                   eye_error_deg(s.rightEye, o.rightEyeCentre, s.head, o.headPivot, target));
}

inline GazeRequest gaze_at(const Vec3f& target, double start, double ready = 0.0,
                           GazeInfluence influence = GazeInfluence::Eyes) {
  GazeRequest g;
  g.target = target;
  g.targetName = "test";
  g.influence = influence;
  g.start = start;
  g.ready = ready;
  return g;
}

}  // namespace vagus::test
