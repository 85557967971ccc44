// Head: gesture strokes at their scheduled times, repetition layout, smoothness, persistent
// direction; determinism of the whole system; bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "oculomotor_test_util.h"
#include "vagus/oculomotor.h"

namespace vagus {
namespace {

using test::at_angle;
using test::gaze_at;
using test::kDeg;
using test::quiet_options;

// A gesture laid out the way head_stroke_times documents: strokeStart = stroke - P/2,
// strokeEnd = stroke + (N - 0.5) P.
HeadGesture gesture(HeadLexeme lexeme, int n, double start, double period, float amount = 1.0f) {
  HeadGesture g;
  g.lexeme = lexeme;
  g.amount = amount;
  g.repetition = n;
  g.start = start;
  g.ready = start;
  g.strokeStart = start + 0.1;
  g.stroke = g.strokeStart + 0.5 * period;
  g.strokeEnd = g.stroke + (n - 0.5) * period;
  g.relax = g.strokeEnd + 0.1;
  g.end = g.relax + 0.2;
  return g;
}

struct Sampled {
  std::vector<double> t, v;  // degrees of the gesture's axis
};

Sampled run(const HeadGesture& g, double dt = 0.0005) {
  Oculomotor eyes(quiet_options());
  ChannelTargets targets;
  targets.headGestures.push_back(g);
  FaceState state;
  Sampled s;
  for (double t = 0.0; t < g.end + 0.5; t += dt) {
    eyes.step(t, targets, state);
    const float a = g.lexeme == HeadLexeme::Nod ? state.head.pitch
                    : g.lexeme == HeadLexeme::Shake ? state.head.yaw
                                                    : state.head.roll;
    s.t.push_back(t);
    s.v.push_back(a / kDeg);
  }
  return s;
}

// Times and values of strict local extremes with |value| > threshold.
std::vector<std::pair<double, double>> extremes(const Sampled& s, double threshold) {
  std::vector<std::pair<double, double>> out;
  for (std::size_t i = 1; i + 1 < s.v.size(); ++i) {
    const double a = s.v[i - 1], b = s.v[i], c = s.v[i + 1];
    if (std::fabs(b) > threshold && ((b > a && b >= c) || (b < a && b <= c))) out.emplace_back(s.t[i], b);
  }
  return out;
}

TEST(Head, NodStrokesAreThePitchMinimaAtTheScheduledTimes) {
  const HeadGesture g = gesture(HeadLexeme::Nod, 3, 1.0, 0.4, 1.0f);
  const auto strokes = head_stroke_times(g);
  ASSERT_EQ(strokes.size(), 3u);
  EXPECT_DOUBLE_EQ(strokes[0], g.stroke);
  EXPECT_NEAR(strokes[1] - strokes[0], 0.4, 1e-9);
  EXPECT_NEAR(strokes[2] + 0.2, g.strokeEnd, 1e-9);
  const Sampled s = run(g);
  const auto ex = extremes(s, 5.0);
  ASSERT_EQ(ex.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(ex[k].first, strokes[k], 0.001) << k;
    EXPECT_NEAR(ex[k].second, -20.0, 0.01) << "amount 1 nods 20 degrees down";
  }
  // Neutral before start and after end, and no jumps.
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    if (s.t[i] <= g.start || s.t[i] >= g.end) {
      EXPECT_NEAR(s.v[i], 0.0, 1e-6) << s.t[i];
    }
    if (i > 0) {
      EXPECT_LT(std::fabs(s.v[i] - s.v[i - 1]), 0.2) << s.t[i];
    }
  }
}

TEST(Head, ShakeAlternatesAndTiltIsHeld) {
  const HeadGesture shake = gesture(HeadLexeme::Shake, 4, 0.5, 0.3, 0.5f);
  const auto strokes = head_stroke_times(shake);
  const auto ex = extremes(run(shake), 2.0);
  ASSERT_EQ(ex.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_NEAR(ex[k].first, strokes[k], 0.001);
    EXPECT_NEAR(ex[k].second, (k % 2 == 0 ? 1.0 : -1.0) * 0.5 * 20.0, 0.01);
  }
  HeadGesture tilt = gesture(HeadLexeme::Tilt, 1, 0.5, 0.8);
  tilt.relax = tilt.strokeEnd + 1.0;
  tilt.end = tilt.relax + 0.3;
  const Sampled s = run(tilt);
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    if (s.t[i] >= tilt.stroke && s.t[i] <= tilt.relax) {
      EXPECT_NEAR(s.v[i], 15.0, 1e-4);
    }
  }
}

