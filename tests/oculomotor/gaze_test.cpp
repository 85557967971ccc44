// Gaze: main sequence, latency, arrival by `ready`, vergence, head-frame aiming, eye-head
// coordination with the vestibulo-ocular reflex, fixational eye movements, fixation share.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "oculomotor_test_util.h"
#include "vagus/oculomotor.h"

namespace vagus {
namespace {

using test::at_angle;
using test::gaze_at;
using test::gaze_error_deg;
using test::kDeg;
using test::quiet_options;

struct Trace {
  std::vector<double> t, yaw;  // mean of both eyes' yaw, degrees
};

// One eyes-only shift from straight ahead to `amplitude` degrees right of it, far away, at
// t = 0.1 s with no `ready` (the saccade follows the latency), sampled every `dt`.
Trace record_shift(double amplitude, OculomotorOptions o, double dt = 0.00025) {
  o.restTarget = at_angle(0.0, 0.0, 100.0);  // no vergence change: a purely conjugate shift
  Oculomotor eyes(o);
  ChannelTargets targets;
  FaceState state;
  Trace tr;
  for (double t = 0.0; t < 0.8; t += dt) {
    if (t >= 0.1) targets.gaze = gaze_at(at_angle(amplitude, 0.0, 100.0), 0.1);
    eyes.step(t, targets, state);
    tr.t.push_back(t);
    tr.yaw.push_back(0.5 * (state.leftEye.yaw + state.rightEye.yaw) / kDeg);
  }
  return tr;
}

struct Measured {
  double onset, duration, peakVelocity;
};

Measured measure(const Trace& tr) {
  const double y0 = tr.yaw.front(), y1 = tr.yaw.back();
  const double a = std::fabs(y1 - y0), eps = 0.002 * a;
  Measured m{-1, -1, 0};
  std::size_t i = 0;
  while (i < tr.t.size() && std::fabs(tr.yaw[i] - y0) <= eps) ++i;
  m.onset = tr.t[i];
  std::size_t j = i;
  while (j < tr.t.size() && std::fabs(tr.yaw[j] - y1) > eps) ++j;
  m.duration = tr.t[j] - m.onset;
  for (std::size_t k = 1; k < tr.t.size(); ++k)
    m.peakVelocity = std::max(m.peakVelocity, std::fabs(tr.yaw[k] - tr.yaw[k - 1]) /
                                                  (tr.t[k] - tr.t[k - 1]));
  return m;
}

TEST(Saccade, DurationsFollowTheMainSequence) {
  const std::vector<double> amps{2, 5, 10, 15, 20, 30, 40};
  std::vector<double> durs;
  for (double a : amps) {
    const Measured m = measure(record_shift(a, quiet_options()));
    durs.push_back(m.duration);
    // Latency 180-200 ms after the target appeared at 0.1 s.
    EXPECT_GE(m.onset - 0.1, 0.179) << a;
    EXPECT_LE(m.onset - 0.1, 0.201) << a;
  }
  // Least-squares line D = D0 + d A.
  const double n = static_cast<double>(amps.size());
  double sa = 0, sd = 0, saa = 0, sad = 0;
  for (std::size_t i = 0; i < amps.size(); ++i) {
    sa += amps[i], sd += durs[i], saa += amps[i] * amps[i], sad += amps[i] * durs[i];
  }
  const double slope = (n * sad - sa * sd) / (n * saa - sa * sa);
  const double intercept = (sd - slope * sa) / n;
  EXPECT_NEAR(slope * 1000.0, 2.4, 0.3) << "ms per degree";
  EXPECT_NEAR(intercept * 1000.0, 25.0, 5.0) << "ms";
  EXPECT_NEAR(saccade_duration(10.0f), 0.049, 1e-6);
}

TEST(Saccade, PeakVelocitySaturates) {
  auto peak = [](double a) { return measure(record_shift(a, quiet_options(), 0.0001)).peakVelocity; };
  const double v10 = peak(10), v20 = peak(20), v30 = peak(30), v40 = peak(40), v60 = peak(60);
  EXPECT_LT(v10, v20);
  EXPECT_LT(v20, v30);
  EXPECT_LT(v30, v40);
  EXPECT_LT(v40 - v30, v20 - v10);  // saturating
  EXPECT_GE(v40, 400.0);
  EXPECT_LE(v60, 505.0);
  EXPECT_NEAR(v20, saccade_peak_velocity(20.0f), 0.02 * v20);
}

TEST(Saccade, VelocityProfileIsSmoothAndSinglePeaked) {
  const Trace tr = record_shift(20.0, quiet_options(), 0.0001);
  std::vector<double> v;
  for (std::size_t k = 1; k < tr.t.size(); ++k) v.push_back((tr.yaw[k] - tr.yaw[k - 1]) / 0.0001);
  const auto peakIt = std::max_element(v.begin(), v.end(),
                                       [](double a, double b) { return std::fabs(a) < std::fabs(b); });
  const double sign = *peakIt > 0 ? 1.0 : -1.0;
  // Float eye angles make the plateau's velocity jitter by ~0.01 deg/s at 0.1 ms.
  for (auto it = v.begin(); it + 1 <= peakIt; ++it) EXPECT_LE(sign * *it, sign * *(it + 1) + 0.05);
  for (auto it = peakIt; it + 1 != v.end(); ++it) EXPECT_GE(sign * *it + 0.05, sign * *(it + 1));
  // No step in velocity larger than a smooth profile allows at 0.1 ms (acceleration bound).
  double maxJump = 0;
  for (std::size_t k = 1; k < v.size(); ++k) maxJump = std::max(maxJump, std::fabs(v[k] - v[k - 1]));
  EXPECT_LT(maxJump, 5.0) << "deg/s per 0.1 ms";
}

TEST(Saccade, EyeSpeedScalesVelocity) {
  OculomotorOptions fast = quiet_options();
  fast.eyeSpeed = 2.0f;
  const Measured slow = measure(record_shift(20, quiet_options()));
  const Measured quick = measure(record_shift(20, fast));
  EXPECT_NEAR(quick.duration, 0.5 * slow.duration, 0.002);
  // The same change at run time, through ChannelTargets.
  Oculomotor eyes(quiet_options());
  ChannelTargets targets;
  targets.eyeSpeed = 2.0f;
  FaceState state;
  eyes.step(0.0, targets, state);
  EXPECT_FLOAT_EQ(eyes.eye_speed(), 2.0f);
  eyes.set_eye_speed(0.5f);
  targets.eyeSpeed = kNoOverride;
  eyes.step(0.01, targets, state);
  EXPECT_FLOAT_EQ(eyes.eye_speed(), 0.5f);
}

// Steps an eyes/head shift to `target` with `ready` from the prediction and returns the
// state at `ready`.
TEST(Gaze, ReachesTheTargetByReady) {
  for (const GazeInfluence influence : {GazeInfluence::Eyes, GazeInfluence::Head}) {
    for (const bool noisy : {false, true}) {
      OculomotorOptions o = noisy ? OculomotorOptions{} : quiet_options();
      o.blinkRatePerMinute = 0.0f;
      Oculomotor eyes(o);
      ChannelTargets targets;
      FaceState state;
      const Vec3f target = at_angle(25.0, 10.0, 1.5);
      const float amp = gaze_shift_amplitude(o.restTarget, target, o);
      const double start = 0.5;
      const double ready = start + predict_gaze_shift_duration(amp, influence, o);
      double t = 0.0;
      for (; t < ready - 1e-9; t += 1.0 / 120.0) {
        if (t >= start) targets.gaze = gaze_at(target, start, ready, influence);
        eyes.step(t, targets, state);
      }
      eyes.step(ready, targets, state);
      EXPECT_LT(gaze_error_deg(state, o, target), noisy ? 1.0 : 0.05)
          << "influence " << static_cast<int>(influence) << " noisy " << noisy;
    }
  }
}

TEST(Gaze, PredictionMatchesTheRealisedArrival) {
  const OculomotorOptions o = quiet_options();
  for (double a : {5.0, 20.0, 40.0}) {
    for (const GazeInfluence influence : {GazeInfluence::Eyes, GazeInfluence::Head}) {
      Oculomotor eyes(o);
      ChannelTargets targets;
      FaceState state, last;
      const Vec3f target = at_angle(a, 0.0, 2.0);
      const double start = 0.2;
      double arrived = -1.0, prevHeadYaw = 0.0;
      for (double t = 0.0; t < 2.0; t += 0.0005) {
        if (t >= start) targets.gaze = gaze_at(target, start, 0.0, influence);
        eyes.step(t, targets, state);
        const bool still = std::fabs(state.head.yaw - prevHeadYaw) < 1e-7;
        prevHeadYaw = state.head.yaw;
        if (arrived < 0 && t > start && gaze_error_deg(state, o, target) < 0.01 && still)
          arrived = t;
      }
      const double predicted =
          start + predict_gaze_shift_duration(gaze_shift_amplitude(o.restTarget, target, o),
                                              influence, o);
      EXPECT_NEAR(arrived, predicted, 0.01) << a << " influence " << static_cast<int>(influence);
    }
  }
  EXPECT_NEAR(predict_gaze_shift_duration(10.0f, GazeInfluence::Eyes), 0.19 + 0.025 + 0.024, 1e-6);
  EXPECT_NEAR(predict_gaze_shift_duration(40.0f, GazeInfluence::Head), 0.19 + 0.2 + 0.005 * 24, 1e-6);
}

TEST(Gaze, LateReadyDelaysTheMotionAndEarlyReadyCompressesIt) {
  const OculomotorOptions o = quiet_options();
  const Vec3f target = at_angle(-30.0, 0.0, 2.0);
  for (const double ready : {1.5, 0.55}) {
    Oculomotor eyes(o);
    ChannelTargets targets;
    FaceState state;
    double errorBefore = 0.0;
    for (double t = 0.0; t <= ready + 1e-9; t += 0.001) {
      if (t >= 0.5) targets.gaze = gaze_at(target, 0.5, ready);
      eyes.step(t, targets, state);
      if (std::fabs(t - (ready - 0.12)) < 0.0005) errorBefore = gaze_error_deg(state, o, target);
    }
    EXPECT_LT(gaze_error_deg(state, o, target), 0.05) << ready;
    if (ready > 1.0) {
      EXPECT_GT(errorBefore, 25.0) << "the eyes wait so as to arrive at ready";
    }
  }
}

TEST(Gaze, NearTargetsConvergeMore) {
  const OculomotorOptions o = quiet_options();
  auto vergence = [&](double dist) {
    Oculomotor eyes(o);
    ChannelTargets targets;
    targets.gaze = gaze_at(at_angle(0.0, 0.0, dist), 0.0);
    FaceState state;
    for (double t = 0.0; t < 1.0; t += 0.01) eyes.step(t, targets, state);
    // Left eye (at +x) turns right (negative yaw) toward a near midline target.
    EXPECT_LT(state.leftEye.yaw, 0.0f);
    EXPECT_GT(state.rightEye.yaw, 0.0f);
    return (state.rightEye.yaw - state.leftEye.yaw) / kDeg;
  };
  const double near = vergence(0.3), far = vergence(3.0);
  EXPECT_NEAR(near, 2.0 * std::atan(0.032 / 0.3) / kDeg, 0.05);
  EXPECT_NEAR(far, 2.0 * std::atan(0.032 / 3.0) / kDeg, 0.05);
  EXPECT_GT(near, 5.0 * far);
}

TEST(Gaze, EyesRotateInTheHeadFrame) {
  const OculomotorOptions o = quiet_options();
  Oculomotor eyes(o);
  ChannelTargets targets;
  const Vec3f target = at_angle(0.0, 0.0, 2.0);
  targets.gaze = gaze_at(target, 0.0);
  targets.headDirection = {static_cast<float>(20 * kDeg), static_cast<float>(-10 * kDeg),
                           static_cast<float>(8 * kDeg)};
  FaceState state;
  for (double t = 0.0; t < 2.0; t += 0.01) eyes.step(t, targets, state);
  EXPECT_NEAR(state.head.yaw, targets.headDirection.yaw, 1e-5);
  EXPECT_NEAR(state.head.pitch, targets.headDirection.pitch, 1e-5);
  EXPECT_LT(state.leftEye.yaw, -15.0 * kDeg);  // counter-rotated against the head
  EXPECT_GT(state.leftEye.pitch, 5.0 * kDeg);
  EXPECT_LT(gaze_error_deg(state, o, target), 0.01);
}

TEST(Gaze, HeadTakesItsShareAndTheVorHoldsTheEyesOnTarget) {
  const OculomotorOptions o = quiet_options();
  Oculomotor eyes(o);
  ChannelTargets targets;
  FaceState state;
  const Vec3f target = at_angle(40.0, 0.0, 2.0);
  const double start = 0.3;
  double firstOnTarget = -1.0, worstAfter = 0.0, headAtArrival = 0.0;
  for (double t = 0.0; t < 1.5; t += 0.001) {
    if (t >= start) targets.gaze = gaze_at(target, start, 0.0, GazeInfluence::Head);
    eyes.step(t, targets, state);
    const double err = gaze_error_deg(state, o, target);
    if (firstOnTarget < 0 && t > start && err < 0.05) {
      firstOnTarget = t;
      headAtArrival = state.head.yaw / kDeg;
    }
    if (firstOnTarget > 0) worstAfter = std::max(worstAfter, err);
  }
  ASSERT_GT(firstOnTarget, 0.0);
  // The gaze lands while the head is still turning, and stays there (VOR).
  EXPECT_LT(headAtArrival, 0.8 * 0.6 * 40.0);
  EXPECT_LT(worstAfter, 0.05);
  EXPECT_NEAR(state.head.yaw / kDeg, 0.6 * 40.0, 0.5);
  // The eyes take the rest (less a parallax term: the head turns about the neck, not the eyes).
  EXPECT_NEAR(state.leftEye.yaw / kDeg, 40.0 - 24.0, 2.5);

  // EYES influence: the head does not move.
  Oculomotor eyesOnly(o);
  ChannelTargets t2;
  t2.gaze = gaze_at(target, 0.0, 0.0, GazeInfluence::Eyes);
  FaceState s2;
  for (double t = 0.0; t < 1.5; t += 0.01) eyesOnly.step(t, t2, s2);
  EXPECT_FLOAT_EQ(s2.head.yaw, 0.0f);
  EXPECT_LT(gaze_error_deg(s2, o, target), 0.05);
}

TEST(Gaze, HeadGazeReturnsWhenTheBehaviourEnds) {
  const OculomotorOptions o = quiet_options();
  Oculomotor eyes(o);
  ChannelTargets targets;
  FaceState state;
  for (double t = 0.0; t < 3.0; t += 0.01) {
    if (t < 1.5) targets.gaze = gaze_at(at_angle(30, 0, 2), 0.0, 0.0, GazeInfluence::Neck);
    else targets.gaze.reset();
    eyes.step(t, targets, state);
    if (std::fabs(t - 1.4) < 0.005) {
      EXPECT_NEAR(state.head.yaw / kDeg, 0.75 * 30, 0.5);
    }
  }
  EXPECT_NEAR(state.head.yaw, 0.0f, 1e-4);
  EXPECT_LT(gaze_error_deg(state, o, o.restTarget), 0.05);
}

TEST(Gaze, AnEarlierBehaviourTakingOverAgainMovesWithNormalTiming) {
  // A gazeShift from t = 0 is replaced by a gaze from 1 to 2 s; at 2 s the gazeShift (start
  // and ready long past) is in force again: the eyes go back with latency and main sequence.
  const OculomotorOptions o = quiet_options();
  Oculomotor eyes(o);
  ChannelTargets targets;
  FaceState state;
  const GazeRequest shift = gaze_at(at_angle(-20, 0, 2), 0.0, 0.3);
  const GazeRequest look = gaze_at(at_angle(20, 0, 2), 1.0, 1.35);
  double leftAt = -1.0, backAt = -1.0;
  for (double t = 0.0; t < 3.0; t += 0.001) {
    targets.gaze = (t >= 1.0 && t < 2.0) ? look : shift;
    eyes.step(t, targets, state);
    if (t >= 2.0 && leftAt < 0 && gaze_error_deg(state, o, look.target) > 0.05) leftAt = t;
    if (t >= 2.0 && backAt < 0 && gaze_error_deg(state, o, shift.target) < 0.05) backAt = t;
  }
  EXPECT_NEAR(leftAt - 2.0, o.saccadeLatency, 0.008);  // detection lags the gentle onset
  EXPECT_NEAR(backAt - 2.0, predict_gaze_shift_duration(40.5f, GazeInfluence::Eyes, o), 0.005);
}

TEST(Gaze, OffsetAngleTurnsTheGaze) {
  const OculomotorOptions o = quiet_options();
  Oculomotor eyes(o);
  ChannelTargets targets;
  GazeRequest g = gaze_at(at_angle(0, 0, 10), 0.0);
  g.offsetAngle = 15.0f;
  g.offsetDirection = "right";
  targets.gaze = g;
  FaceState state;
  for (double t = 0.0; t < 1.0; t += 0.01) eyes.step(t, targets, state);
  EXPECT_LT(gaze_error_deg(state, o, at_angle(-15, 0, 10)), 0.05);
}

TEST(Gaze, FollowsAMovingTargetAndCatchesUpAfterAJump) {
  OculomotorOptions o = quiet_options();
  o.restTarget = at_angle(0, 0, 2);
  Oculomotor eyes(o);
  std::uint64_t saccades = 0;
  eyes.set_event_listener([&](const OculomotorEvent& e) {
    if (e.kind == OculomotorEventKind::Saccade) ++saccades;
  });
  ChannelTargets targets;
  FaceState state;
  for (double t = 0.0; t < 4.0; t += 0.01) {
    const double yaw = t < 3.0 ? 2.0 * t : 30.0;  // slow drift of the target, then a jump
    targets.gaze = gaze_at(at_angle(yaw, 0, 2), 0.0);
    eyes.step(t, targets, state);
    if (t > 1.0 && t < 3.0) {
      EXPECT_LT(gaze_error_deg(state, o, at_angle(yaw, 0, 2)), 0.1);
    }
  }
  EXPECT_LT(gaze_error_deg(state, o, at_angle(30, 0, 2)), 0.05);
  EXPECT_EQ(saccades, 1u) << "only the jump needs a saccade (the first target is the rest target)";
}

TEST(Fixation, MicrosaccadeRateAndAmplitudeWithinPublishedRanges) {
  OculomotorOptions o;
  o.blinkRatePerMinute = 0.0f;
  o.driftDiffusion = 0.0f;  // isolate microsaccades in the output
  Oculomotor eyes(o);
  std::vector<OculomotorEvent> micro;
  eyes.set_event_listener([&](const OculomotorEvent& e) {
    if (e.kind == OculomotorEventKind::Microsaccade) micro.push_back(e);
  });
  ChannelTargets targets;
  targets.gaze = gaze_at(at_angle(0, 0, 1), 0.0);
  FaceState state;
  const double duration = 300.0, dt = 0.001;
  double prevYaw = 0, prevPitch = 0;
  int episodes = 0;
  bool moving = false;
  double maxOffset = 0.0;
  for (double t = 0.0; t < duration; t += dt) {
    eyes.step(t, targets, state);
    const double dy = (state.leftEye.yaw - prevYaw) / kDeg, dp = (state.leftEye.pitch - prevPitch) / kDeg;
    prevYaw = state.leftEye.yaw, prevPitch = state.leftEye.pitch;
    const bool now = t > 0.0 && std::hypot(dy, dp) > 1e-5;
    if (now && !moving) ++episodes;
    moving = now;
    if (t > 1.0) maxOffset = std::max(maxOffset, gaze_error_deg(state, o, targets.gaze->target));
  }
  const double rate = static_cast<double>(micro.size()) / duration;
  EXPECT_GE(rate, 1.0);
  EXPECT_LE(rate, 2.0);
  EXPECT_NEAR(static_cast<double>(episodes), static_cast<double>(micro.size()), 2.0)
      << "every microsaccade shows in the eye angles";
  std::vector<double> amps;
  for (std::size_t i = 0; i < micro.size(); ++i) {
    EXPECT_LT(micro[i].amplitude, 1.0f);
    amps.push_back(micro[i].amplitude);
    if (i > 0) {
      EXPECT_GE(micro[i].start - (micro[i - 1].start + micro[i - 1].duration), 0.2 - 1e-9);
    }
  }
  std::nth_element(amps.begin(), amps.begin() + amps.size() / 2, amps.end());
  EXPECT_GT(amps[amps.size() / 2], 0.15);
  EXPECT_LT(amps[amps.size() / 2], 0.6);
  EXPECT_LE(maxOffset, 1.0) << "fixation stays within a degree of the target";
  EXPECT_EQ(eyes.microsaccade_count(), micro.size());
}

TEST(Fixation, DriftMovesTheEyesBetweenMicrosaccades) {
  OculomotorOptions o = quiet_options();
  o.driftDiffusion = 0.005f;
  Oculomotor eyes(o);
  ChannelTargets targets;
  FaceState state;
  double sumSq = 0.0;
  int n = 0;
  for (double t = 0.0; t < 20.0; t += 0.01) {
    eyes.step(t, targets, state);
    const double e = gaze_error_deg(state, o, o.restTarget);
    sumSq += e * e, ++n;
  }
  const double rms = std::sqrt(sumSq / n);
  EXPECT_GT(rms, 0.01);
  EXPECT_LE(rms, 1.0);
}

TEST(Fixation, PercentageSetsTheShareOfTimeOnTarget) {
  for (const float p : {0.6f, 0.9f}) {
    OculomotorOptions o;
    o.blinkRatePerMinute = 0.0f;
    o.fixationPercentage = p;
    Oculomotor eyes(o);
    ChannelTargets targets;
    targets.gaze = gaze_at(at_angle(0, 0, 1.5), 0.0);
    FaceState state;
    int on = 0, total = 0;
    for (double t = 0.0; t < 600.0; t += 0.01) {
      eyes.step(t, targets, state);
      if (t < 1.0) continue;
      ++total;
      if (gaze_error_deg(state, o, targets.gaze->target) < 2.5) ++on;
    }
    EXPECT_NEAR(static_cast<double>(on) / total, p, 0.06) << p;
  }
}

}  // namespace
}  // namespace vagus
