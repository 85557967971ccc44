// The oculomotor system seen in rendered frames: the irises turn toward a gaze target, and
// the lids close at a spontaneous blink. The eyes come from a running Oculomotor, so these
// check the whole chain from gaze request to pixels.
#include <cmath>

#include "../gl/gl_test_support.h"
#include "vagus/oculomotor.h"

namespace vagus {
namespace {

constexpr int kW = 320, kH = 240;

struct Centroid {
  double x = 0, y = 0;
  std::size_t n = 0;
};

Centroid centroid(const std::vector<bool>& mask, int width) {
  Centroid c;
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;
    c.x += static_cast<double>(i % width);
    c.y += static_cast<double>(i / width);
    ++c.n;
  }
  if (c.n) {
    c.x /= static_cast<double>(c.n);
    c.y /= static_cast<double>(c.n);
  }
  return c;
}

class EyesInFrames : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    character_ = test::shared_character();
    RendererDesc desc;
    desc.width = kW;
    desc.height = kH;
    auto made = create_renderer(desc, character_);
    ASSERT_NE(made.renderer, nullptr) << made.error;
    renderer_ = std::move(made.renderer);
    renderer_->set_view(CameraView::Front);
  }
  static void TearDownTestSuite() { renderer_.reset(); }

  static OculomotorOptions quiet_eyes() {
    OculomotorOptions o;
    o.microsaccadeRatePerSecond = 0.0f;  // the iris centroid should only move by the shift
    o.driftDiffusion = 0.0f;
    const Character& c = *character_;
    o.leftEyeCentre = {c.leftEye.centre.x, c.leftEye.centre.y, c.leftEye.centre.z};
    o.rightEyeCentre = {c.rightEye.centre.x, c.rightEye.centre.y, c.rightEye.centre.z};
    return o;
  }

  // Iris pixels after the eyes have settled on `target` (character space).
  Centroid iris_looking_at(const Vec3f& target) {
    OculomotorOptions o = quiet_eyes();
    o.blinkRatePerMinute = 0.0f;
    Oculomotor eyes(o);
    ChannelTargets targets;
    GazeRequest gaze;
    gaze.target = target;
    gaze.start = 0.0;
    gaze.ready = 0.6;
    targets.gaze = gaze;
    FaceState s = test::neutral_state(*character_);
    for (int i = 0; i <= 60; ++i) eyes.step(i / 60.0, targets, s);
    renderer_->set_debug_view(DebugView::MaterialId);
    const Image f = renderer_->draw(s);
    renderer_->set_debug_view(DebugView::Shaded);
    return centroid(test::mask_of(f, MaterialKind::Iris), f.width);
  }

  static std::shared_ptr<const Character> character_;
  static std::unique_ptr<Renderer> renderer_;
};
std::shared_ptr<const Character> EyesInFrames::character_;
std::unique_ptr<Renderer> EyesInFrames::renderer_;

TEST_F(EyesInFrames, IrisesTurnTowardTheGazeTarget) {
  const Centroid ahead = iris_looking_at({0.0f, 0.0f, 1.0f});
  // +X is the character's left, which the front camera shows on the image's right.
  const Centroid left = iris_looking_at({0.5f, 0.0f, 0.6f});
  const Centroid right = iris_looking_at({-0.5f, 0.0f, 0.6f});
  const Centroid up = iris_looking_at({0.0f, 0.4f, 0.6f});
  ASSERT_GT(ahead.n, 60u);
  ASSERT_GT(left.n, 30u);
  ASSERT_GT(right.n, 30u);
  EXPECT_GT(left.x, ahead.x + 1.5) << "iris moves toward the character's left";
  EXPECT_LT(right.x, ahead.x - 1.5) << "iris moves toward the character's right";
  EXPECT_LT(up.y, ahead.y - 0.75) << "iris moves up (image rows grow downward)";
}

TEST_F(EyesInFrames, LidsCloseAtASpontaneousBlink) {
  VAGUS_SKIP_WITHOUT_ICT(*character_);
  OculomotorOptions o = quiet_eyes();
  o.blinkRatePerMinute = 60.0f;
  Oculomotor eyes(o);
  ChannelTargets targets;
  FaceState s = test::neutral_state(*character_);
  FaceState open = s;
  // Step in 5 ms ticks until the generator's first blink is fully closed.
  bool closed = false;
  for (int i = 0; i < 4000 && !closed; ++i) {
    eyes.step(i * 0.005, targets, s);
    if (s.blinkCount == 0) open = s;
    closed = s.leftEye.lidClosure > 0.97f && s.rightEye.lidClosure > 0.97f;
  }
  ASSERT_TRUE(closed) << "a blink within 20 s at 60 blinks/min";
  EXPECT_EQ(s.actionUnits.get(45), 0.0f) << "closure comes from the blink generator alone";
  renderer_->set_debug_view(DebugView::MaterialId);
  const std::size_t irisOpen = test::count(test::mask_of(renderer_->draw(open), MaterialKind::Iris));
  const std::size_t irisShut = test::count(test::mask_of(renderer_->draw(s), MaterialKind::Iris));
  renderer_->set_debug_view(DebugView::Shaded);
  EXPECT_GT(irisOpen, 60u);
  // ICT-FaceKit's closed lids leave a slit about one pixel high at this size.
  EXPECT_LT(irisShut, irisOpen / 20 + 1);
}

}  // namespace
}  // namespace vagus
