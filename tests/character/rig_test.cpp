// The AU rig: mapping files, FaceState -> morph weights, and the deformation (AU12 corners,
// AU45 lids, eye rotation, head pose, identity), on ICT-FaceKit and on the built-in head.
#include <cmath>
#include <cstdlib>
#include <fstream>

#include "fixtures.h"
#include "temp_dir.h"
#include "vagus/rig.h"

namespace vagus {
namespace {

// ICT-FaceKit landmarks (README, Multi-PIE 68): mouth corners 48 and 54.
constexpr std::uint32_t kIctMouthCornerA = 5708, kIctMouthCornerB = 6213;

AuMapping mapping_for(const Character& c) {
  std::string log;
  auto m = default_au_mapping(c, &log);
  EXPECT_TRUE(m.has_value()) << log;
  return m ? *m : AuMapping{};
}

DeformedMesh deform(const Character& c, const FaceState& s) {
  CharacterRig rig(c, mapping_for(c));
  return rig.update(s);
}

// The skin vertex nearest to a point (x, y) on the front of the face.
std::uint32_t front_vertex_near(const Character& c, float x, float y) {
  std::uint32_t best = 0;
  float bestD = 1e9f;
  for (std::uint32_t i = 0; i < c.skinVertexCount; ++i) {
    const glm::vec3 p = c.positions[i];
    if (p.z < c.leftEye.centre.z - 0.03f) continue;
    const float d = (p.x - x) * (p.x - x) + (p.y - y) * (p.y - y);
    if (d < bestD) {
      bestD = d;
      best = i;
    }
  }
  return best;
}

// Is any skin vertex in front of the eye's pupil (the lid covers it)?
bool pupil_covered(const Character& c, const std::vector<glm::vec3>& pos, const Eye& e) {
  for (std::uint32_t i = 0; i < c.skinVertexCount; ++i) {
    const glm::vec3 d = pos[i] - e.centre;
    if (std::fabs(d.x) < 0.2f * e.radius && std::fabs(d.y) < 0.15f * e.radius &&
        d.z > 0.8f * e.radius)
      return true;
  }
  return false;
}

glm::vec3 centroid(const std::vector<glm::vec3>& p, std::uint32_t first, std::uint32_t count) {
  glm::vec3 s(0.0f);
  for (std::uint32_t i = first; i < first + count; ++i) s += p[i];
  return s / static_cast<float>(count);
}

// ------------------------------------------------------------------------------ Mapping files

TEST(AuMapping, BuiltInMappingsCoverAtLeastThirtyActionUnits) {
  for (const char* file : {"au_mapping_ict.json", "au_mapping_arkit.json"}) {
    std::string error;
    auto m = load_au_mapping(rig_data_dir() / file, &error);
    ASSERT_TRUE(m.has_value()) << error;
    EXPECT_GE(m->covered_action_units(), 30) << file;
    // The paper's AUs and the ones this module promises.
    for (int au : {1, 2, 4, 5, 6, 7, 9, 10, 12, 14, 15, 17, 20, 23, 24, 25, 26, 27, 43, 45, 46,
                   51, 52, 53, 54, 55, 56, 57, 58, 61, 62, 63, 64})
      EXPECT_NE(m->find(au), nullptr) << file << " AU" << au;
  }
}

TEST(AuMapping, IctMappingResolvesEveryTermOnIct) {
  VAGUS_REQUIRE_ICT(c);
  Rig rig(*c, mapping_for(*c));
  EXPECT_TRUE(rig.warnings().empty()) << rig.warnings().front();
}

TEST(AuMapping, ReadmeTableIsFollowed) {
  std::string error;
  auto m = load_au_mapping(rig_data_dir() / "au_mapping_ict.json", &error);
  ASSERT_TRUE(m) << error;
  auto first_morph = [&](int au, int side) {
    const ActionUnitRig* a = m->find(au);
    if (!a) return std::string();
    const auto& list = side == 0 ? a->left : side == 1 ? a->right : a->both;
    return list.empty() ? std::string() : list.front().target;
  };
  EXPECT_EQ(first_morph(12, 0), "mouthSmile_L");
  EXPECT_EQ(first_morph(12, 1), "mouthSmile_R");
  EXPECT_EQ(first_morph(1, 0), "browInnerUp_L");
  EXPECT_EQ(first_morph(9, 1), "noseSneer_R");
  EXPECT_EQ(first_morph(18, 2), "mouthPucker");
  EXPECT_EQ(first_morph(27, 2), "jawOpen");
  EXPECT_EQ(first_morph(45, 0), "eyeBlink_L");
  EXPECT_EQ(m->find(51)->both.front().channel, RigChannel::HeadYaw);
  EXPECT_GT(m->find(51)->both.front().weight, 0.0f);  // turn left: yaw > 0
  EXPECT_EQ(m->find(62)->both.front().channel, RigChannel::EyeYaw);
  EXPECT_LT(m->find(62)->both.front().weight, 0.0f);  // eyes right: yaw < 0
}

TEST(AuMapping, MalformedFilesAreErrorValues) {
  std::string error;
  EXPECT_FALSE(parse_au_mapping("{", &error));
  EXPECT_NE(error.find("JSON"), std::string::npos);
  EXPECT_FALSE(parse_au_mapping(R"({"format":"x","version":1,"actionUnits":[]})", &error));
  EXPECT_FALSE(parse_au_mapping(R"({"format":"vagus-au-mapping","version":2,"actionUnits":[]})",
                                &error));
  const std::string head = R"({"format":"vagus-au-mapping","version":1,"actionUnits":[)";
  EXPECT_FALSE(parse_au_mapping(head + R"({"au":0,"both":[]}]})", &error));
  EXPECT_NE(error.find("outside"), std::string::npos) << error;
  EXPECT_FALSE(parse_au_mapping(head + R"({"au":100}]})", &error));
  EXPECT_FALSE(parse_au_mapping(head + R"({"au":12},{"au":12}]})", &error));
  EXPECT_NE(error.find("twice"), std::string::npos) << error;
  EXPECT_FALSE(parse_au_mapping(head + R"({"au":12,"left":[{"weight":1}]}]})", &error));
  EXPECT_FALSE(parse_au_mapping(head + R"({"au":51,"both":[{"head":"spin","degrees":3}]}]})",
                                &error));
  EXPECT_FALSE(parse_au_mapping(head + R"({"au":51,"both":[{"head":"yaw"}]}]})", &error));
  EXPECT_FALSE(parse_au_mapping(head + R"({"au":5,"left":[{"joint":"j","axis":[0,0,0],"degrees":3}]}]})",
                                &error));
  EXPECT_FALSE(load_au_mapping("/nonexistent/mapping.json", &error));
  auto ok = parse_au_mapping(
      head + R"({"au":5,"left":[{"joint":"lid","axis":[2,0,0],"degrees":90}]}]})", &error);
  ASSERT_TRUE(ok) << error;
  EXPECT_NEAR(ok->actionUnits[0].left[0].weight, 1.5707963f, 1e-5f);
  EXPECT_NEAR(ok->actionUnits[0].left[0].axis.x, 1.0f, 1e-6f);
}

TEST(AuMapping, DataDirIsOverridable) {
  const auto dir = vagus::test::unique_temp_dir("vagus-rig-data-test");
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "au_mapping_arkit.json");
    f << R"({"format":"vagus-au-mapping","version":1,"name":"override",)"
      << R"("actionUnits":[{"au":12,"left":[{"morph":"mouthSmile_L","weight":0.5}]}]})";
  }
  ::setenv("VAGUS_RIG_DATA", dir.c_str(), 1);
  std::string log;
  auto m = default_au_mapping(test::builtin(), &log);
  ::unsetenv("VAGUS_RIG_DATA");
  ASSERT_TRUE(m) << log;
  EXPECT_EQ(m->name, "override");
  EXPECT_EQ(m->covered_action_units(), 1);
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------------- Rig eval

// Avatars exported with Apple's ARKit names (Ready Player Me, VRoid) write the side as a word:
// the same mapping reaches them, with no warning, and drives the same shapes.
TEST(Rig, ArkitSideWordsReachTheMappingsUnderscoreNames) {
  Character c = test::builtin();
  for (auto& t : c.expressions) {
    const std::string& n = t.name;
    if (n.size() > 2 && n.compare(n.size() - 2, 2, "_L") == 0) t.name = n.substr(0, n.size() - 2) + "Left";
    else if (n.size() > 2 && n.compare(n.size() - 2, 2, "_R") == 0) t.name = n.substr(0, n.size() - 2) + "Right";
  }
  ASSERT_LT(c.find_expression_exactly("mouthSmile_L"), 0);
  const int smileL = c.find_expression_exactly("mouthSmileLeft");
  ASSERT_GE(smileL, 0);
  EXPECT_EQ(c.find_expression("mouthSmile_L"), smileL);
  EXPECT_EQ(c.find_expression("eyeBlinkRight"), c.find_expression_exactly("eyeBlinkRight"));
  EXPECT_LT(c.find_expression("mouthSmile_X"), 0);
  Rig renamed(c, mapping_for(c));
  for (const auto& w : renamed.warnings()) EXPECT_EQ(w.find("mouthSmile"), std::string::npos) << w;
  FaceState s;
  s.actionUnits.set(12, Side::Left, 0.4f);
  s.leftEye.lidClosure = 1.0f;
  const RigPose p = renamed.evaluate(s);
  EXPECT_NEAR(p.expressionWeights[static_cast<std::size_t>(smileL)], 0.4f, 1e-6f);
  EXPECT_NEAR(p.expressionWeights[static_cast<std::size_t>(c.find_expression_exactly("eyeBlinkLeft"))], 1.0f, 1e-6f);
}

TEST(Rig, IntensitiesBlendLinearlyAndClamp) {
  const Character& c = test::builtin();
  Rig rig(c, mapping_for(c));
  const int smileL = c.find_expression("mouthSmile_L");
  const int smileR = c.find_expression("mouthSmile_R");
  ASSERT_GE(smileL, 0);
  FaceState s;
  s.actionUnits.set(12, Side::Left, 0.4f);
  RigPose p = rig.evaluate(s);
  EXPECT_NEAR(p.expressionWeights[static_cast<std::size_t>(smileL)], 0.4f, 1e-6f);
  EXPECT_EQ(p.expressionWeights[static_cast<std::size_t>(smileR)], 0.0f);
  // AU13 adds 0.3 of its intensity to the same shape: the sum is linear, then clamped.
  s.actionUnits.set(13, Side::Left, 0.5f);
  p = rig.evaluate(s);
  EXPECT_NEAR(p.expressionWeights[static_cast<std::size_t>(smileL)], 0.4f + 0.15f, 1e-6f);
  s.actionUnits.set(12, Side::Left, 5.0f);  // out of range intensities clamp to 1
  p = rig.evaluate(s);
  EXPECT_EQ(p.expressionWeights[static_cast<std::size_t>(smileL)], 1.0f);
  s.actionUnits.set(12, Side::Left, std::nanf(""));
  s.actionUnits.set(13, Side::Left, 0.0f);
  p = rig.evaluate(s);
  EXPECT_EQ(p.expressionWeights[static_cast<std::size_t>(smileL)], 0.0f);
}

TEST(Rig, LidClosureAndBlinkAuMergeByMax) {
  const Character& c = test::builtin();
  Rig rig(c, mapping_for(c));
  const auto blinkL = static_cast<std::size_t>(c.find_expression("eyeBlink_L"));
  FaceState s;
  s.leftEye.lidClosure = 0.7f;
  s.actionUnits.set(45, Side::Left, 0.6f);
  RigPose p = rig.evaluate(s);
  EXPECT_NEAR(p.expressionWeights[blinkL], 0.7f, 1e-6f);  // not 1.3
}

TEST(Rig, HeadAndEyeActionUnitsAddToTheFaceState) {
  const Character& c = test::builtin();
  Rig rig(c, mapping_for(c));
  FaceState s;
  s.head.yaw = 0.1f;
  s.actionUnits.set(51, Side::Both, 1.0f);  // head turn left, 35 degrees
  s.actionUnits.set(64, Side::Both, 1.0f);  // eyes down, 25 degrees
  RigPose p = rig.evaluate(s);
  EXPECT_NEAR(p.head.yaw, 0.1f + 35.0f * 0.0174533f, 1e-4f);
  EXPECT_NEAR(p.leftEye.pitch, -25.0f * 0.0174533f, 1e-4f);
  EXPECT_NEAR(p.rightEye.pitch, -25.0f * 0.0174533f, 1e-4f);
  s.head.yaw = 50.0f;  // limited
  EXPECT_LE(rig.evaluate(s).head.yaw, 80.0f * 0.0174533f + 1e-4f);
}

TEST(Rig, LidsFollowTheGaze) {
  const Character& c = test::builtin();
  Rig rig(c, mapping_for(c));
  FaceState s;
  s.leftEye.pitch = s.rightEye.pitch = 0.26f;  // 15 degrees up: half of the full 30
  RigPose p = rig.evaluate(s);
  EXPECT_NEAR(p.expressionWeights[static_cast<std::size_t>(c.find_expression("eyeLookUp_L"))],
              0.5f, 0.01f);
  EXPECT_EQ(p.expressionWeights[static_cast<std::size_t>(c.find_expression("eyeLookDown_L"))],
            0.0f);
}

// ----------------------------------------------------------------------------- Deformation

void expect_au12_lifts_corners(const Character& c, std::uint32_t cornerL, std::uint32_t cornerR) {
  ASSERT_GT(c.positions[cornerL].x, 0.0f);
  ASSERT_LT(c.positions[cornerR].x, 0.0f);
  FaceState s;
  s.actionUnits.set(12, Side::Both, 1.0f);
  const DeformedMesh m = deform(c, s);
  for (std::uint32_t v : {cornerL, cornerR}) {
    const glm::vec3 d = m.positions[v] - c.positions[v];
    EXPECT_GT(d.y, 0.002f) << "corner " << v << " moves up";
    EXPECT_GT(std::fabs(m.positions[v].x), std::fabs(c.positions[v].x)) << "and outward";
  }
  // One side at a time.
  FaceState left;
  left.actionUnits.set(12, Side::Left, 1.0f);
  const DeformedMesh ml = deform(c, left);
  EXPECT_GT(ml.positions[cornerL].y - c.positions[cornerL].y, 0.002f);
  EXPECT_LT(std::fabs(ml.positions[cornerR].y - c.positions[cornerR].y), 0.0005f);
}

TEST(Deform, Au12MovesMouthCornersUpAndOutwardIct) {
  VAGUS_REQUIRE_ICT(c);
  const bool aLeft = c->positions[kIctMouthCornerA].x > 0.0f;
  expect_au12_lifts_corners(*c, aLeft ? kIctMouthCornerA : kIctMouthCornerB,
                            aLeft ? kIctMouthCornerB : kIctMouthCornerA);
}

TEST(Deform, Au12MovesMouthCornersUpAndOutwardBuiltin) {
  const Character& c = test::builtin();
  expect_au12_lifts_corners(c, front_vertex_near(c, 0.026f, -0.045f),
                            front_vertex_near(c, -0.026f, -0.045f));
}

void expect_au45_closes_lids(const Character& c) {
  EXPECT_FALSE(pupil_covered(c, c.positions, c.leftEye));
  EXPECT_FALSE(pupil_covered(c, c.positions, c.rightEye));
  FaceState s;
  s.actionUnits.set(45, Side::Both, 1.0f);
  const DeformedMesh m = deform(c, s);
  EXPECT_TRUE(pupil_covered(c, m.positions, c.leftEye));
  EXPECT_TRUE(pupil_covered(c, m.positions, c.rightEye));
  // The realizer's merged lid closure alone does the same; a wink closes one eye.
  FaceState wink;
  wink.leftEye.lidClosure = 1.0f;
  const DeformedMesh w = deform(c, wink);
  EXPECT_TRUE(pupil_covered(c, w.positions, c.leftEye));
  EXPECT_FALSE(pupil_covered(c, w.positions, c.rightEye));
}

TEST(Deform, Au45ClosesLidsIct) {
  VAGUS_REQUIRE_ICT(c);
  expect_au45_closes_lids(*c);
}

TEST(Deform, Au45ClosesLidsBuiltin) { expect_au45_closes_lids(test::builtin()); }

void expect_eye_rotation_moves_iris(const Character& c, std::uint32_t irisFirst,
                                    std::uint32_t irisCount) {
  // The pupil's centre: the frontmost iris vertex.
  std::uint32_t pupil = irisFirst;
  for (std::uint32_t i = irisFirst; i < irisFirst + irisCount; ++i)
    if (c.positions[i].z > c.positions[pupil].z) pupil = i;
  const float arm = glm::distance(c.positions[pupil], c.leftEye.centre);
  EXPECT_GT(arm, 0.8f * c.leftEye.radius);
  FaceState s;
  s.leftEye.yaw = 0.35f;  // 20 degrees to the character's left
  DeformedMesh m = deform(c, s);
  EXPECT_NEAR(m.positions[pupil].x - c.positions[pupil].x, arm * std::sin(0.35f), 0.1f * arm);
  EXPECT_GT(centroid(m.positions, irisFirst, irisCount).x,
            centroid(c.positions, irisFirst, irisCount).x);
  // A rotation about the fitted centre keeps every eyeball vertex's distance to it.
  for (std::uint32_t i = c.leftEye.firstVertex; i < c.leftEye.firstVertex + c.leftEye.vertexCount;
       i += 37)
    EXPECT_NEAR(glm::distance(m.positions[i], c.leftEye.centre),
                glm::distance(c.positions[i], c.leftEye.centre), 1e-5f);
  // The right eye did not move.
  for (std::uint32_t i = c.rightEye.firstVertex;
       i < c.rightEye.firstVertex + c.rightEye.vertexCount; i += 37)
    EXPECT_EQ(m.positions[i], c.positions[i]);
  s.leftEye.yaw = 0.0f;
  s.leftEye.pitch = 0.3f;  // up
  m = deform(c, s);
  EXPECT_NEAR(m.positions[pupil].y - c.positions[pupil].y, arm * std::sin(0.3f), 0.1f * arm);
  // Seam copies follow their originals.
  for (std::size_t k = 0; k < c.seamSources.size(); ++k)
    ASSERT_EQ(m.positions[c.seam_first() + k], m.positions[c.seamSources[k]]);
}

TEST(Deform, EyeRotationMovesIrisIct) {
  VAGUS_REQUIRE_ICT(c);
  expect_eye_rotation_moves_iris(*c, 22221, 800);
}

TEST(Deform, EyeRotationMovesIrisBuiltin) {
  const Character& c = test::builtin();
  const Submesh* iris = nullptr;
  for (const auto& s : c.submeshes)
    if (s.name == "Iris left") iris = &s;
  ASSERT_NE(iris, nullptr);
  expect_eye_rotation_moves_iris(c, iris->firstVertex, iris->vertexCount);
}

void expect_head_pose_spares_neck_base(const Character& c) {
  CharacterRig rig(c, mapping_for(c));
  const NeckBlend nb = rig.deformer().neck();
  EXPECT_LT(nb.neckBaseY, nb.neckTopY);
  EXPECT_LT(nb.neckTopY, c.leftEye.centre.y);
  FaceState s;
  s.head.yaw = 0.4f;
  const DeformedMesh m = rig.update(s);
  // The eyes (in the head) swing toward the character's left about the pivot.
  EXPECT_GT(m.positions[c.leftEye.firstVertex].x - c.positions[c.leftEye.firstVertex].x, 0.01f);
  EXPECT_GT(m.leftEyeCentre.x, c.leftEye.centre.x + 0.01f);
  // The lower neck base does not move; a vertex halfway up the neck moves part of the way.
  float lowest = 1e9f;
  for (std::uint32_t i = 0; i < c.skinVertexCount; ++i) lowest = std::min(lowest, c.positions[i].y);
  int base = 0;
  for (std::uint32_t i = 0; i < c.skinVertexCount; ++i)
    if (c.positions[i].y < nb.neckBaseY) {
      ++base;
      ASSERT_EQ(m.positions[i], c.positions[i]) << "neck base vertex " << i;
    }
  EXPECT_GT(base, 10);
  // Pitch tilts the face up: the chin moves forward and up.
  FaceState up;
  up.head.pitch = 0.3f;
  const DeformedMesh mu = rig.update(up);
  const std::uint32_t chin = front_vertex_near(c, 0.0f, nb.neckTopY + 0.01f);
  EXPECT_GT(mu.positions[chin].z, c.positions[chin].z);
  // Roll > 0 tips the crown toward the character's left (+X).
  std::uint32_t crown = 0;
  for (std::uint32_t i = 0; i < c.skinVertexCount; ++i)
    if (c.positions[i].y > c.positions[crown].y) crown = i;
  FaceState roll;
  roll.head.roll = 0.3f;
  EXPECT_GT(rig.update(roll).positions[crown].x, c.positions[crown].x + 0.01f);
}

TEST(Deform, HeadPoseRotatesHeadNotLowerNeckIct) {
  VAGUS_REQUIRE_ICT(c);
  expect_head_pose_spares_neck_base(*c);
}

TEST(Deform, HeadPoseRotatesHeadNotLowerNeckBuiltin) {
  expect_head_pose_spares_neck_base(test::builtin());
}

TEST(Deform, NeutralStateGivesTheRestMeshAndUnitNormals) {
  const Character& c = test::builtin();
  const DeformedMesh m = deform(c, FaceState{});
  ASSERT_EQ(m.positions.size(), c.positions.size());
  for (std::size_t i = 0; i < c.positions.size(); ++i) ASSERT_EQ(m.positions[i], c.positions[i]);
  for (const auto& n : m.normals) ASSERT_NEAR(glm::length(n), 1.0f, 1e-4f);
  // The face looks at the viewer: the normal at the front of the head points to +Z.
  const std::uint32_t v = front_vertex_near(c, 0.0f, 0.0f);
  EXPECT_GT(m.normals[v].z, 0.8f);
}

TEST(Deform, IdentityModesReshapeTheFaceIct) {
  VAGUS_REQUIRE_ICT(c);
  FaceState s;
  s.identity = random_identity(c->identities.size(), 7);
  CharacterRig rig(*c, mapping_for(*c));
  const DeformedMesh a = rig.update(s);
  float maxMove = 0.0f;
  for (std::uint32_t i = 0; i < c->seam_first(); ++i)
    maxMove = std::max(maxMove, glm::distance(a.positions[i], c->positions[i]));
  EXPECT_GT(maxMove, 0.002f);
  EXPECT_LT(maxMove, 0.08f);
  // The eye rotates about its moved centre: its distance to every eyeball vertex is kept.
  FaceState turned = s;
  turned.leftEye.yaw = 0.3f;
  const DeformedMesh b = rig.update(turned);
  for (std::uint32_t i = c->leftEye.firstVertex; i < c->leftEye.firstVertex + 1570; i += 53)
    EXPECT_NEAR(glm::distance(b.positions[i], b.leftEyeCentre),
                glm::distance(a.positions[i], a.leftEyeCentre), 2e-4f);
  // Back to the neutral identity: the rest mesh again (the cached base is rebuilt).
  const DeformedMesh n = rig.update(FaceState{});
  for (std::uint32_t i = 0; i < c->seam_first(); i += 101) ASSERT_EQ(n.positions[i], c->positions[i]);
}

TEST(RandomIdentity, SeededAndNormal) {
  const auto a = random_identity(100, 42), b = random_identity(100, 42), d = random_identity(100, 43);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, d);
  const auto big = random_identity(20000, 1, 0.5f);
  double mean = 0.0, var = 0.0;
  for (float v : big) mean += v;
  mean /= static_cast<double>(big.size());
  for (float v : big) var += (v - mean) * (v - mean);
  var /= static_cast<double>(big.size());
  EXPECT_NEAR(mean, 0.0, 0.02);
  EXPECT_NEAR(std::sqrt(var), 0.5, 0.02);
  EXPECT_EQ(random_identity(0, 1).size(), 0u);
  EXPECT_EQ(random_identity(3, 1).size(), 3u);
}

