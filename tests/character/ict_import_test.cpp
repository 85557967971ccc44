// ICT-FaceKit Light import: counts and ranges of its README, units and orientation, sparse
// deltas, fitted eyes.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "fixtures.h"
#include "temp_dir.h"
#include "vagus/rig.h"

namespace vagus {
namespace {

constexpr std::uint32_t kIctVertices = 26719;

const Submesh* find_submesh(const Character& c, const std::string& name) {
  for (const auto& s : c.submeshes)
    if (s.name == name) return &s;
  return nullptr;
}

// Positions of one OBJ's "v" lines, read independently of the importer (in centimetres).
std::vector<glm::vec3> obj_vertices(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<glm::vec3> v;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) != 0) continue;
    std::istringstream ss(line.substr(2));
    glm::vec3 p;
    ss >> p.x >> p.y >> p.z;
    v.push_back(p);
  }
  return v;
}

TEST(IctImport, CountsMatchTheReadme) {
  VAGUS_REQUIRE_ICT(c);
  EXPECT_EQ(c->name, "ict-facekit");
  // Originals are the ICT vertices; seam copies come after them.
  EXPECT_EQ(c->seam_first(), kIctVertices);
  EXPECT_GT(c->seamSources.size(), 0u);
  EXPECT_EQ(c->positions.size(), c->uvs.size());
  EXPECT_EQ(c->positions.size(), c->normals.size());
  // 26,384 polygons: 548 triangles and 25,836 quads -> 52,220 triangles.
  EXPECT_EQ(c->indices.size(), 3u * 52220u);
  EXPECT_EQ(c->skinVertexCount, 11248u);
  EXPECT_EQ(c->expressions.size(), 57u);  // 53 ARKit-style + cheekRaiser_L/R + PupilDilate_L/R
  EXPECT_EQ(c->identities.size(), 20u);   // identity000..019 in this copy
  for (const char* name : {"eyeBlink_L", "eyeBlink_R", "jawOpen", "mouthSmile_L", "browInnerUp_R",
                           "PupilDilate_L", "eyeLookOut_L", "cheekRaiser_R"})
    EXPECT_GE(c->find_expression(name), 0) << name;
}

TEST(IctImport, SubmeshesFollowTheReadmePolygonRanges) {
  VAGUS_REQUIRE_ICT(c);
  struct Expect {
    const char* name;
    std::uint32_t polygons;
    MaterialKind kind;
  };
  // Triangles per part = 2 x quads + triangles; check through the total index count and
  // that each part's polygons map to a contiguous, ordered run.
  const Expect parts[] = {
      {"Face", 9230, MaterialKind::Skin},          {"Head and neck", 1914, MaterialKind::Skin},
      {"Mouth socket", 2082, MaterialKind::MouthSocket},
      {"Gums and tongue", 2972, MaterialKind::GumsTongue},
      {"Teeth", 4490, MaterialKind::Teeth},        {"Sclera left", 800, MaterialKind::Sclera},
      {"Iris left", 798, MaterialKind::Iris},      {"Sclera right", 800, MaterialKind::Sclera},
      {"Iris right", 798, MaterialKind::Iris},
      {"Lacrimal fluid left", 163, MaterialKind::LacrimalFluid},
      {"Eye blend right", 15, MaterialKind::EyeBlend},
      {"Eye occlusion left", 128, MaterialKind::EyeOcclusion},
      {"Eyelashes right", 540, MaterialKind::Eyelashes}};
  for (const auto& e : parts) {
    const Submesh* s = find_submesh(*c, e.name);
    ASSERT_NE(s, nullptr) << e.name;
    EXPECT_EQ(c->materials[static_cast<std::size_t>(s->material)].kind, e.kind) << e.name;
    // Each polygon gives one or two triangles.
    EXPECT_GE(s->indexCount, 3u * e.polygons) << e.name;
    EXPECT_LE(s->indexCount, 6u * e.polygons) << e.name;
  }
  EXPECT_EQ(c->submeshes.size(), 19u);
  std::uint32_t next = 0;
  for (const auto& s : c->submeshes) {
    EXPECT_EQ(s.firstIndex, next) << s.name;
    next = s.firstIndex + s.indexCount;
  }
  EXPECT_EQ(next, c->indices.size());
  // The eyeball parts use exactly the README's vertex ranges (plus their seam copies).
  const Submesh* iris = find_submesh(*c, "Iris left");
  std::set<std::uint32_t> used;
  for (std::uint32_t i = iris->firstIndex; i < iris->firstIndex + iris->indexCount; ++i) {
    std::uint32_t v = c->indices[i];
    if (v >= c->seam_first()) v = c->seamSources[v - c->seam_first()];
    used.insert(v);
  }
  EXPECT_EQ(*used.begin(), 22221u);
  EXPECT_EQ(*used.rbegin(), 23020u);
  EXPECT_EQ(used.size(), 800u);
}

