// TensionMap: signs on single triangles, and the smile's stretch and compression on the
// ICT-FaceKit face (skipped when the asset is absent).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "vagus/assets.h"
#include "vagus/tension_map.h"

namespace vagus {
namespace {

const std::vector<glm::vec3> kTriangle = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
const std::vector<std::uint32_t> kOne = {0, 1, 2};

std::vector<glm::vec3> scaled(const std::vector<glm::vec3>& p, float s) {
  std::vector<glm::vec3> out;
  for (const glm::vec3& x : p) out.push_back(x * s);
  return out;
}

TEST(TensionMap, StretchedTriangleIsStretchOnly) {
  const TensionMap map(kTriangle, kOne);
  const auto out = map.compute(scaled(kTriangle, 1.05f));  // perimeter +5 %
  ASSERT_EQ(out.size(), 3u);
  for (const glm::vec2& t : out) {
    EXPECT_NEAR(t.x, 0.5f, 1e-4f);  // 5 % of the 10 % saturation
    EXPECT_FLOAT_EQ(t.y, 0.0f);
  }
}

TEST(TensionMap, CompressedTriangleIsCompressionOnly) {
  const TensionMap map(kTriangle, kOne);
  const auto out = map.compute(scaled(kTriangle, 0.97f));
  for (const glm::vec2& t : out) {
    EXPECT_FLOAT_EQ(t.x, 0.0f);
    EXPECT_NEAR(t.y, 0.3f, 1e-4f);
  }
}

TEST(TensionMap, RestPoseAndRigidMotionAreTensionFree) {
  const TensionMap map(kTriangle, kOne);
  for (const glm::vec2& t : map.compute(kTriangle)) EXPECT_EQ(t, glm::vec2(0.0f));
  std::vector<glm::vec3> moved;  // rotated 90 degrees about z and shifted
  for (const glm::vec3& p : kTriangle) moved.push_back({-p.y + 3.0f, p.x - 1.0f, p.z + 2.0f});
  for (const glm::vec2& t : map.compute(moved)) {
    EXPECT_NEAR(t.x, 0.0f, 1e-6f);
    EXPECT_NEAR(t.y, 0.0f, 1e-6f);
  }
}

TEST(TensionMap, SaturatesAndAveragesOverIncidentTriangles) {
  // Two triangles sharing edge 1-2; only the first is stretched (vertex 0 pulled away).
  const std::vector<glm::vec3> rest = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  const std::vector<std::uint32_t> tris = {0, 1, 2, 1, 3, 2};
  const TensionMap map(rest, tris, {.saturation = 0.1f});
  EXPECT_EQ(map.edge_count(), 5u);  // the shared edge is stored once
  std::vector<glm::vec3> cur = rest;
  cur[0] = {-0.02f, -0.02f, 0.0f};
  const auto out = map.compute(cur);
  const float d = glm::distance(cur[0], cur[1]);
  const float t1 = (2.0f * d + std::sqrt(2.0f)) / (2.0f + std::sqrt(2.0f)) - 1.0f;
  EXPECT_NEAR(out[0].x, std::min(1.0f, t1 / 0.1f), 1e-4f);
  EXPECT_NEAR(out[1].x, 0.5f * t1 / 0.1f, 1e-4f);  // half its triangles stretched
  EXPECT_FLOAT_EQ(out[3].x, 0.0f);
  cur[0] = {-1.0f, -1.0f, 0.0f};
  EXPECT_FLOAT_EQ(map.compute(cur)[0].x, 1.0f);
}

TEST(TensionMap, BadInputIsRefusedNotFatal) {
  const std::vector<std::uint32_t> bad = {0, 1, 7, 0, 0, 1, 0, 1};  // out of range, degenerate, partial
  const TensionMap map(kTriangle, bad);
  EXPECT_EQ(map.triangle_count(), 0u);
  std::vector<glm::vec2> out(2);
  EXPECT_FALSE(map.compute(kTriangle, out));  // wrong output size
  EXPECT_EQ(map.compute(kTriangle), std::vector<glm::vec2>(3, glm::vec2(0.0f)));
  const TensionMap empty;
  EXPECT_TRUE(empty.compute(std::span<const glm::vec3>{}).empty());
}

// ---- ICT-FaceKit --------------------------------------------------------------------

constexpr std::uint32_t kFaceVertices = 9409;  // README: geometry #0, "Face", [0:9408]

struct Obj {
  std::vector<glm::vec3> positions;
  std::vector<std::uint32_t> triangles;  // fan-triangulated faces
};

Obj read_obj(const std::filesystem::path& file, bool faces) {
  Obj obj;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) == 0) {
      std::istringstream s(line.substr(2));
      glm::vec3 p;
      s >> p.x >> p.y >> p.z;
      obj.positions.push_back(p);
    } else if (faces && line.rfind("f ", 0) == 0) {
      std::istringstream s(line.substr(2));
      std::vector<std::uint32_t> idx;
      std::string corner;
      while (s >> corner) idx.push_back(static_cast<std::uint32_t>(std::stoul(corner)) - 1);
      for (std::size_t k = 1; k + 1 < idx.size(); ++k)
        obj.triangles.insert(obj.triangles.end(), {idx[0], idx[k], idx[k + 1]});
    }
  }
  return obj;
}

