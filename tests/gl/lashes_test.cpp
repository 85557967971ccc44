// The eyelashes: the lower lashes read as a fine line at the lid margin, never as a grey band
// over the cheek, at a portrait size and in a close-up; the upper lashes darken the lid margin.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "gl_test_support.h"

namespace vagus {
namespace {

double luminance(const Image& f, std::size_t i) {
  const std::uint8_t* p = f.rgba.data() + i * 4;
  return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
}

struct LashLook {
  std::size_t lowerPixels = 0;
  double lowerOverSkin = 0.0;  // mean luminance where the lower lash cards are, over the skin below
  double upperOverSkin = 0.0;  // the same for the upper cards, over the skin above
};

// The pixels the triangles of the lash cards cover (the cards whole: they are drawn only where
// their strands are), rasterised on the CPU from the rest mesh, split at the eye centre's
// height into upper and lower cards.
void card_masks(const Renderer& r, const Camera& camera, std::vector<bool>& upper,
                std::vector<bool>& lower) {
  const Character& c = r.character();
  const int w = r.width(), h = r.height();
  upper.assign(std::size_t(w) * std::size_t(h), false);
  lower = upper;
  const glm::mat4 vp = view_projection(camera, float(w) / float(h));
  auto pixel = [&](const glm::vec3& p) {
    const glm::vec4 q = vp * glm::vec4(p, 1.0f);
    return glm::vec2((q.x / q.w * 0.5f + 0.5f) * float(w), (1.0f - (q.y / q.w * 0.5f + 0.5f)) * float(h));
  };
  for (const auto& sm : c.submeshes) {
    if (c.materials[std::size_t(sm.material)].kind != MaterialKind::Eyelashes) continue;
    for (std::uint32_t t = sm.firstIndex; t + 2 < sm.firstIndex + sm.indexCount; t += 3) {
      const glm::vec3 a = c.positions[c.indices[t]], b = c.positions[c.indices[t + 1]],
                      d = c.positions[c.indices[t + 2]];
      const glm::vec3 centre = (a + b + d) / 3.0f;
      const Eye& eye = centre.x > 0.0f ? c.leftEye : c.rightEye;
      auto& mask = centre.y < eye.centre.y - 0.15f * eye.radius ? lower : upper;
      const glm::vec2 p0 = pixel(a), p1 = pixel(b), p2 = pixel(d);
      const int x0 = std::max(0, int(std::min({p0.x, p1.x, p2.x}))),
                x1 = std::min(w - 1, int(std::max({p0.x, p1.x, p2.x})) + 1);
      const int y0 = std::max(0, int(std::min({p0.y, p1.y, p2.y}))),
                y1 = std::min(h - 1, int(std::max({p0.y, p1.y, p2.y})) + 1);
      const float area = (p1.x - p0.x) * (p2.y - p0.y) - (p2.x - p0.x) * (p1.y - p0.y);
      if (std::fabs(area) < 1e-6f) continue;
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const glm::vec2 p(float(x) + 0.5f, float(y) + 0.5f);
          const float u = ((p1.x - p.x) * (p2.y - p.y) - (p2.x - p.x) * (p1.y - p.y)) / area;
          const float v = ((p2.x - p.x) * (p0.y - p.y) - (p0.x - p.x) * (p2.y - p.y)) / area;
          if (u >= 0.0f && v >= 0.0f && u + v <= 1.0f) mask[std::size_t(y) * std::size_t(w) + std::size_t(x)] = true;
        }
    }
  }
}

// Renders `camera` and compares the pixels the lash cards cover with the skin just beyond.
LashLook look(Renderer& r, const Camera& camera) {
  r.set_camera(camera);
  const FaceState s = test::neutral_state(r.character());
  r.set_debug_view(DebugView::MaterialId);
  const Image ids = r.draw(s);
  r.set_debug_view(DebugView::Shaded);
  const Image shaded = r.draw(s);
  const auto skin = test::mask_of(ids, MaterialKind::Skin);
  std::vector<bool> upperCards, lowerCards;
  card_masks(r, camera, upperCards, lowerCards);
  LashLook out;
  double lower = 0, upper = 0, below = 0, above = 0;
  std::size_t nUpper = 0, nBelow = 0, nAbove = 0;
  int lowest = 0, highest = r.height();
  const std::size_t w = std::size_t(r.width());
  for (std::size_t i = 0; i < upperCards.size(); ++i) {
    const int y = int(i / w);
    if (lowerCards[i] && skin[i]) {
      lower += luminance(shaded, i);
      ++out.lowerPixels;
      lowest = std::max(lowest, y);
    } else if (upperCards[i] && skin[i]) {
      upper += luminance(shaded, i);
      ++nUpper;
      highest = std::min(highest, y);
    }
  }
  // Skin in the rows just beyond the cards (as many rows as a twentieth of the image).
  const int band = std::max(2, r.height() / 20);
  for (std::size_t i = 0; i < upperCards.size(); ++i) {
    const int y = int(i / w);
    if (!skin[i] || upperCards[i] || lowerCards[i]) continue;
    if (y > lowest && y <= lowest + band) below += luminance(shaded, i), ++nBelow;
    if (y < highest && y >= highest - band) above += luminance(shaded, i), ++nAbove;
  }
  if (out.lowerPixels && nBelow) out.lowerOverSkin = (lower / double(out.lowerPixels)) / (below / double(nBelow));
  if (nUpper && nAbove) out.upperOverSkin = (upper / double(nUpper)) / (above / double(nAbove));
  return out;
}

TEST(Lashes, LowerLashesAreALineNotABand) {
  const auto character = test::shared_character();
  VAGUS_SKIP_WITHOUT_ICT(*character);
  for (const auto& [w, h] : {std::pair{640, 480}, std::pair{1280, 960}}) {
    RendererDesc desc;
    desc.width = w;
    desc.height = h;
    auto made = create_renderer(desc, character);
    ASSERT_NE(made.renderer, nullptr) << made.error;
    Renderer& r = *made.renderer;
    const Camera front = camera_preset(CameraView::Front, *character, float(w) / float(h));
    Camera close = front;
    close.target = character->leftEye.centre;
    close.eye = character->leftEye.centre + glm::vec3(0.0f, -0.004f, 0.11f);
    close.nearPlane = 0.02f;  // the preset's near plane lies beyond a close-up's eye
    for (const auto& [name, camera] : {std::pair{"front", front}, std::pair{"close-up", close}}) {
      const LashLook l = look(r, camera);
      std::printf("%dx%d %s: lower lash cards %zu px, luminance %.3f of the skin below; upper %.3f "
                  "of the skin above\n",
                  w, h, name, l.lowerPixels, l.lowerOverSkin, l.upperOverSkin);
      ASSERT_GT(l.lowerPixels, 20u) << name;
      // A band of grey strands over the cheek darkened the cards' area to 0.90-0.91 of the
      // skin below it, in each view; a fine line at the margin leaves it at 0.98.
      EXPECT_GT(l.lowerOverSkin, 0.95) << w << "x" << h << " " << name;
      // The upper lashes still mark the lid margin.
      EXPECT_LT(l.upperOverSkin, 0.97) << w << "x" << h << " " << name;
    }
  }
}

}  // namespace
}  // namespace vagus