TEST(CharacterRig, CreateWithBuiltInMappingLogsIt) {
  std::string log;
  auto rig = CharacterRig::create(test::builtin(), &log);
  ASSERT_TRUE(rig.has_value()) << log;
  EXPECT_NE(log.find("arkit"), std::string::npos) << log;
}

// limits.morphWeight lets a mapping extrapolate a shape; without it a summed weight stops at 1.
TEST(Rig, AntagonistPullsAShapePastRestOnlyAsFarAsNothingLiftsIt) {
  // AU1 lifts "inner", AU4 reverses it (the depressors lowering the inner brow), as the ICT
  // mapping's AU4 does with browInnerUp_L/R.
  const std::string json = R"({"format":"vagus-au-mapping","version":1,"limits":{"morphWeight":2.0},
    "actionUnits":[{"au":1,"both":[{"morph":"inner","weight":1.0}]},
                   {"au":4,"both":[{"morph":"inner","weight":-1.0}]}]})";
  std::string error;
  auto m = parse_au_mapping(json, &error);
  ASSERT_TRUE(m) << error;
  Character c = test::builtin();
  MorphTarget t;
  t.name = "inner";
  t.vertices = {0};
  t.deltas = {glm::vec3(0.0f, 0.001f, 0.0f)};
  c.expressions = {t};
  const Rig rig(c, *m);
  auto weight = [&](float au1, float au4) {
    FaceState s;
    s.actionUnits.set(1, Side::Both, au1);
    s.actionUnits.set(4, Side::Both, au4);
    return rig.evaluate(s).expressionWeights[0];
  };
  EXPECT_FLOAT_EQ(weight(0.0f, 1.0f), -1.0f) << "alone, the antagonist reverses the shape";
  EXPECT_FLOAT_EQ(weight(0.0f, 0.4f), -0.4f);
  EXPECT_FLOAT_EQ(weight(1.0f, 0.0f), 1.0f);
  EXPECT_FLOAT_EQ(weight(1.0f, 1.0f), 1.0f) << "AU1+4: the raise is kept";
  EXPECT_FLOAT_EQ(weight(0.5f, 1.0f), 0.5f) << "P - max(0, N - 2 P): P at half N keeps the raise";
  EXPECT_FLOAT_EQ(weight(0.25f, 1.0f), -0.25f) << "a weak raise under a strong antagonist";
  // The rule scales with intensity: the same combination at FACS grade B is the one at E,
  // smaller (AU1+4 in fear or sadness keeps its raised inner brows at every amount).
  for (float k : {0.2f, 0.45f, 0.6f})
    for (auto [au1, au4] : {std::pair{1.0f, 1.0f}, {0.5f, 1.0f}, {0.25f, 1.0f}, {0.75f, 0.5f}})
      EXPECT_NEAR(weight(k * au1, k * au4), k * weight(au1, au4), 1e-6f)
          << k << " " << au1 << " " << au4;
  // The deformer moves the vertex the other way.
  FaceState s;
  s.actionUnits.set(4, Side::Both, 1.0f);
  CharacterRig deformer(c, *m);
  EXPECT_NEAR(deformer.update(s).positions[0].y - c.positions[0].y, -0.001f, 1e-6f);
}

