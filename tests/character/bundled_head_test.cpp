// The compact default head that ships in data/assets (ICT-FaceKit Light as a glTF with 16-bit
// morph deltas), quantised glTF export, and the order in which the default character is found.
#include <cmath>
#include <cstdlib>
#include <fstream>

#include <nlohmann/json.hpp>

#include "fixtures.h"
#include "temp_dir.h"
#include "vagus/rig.h"

namespace vagus {
namespace {

namespace fs = std::filesystem;

// Sets VAGUS_ASSETS (searched alone) for one scope.
class OnlyTheseAssets {
 public:
  explicit OnlyTheseAssets(const std::string& folders) {
    if (const char* v = std::getenv("VAGUS_ASSETS")) saved_ = v;
    setenv("VAGUS_ASSETS", folders.c_str(), 1);
    setenv("VAGUS_ASSETS_EXCLUSIVE", "1", 1);
  }
  ~OnlyTheseAssets() {
    if (saved_) setenv("VAGUS_ASSETS", saved_->c_str(), 1);
    else unsetenv("VAGUS_ASSETS");
    unsetenv("VAGUS_ASSETS_EXCLUSIVE");
  }
  OnlyTheseAssets(const OnlyTheseAssets&) = delete;
  OnlyTheseAssets& operator=(const OnlyTheseAssets&) = delete;

