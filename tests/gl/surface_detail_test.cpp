// The renderer's CPU-side surface data (CreaseField, vermilion) and its frame-skipping logic.
#include <cmath>

#include <gtest/gtest.h>

#include "gl/crease_field.h"
#include "gl/skin_maps.h"
#include "gl_test_support.h"

namespace vagus {
namespace {

// A flat skin patch in the z = 0 plane, UV = (x, y) / size, n x n quads.
Character skin_patch(int cells) {
  Character c;
  c.name = "patch";
  const float size = 0.05f;
  for (int j = 0; j <= cells; ++j)
    for (int i = 0; i <= cells; ++i) {
      const float u = static_cast<float>(i) / cells, v = static_cast<float>(j) / cells;
      c.positions.emplace_back(u * size, v * size, 0.0f);
      c.normals.emplace_back(0.0f, 0.0f, 1.0f);
      c.uvs.emplace_back(u, v);
    }
  const auto at = [cells](int i, int j) { return static_cast<std::uint32_t>(j * (cells + 1) + i); };
  for (int j = 0; j < cells; ++j)
    for (int i = 0; i < cells; ++i) {
      for (std::uint32_t v : {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1),
                              at(i, j + 1)})
        c.indices.push_back(v);
    }
  Material skin;
  skin.kind = MaterialKind::Skin;
  c.materials.push_back(skin);
  Submesh sm;
  sm.material = 0;
  sm.indexCount = static_cast<std::uint32_t>(c.indices.size());
  sm.vertexCount = static_cast<std::uint32_t>(c.positions.size());
  c.submeshes.push_back(sm);
  c.skinVertexCount = static_cast<std::uint32_t>(c.positions.size());
  return c;
}

// Mean q over the patch after scaling x by sx and y by sy (then rotating by `angle` in UV).
glm::vec2 mean_q(const Character& c, float sx, float sy, float angle = 0.0f) {
  gl::CreaseField field(c);
  std::vector<glm::vec3> moved(c.positions.size());
  const float ca = std::cos(angle), sa = std::sin(angle);
  for (std::size_t i = 0; i < moved.size(); ++i) {
    const glm::vec3 p = c.positions[i];
    // Scale along the rotated axes: R * S * R^T.
    const float a = ca * p.x + sa * p.y, b = -sa * p.x + ca * p.y;
    const float a2 = a * sx, b2 = b * sy;
    moved[i] = glm::vec3(ca * a2 - sa * b2, sa * a2 + ca * b2, 0.0f);
  }
  std::vector<glm::vec2> q(c.positions.size());
  EXPECT_TRUE(field.compute(moved, q));
  glm::vec2 sum(0.0f);
  for (const auto& v : q) sum += v;
  return sum / static_cast<float>(q.size());
}

TEST(CreaseField, RestPoseHasNoDirection) {
  const Character c = skin_patch(8);
  const glm::vec2 q = mean_q(c, 1.0f, 1.0f);
  EXPECT_NEAR(q.x, 0.0f, 1e-5f);
  EXPECT_NEAR(q.y, 0.0f, 1e-5f);
}

TEST(CreaseField, PointsAlongTheCompression) {
  const Character c = skin_patch(8);
  // Compressed along u: the compression direction's angle is 0, q = (cos 0, sin 0) = (1, 0).
  glm::vec2 q = mean_q(c, 0.9f, 1.0f);
  EXPECT_GT(q.x, 0.4f);
  EXPECT_NEAR(q.y, 0.0f, 1e-3f);
  // Compressed along v (angle 90 degrees): q = (cos 180, sin 180) = (-1, 0).
  q = mean_q(c, 1.0f, 0.9f);
  EXPECT_LT(q.x, -0.4f);
  EXPECT_NEAR(q.y, 0.0f, 1e-3f);
  // Stretching along v compresses nothing, but u is now the relatively shorter direction.
  q = mean_q(c, 1.0f, 1.1f);
  EXPECT_GT(q.x, 0.4f);
  // Compressed along the diagonal (45 degrees): q = (cos 90, sin 90) = (0, 1).
  q = mean_q(c, 0.9f, 1.0f, 0.785398f);
  EXPECT_NEAR(q.x, 0.0f, 0.05f);
  EXPECT_GT(q.y, 0.4f);
  // Uniform shrinking is isotropic: no direction.
  q = mean_q(c, 0.9f, 0.9f);
  EXPECT_LT(glm::length(q), 1e-3f);
}

TEST(CreaseField, SaturatesAndRejectsWrongSizes) {
  const Character c = skin_patch(4);
  const glm::vec2 q = mean_q(c, 0.5f, 1.0f);
  EXPECT_NEAR(glm::length(q), 1.0f, 1e-4f);
  gl::CreaseField field(c);
  std::vector<glm::vec3> shortPositions(3);
  std::vector<glm::vec2> out(c.positions.size());
  EXPECT_FALSE(field.compute(shortPositions, out));
}

TEST(Vermilion, LiesOnTheLipsOfTheHead) {
  const auto character = test::shared_character();
  const std::vector<float> lips = gl::compute_vermilion(*character);
  ASSERT_EQ(lips.size(), character->positions.size());
  const glm::vec3 mid = 0.5f * (character->leftEye.centre + character->rightEye.centre);
  const float iod = glm::length(character->leftEye.centre - character->rightEye.centre);
  ASSERT_GT(iod, 0.0f);
  double weight = 0.0;
  glm::dvec2 centroid(0.0);
  int strong = 0;
  for (std::size_t i = 0; i < lips.size(); ++i) {
    ASSERT_GE(lips[i], 0.0f);
    ASSERT_LE(lips[i], 1.0f);
    if (lips[i] <= 0.0f) continue;
    const glm::vec3 p = (character->positions[i] - mid) / iod;
    weight += lips[i];
    centroid += glm::dvec2(p.x, p.y) * static_cast<double>(lips[i]);
    if (lips[i] > 0.5f) ++strong;
  }
  ASSERT_GT(weight, 0.0);
  centroid /= weight;
  EXPECT_GT(strong, 50);
  EXPECT_NEAR(centroid.x, 0.0, 0.1);  // symmetric about the midline
  EXPECT_LT(centroid.y, -0.7);        // well below the eyes ...
  EXPECT_GT(centroid.y, -1.6);        // ... and above the chin
}

TEST(Vermilion, NoMouthOpeningNoLips) {
  Character c = skin_patch(4);
  c.leftEye.centre = glm::vec3(0.03f, 0.04f, 0.0f);
  c.rightEye.centre = glm::vec3(-0.03f, 0.04f, 0.0f);
  for (float v : gl::compute_vermilion(c)) EXPECT_EQ(v, 0.0f);
}

// Skipping the rig, the uploads and the shadow map for an unchanged pose must not change
// the picture: A, B, A gives the first frame again, byte for byte.
TEST(FrameSkipping, SamePoseSameFrameAndStagesSkipped) {
  const auto character = test::shared_character();
  RendererDesc desc;
  desc.width = 160;
  desc.height = 120;
  auto made = create_renderer(desc, character);
  ASSERT_NE(made.renderer, nullptr) << made.error;
  FaceState a = test::neutral_state(*character);
  FaceState b = a;
  b.actionUnits.set(12, Side::Both, 1.0f);
  b.actionUnits.set(26, Side::Both, 0.6f);
  b.head.yaw = 0.3f;
  const Image first = made.renderer->draw(a);
  const FrameTimings t1 = made.renderer->last_timings();
  EXPECT_GT(t1.total, 0.0);
  const Image again = made.renderer->draw(a);
  const FrameTimings t2 = made.renderer->last_timings();
  EXPECT_TRUE(t2.rigSkipped);
  EXPECT_TRUE(t2.shadowReused);
  EXPECT_EQ(first.rgba, again.rgba);
  const Image other = made.renderer->draw(b);
  EXPECT_FALSE(made.renderer->last_timings().rigSkipped);
  EXPECT_FALSE(made.renderer->last_timings().shadowReused);
  EXPECT_NE(first.rgba, other.rgba);
  const Image back = made.renderer->draw(a);
  EXPECT_EQ(first.rgba, back.rgba);
}

// The mouth interior is skipped where the head hides it (seen from behind) and drawn when the
// jaw drops in front of the camera. (ICT-FaceKit's neutral lips are just apart: from the
// front its interior shows through a thin gap and is drawn.)
TEST(FrameSkipping, MouthInteriorOnlyWhenVisible) {
  const auto character = test::shared_character();
  RendererDesc desc;
  desc.width = 160;
  desc.height = 120;
  auto made = create_renderer(desc, character);
  ASSERT_NE(made.renderer, nullptr) << made.error;
  FaceState open = test::neutral_state(*character);
  open.actionUnits.set(26, Side::Both, 1.0f);
  open.actionUnits.set(25, Side::Both, 1.0f);
  made.renderer->draw(open);
  EXPECT_FALSE(made.renderer->last_timings().mouthHidden);
  Camera behind = made.renderer->camera();
  behind.eye = behind.target - (behind.eye - behind.target);
  made.renderer->set_camera(behind);
  made.renderer->draw(open);
  EXPECT_TRUE(made.renderer->last_timings().mouthHidden);
}

}  // namespace
}  // namespace vagus
