// LightRig presets: the even light lights both halves of the face alike, the studio light
// does not.
#include <cstdio>

#include "gl_test_support.h"

namespace vagus {
namespace {

double luminance_box(const Image& f, glm::vec2 c, int half) {
  double sum = 0.0;
  int n = 0;
  for (int y = int(c.y) - half; y < int(c.y) + half; ++y)
    for (int x = int(c.x) - half; x < int(c.x) + half; ++x) {
      if (x < 0 || y < 0 || x >= f.width || y >= f.height) continue;
      const std::uint8_t* p = f.rgba.data() + (std::size_t(y) * f.width + x) * 4;
      sum += 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
      ++n;
    }
  return n ? sum / n : 0.0;
}

TEST(LightPreset, EvenLightsBothCheeksAlike) {
  EXPECT_STREQ(light_preset_name(LightPreset::Even), "even");
  LightPreset parsed = LightPreset::Studio;
  EXPECT_TRUE(parse_light_preset("even", parsed));
  EXPECT_EQ(parsed, LightPreset::Even);
  EXPECT_FALSE(parse_light_preset("noir", parsed));
  // Given fields win over the preset's.
  LightRig given;
  given.preset = LightPreset::Even;
  given.keyIntensity = 3.0f;
  EXPECT_FLOAT_EQ(apply_light_preset(given).keyIntensity, 3.0f);
  EXPECT_GT(apply_light_preset(given).fillIntensity, 0.0f);
  EXPECT_EQ(apply_light_preset(LightRig{}).keyIntensity, 0.0f);  // studio: the defaults

  const auto character = test::shared_character();
  RendererDesc desc;
  desc.width = 320;
  desc.height = 240;
  auto made = create_renderer(desc, character);
  ASSERT_NE(made.renderer, nullptr) << made.error;
  Renderer& r = *made.renderer;
  const FaceState state = test::neutral_state(*character);
  const glm::vec3 mid = 0.5f * (character->leftEye.centre + character->rightEye.centre);
  const float iod = glm::distance(character->leftEye.centre, character->rightEye.centre);
  glm::vec2 left, right;
  const Camera cam = r.camera();
  ASSERT_TRUE(project_to_pixel(cam, 320, 240, mid + glm::vec3(0.75f * iod, -0.7f * iod, 0.2f * iod), left));
  ASSERT_TRUE(project_to_pixel(cam, 320, 240, mid + glm::vec3(-0.75f * iod, -0.7f * iod, 0.2f * iod), right));
  auto imbalance = [&](LightPreset preset) {
    LightRig light;
    light.preset = preset;
    r.set_light(light);
    const Image f = r.draw(state);
    const double a = luminance_box(f, left, 5), b = luminance_box(f, right, 5);
    std::printf("%s: cheeks %.1f and %.1f\n", light_preset_name(preset), a, b);
    return std::abs(a - b) / std::max(a, b);
  };
  const double studio = imbalance(LightPreset::Studio), even = imbalance(LightPreset::Even);
  EXPECT_LT(even, 0.05);
  EXPECT_LT(even, 0.5 * studio);
}

}  // namespace
}  // namespace vagus
