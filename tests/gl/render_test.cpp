// Behaviour of the GL renderer, checked through image statistics (no byte-exact goldens).
#include <cstdlib>
#include <filesystem>

#include "gl_test_support.h"
#include "vagus/image_io.h"

namespace vagus {
namespace {

using test::count;
using test::mask_of;

constexpr int kW = 320, kH = 240;

class GlRender : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    character_ = test::shared_character();
    RendererDesc desc;
    desc.width = kW;
    desc.height = kH;
    auto made = create_renderer(desc, character_);
    ASSERT_NE(made.renderer, nullptr) << made.error;
    renderer_ = std::move(made.renderer);
  }
  static void TearDownTestSuite() { renderer_.reset(); }
  void SetUp() override {
    ASSERT_NE(renderer_, nullptr);
    renderer_->resize(kW, kH);
    renderer_->set_view(CameraView::Front);
    renderer_->set_debug_view(DebugView::Shaded);
    renderer_->set_skin(SkinDesc{});
  }
  Image draw(const FaceState& s, DebugView view = DebugView::Shaded) {
    renderer_->set_debug_view(view);
    Image f = renderer_->draw(s);
    renderer_->set_debug_view(DebugView::Shaded);
    return f;
  }
  // Aims the camera at a point with the front view's direction, `zoom` times closer.
  void close_up(const glm::vec3& target, float zoom) {
    Camera cam = camera_preset(CameraView::Front, *character_, float(kW) / kH);
    const glm::vec3 offset = (cam.eye - cam.target) / zoom;
    cam.target = target;
    cam.eye = target + offset;
    cam.nearPlane = 0.01f;
    renderer_->set_camera(cam);
  }
  static std::shared_ptr<const Character> character_;
  static std::unique_ptr<Renderer> renderer_;
};
std::shared_ptr<const Character> GlRender::character_;
std::unique_ptr<Renderer> GlRender::renderer_;

TEST_F(GlRender, FrameHasRequestedSizeAndSequence) {
  const Image a = draw(test::neutral_state(*character_));
  const Image b = draw(test::neutral_state(*character_));
  EXPECT_EQ(a.width, kW);
  EXPECT_EQ(a.height, kH);
  EXPECT_EQ(a.rgba.size(), std::size_t(kW) * kH * 4);
  EXPECT_EQ(b.sequence, a.sequence + 1);
  EXPECT_EQ(a.rgba, b.rgba) << "same state, same frame";
  // Any device: llvmpipe here, a GPU where one is lent.
  const RendererInfo info = renderer_->info();
  EXPECT_FALSE(info.device.empty());
}

TEST_F(GlRender, FaceIsUprightAndCentred) {
  // Top row first: the skin's first rows lie in the upper half, the eyes above the mouth.
  const Image ids = draw(test::neutral_state(*character_), DebugView::MaterialId);
  const auto skin = mask_of(ids, MaterialKind::Skin);
  ASSERT_GT(count(skin), std::size_t(kW * kH / 8));
  const auto sclera = mask_of(ids, MaterialKind::Sclera);
  double eyeY = 0;
  std::size_t n = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      if (sclera[std::size_t(y) * kW + x]) {
        eyeY += y;
        ++n;
      }
  ASSERT_GT(n, 20u);
  EXPECT_LT(eyeY / double(n), kH * 0.5) << "eyes in the upper half of the frame";
}

