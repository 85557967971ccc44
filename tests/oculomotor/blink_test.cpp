// Blinks: rate over long runs, shape, gaze-evoked blinks, lid AUs, lid-eye coupling, run-time
// rate changes, independence from the tick rate.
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
using test::kDeg;
using test::quiet_options;

OculomotorOptions blinking(float rate, std::uint64_t seed = 1) {
  OculomotorOptions o = quiet_options();
  o.blinkRatePerMinute = rate;
  o.seed = seed;
  return o;
}

// Counts closures seen in the output lids (rising through 0.9 from below 0.5), at 60 fps.
struct LidCount {
  int closures = 0;
  float minPeak = 1.0f;  // the least closure reached by any blink
  std::uint64_t blinkCount = 0;
};
LidCount count_closures(Oculomotor& eyes, double seconds, double dt = 1.0 / 60.0) {
  ChannelTargets targets;
  FaceState state;
  LidCount c;
  bool closed = false;
  float peak = 0.0f;
  for (double t = 0.0; t < seconds; t += dt) {
    eyes.step(t, targets, state);
    const float lid = std::min(state.leftEye.lidClosure, state.rightEye.lidClosure);
    if (!closed && lid > 0.9f) closed = true, ++c.closures, peak = lid;
    if (closed) peak = std::max(peak, lid);
    if (closed && lid < 0.5f) closed = false, c.minPeak = std::min(c.minPeak, peak);
  }
  c.blinkCount = state.blinkCount;
  return c;
}

TEST(Blink, CountOverTenMinutesMatchesTheRate) {
  for (const float rate : {kBlinkRateRest, kBlinkRateConversation}) {
    for (const std::uint64_t seed : {1u, 2u, 3u}) {
      Oculomotor eyes(blinking(rate, seed));
      const LidCount c = count_closures(eyes, 600.0);
      const double expected = rate * 10.0;
      EXPECT_NEAR(c.closures, expected, 0.15 * expected) << rate << " seed " << seed;
      EXPECT_EQ(static_cast<std::uint64_t>(c.closures), c.blinkCount);
      EXPECT_EQ(eyes.blink_count(), c.blinkCount);
      EXPECT_GE(c.minPeak, 0.97f) << "every blink shows as a (nearly) closed lid at 60 fps";
    }
  }
}

TEST(Blink, ClosingIsFasterThanOpening) {
  Oculomotor eyes(blinking(kMaxBlinkRatePerMinute));
  ChannelTargets targets;
  FaceState state;
  std::vector<double> t10up, t90up, t90down, t10down;
  float prev = 0.0f, peak = 0.0f;
  for (double t = 0.0; t < 5.0; t += 0.0002) {
    eyes.step(t, targets, state);
    const float lid = state.leftEye.lidClosure;
    peak = std::max(peak, lid);
    if (prev < 0.1f && lid >= 0.1f) t10up.push_back(t);
    if (prev < 0.9f && lid >= 0.9f) t90up.push_back(t);
    if (prev > 0.9f && lid <= 0.9f) t90down.push_back(t);
    if (prev > 0.1f && lid <= 0.1f) t10down.push_back(t);
    prev = lid;
  }
  ASSERT_GE(t10down.size(), 3u);
  EXPECT_FLOAT_EQ(peak, 1.0f);
  for (std::size_t i = 0; i < t10down.size(); ++i) {
    const double closing = t90up[i] - t10up[i], opening = t10down[i] - t90down[i];
    EXPECT_GT(opening, 1.3 * closing);
    EXPECT_LT(opening, 2.0 * closing);
    EXPECT_NEAR(closing / 0.59, 0.10, 0.01) << "10-90 % of a 100 ms half-cosine closing";
    EXPECT_NEAR(t10down[i] - t10up[i], 0.295 - 0.0205 - 0.0297, 0.005) << "whole blink";
  }
}

