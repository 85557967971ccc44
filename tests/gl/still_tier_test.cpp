// The still tier (Quality::Still): supersampling, the subsurface scattering of the deferred
// skin (its kernel and what it does to the picture) and its settings.
#include <cmath>
#include <cstdio>

#include "gl/subsurface.h"
#include "gl_test_support.h"

namespace vagus {
namespace {

constexpr int kW = 320, kH = 240;

std::unique_ptr<Renderer> make(Quality quality, SkinShading shading = SkinShading::Default) {
  RendererDesc desc;
  desc.skinShading = shading;
  desc.width = kW;
  desc.height = kH;
  desc.quality = quality;
  desc.hair.style = HairStyle::None;
  auto made = create_renderer(desc, test::shared_character());
  EXPECT_NE(made.renderer, nullptr) << made.error;
  return std::move(made.renderer);
}

// The kernel moves light and makes none, and follows skin's profile: red spreads farthest,
// blue least (d'Eon and Luebke's Gaussians), symmetric about the centre, within its range.
TEST(SubsurfaceKernel, EachChannelSumsToOneAndRedReachesFarthest) {
  const gl::SssKernel k = gl::sss_kernel();
  glm::dvec3 sum(0.0), spread(0.0);
  double offsets = 0.0;
  EXPECT_EQ(k[0].offsetMm, 0.0f);
  for (const gl::SssTap& tap : k) {
    EXPECT_LE(std::fabs(tap.offsetMm), gl::kSssRangeMm + 1e-4f);
    EXPECT_GE(tap.weight.r, 0.0f);
    EXPECT_GE(tap.weight.b, 0.0f);
    sum += glm::dvec3(tap.weight);
    spread += glm::dvec3(tap.weight) * double(tap.offsetMm) * double(tap.offsetMm);
    offsets += tap.offsetMm;
  }
  EXPECT_NEAR(sum.r, 1.0, 1e-5);
  EXPECT_NEAR(sum.g, 1.0, 1e-5);
  EXPECT_NEAR(sum.b, 1.0, 1e-5);
  EXPECT_NEAR(offsets, 0.0, 1e-4);
  EXPECT_GT(spread.r, 3.0 * spread.g) << "red " << spread.r << " green " << spread.g;
  EXPECT_GT(spread.g, spread.b) << "green " << spread.g << " blue " << spread.b;
  // The profile itself: at 2 mm red is still there, blue all but gone.
  const glm::vec3 at2 = gl::skin_profile(2.0f);
  EXPECT_GT(at2.r, 20.0f * at2.b);
}

TEST(StillTier, ReportsItsSettings) {
  auto live = make(Quality::Live), still = make(Quality::Still);
  ASSERT_TRUE(live && still);
  EXPECT_EQ(live->info().quality, Quality::Live);
  EXPECT_EQ(live->info().supersample, 1);
  EXPECT_FALSE(live->info().subsurface);
  EXPECT_EQ(still->info().quality, Quality::Still);
  EXPECT_EQ(still->info().supersample, kStillSupersample);
  EXPECT_EQ(still->info().samples, 1) << "the still tier supersamples instead";
  EXPECT_TRUE(still->info().deferredSkin);
  EXPECT_TRUE(still->info().subsurface);
  const Image f = still->draw(test::neutral_state(*test::shared_character()));
  EXPECT_EQ(f.width, kW);
  EXPECT_EQ(f.height, kH);
  // A size whose supersampled frame would pass kMaxFrameWidth is drawn at its own size.
  ASSERT_TRUE(still->resize(kMaxFrameWidth / 2 + 8, 400));
  EXPECT_EQ(still->info().supersample, 1);
  ASSERT_TRUE(still->resize(kW, kH));
  EXPECT_EQ(still->info().supersample, kStillSupersample);
  EXPECT_EQ(std::string(quality_name(Quality::Still)), "still");
  Quality q = Quality::Live;
  EXPECT_TRUE(parse_quality("still", q));
  EXPECT_EQ(q, Quality::Still);
  EXPECT_FALSE(parse_quality("best", q));
}

// Horizontal differences between neighbouring skin pixels, per channel: the pores, creases
// and shading detail the scattering smooths.
glm::dvec3 detail_energy(const Image& f, const std::vector<bool>& skin) {
  glm::dvec3 e(0.0);
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x + 1 < f.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * f.width + x;
      if (!skin[i] || !skin[i + 1]) continue;
      for (int c = 0; c < 3; ++c)
        e[c] += std::abs(int(f.rgba[i * 4 + c]) - int(f.rgba[(i + 1) * 4 + c]));
    }
  return e;
}

// Red light travels millimetres under the skin and blue hardly at all, so the scattering
// smooths the red channel's detail more than the blue's, against the same still tier with
// the skin shaded forward (supersampled alike, no scattering). The skin's overall colour stays
// close: the blur moves light, it makes none.
TEST(StillTier, ScattersRedFartherThanBlue) {
  auto plain = make(Quality::Still, SkinShading::Forward), still = make(Quality::Still);
  ASSERT_TRUE(plain && still);
  EXPECT_FALSE(plain->info().subsurface);
  const Character& c = *test::shared_character();
  FaceState s = test::neutral_state(c);
  s.actionUnits.set(4, Side::Both, 0.8f);  // creases between the brows
  s.actionUnits.set(12, Side::Both, 0.6f);
  plain->set_debug_view(DebugView::MaterialId);
  const std::vector<bool> skin = test::mask_of(plain->draw(s), MaterialKind::Skin);
  plain->set_debug_view(DebugView::Shaded);
  ASSERT_GT(test::count(skin), std::size_t{5000});
  const Image a = plain->draw(s), b = still->draw(s);
  const glm::dvec3 ep = detail_energy(a, skin), es = detail_energy(b, skin);
  const double plainRatio = ep.r / ep.b, scatteredRatio = es.r / es.b;
  std::printf("detail red/blue: forward %.3f, scattered %.3f\n", plainRatio, scatteredRatio);
  EXPECT_LT(scatteredRatio, 0.9 * plainRatio);
  const test::Rgb ml = test::mean_over(a, skin), ms = test::mean_over(b, skin);
  std::printf("skin mean forward %.1f %.1f %.1f, scattered %.1f %.1f %.1f\n", ml.r, ml.g, ml.b,
              ms.r, ms.g, ms.b);
  EXPECT_NEAR(ms.r, ml.r, 0.1 * ml.r);
  EXPECT_NEAR(ms.g, ml.g, 0.1 * ml.g);
  EXPECT_NEAR(ms.b, ml.b, 0.12 * ml.b);
  EXPECT_GT(ms.r, ms.g);
  EXPECT_GT(ms.g, ms.b);
}

}  // namespace
}  // namespace vagus
