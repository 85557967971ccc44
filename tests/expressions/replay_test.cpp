// Replay: a live performance recorded with ClipRecorder and played back through vg:animation
// in a fresh Realizer gives the same FaceState channels, within the recorder's tolerances, at
// every recorded frame: AUs, tones, effectors, head, fixation point, eye angles and lids.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <variant>
#include <vector>

#include "temp_dir.h"
#include "vagus/clip.h"
#include "vagus/realizer.h"

namespace vagus {
namespace {

namespace fs = std::filesystem;

constexpr double kFps = 30.0;
constexpr double kLength = 6.0;  // seconds recorded

// Several blocks at fixed seed: an emotion with its tones, a gaze to a named target, a
// second block (MERGE) with an AU, extra tones, an effector, a head turn and a nod, natural
// blinks all along (the default blink rate, so the lids move on their own).
const char* kBlock1 = R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0"
     xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0"
     xmlns:vg="urn:vagus:bml:1.0" id="live1">
  <vg:target id="left" name="left" position="0.4 0.1 1.2" start="0"/>
  <gaze id="look" target="camera" start="0" end="2"/>
  <vg:emotion id="joy" name="happiness" amount="0.8" ans="consistent" start="0.2" attackPeak="0.9" relax="3.5" end="4.5"/>
  <gazeShift id="away" target="left" influence="EYES" start="2.5" end="2.75"/>
</bml>)";

const char* kBlock2 = R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0"
     xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0"
     xmlns:vg="urn:vagus:bml:1.0" id="live2" composition="MERGE">
  <ext:faceFacs id="brow" au="4" side="LEFT" amount="0.6" start="0" attackPeak="0.4" relax="1.2" end="1.8"/>
  <vg:ans id="arousal" sympathetic="70" parasympathetic="20" start="0.3" attackPeak="1" relax="2" end="3"/>
  <vg:effector id="flush" name="skinTone" value="0.9" start="0.5" attackPeak="1" relax="2" end="2.5"/>
  <headDirectionShift id="turn" yaw="12" pitch="-4" start="0.2" end="1.7"/>
</bml>)";

std::vector<FaceState> live_performance(std::uint64_t seed) {
  RealizerOptions options;
  options.seed = seed;
  options.synthesizeSpeech = false;
  Realizer realizer(options);
  realizer.perform(kBlock1, 1, 0.0);
  std::vector<FaceState> frames;
  bool second = false;
  for (int k = 0; k <= static_cast<int>(kLength * kFps); ++k) {
    const double t = k / kFps;
    if (!second && t >= 1.5) {
      realizer.perform(kBlock2, 1, t);
      second = true;
    }
    realizer.step(t);
    for (const auto& ev : realizer.take_feedback())
      EXPECT_FALSE(std::holds_alternative<bml::Warning>(ev.feedback)) << to_xml(ev.feedback);
    frames.push_back(realizer.state());
  }
  return frames;
}

