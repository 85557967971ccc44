// The anatomy of the generated avatars (avatar_fixture.h) as the glTF importer finds it: the
// joints by role for each naming scheme, the eyes and mouth corners against the avatar's
// truth, and the camera framing the face (front) and the figure (body).
#include <string>

#include <gtest/gtest.h>

#include "avatar_fixture.h"
#include "vagus/anatomy.h"
#include "vagus/character_io.h"
#include "vagus/character_pack.h"
#include "vagus/renderer.h"
#include "vagus/rig.h"

namespace {

using vagus::test::AvatarNaming;
using vagus::test::AvatarOptions;
using vagus::test::AvatarTruth;
using vagus::Anatomy;
using vagus::JointRole;
using vagus::Landmark;

constexpr float kMm = 0.001f;
constexpr int kW = 640, kH = 480;

vagus::Character load(const AvatarOptions& o, AvatarTruth& truth) {
  const auto bytes = vagus::test::make_avatar_glb(o, &truth);
  std::string error;
  auto c = vagus::load_gltf_memory(bytes.data(), bytes.size(), &error);
  if (!c) ADD_FAILURE() << error;
  return c ? std::move(*c) : vagus::Character{};
}

std::string joint_name(const vagus::Character& c, JointRole r) {
  const int j = c.anatomy.joint(r);
  return j >= 0 ? c.joints[static_cast<std::size_t>(j)].name : std::string("(none)");
}

class AnatomyOfEachNaming : public ::testing::TestWithParam<AvatarNaming> {};

TEST_P(AnatomyOfEachNaming, JointsByRole) {
  AvatarOptions o;
  o.naming = GetParam();
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  const vagus::NamingScheme expected[] = {vagus::NamingScheme::ReadyPlayerMe, vagus::NamingScheme::Vrm,
                                          vagus::NamingScheme::Vrm, vagus::NamingScheme::Mpfb,
                                          vagus::NamingScheme::Unreal};
  EXPECT_EQ(c.anatomy.scheme, expected[static_cast<std::size_t>(GetParam())]);
  EXPECT_EQ(joint_name(c, JointRole::Head), t.headJoint);
  EXPECT_EQ(joint_name(c, JointRole::Neck), t.neckJoint);
  EXPECT_EQ(joint_name(c, JointRole::LeftEye), t.leftEyeJoint);
  EXPECT_EQ(joint_name(c, JointRole::RightEye), t.rightEyeJoint);
  EXPECT_EQ(joint_name(c, JointRole::LeftUpperArm), t.leftUpperArmJoint);
  EXPECT_EQ(joint_name(c, JointRole::RightUpperArm), t.rightUpperArmJoint);
}

TEST_P(AnatomyOfEachNaming, EyesAndMouthCornersWhereTheTruthHasThem) {
  AvatarOptions o;
  o.naming = GetParam();
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  EXPECT_LT(glm::distance(c.leftEye.centre, t.leftEyeCentre), 2 * kMm);
  EXPECT_LT(glm::distance(c.rightEye.centre, t.rightEyeCentre), 2 * kMm);
  EXPECT_GT(c.leftEye.centre.x, 0.0f) << "+X is the character's left";
  const Anatomy& a = c.anatomy;
  ASSERT_TRUE(a.has(Landmark::LeftMouthCorner));
  ASSERT_TRUE(a.has(Landmark::RightMouthCorner));
  EXPECT_LT(glm::distance(a.at(Landmark::LeftMouthCorner), t.leftMouthCorner), 4 * kMm);
  EXPECT_LT(glm::distance(a.at(Landmark::RightMouthCorner), t.rightMouthCorner), 4 * kMm);
  ASSERT_TRUE(a.hasHead);
  EXPECT_LT(a.headMin.y, t.chin.y + 5 * kMm);
  EXPECT_GT(a.headMax.y, t.leftEyeCentre.y + 0.05f);
}

// The face from brow (2 cm above the eyes) to chin spans this share of a front frame.
float face_share(const vagus::Camera& cam, const AvatarTruth& t) {
  glm::vec2 chin, brow;
  EXPECT_TRUE(vagus::project_to_pixel(cam, kW, kH, t.chin, chin));
  const glm::vec3 b = 0.5f * (t.leftEyeCentre + t.rightEyeCentre) + glm::vec3(0.0f, 0.02f, 0.0f);
  EXPECT_TRUE(vagus::project_to_pixel(cam, kW, kH, b, brow));
  EXPECT_GT(brow.y, 0.0f);
  EXPECT_LT(chin.y, static_cast<float>(kH));
  return (chin.y - brow.y) / static_cast<float>(kH);
}

TEST_P(AnatomyOfEachNaming, FrontViewFramesTheFaceBodyViewTheFigure) {
  AvatarOptions o;
  o.naming = GetParam();
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  const float aspect = static_cast<float>(kW) / kH;
  EXPECT_GE(face_share(vagus::camera_preset(vagus::CameraView::Front, c, aspect), t), 0.40f);
  const vagus::Camera body = vagus::camera_preset(vagus::CameraView::Body, c, aspect);
  glm::vec2 top, bottom, left, right;
  ASSERT_TRUE(vagus::project_to_pixel(body, kW, kH, glm::vec3(0.0f, t.bodyMax.y, 0.0f), top));
  ASSERT_TRUE(vagus::project_to_pixel(body, kW, kH, glm::vec3(0.0f, t.bodyMin.y, 0.0f), bottom));
  ASSERT_TRUE(vagus::project_to_pixel(body, kW, kH, glm::vec3(t.bodyMax.x, 1.4f, 0.0f), left));
  ASSERT_TRUE(vagus::project_to_pixel(body, kW, kH, glm::vec3(t.bodyMin.x, 1.4f, 0.0f), right));
  EXPECT_GE(top.y, 0.0f);
  EXPECT_LE(bottom.y, static_cast<float>(kH));
  EXPECT_GE((bottom.y - top.y) / kH, 0.85f) << "the figure fills the body view";
  EXPECT_LE(left.x, static_cast<float>(kW));
  EXPECT_GE(right.x, 0.0f);
}

std::string naming_name(const ::testing::TestParamInfo<AvatarNaming>& param) {
  constexpr const char* kNames[] = {"ReadyPlayerMe", "Vrm0", "Vrm1", "Mpfb", "Unreal"};
  return kNames[static_cast<std::size_t>(param.param)];
}

INSTANTIATE_TEST_SUITE_P(Avatar, AnatomyOfEachNaming,
                         ::testing::Values(AvatarNaming::ReadyPlayerMe, AvatarNaming::Vrm0,
                                           AvatarNaming::Vrm1, AvatarNaming::Mpfb, AvatarNaming::Unreal),
                         naming_name);

TEST(AvatarAnatomy, EyeMeshesWithoutEyeJointsAreFitted) {
  AvatarOptions o;
  o.eyeJoints = false;
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  EXPECT_LT(glm::distance(c.leftEye.centre, t.leftEyeCentre), 2 * kMm);
  EXPECT_LT(glm::distance(c.rightEye.centre, t.rightEyeCentre), 2 * kMm);
  EXPECT_GT(c.leftEye.vertexCount, 0u);
}

TEST(AvatarAnatomy, FaceWithoutShapesStillFramedByItsHead) {
  AvatarOptions o;
  o.face = false;
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  EXPECT_FALSE(c.anatomy.hasFace);
  ASSERT_TRUE(c.anatomy.hasHead);
  EXPECT_NEAR(c.anatomy.headMin.y, t.headMin.y, 0.01f);
  EXPECT_NEAR(c.anatomy.headMax.y, t.headMax.y, 0.01f);
  // Without eyes: brow to chin is the lower 55 % of the head.
  const vagus::Camera cam = vagus::camera_preset(vagus::CameraView::Front, c, float(kW) / kH);
  glm::vec2 chin, brow;
  const float z = t.headMax.z;
  ASSERT_TRUE(vagus::project_to_pixel(cam, kW, kH, glm::vec3(0.0f, t.headMin.y, z), chin));
  ASSERT_TRUE(vagus::project_to_pixel(
      cam, kW, kH, glm::vec3(0.0f, t.headMin.y + 0.55f * (t.headMax.y - t.headMin.y), z), brow));
  EXPECT_GE((chin.y - brow.y) / kH, 0.40f);
  EXPECT_LE(chin.y, static_cast<float>(kH));
}

TEST(AvatarAnatomy, RigTurnsEyeAndHeadJointsAndLowersTheArms) {
  AvatarOptions o;
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  std::string log;
  auto rig = vagus::CharacterRig::create(c, &log);
  ASSERT_TRUE(rig) << log;
  // The bind pose's frontmost left-eye vertex, the hand's tip and the vertex nearest the nose.
  std::uint32_t eyeFront = c.leftEye.firstVertex, hand = 0, nose = 0;
  for (std::uint32_t v = c.leftEye.firstVertex; v < c.leftEye.firstVertex + c.leftEye.vertexCount; ++v)
    if (c.positions[v].z > c.positions[eyeFront].z) eyeFront = v;
  for (std::uint32_t v = 0; v < c.seam_first(); ++v) {
    if (c.positions[v].x > c.positions[hand].x) hand = v;
    if (glm::distance(c.positions[v], t.noseTip) < glm::distance(c.positions[nose], t.noseTip)) nose = v;
  }
  ASSERT_GT(c.leftEye.vertexCount, 0u);
  vagus::FaceState s;
  const auto rest = rig->update(s).positions;
  EXPECT_LT(rest[hand].y, c.positions[hand].y - 0.3f) << "the arm hangs down, not out";
  EXPECT_LT(glm::distance(rest[eyeFront], c.positions[eyeFront]), 1e-4f);
  s.leftEye.yaw = 0.3f;
  const auto gaze = rig->update(s).positions;
  const float turn = gaze[eyeFront].x - rest[eyeFront].x;
  EXPECT_GT(turn, 0.6f * t.eyeRadius * std::sin(0.3f)) << "the eye joint turns the eyeball";
  EXPECT_LT(turn, 1.4f * t.eyeRadius * std::sin(0.3f)) << "and only once";
  EXPECT_LT(glm::distance(gaze[nose], rest[nose]), 1e-5f);
  s.leftEye.yaw = 0.0f;
  s.head.yaw = 0.5f;
  const auto turned = rig->update(s).positions;
  EXPECT_GT(turned[nose].x - rest[nose].x, 0.02f) << "head and neck joints turn the head";
}

TEST(AvatarAnatomy, ExplainCountsShapesOfTheOtherSideSpellingAsReached) {
  // Ready Player Me spells one-sided shapes eyeBlinkLeft, the ARKit mapping eyeBlink_L: the
  // report names neither as a target no AU drives, and AU 12 reaches mouthSmileLeft.
  AvatarOptions o;
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  std::string log;
  const auto mapping = vagus::default_au_mapping(c, &log);
  ASSERT_TRUE(mapping) << log;
  const std::string text = vagus::explain_character(c, *mapping);
  const auto unreached = text.substr(text.find("targets no AU drives:"));
  for (const char* name : {"eyeBlinkLeft", "eyeBlinkRight", "mouthSmileLeft", "jawOpen"})
    EXPECT_EQ(unreached.find(name), std::string::npos) << name << " in: " << unreached;
  const auto au12 = text.find("AU12");
  ASSERT_NE(au12, std::string::npos) << text;
  const std::string line = text.substr(au12, text.find('\n', au12) - au12);
  EXPECT_NE(line.find("->"), std::string::npos) << line;
  const auto caps = vagus::character_capabilities(c, *mapping);
  EXPECT_TRUE(caps.drives_au(12));
  EXPECT_TRUE(caps.drives_au(45));
  EXPECT_TRUE(caps.hasEyes);
}

}  // namespace
