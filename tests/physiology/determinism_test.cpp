// Same inputs and seed, same output; another seed, another sweat pattern.
#include <gtest/gtest.h>

#include <cmath>

#include "vagus/physiology.h"

namespace vagus {
namespace {

std::vector<FaceState> perform(std::uint64_t seed, int frames) {
  Physiology body({.seed = seed, .textureSize = 256, .maxParticles = 400});
  FaceState state;
  std::vector<FaceState> out;
  for (int i = 0; i < frames; ++i) {
    const double t = i / 30.0;
    ChannelTargets targets;
    targets.sympathetic = t < 8.0 ? 100.0f : 0.0f;
    targets.parasympathetic = 30.0f;
    targets.luminance = t < 4.0 ? 50.0f : 800.0f;
    targets.tearFrequency = 0.7f;
    state.head.roll = 0.4f * std::sin(static_cast<float>(t));
    state.leftEye.lidClosure = std::fmod(t, 3.0) < 0.15 ? 1.0f : 0.0f;
    body.step(t, targets, state);
    out.push_back(state);
  }
  return out;
}

TEST(PhysiologyDeterminism, SameSeedSameFrames) {
  const auto a = perform(11, 360);
  const auto b = perform(11, 360);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].effectors.skinTone, b[i].effectors.skinTone);
    EXPECT_EQ(a[i].effectors.pupil, b[i].effectors.pupil);
    EXPECT_EQ(a[i].effectors.sweat, b[i].effectors.sweat);
    EXPECT_EQ(a[i].effectors.tearLine, b[i].effectors.tearLine);
    EXPECT_EQ(a[i].pupilDiameterMm, b[i].pupilDiameterMm);
    EXPECT_EQ(a[i].sweatTear.revision, b[i].sweatTear.revision);
    ASSERT_EQ(a[i].sweatTear.rg, b[i].sweatTear.rg) << "frame " << i;
  }
  // Something actually happened on the face.
  int wet = 0;
  for (std::uint8_t x : a.back().sweatTear.rg) wet += x > 0;
  EXPECT_GT(wet, 100);
}

TEST(PhysiologyDeterminism, AnotherSeedAnotherPattern) {
  const auto a = perform(11, 300);
  const auto b = perform(12, 300);
  EXPECT_NE(a.back().sweatTear.rg, b.back().sweatTear.rg);
  // The effectors do not depend on the seed.
  EXPECT_EQ(a.back().effectors.skinTone, b.back().effectors.skinTone);
}

TEST(SplitMix64, KnownSequenceAndUnitInterval) {
  SplitMix64 r(0);
  EXPECT_EQ(r.next(), 0xE220A8397B1DCDAFull);  // reference SplitMix64 output for seed 0
  SplitMix64 u(5);
  for (int i = 0; i < 10000; ++i) {
    const float x = u.uniform();
    ASSERT_GE(x, 0.0f);
    ASSERT_LT(x, 1.0f);
  }
}

}  // namespace
}  // namespace vagus
