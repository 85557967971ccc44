// Recording: FaceState sequence -> clip -> file -> clip, replayed within tolerance.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "vagus/clip.h"

namespace vagus {
namespace {

constexpr double kPi = std::numbers::pi;

// A synthetic performance at 60 fps: a smile rising and held, an asymmetric dimple, tones,
// a blush, a head turn, a gaze shift, and a brow that never moves.
std::vector<FaceState> performance(int frames) {
  std::vector<FaceState> out;
  for (int i = 0; i < frames; ++i) {
    FaceState s;
    s.time = 10.0 + i / 60.0;  // the realizer clock does not start at 0
    const double t = i / 60.0;
    const float smile = static_cast<float>(std::min(1.0, t / 0.5) * 0.8);
    s.actionUnits.set(12, Side::Both, smile);
    s.actionUnits.set(14, Side::Right, static_cast<float>(0.3 * (1 - std::cos(2 * kPi * t))));
    s.sympathetic = static_cast<float>(40.0 * t);
    s.parasympathetic = 0.0f;
    s.effectors.skinTone = static_cast<float>(0.5 + 0.2 * std::sin(kPi * t));
    s.head.yaw = static_cast<float>(0.3 * std::sin(2 * kPi * 0.5 * t));
    s.gazeTarget = Vec3f{t < 0.8 ? 0.0f : 0.3f, 0.0f, 1.0f};
    out.push_back(s);
  }
  return out;
}

TEST(ClipRecorder, ReplaysTheRecordingWithinTolerance) {
  const RecorderOptions options;
  ClipRecorder recorder(options);
  const auto frames = performance(120);
  for (const auto& f : frames) recorder.add(f);
  EXPECT_EQ(recorder.frames(), 120u);
  const Clip recorded = recorder.finish("take1");

  // Through the file format and back.
  const ClipReadResult r = read_clip(write_clip(recorded), "take1.json");
  for (const auto& i : r.issues) ADD_FAILURE() << i.to_string();
  ASSERT_TRUE(r.clip.has_value());
  const Clip& clip = *r.clip;
  EXPECT_EQ(clip.name, "take1");
  EXPECT_NEAR(clip.duration(), 119 / 60.0, 1e-9);

  std::size_t keys = 0;
  for (const auto& t : clip.tracks) {
    keys += t.keys.size();
    for (const auto& k : t.keys) EXPECT_EQ(k.interpolation, Interpolation::Linear);
  }
  // Channels: AU12 both, AU14 right only, sympathetic, skin tone, head yaw. Parasympathetic,
  // the other effectors, pitch and roll never moved and are not written.
  ASSERT_EQ(clip.tracks.size(), 5u);
  EXPECT_FALSE(clip.gaze.empty());
  // Redundant keys are gone: the smile ramp and hold need 3 keys, the tone ramp 2.
  EXPECT_EQ(clip.tracks[0].au, 12);
  EXPECT_EQ(clip.tracks[0].keys.size(), 3u);
  EXPECT_EQ(clip.tracks[1].au, 14);
  EXPECT_EQ(clip.tracks[1].side, Side::Right);
  EXPECT_EQ(clip.tracks[2].kind, TrackKind::Tone);
  EXPECT_EQ(clip.tracks[2].keys.size(), 2u);
  EXPECT_LT(keys, 120u * 5u / 4u);

  for (const auto& f : frames) {
    const double t = f.time - frames.front().time;
    const ClipSample s = clip.sample(t, 1.0f);
    float au12 = 0, au14l = 0, au14r = 0;
    for (const auto& a : s.actionUnits) {
      if (a.au == 12) au12 = a.value;
      if (a.au == 14 && a.side == Side::Right) au14r = a.value;
      if (a.au == 14 && a.side == Side::Left) au14l = a.value;
    }
    const float slack = 1e-5f;  // float rounding on replay
    EXPECT_NEAR(au12, f.actionUnits.get(12), options.actionUnitTolerance + slack) << t;
    EXPECT_NEAR(au14r, f.actionUnits.right[14], options.actionUnitTolerance + slack) << t;
    EXPECT_EQ(au14l, 0.0f);
    ASSERT_TRUE(s.sympathetic.has_value());
    EXPECT_NEAR(*s.sympathetic, f.sympathetic, options.toneTolerance + 1e-3f) << t;
    EXPECT_FALSE(s.parasympathetic.has_value());
    EXPECT_NEAR(s.effectors[0], f.effectors.skinTone, options.effectorTolerance + slack) << t;
    ASSERT_TRUE(s.headYaw.has_value());
    EXPECT_NEAR(*s.headYaw, f.head.yaw, options.headToleranceDegrees * kPi / 180.0 + 1e-5) << t;
    ASSERT_TRUE(s.gaze && s.gaze->position);
    EXPECT_NEAR(s.gaze->position->x, f.gazeTarget.x, options.gazeToleranceMetres + slack) << t;
  }
}

TEST(ClipRecorder, TighterToleranceKeepsMoreKeys) {
  RecorderOptions loose, tight;
  loose.actionUnitTolerance = 0.02f;
  tight.actionUnitTolerance = 0.0005f;
  ClipRecorder a(loose), b(tight);
  for (const auto& f : performance(120)) {
    a.add(f);
    b.add(f);
  }
  const Clip ca = a.finish("a"), cb = b.finish("b");
  EXPECT_LT(ca.tracks[1].keys.size(), cb.tracks[1].keys.size());  // the AU14 wave
}

TEST(ClipRecorder, SameInstantReplacesAndChannelsCanBeLeftOut) {
  RecorderOptions options;
  options.head = false;
  options.gaze = false;
  ClipRecorder recorder(options);
  FaceState s;
  s.time = 1.0;
  s.actionUnits.set(1, Side::Both, 0.2f);
  recorder.add(s);
  s.actionUnits.set(1, Side::Both, 0.6f);
  recorder.add(s);  // same time: replaces
  s.time = 2.0;
  s.head.yaw = 0.5f;
  recorder.add(s);
  EXPECT_EQ(recorder.frames(), 2u);
  const Clip clip = recorder.finish("still");
  ASSERT_EQ(clip.tracks.size(), 1u);  // AU1 only; the head is left out by option
  EXPECT_EQ(clip.tracks[0].keys.front().value, 0.6f);
  EXPECT_TRUE(clip.gaze.empty());
  EXPECT_TRUE(ClipRecorder().finish("empty").tracks.empty());
}

TEST(ReduceLinearKeys, LinesStepsAndNoise) {
  std::vector<double> t;
  std::vector<float> line, step;
  for (int i = 0; i <= 100; ++i) {
    t.push_back(i * 0.01);
    line.push_back(static_cast<float>(0.5 + i * 0.004));
    step.push_back(i < 50 ? 0.0f : 1.0f);
  }
  EXPECT_EQ(reduce_linear_keys(t, line, 1, {1e-4f}), (std::vector<std::size_t>{0, 100}));
  EXPECT_EQ(reduce_linear_keys(t, step, 1, {0.01f}), (std::vector<std::size_t>{0, 49, 50, 100}));
  // Any signal: every sample stays within tolerance of the reduced polyline.
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.05f);
  std::vector<float> walk(t.size());
  for (std::size_t i = 1; i < walk.size(); ++i) walk[i] = walk[i - 1] + noise(rng);
  const float tol = 0.03f;
  const auto kept = reduce_linear_keys(t, walk, 1, {tol});
  ASSERT_GE(kept.size(), 2u);
  EXPECT_LT(kept.size(), walk.size());
  for (std::size_t k = 0; k + 1 < kept.size(); ++k) {
    const std::size_t a = kept[k], b = kept[k + 1];
    for (std::size_t i = a; i <= b; ++i) {
      const double u = (t[i] - t[a]) / (t[b] - t[a]);
      EXPECT_NEAR(walk[a] + (walk[b] - walk[a]) * u, walk[i], tol) << i;
    }
  }
  EXPECT_TRUE(reduce_linear_keys({}, {}, 1, {0.1f}).empty());
  EXPECT_EQ(reduce_linear_keys({0.0}, {1.0f}, 1, {0.1f}), (std::vector<std::size_t>{0}));
}

}  // namespace
}  // namespace vagus
