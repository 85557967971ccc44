// Effector dynamics: latencies, lags, asymmetric rise and fall, step-size independence.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "vagus/physiology.h"

namespace vagus {
namespace {

TEST(EffectorResponse, PureLatencyThenExponentialApproach) {
  EffectorResponse r({.latency = 0.5, .rise = 0.2, .fall = 0.2, .stages = 1}, 0.0f);
  double t = 0.0;
  for (; t < 1.0; t += 0.01) r.update(t, 0.0f);
  for (; t < 1.49; t += 0.01) EXPECT_FLOAT_EQ(r.update(t, 1.0f), 0.0f) << t;
  // One time constant after the latency: 1 - 1/e.
  for (; t < 1.7 - 1e-9; t += 0.01) r.update(t, 1.0f);
  EXPECT_NEAR(r.update(1.7, 1.0f), 1.0f - std::exp(-1.0f), 0.03f);
  for (; t < 4.0; t += 0.01) r.update(t, 1.0f);
  EXPECT_NEAR(r.value(), 1.0f, 1e-4f);
}

TEST(EffectorResponse, RiseAndFallHaveTheirOwnTimeConstants) {
  EffectorResponse r({.latency = 0.0, .rise = 0.5, .fall = 2.0, .stages = 1}, 0.0f);
  r.update(0.0, 1.0f);
  const float up = r.update(0.5, 1.0f);  // one rise constant
  EXPECT_NEAR(up, 0.632f, 0.01f);
  for (double t = 0.5; t < 10.0; t += 0.05) r.update(t, 1.0f);
  r.update(10.0, 1.0f);
  r.update(10.0, 0.0f);  // the new target is in force from the previous update (t = 10) on
  const float down = r.update(10.5, 0.0f);  // a quarter of the fall constant
  EXPECT_NEAR(down, std::exp(-0.25f), 0.01f);
}

TEST(EffectorResponse, CascadeGivesAGammaShapedDelayedRise) {
  // Hoeks & Levelt: n = 10.1, tmax = 0.93 s as 11 stages of 0.092 s.
  EffectorResponse r({.latency = 0.0, .rise = 0.092, .fall = 0.092, .stages = 11}, 0.0f);
  r.update(0.0, 1.0f);
  float at02 = 0, at10 = 0, at25 = 0;
  for (double t = 0.0; t <= 2.5 + 1e-9; t += 1.0 / 60) {
    const float v = r.update(t, 1.0f);
    if (std::abs(t - 0.2) < 0.009) at02 = v;
    if (std::abs(t - 1.0) < 0.009) at10 = v;
    at25 = v;
  }
  EXPECT_LT(at02, 0.01f);   // hardly anything in the first 200 ms
  EXPECT_GT(at10, 0.4f);    // half way near the kernel's peak time
  EXPECT_LT(at10, 0.7f);
  EXPECT_GT(at25, 0.99f);
}

TEST(EffectorResponse, StepSizeBarelyMatters) {
  const EffectorDynamics d{.latency = 0.3, .rise = 0.4, .fall = 1.0, .stages = 2};
  EffectorResponse fine(d, 0.0f), coarse(d, 0.0f);
  auto target = [](double t) { return t < 1.0 ? 0.0f : (t < 3.0 ? 1.0f : 0.2f); };
  for (double t = 0.0; t <= 5.0 + 1e-9; t += 1.0 / 240) fine.update(t, target(t));
  for (double t = 0.0; t <= 5.0 + 1e-9; t += 1.0 / 20) coarse.update(t, target(t));
  EXPECT_NEAR(fine.value(), coarse.value(), 0.02f);
}

TEST(EffectorResponse, HoldSetsTheValueAndResumesFromIt) {
  EffectorResponse r({.latency = 0.2, .rise = 1.0, .fall = 1.0, .stages = 1}, 0.5f);
  r.update(0.0, 0.5f);
  r.hold(0.1, 0.5f, 0.9f);
  EXPECT_FLOAT_EQ(r.value(), 0.9f);
  const float after = r.update(0.2, 0.5f);
  EXPECT_LT(after, 0.9f);
  EXPECT_GT(after, 0.85f);
}

TEST(EffectorResponse, TimeGoingBackwardsOrNaNIsHarmless) {
  EffectorResponse r({.latency = 0.1, .rise = 0.1, .fall = 0.1, .stages = 3}, 0.0f);
  r.update(1.0, 1.0f);
  r.update(2.0, 1.0f);
  const float v = r.value();
  EXPECT_FLOAT_EQ(r.update(0.5, 1.0f), v);  // no time passes
  EXPECT_TRUE(std::isfinite(r.update(2.5, NAN)));
}

// The default dynamics of Physiology, as documented in docs/PHYSIOLOGY.md.
TEST(PhysiologyDynamics, EachEffectorWaitsForItsLatency) {
  Physiology body;
  FaceState state;
  ChannelTargets rest, aroused;
  aroused.sympathetic = 100.0f;
  double t = 0.0;
  for (; t < 1.0; t += 1.0 / 60) body.step(t, rest, state);
  const double onset = t;
  auto run_to = [&](double end) {
    for (; t < end; t += 1.0 / 60) body.step(t, aroused, state);
  };
  run_to(onset + 0.4);  // skin latency 0.5 s, sweat 2 s
  EXPECT_FLOAT_EQ(state.effectors.skinTone, 0.5f);
  EXPECT_FLOAT_EQ(state.effectors.sweat, 0.0f);
  EXPECT_LT(state.effectors.pupil, 0.52f);  // the gamma response has barely started
  run_to(onset + 1.8);
  EXPECT_LT(state.effectors.skinTone, 0.45f);
  EXPECT_FLOAT_EQ(state.effectors.sweat, 0.0f);
  EXPECT_GT(state.effectors.pupil, 0.9f);
  run_to(onset + 4.0);
  EXPECT_GT(state.effectors.sweat, 0.2f);
  EXPECT_LT(state.effectors.sweat, 0.9f);
  run_to(onset + 12.0);
  EXPECT_GT(state.effectors.sweat, 0.95f);
  EXPECT_LT(state.effectors.skinTone, 0.05f);
}

TEST(PhysiologyDynamics, InstantModeHasNoLatency) {
  Physiology body({.instant = true});
  FaceState state;
  ChannelTargets t;
  body.step(0.0, t, state);
  t.sympathetic = 100.0f;
  body.step(1.0 / 60, t, state);
  EXPECT_FLOAT_EQ(state.effectors.skinTone, 0.0f);
  EXPECT_FLOAT_EQ(state.effectors.sweat, 1.0f);
  EXPECT_FLOAT_EQ(state.effectors.pupil, 1.0f);
}

}  // namespace
}  // namespace vagus
