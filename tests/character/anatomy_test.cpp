// Anatomy (anatomy.h): joints by role for each naming scheme and a VRM map, eyes fitted to eye
// meshes and eye joints, the head box, the face region and its weights, and the landmarks of
// the built-in head and of ICT-FaceKit against its 68 iBUG landmarks.
#include "vagus/anatomy.h"

#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>

#include "fixtures.h"
#include "vagus/assets.h"
#include "vagus/character_io.h"
#include "vagus/renderer.h"
#include "vagus/rig.h"

namespace vagus {
namespace {

constexpr float kMm = 0.001f;

Character skeleton(const std::vector<std::string>& names) {
  Character c;
  for (const auto& n : names) {
    Joint j;
    j.name = n;
    j.parent = c.joints.empty() ? -1 : 0;
    c.joints.push_back(j);
  }
  return c;
}

int index_of(const Character& c, const std::string& name) {
  for (std::size_t i = 0; i < c.joints.size(); ++i)
    if (c.joints[i].name == name) return static_cast<int>(i);
  return -1;
}

TEST(AnatomyJoints, ReadyPlayerMeAndMixamoNames) {
  const Character c = skeleton({"Armature|Hips", "Spine", "Spine1", "Spine2", "Neck", "Head",
                                "LeftEye", "RightEye", "LeftShoulder", "LeftArm", "LeftForeArm",
                                "LeftHand", "RightArm", "LeftUpLeg", "LeftLeg", "LeftFoot"});
  const Anatomy a = find_anatomy(c);
  EXPECT_EQ(a.scheme, NamingScheme::ReadyPlayerMe);
  EXPECT_EQ(a.joint(JointRole::Hips), index_of(c, "Armature|Hips"));
  EXPECT_EQ(a.joint(JointRole::Chest), index_of(c, "Spine1"));
  EXPECT_EQ(a.joint(JointRole::UpperChest), index_of(c, "Spine2"));
  EXPECT_EQ(a.joint(JointRole::Head), index_of(c, "Head"));
  EXPECT_EQ(a.joint(JointRole::LeftEye), index_of(c, "LeftEye"));
  EXPECT_EQ(a.joint(JointRole::LeftUpperArm), index_of(c, "LeftArm"));
  EXPECT_EQ(a.joint(JointRole::RightUpperArm), index_of(c, "RightArm"));
  EXPECT_EQ(a.joint(JointRole::LeftLowerArm), index_of(c, "LeftForeArm"));
  EXPECT_EQ(a.joint(JointRole::LeftUpperLeg), index_of(c, "LeftUpLeg"));
  EXPECT_EQ(a.joint(JointRole::LeftLowerLeg), index_of(c, "LeftLeg"));
  EXPECT_EQ(a.joint(JointRole::RightHand), -1);

  const Character m = skeleton({"mixamorig:Hips", "mixamorig:Neck", "mixamorig:Head",
                                "mixamorig:LeftArm"});
  const Anatomy b = find_anatomy(m);
  EXPECT_EQ(b.scheme, NamingScheme::ReadyPlayerMe);
  EXPECT_EQ(b.joint(JointRole::Head), 2);
  EXPECT_EQ(b.joint(JointRole::LeftUpperArm), 3);
}

TEST(AnatomyJoints, MpfbNames) {
  const Character c = skeleton({"root", "spine05", "spine03", "spine01", "neck01", "head", "jaw",
                                "eye.L", "eye.R", "shoulder01.L", "upperarm01.L", "lowerarm01.L",
                                "wrist.L", "upperleg01.R", "lowerleg01.R", "foot.R"});
  const Anatomy a = find_anatomy(c);
  EXPECT_EQ(a.scheme, NamingScheme::Mpfb);
  EXPECT_EQ(a.joint(JointRole::Hips), index_of(c, "root"));
  EXPECT_EQ(a.joint(JointRole::Neck), index_of(c, "neck01"));
  EXPECT_EQ(a.joint(JointRole::Head), index_of(c, "head"));
  EXPECT_EQ(a.joint(JointRole::Jaw), index_of(c, "jaw"));
  EXPECT_EQ(a.joint(JointRole::LeftEye), index_of(c, "eye.L"));
  EXPECT_EQ(a.joint(JointRole::RightEye), index_of(c, "eye.R"));
  EXPECT_EQ(a.joint(JointRole::LeftShoulder), index_of(c, "shoulder01.L"));
  EXPECT_EQ(a.joint(JointRole::LeftHand), index_of(c, "wrist.L"));
  EXPECT_EQ(a.joint(JointRole::RightFoot), index_of(c, "foot.R"));
}

TEST(AnatomyJoints, UnrealNames) {
  const Character c = skeleton({"pelvis", "spine_01", "spine_02", "spine_03", "neck_01", "neck_02",
                                "head", "FACIAL_L_Eye", "FACIAL_R_Eye", "clavicle_l", "upperarm_l",
                                "lowerarm_l", "hand_l", "thigh_l", "calf_l", "foot_l"});
  const Anatomy a = find_anatomy(c);
  EXPECT_EQ(a.scheme, NamingScheme::Unreal);
  EXPECT_EQ(a.joint(JointRole::Hips), index_of(c, "pelvis"));
  EXPECT_EQ(a.joint(JointRole::Chest), index_of(c, "spine_03"));
  EXPECT_EQ(a.joint(JointRole::Neck), index_of(c, "neck_01"));
  EXPECT_EQ(a.joint(JointRole::Head), index_of(c, "head"));
  EXPECT_EQ(a.joint(JointRole::LeftEye), index_of(c, "FACIAL_L_Eye"));
  EXPECT_EQ(a.joint(JointRole::RightEye), index_of(c, "FACIAL_R_Eye"));
  EXPECT_EQ(a.joint(JointRole::LeftShoulder), index_of(c, "clavicle_l"));
  EXPECT_EQ(a.joint(JointRole::LeftUpperLeg), index_of(c, "thigh_l"));
  EXPECT_EQ(a.joint(JointRole::LeftLowerLeg), index_of(c, "calf_l"));
}

TEST(AnatomyJoints, VrmHumanoidMapComesFirst) {
  // Names of no scheme; the VRM map alone says what they are.
  Character c = skeleton({"J_Bip_C_Hips", "J_Bip_C_Neck", "J_Bip_C_Head", "J_Adj_L_FaceEye",
                          "head"});
  c.humanoidBones = {{"hips", 0}, {"neck", 1}, {"head", 2}, {"leftEye", 3}, {"rightEye", 99}};
  const Anatomy a = find_anatomy(c);
  EXPECT_EQ(a.scheme, NamingScheme::Vrm);
  EXPECT_EQ(a.joint(JointRole::Head), 2);  // not the joint merely named "head"
  EXPECT_EQ(a.joint(JointRole::LeftEye), 3);
  EXPECT_EQ(a.joint(JointRole::RightEye), -1);  // out of range: ignored
}

TEST(AnatomyJoints, NoSkeletonNoRoles) {
  const Anatomy a = find_anatomy(test::builtin());
  EXPECT_EQ(a.scheme, NamingScheme::None);
  for (int j : a.joints) EXPECT_EQ(j, -1);
}

// A small skinned figure: two eyeball clusters skinned wholly to eye joints, nothing else.
Character eye_joint_figure(bool meshes) {
  Character c = skeleton({"Head", "LeftEye", "RightEye"});
  for (int side = 0; side < 2; ++side) {
    const glm::vec3 centre(side == 0 ? 0.031f : -0.031f, 1.62f, 0.08f);
    Joint& j = c.joints[static_cast<std::size_t>(1 + side)];
    j.inverseBind = glm::translate(glm::mat4(1.0f), -centre);
    if (!meshes) continue;
    const std::uint32_t first = static_cast<std::uint32_t>(c.positions.size());
    for (int k = 0; k < 40; ++k) {  // points on a 12 mm sphere
      const float theta = 0.4f + 2.3f * static_cast<float>(k % 8) / 7.0f;
      const float phi = 6.2831853f * static_cast<float>(k / 8) / 5.0f + 0.3f * static_cast<float>(k % 8);
      c.positions.push_back(centre + 0.012f * glm::vec3(std::sin(theta) * std::cos(phi), std::cos(theta),
                                                        std::sin(theta) * std::sin(phi)));
      c.jointIndices.emplace_back(1 + side, 0, 0, 0);
      c.jointWeights.emplace_back(1.0f, 0.0f, 0.0f, 0.0f);
    }
    (void)first;
  }
  if (!meshes) {
    c.positions.push_back(glm::vec3(0.0f, 1.6f, 0.0f));
    c.jointIndices.emplace_back(0, 0, 0, 0);
    c.jointWeights.emplace_back(1.0f, 0.0f, 0.0f, 0.0f);
  }
  c.normals.assign(c.positions.size(), glm::vec3(0, 0, 1));
  return c;
}

TEST(AnatomyEyes, FittedToVerticesSkinnedToEyeJoints) {
  Character c = eye_joint_figure(true);
  std::string log;
  ASSERT_TRUE(fit_avatar_eyes(c, &log)) << log;
  EXPECT_NEAR(c.leftEye.centre.x, 0.031f, 0.2f * kMm) << log;  // +X: the character's left
  EXPECT_NEAR(c.rightEye.centre.x, -0.031f, 0.2f * kMm);
  EXPECT_NEAR(c.leftEye.centre.y, 1.62f, 0.2f * kMm);
  EXPECT_NEAR(c.leftEye.radius, 0.012f, 0.2f * kMm);
  EXPECT_EQ(c.leftEye.firstVertex, 0u);
  EXPECT_EQ(c.leftEye.vertexCount, 40u);
  EXPECT_EQ(c.rightEye.firstVertex, 40u);
  EXPECT_FALSE(fit_avatar_eyes(c)) << "fitted eyes are kept";
}

TEST(AnatomyEyes, AtTheEyeJointsWithoutEyeMeshes) {
  Character c = eye_joint_figure(false);
  ASSERT_TRUE(fit_avatar_eyes(c));
  EXPECT_NEAR(c.leftEye.centre.x, 0.031f, 1e-5f);
  EXPECT_NEAR(c.rightEye.centre.x, -0.031f, 1e-5f);
  EXPECT_NEAR(c.rightEye.centre.z, 0.08f, 1e-5f);
  EXPECT_EQ(c.leftEye.vertexCount, 0u);
}

TEST(AnatomyEyes, FittedToEyeballSubmeshesBySide) {
  Character c = eye_joint_figure(true);
  c.joints.clear();  // no joints: only the material says what the meshes are
  c.jointIndices.clear();
  c.jointWeights.clear();
  Material m;
  m.kind = MaterialKind::Eyeball;
  c.materials.push_back(m);
  // Right eye first in the file: sides come from x, not order.
  for (std::uint32_t base : {40u, 0u}) {
    Submesh s;
    s.firstIndex = static_cast<std::uint32_t>(c.indices.size());
    for (std::uint32_t k = 0; k + 2 < 40; ++k) c.indices.insert(c.indices.end(), {base + k, base + k + 1, base + k + 2});
    s.indexCount = static_cast<std::uint32_t>(c.indices.size()) - s.firstIndex;
    c.submeshes.push_back(s);
  }
  ASSERT_TRUE(fit_avatar_eyes(c));
  EXPECT_NEAR(c.leftEye.centre.x, 0.031f, 0.2f * kMm);
  EXPECT_EQ(c.leftEye.firstVertex, 0u);
  EXPECT_NEAR(c.rightEye.centre.x, -0.031f, 0.2f * kMm);
  EXPECT_EQ(c.rightEye.firstVertex, 40u);
}

TEST(AnatomyFace, BuiltinHeadLandmarks) {
  const Character& c = test::builtin();
  std::string log;
  const Anatomy a = find_anatomy(c, &log);
  ASSERT_TRUE(a.hasFace) << log;
  ASSERT_TRUE(a.hasHead) << log;
  for (std::size_t l = 0; l < kLandmarkCount; ++l) EXPECT_TRUE(a.hasLandmark[l]) << kLandmarkNames[l] << "\n" << log;
  // The built-in head's eyes at x = +-32 mm, y = 36 mm; mouth at y = -45 mm, 24 mm half-width.
  const glm::vec3 le = c.leftEye.centre, re = c.rightEye.centre;
  EXPECT_GT(a.at(Landmark::LeftUpperLid).x, 0.0f);
  EXPECT_NEAR(a.at(Landmark::LeftUpperLid).x, le.x, 4 * kMm);
  EXPECT_NEAR(a.at(Landmark::RightUpperLid).x, re.x, 4 * kMm);
  EXPECT_GT(a.at(Landmark::LeftUpperLid).y, le.y);
  EXPECT_LT(a.at(Landmark::LeftLowerLid).y, a.at(Landmark::LeftUpperLid).y - 2 * kMm);
  EXPECT_GT(a.at(Landmark::LeftEyeOuter).x, a.at(Landmark::LeftEyeInner).x + 10 * kMm);
  EXPECT_LT(a.at(Landmark::RightEyeOuter).x, a.at(Landmark::RightEyeInner).x - 10 * kMm);
  EXPECT_NEAR(a.at(Landmark::LeftMouthCorner).x, 0.024f, 4 * kMm);
  EXPECT_NEAR(a.at(Landmark::RightMouthCorner).x, -0.024f, 4 * kMm);
  EXPECT_NEAR(a.at(Landmark::LeftMouthCorner).y, -0.045f, 4 * kMm);
  EXPECT_NEAR(a.at(Landmark::UpperLip).y, -0.045f, 4 * kMm);
  EXPECT_GE(a.at(Landmark::UpperLip).y, a.at(Landmark::LowerLip).y);
  EXPECT_LT(a.at(Landmark::Chin).y, a.at(Landmark::LowerLip).y - 15 * kMm);
  EXPECT_LT(a.at(Landmark::NoseTip).y, le.y);
  EXPECT_GT(a.at(Landmark::NoseTip).y, a.at(Landmark::UpperLip).y);
  EXPECT_GT(a.at(Landmark::NoseTip).z, le.z);
  // The head box holds the eyes and the chin; the face box the landmarks.
  for (const glm::vec3& p : {le, re, a.at(Landmark::Chin)})
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(p[k], a.headMin[k]);
      EXPECT_LE(p[k], a.headMax[k]);
    }
  for (std::size_t l = 0; l < kLandmarkCount; ++l)
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(a.landmarks[l][k], a.faceMin[k] - 1 * kMm) << kLandmarkNames[l];
      EXPECT_LE(a.landmarks[l][k], a.faceMax[k] + 1 * kMm) << kLandmarkNames[l];
    }
}

