// Deferred skin shading against forward shading, and the look of the teeth.
#include <algorithm>
#include <cstdio>
#include <utility>
#include <vector>

#include "gl_test_support.h"

namespace vagus {
namespace {

constexpr int kW = 320, kH = 240;

std::unique_ptr<Renderer> make(SkinShading shading, int samples = 0) {
  RendererDesc desc;
  desc.width = kW;
  desc.height = kH;
  desc.samples = samples;
  desc.skinShading = shading;
  auto made = create_renderer(desc, test::shared_character());
  EXPECT_NE(made.renderer, nullptr) << made.error;
  return std::move(made.renderer);
}

// A front close-up of the mouth, the camera `closer` times nearer than the front view's.
Camera mouth_closeup(const Character& c, float closer) {
  Camera cam = camera_preset(CameraView::Front, c, float(kW) / kH);
  const glm::vec3 mouth(0.0f, -0.045f, 0.1f);
  cam.eye = mouth + (cam.eye - cam.target) / closer;
  cam.target = mouth;
  cam.nearPlane = 0.01f;
  return cam;
}

FaceState smile(const Character& c) {
  FaceState s = test::neutral_state(c);
  s.actionUnits.set(6, Side::Both, 1.0f);
  s.actionUnits.set(12, Side::Both, 1.0f);
  s.actionUnits.set(26, Side::Both, 0.3f);
  s.effectors.skinTone = 0.8f;
  s.head.yaw = 0.2f;
  return s;
}

// The deferred pass shades the same surface with the same code: the picture may differ only
// where a 2x2 pixel quad straddles a discontinuity (the pore/wrinkle normal is dropped
// there) and by the G-buffer's rounding.
TEST(DeferredSkin, MatchesForwardShading) {
  auto forward = make(SkinShading::Forward);
  auto deferred = make(SkinShading::Deferred);
  ASSERT_TRUE(forward && deferred);
  EXPECT_FALSE(forward->info().deferredSkin);
  EXPECT_TRUE(deferred->info().deferredSkin);
  const Character& c = *test::shared_character();
  // The bound means something: the two states differ by far more than the two paths.
  EXPECT_GT(test::mean_diff_box(forward->draw(test::neutral_state(c)), forward->draw(smile(c)),
                                0, 0, kW, kH),
            2.0);
  for (const FaceState& s : {test::neutral_state(c), smile(c)}) {
    const Image a = forward->draw(s), b = deferred->draw(s);
    ASSERT_EQ(a.rgba.size(), b.rgba.size());
    std::size_t far = 0;
    for (std::size_t i = 0; i < a.rgba.size(); i += 4) {
      int worst = 0;
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(a.rgba[i + k] - b.rgba[i + k]));
      far += worst > 24;
    }
    const double mean = test::mean_diff_box(a, b, 0, 0, kW, kH);
    const double farShare = double(far) / double(kW * kH);
    EXPECT_LT(mean, 0.3);
    EXPECT_LT(farShare, 0.002);
    std::printf("deferred vs forward: mean %.3f, %.4f %% of pixels off by > 24\n", mean,
                100.0 * farShare);
  }
}

TEST(DeferredSkin, DefaultIsDeferredSingleSampledAndForwardWithMsaa) {
  auto single = make(SkinShading::Default, 1);
  auto msaa = make(SkinShading::Deferred, 4);
  ASSERT_TRUE(single && msaa);
  EXPECT_TRUE(single->info().deferredSkin);
  EXPECT_EQ(msaa->info().samples > 1, !msaa->info().deferredSkin)
      << "the G-buffer is single-sampled: MSAA shades the skin forward";
}

// The visible teeth of an open mouth (fear: AU26 0.75, AU20) read as ivory, not grey: light,
// warm (red >= green >= blue, so not the sky's blue-grey) and brighter than the gums and
// tongue.
TEST(Teeth, IvoryNotGrey) {
  VAGUS_SKIP_WITHOUT_ICT(*test::shared_character());
  auto r = make(SkinShading::Default);
  ASSERT_TRUE(r);
  const Character& c = *test::shared_character();
  FaceState fear = test::neutral_state(c);
  for (int au : {1, 2, 4, 5, 7, 26}) fear.actionUnits.set(au, Side::Both, 0.75f);
  fear.actionUnits.set(20, Side::Both, 0.38f);
  r->set_camera(mouth_closeup(c, 5.0f));
  r->set_debug_view(DebugView::MaterialId);
  const Image ids = r->draw(fear);
  r->set_debug_view(DebugView::Shaded);
  const Image shaded = r->draw(fear);
  const auto teeth = test::mask_of(ids, MaterialKind::Teeth);
  const auto tongue = test::mask_of(ids, MaterialKind::GumsTongue);
  ASSERT_GT(test::count(teeth), 200u);
  ASSERT_GT(test::count(tongue), 200u);
  const test::Rgb t = test::mean_over(shaded, teeth), g = test::mean_over(shaded, tongue);
  std::printf("teeth %.1f %.1f %.1f, gums and tongue %.1f %.1f %.1f\n", t.r, t.g, t.b, g.r, g.g,
              g.b);
  const double luma = 0.2126 * t.r + 0.7152 * t.g + 0.0722 * t.b;
  EXPECT_GT(luma, 185.0);  // dull enamel under a doubled cavity occlusion gives about 160
  EXPECT_GE(t.r, t.g);
  EXPECT_GE(t.g, t.b);
  EXPECT_GT(luma, 0.2126 * g.r + 0.7152 * g.g + 0.0722 * g.b);
}

// Every mouth-opening action (lips part, jaw drop, mouth stretch, with the smile, the lip
// stretcher and the upper-lip raiser) shows the mouth's interior shaded, not as a black gap:
// the teeth and the gums or tongue are in view once the jaw drops, and almost none of the
// interior's pixels are near black (the throat's far back may be dark, not a hole).
TEST(Mouth, EveryOpeningShowsTheInteriorShadedWithNoBlackGap) {
  VAGUS_SKIP_WITHOUT_ICT(*test::shared_character());
  auto r = make(SkinShading::Default);
  ASSERT_TRUE(r);
  const Character& c = *test::shared_character();
  r->set_camera(mouth_closeup(c, 4.0f));
  struct Opening {
    const char* name;
    std::vector<std::pair<int, float>> aus;
    bool jawDropped;
  };
  const std::vector<Opening> openings = {
      {"25", {{25, 1.0f}}, false},
      {"26", {{26, 1.0f}}, true},
      {"27", {{27, 1.0f}}, true},
      {"25+26", {{25, 1.0f}, {26, 0.5f}}, true},
      {"12+25", {{12, 1.0f}, {25, 1.0f}}, false},
      {"20+25+26", {{20, 1.0f}, {25, 1.0f}, {26, 0.6f}}, true},
      {"10+25", {{10, 1.0f}, {25, 1.0f}}, false},
  };
  for (const Opening& o : openings) {
    FaceState s = test::neutral_state(c);
    for (const auto& [au, v] : o.aus) s.actionUnits.set(au, Side::Both, v);
    r->set_debug_view(DebugView::MaterialId);
    const Image ids = r->draw(s);
    r->set_debug_view(DebugView::Shaded);
    const Image shaded = r->draw(s);
    const auto teeth = test::mask_of(ids, MaterialKind::Teeth);
    const auto tongue = test::mask_of(ids, MaterialKind::GumsTongue);
    const auto socket = test::mask_of(ids, MaterialKind::MouthSocket);
    std::size_t interior = 0, black = 0;
    for (std::size_t i = 0; i < teeth.size(); ++i) {
      if (!teeth[i] && !tongue[i] && !socket[i]) continue;
      ++interior;
      const std::uint8_t* p = shaded.rgba.data() + i * 4;
      black += std::max({p[0], p[1], p[2]}) < 16;
    }
    std::printf("%s: interior %zu px (teeth %zu, gums and tongue %zu, socket %zu), near black %zu\n",
                o.name, interior, test::count(teeth), test::count(tongue), test::count(socket),
                black);
    EXPECT_GT(test::count(teeth), 100u) << o.name;
    if (o.jawDropped) {
      EXPECT_GT(test::count(tongue), 200u) << o.name;
    }
    EXPECT_LT(double(black), 0.03 * double(interior)) << o.name;
  }
}

// The key light's spread (LightRig::keySpread) widens a penumbra with the distance from its
// occluder: the jaw's shadow edge on the neck, centimetres below the jaw, is much more
// gradual than under a point light with the same blur, while the lit side stays as bright.
TEST(KeyShadow, PenumbraOnTheNeckWidensWithDistance) {
  VAGUS_SKIP_WITHOUT_ICT(*test::shared_character());
  auto r = make(SkinShading::Default);
  ASSERT_TRUE(r);
  const Character& c = *test::shared_character();
  const FaceState s = test::neutral_state(c);
  // A close-up of the neck: the jaw's shadow edge runs across it, 8-12 cm from the jaw.
  Camera cam = camera_preset(CameraView::Front, c, float(kW) / kH);
  const glm::vec3 neck(0.0f, -0.12f, 0.06f);
  cam.eye = neck + (cam.eye - cam.target) / 2.5f;
  cam.target = neck;
  r->set_camera(cam);
  r->set_debug_view(DebugView::MaterialId);
  const auto skin = test::mask_of(r->draw(s), MaterialKind::Skin);
  r->set_debug_view(DebugView::Shaded);
  const Image soft = r->draw(s);
  LightRig point;
  point.keySpread = -1.0f;
  r->set_light(point);
  const Image hard = r->draw(s);
  r->set_light({});
  auto luma = [](const Image& f, int x, int y) {
    const std::uint8_t* p = f.rgba.data() + (std::size_t(y) * f.width + x) * 4;
    return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
  };
  // Mean over the rows of a band across the neck of the steepest rise over 8 pixels, away
  // from the silhouette (its rim light) by 10 pixels.
  constexpr int kStep = 8, kMargin = 10;
  auto steepest = [&](const Image& f) {
    double sum = 0.0;
    int rows = 0;
    for (int y = kH * 3 / 10; y < kH * 6 / 10; ++y, ++rows) {
      double worst = 0.0;
      for (int x = kMargin; x + kStep + kMargin < kW; ++x) {
        const std::size_t i = std::size_t(y) * kW + x;
        if (!skin[i - kMargin] || !skin[i + kStep + kMargin]) continue;
        worst = std::max(worst, std::abs(luma(f, x + kStep, y) - luma(f, x, y)));
      }
      sum += worst;
    }
    return rows ? sum / rows : 0.0;
  };
  const double softStep = steepest(soft), hardStep = steepest(hard);
  std::printf("neck: steepest 8-pixel rise %.2f (spread) vs %.2f (point light)\n", softStep, hardStep);
  EXPECT_GT(hardStep, 12.0) << "the point light's shadow edge crosses the band";
  EXPECT_LT(softStep, 0.6 * hardStep);
}

}  // namespace
}  // namespace vagus
