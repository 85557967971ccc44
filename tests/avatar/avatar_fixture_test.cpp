// The test-avatar generator (tests/support/avatar_fixture.h): each naming scheme's GLB loads
// through the glTF importer with the joints, shapes, textures and materials its truth promises.
#include <gtest/gtest.h>

#include "avatar_fixture.h"
#include "vagus/character_io.h"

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

TEST(AvatarFixture, ReadyPlayerMeLoadsWithItsCounts) {
  AvatarTruth t;
  const vagus::Character c = load({}, t);
  EXPECT_EQ(c.indices.size() / 3, static_cast<std::size_t>(t.triangles));
  EXPECT_EQ(c.joints.size(), static_cast<std::size_t>(t.joints));
  EXPECT_EQ(c.expressions.size(), 52u);
  EXPECT_GE(c.find_expression("eyeBlinkLeft"), 0);
  EXPECT_GE(c.find_expression("jawOpen"), 0);
  EXPECT_EQ(c.textures.size(), static_cast<std::size_t>(t.textures));
  EXPECT_EQ(c.materials.size(), static_cast<std::size_t>(t.materials));
}

}  // namespace
