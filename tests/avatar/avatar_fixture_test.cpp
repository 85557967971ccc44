// The test-avatar generator (tests/support/avatar_fixture.h): each naming scheme's GLB loads
// through the glTF importer with the joints, shapes, textures and materials its truth promises;
// the shapes move the parts of the face they are named for; the file itself carries what the
// importer does not read yet (VRM maps, JOINTS_1, KHR_texture_transform).
#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <string>

#include <glm/gtc/quaternion.hpp>
#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include "avatar_fixture.h"
#include "temp_dir.h"
#include "vagus/character_io.h"
#include "vagus/face_channels.h"
#include "vagus/rig.h"

namespace {

using vagus::test::AvatarNaming;
using vagus::test::AvatarOptions;
using vagus::test::AvatarTruth;

vagus::Character load(const AvatarOptions& o, AvatarTruth& truth) {
  const auto bytes = vagus::test::make_avatar_glb(o, &truth);
  std::string error;
  auto c = vagus::load_gltf_memory(bytes.data(), bytes.size(), &error);
  if (!c) ADD_FAILURE() << error;
  return c ? std::move(*c) : vagus::Character{};
}

// The file as tinygltf reads it, images left undecoded.
tinygltf::Model raw(const AvatarOptions& o, AvatarTruth* truth = nullptr) {
  const auto bytes = vagus::test::make_avatar_glb(o, truth);
  tinygltf::TinyGLTF gltf;
  gltf.SetImageLoader([](tinygltf::Image*, const int, std::string*, std::string*, int, int,
                         const unsigned char*, int, void*) { return true; },
                      nullptr);
  tinygltf::Model m;
  std::string err, warn;
  EXPECT_TRUE(gltf.LoadBinaryFromMemory(&m, &err, &warn, bytes.data(),
                                        static_cast<unsigned int>(bytes.size())))
      << err;
  return m;
}

int joint_index(const vagus::Character& c, const std::string& name) {
  for (std::size_t i = 0; i < c.joints.size(); ++i)
    if (c.joints[i].name == name) return static_cast<int>(i);
  return -1;
}

const vagus::Material* material(const vagus::Character& c, const std::string& name) {
  for (const auto& m : c.materials)
    if (m.name == name) return &m;
  return nullptr;
}

float nearest(const vagus::Character& c, const glm::vec3& p, std::uint32_t* which = nullptr) {
  float best = 1e30f;
  for (std::uint32_t i = 0; i < c.positions.size(); ++i) {
    const float d = glm::distance(c.positions[i], p);
    if (d < best) {
      best = d;
      if (which) *which = i;
    }
  }
  return best;
}


// The 52 ARKit shapes as Ready Player Me names them (the face outputs' table).
const auto& kArkit = vagus::kArkitShapeNames;

class EachNaming : public ::testing::TestWithParam<AvatarNaming> {};

TEST_P(EachNaming, LoadsWithTheCountsOfItsTruth) {
  AvatarOptions o;
  o.naming = GetParam();
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  ASSERT_FALSE(c.positions.empty());
  EXPECT_EQ(c.indices.size() / 3, static_cast<std::size_t>(t.triangles));
  EXPECT_GT(t.triangles, 5000);  // detail 1: about 6k
  EXPECT_LT(t.triangles, 8000);
  EXPECT_EQ(c.joints.size(), static_cast<std::size_t>(t.joints));
  for (const std::string* name : {&t.headJoint, &t.neckJoint, &t.leftEyeJoint, &t.rightEyeJoint,
                                  &t.leftUpperArmJoint, &t.rightUpperArmJoint}) {
    ASSERT_FALSE(name->empty());
    EXPECT_GE(joint_index(c, *name), 0) << *name;
  }
  EXPECT_EQ(c.expressions.size(), static_cast<std::size_t>(t.morphTargets));
  EXPECT_EQ(t.morphTargets, 52);
  for (const char* name : kArkit) EXPECT_GE(c.find_expression(name), 0) << name;
  EXPECT_EQ(c.textures.size(), static_cast<std::size_t>(t.textures));
  EXPECT_EQ(t.textures, 4);  // skin colour, skin normal, eye, hair
  EXPECT_EQ(c.materials.size(), static_cast<std::size_t>(t.materials));
  for (const std::string* name : {&t.skinMaterial, &t.eyeMaterial, &t.teethMaterial,
                                  &t.hairMaskMaterial, &t.hairBlendMaterial})
    EXPECT_NE(material(c, *name), nullptr) << *name;
  EXPECT_EQ(c.jointIndices.size(), c.positions.size());
  EXPECT_EQ(c.jointWeights.size(), c.positions.size());
}

TEST_P(EachNaming, SkinnedFigureFillsTheBoundsOfItsTruth) {
  AvatarOptions o;
  o.naming = GetParam();
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  glm::vec3 lo(1e30f), hi(-1e30f);
  for (const auto& p : c.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  // A T-pose figure 1.75 m tall with its feet on the ground and its arms out.
  EXPECT_NEAR(t.bodyMin.y, 0.0f, 0.003f);
  EXPECT_NEAR(t.bodyMax.y, 1.75f, 0.02f);
  EXPECT_GT(t.bodyMax.x - t.bodyMin.x, 1.6f);
  EXPECT_LT(t.bodyMax.z - t.bodyMin.z, 0.4f);
  // Every naming as its truth: the importer turns VRM 0.x figures (which face -Z) to face +Z.
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(lo[k], t.bodyMin[k], 1e-4f) << k;
    EXPECT_NEAR(hi[k], t.bodyMax[k], 1e-4f) << k;
  }
  EXPECT_LT(nearest(c, t.noseTip), 0.004f);
  EXPECT_GT(t.noseTip.z, t.leftEyeCentre.z);
}

std::string naming_name(const ::testing::TestParamInfo<AvatarNaming>& param) {
  constexpr std::array<const char*, 5> kSchemes = {"ReadyPlayerMe", "Vrm0", "Vrm1", "Mpfb", "Unreal"};
  return kSchemes[static_cast<std::size_t>(param.param)];
}

INSTANTIATE_TEST_SUITE_P(AvatarFixture, EachNaming,
                         ::testing::Values(AvatarNaming::ReadyPlayerMe, AvatarNaming::Vrm0,
                                           AvatarNaming::Vrm1, AvatarNaming::Mpfb,
                                           AvatarNaming::Unreal),
                         naming_name);

TEST(AvatarFixture, NamesJointsAsEachSchemeDoes) {
  const std::array<std::pair<AvatarNaming, std::array<const char*, 4>>, 5> expected{{
      {AvatarNaming::ReadyPlayerMe, {"Hips", "Spine2", "LeftEye", "LeftForeArm"}},
      {AvatarNaming::Vrm0, {"J_Bip_C_Hips", "J_Bip_C_UpperChest", "J_Adj_L_FaceEye", "J_Bip_L_LowerArm"}},
      {AvatarNaming::Vrm1, {"J_Bip_C_Hips", "J_Bip_C_Head", "J_Adj_R_FaceEye", "J_Bip_R_UpperLeg"}},
      {AvatarNaming::Mpfb, {"root", "spine01", "eye.L", "lowerarm01.L"}},
      {AvatarNaming::Unreal, {"pelvis", "spine_03", "FACIAL_L_Eye", "calf_l"}},
  }};
  for (const auto& [naming, names] : expected) {
    AvatarOptions o;
    o.naming = naming;
    AvatarTruth t;
    const vagus::Character c = load(o, t);
    for (const char* name : names) EXPECT_GE(joint_index(c, name), 0) << name;
  }
  AvatarTruth t;
  load({}, t);
  EXPECT_EQ(t.headJoint, "Head");
  EXPECT_EQ(t.headMesh, "Wolf3D_Head");
  EXPECT_EQ(t.skinMaterial, "Wolf3D_Skin");
  EXPECT_EQ(t.eyeMaterial, "Wolf3D_Eye");
  EXPECT_EQ(t.teethMaterial, "Wolf3D_Teeth");
}

TEST(AvatarFixture, ParentsComeFirstAndBindAtTheJoints) {
  AvatarTruth t;
  const vagus::Character c = load({}, t);
  for (std::size_t i = 0; i < c.joints.size(); ++i) EXPECT_LT(c.joints[i].parent, static_cast<int>(i));
  // The eye joints sit at the eye centres: their inverse bind takes the centre to the origin.
  const int eye = joint_index(c, t.leftEyeJoint);
  ASSERT_GE(eye, 0);
  const glm::vec4 at = c.joints[static_cast<std::size_t>(eye)].inverseBind * glm::vec4(t.leftEyeCentre, 1.0f);
  EXPECT_LT(glm::length(glm::vec3(at)), 1e-5f);
}

TEST(AvatarFixture, BentElbowCarriesTheHandAndLeavesTheUpperArm) {
  AvatarTruth t;
  const vagus::Character c = load({}, t);
  const int fore = joint_index(c, "LeftForeArm");
  ASSERT_GE(fore, 0);
  vagus::RigPose pose;
  pose.expressionWeights.assign(c.expressions.size(), 0.0f);
  for (const auto& j : c.joints) pose.jointRotations.push_back(j.restRotation);
  // A quarter turn about +Z at the elbow (0.45, 1.40, 0) lifts the forearm and hand straight up.
  pose.jointRotations[static_cast<std::size_t>(fore)] =
      glm::angleAxis(glm::radians(90.0f), glm::vec3(0.0f, 0.0f, 1.0f));
  vagus::DeformerOptions options;
  options.normals = false;
  vagus::Deformer deformer(c, options);
  vagus::DeformedMesh out;
  deformer.deform(pose, out);
  ASSERT_EQ(out.positions.size(), c.positions.size());
  std::uint32_t tip = 0;
  float tipX = 0.0f;
  for (std::uint32_t v = 0; v < c.positions.size(); ++v)
    if (c.positions[v].x > tipX) {
      tipX = c.positions[v].x;
      tip = v;
    }
  const glm::vec3 expected(0.45f, 1.40f + (tipX - 0.45f), c.positions[tip].z);
  EXPECT_LT(glm::distance(out.positions[tip], expected), 0.01f);
  for (std::uint32_t v = 0; v < c.positions.size(); ++v)
    if (c.positions[v].x > 0.2f && c.positions[v].x < 0.35f && std::abs(c.positions[v].y - 1.40f) < 0.06f) {
      EXPECT_LT(glm::distance(out.positions[v], c.positions[v]), 1e-4f);
    }
}

TEST(AvatarFixture, EyesAreSkinnedWhollyToTheirJoints) {
  for (const bool eyeJoints : {true, false}) {
    AvatarOptions o;
    o.eyeJoints = eyeJoints;
    AvatarTruth t;
    const vagus::Character c = load(o, t);
    const int head = joint_index(c, t.headJoint);
    const int left = eyeJoints ? joint_index(c, t.leftEyeJoint) : head;
    const int right = eyeJoints ? joint_index(c, t.rightEyeJoint) : head;
    ASSERT_GE(left, 0);
    ASSERT_GE(right, 0);
    EXPECT_EQ(joint_index(c, "LeftEye") >= 0, eyeJoints);
    int eyeVertices = 0;
    for (const auto& s : c.submeshes) {
      if (s.name != t.eyeMaterial) continue;
      for (std::uint32_t v = s.firstVertex; v < s.firstVertex + s.vertexCount; ++v) {
        const bool isLeft = c.positions[v].x > 0.0f;
        const glm::vec3 centre = isLeft ? t.leftEyeCentre : t.rightEyeCentre;
        EXPECT_NEAR(glm::distance(c.positions[v], centre), t.eyeRadius, 1e-4f);
        EXPECT_EQ(c.jointIndices[v][0], isLeft ? left : right);
        EXPECT_FLOAT_EQ(c.jointWeights[v][0], 1.0f);
        ++eyeVertices;
      }
    }
    EXPECT_GT(eyeVertices, 200);
  }
}

TEST(AvatarFixture, BodyWeightsBlendAtTheJoints) {
  AvatarTruth t;
  const vagus::Character c = load({}, t);
  const int arm = joint_index(c, "LeftArm"), fore = joint_index(c, "LeftForeArm");
  ASSERT_GE(arm, 0);
  ASSERT_GE(fore, 0);
  // Around the elbow (x = 0.45) the upper and lower arm share the skin; along the upper arm
  // the arm joint has it alone.
  int shared = 0, alone = 0;
  for (std::size_t v = 0; v < c.positions.size(); ++v) {
    const glm::vec3 p = c.positions[v];
    if (std::abs(p.y - 1.40f) > 0.06f || p.x < 0.2f) continue;
    float wa = 0.0f, wf = 0.0f, sum = 0.0f;
    for (int k = 0; k < 4; ++k) {
      sum += c.jointWeights[v][k];
      if (c.jointIndices[v][k] == arm) wa += c.jointWeights[v][k];
      if (c.jointIndices[v][k] == fore) wf += c.jointWeights[v][k];
    }
    EXPECT_NEAR(sum, 1.0f, 1e-4f);
    if (std::abs(p.x - 0.45f) < 0.01f && wa > 0.2f && wf > 0.2f) ++shared;
    if (p.x > 0.25f && p.x < 0.38f && wa > 0.999f) ++alone;
  }
  EXPECT_GT(shared, 8);
  EXPECT_GT(alone, 20);
}

TEST(AvatarFixture, EightInfluencesFillJointsOne) {
  AvatarOptions o;
  o.eightInfluences = true;
  const tinygltf::Model m = raw(o);
  const tinygltf::Model four = raw({});
  int withSecondSet = 0;
  for (const auto& mesh : m.meshes)
    for (const auto& p : mesh.primitives)
      if (p.attributes.count("JOINTS_1") && p.attributes.count("WEIGHTS_1")) ++withSecondSet;
  EXPECT_GE(withSecondSet, 2);  // head and body at least
  for (const auto& mesh : four.meshes)
    for (const auto& p : mesh.primitives) EXPECT_EQ(p.attributes.count("JOINTS_1"), 0u);
  // The body's influences 5..8 are real (non-zero) and all eight sum to one.
  const auto& body = m.meshes[1].primitives[0];
  const auto& acc0 = m.accessors[static_cast<std::size_t>(body.attributes.at("WEIGHTS_0"))];
  const auto& acc1 = m.accessors[static_cast<std::size_t>(body.attributes.at("WEIGHTS_1"))];
  auto floats = [&](const tinygltf::Accessor& a) {
    const auto& view = m.bufferViews[static_cast<std::size_t>(a.bufferView)];
    return reinterpret_cast<const float*>(m.buffers[0].data.data() + view.byteOffset + a.byteOffset);
  };
  const float* w0 = floats(acc0);
  const float* w1 = floats(acc1);
  for (std::size_t v = 0; v < acc0.count; v += 97) {
    float sum = 0.0f;
    for (int k = 0; k < 4; ++k) sum += w0[v * 4 + static_cast<std::size_t>(k)] + w1[v * 4 + static_cast<std::size_t>(k)];
    EXPECT_NEAR(sum, 1.0f, 1e-4f);
    EXPECT_GT(w1[v * 4 + 3], 0.0f);
    EXPECT_GE(w0[v * 4 + 3], w1[v * 4]);  // heaviest first
  }
  AvatarTruth t;
  EXPECT_FALSE(load(o, t).positions.empty());
}

// The largest displacement of a shape and the vertex it moves most.
struct Motion {
  float largest = 0.0f;
  glm::vec3 at{0.0f}, delta{0.0f};
};
Motion motion(const vagus::Character& c, const std::string& name) {
  Motion m;
  const int e = c.find_expression(name);
  if (e < 0) return m;
  const auto& t = c.expressions[static_cast<std::size_t>(e)];
  for (std::size_t i = 0; i < t.vertices.size(); ++i)
    if (glm::length(t.deltas[i]) > m.largest) {
      m.largest = glm::length(t.deltas[i]);
      m.at = c.positions[t.vertices[i]];
      m.delta = t.deltas[i];
    }
  return m;
}

TEST(AvatarFixture, ShapesAreLocalisedWhereTheirNamesSay) {
  AvatarOptions o;
  o.detail = 2;
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  for (const char* name : kArkit) {
    const Motion m = motion(c, name);
    EXPECT_GT(m.largest, 0.002f) << name;
    EXPECT_LT(m.largest, 0.025f) << name;
    EXPECT_GT(m.at.z, t.leftEyeCentre.z - 0.06f) << name;  // the front of the head
    EXPECT_GT(m.at.y, t.headMin.y - 0.01f) << name;
  }
  // eyeBlinkLeft: the left upper lid comes down, and nothing on the right moves.
  const Motion blink = motion(c, "eyeBlinkLeft");
  EXPECT_LT(glm::distance(blink.at, t.leftEyeCentre), 0.025f);
  EXPECT_GT(blink.at.y, t.leftEyeCentre.y);
  EXPECT_LT(blink.delta.y, -0.005f);
  const auto& bl = c.expressions[static_cast<std::size_t>(c.find_expression("eyeBlinkLeft"))];
  for (std::uint32_t v : bl.vertices) EXPECT_GT(c.positions[v].x, 0.0f);
  // jawOpen: the chin goes down and back, the lower teeth with it; above the mouth nothing.
  const auto& jaw = c.expressions[static_cast<std::size_t>(c.find_expression("jawOpen"))];
  std::uint32_t chin = 0;
  nearest(c, t.chin, &chin);
  bool chinMoves = false, teethMove = false;
  for (std::size_t i = 0; i < jaw.vertices.size(); ++i) {
    const glm::vec3 p = c.positions[jaw.vertices[i]];
    EXPECT_LT(p.y, t.leftMouthCorner.y + 0.004f);
    if (jaw.vertices[i] == chin) {
      chinMoves = true;
      EXPECT_LT(jaw.deltas[i].y, -0.008f);
      EXPECT_LT(jaw.deltas[i].z, 0.0f);
    }
    for (const auto& s : c.submeshes)
      if (s.name == t.teethMaterial && jaw.vertices[i] >= s.firstVertex &&
          jaw.vertices[i] < s.firstVertex + s.vertexCount)
        teethMove = true;
  }
  EXPECT_TRUE(chinMoves);
  EXPECT_TRUE(teethMove);
  // mouthSmileLeft: the left corner goes up and out.
  const Motion smile = motion(c, "mouthSmileLeft");
  EXPECT_LT(glm::distance(smile.at, t.leftMouthCorner), 0.01f);
  EXPECT_GT(smile.delta.y, 0.003f);
  EXPECT_GT(smile.delta.x, 0.002f);
  const Motion smileR = motion(c, "mouthSmileRight");
  EXPECT_LT(glm::distance(smileR.at, t.rightMouthCorner), 0.01f);
  EXPECT_LT(smileR.delta.x, -0.002f);
  // browInnerUp: both inner brows rise, above the eyes.
  const Motion brow = motion(c, "browInnerUp");
  EXPECT_GT(brow.delta.y, 0.004f);
  EXPECT_GT(brow.at.y, t.leftEyeCentre.y + 0.01f);
  EXPECT_LT(std::abs(brow.at.x), 0.025f);
}

TEST(AvatarFixture, LandmarksLieOnTheHead) {
  AvatarOptions o;
  o.detail = 2;
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  for (const glm::vec3* p : {&t.noseTip, &t.leftMouthCorner, &t.rightMouthCorner, &t.chin})
    EXPECT_LT(nearest(c, *p), 0.004f);
  EXPECT_GT(t.leftMouthCorner.x, 0.01f);
  EXPECT_LT(t.rightMouthCorner.x, -0.01f);
  EXPECT_GT(t.noseTip.z, t.leftMouthCorner.z);
  EXPECT_LT(t.chin.y, t.leftMouthCorner.y);
  EXPECT_LT(t.headMin.y, t.chin.y + 0.01f);
  EXPECT_NEAR(t.headMax.y, 1.75f, 0.005f);
  EXPECT_NEAR(glm::distance(t.leftEyeCentre, t.rightEyeCentre), 0.064f, 0.002f);
  EXPECT_FLOAT_EQ(t.eyeRadius, 0.012f);
}

TEST(AvatarFixture, VisemesFollowTheArkitShapes) {
  AvatarOptions o;
  o.extraMorphTargets = 8;
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  EXPECT_EQ(t.morphTargets, 60);
  EXPECT_EQ(c.expressions.size(), 60u);
  for (const char* name : {"viseme_sil", "viseme_PP", "viseme_FF", "viseme_TH", "viseme_DD",
                           "viseme_kk", "viseme_CH", "viseme_SS"})
    EXPECT_GT(motion(c, name).largest, 0.0005f) << name;
  EXPECT_LT(c.find_expression("viseme_aa"), 0);
}

TEST(AvatarFixture, HairCardsAreMaskedAndBlended) {
  AvatarTruth t;
  const vagus::Character c = load({}, t);
  const vagus::Material* mask = material(c, t.hairMaskMaterial);
  const vagus::Material* blend = material(c, t.hairBlendMaterial);
  ASSERT_NE(mask, nullptr);
  ASSERT_NE(blend, nullptr);
  EXPECT_EQ(mask->alphaMode, vagus::AlphaMode::Mask);
  EXPECT_EQ(blend->alphaMode, vagus::AlphaMode::Blend);
  ASSERT_TRUE(mask->baseColourMap.present());
  const vagus::Texture& hair = c.textures[static_cast<std::size_t>(mask->baseColourMap.texture)];
  int opaque = 0, clear = 0;
  for (std::size_t p = 0; p + 3 < hair.pixels.size(); p += 4) {
    if (hair.pixels[p + 3] == 255) {
      ++opaque;
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(hair.pixels[p + static_cast<std::size_t>(k)] / 255.0f, t.hairColour[k], 1.0f / 255.0f);
    } else if (hair.pixels[p + 3] == 0) {
      ++clear;
    }
  }
  EXPECT_GT(opaque, 1000);
  EXPECT_GT(clear, 1000);
  const tinygltf::Model m = raw({});
  for (const auto& g : m.materials)
    if (g.name == t.hairMaskMaterial || g.name == t.hairBlendMaterial) {
      EXPECT_TRUE(g.doubleSided) << g.name;
      if (g.name == t.hairMaskMaterial) {
        EXPECT_DOUBLE_EQ(g.alphaCutoff, 0.5);
      }
    }
  AvatarOptions bald;
  bald.hairCards = false;
  AvatarTruth tb;
  const vagus::Character cb = load(bald, tb);
  EXPECT_EQ(tb.textures, 3);
  EXPECT_EQ(material(cb, t.hairMaskMaterial), nullptr);
  EXPECT_LT(tb.triangles, t.triangles);
}

TEST(AvatarFixture, EyeTextureHasScleraIrisAndPupil) {
  AvatarTruth t;
  const vagus::Character c = load({}, t);
  const vagus::Material* eye = material(c, t.eyeMaterial);
  ASSERT_NE(eye, nullptr);
  ASSERT_TRUE(eye->baseColourMap.present());
  const vagus::Texture& tex = c.textures[static_cast<std::size_t>(eye->baseColourMap.texture)];
  ASSERT_GT(tex.width, 0);
  ASSERT_EQ(tex.pixels.size(), static_cast<std::size_t>(tex.width * tex.height * 4));
  auto row = [&](float v) {  // the texel at UV v, the front pole at v = 0
    const std::size_t y = static_cast<std::size_t>(v * static_cast<float>(tex.height));
    const std::uint8_t* p = &tex.pixels[y * static_cast<std::size_t>(tex.width) * 4];
    return glm::vec3(p[0], p[1], p[2]) / 255.0f;
  };
  EXPECT_LT(glm::length(row(0.01f)), 0.15f);                          // pupil
  EXPECT_LT(glm::distance(row(0.12f), t.irisColour), 0.02f);          // iris
  EXPECT_LT(glm::distance(row(0.6f), t.scleraColour), 0.02f);         // sclera
  // The eye's UVs put the front pole (+Z) at v = 0.
  for (const auto& s : c.submeshes)
    if (s.name == t.eyeMaterial)
      for (std::uint32_t v = s.firstVertex; v < s.firstVertex + s.vertexCount; ++v)
        if (c.uvs[v].y < 0.05f) {
          EXPECT_GT(c.positions[v].z, (c.positions[v].x > 0 ? t.leftEyeCentre : t.rightEyeCentre).z + 0.011f);
        }
}

TEST(AvatarFixture, SkinTextureIsJpegOrPngOfTheSkinColour) {
  for (const bool jpeg : {true, false}) {
    AvatarOptions o;
    o.jpegSkin = jpeg;
    AvatarTruth t;
    const vagus::Character c = load(o, t);
    const tinygltf::Model m = raw(o);
    const vagus::Material* skin = material(c, t.skinMaterial);
    ASSERT_NE(skin, nullptr);
    ASSERT_TRUE(skin->baseColourMap.present());
    const int image = m.textures[static_cast<std::size_t>(skin->baseColourMap.texture)].source;
    EXPECT_EQ(m.images[static_cast<std::size_t>(image)].mimeType, jpeg ? "image/jpeg" : "image/png");
    const vagus::Texture& tex = c.textures[static_cast<std::size_t>(skin->baseColourMap.texture)];
    glm::vec3 sum(0.0f);
    const std::size_t n = tex.pixels.size() / 4;
    for (std::size_t p = 0; p < n; ++p)
      sum += glm::vec3(tex.pixels[p * 4], tex.pixels[p * 4 + 1], tex.pixels[p * 4 + 2]) / 255.0f;
    EXPECT_LT(glm::distance(sum / static_cast<float>(n), t.skinColour), 0.01f);
  }
}

TEST(AvatarFixture, TextureTransformIsNamedAndUsed) {
  AvatarOptions o;
  o.textureTransform = true;
  AvatarTruth t;
  const tinygltf::Model m = raw(o, &t);
  EXPECT_NE(std::find(m.extensionsUsed.begin(), m.extensionsUsed.end(), "KHR_texture_transform"),
            m.extensionsUsed.end());
  int transformed = 0;
  for (const auto& g : m.materials) {
    const auto it = g.pbrMetallicRoughness.baseColorTexture.extensions.find("KHR_texture_transform");
    if (it == g.pbrMetallicRoughness.baseColorTexture.extensions.end()) continue;
    ++transformed;
    ASSERT_TRUE(it->second.Get("scale").IsArray());
    EXPECT_DOUBLE_EQ(it->second.Get("scale").Get(0).GetNumberAsDouble(), 0.5);
  }
  EXPECT_EQ(transformed, 2);  // the head's and the body's skin
  const tinygltf::Model plain = raw({});
  EXPECT_TRUE(plain.extensionsUsed.empty());
  EXPECT_FALSE(load(o, t).positions.empty());
}

TEST(AvatarFixture, Vrm0CarriesHumanBonesAndBlendShapeGroups) {
  AvatarOptions o;
  o.naming = AvatarNaming::Vrm0;
  AvatarTruth t;
  const tinygltf::Model m = raw(o, &t);
  EXPECT_NE(std::find(m.extensionsUsed.begin(), m.extensionsUsed.end(), "VRM"), m.extensionsUsed.end());
  ASSERT_TRUE(m.extensions.count("VRM"));
  const auto& vrm = m.extensions.at("VRM");
  const auto& bones = vrm.Get("humanoid").Get("humanBones");
  ASSERT_TRUE(bones.IsArray());
  std::set<std::string> seen;
  for (std::size_t i = 0; i < bones.ArrayLen(); ++i) {
    const std::string bone = bones.Get(static_cast<int>(i)).Get("bone").Get<std::string>();
    const int node = bones.Get(static_cast<int>(i)).Get("node").GetNumberAsInt();
    seen.insert(bone);
    if (bone == "head") {
      EXPECT_EQ(m.nodes[static_cast<std::size_t>(node)].name, t.headJoint);
    }
    if (bone == "leftEye") {
      EXPECT_EQ(m.nodes[static_cast<std::size_t>(node)].name, t.leftEyeJoint);
    }
  }
  for (const char* b : {"hips", "spine", "chest", "neck", "head", "leftEye", "rightUpperArm", "leftFoot"})
    EXPECT_TRUE(seen.count(b)) << b;
  const auto& groups = vrm.Get("blendShapeMaster").Get("blendShapeGroups");
  bool blinkLeft = false;
  for (std::size_t i = 0; i < groups.ArrayLen(); ++i) {
    const auto& g = groups.Get(static_cast<int>(i));
    if (g.Get("presetName").Get<std::string>() != "blink_l") continue;
    blinkLeft = true;
    const auto& bind = g.Get("binds").Get(0);
    const auto& mesh = m.meshes[static_cast<std::size_t>(bind.Get("mesh").GetNumberAsInt())];
    EXPECT_EQ(mesh.name, t.headMesh);
    const auto& names = mesh.extras.Get("targetNames");
    EXPECT_EQ(names.Get(bind.Get("index").GetNumberAsInt()).Get<std::string>(), "eyeBlinkLeft");
    EXPECT_DOUBLE_EQ(bind.Get("weight").GetNumberAsDouble(), 100.0);
  }
  EXPECT_TRUE(blinkLeft);
}

TEST(AvatarFixture, Vrm1CarriesHumanBonesAndExpressionPresets) {
  AvatarOptions o;
  o.naming = AvatarNaming::Vrm1;
  AvatarTruth t;
  const tinygltf::Model m = raw(o, &t);
  EXPECT_NE(std::find(m.extensionsUsed.begin(), m.extensionsUsed.end(), "VRMC_vrm"), m.extensionsUsed.end());
  ASSERT_TRUE(m.extensions.count("VRMC_vrm"));
  const auto& vrm = m.extensions.at("VRMC_vrm");
  const auto& bones = vrm.Get("humanoid").Get("humanBones");
  ASSERT_TRUE(bones.IsObject());
  EXPECT_EQ(m.nodes[static_cast<std::size_t>(bones.Get("head").Get("node").GetNumberAsInt())].name, t.headJoint);
  EXPECT_EQ(m.nodes[static_cast<std::size_t>(bones.Get("rightEye").Get("node").GetNumberAsInt())].name, t.rightEyeJoint);
  const auto& bind = vrm.Get("expressions").Get("preset").Get("blinkLeft").Get("morphTargetBinds").Get(0);
  const auto& node = m.nodes[static_cast<std::size_t>(bind.Get("node").GetNumberAsInt())];
  ASSERT_GE(node.mesh, 0);
  const auto& mesh = m.meshes[static_cast<std::size_t>(node.mesh)];
  EXPECT_EQ(mesh.name, t.headMesh);
  EXPECT_EQ(mesh.extras.Get("targetNames").Get(bind.Get("index").GetNumberAsInt()).Get<std::string>(), "eyeBlinkLeft");
  EXPECT_DOUBLE_EQ(bind.Get("weight").GetNumberAsDouble(), 1.0);
  EXPECT_TRUE(vrm.Get("expressions").Get("preset").Has("aa"));
}

TEST(AvatarFixture, BenchmarkAvatarIsAboutFiftyThousandTriangles) {
  AvatarOptions o;
  o.detail = 3;
  o.extraMorphTargets = 8;
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  EXPECT_GT(t.triangles, 40000);
  EXPECT_LT(t.triangles, 60000);
  EXPECT_EQ(c.indices.size() / 3, static_cast<std::size_t>(t.triangles));
  EXPECT_EQ(c.expressions.size(), 60u);
  EXPECT_GE(t.textures, 4);
  EXPECT_LE(t.textures, 8);
}

TEST(AvatarFixture, WithoutAFaceThereAreNoShapesEyesOrTeeth) {
  AvatarOptions o;
  o.face = false;
  AvatarTruth t;
  const vagus::Character c = load(o, t);
  EXPECT_TRUE(c.expressions.empty());
  EXPECT_EQ(t.morphTargets, 0);
  EXPECT_TRUE(t.eyeMaterial.empty());
  EXPECT_EQ(t.eyeRadius, 0.0f);
  EXPECT_LT(joint_index(c, "LeftEye"), 0);
  EXPECT_GE(joint_index(c, "Head"), 0);
  for (const auto& s : c.submeshes) EXPECT_NE(s.name, "Wolf3D_Teeth");
  EXPECT_FALSE(c.positions.empty());
}

TEST(AvatarFixture, WritesTheSameBytesToAFile) {
  const auto dir = vagus::test::unique_temp_dir("vagus-avatar");
  std::filesystem::create_directories(dir);
  const auto file = dir / "avatar.glb";
  AvatarTruth t;
  vagus::test::write_avatar_glb(file, {}, &t);
  std::string error;
  const auto c = vagus::load_gltf(file, &error);
  ASSERT_TRUE(c) << error;
  EXPECT_EQ(c->indices.size() / 3, static_cast<std::size_t>(t.triangles));
  EXPECT_EQ(std::filesystem::file_size(file), vagus::test::make_avatar_glb({}).size());
  std::filesystem::remove_all(dir);
}

}  // namespace