TEST(AnatomyFace, FaceWeightIsOneWhereShapesMoveAndFallsOff) {
  const Character& c = test::builtin();
  const Anatomy& a = c.anatomy;  // make_builtin_head fills it
  ASSERT_EQ(a.faceWeight.size(), c.positions.size());
  const int blink = c.find_expression("eyeBlink_L");
  ASSERT_GE(blink, 0);
  const MorphTarget& t = c.expressions[static_cast<std::size_t>(blink)];
  for (std::size_t i = 0; i < t.vertices.size(); ++i)
    if (glm::length(t.deltas[i]) > 2 * kFaceMoveThreshold) {
      EXPECT_EQ(a.faceWeight[t.vertices[i]], 1.0f);
    }
  // The back of the head: no expression near it.
  int back = -1, between = 0;
  for (std::uint32_t v = 0; v < c.skinVertexCount; ++v) {
    if (back < 0 || c.positions[v].z < c.positions[static_cast<std::size_t>(back)].z) back = static_cast<int>(v);
    if (a.faceWeight[v] > 0.0f && a.faceWeight[v] < 1.0f) ++between;
  }
  EXPECT_EQ(a.faceWeight[static_cast<std::size_t>(back)], 0.0f);
  EXPECT_GT(between, 50) << "a falloff, not a step";
  for (float w : a.faceWeight) {
    EXPECT_GE(w, 0.0f);
    EXPECT_LE(w, 1.0f);
  }
}

