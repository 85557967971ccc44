// Pupillary light reflex: Moon & Spencer, latency, constriction faster than dilation, and how
// it combines with the autonomic drive.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "vagus/physiology.h"

namespace vagus {
namespace {

TEST(PupillaryLightReflex, MoonSpencerSteadyStateSpansTwoToEightMillimetres) {
  // Asymptotes 7.9 and 1.9 mm.
  EXPECT_NEAR(PupillaryLightReflex::steady_diameter_mm(1e-5f), 7.9f, 0.15f);
  EXPECT_NEAR(PupillaryLightReflex::steady_diameter_mm(1e5f), 1.9f, 0.15f);
  float previous = 10.0f;
  for (float l = 1e-4f; l < 1e5f; l *= 3.0f) {
    const float d = PupillaryLightReflex::steady_diameter_mm(l);
    EXPECT_LT(d, previous);
    EXPECT_GE(d, 1.85f);
    EXPECT_LE(d, 7.95f);
    previous = d;
  }
  // 1 cd/m2 = pi blondels: log10(pi) ~ 0.5, the centre of the tanh.
  EXPECT_NEAR(PupillaryLightReflex::steady_diameter_mm(1.0f), 4.9f, 0.01f);
  EXPECT_TRUE(std::isfinite(PupillaryLightReflex::steady_diameter_mm(0.0f)));
  EXPECT_TRUE(std::isfinite(PupillaryLightReflex::steady_diameter_mm(-3.0f)));
}

TEST(PupillaryLightReflex, PamplonaLatencyNearTwoToThreeHundredMilliseconds) {
  const PupillaryLightReflex plr;
  EXPECT_NEAR(plr.latency_s(100.0f), 0.206f, 0.002f);
  for (float l : {1.0f, 10.0f, 100.0f}) {
    EXPECT_GE(plr.latency_s(l), 0.20f);
    EXPECT_LE(plr.latency_s(l), 0.30f);
  }
  EXPECT_NEAR(plr.latency_s(1000.0f), 0.174f, 0.002f);  // very bright light: shorter
  EXPECT_GT(plr.latency_s(1.0f), plr.latency_s(1000.0f));  // brighter answers sooner
}

// Time after a luminance step at which the diameter first moved by 0.01 mm, and at which it
// covered half of its change.
struct StepTimes {
  double onset = -1, half = -1;
  float start = 0, end = 0;
};
StepTimes step(float from, float to) {
  PupillaryLightReflex plr;
  double t = 0.0;
  for (; t < 20.0; t += 1.0 / 120) plr.update(t, from);
  StepTimes s;
  s.start = plr.diameter_mm();
  s.end = std::clamp(PupillaryLightReflex::steady_diameter_mm(to), 1.85f, 7.89f);
  const double t0 = t;
  for (; t < t0 + 15.0; t += 1.0 / 120) {
    const float d = plr.update(t, to);
    if (s.onset < 0 && std::abs(d - s.start) > 0.01f) s.onset = t - t0;
    if (s.half < 0 && std::abs(d - s.start) >= 0.5f * std::abs(s.end - s.start)) s.half = t - t0;
    EXPECT_GE(d, 1.85f);
    EXPECT_LE(d, 7.89f);
  }
  return s;
}

TEST(PupillaryLightReflex, StepRespondsAfterItsLatency) {
  const StepTimes brighter = step(10.0f, 100.0f);
  EXPECT_GT(brighter.onset, 0.19);
  EXPECT_LT(brighter.onset, 0.30);
  const StepTimes darker = step(1000.0f, 10.0f);
  EXPECT_GT(darker.onset, 0.18);
  EXPECT_LT(darker.onset, 0.35);
}

TEST(PupillaryLightReflex, ConstrictsFasterThanItDilates) {
  const StepTimes constrict = step(1.0f, 1000.0f);
  const StepTimes dilate = step(1000.0f, 1.0f);
  ASSERT_GT(constrict.half, 0);
  ASSERT_GT(dilate.half, 0);
  EXPECT_LT(constrict.end, constrict.start);
  EXPECT_GT(dilate.end, dilate.start);
  EXPECT_LT(constrict.half * 2.0, dilate.half);
  // Average constriction velocity over the first half of the change: a few mm/s (norm 4.1).
  const double velocity = 0.5 * (constrict.start - constrict.end) / (constrict.half - constrict.onset);
  EXPECT_GT(velocity, 2.0);
  EXPECT_LT(velocity, 10.0);
}

TEST(PupillaryLightReflex, CombinesWithTheAutonomicDrive) {
  auto settled = [](float luminance, float s, float p) {
    Physiology body;
    FaceState state;
    ChannelTargets t;
    t.luminance = luminance;
    t.sympathetic = s;
    t.parasympathetic = p;
    for (double x = 0.0; x < 15.0; x += 1.0 / 60) body.step(x, t, state);
    return state;
  };
  const FaceState neutral = settled(100.0f, 0, 0);
  EXPECT_NEAR(neutral.effectors.pupil, 0.5f, 1e-3f);  // the reference luminance
  EXPECT_NEAR(neutral.pupilDiameterMm, PupillaryLightReflex::steady_diameter_mm(100.0f), 0.01f);
  const FaceState dark = settled(0.1f, 0, 0);
  const FaceState bright = settled(10000.0f, 0, 0);
  EXPECT_GT(dark.effectors.pupil, 0.9f);
  EXPECT_LT(bright.effectors.pupil, 0.45f);
  EXPECT_GT(dark.pupilDiameterMm, 6.0f);
  EXPECT_LT(bright.pupilDiameterMm, 2.5f);
  const FaceState fear = settled(100.0f, 100, 0);
  EXPECT_NEAR(fear.effectors.pupil, 1.0f, 1e-3f);
  EXPECT_NEAR(fear.pupilDiameterMm, neutral.pupilDiameterMm + 1.0f, 0.01f);
  const FaceState calm = settled(100.0f, 0, 100);
  EXPECT_NEAR(calm.effectors.pupil, 0.0f, 1e-3f);
  EXPECT_GE(calm.pupilDiameterMm, 1.85f);
}

TEST(PupillaryLightReflex, LightStepMovesThePhysiologyPupilAfterTheLatency) {
  Physiology body;
  FaceState state;
  ChannelTargets t;
  t.luminance = 10.0f;
  double x = 0.0;
  for (; x < 10.0; x += 1.0 / 120) body.step(x, t, state);
  const float before = state.pupilDiameterMm;
  t.luminance = 1000.0f;
  const double t0 = x;
  for (; x < t0 + 0.15; x += 1.0 / 120) body.step(x, t, state);
  EXPECT_NEAR(state.pupilDiameterMm, before, 0.01f);
  for (; x < t0 + 0.45; x += 1.0 / 120) body.step(x, t, state);
  EXPECT_LT(state.pupilDiameterMm, before - 0.1f);
}

}  // namespace
}  // namespace vagus