TEST(Replay, RecordedPerformanceReplaysThroughVgAnimation) {
  const auto live = live_performance(7);
  ASSERT_EQ(live.size(), static_cast<std::size_t>(kLength * kFps) + 1);
  // The performance really moves every recorded channel kind and blinks.
  EXPECT_GT(live.back().blinkCount, 0u);
  float maxAu4 = 0, maxHead = 0, maxSkin = 0, maxS = 0;
  for (const auto& f : live) {
    maxAu4 = std::max(maxAu4, f.actionUnits.left[4]);
    maxHead = std::max(maxHead, std::abs(f.head.yaw));
    maxSkin = std::max(maxSkin, f.effectors.skinTone);
    maxS = std::max(maxS, f.sympathetic);
  }
  EXPECT_GT(maxAu4, 0.5f);
  EXPECT_GT(maxHead, 0.15f);
  EXPECT_GT(maxSkin, 0.85f);
  EXPECT_GT(maxS, 60.0f);

  const RecorderOptions tol;
  ClipRecorder recorder(tol);
  for (const auto& f : live) recorder.add(f);
  const Clip clip = recorder.finish("take1");
  ASSERT_FALSE(clip.tracks.empty());
  ASSERT_FALSE(clip.gaze.empty());

  const fs::path dir = vagus::test::unique_temp_dir("vagus_replay_clips");
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ofstream(dir / "take1.json") << write_clip(clip);

  // A fresh realizer plays the clip at full weight from the first instant to the last
  // (attackPeak at start, relax at end: no envelope ramps). The replay runs with another seed:
  // its own blinks, microsaccades and drift would differ, so every match below comes from the
  // clip's eye tracks.
  RealizerOptions options;
  options.seed = 8;
  options.synthesizeSpeech = false;
  options.clipDirectories = {dir.string()};
  Realizer replay(options);
  const std::string end = std::to_string(kLength + 1.0);
  replay.perform(R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="replay">
    <vg:animation id="take" name="take1" start="0" attackPeak="0" relax=")" + end + R"(" end=")" + end + R"("/>
  </bml>)", 1, 0.0);

  const double kPi = std::numbers::pi;
  const float slack = 1e-4f;  // float rounding through the file and the blend
  std::size_t compared = 0;
  for (const auto& want : live) {
    replay.step(want.time);
    for (const auto& ev : replay.take_feedback())
      EXPECT_FALSE(std::holds_alternative<bml::Warning>(ev.feedback)) << to_xml(ev.feedback);
    const FaceState& got = replay.state();
    const std::string at = "t = " + std::to_string(want.time);
    for (int au = 1; au <= kMaxActionUnit; ++au) {
      ASSERT_NEAR(got.actionUnits.left[au], want.actionUnits.left[au], tol.actionUnitTolerance + slack) << "AU" << au << "L " << at;
      ASSERT_NEAR(got.actionUnits.right[au], want.actionUnits.right[au], tol.actionUnitTolerance + slack) << "AU" << au << "R " << at;
    }
    ASSERT_NEAR(got.sympathetic, want.sympathetic, tol.toneTolerance + 1e-3f) << at;
    ASSERT_NEAR(got.parasympathetic, want.parasympathetic, tol.toneTolerance + 1e-3f) << at;
    for (int e = 0; e < kEffectorCount; ++e) {
      const auto k = static_cast<Effector>(e);
      ASSERT_NEAR(got.effectors[k], want.effectors[k], tol.effectorTolerance + slack) << kEffectorNames[static_cast<std::size_t>(e)] << " " << at;
    }
    const double head = tol.headToleranceDegrees * kPi / 180.0 + 1e-5;
    ASSERT_NEAR(got.head.yaw, want.head.yaw, head) << at;
    ASSERT_NEAR(got.head.pitch, want.head.pitch, head) << at;
    ASSERT_NEAR(got.head.roll, want.head.roll, head) << at;
    const float dx = got.gazeTarget.x - want.gazeTarget.x, dy = got.gazeTarget.y - want.gazeTarget.y,
                dz = got.gazeTarget.z - want.gazeTarget.z;
    ASSERT_LE(std::sqrt(dx * dx + dy * dy + dz * dz), tol.gazeToleranceMetres + slack) << "gaze " << at;
    // The eyes themselves: the recorded saccades, microsaccades, drift and blinks.
    const double angle = tol.eyeToleranceDegrees * kPi / 180.0 + 1e-5;
    const std::pair<const EyeState*, const EyeState*> eyes[2] = {{&got.leftEye, &want.leftEye},
                                                                 {&got.rightEye, &want.rightEye}};
    for (const auto& [g, w] : eyes) {
      ASSERT_NEAR(g->yaw, w->yaw, angle) << "eye yaw " << at;
      ASSERT_NEAR(g->pitch, w->pitch, angle) << "eye pitch " << at;
      ASSERT_NEAR(g->lidClosure, w->lidClosure, tol.lidTolerance + slack) << "lid " << at;
    }
    ++compared;
  }
  EXPECT_EQ(compared, live.size());

  // The check can fail: seed 8's own performance blinks and moves its eyes elsewhere.
  const auto other = live_performance(8);
  float lidApart = 0.0f, yawApart = 0.0f;
  for (std::size_t i = 0; i < live.size(); ++i) {
    lidApart = std::max(lidApart, std::abs(other[i].leftEye.lidClosure - live[i].leftEye.lidClosure));
    yawApart = std::max(yawApart, std::abs(other[i].leftEye.yaw - live[i].leftEye.yaw));
  }
  EXPECT_GT(lidApart, 0.5f);
  EXPECT_GT(yawApart, static_cast<float>(3 * tol.eyeToleranceDegrees * kPi / 180.0));
  fs::remove_all(dir);
}

TEST(Replay, LivePerformanceIsItselfReproducible) {
  // The premise of a replay check: the same blocks, times and seed give the same states.
  const auto a = live_performance(7), b = live_performance(7);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].actionUnits.left, b[i].actionUnits.left);
    EXPECT_EQ(a[i].leftEye.lidClosure, b[i].leftEye.lidClosure);
    EXPECT_EQ(a[i].head.yaw, b[i].head.yaw);
    EXPECT_EQ(a[i].blinkCount, b[i].blinkCount);
  }
}

}  // namespace
}  // namespace vagus