TEST(AnatomyFace, ShapeNamesInBothForms) {
  // eyeBlinkLeft (ARKit) finds the same field as eyeBlink_L (ICT, Vagus).
  Character c = test::builtin();
  for (auto& e : c.expressions) {
    if (e.name == "eyeBlink_L") e.name = "eyeBlinkLeft";
    if (e.name == "eyeBlink_R") e.name = "eyeBlinkRight";
    if (e.name == "mouthSmile_L") e.name = "mouthSmileLeft";
    if (e.name == "mouthSmile_R") e.name = "mouthSmileRight";
  }
  const Anatomy a = find_anatomy(c);
  const Anatomy& b = test::builtin().anatomy;
  for (Landmark l : {Landmark::LeftUpperLid, Landmark::RightEyeOuter, Landmark::LeftMouthCorner,
                     Landmark::RightMouthCorner}) {
    ASSERT_TRUE(a.has(l));
    EXPECT_EQ(a.at(l), b.at(l));
  }
  // Without the shapes, no such landmarks.
  for (auto& e : c.expressions) e.name += "_renamed";
  const Anatomy none = find_anatomy(c);
  EXPECT_FALSE(none.has(Landmark::LeftUpperLid));
  EXPECT_FALSE(none.has(Landmark::Chin));
}

