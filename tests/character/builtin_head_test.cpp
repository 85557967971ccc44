// The built-in head and the default-character entry point.
#include <cmath>
#include <set>

#include "fixtures.h"
#include "vagus/rig.h"

namespace vagus {
namespace {

TEST(BuiltinHead, IsAWellFormedCharacter) {
  const Character& c = test::builtin();
  EXPECT_EQ(c.name, "builtin-head");
  ASSERT_GT(c.positions.size(), 1000u);
  EXPECT_EQ(c.normals.size(), c.positions.size());
  EXPECT_EQ(c.uvs.size(), c.positions.size());
  ASSERT_EQ(c.indices.size() % 3, 0u);
  for (std::uint32_t i : c.indices) ASSERT_LT(i, c.positions.size());
  std::uint32_t next = 0;
  for (const auto& s : c.submeshes) {
    EXPECT_EQ(s.firstIndex, next) << s.name;
    next += s.indexCount;
    ASSERT_LT(static_cast<std::size_t>(s.material), c.materials.size());
    for (std::uint32_t k = s.firstIndex; k < s.firstIndex + s.indexCount; ++k) {
      ASSERT_GE(c.indices[k], s.firstVertex) << s.name;
      ASSERT_LT(c.indices[k], s.firstVertex + s.vertexCount) << s.name;
    }
  }
  EXPECT_EQ(next, c.indices.size());
  std::set<MaterialKind> kinds;
  for (const auto& m : c.materials) kinds.insert(m.kind);
  for (MaterialKind k : {MaterialKind::Skin, MaterialKind::Sclera, MaterialKind::Iris,
                         MaterialKind::MouthSocket})
    EXPECT_TRUE(kinds.count(k));
}

TEST(BuiltinHead, HasTheArkitShapesTheRigDrives) {
  const Character& c = test::builtin();
  for (const char* name : {"eyeBlink_L", "eyeBlink_R", "jawOpen", "mouthSmile_L", "mouthSmile_R",
                           "browInnerUp_L", "browInnerUp_R", "browDown_L", "browDown_R",
                           "eyeWide_L", "eyeWide_R"}) {
    const int i = c.find_expression(name);
    ASSERT_GE(i, 0) << name;
    EXPECT_FALSE(c.expressions[static_cast<std::size_t>(i)].vertices.empty()) << name;
  }
  // Left shapes move the character's left (+X) side.
  for (const char* name : {"mouthSmile_L", "browDown_L", "eyeBlink_L"}) {
    const auto& t = c.expressions[static_cast<std::size_t>(c.find_expression(name))];
    double x = 0.0;
    for (std::uint32_t v : t.vertices) x += c.positions[v].x;
    EXPECT_GT(x / static_cast<double>(t.vertices.size()), 0.005) << name;
  }
  std::string log;
  auto rig = CharacterRig::create(c, &log);
  ASSERT_TRUE(rig) << log;
  EXPECT_GE(rig->rig().mapping().covered_action_units(), 30);
  // Every non-optional term of the ARKit mapping finds its shape on the built-in head.
  EXPECT_TRUE(rig->rig().warnings().empty()) << log;
}

TEST(BuiltinHead, EyesAreFittedToTheirSclera) {
  const Character& c = test::builtin();
  EXPECT_NEAR(c.leftEye.radius, 0.012f, 2e-4f);
  EXPECT_NEAR(c.leftEye.centre.x, 0.032f, 2e-4f);
  EXPECT_NEAR(c.rightEye.centre.x, -0.032f, 2e-4f);
  EXPECT_NEAR(c.leftEye.centre.y, c.rightEye.centre.y, 1e-5f);
  EXPECT_GE(c.leftEye.firstVertex, c.skinVertexCount);
  EXPECT_LE(c.rightEye.firstVertex + c.rightEye.vertexCount, c.positions.size());
}

TEST(BuiltinHead, NormalsPointOutOfTheHead) {
  const Character& c = test::builtin();
  int outward = 0, total = 0;
  for (std::uint32_t i = 0; i < c.skinVertexCount; ++i) {
    const glm::vec3 p = c.positions[i];
    if (p.y < 0.0f || std::fabs(p.x) < 0.05f) continue;  // the cranium's sides
    ++total;
    if (glm::dot(c.normals[i], glm::vec3(p.x, 0.0f, 0.0f)) > 0.0f) ++outward;
  }
  ASSERT_GT(total, 50);
  EXPECT_GT(outward, total * 95 / 100);
}

TEST(DefaultCharacter, LogSaysWhichAndWhere) {
  std::string log;
  const Character c = load_default_character(&log);
  EXPECT_FALSE(c.positions.empty());
  // ICT-FaceKit in either case: the full asset where the search path has it, else the compact
  // copy in data/assets. The built-in head is never the default of a source tree.
  EXPECT_EQ(c.name, "ict-facekit") << log;
  EXPECT_NE(log.find(test::ict_dir() ? "ict-facekit" : "(compact)"), std::string::npos) << log;
}

}  // namespace
}  // namespace vagus