TEST(Head, FirstStrokeFollowsTheStrokeSyncPointWhateverTheLayout) {
  HeadGesture g;
  g.lexeme = HeadLexeme::Nod;
  g.amount = 0.5f;
  g.repetition = 2;
  g.start = 0.2, g.ready = 0.3, g.strokeStart = 0.4, g.stroke = 0.9, g.strokeEnd = 1.5;
  g.relax = 1.6, g.end = 2.0;
  const auto strokes = head_stroke_times(g);
  const auto ex = extremes(run(g), 2.0);
  ASSERT_EQ(ex.size(), 2u);
  EXPECT_NEAR(ex[0].first, 0.9, 0.001);
  EXPECT_NEAR(ex[1].first, strokes[1], 0.001);
  EXPECT_NEAR(strokes[1], 0.9 + 0.6 / 1.5, 1e-9);
  EXPECT_NEAR(ex[0].second, -10.0, 0.01);
}

TEST(Head, GesturesAddToDirectionAndTheEyesStayOnTarget) {
  const OculomotorOptions o = quiet_options();
  Oculomotor eyes(o);
  ChannelTargets targets;
  const Vec3f target = at_angle(10, 0, 1.5);
  targets.gaze = gaze_at(target, 0.0);
  targets.headDirection.yaw = static_cast<float>(10 * kDeg);
  targets.headGestures.push_back(gesture(HeadLexeme::Nod, 2, 1.0, 0.4));
  FaceState state;
  double worst = 0;
  for (double t = 0.0; t < 3.0; t += 0.002) {
    eyes.step(t, targets, state);
    if (t > 0.8) worst = std::max(worst, test::gaze_error_deg(state, o, target));
    if (std::fabs(t - targets.headGestures[0].stroke) < 0.001) {
      EXPECT_NEAR(state.head.pitch / kDeg, -20.0, 0.05);
      EXPECT_NEAR(state.head.yaw / kDeg, 10.0, 0.01);
    }
  }
  EXPECT_LT(worst, 0.05) << "vestibulo-ocular reflex during the nod";
}

TEST(Head, DirectionMovesSmoothlyAndPersists) {
  Oculomotor eyes(quiet_options());
  ChannelTargets targets;
  FaceState state;
  double prev = 0.0, maxStep = 0.0;
  for (double t = 0.0; t < 3.0; t += 0.001) {
    if (t >= 0.5) targets.headDirection.yaw = static_cast<float>(-30 * kDeg);
    eyes.step(t, targets, state);
    maxStep = std::max(maxStep, std::fabs(state.head.yaw - prev) / kDeg);
    prev = state.head.yaw;
    if (std::fabs(t - (0.5 + head_movement_duration(30.0f) / 2)) < 0.0005) {
      EXPECT_NEAR(state.head.yaw / kDeg, -15.0, 0.1) << "minimum jerk midpoint";
    }
  }
  EXPECT_NEAR(state.head.yaw / kDeg, -30.0, 1e-4);
  EXPECT_LT(maxStep, 0.2);
}

TEST(Head, RampedDirectionIsFollowedAsItComes) {
  Oculomotor eyes(quiet_options());
  ChannelTargets targets;
  FaceState state;
  for (double t = 0.0; t < 2.0; t += 1.0 / 60.0) {
    const double ramp = std::clamp((t - 0.5) / 1.0, 0.0, 1.0);  // 30 deg over 1 s
    targets.headDirection.yaw = static_cast<float>(30.0 * ramp * kDeg);
    eyes.step(t, targets, state);
    EXPECT_NEAR(state.head.yaw, targets.headDirection.yaw, 1e-6) << t;
  }
}