// ICT-FaceKit (full, or the compact head of data/assets) against its 68 iBUG landmarks.
TEST(AnatomyFace, IctLandmarksMatchIbug) {
  std::string log;
  auto c = load_character("ict", &log);
  ASSERT_TRUE(c) << log;
  std::ifstream in(bundled_assets_dir() / "characters" / "ict-facekit-light.landmarks.json");
  ASSERT_TRUE(in);
  const auto ids = nlohmann::json::parse(in).at("vertices").get<std::vector<std::uint32_t>>();
  ASSERT_EQ(ids.size(), 68u);
  auto P = [&](int i) { return c->positions[ids[static_cast<std::size_t>(i)]]; };
  std::string alog;
  const Anatomy a = find_anatomy(*c, &alog);
  struct Check {
    Landmark landmark;
    glm::vec3 truth;
    float mm;
  };
  const Check checks[] = {
      {Landmark::LeftEyeOuter, P(45), 5},    {Landmark::LeftEyeInner, P(42), 5},
      {Landmark::RightEyeOuter, P(36), 5},   {Landmark::RightEyeInner, P(39), 5},
      {Landmark::LeftUpperLid, 0.5f * (P(43) + P(44)), 4},
      {Landmark::RightUpperLid, 0.5f * (P(37) + P(38)), 4},
      {Landmark::LeftLowerLid, 0.5f * (P(46) + P(47)), 5},
      {Landmark::RightLowerLid, 0.5f * (P(40) + P(41)), 5},
      {Landmark::NoseTip, P(30), 4},
      {Landmark::LeftMouthCorner, P(54), 4}, {Landmark::RightMouthCorner, P(48), 4},
      {Landmark::UpperLip, P(62), 4},        {Landmark::LowerLip, P(66), 4},
      {Landmark::Chin, P(8), 6},
  };
  for (const Check& k : checks) {
    ASSERT_TRUE(a.has(k.landmark)) << kLandmarkNames[static_cast<std::size_t>(k.landmark)] << "\n" << alog;
    const float err = glm::length(a.at(k.landmark) - k.truth) / kMm;
    EXPECT_LT(err, k.mm) << kLandmarkNames[static_cast<std::size_t>(k.landmark)] << " is " << err
                         << " mm from the iBUG landmark";
  }
  ASSERT_TRUE(a.hasHead);
  EXPECT_LT(a.headMin.y, P(8).y + 1 * kMm);   // the head reaches the chin
  EXPECT_GT(a.headMax.y, P(19).y + 30 * kMm);  // and well above the brows
}

TEST(AnatomyFace, FullIctThroughTheCacheAgreesWithTheCompactHead) {
  VAGUS_REQUIRE_ICT(full);
  std::string error;
  auto compact = load_gltf(bundled_assets_dir() / kIctCompactAsset, &error);
  ASSERT_TRUE(compact) << error;
  for (std::size_t l = 0; l < kLandmarkCount; ++l) {
    ASSERT_TRUE(full->anatomy.hasLandmark[l]) << kLandmarkNames[l];
    EXPECT_LT(glm::length(full->anatomy.landmarks[l] - compact->anatomy.landmarks[l]), 2 * kMm)
        << kLandmarkNames[l];
  }
}

TEST(AnatomyFace, EveryLoaderFillsIt) {
  EXPECT_TRUE(test::builtin().anatomy.hasFace);
  std::string log;
  auto c = load_character("ict", &log);
  ASSERT_TRUE(c) << log;
  EXPECT_TRUE(c->anatomy.hasFace);
  EXPECT_TRUE(c->anatomy.has(Landmark::NoseTip));
}

}  // namespace
}  // namespace vagus

// ----------------------------------------------------------------------------- The body pose