 private:
  std::optional<std::string> saved_;
};

float largest_delta(const Character& c) {
  float largest = 0.0f;
  for (const auto* list : {&c.expressions, &c.identities})
    for (const auto& t : *list)
      for (const auto& d : t.deltas)
        largest = std::max({largest, std::fabs(d.x), std::fabs(d.y), std::fabs(d.z)});
  return largest;
}

// `b` holds `a`'s mesh and targets, each delta within `tolerance` per component (a delta that
// rounds to nothing may be missing from b's target).
void expect_same_shapes(const Character& a, const Character& b, float tolerance) {
  ASSERT_EQ(b.positions.size(), a.positions.size());
  float worst = 0.0f;
  for (std::size_t i = 0; i < a.positions.size(); ++i)
    worst = std::max(worst, glm::distance(a.positions[i], b.positions[i]));
  EXPECT_LT(worst, 1e-6f) << "positions";
  EXPECT_EQ(b.indices, a.indices);
  EXPECT_EQ(b.seamSources, a.seamSources);
  EXPECT_EQ(b.skinVertexCount, a.skinVertexCount);
  auto compare = [&](const std::vector<MorphTarget>& ta, const std::vector<MorphTarget>& tb) {
    ASSERT_EQ(tb.size(), ta.size());
    for (std::size_t t = 0; t < ta.size(); ++t) {
      EXPECT_EQ(tb[t].name, ta[t].name);
      std::size_t k = 0;
      float err = 0.0f;
      for (std::size_t i = 0; i < ta[t].vertices.size(); ++i) {
        glm::vec3 db(0.0f);
        if (k < tb[t].vertices.size() && tb[t].vertices[k] == ta[t].vertices[i]) db = tb[t].deltas[k++];
        const glm::vec3 e = glm::abs(db - ta[t].deltas[i]);
        err = std::max({err, e.x, e.y, e.z});
      }
      EXPECT_EQ(k, tb[t].vertices.size()) << ta[t].name << ": b moves vertices a does not";
      EXPECT_LE(err, tolerance) << ta[t].name;
    }
  };
  compare(a.expressions, b.expressions);
  compare(a.identities, b.identities);
}

// The deformed meshes of two characters under one expressive state, largest distance.
float deformed_distance(const Character& a, const Character& b) {
  FaceState s;
  s.actionUnits.set(12, Side::Both, 0.8f);
  s.actionUnits.set(26, Side::Both, 0.6f);
  s.actionUnits.set(1, Side::Left, 0.7f);
  s.identity.assign(a.identities.size(), 1.5f);
  CharacterRig ra(a, *default_au_mapping(a, nullptr));
  CharacterRig rb(b, *default_au_mapping(b, nullptr));
  const auto& ma = ra.update(s);
  const auto& mb = rb.update(s);
  float worst = 0.0f;
  for (std::size_t i = 0; i < ma.positions.size(); ++i)
    worst = std::max(worst, glm::distance(ma.positions[i], mb.positions[i]));
  return worst;
}

// `sizeRatio`: the quantised file's size at most this fraction of the float file's.
void expect_quantised_round_trip(const Character& c, const std::string& stem, double sizeRatio) {
  const fs::path dir = test::unique_temp_dir("vagus-quantised-gltf");
  fs::create_directories(dir);
  std::string error;
  GltfWriteOptions q;
  q.quantiseMorphs = true;
  ASSERT_TRUE(save_gltf(c, dir / (stem + "-q.gltf"), &error, q)) << error;
  ASSERT_TRUE(save_gltf(c, dir / (stem + "-q.glb"), &error, q)) << error;
  ASSERT_TRUE(save_gltf(c, dir / (stem + ".glb"), &error)) << error;
  EXPECT_LT(static_cast<double>(fs::file_size(dir / (stem + "-q.glb"))),
            sizeRatio * static_cast<double>(fs::file_size(dir / (stem + ".glb"))));

  // The text form names the extension it needs, and its targets are normalised SHORTs.
  std::ifstream in(dir / (stem + "-q.gltf"));
  const auto j = nlohmann::json::parse(in);
  ASSERT_TRUE(j.contains("extensionsRequired"));
  EXPECT_EQ(j["extensionsRequired"][0], "KHR_mesh_quantization");
  const int firstTarget = j["meshes"][0]["primitives"][0]["targets"][0]["POSITION"];
  EXPECT_EQ(j["accessors"][firstTarget]["componentType"], 5122);
  EXPECT_EQ(j["accessors"][firstTarget]["normalized"], true);

  auto back = load_gltf(dir / (stem + "-q.glb"), &error);
  ASSERT_TRUE(back.has_value()) << error;
  EXPECT_EQ(back->name, c.name);
  const float step = largest_delta(c) / 32767.0f;
  expect_same_shapes(c, *back, 0.5f * step + 1e-7f);
  EXPECT_LT(deformed_distance(c, *back), 20.0f * step) << "step " << step;
}

TEST(QuantisedGltf, BuiltinHeadRoundTripsWithinHalfAStep) {
  // Its few small targets weigh little beside its mesh and textures.
  expect_quantised_round_trip(test::builtin(), "builtin", 1.0);
}

TEST(QuantisedGltf, IctRoundTripsWithinHalfAStep) {
  VAGUS_REQUIRE_ICT(c);
  expect_quantised_round_trip(*c, "ict", 0.65);
}

TEST(QuantisedGltf, NothingToQuantiseWritesFloats) {
  Character c = test::builtin();
  c.expressions.clear();
  c.identities.clear();
  const fs::path dir = test::unique_temp_dir("vagus-quantised-gltf");
  fs::create_directories(dir);
  GltfWriteOptions q;
  q.quantiseMorphs = true;
  std::string error;
  ASSERT_TRUE(save_gltf(c, dir / "plain.gltf", &error, q)) << error;
  std::ifstream in(dir / "plain.gltf");
  EXPECT_FALSE(nlohmann::json::parse(in).contains("extensionsRequired"));
  auto back = load_gltf(dir / "plain.gltf", &error);
  ASSERT_TRUE(back.has_value()) << error;
  EXPECT_EQ(back->positions, c.positions);
}

fs::path bundled_head() { return bundled_assets_dir() / kIctCompactAsset; }

TEST(BundledHead, IsTheWholeIctFaceKitLightModel) {
  ASSERT_TRUE(fs::exists(bundled_head())) << bundled_head();
  // The repository's budget for it.
  EXPECT_LT(fs::file_size(bundled_head()), 15u << 20);
  std::string error;
  auto c = load_gltf(bundled_head(), &error);
  ASSERT_TRUE(c.has_value()) << error;
  EXPECT_EQ(c->name, "ict-facekit");
  EXPECT_EQ(c->expressions.size(), 57u);
  EXPECT_EQ(c->identities.size(), 20u);
  EXPECT_EQ(c->submeshes.size(), 19u);
  EXPECT_EQ(c->skinVertexCount, 11248u);
  EXPECT_GT(c->leftEye.centre.x, 0.02f);  // the character's left is +X
  EXPECT_LT(c->rightEye.centre.x, -0.02f);
  auto mapping = default_au_mapping(*c, nullptr);
  ASSERT_TRUE(mapping.has_value());
  EXPECT_EQ(mapping->name, "ict-facekit");
  const Rig rig(*c, *mapping);
  EXPECT_TRUE(rig.warnings().empty()) << rig.warnings().front();
}

TEST(BundledHead, MatchesTheFullAssetWithinOneStep) {
  VAGUS_REQUIRE_ICT(full);
  std::string error;
  auto compact = load_gltf(bundled_head(), &error);
  ASSERT_TRUE(compact.has_value()) << error;
  const float step = largest_delta(*full) / 32767.0f;
  expect_same_shapes(*full, *compact, 0.5f * step + 1e-7f);
}

TEST(BundledHead, IsTheDefaultWhereNothingElseIs) {
  const OnlyTheseAssets only(bundled_assets_dir().string());
  std::string log;
  const Character c = load_default_character(&log);
  EXPECT_EQ(c.name, "ict-facekit") << log;
  EXPECT_EQ(c.identities.size(), 20u);
  EXPECT_NE(log.find("(compact)"), std::string::npos) << log;
  auto byName = load_character("ict", &log);
  ASSERT_TRUE(byName.has_value()) << log;
  EXPECT_EQ(byName->expressions.size(), 57u);
}

TEST(BundledHead, AHeadInAnEarlierFolderComesFirst) {
  const fs::path mine = test::unique_temp_dir("vagus-own-head");
  std::string error;
  ASSERT_TRUE(save_gltf(test::builtin(), mine / kDefaultCharacterGlb, &error)) << error;
  const OnlyTheseAssets only(mine.string() + ":" + bundled_assets_dir().string());
  std::string log;
  EXPECT_EQ(load_default_character(&log).name, "builtin-head") << log;
  EXPECT_NE(log.find(kDefaultCharacterGlb), std::string::npos) << log;

  // An unreadable default.glb is skipped with a message, not fatal.
  std::ofstream(mine / kDefaultCharacterGlb, std::ios::trunc) << "glTF but not really";
  log.clear();
  EXPECT_EQ(load_default_character(&log).name, "ict-facekit") << log;
  EXPECT_NE(log.find("(skipped)"), std::string::npos) << log;
}

}  // namespace
}  // namespace vagus
