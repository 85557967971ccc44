// The live tier's coarse triangles (gl/mesh_lod.h, RendererDesc::coarseGeometry): fewer
// triangles over the same vertices, within the error asked for, and frames that look the same.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "gl/mesh_lod.h"
#include "gl_test_support.h"
#include "vagus/image_io.h"

namespace vagus {
namespace {

// A UV sphere of radius r: rings x segments quads, two triangles each.
struct Sphere {
  std::vector<glm::vec3> positions;
  std::vector<std::uint32_t> indices;
};
Sphere uv_sphere(float r, int rings, int segments) {
  Sphere s;
  for (int i = 0; i <= rings; ++i) {
    const float theta = 3.14159265f * static_cast<float>(i) / static_cast<float>(rings);
    for (int j = 0; j < segments; ++j) {
      const float phi = 6.2831853f * static_cast<float>(j) / static_cast<float>(segments);
      s.positions.emplace_back(r * std::sin(theta) * std::cos(phi), r * std::cos(theta),
                               r * std::sin(theta) * std::sin(phi));
    }
  }
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const auto a = static_cast<std::uint32_t>(i * segments + j);
      const auto b = static_cast<std::uint32_t>(i * segments + (j + 1) % segments);
      const auto c = a + static_cast<std::uint32_t>(segments);
      const auto d = b + static_cast<std::uint32_t>(segments);
      s.indices.insert(s.indices.end(), {a, c, b, b, c, d});
    }
  return s;
}

TEST(MeshLod, CoarseTrianglesStayOnTheSurface) {
  // A 1 cm sphere in 0.1 mm facets: far finer than 0.2 mm of error needs.
  const Sphere s = uv_sphere(0.01f, 96, 192);
  const gl::LodTarget target{0.25f, 2e-4f};
  const std::vector<std::uint32_t> coarse = gl::coarse_triangles(s.positions, s.indices, target);
  ASSERT_FALSE(coarse.empty());
  ASSERT_EQ(coarse.size() % 3, 0u);
  std::printf("%zu triangles -> %zu\n", s.indices.size() / 3, coarse.size() / 3);
  EXPECT_LE(coarse.size(), s.indices.size() / 3);  // the share asked for, or close under it
  EXPECT_GT(coarse.size(), s.indices.size() / 100);
  const std::set<std::uint32_t> used(s.indices.begin(), s.indices.end());
  double sagMax = 0.0;
  for (std::size_t k = 0; k < coarse.size(); k += 3) {
    for (int v = 0; v < 3; ++v) ASSERT_TRUE(used.count(coarse[k + v]));
    // A flat facet sinks into a sphere most at its centroid (the sagitta).
    const glm::vec3 c = (s.positions[coarse[k]] + s.positions[coarse[k + 1]] +
                         s.positions[coarse[k + 2]]) / 3.0f;
    sagMax = std::max(sagMax, static_cast<double>(0.01f - glm::length(c)));
  }
  std::printf("deepest facet %.3f mm inside the sphere\n", sagMax * 1e3);
  EXPECT_LT(sagMax, 2 * target.maxErrorMetres);
  EXPECT_GT(sagMax, 0.0);  // coarse facets do cut into the sphere: the error is real
}

TEST(MeshLod, RefusesWhatIsNotAListOfTriangles) {
  const Sphere s = uv_sphere(0.01f, 24, 48);
  std::vector<std::uint32_t> bad = s.indices;
  bad.back() = static_cast<std::uint32_t>(s.positions.size());  // past the vertices
  EXPECT_TRUE(gl::coarse_triangles(s.positions, bad, {}).empty());
  bad = s.indices;
  bad.pop_back();  // not triangles
  EXPECT_TRUE(gl::coarse_triangles(s.positions, bad, {}).empty());
  EXPECT_TRUE(gl::coarse_triangles({}, s.indices, {}).empty());
  EXPECT_TRUE(gl::coarse_triangles(s.positions, s.indices, {1.0f, 1e-3f}).empty());
  EXPECT_TRUE(gl::coarse_triangles(s.positions, s.indices, {0.25f, 0.0f}).empty());
}

// The open mouth (teeth, gums and tongue drawn), the hair and the shadow of the jaw: the live
// frame with coarse triangles against the whole meshes.
FaceState open_mouth(const Character& c) {
  FaceState s = test::neutral_state(c);
  s.actionUnits.set(25, Side::Both, 0.8f);
  s.actionUnits.set(26, Side::Both, 1.0f);
  s.actionUnits.set(10, Side::Both, 0.5f);
  return s;
}

struct Drawn {
  Image shaded, ids;  // the frame, and its MaterialId view
};
Drawn draw_with(const std::shared_ptr<const Character>& c, Quality quality, bool coarse,
                const FaceState& state) {
  RendererDesc desc;
  desc.width = 640;
  desc.height = 480;
  desc.quality = quality;
  desc.coarseGeometry = coarse;
  auto made = create_renderer(desc, c);
  EXPECT_NE(made.renderer, nullptr) << made.error;
  if (!made.renderer) return {};
  Drawn d;
  d.shaded = made.renderer->draw(state);
  made.renderer->set_debug_view(DebugView::MaterialId);
  d.ids = made.renderer->draw(state);
  return d;
}

bool is_hair(const Image& ids, std::size_t i) {
  const std::uint8_t* p = ids.rgba.data() + i * 4;
  return std::abs(p[0] - kHairIdColour[0]) < 8 && std::abs(p[1] - kHairIdColour[1]) < 8 &&
         std::abs(p[2] - kHairIdColour[2]) < 8;
}

TEST(CoarseGeometry, LiveFramesLookTheSame) {
  const auto character = test::shared_character();
  VAGUS_SKIP_WITHOUT_ICT(*character);
  const FaceState state = open_mouth(*character);
  const Drawn whole = draw_with(character, Quality::Live, false, state);
  const Drawn coarse = draw_with(character, Quality::Live, true, state);
  const Image& a = whole.shaded;
  const Image& b = coarse.shaded;
  ASSERT_EQ(a.rgba.size(), b.rgba.size());
  ASSERT_FALSE(a.rgba.empty());
  if (const char* dir = std::getenv("VAGUS_TEST_IMAGES")) {
    write_png(std::string(dir) + "/coarse-whole.png", a, nullptr);
    write_png(std::string(dir) + "/coarse-coarse.png", b, nullptr);
  }
  // The frames differ (the coarse triangles are drawn), by a fraction of a level overall.
  const double overall = test::mean_diff_box(a, b, 0, 0, a.width, a.height);
  EXPECT_GT(overall, 0.0);
  EXPECT_LT(overall, 0.5);
  // Away from the hair, by little in any 16x16 box: no hole, no gap between the teeth (a
  // one-pixel dark line across a box gives about 10 levels).
  double worst = 0.0;
  int worstX = 0, worstY = 0;
  for (int y = 0; y < a.height; y += 16)
    for (int x = 0; x < a.width; x += 16) {
      bool hair = false;
      for (int yy = y; yy < y + 16 && !hair; ++yy)
        for (int xx = x; xx < x + 16 && !hair; ++xx)
          hair = is_hair(whole.ids, static_cast<std::size_t>(yy) * a.width + xx);
      if (hair) continue;
      const double d = test::mean_diff_box(a, b, x, y, x + 16, y + 16);
      if (d > worst) worst = d, worstX = x, worstY = y;
    }
  // The hair's strands move by a fraction of a pixel (its layers rise over the coarse
  // scalp), so pixel by pixel it differs; as a whole it is as dark, and no skin shows through.
  double hairA = 0.0, hairB = 0.0;
  std::size_t hairPixels = 0, hairIdsA = 0, hairIdsB = 0;
  for (std::size_t i = 0; i < a.rgba.size() / 4; ++i) {
    hairIdsA += is_hair(whole.ids, i);
    hairIdsB += is_hair(coarse.ids, i);
    if (!is_hair(whole.ids, i)) continue;
    for (int ch = 0; ch < 3; ++ch) {
      hairA += a.rgba[i * 4 + ch];
      hairB += b.rgba[i * 4 + ch];
    }
    ++hairPixels;
  }
  ASSERT_GT(hairPixels, 1000u);
  hairA /= 3.0 * static_cast<double>(hairPixels);
  hairB /= 3.0 * static_cast<double>(hairPixels);
  std::printf("mean difference %.3f levels; worst 16x16 box off the hair %.2f at (%d, %d); "
              "hair %.2f / %.2f levels, %zu / %zu pixels\n",
              overall, worst, worstX, worstY, hairA, hairB, hairIdsA, hairIdsB);
  EXPECT_LT(worst, 6.0);
  EXPECT_LT(std::abs(hairB - hairA), 0.03 * hairA);
  EXPECT_LT(std::abs(static_cast<double>(hairIdsB) - static_cast<double>(hairIdsA)),
            0.01 * static_cast<double>(hairIdsA));
}

TEST(CoarseGeometry, StillTierDrawsTheWholeMeshes) {
  const auto character = test::shared_character();
  VAGUS_SKIP_WITHOUT_ICT(*character);
  const FaceState state = open_mouth(*character);
  const Drawn asked = draw_with(character, Quality::Still, true, state);
  const Drawn whole = draw_with(character, Quality::Still, false, state);
  ASSERT_FALSE(asked.shaded.rgba.empty());
  EXPECT_TRUE(asked.shaded.rgba == whole.shaded.rgba);
}

}  // namespace
}  // namespace vagus