namespace vagus {
namespace {

// A small skinned figure in a T-pose, Ready Player Me names: one vertex on each arm, one in
// front of the left eyeball, one on the face, one at the hips.
struct Figure {
  Character c;
  std::uint32_t leftArm = 0, rightArm = 0, eyeFront = 0, face = 0, hips = 0;
};

Figure t_pose_figure() {
  Figure f;
  Character& c = f.c;
  struct J {
    const char* name;
    int parent;
    glm::vec3 world;
  };
  const J joints[] = {
      {"Hips", -1, {0, 1.0f, 0}},          {"Spine", 0, {0, 1.15f, 0}},
      {"Spine1", 1, {0, 1.3f, 0}},         {"Neck", 2, {0, 1.5f, 0}},
      {"Head", 3, {0, 1.6f, 0}},           {"LeftEye", 4, {0.03f, 1.65f, 0.08f}},
      {"RightEye", 4, {-0.03f, 1.65f, 0.08f}}, {"LeftShoulder", 2, {0.05f, 1.45f, 0}},
      {"LeftArm", 7, {0.15f, 1.45f, 0}},   {"LeftForeArm", 8, {0.45f, 1.45f, 0}},
      {"RightShoulder", 2, {-0.05f, 1.45f, 0}}, {"RightArm", 10, {-0.15f, 1.45f, 0}},
      {"RightForeArm", 11, {-0.45f, 1.45f, 0}},
  };
  for (const J& j : joints) {
    Joint jt;
    jt.name = j.name;
    jt.parent = j.parent;
    jt.restTranslation = j.parent >= 0 ? j.world - joints[j.parent].world : j.world;
    jt.inverseBind = glm::translate(glm::mat4(1.0f), -j.world);
    c.joints.push_back(jt);
  }
  auto vertex = [&](glm::vec3 p, int joint) {
    c.positions.push_back(p);
    c.jointIndices.emplace_back(joint, 0, 0, 0);
    c.jointWeights.emplace_back(1.0f, 0.0f, 0.0f, 0.0f);
    return static_cast<std::uint32_t>(c.positions.size() - 1);
  };
  f.leftArm = vertex({0.40f, 1.45f, 0.0f}, 8);
  f.rightArm = vertex({-0.40f, 1.45f, 0.0f}, 11);
  f.eyeFront = vertex({0.03f, 1.65f, 0.092f}, 5);
  f.face = vertex({0.0f, 1.7f, 0.1f}, 4);
  f.hips = vertex({0.0f, 1.0f, 0.05f}, 0);
  for (std::uint32_t i = 0; i + 2 < c.positions.size(); ++i) c.indices.insert(c.indices.end(), {0u, i + 1, i + 2});
  c.normals.assign(c.positions.size(), glm::vec3(0, 0, 1));
  c.anatomy = find_anatomy(c);
  return f;
}

std::vector<glm::vec3> pose(const Character& c, const FaceState& s, BodyPoseOptions body = {}) {
  DeformerOptions o;
  o.normals = false;
  o.body = body;
  std::string log;
  auto rig = CharacterRig::create(c, &log, o);
  EXPECT_TRUE(rig) << log;
  return rig->update(s).positions;
}

TEST(AnatomyRig, ArmsLoweredIntoAnAPose) {
  const Figure f = t_pose_figure();
  FaceState s;
  const auto p = pose(f.c, s);
  // The upper arm turns 65 degrees down about the shoulder joint at x = 0.15: it ends 25
  // degrees from straight down.
  const float r = 0.25f;
  EXPECT_NEAR(p[f.leftArm].x, 0.15f + r * std::sin(kRelaxedArmFromVertical), 1e-4f);
  EXPECT_NEAR(p[f.leftArm].y, 1.45f - r * std::cos(kRelaxedArmFromVertical), 1e-4f);
  EXPECT_NEAR(p[f.rightArm].x, -0.15f - r * std::sin(kRelaxedArmFromVertical), 1e-4f);
  EXPECT_NEAR(p[f.rightArm].y, p[f.leftArm].y, 1e-5f);
  EXPECT_NEAR(p[f.leftArm].z, 0.0f, 1e-5f);
  EXPECT_EQ(p[f.hips], f.c.positions[f.hips]);
  BodyPoseOptions still;
  still.relaxArms = false;
  still.breathe = false;
  EXPECT_EQ(pose(f.c, s, still)[f.leftArm], f.c.positions[f.leftArm]);
}

TEST(AnatomyRig, GazeTurnsTheEyeJoint) {
  const Figure f = t_pose_figure();
  FaceState s;
  s.leftEye.yaw = 0.3f;  // toward the character's left
  const auto p = pose(f.c, s);
  const glm::vec3 centre(0.03f, 1.65f, 0.08f);
  EXPECT_NEAR(p[f.eyeFront].x, centre.x + 0.012f * std::sin(0.3f), 1e-5f);
  EXPECT_NEAR(p[f.eyeFront].z, centre.z + 0.012f * std::cos(0.3f), 1e-5f);
  EXPECT_NEAR(p[f.eyeFront].y, centre.y, 1e-5f);
  // AU63 (eyes up, 25 degrees in the ARKit mapping) at full intensity turns it up.
  FaceState up;
  up.actionUnits.set(63, Side::Both, 1.0f);
  const auto q = pose(f.c, up);
  EXPECT_GT(q[f.eyeFront].y, centre.y + 0.012f * std::sin(0.35f));
  EXPECT_NEAR(q[f.face].x, f.c.positions[f.face].x, 1e-6f);
}

TEST(AnatomyRig, HeadPoseTurnsHeadAndNeckJoints) {
  const Figure f = t_pose_figure();
  FaceState s;
  s.head.yaw = 0.5f;
  const auto p = pose(f.c, s);
  // Neck and head joints lie on the vertical through x = z = 0: their shares add up to the
  // whole yaw about it.
  EXPECT_NEAR(p[f.face].x, 0.1f * std::sin(0.5f), 1e-5f);
  EXPECT_NEAR(p[f.face].z, 0.1f * std::cos(0.5f), 1e-5f);
  EXPECT_NEAR(p[f.face].y, 1.7f, 1e-5f);
  EXPECT_EQ(p[f.hips], f.c.positions[f.hips]);
  // The eye goes with the head.
  EXPECT_GT(p[f.eyeFront].x, 0.03f + 0.08f * std::sin(0.4f));
  // AU51 (head turn left) too.
  FaceState au;
  au.actionUnits.set(51, Side::Both, 1.0f);
  EXPECT_GT(pose(f.c, au)[f.face].x, 0.05f);
}

TEST(AnatomyRig, BreathingIsSmallAndDeterministicInTime) {
  const Figure f = t_pose_figure();
  FaceState s;
  s.time = 0.0;
  const auto exhaled = pose(f.c, s);
  s.time = 0.5 / static_cast<double>(kBreathingRateHz);  // full inhalation
  const auto inhaled = pose(f.c, s);
  const auto again = pose(f.c, s);
  EXPECT_EQ(inhaled, again) << "the same time gives the same frame";
  const float headMove = glm::length(inhaled[f.face] - exhaled[f.face]);
  EXPECT_GT(headMove, 1e-3f);
  EXPECT_LT(headMove, 6e-3f);
  const float armRise = inhaled[f.leftArm].y - exhaled[f.leftArm].y;
  EXPECT_GT(armRise, 1e-3f);
  EXPECT_LT(armRise, 8e-3f);
  s.time = 1.0 / static_cast<double>(kBreathingRateHz);  // a whole breath later
  const auto next = pose(f.c, s);
  EXPECT_LT(glm::length(next[f.face] - exhaled[f.face]), 1e-5f);
  EXPECT_EQ(inhaled[f.hips], exhaled[f.hips]);
}

}  // namespace
}  // namespace vagus