TEST(Blink, LargeGazeShiftsComeWithABlink) {
  for (const double amplitude : {40.0, 5.0}) {
    OculomotorOptions o = blinking(0.0f);  // no spontaneous blinks: only evoked ones
    o.gazeEvokedBlinkProbability = 0.97f;
    Oculomotor eyes(o);
    std::vector<OculomotorEvent> saccades, blinks;
    eyes.set_event_listener([&](const OculomotorEvent& e) {
      (e.kind == OculomotorEventKind::Blink ? blinks : saccades).push_back(e);
    });
    ChannelTargets targets;
    FaceState state;
    const int shifts = 300;
    int closedNearShift = 0;
    for (int k = 0; k < shifts; ++k) {
      const double start = 1.0 * k + 0.5;
      targets.gaze = gaze_at(at_angle((k % 2 ? 0.5 : -0.5) * amplitude, 0, 3), start);
      float maxLid = 0.0f;
      for (double t = start; t < start + 1.0; t += 1.0 / 60.0) {
        eyes.step(t, targets, state);
        if (t < start + 0.6) maxLid = std::max(maxLid, state.leftEye.lidClosure);
      }
      if (maxLid > 0.95f) ++closedNearShift;
    }
    const double share = static_cast<double>(blinks.size()) / shifts;
    if (amplitude > 33.0) {
      EXPECT_NEAR(share, 0.97, 0.03);
      EXPECT_EQ(static_cast<std::size_t>(closedNearShift), blinks.size());
      for (const auto& b : blinks) EXPECT_TRUE(b.gazeEvoked);
      // Each blink begins with its saccade.
      for (const auto& b : blinks) {
        const auto s = std::find_if(saccades.begin(), saccades.end(),
                                    [&](const OculomotorEvent& e) { return std::fabs(e.start - b.start) < 1e-9; });
        EXPECT_NE(s, saccades.end());
      }
    } else {
      EXPECT_EQ(blinks.size(), 0u);
    }
    EXPECT_EQ(saccades.size(), static_cast<std::size_t>(shifts));
  }
  EXPECT_FLOAT_EQ(gaze_evoked_blink_probability(40.0f), 0.97f);
  EXPECT_FLOAT_EQ(gaze_evoked_blink_probability(10.0f), 0.0f);
  EXPECT_GT(gaze_evoked_blink_probability(25.0f), 0.0f);
}

TEST(Blink, LidAusMergeWithTheGenerator) {
  Oculomotor eyes(blinking(0.0f));
  ChannelTargets targets;
  FaceState state;
  state.actionUnits.set(45, Side::Left, 1.0f);
  eyes.step(0.0, targets, state);
  EXPECT_FLOAT_EQ(state.leftEye.lidClosure, 1.0f);
  EXPECT_FLOAT_EQ(state.rightEye.lidClosure, 0.0f);
  EXPECT_EQ(state.blinkCount, 1u) << "an AU45 closure counts as a blink";
  state.actionUnits.set(45, Side::Left, 0.0f);
  state.actionUnits.set(43, Side::Both, 0.5f);
  eyes.step(0.1, targets, state);
  EXPECT_FLOAT_EQ(state.leftEye.lidClosure, 0.5f);
  EXPECT_FLOAT_EQ(state.rightEye.lidClosure, 0.5f);
  state.actionUnits.set(43, Side::Both, 0.0f);
  state.actionUnits.set(46, Side::Right, 0.8f);
  eyes.step(0.2, targets, state);
  EXPECT_FLOAT_EQ(state.rightEye.lidClosure, 0.8f);
  EXPECT_FLOAT_EQ(state.leftEye.lidClosure, 0.0f);
  // A generator blink beside a half-closed AU43: the larger wins.
  Oculomotor blinker(blinking(kMaxBlinkRatePerMinute));
  FaceState s2;
  s2.actionUnits.set(43, Side::Both, 0.3f);
  float peak = 0.0f, least = 1.0f;
  for (double t = 0.0; t < 3.0; t += 0.001) {
    blinker.step(t, targets, s2);
    peak = std::max(peak, s2.leftEye.lidClosure);
    least = std::min(least, s2.leftEye.lidClosure);
  }
  EXPECT_FLOAT_EQ(peak, 1.0f);
  EXPECT_FLOAT_EQ(least, 0.3f);
}