// Runs a busy scene: gaze shifts of every influence, gestures, blinks, aversion.
std::vector<FaceState> busy(std::uint64_t seed, double dt = 1.0 / 60.0) {
  OculomotorOptions o;
  o.seed = seed;
  o.fixationPercentage = 0.7f;
  Oculomotor eyes(o);
  ChannelTargets targets;
  FaceState state;
  std::vector<FaceState> out;
  for (double t = 0.0; t < 30.0; t += dt) {
    const int k = static_cast<int>(t / 2.0);
    targets.gaze = gaze_at(at_angle((k % 3 - 1) * 30.0, (k % 2) * 10.0, 1.0 + k % 2), 2.0 * k, 0.0,
                           static_cast<GazeInfluence>(k % 3));
    targets.headGestures.clear();
    if (k % 4 == 1) targets.headGestures.push_back(gesture(HeadLexeme::Shake, 3, 2.0 * k, 0.3));
    eyes.step(t, targets, state);
    out.push_back(state);
  }
  return out;
}

bool same(const FaceState& a, const FaceState& b) {
  return a.leftEye.yaw == b.leftEye.yaw && a.leftEye.pitch == b.leftEye.pitch &&
         a.leftEye.lidClosure == b.leftEye.lidClosure && a.rightEye.yaw == b.rightEye.yaw &&
         a.rightEye.pitch == b.rightEye.pitch && a.rightEye.lidClosure == b.rightEye.lidClosure &&
         a.head.yaw == b.head.yaw && a.head.pitch == b.head.pitch && a.head.roll == b.head.roll &&
         a.gazeTarget.x == b.gazeTarget.x && a.gazeTarget.y == b.gazeTarget.y &&
         a.gazeTarget.z == b.gazeTarget.z && a.blinkCount == b.blinkCount;
}

TEST(Oculomotor, SameSeedSameMotionOtherSeedOtherMotion) {
  const auto a = busy(11), b = busy(11), c = busy(12);
  ASSERT_EQ(a.size(), b.size());
  int differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(same(a[i], b[i])) << i;
    if (!same(a[i], c[i])) ++differ;
  }
  EXPECT_GT(differ, static_cast<int>(a.size()) / 2);
  // A moved-from object keeps working.
  Oculomotor x(quiet_options());
  Oculomotor y(std::move(x));
  ChannelTargets targets;
  FaceState s;
  y.step(0.0, targets, s);
  EXPECT_TRUE(std::isfinite(s.leftEye.yaw));
}

TEST(Oculomotor, BadInputGivesFiniteOutput) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const float finf = std::numeric_limits<float>::infinity();
  OculomotorOptions o;
  o.blinkRatePerMinute = -5.0f;
  o.saccadeDurationSlope = nan;
  o.ocularMotorRangeYaw = -10.0f;
  o.blinkCloseDuration = 0.0f;
  o.blinkOpenDuration = 0.0f;
  Oculomotor eyes(o);
  ChannelTargets targets;
  targets.blinkRatePerMinute = 1e9f;
  targets.eyeSpeed = -3.0f;
  targets.fixationPercentage = nan;
  FaceState state;
  HeadGesture g;
  g.repetition = 1000000;
  g.amount = nan;
  g.start = 1.0, g.ready = 0.5, g.strokeStart = nan, g.stroke = inf, g.strokeEnd = -inf;
  g.relax = 0.0, g.end = 3.0;
  targets.headGestures.push_back(g);
  targets.headDirection = {nan, 1e9f, -finf};
  GazeRequest req = gaze_at({nan, finf, 0.0f}, nan, -inf, GazeInfluence::Whole);
  req.offsetAngle = finf;
  req.offsetDirection = "SIDEWAYS";
  for (double t = 0.0; t < 5.0; t += 0.01) {
    if (t > 1.0) targets.gaze = req;
    if (t > 2.0) targets.gaze = gaze_at({0, 0, 0}, t, t - 1.0);  // target at the eyes
    eyes.step(t > 4.0 ? nan : t, targets, state);
    for (float v : {state.leftEye.yaw, state.leftEye.pitch, state.leftEye.lidClosure,
                    state.rightEye.yaw, state.head.yaw, state.head.pitch, state.head.roll,
                    state.gazeTarget.x, state.gazeTarget.y, state.gazeTarget.z})
      ASSERT_TRUE(std::isfinite(v)) << t;
    ASSERT_GE(state.leftEye.lidClosure, 0.0f);
    ASSERT_LE(state.leftEye.lidClosure, 1.0f);
  }
  EXPECT_EQ(head_stroke_times(g).size(), static_cast<std::size_t>(kMaxHeadRepetitions));
  eyes.step(1.0, targets, state);  // time going backwards is held at the last time
  EXPECT_TRUE(std::isfinite(state.head.yaw));
}

}  // namespace
}  // namespace vagus
