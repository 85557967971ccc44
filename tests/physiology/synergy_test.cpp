// The paper's statements about the synergy model, as assertions.
#include <gtest/gtest.h>

#include <cmath>

#include "vagus/physiology.h"

namespace vagus {
namespace {

ChannelTargets tones(float s, float p) {
  ChannelTargets t;
  t.sympathetic = s;
  t.parasympathetic = p;
  return t;
}

// Instant mode at the reference luminance: the paper's direct mapping.
FaceState instant(const ChannelTargets& t) {
  Physiology body({.instant = true});
  FaceState state;
  body.step(0.0, t, state);
  return state;
}

TEST(Synergy, BothTonesFullGiveNeutralSkinAndMaximumSweat) {
  const Effectors e = synergy(100, 100);
  EXPECT_FLOAT_EQ(e.skinTone, 0.5f);
  EXPECT_FLOAT_EQ(e.sweat, 1.0f);
  EXPECT_FLOAT_EQ(e.pupil, 0.5f);
  EXPECT_FLOAT_EQ(e.scleraRedness, 0.5f);
}

TEST(Synergy, SympatheticAlonePalesDilatesAndSweats) {
  const Effectors e = synergy(100, 0);
  EXPECT_FLOAT_EQ(e.skinTone, 0.0f);
  EXPECT_FLOAT_EQ(e.pupil, 1.0f);
  EXPECT_FLOAT_EQ(e.scleraRedness, 0.0f);
  EXPECT_FLOAT_EQ(e.sweat, 1.0f);
}

TEST(Synergy, ParasympatheticAloneFlushesConstrictsReddensAndIsDry) {
  const Effectors e = synergy(0, 100);
  EXPECT_FLOAT_EQ(e.skinTone, 1.0f);
  EXPECT_FLOAT_EQ(e.pupil, 0.0f);
  EXPECT_FLOAT_EQ(e.scleraRedness, 1.0f);
  EXPECT_FLOAT_EQ(e.sweat, 0.0f);
}

TEST(Synergy, RestIsNeutralAndDry) {
  const Effectors e = synergy(0, 0);
  EXPECT_FLOAT_EQ(e.skinTone, 0.5f);
  EXPECT_FLOAT_EQ(e.pupil, 0.5f);
  EXPECT_FLOAT_EQ(e.scleraRedness, 0.5f);
  EXPECT_FLOAT_EQ(e.sweat, 0.0f);
  EXPECT_FLOAT_EQ(e.tearLine, 0.0f);
}

TEST(Synergy, LinearInBetweenAndClampedOutside) {
  const Effectors half = synergy(50, 0);
  EXPECT_FLOAT_EQ(half.skinTone, 0.25f);
  EXPECT_FLOAT_EQ(half.pupil, 0.75f);
  EXPECT_FLOAT_EQ(half.sweat, 0.5f);
  const Effectors wild = synergy(250, -40);
  EXPECT_FLOAT_EQ(wild.skinTone, 0.0f);
  EXPECT_FLOAT_EQ(wild.sweat, 1.0f);
  const Effectors bad = synergy(NAN, INFINITY);
  EXPECT_FLOAT_EQ(bad.skinTone, 0.5f);
  EXPECT_FLOAT_EQ(bad.sweat, 0.0f);
}

TEST(Synergy, InstantModeReproducesTheDirectMapping) {
  for (float s : {0.0f, 30.0f, 100.0f}) {
    for (float p : {0.0f, 70.0f, 100.0f}) {
      const FaceState st = instant(tones(s, p));
      const Effectors e = synergy(s, p);
      EXPECT_FLOAT_EQ(st.effectors.skinTone, e.skinTone) << s << " " << p;
      EXPECT_FLOAT_EQ(st.effectors.pupil, e.pupil) << s << " " << p;
      EXPECT_FLOAT_EQ(st.effectors.scleraRedness, e.scleraRedness);
      EXPECT_FLOAT_EQ(st.effectors.sweat, e.sweat);
      EXPECT_FLOAT_EQ(st.sympathetic, s);
      EXPECT_FLOAT_EQ(st.parasympathetic, p);
    }
  }
}

TEST(Synergy, OverridesWinOverTheTones) {
  ChannelTargets t = tones(100, 0);  // pale, dilated, sweating
  t.effectorOverride[static_cast<int>(Effector::SkinTone)] = 0.9f;
  t.effectorOverride[static_cast<int>(Effector::Sweat)] = 0.0f;
  t.effectorOverride[static_cast<int>(Effector::Pupil)] = 0.2f;
  const FaceState st = instant(t);
  EXPECT_FLOAT_EQ(st.effectors.skinTone, 0.9f);
  EXPECT_FLOAT_EQ(st.effectors.sweat, 0.0f);
  EXPECT_FLOAT_EQ(st.effectors.pupil, 0.2f);
  EXPECT_FLOAT_EQ(st.effectors.scleraRedness, 0.0f);  // not overridden: follows S

  // With dynamics too: the override holds at once, whatever the latency.
  Physiology body;
  FaceState state;
  body.step(0.0, t, state);
  EXPECT_FLOAT_EQ(state.effectors.skinTone, 0.9f);
  body.step(0.1, t, state);
  EXPECT_FLOAT_EQ(state.effectors.skinTone, 0.9f);
  EXPECT_FLOAT_EQ(state.effectors.sweat, 0.0f);
}

TEST(Synergy, OverrideOutOfRangeIsClamped) {
  ChannelTargets t;
  t.effectorOverride[static_cast<int>(Effector::TearLine)] = 3.0f;
  EXPECT_FLOAT_EQ(instant(t).effectors.tearLine, 1.0f);
}

TEST(Synergy, ReturnsToNeutralAfterTheTonesAndOverridesEnd) {
  Physiology body;
  FaceState state;
  ChannelTargets on = tones(100, 0);
  on.effectorOverride[static_cast<int>(Effector::ScleraRedness)] = 1.0f;
  double t = 0.0;
  for (; t < 10.0; t += 1.0 / 60) body.step(t, on, state);
  EXPECT_LT(state.effectors.skinTone, 0.1f);
  EXPECT_GT(state.effectors.sweat, 0.9f);
  EXPECT_FLOAT_EQ(state.effectors.scleraRedness, 1.0f);
  const ChannelTargets off;
  body.step(t, off, state);
  // The override ended: redness relaxes from 1, not from the hidden tone value.
  EXPECT_GT(state.effectors.scleraRedness, 0.95f);
  for (; t < 60.0; t += 1.0 / 60) body.step(t, off, state);
  EXPECT_NEAR(state.effectors.skinTone, 0.5f, 1e-3f);
  EXPECT_NEAR(state.effectors.pupil, 0.5f, 1e-3f);
  EXPECT_NEAR(state.effectors.scleraRedness, 0.5f, 1e-3f);
  EXPECT_NEAR(state.effectors.sweat, 0.0f, 1e-3f);
}

TEST(Synergy, TearLineGrowsGraduallyWhileTearsAreActiveAndFadesAfter) {
  Physiology body;
  FaceState state;
  ChannelTargets tears;
  tears.tearFrequency = 0.5f;
  double t = 0.0;
  body.step(t, tears, state);
  EXPECT_LT(state.effectors.tearLine, 0.05f);
  float previous = state.effectors.tearLine;
  for (int i = 0; i < 4; ++i) {
    for (double end = t + 1.0; t < end; t += 1.0 / 60) body.step(t, tears, state);
    EXPECT_GT(state.effectors.tearLine, previous);
    previous = state.effectors.tearLine;
  }
  EXPECT_GT(state.effectors.tearLine, 0.6f);
  EXPECT_LT(state.effectors.tearLine, 1.0f);
  const ChannelTargets dry;
  for (double end = t + 3.0; t < end; t += 1.0 / 60) body.step(t, dry, state);
  EXPECT_LT(state.effectors.tearLine, previous);
  EXPECT_GT(state.effectors.tearLine, 0.1f);  // fades, does not vanish at once
}

TEST(Synergy, Eq1SignIsThePhysiologicalOne) {
  // High sympathetic tone (fear) pales the skin; high parasympathetic flushes it.
  EXPECT_LT(synergy(80, 20).skinTone, 0.5f);
  EXPECT_GT(synergy(20, 80).skinTone, 0.5f);
}

}  // namespace
}  // namespace vagus
