// LacrimalSystem and tears in Physiology: where a tear is born depends on blinks.
#include <gtest/gtest.h>

#include <cmath>

#include "vagus/physiology.h"

namespace vagus {
namespace {

struct Scene {
  Physiology body;
  FaceState state;
  ChannelTargets targets;
  double t = 0.0;
  void until(double end) {
    for (; t < end - 1e-9; t += 1.0 / 60) body.step(t, targets, state);
  }
};

float distance(UvPoint a, UvPoint b) { return std::hypot(a.u - b.u, a.v - b.v); }

TEST(LacrimalSystem, OneTearPerPeriodAtTheCaruncleWithoutBlinks) {
  LacrimalSystem lacrimal;
  FaceState open;
  std::vector<LacrimalSystem::Tear> tears;
  for (int i = 0; i < 60 * 2 + 1; ++i) lacrimal.step(1.0 / 60, 2.0f, Side::Left, open, tears);
  ASSERT_EQ(tears.size(), 4u);  // 2 per second for 2 s, left eye only
  for (const auto& tear : tears) {
    EXPECT_EQ(tear.eye, 0);
    EXPECT_EQ(tear.origin, LacrimalSystem::Origin::Caruncle);
  }
}

TEST(LacrimalSystem, ABlinkInThePeriodMovesTheTearToTheLowerLid) {
  LacrimalSystem lacrimal;
  FaceState state;
  std::vector<LacrimalSystem::Tear> tears;
  // Period 1 s. A blink of the right eye at 0.4-0.5 s; the left stays open.
  for (int i = 0; i < 60; ++i) {
    const double t = i / 60.0;
    state.rightEye.lidClosure = (t > 0.4 && t < 0.5) ? 1.0f : 0.0f;
    lacrimal.step(1.0 / 60, 1.0f, Side::Both, state, tears);
  }
  state.rightEye.lidClosure = 0.0f;
  lacrimal.step(1.0 / 60, 1.0f, Side::Both, state, tears);
  ASSERT_EQ(tears.size(), 2u);
  for (const auto& tear : tears)
    EXPECT_EQ(tear.origin, tear.eye == 1 ? LacrimalSystem::Origin::LowerLid
                                         : LacrimalSystem::Origin::Caruncle);
  // The next period has no blink: back to the caruncle. AU45 also counts as a blink.
  tears.clear();
  for (int i = 0; i < 60; ++i) lacrimal.step(1.0 / 60, 1.0f, Side::Right, state, tears);
  ASSERT_EQ(tears.size(), 1u);
  EXPECT_EQ(tears[0].origin, LacrimalSystem::Origin::Caruncle);
  tears.clear();
  state.actionUnits.set(45, Side::Right, 1.0f);
  for (int i = 0; i < 60; ++i) lacrimal.step(1.0 / 60, 1.0f, Side::Right, state, tears);
  ASSERT_EQ(tears.size(), 1u);
  EXPECT_EQ(tears[0].origin, LacrimalSystem::Origin::LowerLid);
}

TEST(LacrimalSystem, ABlinkCountedBetweenTicksAlsoCounts) {
  LacrimalSystem lacrimal;
  FaceState state;
  state.blinkCount = 5;  // blinks before the tears began do not count
  std::vector<LacrimalSystem::Tear> tears;
  for (int i = 0; i < 61; ++i) {
    if (i == 30) state.blinkCount = 6;  // a blink no tick saw closed
    lacrimal.step(1.0 / 60, 1.0f, Side::Both, state, tears);
  }
  ASSERT_EQ(tears.size(), 2u);
  EXPECT_EQ(tears[0].origin, LacrimalSystem::Origin::LowerLid);
  EXPECT_EQ(tears[1].origin, LacrimalSystem::Origin::LowerLid);
  tears.clear();
  for (int i = 0; i < 60; ++i) lacrimal.step(1.0 / 60, 1.0f, Side::Both, state, tears);
  ASSERT_EQ(tears.size(), 2u);
  EXPECT_EQ(tears[0].origin, LacrimalSystem::Origin::Caruncle);
}

TEST(LacrimalSystem, HalfClosedLidsAreNoBlinkAndBadInputIsHarmless) {
  LacrimalSystem lacrimal;
  FaceState state;
  state.leftEye.lidClosure = 0.6f;  // squinting, below the 0.8 threshold
  std::vector<LacrimalSystem::Tear> tears;
  for (int i = 0; i < 61; ++i) lacrimal.step(1.0 / 60, 1.0f, Side::Left, state, tears);
  ASSERT_EQ(tears.size(), 1u);
  EXPECT_EQ(tears[0].origin, LacrimalSystem::Origin::Caruncle);
  tears.clear();
  lacrimal.step(1e9, 1e9f, Side::Both, state, tears);  // capped
  EXPECT_LE(tears.size(), 16u);
  tears.clear();
  lacrimal.step(1.0, NAN, Side::Both, state, tears);
  EXPECT_TRUE(tears.empty());
}

TEST(PhysiologyTears, SpawnAtTheCaruncleOrTheLowerLidAndRunDown) {
  Scene run;
  run.targets.tearFrequency = 1.0f;
  run.targets.tearSide = Side::Right;
  run.until(1.05);
  EXPECT_EQ(run.body.tears_at_caruncle(), 1u);
  EXPECT_EQ(run.body.tears_at_lower_lid(), 0u);
  const FaceUvLayout& layout = run.body.fluid().layout();
  ASSERT_EQ(run.body.fluid().droplets().size(), 1u);
  const Droplet first = run.body.fluid().droplets()[0];
  EXPECT_EQ(first.kind, FluidKind::Tear);
  EXPECT_LT(distance(first.position, layout.caruncle[1]), 0.01f);
  EXPECT_LE(first.position.v, layout.caruncle[1].v);

  // A blink during the second period: that tear drops from the lower lid.
  run.state.rightEye.lidClosure = 1.0f;
  run.body.step(run.t, run.targets, run.state);
  run.t += 1.0 / 60;
  run.state.rightEye.lidClosure = 0.0f;
  run.until(2.05);
  EXPECT_EQ(run.body.tears_at_lower_lid(), 1u);
  bool nearLid = false;
  for (const Droplet& d : run.body.fluid().droplets())
    nearLid |= d.kind == FluidKind::Tear && distance(d.position, layout.lowerLid[1]) < 0.01f;
  EXPECT_TRUE(nearLid);

  // Tears follow gravity down the cheek and redden the texture along their trail.
  run.targets.tearFrequency = 0.0f;
  run.until(4.0);
  float lowest = 1.0f;
  for (const Droplet& d : run.body.fluid().droplets()) lowest = std::min(lowest, d.position.v);
  EXPECT_LT(lowest, layout.caruncle[1].v - 0.03f);
  const SweatTearTexture& tex = run.state.sweatTear;
  ASSERT_EQ(tex.width, 512);
  int red = 0;
  for (std::size_t i = 0; i < tex.rg.size(); i += 2) red += tex.rg[i] > 0;
  EXPECT_GT(red, 50);
}

TEST(PhysiologyTears, FollowHeadTilt) {
  Scene run;
  run.targets.tearFrequency = 1.0f;
  run.targets.tearSide = Side::Left;
  run.state.head.roll = 1.2f;  // head tilted toward the left shoulder
  run.until(3.5);
  const UvPoint start = run.body.fluid().layout().caruncle[0];
  float du = 0.0f;
  for (const Droplet& d : run.body.fluid().droplets()) du = std::max(du, d.position.u - start.u);
  EXPECT_GT(du, 0.02f);  // toward the character's left, +u
}

}  // namespace
}  // namespace vagus
