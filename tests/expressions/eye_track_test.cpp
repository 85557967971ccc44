// Eye tracks (clip version 2): reading, writing, sampling, and the oculomotor system taking
// the eyes from a clip while its own model runs on beneath.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "vagus/clip.h"
#include "vagus/oculomotor.h"

namespace vagus {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const char* kEyes = R"({"format": "vagus-clip", "version": 2, "name": "eyes",
  "tracks": [
    {"type": "eye", "eye": "left", "axis": "yaw", "keys": [{"time": 0, "value": 0}, {"time": 1, "value": 10}]},
    {"type": "eye", "eye": "right", "axis": "pitch", "interpolation": "step",
     "keys": [{"time": 0, "value": -5}, {"time": 0.5, "value": 3}]},
    {"type": "eye", "eye": "RIGHT", "axis": "lid", "keys": [{"time": 0, "value": 0}, {"time": 0.2, "value": 1}]}
  ]})";

std::string first_error(const std::string& text) {
  const ClipReadResult r = read_clip(text, "e.json");
  for (const auto& i : r.issues)
    if (!i.warning) return i.to_string();
  return "";
}

TEST(EyeTrack, SamplesInRadiansAndLidUnitsUnscaledByAmount) {
  const ClipReadResult r = read_clip(kEyes, "eyes.json");
  ASSERT_TRUE(r.clip) << (r.issues.empty() ? "" : r.issues[0].to_string());
  const Clip& clip = *r.clip;
  ASSERT_EQ(clip.tracks.size(), 3u);
  EXPECT_EQ(clip.tracks[2].eye, Side::Right);
  EXPECT_EQ(clip.tracks[2].eyeAxis, EyeAxis::Lid);
  const ClipSample s = clip.sample(0.5, 0.25f);  // amount does not scale eye tracks
  auto at = [&](EyeChannel c) { return s.eyes[static_cast<std::size_t>(c)]; };
  EXPECT_NEAR(at(EyeChannel::LeftYaw), 5.0 * kDeg, 1e-6);
  EXPECT_NEAR(at(EyeChannel::RightPitch), 3.0 * kDeg, 1e-6);  // step: the 0.5 key holds
  EXPECT_NEAR(at(EyeChannel::RightLid), 1.0f, 1e-6);
  EXPECT_TRUE(std::isnan(at(EyeChannel::LeftPitch)));
  EXPECT_TRUE(std::isnan(at(EyeChannel::RightYaw)));
  EXPECT_TRUE(std::isnan(at(EyeChannel::LeftLid)));
  EXPECT_NEAR(clip.sample(0.1).eyes[static_cast<std::size_t>(EyeChannel::RightLid)], 0.5f, 1e-6);
}

TEST(EyeTrack, RoundTripsThroughTheFileAsVersion2) {
  const Clip clip = *read_clip(kEyes, "eyes.json").clip;
  const std::string text = write_clip(clip);
  EXPECT_NE(text.find("\"version\": 2"), std::string::npos);
  EXPECT_NE(text.find("\"eye\": \"right\""), std::string::npos);
  const ClipReadResult again = read_clip(text, "again.json");
  ASSERT_TRUE(again.clip);
  EXPECT_EQ(write_clip(*again.clip), text);
  for (double t : {0.0, 0.13, 0.5, 0.77, 1.0, 2.0}) {
    const ClipSample a = clip.sample(t), b = again.clip->sample(t);
    for (int c = 0; c < kEyeChannelCount; ++c) {
      if (std::isnan(a.eyes[c])) EXPECT_TRUE(std::isnan(b.eyes[c]));
      else EXPECT_EQ(a.eyes[c], b.eyes[c]) << "channel " << c << " t = " << t;
    }
  }
}

TEST(EyeTrack, BadEyeTracksAreRefusedWithFieldAndLine) {
  const std::string head = "{\"format\": \"vagus-clip\", \"version\": 2, \"tracks\": [\n";
  EXPECT_EQ(first_error(head + R"({"type": "eye", "eye": "left", "axis": "roll", "keys": [{"time": 0, "value": 0}]}]})"),
            "e.json:2: /tracks/0/axis: eye axis \"roll\" is not yaw, pitch or lid");
  EXPECT_EQ(first_error(head + R"({"type": "eye", "eye": "middle", "axis": "yaw", "keys": [{"time": 0, "value": 0}]}]})"),
            "e.json:2: /tracks/0/eye: eye \"middle\" is not left or right");
  EXPECT_NE(first_error(head + R"({"type": "eye", "eye": "left", "axis": "lid", "keys": [{"time": 0, "value": 1.5}]}]})")
                .find("/tracks/0/keys/0/value"),
            std::string::npos);
  EXPECT_NE(first_error(head + R"({"type": "eye", "eye": "left", "axis": "yaw", "keys": [{"time": 0, "value": 95}]}]})")
                .find("outside -90 .. 90"),
            std::string::npos);
  EXPECT_NE(first_error(head + R"({"type": "eye", "axis": "yaw", "keys": [{"time": 0, "value": 0}]}]})")
                .find("missing required field \"eye\""),
            std::string::npos);
}

// The oculomotor system with an override: the output follows it by its weight, the model's
// own blinks and saccades still happen (counted), and without it the eyes are the model's.
TEST(EyeTrack, OculomotorTakesTheEyesByWeightAndRunsOnBeneath) {
  OculomotorOptions options;
  options.seed = 3;
  options.blinkRatePerMinute = 60.0f;
  Oculomotor plain(options), driven(options), half(options);
  ChannelTargets free, forced;
  forced.eyeOverride.value[static_cast<std::size_t>(EyeChannel::LeftYaw)] = 0.2f;
  forced.eyeOverride.value[static_cast<std::size_t>(EyeChannel::RightLid)] = 0.7f;
  forced.eyeOverride.fixation = Vec3f{0.3f, 0.0f, 1.0f};
  forced.eyeOverride.weight = 1.0f;
  ChannelTargets halfway = forced;
  halfway.eyeOverride.weight = 0.5f;
  FaceState a, b, c;
  for (int k = 0; k <= 300; ++k) {
    const double t = k / 60.0;
    plain.step(t, free, a);
    driven.step(t, forced, b);
    half.step(t, halfway, c);
    ASSERT_EQ(b.leftEye.yaw, 0.2f);
    ASSERT_NEAR(b.rightEye.lidClosure, 0.7f, 1e-6);
    ASSERT_NEAR(b.gazeTarget.x, 0.3f, 1e-6);
    // Channels the override leaves alone are the model's.
    ASSERT_EQ(b.rightEye.yaw, a.rightEye.yaw);
    ASSERT_EQ(b.leftEye.lidClosure, a.leftEye.lidClosure);
    ASSERT_NEAR(c.leftEye.yaw, 0.5f * (a.leftEye.yaw + 0.2f), 1e-6);
    ASSERT_NEAR(c.rightEye.lidClosure, 0.5f * (a.rightEye.lidClosure + 0.7f), 1e-6);
  }
  EXPECT_GT(a.blinkCount, 0u);
  EXPECT_EQ(b.blinkCount, a.blinkCount);  // the model blinks on beneath (lacrimal pump, counts)
}

}  // namespace
}  // namespace vagus
