// The face channels (vagus/face_channels.h, docs/OUTPUTS.md): ARKit-52 from the AUs and the
// eyes, the documented folds, head and eye angles, and the Vagus channels.
#include <cmath>
#include <limits>
#include <set>

#include <gtest/gtest.h>

#include "vagus/face_channels.h"

namespace vagus {
namespace {

int arkit(const char* name) {
  for (std::size_t i = 0; i < kArkitShapeNames.size(); ++i)
    if (std::string(kArkitShapeNames[i]) == name) return static_cast<int>(i);
  ADD_FAILURE() << name;
  return 0;
}

float shape(const FaceChannels& c, const char* name) { return c.arkit[static_cast<std::size_t>(arkit(name))]; }

TEST(FaceChannels, TheTableIsLiveLinksOrderThenHeadEyesAndVagus) {
  const auto& names = face_channel_names();
  ASSERT_EQ(names.size(), 52u + 7u + 8u);
  EXPECT_EQ(std::set<std::string>(names.begin(), names.end()).size(), names.size());
  EXPECT_EQ(names[0], "eyeBlinkLeft");
  EXPECT_EQ(names[17], "jawOpen");
  EXPECT_EQ(names[43], "browInnerUp");
  EXPECT_EQ(names[51], "tongueOut");
  EXPECT_EQ(names[52], "headYaw");
  EXPECT_EQ(names.back(), "vagusParasympathetic");
  EXPECT_EQ(face_channel_values(FaceChannels{}).size(), names.size());
}

TEST(FaceChannels, ActionUnitsDriveTheirShapesOnTheirSide) {
  FaceChannelMapper mapper;
  ASSERT_TRUE(mapper.ok()) << mapper.error();
  FaceState s;
  EXPECT_EQ(shape(mapper.map(s), "mouthSmileLeft"), 0.0f);
  s.actionUnits.set(12, Side::Left, 1.0f);
  s.actionUnits.set(26, Side::Both, 0.5f);
  const FaceChannels c = mapper.map(s);
  EXPECT_FLOAT_EQ(shape(c, "mouthSmileLeft"), 1.0f);
  EXPECT_EQ(shape(c, "mouthSmileRight"), 0.0f);
  EXPECT_GT(shape(c, "jawOpen"), 0.2f);
  EXPECT_EQ(shape(c, "browDownLeft"), 0.0f);
}

TEST(FaceChannels, SplitShapesFoldIntoArkitsSingleOnes) {
  FaceChannelMapper mapper;
  FaceState s;
  s.actionUnits.set(1, Side::Right, 0.8f);  // one inner brow: ARKit's single browInnerUp
  s.actionUnits.set(13, Side::Left, 1.0f);  // cheekRaiser_L folds into cheekSquintLeft
  const FaceChannels c = mapper.map(s);
  EXPECT_GT(shape(c, "browInnerUp"), 0.39f);
  EXPECT_GT(shape(c, "cheekSquintLeft"), 0.9f);
  EXPECT_EQ(shape(c, "cheekSquintRight"), 0.0f);
}

TEST(FaceChannels, EyesLidsAndHeadComeFromTheOculomotorState) {
  FaceChannelMapper mapper;
  FaceState s;
  s.leftEye.lidClosure = 1.0f;
  s.leftEye.yaw = s.rightEye.yaw = 0.3f;  // both eyes to the character's left
  s.head.yaw = 0.25f;
  s.head.roll = -0.1f;
  const FaceChannels c = mapper.map(s);
  EXPECT_FLOAT_EQ(shape(c, "eyeBlinkLeft"), 1.0f);
  EXPECT_EQ(shape(c, "eyeBlinkRight"), 0.0f);
  EXPECT_GT(shape(c, "eyeLookOutLeft"), 0.3f);  // the left eye turns out, the right one in
  EXPECT_GT(shape(c, "eyeLookInRight"), 0.3f);
  EXPECT_EQ(shape(c, "eyeLookInLeft"), 0.0f);
  EXPECT_FLOAT_EQ(c.leftEyeYaw, 0.3f);
  EXPECT_FLOAT_EQ(c.head.yaw, 0.25f);
  EXPECT_FLOAT_EQ(c.head.roll, -0.1f);
}

TEST(FaceChannels, VagusChannelsAreCopiedAndBounded) {
  FaceChannelMapper mapper;
  FaceState s;
  s.effectors.skinTone = 0.9f;
  s.effectors.pupil = 1.7f;  // out of range: bounded
  s.effectors.sweat = std::numeric_limits<float>::quiet_NaN();
  s.pupilDiameterMm = 6.5f;
  s.sympathetic = 80.0f;
  s.parasympathetic = 10.0f;
  s.actionUnits.set(12, Side::Both, std::numeric_limits<float>::quiet_NaN());
  const FaceChannels c = mapper.map(s);
  EXPECT_FLOAT_EQ(c.skinTone, 0.9f);
  EXPECT_FLOAT_EQ(c.pupil, 1.0f);
  EXPECT_EQ(c.sweat, 0.0f);
  EXPECT_FLOAT_EQ(c.pupilDiameterMm, 6.5f);
  EXPECT_FLOAT_EQ(c.sympathetic, 80.0f);
  for (float v : face_channel_values(c)) EXPECT_TRUE(std::isfinite(v));
}

}  // namespace
}  // namespace vagus