TEST(IctImport, MetresAndCharacterSpace) {
  VAGUS_REQUIRE_ICT(c);
  glm::vec3 lo(1e9f), hi(-1e9f);
  for (std::uint32_t i = 0; i < c->skinVertexCount; ++i) {
    lo = glm::min(lo, c->positions[i]);
    hi = glm::max(hi, c->positions[i]);
  }
  // A human head and neck: about 25 cm wide, 34 cm from neck base to crown.
  EXPECT_NEAR(hi.x - lo.x, 0.248f, 0.01f);
  EXPECT_NEAR(hi.y - lo.y, 0.338f, 0.01f);
  // The nose tip is the frontmost skin point (+Z toward the viewer), on the midline.
  std::uint32_t nose = 0;
  for (std::uint32_t i = 0; i < 9409; ++i)
    if (c->positions[i].z > c->positions[nose].z) nose = i;
  EXPECT_NEAR(c->positions[nose].x, 0.0f, 1e-3f);
  EXPECT_LT(c->positions[nose].y, c->leftEye.centre.y);  // below the eyes (+Y up)
  // The README's left eye lies at +X, the character's left.
  EXPECT_GT(c->leftEye.centre.x, 0.02f);
  EXPECT_LT(c->rightEye.centre.x, -0.02f);
}

TEST(IctImport, EyeCentresArePlausible) {
  VAGUS_REQUIRE_ICT(c);
  for (const Eye* e : {&c->leftEye, &c->rightEye}) {
    // An eyeball: the adult human is 12 mm; ICT-FaceKit's sclera spans about 3 cm.
    EXPECT_GT(e->radius, 0.011f);
    EXPECT_LT(e->radius, 0.017f);
    // Every sclera vertex lies near the fitted sphere.
    double sum = 0.0;
    for (std::uint32_t i = e->firstVertex; i < e->firstVertex + 770; ++i)
      sum += std::fabs(glm::distance(c->positions[i], e->centre) - e->radius);
    EXPECT_LT(sum / 770.0, 0.001) << "mean distance from the fitted sphere";
    // The iris lies at the front of the eyeball.
    float irisFront = -1.0f;
    for (std::uint32_t i = e->firstVertex + 770; i < e->firstVertex + e->vertexCount; ++i)
      irisFront = std::max(irisFront, c->positions[i].z);
    EXPECT_GT(irisFront, e->centre.z + 0.8f * e->radius);
  }
  // Symmetric, about 6.4 cm apart (adult interpupillary distance 5.4-7.4 cm).
  EXPECT_NEAR(c->leftEye.centre.x, -c->rightEye.centre.x, 1e-4f);
  EXPECT_NEAR(c->leftEye.centre.y, c->rightEye.centre.y, 1e-4f);
  const float ipd = c->leftEye.centre.x - c->rightEye.centre.x;
  EXPECT_GT(ipd, 0.054f);
  EXPECT_LT(ipd, 0.074f);
}

