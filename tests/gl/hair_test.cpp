// Scalp hair (HairPass, hair_maps.h): where it grows on the rest mesh, and what the shells
// do to a frame.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "gl/hair_maps.h"
#include "gl/skin_maps.h"
#include "gl_test_support.h"

namespace vagus {
namespace {

float luminance(const Image& f, int x0, int y0, int x1, int y1) {
  double sum = 0.0;
  std::size_t n = 0;
  for (int y = std::max(y0, 0); y < std::min(y1, f.height); ++y)
    for (int x = std::max(x0, 0); x < std::min(x1, f.width); ++x) {
      const std::uint8_t* p = f.rgba.data() + (static_cast<std::size_t>(y) * f.width + x) * 4;
      sum += 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
      ++n;
    }
  return n ? static_cast<float>(sum / static_cast<double>(n)) : 0.0f;
}

TEST(HairLayout, HairlineTurnsWhereAnAdultsDoes) {
  const gl::Hairline line;
  // Highest at the receded temples, lowest at the nape; the sideburns come down before the
  // ear and the line rises over it.
  EXPECT_GT(gl::hairline_elevation(line, 0.40f), gl::hairline_elevation(line, 0.0f));
  EXPECT_LT(gl::hairline_elevation(line, 1.2f), gl::hairline_elevation(line, 1.6f));
  EXPECT_LT(gl::hairline_elevation(line, 3.14159f), gl::hairline_elevation(line, 1.6f));
  // Symmetric, and continuous (no step larger than the knots' slopes allow).
  for (float a = -3.1f; a < 3.1f; a += 0.01f) {
    EXPECT_FLOAT_EQ(gl::hairline_elevation(line, a), gl::hairline_elevation(line, -a));
    EXPECT_LT(std::abs(gl::hairline_elevation(line, a + 0.01f) - gl::hairline_elevation(line, a)),
              0.05f)
        << a;
  }
}

TEST(HairLayout, GrowsOnTheScalpNotOnTheFace) {
  const auto character = test::shared_character();
  VAGUS_SKIP_WITHOUT_ICT(*character);
  const Character& c = *character;
  const gl::HairLayout layout = gl::compute_hair_layout(c);
  const gl::Skull& s = layout.skull;
  ASSERT_TRUE(s.valid);
  // An adult cranial vault: about 9 cm in radius, its centre behind and above the eyes.
  EXPECT_GT(s.radius, 0.07f);
  EXPECT_LT(s.radius, 0.12f);
  EXPECT_GT(s.centre.y, s.eyeMid.y);
  EXPECT_LT(s.centre.z, s.eyeMid.z - 0.03f);
  ASSERT_FALSE(layout.indices.empty());

  std::size_t top = 0, back = 0, face = 0, faceHair = 0, hairy = 0;
  for (std::size_t i = 0; i < c.skinVertexCount; ++i) {
    const glm::vec3& p = c.positions[i];
    if (p.y > c.positions[top].y) top = i;
    // The back of the head at the height of the ears' tops.
    if (std::abs(p.y - s.eyeMid.y) < 0.01f && std::abs(p.x) < 0.02f && p.z < c.positions[back].z)
      back = i;
    const glm::vec4& strand = layout.strands[i];
    if (strand.w <= 0.0f) continue;
    ++hairy;
    // Combed along the skin, never into it or out of it.
    EXPECT_NEAR(glm::length(glm::vec3(strand)), 1.0f, 1e-3f) << i;
    EXPECT_LT(std::abs(glm::dot(glm::normalize(c.normals[i]), glm::vec3(strand))), 0.05f) << i;
  }
  EXPECT_FLOAT_EQ(layout.strands[top].w, 1.0f);   // the crown
  EXPECT_FLOAT_EQ(layout.strands[back].w, 1.0f);  // the occiput
  // Down the back of the head, as short hair lies.
  EXPECT_LT(layout.strands[back].y, -0.5f);
  // The face: in front of the ears, from 3 cm above the eyes down. Its only hair is the brows
  // (and the sideburns, at the sides).
  std::size_t brows = 0, strongest = 0;
  const std::vector<glm::vec4> skin = gl::compute_skin_attributes(c);
  for (std::size_t i = 0; i < c.skinVertexCount; ++i) {
    const glm::vec3& p = c.positions[i];
    if (p.y > s.eyeMid.y + 0.03f || p.z < s.eyeMid.z - 0.04f || std::abs(p.x) > 0.05f) continue;
    ++face;
    if (skin[i].w > skin[strongest].w) strongest = i;
    if (layout.strands[i].w <= 0.0f) continue;
    if (layout.shape[i].y == gl::kBrowLean) ++brows;
    else ++faceHair;
  }
  EXPECT_GT(face, 1000u);
  EXPECT_EQ(faceHair, 0u);
  // The brows grow where the skin paints them, lying flat, out from the midline.
  EXPECT_GT(brows, 50u);
  EXPECT_GT(layout.strands[strongest].w, 0.5f);
  EXPECT_EQ(layout.shape[strongest].y, gl::kBrowLean);
  EXPECT_GT(layout.strands[strongest].x * (c.positions[strongest].x - s.eyeMid.x), 0.0f);
  EXPECT_GT(std::abs(layout.strands[strongest].x), 0.6f);
  ASSERT_GT(layout.browIndexCount, 0u);
  // The brows' triangles first (the bald head draws only those), then the scalp's.
  for (std::size_t k = 0; k + 2 < layout.indices.size(); k += 3) {
    bool brow = false;
    for (std::size_t j = k; j < k + 3; ++j) brow |= layout.shape[layout.indices[j]].y == gl::kBrowLean;
    EXPECT_EQ(k < layout.browIndexCount, brow) << k;
  }
  // The area the hair grows on, against the whole skin's (head, neck and shoulders).
  auto area = [&](std::uint32_t a, std::uint32_t b, std::uint32_t e) {
    return 0.5 * glm::length(glm::cross(c.positions[b] - c.positions[a], c.positions[e] - c.positions[a]));
  };
  double hairArea = 0.0, skinArea = 0.0;
  for (std::size_t k = layout.browIndexCount; k + 2 < layout.indices.size(); k += 3)
    hairArea += area(layout.indices[k], layout.indices[k + 1], layout.indices[k + 2]);
  for (const Submesh& sm : c.submeshes)
    if (c.materials[static_cast<std::size_t>(sm.material)].kind == MaterialKind::Skin)
      for (std::uint32_t k = sm.firstIndex; k + 2 < sm.firstIndex + sm.indexCount; k += 3)
        skinArea += area(c.indices[k], c.indices[k + 1], c.indices[k + 2]);
  std::printf("skull r %.4f m at (%.4f %.4f %.4f); %zu of %u skin vertices carry hair; %zu "
              "triangles, %.0f cm2 of %.0f cm2 of skin\n",
              s.radius, s.centre.x, s.centre.y, s.centre.z, hairy, c.skinVertexCount,
              layout.indices.size() / 3, hairArea * 1e4, skinArea * 1e4);
  // An adult's scalp is about 600 cm2 (some 120,000 hairs at about 200 per cm2).
  EXPECT_GT(hairArea * 1e4, 400.0);
  EXPECT_LT(hairArea * 1e4, 900.0);
}

TEST(Hair, ShortHairCoversTheScalpAndLeavesTheFaceAlone) {
  const auto character = test::shared_character();
  VAGUS_SKIP_WITHOUT_ICT(*character);
  RendererDesc desc;
  desc.width = 320;
  desc.height = 320;
  desc.hair.style = HairStyle::None;
  auto made = create_renderer(desc, character);
  ASSERT_NE(made.renderer, nullptr) << made.error;
  Renderer& r = *made.renderer;
  FaceState state;
  state.character = character->name;
  const gl::Skull skull = gl::fit_skull(*character);
  for (CameraView view : {CameraView::Front, CameraView::Profile}) {
    Camera camera = camera_preset(view, *character, 1.0f);
    camera.target = skull.centre;  // the whole head in frame
    camera.eye = skull.centre + (camera.eye - camera.target) * 1.6f;
    r.set_camera(camera);
    desc.hair.style = HairStyle::None;
    r.set_hair(desc.hair);
    const Image bald = r.draw(state);
    desc.hair.style = HairStyle::Short;
    r.set_hair(desc.hair);
    const Image hair = r.draw(state);
    // The crown, 1 cm inside the vault's top, and the tip of the nose.
    glm::vec2 crown, nose;
    ASSERT_TRUE(project_to_pixel(camera, 320, 320,
                                 skull.centre + glm::vec3(0, skull.radius - 0.01f, 0), crown));
    glm::vec3 tip = character->positions[0];
    for (std::size_t i = 0; i < character->skinVertexCount; ++i)
      if (character->positions[i].z > tip.z) tip = character->positions[i];
    ASSERT_TRUE(project_to_pixel(camera, 320, 320, tip, nose));
    const int cx = static_cast<int>(crown.x), cy = static_cast<int>(crown.y);
    const int nx = static_cast<int>(nose.x), ny = static_cast<int>(nose.y);
    const float bareCrown = luminance(bald, cx - 8, cy - 4, cx + 8, cy + 12);
    const float hairCrown = luminance(hair, cx - 8, cy - 4, cx + 8, cy + 12);
    std::printf("%s: crown luminance %.1f bald, %.1f with short hair; nose box differs by %.3f\n",
                view == CameraView::Front ? "front" : "profile", bareCrown, hairCrown,
                test::mean_diff_box(bald, hair, nx - 12, ny - 12, nx + 12, ny + 12));
    // Dark brown hair over light skin: the crown darkens to well under half.
    EXPECT_LT(hairCrown, 0.5f * bareCrown);
    // Nothing of it reaches the nose.
    EXPECT_LT(test::mean_diff_box(bald, hair, nx - 12, ny - 12, nx + 12, ny + 12), 0.01);
  }
}

}  // namespace
}  // namespace vagus