TEST(Deform, Au4LowersTheInnerBrowsMoreThanTheOuterIct) {
  VAGUS_REQUIRE_ICT(ictHead);
  const Character& c = *ictHead;
  // Skin vertices above the eyes, near the midline (the inner brow) and out past the eye (the
  // outer brow).
  const float browY = c.leftEye.centre.y + 2.2f * c.leftEye.radius;
  const float half = 0.5f * (c.leftEye.centre.x - c.rightEye.centre.x);
  const std::uint32_t in = front_vertex_near(c, 0.5f * half, browY);
  const std::uint32_t out = front_vertex_near(c, 1.3f * half, browY);
  const AuMapping full = mapping_for(c);
  AuMapping flat = full;  // AU4 as browDown alone, without its antagonist
  for (auto& au : flat.actionUnits)
    if (au.actionUnit == 4)
      for (auto* terms : {&au.left, &au.right, &au.both})
        std::erase_if(*terms, [](const RigTerm& t) { return t.weight < 0.0f; });
  FaceState s;
  s.actionUnits.set(4, Side::Both, 1.0f);
  const auto p = CharacterRig(c, full).update(s).positions;
  const auto f = CharacterRig(c, flat).update(s).positions;
  const float extraInner = f[in].y - p[in].y, extraOuter = f[out].y - p[out].y;
  EXPECT_GT(extraInner, 0.001f) << "the antagonist brings the inner brow further down";
  EXPECT_LT(extraOuter, 0.5f * extraInner) << "and the outer much less: the brows slant (anger)";
  // With AU1 the inner brow is raised again (sadness, fear: AU1+4).
  s.actionUnits.set(1, Side::Both, 1.0f);
  const auto q = CharacterRig(c, full).update(s).positions;
  EXPECT_GT(q[in].y, p[in].y + 0.001f);
}

