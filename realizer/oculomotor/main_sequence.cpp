// Pure timing functions of the oculomotor system: the saccadic main sequence, head movement
// durations, eye-head sharing and the arrival time of a gaze shift.
#include <algorithm>
#include <cmath>

#include "detail.h"
#include "vagus/oculomotor.h"

namespace vagus {

namespace {
float clean_amplitude(float a) { return std::isfinite(a) ? std::fabs(a) : 0.0f; }
float clamp_speed(float s) { return std::isfinite(s) ? std::clamp(s, 0.25f, 4.0f) : 1.0f; }
}  // namespace

double saccade_duration(float amplitudeDeg, const OculomotorOptions& o) {
  const float a = clean_amplitude(amplitudeDeg);
  return (o.saccadeDurationIntercept + o.saccadeDurationSlope * a) / clamp_speed(o.eyeSpeed);
}

// With D linear in A, the mean velocity A/D saturates at 1/d (417 deg/s for d = 2.4 ms/deg).
// A raised-cosine profile would peak at 2A/D; the peak is that value softly limited by
// tanh, so it follows the main sequence for small saccades and saturates toward the limit
// for large ones (Bahill et al. 1975: 400-500 deg/s) while staying above the mean velocity.
float saccade_peak_velocity(float amplitudeDeg, const OculomotorOptions& o) {
  const float a = clean_amplitude(amplitudeDeg);
  if (a <= 0.0f) return 0.0f;
  const double d = saccade_duration(a, o);
  const double limit = std::max(1.0, static_cast<double>(o.saccadePeakVelocityLimit)) *
                       clamp_speed(o.eyeSpeed);
  const double raised = 2.0 * a / d;
  return static_cast<float>(limit * std::tanh(raised / limit));
}

double head_movement_duration(float amplitudeDeg, const OculomotorOptions& o) {
  const float a = clean_amplitude(amplitudeDeg);
  return o.headMovementDurationIntercept + o.headMovementDurationSlope * a;
}

float gaze_head_share(GazeInfluence influence, const OculomotorOptions& o) {
  switch (influence) {
    case GazeInfluence::Eyes: return 0.0f;
    case GazeInfluence::Head: return std::clamp(o.headShareHead, 0.0f, 1.0f);
    case GazeInfluence::Neck: return std::clamp(o.headShareNeck, 0.0f, 1.0f);
    case GazeInfluence::Shoulder:
    case GazeInfluence::Waist:
    case GazeInfluence::Whole: return std::clamp(o.headShareBody, 0.0f, 1.0f);
  }
  return 0.0f;
}

double predict_gaze_shift_duration(float amplitudeDeg, GazeInfluence influence,
                                   const OculomotorOptions& o) {
  const float a = clean_amplitude(amplitudeDeg);
  double motion = saccade_duration(a, o);
  const float share = gaze_head_share(influence, o);
  if (share > 0.0f) motion = std::max(motion, head_movement_duration(share * a, o));
  return std::max(0.0f, o.saccadeLatency) + motion;
}

namespace {
// Unit direction from `from` to `to`; straight ahead when they coincide.
void direction(const Vec3f& from, const Vec3f& to, double out[3]) {
  double v[3] = {to.x - from.x, to.y - from.y, to.z - from.z};
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(n > 1e-9) || !std::isfinite(n)) {
    out[0] = 0.0, out[1] = 0.0, out[2] = 1.0;
    return;
  }
  for (int i = 0; i < 3; ++i) out[i] = v[i] / n;
}
double angle_deg(const Vec3f& origin, const Vec3f& a, const Vec3f& b) {
  double da[3], db[3];
  direction(origin, a, da);
  direction(origin, b, db);
  const double dot = std::clamp(da[0] * db[0] + da[1] * db[1] + da[2] * db[2], -1.0, 1.0);
  return std::acos(dot) * oculomotor_detail::kDegPerRad;
}
}  // namespace

float gaze_shift_amplitude(const Vec3f& from, const Vec3f& to, const OculomotorOptions& o) {
  const Vec3f& l = o.leftEyeCentre;
  const Vec3f& r = o.rightEyeCentre;
  const Vec3f mid{0.5f * (l.x + r.x), 0.5f * (l.y + r.y), 0.5f * (l.z + r.z)};
  const double a = std::max({angle_deg(mid, from, to), angle_deg(l, from, to),
                             angle_deg(r, from, to)});
  return static_cast<float>(a);
}

float gaze_evoked_blink_probability(float amplitudeDeg, const OculomotorOptions& o) {
  const float a = clean_amplitude(amplitudeDeg);
  const float pMax = std::clamp(o.gazeEvokedBlinkProbability, 0.0f, 1.0f);
  if (a >= o.gazeEvokedBlinkAmplitude) return pMax;
  const float span = o.gazeEvokedBlinkAmplitude - o.gazeEvokedBlinkOnset;
  if (a <= o.gazeEvokedBlinkOnset || span <= 0.0f) return 0.0f;
  return pMax * (a - o.gazeEvokedBlinkOnset) / span;
}

}  // namespace vagus
