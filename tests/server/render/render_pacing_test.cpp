// RenderSink's pacing: a frame when the face changes, at once after a still spell, never more
// than --render-fps of them, and none for a face that looks the same. The checks count frames
// and allow generous margins in time, so a loaded 2-core machine passes them too.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <thread>

#include "vagus/character_io.h"
#include "vagus/server/render_sink.h"

namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

std::shared_ptr<vagus::server::RenderSink> small_sink(double fps) {
  vagus::server::LiveRenderOptions o;
  o.width = 64;
  o.height = 48;
  o.fps = fps;
  return std::make_shared<vagus::server::RenderSink>(
      o, std::make_shared<const vagus::Character>(vagus::make_builtin_head()));
}

// Waits (generously) until the sink has drawn `frames`; false if it never did.
bool wait_for_frames(const vagus::server::RenderSink& sink, std::uint64_t frames,
                     milliseconds within = milliseconds(20000)) {
  const auto end = Clock::now() + within;
  while (sink.stats().framesDrawn < frames) {
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(milliseconds(2));
  }
  return true;
}

vagus::FaceState jaw(float amount, double time) {
  vagus::FaceState s;
  s.time = time;
  s.actionUnits.set(26, vagus::Side::Both, amount);
  return s;
}

TEST(RenderPacing, AnUnchangedFaceIsDrawnOnce) {
  auto sink = small_sink(60.0);
  ASSERT_TRUE(sink->open().ok());
  vagus::FaceState state = jaw(0.2f, 0.0);
  for (int i = 0; i < 60; ++i) {
    state.time = i / 60.0;    // the clock goes on
    state.seed = 7 + i;       // and no pixel depends on these
    state.blinkCount = i / 20;
    // Fixational drift too small for any frame to show.
    state.leftEye.yaw = (i % 2) * 0.0005f;
    sink->tick(state.time, state);
    std::this_thread::sleep_for(milliseconds(10));
  }
  ASSERT_TRUE(wait_for_frames(*sink, 1));
  sink->stop();
  EXPECT_EQ(sink->stats().framesDrawn, 1u);
}

TEST(RenderPacing, AChangeIsDrawnAndTheLastChangeIsNotLost) {
  auto sink = small_sink(60.0);
  ASSERT_TRUE(sink->open().ok());
  sink->tick(0.0, jaw(0.0f, 0.0));
  ASSERT_TRUE(wait_for_frames(*sink, 1));
  // Two changes within one frame interval: the newest is drawn, once the interval is over.
  sink->tick(0.01, jaw(0.5f, 0.01));
  sink->tick(0.02, jaw(0.9f, 0.02));
  ASSERT_TRUE(wait_for_frames(*sink, 2));
  // The eyes turned far enough to show.
  vagus::FaceState turned = jaw(0.9f, 0.03);
  turned.rightEye.yaw = 0.05f;
  sink->tick(0.03, turned);
  ASSERT_TRUE(wait_for_frames(*sink, 3));
  sink->stop();
  EXPECT_LE(sink->stats().framesDrawn, 4u);
}

TEST(RenderPacing, AChangeAfterAStillSpellIsDrawnBeforeTheNextSlot) {
  // One frame a second at most: a frame slot every second, were frames drawn on a grid.
  auto sink = small_sink(1.0);
  std::atomic<long long> lastFrameNs{0};
  sink->set_frame_listener([&](const std::shared_ptr<const vagus::Image>&, double) {
    lastFrameNs = Clock::now().time_since_epoch().count();
  });
  ASSERT_TRUE(sink->open().ok());
  sink->tick(0.0, jaw(0.0f, 0.0));
  ASSERT_TRUE(wait_for_frames(*sink, 1));
  const auto first = Clock::now();
  // The same face for 1.2 s of ticks: past the next slot, and nothing is drawn.
  for (int i = 1; Clock::now() - first < milliseconds(1200); ++i) {
    sink->tick(i / 60.0, jaw(0.0f, i / 60.0));
    std::this_thread::sleep_for(milliseconds(16));
  }
  EXPECT_EQ(sink->stats().framesDrawn, 1u);
  const auto changed = Clock::now();
  sink->tick(2.0, jaw(1.0f, 2.0));
  ASSERT_TRUE(wait_for_frames(*sink, 2));
  const auto drawn = Clock::time_point(Clock::duration(lastFrameNs.load()));
  sink->stop();
  // At once, not at the next slot 0.8 s on (a 64x48 frame takes milliseconds; the margin is
  // for a loaded machine).
  EXPECT_LT(drawn - changed, milliseconds(700));
  EXPECT_EQ(sink->stats().framesDrawn, 2u);
}

TEST(RenderPacing, AFaceThatChangesEveryTickIsDrawnAtMostFpsTimesASecond) {
  auto sink = small_sink(10.0);
  ASSERT_TRUE(sink->open().ok());
  const auto begin = Clock::now();
  int ticks = 0;
  while (Clock::now() - begin < milliseconds(1000)) {
    ++ticks;
    sink->tick(ticks / 200.0, jaw(static_cast<float>(ticks % 100) / 100.0f, ticks / 200.0));
    std::this_thread::sleep_for(milliseconds(5));
  }
  const double seconds = std::chrono::duration<double>(Clock::now() - begin).count();
  sink->stop();
  const auto drawn = sink->stats().framesDrawn;
  EXPECT_GE(drawn, 1u);
  // The cap is a minimum interval between frames, so it holds however busy the machine.
  EXPECT_LE(static_cast<double>(drawn), seconds * 10.0 + 1.0) << ticks << " ticks";
}

}  // namespace
