// Partial redraw in the live tier: a frame whose only change is in the eyes (a blink, a
// saccade, the pupil) is drawn within the eyes' rectangle over the frame before, and is the
// same picture as that state drawn whole; any other change is drawn whole.
#include <cstdio>
#include <cstdlib>

#include "gl_test_support.h"

namespace vagus {
namespace {

constexpr int kW = 320, kH = 240;

std::unique_ptr<Renderer> live_renderer() {
  RendererDesc desc;
  desc.width = kW;
  desc.height = kH;
  auto made = create_renderer(desc, test::shared_character());
  EXPECT_TRUE(made.renderer) << made.error;
  return std::move(made.renderer);
}

// Pixels whose channels differ by more than `tolerance`.
std::size_t differing(const Image& a, const Image& b, int tolerance) {
  std::size_t n = 0;
  for (std::size_t i = 0; i + 3 < a.rgba.size() && i + 3 < b.rgba.size(); i += 4)
    for (int c = 0; c < 3; ++c)
      if (std::abs(int(a.rgba[i + c]) - int(b.rgba[i + c])) > tolerance) {
        ++n;
        break;
      }
  return n;
}

struct Case {
  const char* what;
  void (*change)(FaceState&);
  bool partial;
};

TEST(PartialRedraw, OnlyTheEyesChangedIsDrawnThereAndEqualsTheWholeFrame) {
  VAGUS_SKIP_WITHOUT_ICT(*test::shared_character());
  const Character& c = *test::shared_character();
  const Case cases[] = {
      {"blink", [](FaceState& s) { s.leftEye.lidClosure = s.rightEye.lidClosure = 0.7f; }, true},
      {"saccade", [](FaceState& s) { s.leftEye.yaw = s.rightEye.yaw = 0.2f; }, true},
      {"pupil", [](FaceState& s) { s.effectors.pupil = 0.9f; }, true},
      {"jaw", [](FaceState& s) { s.actionUnits.set(26, Side::Both, 0.8f); }, false},
      {"flush", [](FaceState& s) { s.effectors.skinTone = 0.9f; }, false},
      {"head", [](FaceState& s) { s.head.yaw = 0.1f; }, false},
  };
  auto renderer = live_renderer();
  ASSERT_TRUE(renderer);
  const FaceState neutral = test::neutral_state(c);
  for (const Case& k : cases) {
    SCOPED_TRACE(k.what);
    renderer->draw(neutral);
    const Image before = renderer->draw(neutral);
    FaceState changed = neutral;
    k.change(changed);
    const Image drawn = renderer->draw(changed);
    EXPECT_EQ(renderer->last_timings().partial, k.partial);
    // The same state drawn whole: any setter draws the next frame whole.
    renderer->set_camera(renderer->camera());
    const Image whole = renderer->draw(changed);
    EXPECT_FALSE(renderer->last_timings().partial);
    const std::size_t off = differing(drawn, whole, 2);
    std::printf("%s: partial %d, %zu pixels off by more than 2 levels, %zu at all\n", k.what,
                k.partial ? 1 : 0, off, differing(drawn, whole, 0));
    EXPECT_LE(off, 3u) << "the frame drawn over the last one is not the whole frame's picture";
    EXPECT_GT(differing(drawn, before, 8), 20u) << "the change does not show";
  }
}

}  // namespace
}  // namespace vagus