TEST(IctImport, DeltasAreSparseAndEqualShapeMinusNeutral) {
  VAGUS_REQUIRE_ICT(c);
  std::size_t stored = 0;
  for (const auto& t : c->expressions) {
    ASSERT_EQ(t.vertices.size(), t.deltas.size()) << t.name;
    EXPECT_TRUE(std::is_sorted(t.vertices.begin(), t.vertices.end())) << t.name;
    EXPECT_GT(t.vertices.size(), 0u) << t.name;
    // An expression moves a part of the mesh, never all of it.
    EXPECT_LT(t.vertices.size(), kIctVertices * 3 / 4) << t.name;
    for (std::uint32_t v : t.vertices) ASSERT_LT(v, kIctVertices) << t.name;
    stored += t.vertices.size();
  }
  // Sparse storage pays: all expressions together hold under a quarter of the dense deltas.
  EXPECT_LT(stored, c->expressions.size() * kIctVertices / 4);
  // Identity modes move the whole head.
  for (const auto& t : c->identities) EXPECT_GT(t.vertices.size(), kIctVertices * 9 / 10);

  // Check one shape against an independent reading of the OBJ files.
  const auto dir = *test::ict_dir();
  const auto neutral = obj_vertices(dir / "generic_neutral_mesh.obj");
  const auto shape = obj_vertices(dir / "jawOpen.obj");
  ASSERT_EQ(neutral.size(), kIctVertices);
  ASSERT_EQ(shape.size(), kIctVertices);
  const MorphTarget& jaw = c->expressions[static_cast<std::size_t>(c->find_expression("jawOpen"))];
  std::size_t k = 0;
  for (std::uint32_t i = 0; i < kIctVertices; ++i) {
    const glm::vec3 d = (shape[i] - neutral[i]) * 0.01f;
    const glm::vec3 cm = glm::abs(shape[i] - neutral[i]);
    const bool moved = std::max(cm.x, std::max(cm.y, cm.z)) > 1.001e-3f;
    if (k < jaw.vertices.size() && jaw.vertices[k] == i) {
      EXPECT_NEAR(jaw.deltas[k].x, d.x, 1e-7f);
      EXPECT_NEAR(jaw.deltas[k].y, d.y, 1e-7f);
      EXPECT_NEAR(jaw.deltas[k].z, d.z, 1e-7f);
      ++k;
    } else {
      ASSERT_FALSE(moved) << "vertex " << i << " moves but has no delta";
    }
  }
  // The jaw opens downward.
  float minY = 0.0f;
  for (const auto& d : jaw.deltas) minY = std::min(minY, d.y);
  EXPECT_LT(minY, -0.02f);
}

TEST(IctImport, EyeLookShapesMoveOnlyTheLids) {
  VAGUS_REQUIRE_ICT(c);
  for (const char* name : {"eyeLookOut_L", "eyeLookIn_R", "eyeLookUp_L", "eyeLookDown_R"}) {
    const auto& t = c->expressions[static_cast<std::size_t>(c->find_expression(name))];
    for (std::uint32_t v : t.vertices) {
      const bool eyeball = (v >= c->leftEye.firstVertex &&
                            v < c->leftEye.firstVertex + c->leftEye.vertexCount) ||
                           (v >= c->rightEye.firstVertex &&
                            v < c->rightEye.firstVertex + c->rightEye.vertexCount);
      ASSERT_FALSE(eyeball) << name << " moves eyeball vertex " << v;
    }
  }
}

TEST(IctImport, MissingFolderIsAnErrorValue) {
  std::string error;
  auto c = import_ict_facekit("/nonexistent/FaceXModel", &error);
  EXPECT_FALSE(c.has_value());
  EXPECT_NE(error.find("cannot read"), std::string::npos) << error;
}

TEST(IctImport, MalformedObjIsAnErrorValue) {
  const auto dir = vagus::test::unique_temp_dir("vagus-bad-ict");
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "generic_neutral_mesh.obj");
    f << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n";
  }
  std::string error;
  EXPECT_FALSE(import_ict_facekit(dir, &error).has_value());
  EXPECT_NE(error.find("out of range"), std::string::npos) << error;
  {
    std::ofstream f(dir / "generic_neutral_mesh.obj");
    f << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  }
  EXPECT_FALSE(import_ict_facekit(dir, &error).has_value());
  EXPECT_NE(error.find("26719"), std::string::npos) << error;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace vagus