// ----------------------------------------------------------------------------- VRM extensions

namespace vagus {
namespace {

// The T-pose figure written as glTF with VRoid-style joint names, a blink target and a VRM
// extension added to its JSON: VRM 0.x (`vrm1` false) or 1.0.
std::optional<Character> vrm_figure(const Figure& f, bool vrm1, std::string* error) {
  Character c = f.c;
  Material m;
  m.name = "body";
  m.kind = MaterialKind::Skin;
  c.materials.push_back(m);
  Submesh s;
  s.indexCount = static_cast<std::uint32_t>(c.indices.size());
  s.vertexCount = static_cast<std::uint32_t>(c.positions.size());
  c.submeshes.push_back(s);
  MorphTarget blink;
  blink.name = "Fcl_EYE_Close";
  blink.vertices = {f.eyeFront};
  blink.deltas = {glm::vec3(0.001f, -0.004f, 0.002f)};
  c.expressions.push_back(blink);
  const auto dir = test::unique_temp_dir("vagus-anatomy-vrm");
  const auto file = dir / "figure.gltf";
  if (!save_gltf(c, file, error)) return std::nullopt;
  nlohmann::json j;
  {
    std::ifstream in(file);
    j = nlohmann::json::parse(in);
  }
  const char* vroid[] = {"J_Bip_C_Hips", "J_Bip_C_Spine", "J_Bip_C_Chest", "J_Bip_C_Neck", "J_Bip_C_Head",
                         "J_Adj_L_FaceEye", "J_Adj_R_FaceEye", "J_Bip_L_Shoulder", "J_Bip_L_UpperArm",
                         "J_Bip_L_LowerArm", "J_Bip_R_Shoulder", "J_Bip_R_UpperArm", "J_Bip_R_LowerArm"};
  const char* bones[] = {"hips", "spine", "chest", "neck", "head", "leftEye", "rightEye", "leftShoulder",
                         "leftUpperArm", "leftLowerArm", "rightShoulder", "rightUpperArm", "rightLowerArm"};
  for (std::size_t i = 0; i < std::size(vroid); ++i) j["nodes"][i]["name"] = vroid[i];
  const int meshNode = static_cast<int>(j["nodes"].size()) - 1;
  if (!vrm1) {
    nlohmann::json list = nlohmann::json::array();
    for (std::size_t i = 0; i < std::size(bones); ++i) list.push_back({{"bone", bones[i]}, {"node", i}});
    j["extensions"]["VRM"] = {
        {"humanoid", {{"humanBones", list}}},
        {"blendShapeMaster",
         {{"blendShapeGroups",
           {{{"name", "Blink"}, {"presetName", "blink"}, {"binds", {{{"mesh", 0}, {"index", 0}, {"weight", 100}}}}},
            {{"name", "Wink"}, {"presetName", "unknown"}, {"binds", {{{"mesh", 0}, {"index", 0}, {"weight", 50}}}}}}}}}};
  } else {
    nlohmann::json map = nlohmann::json::object();
    for (std::size_t i = 0; i < std::size(bones); ++i) map[bones[i]] = {{"node", i}};
    j["extensions"]["VRMC_vrm"] = {
        {"humanoid", {{"humanBones", map}}},
        {"expressions",
         {{"preset", {{"blink", {{"morphTargetBinds", {{{"node", meshNode}, {"index", 0}, {"weight", 0.5}}}}}}}}}}};
  }
  {
    std::ofstream out(file);
    out << j.dump();
  }
  return load_gltf(file, error);
}

TEST(AnatomyVrm, Vrm0HumanoidPresetsAndTurnToFacePlusZ) {
  const Figure f = t_pose_figure();
  std::string error;
  auto c = vrm_figure(f, false, &error);
  ASSERT_TRUE(c) << error;
  EXPECT_EQ(c->anatomy.scheme, NamingScheme::Vrm);
  ASSERT_GE(c->anatomy.joint(JointRole::Head), 0);
  EXPECT_EQ(c->joints[static_cast<std::size_t>(c->anatomy.joint(JointRole::Head))].name, "J_Bip_C_Head");
  EXPECT_EQ(c->joints[static_cast<std::size_t>(c->anatomy.joint(JointRole::LeftUpperArm))].name, "J_Bip_L_UpperArm");
  // Turned 180 degrees about +Y: what faced -Z faces +Z, its left is at -X now.
  ASSERT_EQ(c->positions.size(), f.c.positions.size());
  for (std::size_t i = 0; i < f.c.positions.size(); ++i) {
    EXPECT_NEAR(c->positions[i].x, -f.c.positions[i].x, 1e-6f);
    EXPECT_NEAR(c->positions[i].y, f.c.positions[i].y, 1e-6f);
    EXPECT_NEAR(c->positions[i].z, -f.c.positions[i].z, 1e-6f);
  }
  const int blink = c->find_expression("Fcl_EYE_Close");
  ASSERT_GE(blink, 0);
  EXPECT_NEAR(c->expressions[static_cast<std::size_t>(blink)].deltas[0].x, -0.001f, 1e-6f);
  EXPECT_NEAR(c->expressions[static_cast<std::size_t>(blink)].deltas[0].z, -0.002f, 1e-6f);
  ASSERT_EQ(c->expressionPresets.size(), 2u);
  EXPECT_EQ(c->expressionPresets[0].preset, "blink");
  ASSERT_EQ(c->expressionPresets[0].morphs.size(), 1u);
  EXPECT_EQ(c->expressionPresets[0].morphs[0].first, "Fcl_EYE_Close");
  EXPECT_FLOAT_EQ(c->expressionPresets[0].morphs[0].second, 1.0f);
  EXPECT_EQ(c->expressionPresets[1].preset, "Wink");  // a custom group by its name
  EXPECT_FLOAT_EQ(c->expressionPresets[1].morphs[0].second, 0.5f);
  // The joints turned with the mesh: the still pose gives the turned figure back.
  FaceState s;
  BodyPoseOptions still;
  still.relaxArms = false;
  still.breathe = false;
  const auto p = pose(*c, s, still);
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_LT(glm::length(p[i] - c->positions[i]), 1e-5f) << i;
  // And the arms come down on the turned figure too.
  const auto relaxed = pose(*c, s);
  EXPECT_LT(relaxed[f.leftArm].y, c->positions[f.leftArm].y - 0.1f);
  EXPECT_LT(relaxed[f.leftArm].x, -0.15f);  // the left arm now at -X stays there
}

TEST(AnatomyVrm, Vrm1HumanoidAndPresetsWithoutTurning) {
  const Figure f = t_pose_figure();
  std::string error;
  auto c = vrm_figure(f, true, &error);
  ASSERT_TRUE(c) << error;
  EXPECT_EQ(c->anatomy.scheme, NamingScheme::Vrm);
  EXPECT_EQ(c->joints[static_cast<std::size_t>(c->anatomy.joint(JointRole::LeftEye))].name, "J_Adj_L_FaceEye");
  for (std::size_t i = 0; i < f.c.positions.size(); ++i) EXPECT_EQ(c->positions[i], f.c.positions[i]);
  ASSERT_EQ(c->expressionPresets.size(), 1u);
  EXPECT_EQ(c->expressionPresets[0].preset, "blink");
  ASSERT_EQ(c->expressionPresets[0].morphs.size(), 1u);
  EXPECT_FLOAT_EQ(c->expressionPresets[0].morphs[0].second, 0.5f);
}

TEST(AnatomyVrm, TooManyHumanBonesIsRefused) {
  const Figure f = t_pose_figure();
  Character c = f.c;
  Material m;
  c.materials.push_back(m);
  Submesh s;
  s.indexCount = static_cast<std::uint32_t>(c.indices.size());
  s.vertexCount = static_cast<std::uint32_t>(c.positions.size());
  c.submeshes.push_back(s);
  const auto file = test::unique_temp_dir("vagus-anatomy-vrm-hostile") / "figure.gltf";
  std::string error;
  ASSERT_TRUE(save_gltf(c, file, &error)) << error;
  nlohmann::json j;
  {
    std::ifstream in(file);
    j = nlohmann::json::parse(in);
  }
  nlohmann::json list = nlohmann::json::array();
  for (int i = 0; i < 1000; ++i) list.push_back({{"bone", "head"}, {"node", 0}});
  j["extensions"]["VRM"] = {{"humanoid", {{"humanBones", list}}}};
  {
    std::ofstream out(file);
    out << j.dump();
  }
  EXPECT_FALSE(load_gltf(file, &error));
  EXPECT_NE(error.find("kMaxVrmHumanBones"), std::string::npos) << error;
}

}  // namespace
}  // namespace vagus

