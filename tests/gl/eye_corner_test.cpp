// The inner corner of the eye: the caruncle's moist pink fills the canthus, where the tear
// film's mesh lies over it, and stays pink with the sclera injected; it is not the grey of a
// shadow.
#include <cmath>
#include <cstdio>

#include "gl_test_support.h"

namespace vagus {
namespace {

constexpr int kW = 480, kH = 320;

struct Corner {
  std::size_t pixels = 0, pink = 0;
  test::Rgb mean;
};

// The pixels toward the nose from the left eye's centre, 0.8 to 1.35 eyeball radii out and
// within 0.45 radii of its height, in a front close-up: the inner canthus. Pink: red over
// 1.45 times green and blue (the skin there is about 1.2, a reddish shadow under 1.4).
Corner inner_corner(const Image& f, const Camera& cam, const Character& c) {
  glm::vec2 centre, side;
  const Eye& eye = c.leftEye;
  EXPECT_TRUE(project_to_pixel(cam, f.width, f.height, eye.centre, centre));
  EXPECT_TRUE(project_to_pixel(cam, f.width, f.height, eye.centre - glm::vec3(eye.radius, 0, 0), side));
  const float radius = std::fabs(side.x - centre.x);  // the nose is toward -X, on the left
  const float toward = side.x < centre.x ? -1.0f : 1.0f;
  Corner corner;
  std::vector<bool> mask(std::size_t(f.width) * f.height, false);
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      const float dx = (float(x) + 0.5f - centre.x) * toward / radius;
      const float dy = std::fabs(float(y) + 0.5f - centre.y) / radius;
      if (dx < 0.8f || dx > 1.35f || dy > 0.45f) continue;
      const std::size_t i = std::size_t(y) * f.width + x;
      mask[i] = true;
      ++corner.pixels;
      const std::uint8_t* p = f.rgba.data() + i * 4;
      corner.pink += p[0] > 90 && p[0] > 1.45 * p[1] && p[0] > 1.45 * p[2];
    }
  corner.mean = test::mean_over(f, mask);
  return corner;
}

TEST(EyeCorner, TheCaruncleIsPinkAtTheInnerCanthus) {
  VAGUS_SKIP_WITHOUT_ICT(*test::shared_character());
  const Character& c = *test::shared_character();
  RendererDesc desc;
  desc.width = kW;
  desc.height = kH;
  desc.hair.style = HairStyle::None;
  auto made = create_renderer(desc, test::shared_character());
  ASSERT_TRUE(made.renderer) << made.error;
  Camera cam = camera_preset(CameraView::Front, c, float(kW) / kH);
  cam.eye = c.leftEye.centre + (cam.eye - cam.target) / 6.0f;
  cam.target = c.leftEye.centre;
  cam.nearPlane = 0.01f;
  made.renderer->set_camera(cam);
  FaceState s = test::neutral_state(c);
  const Corner rest = inner_corner(made.renderer->draw(s), cam, c);
  s.effectors.scleraRedness = 1.0f;
  const Corner red = inner_corner(made.renderer->draw(s), cam, c);
  std::printf("inner canthus: %zu px, %zu pink (mean %.0f %.0f %.0f); injected sclera: %zu pink\n",
              rest.pixels, rest.pink, rest.mean.r, rest.mean.g, rest.mean.b, red.pink);
  ASSERT_GT(rest.pixels, 500u);
  // Before the caruncle the canthus was the tear film's grey over skin: no pixel this pink.
  EXPECT_GT(rest.pink, 40u);
  EXPECT_GE(red.pink, rest.pink) << "the caruncle reddens with the sclera";
}

}  // namespace
}  // namespace vagus