TEST_F(GlRender, Au12ChangesTheMouthCornersNotTheForehead) {
  const Character& c = *character_;
  FaceState neutral = test::neutral_state(c), smile = neutral;
  smile.actionUnits.set(12, Side::Both, 1.0f);
  const Image a = draw(neutral), b = draw(smile);
  const glm::vec3 mid = 0.5f * (c.leftEye.centre + c.rightEye.centre);
  const float iod = glm::length(c.leftEye.centre - c.rightEye.centre);
  const Camera cam = renderer_->camera();
  auto box_diff = [&](glm::vec3 p, float halfPx) {
    glm::vec2 px;
    EXPECT_TRUE(project_to_pixel(cam, kW, kH, p, px));
    return test::mean_diff_box(a, b, int(px.x - halfPx), int(px.y - halfPx), int(px.x + halfPx),
                               int(px.y + halfPx));
  };
  const float mouthY = mid.y - 1.15f * iod, frontZ = mid.z + 0.35f * iod;
  const double cornerL = box_diff({mid.x + 0.42f * iod, mouthY, frontZ}, 8.0f);
  const double cornerR = box_diff({mid.x - 0.42f * iod, mouthY, frontZ}, 8.0f);
  const double forehead = box_diff({mid.x, mid.y + 1.0f * iod, frontZ}, 8.0f);
  EXPECT_GT(cornerL, 3.0);
  EXPECT_GT(cornerR, 3.0);
  EXPECT_LT(forehead, 0.5);
  EXPECT_GT(cornerL, 6.0 * forehead);
}

TEST_F(GlRender, Au45ClosesTheEyes) {
  VAGUS_SKIP_WITHOUT_ICT(*test::shared_character());
  FaceState open = test::neutral_state(*character_), closed = open;
  closed.actionUnits.set(45, Side::Both, 1.0f);
  const std::size_t irisOpen = count(mask_of(draw(open, DebugView::MaterialId), MaterialKind::Iris));
  const std::size_t irisClosed =
      count(mask_of(draw(closed, DebugView::MaterialId), MaterialKind::Iris));
  EXPECT_GT(irisOpen, 60u);
  // ICT-FaceKit's eyeBlink shapes leave a slit about one pixel high at this size.
  EXPECT_LT(irisClosed, irisOpen / 20 + 1) << "iris pixels vanish when the lids close";
}

TEST_F(GlRender, PupilChangesTheDarkAreaInsideTheIrisByTheDiameterRatio) {
  const Character& c = *character_;
  close_up(c.leftEye.centre + glm::vec3(0, 0, c.leftEye.radius), 9.0f);
  FaceState s = test::neutral_state(c);
  const auto iris = mask_of(draw(s, DebugView::MaterialId), MaterialKind::Iris);
  ASSERT_GT(count(iris), 2000u);
  auto dark_pixels = [&](float pupil) {
    s.effectors.pupil = pupil;
    const Image f = draw(s);
    std::size_t n = 0;
    for (std::size_t i = 0; i < iris.size(); ++i) {
      const std::uint8_t* p = f.rgba.data() + i * 4;
      if (iris[i] && p[0] + p[1] + p[2] < 3 * 22) ++n;
    }
    return double(n);
  };
  const double small = dark_pixels(0.0f), large = dark_pixels(1.0f), mid = dark_pixels(0.5f);
  ASSERT_GT(small, 20.0);
  // Area ratio = squared diameter ratio of the pupil range (7.89 / 1.85 mm).
  const double expected = (7.89 / 1.85) * (7.89 / 1.85);
  EXPECT_GT(large / small, expected * 0.6);
  EXPECT_LT(large / small, expected * 1.5);
  EXPECT_GT(mid, small);
  EXPECT_LT(mid, large);
}

TEST_F(GlRender, SkinToneOrdersRednessAcrossMelanin) {
  const FaceState base = test::neutral_state(*character_);
  const auto skin = mask_of(draw(base, DebugView::MaterialId), MaterialKind::Skin);
  for (float melanin : {0.1f, 0.5f, 0.9f}) {
    SkinDesc sd;
    sd.melanin = melanin;
    renderer_->set_skin(sd);
    auto redness = [&](float tone) {
      FaceState s = base;
      s.effectors.skinTone = tone;
      const test::Rgb m = test::mean_over(draw(s), skin);
      return m.r / std::max(1.0, 0.5 * (m.g + m.b));
    };
    const double pale = redness(0.0f), neutral = redness(0.5f), flushed = redness(1.0f);
    EXPECT_GT(flushed, neutral * 1.03) << "melanin " << melanin;
    EXPECT_GT(neutral, pale * 1.03) << "melanin " << melanin;
  }
}

