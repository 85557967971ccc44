// Sweat and tears on the face: gravity with head pose, pinning, merging, colliders, bounds,
// and the texture.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "vagus/physiology.h"

namespace vagus {
namespace {

constexpr float kHalfPi = std::numbers::pi_v<float> / 2.0f;

// A face with no regions and no colliders unless a test adds them.
FaceUvLayout bare() {
  FaceUvLayout l = FaceUvLayout::ict_facekit();
  l.sweatRegions.clear();
  l.colliders.clear();
  l.exitBelowV = 0.0f;
  return l;
}

FluidOptions calm() {
  FluidOptions o;
  o.wander = 0.0f;  // straight paths for geometric assertions
  return o;
}

TEST(GravityOnFace, FollowsTheHeadPose) {
  const UvPoint upright = gravity_on_face({});
  EXPECT_NEAR(upright.u, 0.0f, 1e-6f);
  EXPECT_NEAR(upright.v, -1.0f, 1e-6f);
  const UvPoint rolled = gravity_on_face({.yaw = 0.0f, .pitch = 0.0f, .roll = kHalfPi});
  EXPECT_NEAR(rolled.u, 1.0f, 1e-6f);  // toward the left shoulder: +u
  EXPECT_NEAR(rolled.v, 0.0f, 1e-6f);
  const UvPoint up = gravity_on_face({.yaw = 0.3f, .pitch = kHalfPi, .roll = 0.0f});
  EXPECT_NEAR(up.u, 0.0f, 1e-6f);
  EXPECT_NEAR(up.v, 0.0f, 1e-6f);  // looking at the sky: nothing runs along the face
}

TEST(SurfaceFluid, ATearRunsDownWithTheHeadUpright) {
  SurfaceFluid f(bare(), FluidOptions{}, 512, 100, 1);
  ASSERT_TRUE(f.add({0.3f, 0.7f}, 14.0f, FluidKind::Tear));
  for (int i = 0; i < 60; ++i) f.step(1.0 / 60, gravity_on_face({}), 0.0f);
  ASSERT_EQ(f.droplets().size(), 1u);
  const Droplet& d = f.droplets()[0];
  const float dv = d.position.v - 0.7f, du = d.position.u - 0.3f;
  EXPECT_LT(dv, -0.02f);  // down the face: several millimetres in a second
  EXPECT_LT(std::abs(du), 0.5f * std::abs(dv));
  EXPECT_LT(d.velocity.v, 0.0f);
  EXPECT_GT(d.velocity.v, -0.2f);  // sliding, not falling freely
}

TEST(SurfaceFluid, ATearRunsSidewaysWithTheHeadRolled) {
  SurfaceFluid f(bare(), calm(), 512, 100, 1);
  ASSERT_TRUE(f.add({0.3f, 0.7f}, 14.0f, FluidKind::Tear));
  for (int i = 0; i < 60; ++i) f.step(1.0 / 60, gravity_on_face({0.0f, 0.0f, kHalfPi}), 0.0f);
  const Droplet& d = f.droplets()[0];
  EXPECT_GT(d.position.u - 0.3f, 0.02f);
  EXPECT_NEAR(d.position.v, 0.7f, 0.002f);
  // Rolled the other way it runs the other way.
  SurfaceFluid g(bare(), calm(), 512, 100, 1);
  g.add({0.6f, 0.7f}, 14.0f, FluidKind::Tear);
  for (int i = 0; i < 60; ++i) g.step(1.0 / 60, gravity_on_face({0.0f, 0.0f, -kHalfPi}), 0.0f);
  EXPECT_LT(g.droplets()[0].position.u - 0.6f, -0.02f);
}

TEST(SurfaceFluid, SmallBeadsStayPinned) {
  SurfaceFluid f(bare(), FluidOptions{}, 512, 100, 1);
  f.add({0.5f, 0.9f}, 0.5f, FluidKind::Sweat);  // about 0.6 mm: held by its contact line
  for (int i = 0; i < 120; ++i) f.step(1.0 / 60, {0.0f, -1.0f}, 0.0f);
  ASSERT_EQ(f.droplets().size(), 1u);
  EXPECT_FLOAT_EQ(f.droplets()[0].position.v, 0.9f);
  EXPECT_LT(f.droplets()[0].volumeMm3, 0.5f);  // but it evaporates
}

TEST(SurfaceFluid, TouchingDropletsMergeKeepingVolume) {
  SurfaceFluid f(bare(), FluidOptions{}, 512, 100, 1);
  f.add({0.5f, 0.8f}, 1.0f, FluidKind::Sweat);
  f.add({0.5f + 0.001f, 0.8f}, 2.0f, FluidKind::Tear);  // 0.25 mm apart, radii ~0.8-1 mm
  f.add({0.2f, 0.8f}, 1.0f, FluidKind::Sweat);          // far away
  f.step(1e-4, {0.0f, 0.0f}, 0.0f);
  ASSERT_EQ(f.droplets().size(), 2u);
  const Droplet& merged = f.droplets()[0];
  EXPECT_NEAR(merged.volumeMm3, 3.0f, 1e-3f);
  EXPECT_EQ(merged.kind, FluidKind::Tear);  // the larger part decides
  EXPECT_NEAR(merged.position.u, 0.5f + 0.001f * 2.0f / 3.0f, 1e-5f);
}

TEST(SurfaceFluid, ColliderRoutesThePathAroundIt) {
  FaceUvLayout l = bare();
  const UvCapsule brow{{0.45f, 0.6f}, {0.55f, 0.6f}, 0.02f};
  l.colliders.push_back(brow);
  SurfaceFluid f(l, calm(), 512, 100, 1);
  f.add({0.53f, 0.7f}, 14.0f, FluidKind::Tear);  // above the collider, off its middle
  bool wasOnTop = false;
  for (int i = 0; i < 60 * 20 && !f.droplets().empty(); ++i) {
    f.step(1.0 / 60, {0.0f, -1.0f}, 0.0f);
    const Droplet& d = f.droplets()[0];
    // Never inside: distance to the spine at least the radius.
    const float cu = std::clamp(d.position.u, 0.45f, 0.55f);
    const float dist = std::hypot(d.position.u - cu, d.position.v - 0.6f);
    ASSERT_GE(dist, brow.radius - 1e-4f) << "step " << i;
    if (d.position.v > 0.6f && dist < brow.radius + 1e-3f) wasOnTop = true;
    if (d.position.v < 0.55f) break;
  }
  ASSERT_FALSE(f.droplets().empty());
  const Droplet& d = f.droplets()[0];
  EXPECT_TRUE(wasOnTop);          // it reached the collider
  EXPECT_LT(d.position.v, 0.58f); // and went past it
  EXPECT_GT(d.position.u, 0.55f); // around the nearer end
}

TEST(SurfaceFluid, DropletsNeverLeaveTheTextureAndStayWithinTheBound) {
  FluidOptions o;
  o.sweatSpawnRate = 400.0f;
  SurfaceFluid f(FaceUvLayout::ict_facekit(), o, 256, 300, 9);
  SweatTearTexture tex;
  std::size_t most = 0;
  for (int i = 0; i < 60 * 30; ++i) {
    // Head swinging through rolls and pitches, upside down at times.
    const float a = static_cast<float>(i) / 60.0f;
    const HeadPose head{0.0f, 1.2f * std::sin(0.7f * a), 3.0f * std::sin(0.4f * a)};
    if (i % 30 == 0) f.add({0.4f, 0.7f}, 14.0f, FluidKind::Tear);
    f.step(1.0 / 60, gravity_on_face(head), 1.0f);
    f.rasterise(tex);
    ASSERT_LE(f.droplets().size(), 300u);
    most = std::max(most, f.droplets().size());
    for (const Droplet& d : f.droplets()) {
      ASSERT_GE(d.position.u, 0.0f);
      ASSERT_LT(d.position.u, 1.0f);
      ASSERT_GE(d.position.v, 0.0f);
      ASSERT_LT(d.position.v, 1.0f);
      ASSERT_TRUE(std::isfinite(d.velocity.u) && std::isfinite(d.velocity.v));
    }
  }
  EXPECT_GT(most, 270u);  // the bound was reached (merging keeps it just below at times)
}

TEST(SurfaceFluid, WhenFullATearReplacesTheSmallestBead) {
  SurfaceFluid f(bare(), FluidOptions{}, 64, 2, 1);
  EXPECT_TRUE(f.add({0.2f, 0.5f}, 0.3f, FluidKind::Sweat));
  EXPECT_TRUE(f.add({0.6f, 0.5f}, 0.6f, FluidKind::Sweat));
  EXPECT_FALSE(f.add({0.4f, 0.5f}, 0.5f, FluidKind::Sweat));
  EXPECT_TRUE(f.add({0.4f, 0.8f}, 14.0f, FluidKind::Tear));
  ASSERT_EQ(f.droplets().size(), 2u);
  EXPECT_EQ(f.droplets()[0].kind, FluidKind::Tear);
  EXPECT_FALSE(f.add({1.5f, 0.5f}, 1.0f, FluidKind::Tear));  // outside the texture
  EXPECT_FALSE(f.add({0.5f, 0.5f}, NAN, FluidKind::Tear));
}

TEST(SurfaceFluid, SweatGrowsOnTheForeheadAndRuns) {
  SurfaceFluid f(FaceUvLayout::ict_facekit(), FluidOptions{}, 512, 2000, 3);
  bool running = false;
  float largest = 0.0f;
  for (int i = 0; i < 60 * 40; ++i) {
    f.step(1.0 / 60, {0.0f, -1.0f}, 1.0f);
    for (const Droplet& d : f.droplets()) {
      EXPECT_EQ(d.kind, FluidKind::Sweat);
      running |= d.velocity.v < -1e-3f;
      largest = std::max(largest, d.radiusMm);
    }
  }
  ASSERT_FALSE(f.droplets().empty());
  EXPECT_TRUE(running) << "largest bead " << largest << " mm, " << f.droplets().size() << " beads";
  // Without sweat every bead dries in the end.
  // (r^2 falls linearly: a 1.45 mm bead, the largest that stays pinned, lasts about 330 s.)
  for (int i = 0; i < 4 * 1800 && !f.droplets().empty(); ++i) f.step(0.25, {0.0f, -1.0f}, 0.0f);
  EXPECT_TRUE(f.droplets().empty());
  for (const Droplet& d : f.droplets())
    ADD_FAILURE() << d.position.u << " " << d.position.v << " r " << d.radiusMm << " vel " << d.velocity.v;
}

TEST(SurfaceFluid, TextureHasSweatInGreenTearsAndTrailsInRed) {
  SurfaceFluid f(bare(), calm(), 512, 100, 1);
  f.add({0.3f, 0.8f}, 14.0f, FluidKind::Tear);
  f.add({0.7f, 0.5f}, 0.8f, FluidKind::Sweat);
  SweatTearTexture tex;
  for (int i = 0; i < 60; ++i) {
    f.step(1.0 / 60, {0.0f, -1.0f}, 0.0f);
    EXPECT_TRUE(f.rasterise(tex));
  }
  ASSERT_EQ(tex.width, 512);
  ASSERT_EQ(tex.rg.size(), 512u * 512u * 2u);
  auto at = [&](UvPoint p, int c) {
    const int x = static_cast<int>(p.u * 512), y = static_cast<int>(p.v * 512);
    return tex.rg[static_cast<std::size_t>(y * 512 + x) * 2 + static_cast<std::size_t>(c)];
  };
  const Droplet* tear = nullptr;
  for (const Droplet& d : f.droplets()) if (d.kind == FluidKind::Tear) tear = &d;
  ASSERT_NE(tear, nullptr);
  EXPECT_GT(at(tear->position, 0), 200);
  EXPECT_EQ(at(tear->position, 1), 0);
  EXPECT_GT(at({0.7f, 0.5f}, 1), 50);  // the bead
  EXPECT_EQ(at({0.7f, 0.5f}, 0), 0);
  // The tear's path, between where it started and where it is: trail.
  const UvPoint mid{0.3f, 0.5f * (0.8f + tear->position.v)};
  EXPECT_GT(at(mid, 0), 60);
  EXPECT_LT(at(mid, 0), 200);
  EXPECT_EQ(at({0.1f, 0.1f}, 0), 0);
}

TEST(SurfaceFluid, IncrementalTextureEqualsAFreshCopyAndRevisionsTrackChanges) {
  SurfaceFluid f(FaceUvLayout::ict_facekit(), FluidOptions{}, 256, 500, 4);
  SweatTearTexture kept;
  std::uint64_t lastRevision = 0;
  for (int i = 0; i < 600; ++i) {
    if (i % 90 == 0) f.add({0.6f, 0.7f}, 14.0f, FluidKind::Tear);
    f.step(1.0 / 60, {0.2f, -0.9f}, i < 300 ? 1.0f : 0.0f);
    f.rasterise(kept);
    EXPECT_GE(kept.revision, lastRevision);
    lastRevision = kept.revision;
    if (i % 97 == 0) {
      SweatTearTexture fresh;  // a state that never saw the earlier frames
      f.rasterise(fresh);
      ASSERT_EQ(fresh.rg, kept.rg) << "frame " << i;
      EXPECT_EQ(fresh.revision, kept.revision);
    }
  }
  // Nothing on the face and nothing fading: no new revision.
  SurfaceFluid still(bare(), FluidOptions{}, 64, 10, 1);
  SweatTearTexture t;
  still.add({0.5f, 0.5f}, 0.3f, FluidKind::Sweat);
  still.step(1.0 / 60, {0.0f, -1.0f}, 0.0f);
  ASSERT_TRUE(still.rasterise(t));
  still.step(1e-6, {0.0f, -1.0f}, 0.0f);  // evaporates, but not by a visible amount
  const std::uint64_t r = t.revision;
  still.rasterise(t);
  still.rasterise(t);
  EXPECT_LE(t.revision, r + 1);
}

}  // namespace
}  // namespace vagus
