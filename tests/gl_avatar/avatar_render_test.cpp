// A generated full-body avatar (tests/support/avatar_fixture.h) drawn end to end: imported from
// GLB bytes, framed by the front view, deformed by the rig and shaded with its own textures.
// The material ids (DebugView::MaterialId) say which pixels are hair and skin; the shaded frame
// says what colour they take.
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>

#include <gtest/gtest.h>

#include "avatar_fixture.h"
#include "vagus/anatomy.h"
#include "vagus/character_io.h"
#include "vagus/renderer.h"
#include "vagus/rig.h"

namespace vagus {
namespace {

constexpr int kW = 240, kH = 180;

struct Avatar {
  std::shared_ptr<const Character> character;
  test::AvatarTruth truth;
  Camera camera;
};

Avatar load_avatar(test::AvatarNaming naming = test::AvatarNaming::ReadyPlayerMe) {
  test::AvatarOptions o;
  o.naming = naming;
  Avatar a;
  const auto bytes = test::make_avatar_glb(o, &a.truth);
  std::string error;
  auto c = load_gltf_memory(bytes.data(), bytes.size(), &error);
  EXPECT_TRUE(c) << error;
  a.character = std::make_shared<const Character>(c ? std::move(*c) : Character{});
  a.camera = camera_preset(CameraView::Front, *a.character, static_cast<float>(kW) / kH);
  return a;
}

// Offscreen at kW x kH, single-sampled, no shell hair (the avatar brings its own).
RendererDesc avatar_desc() {
  RendererDesc d;
  d.backend = Backend::Offscreen;
  d.width = kW;
  d.height = kH;
  d.samples = 1;
  d.warmUp = false;
  d.hair.style = HairStyle::None;
  return d;
}

std::unique_ptr<Renderer> renderer_for(const Avatar& a, DebugView view = DebugView::Shaded) {
  RendererDesc d = avatar_desc();
  d.debugView = view;
  CreateResult made = create_renderer(d, a.character);
  EXPECT_TRUE(made.renderer) << made.error;
  if (made.renderer) made.renderer->set_camera(a.camera);
  return std::move(made.renderer);
}

FaceState neutral(const Avatar& a) {
  FaceState s;
  s.character = a.character->name;
  return s;
}

using Mask = std::array<bool, static_cast<std::size_t>(kW) * kH>;

Mask mask_of(const Image& ids, std::array<std::uint8_t, 3> colour) {
  Mask m{};
  for (std::size_t i = 0; i < m.size(); ++i) {
    const std::uint8_t* p = ids.rgba.data() + i * 4;
    m[i] = std::abs(p[0] - colour[0]) + std::abs(p[1] - colour[1]) + std::abs(p[2] - colour[2]) < 12;
  }
  return m;
}

struct Mean {
  double r = 0, g = 0, b = 0;
  int n = 0;
};
// The mean shaded colour over the masked pixels within `radius` of `centre` (every masked
// pixel when radius <= 0).
Mean mean_over(const Image& f, const Mask& m, glm::vec2 centre = {}, float radius = 0.0f) {
  Mean out;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * kW + x;
      if (!m[i]) continue;
      if (radius > 0.0f && glm::distance(glm::vec2(x, y), centre) > radius) continue;
      const std::uint8_t* p = f.rgba.data() + i * 4;
      out.r += p[0];
      out.g += p[1];
      out.b += p[2];
      ++out.n;
    }
  if (out.n) {
    out.r /= out.n;
    out.g /= out.n;
    out.b /= out.n;
  }
  return out;
}

glm::vec2 pixel_of(const Avatar& a, glm::vec3 p) {
  glm::vec2 px(-1.0f);
  EXPECT_TRUE(project_to_pixel(a.camera, kW, kH, p, px));
  return px;
}

TEST(AvatarRender, FrontViewShowsTheFaceWithItsEyesInPlace) {
  const Avatar a = load_avatar();
  auto r = renderer_for(a, DebugView::MaterialId);
  ASSERT_TRUE(r);
  const Image ids = r->draw(neutral(a));
  const Mask skin = mask_of(ids, material_id_colour(MaterialKind::Skin));
  // The head's skin runs from the hairline to past the chin: at least 40 % of the frame.
  const glm::vec2 nose = pixel_of(a, a.truth.noseTip);
  int top = kH, bottom = -1;
  for (int y = 0; y < kH; ++y)
    for (int x = static_cast<int>(nose.x) - 4; x <= static_cast<int>(nose.x) + 4; ++x)
      if (x >= 0 && x < kW && skin[static_cast<std::size_t>(y) * kW + x]) {
        top = std::min(top, y);
        bottom = std::max(bottom, y);
      }
  EXPECT_GE(bottom - top, static_cast<int>(0.4f * kH)) << top << ".." << bottom;
  // Skin at the nose tip and each eye's material at its centre: the importer placed the eyes
  // where the avatar has them, and the camera looks at them.
  EXPECT_TRUE(skin[static_cast<std::size_t>(nose.y) * kW + static_cast<std::size_t>(nose.x)]);
  const Mask eyeball = mask_of(ids, material_id_colour(MaterialKind::Eyeball));
  const Mask sclera = mask_of(ids, material_id_colour(MaterialKind::Sclera));
  for (glm::vec3 centre : {a.truth.leftEyeCentre, a.truth.rightEyeCentre}) {
    const glm::vec2 e = pixel_of(a, centre + glm::vec3(0.0f, 0.0f, a.truth.eyeRadius));
    const std::size_t i = static_cast<std::size_t>(e.y) * kW + static_cast<std::size_t>(e.x);
    EXPECT_TRUE(eyeball[i] || sclera[i]) << "eye at " << e.x << "," << e.y;
  }
}

TEST(AvatarRender, HairTakesItsTextureColourNotWhite) {
  const Avatar a = load_avatar();
  auto ids = renderer_for(a, DebugView::MaterialId);
  auto shaded = renderer_for(a);
  ASSERT_TRUE(ids && shaded);
  const Mask hair = mask_of(ids->draw(neutral(a)), kHairIdColour);
  const Mean m = mean_over(shaded->draw(neutral(a)), hair);
  ASSERT_GT(m.n, kW * kH / 100) << "the hair cards are in the frame";
  // Dark brown (sRGB 0.23, 0.14, 0.08), lit: red over green over blue, and far from white.
  EXPECT_GT(m.r, m.g);
  EXPECT_GT(m.g, m.b);
  EXPECT_LT(m.r + m.g + m.b, 3 * 255 * 0.5) << m.r << " " << m.g << " " << m.b;
}

TEST(AvatarRender, SkinTakesItsTextureAndFlushes) {
  const Avatar a = load_avatar();
  auto ids = renderer_for(a, DebugView::MaterialId);
  auto shaded = renderer_for(a);
  ASSERT_TRUE(ids && shaded);
  const Mask skin = mask_of(ids->draw(neutral(a)), material_id_colour(MaterialKind::Skin));
  // The cheeks and nose: inside the face region the anatomy found.
  const glm::vec2 nose = pixel_of(a, a.truth.noseTip);
  const float radius = 0.5f * glm::distance(pixel_of(a, a.truth.leftEyeCentre),
                                            pixel_of(a, a.truth.rightEyeCentre));
  FaceState pale = neutral(a), flushed = neutral(a);
  pale.effectors.skinTone = 0.0f;
  flushed.effectors.skinTone = 1.0f;
  const Mean p = mean_over(shaded->draw(pale), skin, nose, radius);
  const Mean f = mean_over(shaded->draw(flushed), skin, nose, radius);
  ASSERT_GT(p.n, 50);
  // The texture's skin (sRGB 0.85, 0.66, 0.55), lit.
  EXPECT_GT(p.r, p.g);
  EXPECT_GT(p.g, p.b);
  EXPECT_GT(f.r / f.g, p.r / p.g + 0.04) << "flushed " << f.r / f.g << " pale " << p.r / p.g;
}

// Its skin is all textured, so nothing goes through the G-buffer (whose clearing an avatar
// would pay for nothing): the deferred and the forward skin shading draw the same frame.
TEST(AvatarRender, TexturedSkinIsShadedForwardWithNothingDeferred) {
  const Avatar a = load_avatar();
  RendererDesc d = avatar_desc();
  d.skinShading = SkinShading::Deferred;
  CreateResult deferred = create_renderer(d, a.character);
  d.skinShading = SkinShading::Forward;
  CreateResult forward = create_renderer(d, a.character);
  ASSERT_TRUE(deferred.renderer && forward.renderer) << deferred.error << forward.error;
  EXPECT_FALSE(deferred.renderer->info().deferredSkin);
  deferred.renderer->set_camera(a.camera);
  forward.renderer->set_camera(a.camera);
  FaceState s = neutral(a);
  s.effectors.skinTone = 0.9f;
  s.effectors.sweat = 0.6f;
  EXPECT_EQ(deferred.renderer->draw(s).rgba, forward.renderer->draw(s).rgba);
}

TEST(AvatarRender, Au12MovesTheMouthCornersUpAndOut) {
  const Avatar a = load_avatar();
  const Character& c = *a.character;
  std::string log;
  auto rig = CharacterRig::create(c, &log);
  ASSERT_TRUE(rig) << log;
  auto nearest = [&](glm::vec3 p) {
    std::uint32_t best = 0;
    for (std::uint32_t v = 0; v < c.seam_first(); ++v)
      if (glm::distance(c.positions[v], p) < glm::distance(c.positions[best], p)) best = v;
    return best;
  };
  const std::uint32_t left = nearest(a.truth.leftMouthCorner), right = nearest(a.truth.rightMouthCorner);
  FaceState s = neutral(a);
  const auto rest = rig->update(s).positions;
  s.actionUnits.left[12] = s.actionUnits.right[12] = 1.0f;
  const auto smile = rig->update(s).positions;
  const glm::vec3 dl = smile[left] - rest[left], dr = smile[right] - rest[right];
  EXPECT_GT(dl.y, 0.002f) << "left corner rises";
  EXPECT_GT(dr.y, 0.002f) << "right corner rises";
  EXPECT_GT(dl.x, 0.001f) << "left corner moves to the character's left (+x)";
  EXPECT_LT(dr.x, -0.001f) << "right corner moves to the character's right (-x)";

  // Drawn: the smile changes the pixels around the mouth, not those around the eyes.
  auto r = renderer_for(a);
  ASSERT_TRUE(r);
  FaceState n = neutral(a);
  const Image before = r->draw(n);
  const Image after = r->draw(s);
  auto changed_near = [&](glm::vec3 p, float radius) {
    const glm::vec2 c2 = pixel_of(a, p);
    int changed = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        if (glm::distance(glm::vec2(x, y), c2) > radius) continue;
        const std::size_t i = (static_cast<std::size_t>(y) * kW + x) * 4;
        int d = 0;
        for (int k = 0; k < 3; ++k) d += std::abs(before.rgba[i + k] - after.rgba[i + k]);
        changed += d > 24 ? 1 : 0;
      }
    return changed;
  };
  const float radius = 0.25f * glm::distance(pixel_of(a, a.truth.leftEyeCentre),
                                             pixel_of(a, a.truth.rightEyeCentre));
  const glm::vec3 mouth = 0.5f * (a.truth.leftMouthCorner + a.truth.rightMouthCorner);
  const int atMouth = changed_near(mouth, 2.0f * radius);
  const int atEye = changed_near(a.truth.leftEyeCentre + glm::vec3(0, 0, a.truth.eyeRadius), radius);
  EXPECT_GT(atMouth, 10);
  EXPECT_GT(atMouth, 4 * atEye);
}

