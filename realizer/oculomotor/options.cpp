// The oculomotor options made safe to compute with, once, when the system is built.
#include <algorithm>
#include <cmath>

#include "detail.h"
#include "vagus/channel_targets.h"
#include "vagus/limits.h"
#include "vagus/oculomotor.h"

namespace vagus::oculomotor_detail {

// Options made safe to compute with: non-finite values take the defaults, every value is
// brought into its meaningful range (documented in oculomotor.h and docs/OCULOMOTOR.md).
OculomotorOptions sanitised(OculomotorOptions o) {
  const OculomotorOptions d;
  auto fix = [](float& v, float def, float lo, float hi) {
    v = std::isfinite(v) ? std::clamp(v, lo, hi) : def;
  };
  auto fixVec = [](Vec3f& v, const Vec3f& def) {
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) v = def;
  };
  fix(o.blinkRatePerMinute, d.blinkRatePerMinute, 0.0f, kMaxBlinkRatePerMinute);
  fix(o.fixationPercentage, d.fixationPercentage, 0.0f, 1.0f);
  fix(o.eyeSpeed, d.eyeSpeed, 0.25f, 4.0f);
  fixVec(o.leftEyeCentre, d.leftEyeCentre);
  fixVec(o.rightEyeCentre, d.rightEyeCentre);
  fixVec(o.headPivot, d.headPivot);
  fixVec(o.restTarget, d.restTarget);
  fix(o.nearPoint, d.nearPoint, 0.01f, 10.0f);
  fix(o.saccadeLatency, d.saccadeLatency, 0.0f, 2.0f);
  fix(o.saccadeDurationIntercept, d.saccadeDurationIntercept, 0.001f, 1.0f);
  fix(o.saccadeDurationSlope, d.saccadeDurationSlope, 0.0f, 0.1f);
  fix(o.saccadePeakVelocityLimit, d.saccadePeakVelocityLimit, 10.0f, 2000.0f);
  fix(o.ocularMotorRangeYaw, d.ocularMotorRangeYaw, 0.0f, 90.0f);
  fix(o.ocularMotorRangeUp, d.ocularMotorRangeUp, 0.0f, 90.0f);
  fix(o.ocularMotorRangeDown, d.ocularMotorRangeDown, 0.0f, 90.0f);
  fix(o.catchUpSaccadeThreshold, d.catchUpSaccadeThreshold, 0.0f, 180.0f);
  fix(o.microsaccadeRatePerSecond, d.microsaccadeRatePerSecond, 0.0f, 10.0f);
  fix(o.microsaccadeMedianAmplitude, d.microsaccadeMedianAmplitude, 0.01f, 2.0f);
  fix(o.microsaccadeMaxAmplitude, d.microsaccadeMaxAmplitude, 0.06f, 2.0f);
  fix(o.minFixationDuration, d.minFixationDuration, 0.0f, 5.0f);
  fix(o.driftDiffusion, d.driftDiffusion, 0.0f, 1.0f);
  fix(o.maxFixationalOffset, d.maxFixationalOffset, 0.0f, 5.0f);
  fix(o.aversionMeanDuration, d.aversionMeanDuration, 0.05f, 60.0f);
  fix(o.aversionMinAmplitude, d.aversionMinAmplitude, 0.0f, 45.0f);
  fix(o.aversionMaxAmplitude, d.aversionMaxAmplitude, o.aversionMinAmplitude, 45.0f);
  fix(o.blinkCloseDuration, d.blinkCloseDuration, 0.005f, 2.0f);
  fix(o.blinkClosedDuration, d.blinkClosedDuration, 0.0f, 2.0f);
  fix(o.blinkOpenDuration, d.blinkOpenDuration, 0.005f, 2.0f);
  fix(o.blinkMinInterval, d.blinkMinInterval, 0.0f, 60.0f);
  fix(o.gazeEvokedBlinkAmplitude, d.gazeEvokedBlinkAmplitude, 0.0f, 180.0f);
  fix(o.gazeEvokedBlinkProbability, d.gazeEvokedBlinkProbability, 0.0f, 1.0f);
  fix(o.gazeEvokedBlinkOnset, d.gazeEvokedBlinkOnset, 0.0f, o.gazeEvokedBlinkAmplitude);
  fix(o.lidPitchCoupling, d.lidPitchCoupling, 0.0f, 5.0f);
  fix(o.nodAmplitude, d.nodAmplitude, 0.0f, 90.0f);
  fix(o.shakeAmplitude, d.shakeAmplitude, 0.0f, 90.0f);
  fix(o.tiltAmplitude, d.tiltAmplitude, 0.0f, 90.0f);
  fix(o.headMovementDurationIntercept, d.headMovementDurationIntercept, 0.01f, 5.0f);
  fix(o.headMovementDurationSlope, d.headMovementDurationSlope, 0.0f, 0.1f);
  fix(o.headShareHead, d.headShareHead, 0.0f, 1.0f);
  fix(o.headShareNeck, d.headShareNeck, 0.0f, 1.0f);
  fix(o.headShareBody, d.headShareBody, 0.0f, 1.0f);
  fix(o.headRangeYaw, d.headRangeYaw, 0.0f, 180.0f);
  fix(o.headRangePitch, d.headRangePitch, 0.0f, 90.0f);
  fix(o.headRangeRoll, d.headRangeRoll, 0.0f, 90.0f);
  fix(o.headFollowVelocity, d.headFollowVelocity, 0.0f, 1000.0f);
  return o;
}

}  // namespace vagus::oculomotor_detail