// ----------------------------------------------------------------------------- The camera

namespace vagus {
namespace {

constexpr int kW = 640, kH = 480;

// The share of the frame's height between two heights (the points at x = 0, the given z).
float frame_share(const Camera& cam, float yLow, float yHigh, float z) {
  glm::vec2 a, b;
  EXPECT_TRUE(project_to_pixel(cam, kW, kH, glm::vec3(0.0f, yLow, z), a));
  EXPECT_TRUE(project_to_pixel(cam, kW, kH, glm::vec3(0.0f, yHigh, z), b));
  return (a.y - b.y) / static_cast<float>(kH);
}

bool in_frame(const Camera& cam, const glm::vec3& p) {
  glm::vec2 px;
  return project_to_pixel(cam, kW, kH, p, px) && px.x >= 0 && px.x <= kW && px.y >= 0 && px.y <= kH;
}

TEST(AnatomyCamera, HeadFramingOfIctAndTheBuiltinHeadIsKept) {
  std::string log;
  auto ict = load_character("ict", &log);
  ASSERT_TRUE(ict) << log;
  for (const Character* c : {static_cast<const Character*>(&test::builtin()), static_cast<const Character*>(&*ict)}) {
    // The framing from the fitted eyes, as it always was.
    const glm::vec3 mid = 0.5f * (c->leftEye.centre + c->rightEye.centre);
    const float iod = glm::length(c->leftEye.centre - c->rightEye.centre);
    const Camera cam = camera_preset(CameraView::Front, *c, float(kW) / kH);
    const glm::vec3 target = mid + glm::vec3(0.0f, -0.85f * iod, -0.4f * iod);
    EXPECT_LT(glm::length(cam.target - target), 1e-6f) << c->name;
    const float distance = 2.15f * iod / std::tan(0.5f * cam.fovY);
    EXPECT_LT(glm::length(cam.eye - (target + distance * glm::vec3(0.0f, 0.04f, 1.0f))), 1e-5f) << c->name;
  }
  // The face from brow to chin fills at least 40 % of the front view.
  const Camera cam = camera_preset(CameraView::Front, *ict, float(kW) / kH);
  const Anatomy& a = ict->anatomy;
  ASSERT_TRUE(a.has(Landmark::Chin));
  const float brow = a.at(Landmark::LeftUpperLid).y + 0.02f;  // the brow about 2 cm above the lid
  EXPECT_GE(frame_share(cam, a.at(Landmark::Chin).y, brow, a.at(Landmark::Chin).z), 0.40f);
}

// A 1.8 m figure: the T-pose skeleton with a head of 8 vertices skinned to its head joint and
// feet at the floor, no eyes fitted.
Character standing_figure() {
  Figure f = t_pose_figure();
  Character& c = f.c;
  for (int k = 0; k < 8; ++k) {
    c.positions.push_back(glm::vec3(k & 1 ? 0.08f : -0.08f, k & 2 ? 1.8f : 1.57f, k & 4 ? 0.1f : -0.1f));
    c.jointIndices.emplace_back(4, 0, 0, 0);
    c.jointWeights.emplace_back(1.0f, 0.0f, 0.0f, 0.0f);
  }
  for (float x : {-0.1f, 0.1f}) {
    c.positions.push_back(glm::vec3(x, 0.0f, 0.05f));
    c.jointIndices.emplace_back(0, 0, 0, 0);
    c.jointWeights.emplace_back(1.0f, 0.0f, 0.0f, 0.0f);
  }
  c.normals.assign(c.positions.size(), glm::vec3(0, 0, 1));
  c.anatomy = find_anatomy(c);
  return c;
}

TEST(AnatomyCamera, FullFigureWithoutEyesFramesTheHeadBox) {
  const Character c = standing_figure();
  const Anatomy& a = c.anatomy;
  ASSERT_TRUE(a.hasHead);
  EXPECT_NEAR(a.headMin.y, 1.57f, 1e-6f);
  EXPECT_NEAR(a.headMax.y, 1.8f, 1e-6f);
  EXPECT_NEAR(a.bodyMin.y, 0.0f, 1e-6f);
  const Camera cam = camera_preset(CameraView::Front, c, float(kW) / kH);
  // Brow to chin: the lower 55 % of an adult head (crown to chin).
  const float chin = a.headMin.y, brow = a.headMin.y + 0.55f * (a.headMax.y - a.headMin.y);
  EXPECT_GE(frame_share(cam, chin, brow, a.headMax.z), 0.40f);
  EXPECT_TRUE(in_frame(cam, a.headMin));
  EXPECT_TRUE(in_frame(cam, a.headMax));
  EXPECT_FALSE(in_frame(cam, glm::vec3(0.0f, 1.0f, 0.05f))) << "the hips are out of the frame";
}

TEST(AnatomyCamera, EyeJointsFrameTheFace) {
  Character c = standing_figure();
  ASSERT_TRUE(fit_avatar_eyes(c));
  const Camera cam = camera_preset(CameraView::Front, c, float(kW) / kH);
  glm::vec2 eye;
  ASSERT_TRUE(project_to_pixel(cam, kW, kH, c.leftEye.centre, eye));
  EXPECT_GT(eye.x, kW / 2) << "the character's left is on the viewer's right";
  EXPECT_GT(eye.y, 0.15f * kH);
  EXPECT_LT(eye.y, 0.5f * kH);
  // Eye to chin (the head's bottom) is most of a face: over a quarter of the frame.
  EXPECT_GE(frame_share(cam, c.anatomy.headMin.y, c.leftEye.centre.y, 0.1f), 0.25f);
}

TEST(AnatomyCamera, BodyViewFramesTheWholeFigure) {
  const Character c = standing_figure();
  CameraView view;
  ASSERT_TRUE(parse_camera_view("body", view));
  EXPECT_EQ(view, CameraView::Body);
  EXPECT_STREQ(kCameraViewNames[static_cast<std::size_t>(CameraView::Body)], "body");
  const Camera cam = camera_preset(view, c, float(kW) / kH);
  const Anatomy& a = c.anatomy;
  for (const glm::vec3& p : {a.bodyMin, a.bodyMax, glm::vec3(a.bodyMin.x, a.bodyMax.y, a.bodyMax.z),
                             glm::vec3(a.bodyMax.x, a.bodyMin.y, a.bodyMin.z)})
    EXPECT_TRUE(in_frame(cam, p));
  EXPECT_GE(frame_share(cam, a.bodyMin.y, a.bodyMax.y, 0.0f), 0.85f);
  // Portrait frames fit the arms' span too.
  const Camera tall = camera_preset(view, c, 0.5f);
  glm::vec2 hand;
  ASSERT_TRUE(project_to_pixel(tall, 320, 640, glm::vec3(a.bodyMax.x, 1.45f, 0.0f), hand));
  EXPECT_LE(hand.x, 320.0f);
}

}  // namespace
}  // namespace vagus