TEST(AuMapping, MorphWeightLimitExtrapolatesWithinItsBound) {
  const std::string head = R"({"format":"vagus-au-mapping","version":1,)";
  const std::string aus = R"("actionUnits":[{"au":4,"both":[{"morph":"browDown_L","weight":2.0}]}]})";
  std::string error;
  for (const char* bad : {"0.5", "2.5", "\"x\""})
    EXPECT_FALSE(parse_au_mapping(head + R"("limits":{"morphWeight":)" + bad + "}," + aus, &error))
        << bad;
  auto plain = parse_au_mapping(head + aus, &error);
  auto extrapolated = parse_au_mapping(head + R"("limits":{"morphWeight":1.5},)" + aus, &error);
  ASSERT_TRUE(plain && extrapolated) << error;
  EXPECT_EQ(plain->maxMorphWeight, 1.0f);
  Character c = test::builtin();
  MorphTarget t;
  t.name = "browDown_L";
  t.vertices = {0};
  t.deltas = {glm::vec3(0.0f, -0.001f, 0.0f)};
  c.expressions = {t};
  FaceState s;
  s.actionUnits.set(4, Side::Both, 1.0f);
  EXPECT_FLOAT_EQ(Rig(c, *plain).evaluate(s).expressionWeights[0], 1.0f);
  EXPECT_FLOAT_EQ(Rig(c, *extrapolated).evaluate(s).expressionWeights[0], 1.5f);
  s.actionUnits.set(4, Side::Both, 0.5f);
  EXPECT_FLOAT_EQ(Rig(c, *extrapolated).evaluate(s).expressionWeights[0], 1.0f);
}

}  // namespace
}  // namespace vagus