TEST(AvatarRender, GazeTurnsTheEyesInTheFrame) {
  const Avatar a = load_avatar();
  auto r = renderer_for(a);
  ASSERT_TRUE(r);
  const glm::vec2 eye = pixel_of(a, a.truth.leftEyeCentre + glm::vec3(0, 0, a.truth.eyeRadius));
  const float radius = 1.5f * glm::distance(eye, pixel_of(a, a.truth.leftEyeCentre +
                                                                  glm::vec3(a.truth.eyeRadius, 0, 0)));
  // The centroid of the eye's dark pixels (iris and pupil) near the eye.
  auto iris_x = [&](const Image& f) {
    double sx = 0;
    int n = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        if (glm::distance(glm::vec2(x, y), eye) > radius) continue;
        const std::uint8_t* p = f.rgba.data() + (static_cast<std::size_t>(y) * kW + x) * 4;
        if (p[0] + p[1] + p[2] < 3 * 70) {
          sx += x;
          ++n;
        }
      }
    return n ? sx / n : -1.0;
  };
  FaceState s = neutral(a);
  const double ahead = iris_x(r->draw(s));
  s.leftEye.yaw = s.rightEye.yaw = 0.35f;  // toward the character's left: the viewer's right
  const double turned = iris_x(r->draw(s));
  ASSERT_GE(ahead, 0.0);
  ASSERT_GE(turned, 0.0);
  EXPECT_GT(turned - ahead, 0.5) << "ahead " << ahead << " turned " << turned;
}

}  // namespace
}  // namespace vagus
