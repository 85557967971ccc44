// Fine lines at rest (habitual_folds.h): found where the character's own expressions fold its
// skin, running the way those folds run, and none where nothing folds; drawn only there, and
// off with SkinDesc::fineLines 0.
#include <cmath>
#include <fstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "gl/habitual_folds.h"
#include "gl_test_support.h"
#include "vagus/assets.h"
#include "vagus/rig.h"

namespace vagus {
namespace {

// iBUG 300-W landmarks (the character's right has the lower numbers).
constexpr int kBrowRightMid = 19, kBrowLeftMid = 24, kEyeRightOuter = 36, kEyeLeftOuter = 45;

std::vector<std::uint32_t> ict_landmarks() {
  std::ifstream in(bundled_assets_dir() / "characters" / "ict-facekit-light.landmarks.json");
  if (!in) return {};
  return nlohmann::json::parse(in).at("vertices").get<std::vector<std::uint32_t>>();
}

struct Region {
  float depth = 0.0f;  // mean fold depth
  glm::vec2 q{0.0f};   // mean direction (doubled angle)
  std::size_t vertices = 0;
};

// The skin vertices within `radius` (metres) of the skin vertex nearest to `point`.
Region region(const Character& c, const std::vector<glm::vec3>& folds, glm::vec3 point,
              float radius) {
  std::size_t nearest = 0;
  float best = 1e9f;
  for (std::size_t i = 0; i < c.skinVertexCount; ++i)
    if (float d = glm::length(c.positions[i] - point); d < best) best = d, nearest = i;
  Region r;
  for (std::size_t i = 0; i < c.skinVertexCount; ++i) {
    if (glm::length(c.positions[i] - c.positions[nearest]) > radius) continue;
    r.depth += folds[i].z;
    r.q += glm::vec2(folds[i]);
    ++r.vertices;
  }
  if (r.vertices) {
    r.depth /= static_cast<float>(r.vertices);
    r.q /= static_cast<float>(r.vertices);
  }
  return r;
}

TEST(HabitualFolds, ForeheadLinesRunAcrossAndCrowsFeetFoldButTheScalpDoesNot) {
  const Character& c = *test::shared_character();
  VAGUS_SKIP_WITHOUT_ICT(c);
  const auto marks = ict_landmarks();
  ASSERT_EQ(marks.size(), 68u);
  auto rig = CharacterRig::create(c, nullptr);
  ASSERT_TRUE(rig);
  const std::vector<glm::vec3> folds = gl::habitual_folds(c, *rig);
  ASSERT_EQ(folds.size(), c.positions.size());
  const auto at = [&](int landmark) { return c.positions[marks[static_cast<std::size_t>(landmark)]]; };

  // The middle of the forehead, 2.5 cm above the brows: frontalis lifts the brows and folds
  // it vertically, so the lines run across (q about (-1, 0): compression at 90 degrees in UV).
  const glm::vec3 brows = 0.5f * (at(kBrowRightMid) + at(kBrowLeftMid));
  const Region forehead = region(c, folds, brows + glm::vec3(0.0f, 0.025f, 0.0f), 0.008f);
  ASSERT_GT(forehead.vertices, 5u);
  EXPECT_GT(forehead.depth, 0.2f);
  EXPECT_LT(forehead.q.x, -0.5f) << "forehead lines must run across the forehead";

  // 1.2 cm beyond each outer eye corner: crow's feet.
  for (int corner : {kEyeRightOuter, kEyeLeftOuter}) {
    const glm::vec3 out = at(corner) + glm::vec3(corner == kEyeRightOuter ? -0.012f : 0.012f, 0, 0);
    const Region feet = region(c, folds, out, 0.006f);
    ASSERT_GT(feet.vertices, 3u);
    EXPECT_GT(feet.depth, 0.1f) << "landmark " << corner;
  }

  // The crown, 6 cm above the forehead point and behind it: nothing folds there.
  const Region crown = region(c, folds, brows + glm::vec3(0.0f, 0.085f, -0.06f), 0.02f);
  ASSERT_GT(crown.vertices, 5u);
  EXPECT_LT(crown.depth, 0.02f);
}

// Renders the forehead close up with the bald head; the energy of its luminance's detail.
double forehead_detail(float fineLines, Image* frame = nullptr) {
  const Character& c = *test::shared_character();
  RendererDesc desc;
  desc.width = 320;
  desc.height = 240;
  desc.hair.style = HairStyle::None;
  desc.skin.fineLines = fineLines;
  auto made = create_renderer(desc, test::shared_character());
  EXPECT_TRUE(made.renderer) << made.error;
  if (!made.renderer) return 0.0;
  Camera cam = camera_preset(CameraView::Front, c, 320.0f / 240.0f);
  const glm::vec3 target = 0.5f * (c.leftEye.centre + c.rightEye.centre) + glm::vec3(0, 0.045f, 0.02f);
  cam.eye = target + (cam.eye - cam.target) / 4.0f;
  cam.target = target;
  cam.nearPlane = 0.01f;
  made.renderer->set_camera(cam);
  const Image f = made.renderer->draw(test::neutral_state(c));
  if (frame) *frame = f;
  const auto lum = [&](int x, int y) {
    const std::uint8_t* p = f.rgba.data() + (static_cast<std::size_t>(y) * f.width + x) * 4;
    return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
  };
  // The middle of the frame, forehead skin only (the brows are below it): the variance of the
  // luminance about its local mean (a 15-pixel box), the scale of the lines.
  double energy = 0.0;
  std::size_t n = 0;
  for (int y = 30; y < 130; y += 2)
    for (int x = 60; x < 260; x += 2) {
      double mean = 0.0;
      for (int dy = -7; dy <= 7; ++dy)
        for (int dx = -7; dx <= 7; ++dx) mean += lum(x + dx, y + dy);
      const double d = lum(x, y) - mean / 225.0;
      energy += d * d;
      ++n;
    }
  return energy / static_cast<double>(n);
}

TEST(HabitualFolds, FineLinesShowOnTheForeheadAtRestAndGoWithFineLinesZero) {
  VAGUS_SKIP_WITHOUT_ICT(*test::shared_character());
  Image with, without;
  const double lines = forehead_detail(1.0f, &with);
  const double none = forehead_detail(0.0f, &without);
  std::printf("forehead detail energy: fineLines 1 %.3f, 0 %.3f\n", lines, none);
  EXPECT_GT(lines, 1.3 * none);
  // Only the skin's detail changes: the frame is otherwise the same picture.
  EXPECT_LT(test::mean_diff_box(with, without, 0, 0, with.width, with.height), 3.0);
}

}  // namespace
}  // namespace vagus