TEST_F(GlRender, ScleraRednessReddensTheSclera) {
  const FaceState base = test::neutral_state(*character_);
  close_up(character_->leftEye.centre + glm::vec3(0, 0, character_->leftEye.radius), 5.0f);
  const auto sclera = mask_of(draw(base, DebugView::MaterialId), MaterialKind::Sclera);
  ASSERT_GT(count(sclera), 200u);
  auto redness = [&](float v) {
    FaceState s = base;
    s.effectors.scleraRedness = v;
    const test::Rgb m = test::mean_over(draw(s), sclera);
    return m.r / std::max(1.0, 0.5 * (m.g + m.b));
  };
  EXPECT_GT(redness(1.0f), redness(0.5f) * 1.05);
  EXPECT_GT(redness(0.5f), redness(0.0f));
}

TEST_F(GlRender, SweatMakesTheSkinShinier) {
  FaceState dry = test::neutral_state(*character_), wet = dry;
  wet.sweatTear.width = wet.sweatTear.height = 64;
  wet.sweatTear.rg.assign(64 * 64 * 2, 0);
  for (std::size_t i = 0; i < 64 * 64; ++i) wet.sweatTear.rg[i * 2 + 1] = 255;  // sweat
  wet.sweatTear.revision = 1;
  const Image a = draw(dry), b = draw(wet);
  EXPECT_GT(test::mean_diff_box(a, b, 0, 0, kW, kH), 0.5);
  const Image c = draw(dry);
  EXPECT_EQ(a.rgba, c.rgba) << "dry again after the texture goes away";
}

TEST_F(GlRender, ResizeAndLimits) {
  EXPECT_FALSE(renderer_->resize(0, 10));
  EXPECT_FALSE(renderer_->resize(kMaxFrameWidth + 1, 10));
  ASSERT_TRUE(renderer_->resize(200, 100));
  const Image f = draw(test::neutral_state(*character_));
  EXPECT_EQ(f.width, 200);
  EXPECT_EQ(f.height, 100);
  EXPECT_EQ(f.rgba.size(), 200u * 100u * 4u);
}

TEST_F(GlRender, OutOfRangeStateIsClampedNotACrash) {
  FaceState s = test::neutral_state(*character_);
  s.effectors.pupil = 7.0f;
  s.effectors.skinTone = -3.0f;
  s.effectors.scleraRedness = std::nanf("");
  s.sweatTear.width = 10;  // inconsistent with the empty buffer: ignored
  s.actionUnits.set(12, Side::Left, 5.0f);
  const Image f = draw(s);
  EXPECT_EQ(f.width, kW);
  // The same picture as the state clamped by hand: each value to its range's end, NaN to
  // neutral, the inconsistent sweat buffer dropped.
  FaceState clamped = test::neutral_state(*character_);
  clamped.effectors.pupil = 1.0f;
  clamped.effectors.skinTone = 0.0f;
  clamped.effectors.scleraRedness = 0.5f;
  clamped.actionUnits.set(12, Side::Left, 1.0f);
  EXPECT_EQ(f.rgba, draw(clamped).rgba) << "out-of-range values are clamped, not ignored";
  EXPECT_NE(f.rgba, draw(test::neutral_state(*character_)).rgba);
}

TEST(GlRenderCreate, BadSizeAndShaderDirAreErrors) {
  RendererDesc desc;
  desc.width = kMaxFrameWidth + 1;
  desc.height = 10;
  auto made = create_renderer(desc, test::shared_character());
  EXPECT_EQ(made.renderer, nullptr);
  EXPECT_NE(made.error.find("outside"), std::string::npos) << made.error;
  desc = {};
  desc.width = 64;
  desc.height = 64;
  desc.shaderDir = "/nonexistent/shaders";
  made = create_renderer(desc, test::shared_character());
  EXPECT_EQ(made.renderer, nullptr);
  EXPECT_NE(made.error.find("cannot read shader"), std::string::npos) << made.error;
  EXPECT_EQ(create_renderer({}, nullptr).renderer, nullptr);
}

}  // namespace
}  // namespace vagus