class IctSmile : public ::testing::Test {
 public:
  void SetUp() override {
    const auto neutral = find_asset("ict-facekit/FaceXModel/generic_neutral_mesh.obj");
    if (!neutral) GTEST_SKIP() << "ICT-FaceKit not on the asset search path";
    folder_ = neutral->parent_path();
    rest_ = read_obj(*neutral, true);
    ASSERT_GE(rest_.positions.size(), kFaceVertices);
    // The face region only: triangles whose three vertices are face vertices.
    for (std::size_t i = 0; i + 2 < rest_.triangles.size(); i += 3)
      if (rest_.triangles[i] < kFaceVertices && rest_.triangles[i + 1] < kFaceVertices &&
          rest_.triangles[i + 2] < kFaceVertices)
        face_.insert(face_.end(), rest_.triangles.begin() + static_cast<std::ptrdiff_t>(i),
                     rest_.triangles.begin() + static_cast<std::ptrdiff_t>(i) + 3);
  }

  std::vector<glm::vec2> tension(const std::string& shape) const {
    const Obj smile = read_obj(folder_ / (shape + ".obj"), false);
    EXPECT_EQ(smile.positions.size(), rest_.positions.size());
    const TensionMap map(rest_.positions, face_);
    return map.compute(smile.positions);
  }

  // Mean stretch and compression of the face vertices within `radius` (cm) of the surface
  // point nearest to `at` (the OBJ is in centimetres).
  glm::vec2 mean_near(const std::vector<glm::vec2>& t, glm::vec3 at, float radius = 0.7f) const {
    std::uint32_t best = 0;
    for (std::uint32_t v = 0; v < kFaceVertices; ++v)
      if (glm::distance(rest_.positions[v], at) < glm::distance(rest_.positions[best], at)) best = v;
    glm::vec2 sum(0.0f);
    int n = 0;
    for (std::uint32_t v = 0; v < kFaceVertices; ++v)
      if (glm::distance(rest_.positions[v], rest_.positions[best]) < radius) {
        sum += t[v];
        ++n;
      }
    return n ? sum / static_cast<float>(n) : sum;
  }
  glm::vec3 at(std::uint32_t v) const { return rest_.positions[v]; }

  std::filesystem::path folder_;
  Obj rest_;
  std::vector<std::uint32_t> face_;
};

// Multi-PIE landmarks (README): 31/35 nose alae, 48/54 mouth corners, 8 chin, 36/45 outer eye
// corners; indices for the character's right / left.
struct SideLandmarks {
  std::uint32_t ala, corner, eyeOuter;
};
constexpr SideLandmarks kRight{1140, 5708, 1507};
constexpr SideLandmarks kLeft{3360, 6213, 3721};
constexpr std::uint32_t kChin = 966;

void expect_smile(const IctSmile& f, const std::vector<glm::vec2>& t, SideLandmarks s,
                  const char* side) {
  auto mix = [&](std::uint32_t a, std::uint32_t b, float k) {
    return f.at(a) + (f.at(b) - f.at(a)) * k;
  };
  // The upper lip between the ala and the corner, and the lip and skin below the corner,
  // are pulled toward the cheek: stretch.
  for (float k : {0.4f, 0.6f}) {
    const glm::vec2 m = f.mean_near(t, mix(s.ala, s.corner, k));
    EXPECT_GT(m.x, 0.2f) << side << " ala-to-corner " << k;
    EXPECT_GT(m.x, 2.0f * m.y) << side << " ala-to-corner " << k;
  }
  const glm::vec2 below = f.mean_near(t, mix(s.corner, kChin, 0.25f));
  EXPECT_GT(below.x, 0.5f) << side << " below the corner";
  // Lateral to the corner, along the lower nasolabial fold, the cheek bunches: compression.
  const glm::vec2 fold = f.mean_near(t, mix(s.corner, s.eyeOuter, 0.25f));
  EXPECT_GT(fold.y, 0.5f) << side << " nasolabial";
  EXPECT_GT(fold.y, 2.0f * fold.x) << side << " nasolabial";
}

TEST_F(IctSmile, SmileLeftStretchesTheLipsAndCompressesTheNasolabialArea) {
  const auto t = tension("mouthSmile_L");
  expect_smile(*this, t, kLeft, "left");
  // The other side barely moves.
  const glm::vec2 other = mean_near(t, at(kRight.corner) + (at(kRight.eyeOuter) - at(kRight.corner)) * 0.25f);
  EXPECT_LT(other.x + other.y, 0.1f);
}

TEST_F(IctSmile, SmileRightMirrorsIt) {
  expect_smile(*this, tension("mouthSmile_R"), kRight, "right");
}

}  // namespace
}  // namespace vagus