TEST(Blink, LidsFollowVerticalGaze) {
  const OculomotorOptions o = blinking(0.0f);
  auto lid_at = [&](double pitchDeg) {
    Oculomotor eyes(o);
    ChannelTargets targets;
    targets.gaze = gaze_at(at_angle(0, pitchDeg, 2.0), 0.0);
    FaceState state;
    for (double t = 0.0; t < 1.0; t += 0.01) eyes.step(t, targets, state);
    return state.leftEye.lidClosure;
  };
  EXPECT_FLOAT_EQ(lid_at(15.0), 0.0f);
  EXPECT_NEAR(lid_at(-25.0), o.lidPitchCoupling * 25.0 * kDeg, 0.01);
  EXPECT_GT(lid_at(-30.0), lid_at(-10.0));
}

TEST(Blink, RateChangesAtRunTime) {
  Oculomotor eyes(blinking(kBlinkRateRest));
  eyes.set_blink_rate(0.0f);
  EXPECT_EQ(count_closures(eyes, 120.0).closures, 0);
  // The ChannelTargets setting wins while set.
  ChannelTargets targets;
  targets.blinkRatePerMinute = kBlinkRateConversation;
  FaceState state;
  for (double t = 120.0; t < 720.0; t += 1.0 / 60.0) eyes.step(t, targets, state);
  EXPECT_FLOAT_EQ(eyes.blink_rate(), kBlinkRateConversation);
  EXPECT_NEAR(static_cast<double>(eyes.blink_count()), 260.0, 0.15 * 260.0);
  targets.blinkRatePerMinute = kNoOverride;
  eyes.step(720.1, targets, state);
  EXPECT_FLOAT_EQ(eyes.blink_rate(), 0.0f);
}

TEST(Blink, ScheduleDoesNotDependOnTheTickRate) {
  auto times = [](double dt) {
    OculomotorOptions o;  // with drift and microsaccades: they must not disturb blinks
    Oculomotor eyes(o);
    std::vector<double> t0;
    eyes.set_event_listener([&](const OculomotorEvent& e) {
      if (e.kind == OculomotorEventKind::Blink) t0.push_back(e.start);
    });
    ChannelTargets targets;
    FaceState state;
    for (double t = 0.0; t < 120.0; t += dt) eyes.step(t, targets, state);
    return t0;
  };
  const auto a = times(1.0 / 60.0), b = times(1.0 / 25.0);
  ASSERT_GE(a.size(), 20u);
  const std::size_t n = std::min(a.size(), b.size());
  ASSERT_GE(n + 1, a.size());
  for (std::size_t i = 0; i < n; ++i) EXPECT_DOUBLE_EQ(a[i], b[i]);
}

TEST(Blink, NextEventTimeAnnouncesTheNextOnset) {
  OculomotorOptions o;  // blinks and microsaccades
  Oculomotor eyes(o);
  std::vector<double> onsets;
  eyes.set_event_listener([&](const OculomotorEvent& e) {
    if (e.kind != OculomotorEventKind::Saccade) onsets.push_back(e.start);
  });
  ChannelTargets targets;
  FaceState state;
  eyes.step(0.0, targets, state);
  int checked = 0;
  for (int i = 0; i < 50; ++i) {
    const double next = eyes.next_event_time();
    ASSERT_TRUE(std::isfinite(next));
    const std::size_t before = onsets.size();
    eyes.step(next - 1e-6, targets, state);
    EXPECT_EQ(onsets.size(), before) << "nothing begins before the announced time";
    eyes.step(next, targets, state);
    ASSERT_GT(onsets.size(), before);
    EXPECT_DOUBLE_EQ(onsets[before], next);
    ++checked;
  }
  EXPECT_EQ(checked, 50);
}

}  // namespace
}  // namespace vagus
