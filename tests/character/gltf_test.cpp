// glTF 2.0: round trips of the ICT head (or the built-in head) with morph targets, and a
// hand-written file with sparse accessors and a skin.
#include <cmath>
#include <cstring>
#include <fstream>

#include <nlohmann/json.hpp>

#include "fixtures.h"
#include "temp_dir.h"
#include "vagus/rig.h"

namespace vagus {
namespace {

namespace fs = std::filesystem;

fs::path temp_path(const std::string& name) {
  const fs::path dir = vagus::test::unique_temp_dir("vagus-gltf-test");
  fs::create_directories(dir);
  return dir / name;
}

void expect_round_trip(const Character& c, const fs::path& file) {
  std::string error;
  ASSERT_TRUE(save_gltf(c, file, &error)) << error;
  auto back = load_gltf(file, &error);
  ASSERT_TRUE(back.has_value()) << error;
  EXPECT_EQ(back->name, c.name);
  ASSERT_EQ(back->positions.size(), c.positions.size());
  EXPECT_EQ(back->positions, c.positions);
  EXPECT_EQ(back->uvs, c.uvs);
  EXPECT_EQ(back->indices, c.indices);
  EXPECT_EQ(back->seamSources, c.seamSources);
  EXPECT_EQ(back->skinVertexCount, c.skinVertexCount);
  for (std::size_t i = 0; i < c.normals.size(); i += 97)
    EXPECT_NEAR(glm::dot(back->normals[i], c.normals[i]), 1.0f, 1e-5f);
  ASSERT_EQ(back->submeshes.size(), c.submeshes.size());
  for (std::size_t i = 0; i < c.submeshes.size(); ++i) {
    EXPECT_EQ(back->submeshes[i].name, c.submeshes[i].name);
    EXPECT_EQ(back->submeshes[i].firstIndex, c.submeshes[i].firstIndex);
    EXPECT_EQ(back->submeshes[i].indexCount, c.submeshes[i].indexCount);
    EXPECT_EQ(back->materials[static_cast<std::size_t>(back->submeshes[i].material)].kind,
              c.materials[static_cast<std::size_t>(c.submeshes[i].material)].kind);
  }
  ASSERT_EQ(back->expressions.size(), c.expressions.size());
  for (std::size_t i = 0; i < c.expressions.size(); ++i) {
    const auto& a = c.expressions[i];
    const auto& b = back->expressions[i];
    EXPECT_EQ(b.name, a.name);
    ASSERT_EQ(b.vertices, a.vertices) << a.name;
    for (std::size_t k = 0; k < a.deltas.size(); ++k) ASSERT_EQ(b.deltas[k], a.deltas[k]) << a.name;
  }
  ASSERT_EQ(back->identities.size(), c.identities.size());
  for (std::size_t i = 0; i < c.identities.size(); ++i) {
    EXPECT_EQ(back->identities[i].name, c.identities[i].name);
    EXPECT_EQ(back->identities[i].vertices, c.identities[i].vertices);
    EXPECT_EQ(back->identities[i].deltas, c.identities[i].deltas);
  }
  // The eyes are fitted again from the sclera submeshes: the same centres.
  EXPECT_LT(glm::distance(back->leftEye.centre, c.leftEye.centre), 1e-5f);
  EXPECT_LT(glm::distance(back->rightEye.centre, c.rightEye.centre), 1e-5f);
  EXPECT_EQ(back->leftEye.firstVertex, c.leftEye.firstVertex);
  EXPECT_EQ(back->leftEye.vertexCount, c.leftEye.vertexCount);

  // The re-imported character deforms like the original.
  FaceState s;
  s.actionUnits.set(12, Side::Both, 0.8f);
  s.actionUnits.set(26, Side::Both, 0.5f);
  s.leftEye.yaw = 0.2f;
  CharacterRig ra(c, *default_au_mapping(c, nullptr));
  CharacterRig rb(*back, *default_au_mapping(*back, nullptr));
  const auto& ma = ra.update(s);
  const auto& mb = rb.update(s);
  for (std::size_t i = 0; i < ma.positions.size(); i += 13)
    ASSERT_LT(glm::distance(ma.positions[i], mb.positions[i]), 1e-6f) << i;
}

TEST(Gltf, IctRoundTripWithMorphTargets) {
  VAGUS_REQUIRE_ICT(c);
  expect_round_trip(*c, temp_path("ict.glb"));
}

TEST(Gltf, BuiltinRoundTripWithMorphTargets) {
  expect_round_trip(test::builtin(), temp_path("builtin.gltf"));
  // The text form really stores the targets as sparse accessors without a base view.
  std::ifstream in(temp_path("builtin.gltf"));
  const auto j = nlohmann::json::parse(in);
  int sparse = 0;
  for (const auto& a : j["accessors"])
    if (a.contains("sparse") && !a.contains("bufferView")) ++sparse;
  EXPECT_EQ(static_cast<std::size_t>(sparse), test::builtin().expressions.size());
  EXPECT_EQ(j["meshes"][0]["extras"]["targetNames"].size(), test::builtin().expressions.size());
}

// ---------------------------------------------------------------- A hand-written skinned file

std::string base64(const std::vector<unsigned char>& data) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < data.size(); i += 3) {
    const unsigned v = (data[i] << 16) | (data[i + 1] << 8) | data[i + 2];
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += table[(v >> 6) & 63];
    out += table[v & 63];
  }
  if (i + 1 == data.size()) {
    const unsigned v = data[i] << 16;
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == data.size()) {
    const unsigned v = (data[i] << 16) | (data[i + 1] << 8);
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += table[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

struct Blob {
  std::vector<unsigned char> bytes;
  nlohmann::json views = nlohmann::json::array();
  int add(const void* p, std::size_t n) {
    while (bytes.size() % 4) bytes.push_back(0);
    views.push_back({{"buffer", 0}, {"byteOffset", bytes.size()}, {"byteLength", n}});
    const auto* b = static_cast<const unsigned char*>(p);
    bytes.insert(bytes.end(), b, b + n);
    return static_cast<int>(views.size()) - 1;
  }
};

// A 10 cm quad in two bones: vertices 0, 1 on the root joint, 2, 3 on the upper joint (at
// y = 5 cm). Morph "lift" is sparse (vertices 2 and 3), "push" dense (vertex 1).
fs::path write_skinned_quad() {
  Blob b;
  const float pos[] = {0, 0, 0, 0.1f, 0, 0, 0.1f, 0.1f, 0, 0, 0.1f, 0};
  const std::uint16_t idx[] = {0, 1, 2, 0, 2, 3};
  const std::uint16_t sparseIdx[] = {2, 3};
  const float sparseVal[] = {0, 0.01f, 0, 0, 0.02f, 0};
  const float dense[] = {0, 0, 0, 0.005f, 0, 0, 0, 0, 0, 0, 0, 0};
  const std::uint8_t joints[] = {0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  const float weights[] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  const float ibm[] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1,
                       1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.05f, 0, 1};
  const int vPos = b.add(pos, sizeof pos), vIdx = b.add(idx, sizeof idx);
  const int vSi = b.add(sparseIdx, sizeof sparseIdx), vSv = b.add(sparseVal, sizeof sparseVal);
  const int vDense = b.add(dense, sizeof dense), vJ = b.add(joints, sizeof joints);
  const int vW = b.add(weights, sizeof weights), vIbm = b.add(ibm, sizeof ibm);
  using nlohmann::json;
  json accessors = json::array({
      {{"bufferView", vPos}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"},
       {"min", {0, 0, 0}}, {"max", {0.1, 0.1, 0}}},
      {{"bufferView", vIdx}, {"componentType", 5123}, {"count", 6}, {"type", "SCALAR"}},
      {{"componentType", 5126}, {"count", 4}, {"type", "VEC3"}, {"min", {0, 0, 0}},
       {"max", {0, 0.02, 0}},
       {"sparse", {{"count", 2},
                   {"indices", {{"bufferView", vSi}, {"componentType", 5123}}},
                   {"values", {{"bufferView", vSv}}}}}},
      {{"bufferView", vDense}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"},
       {"min", {0, 0, 0}}, {"max", {0.005, 0, 0}}},
      {{"bufferView", vJ}, {"componentType", 5121}, {"count", 4}, {"type", "VEC4"}},
      {{"bufferView", vW}, {"componentType", 5126}, {"count", 4}, {"type", "VEC4"}},
      {{"bufferView", vIbm}, {"componentType", 5126}, {"count", 2}, {"type", "MAT4"}},
  });
  json gltf = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0, 1}}}}},
      {"nodes", {{{"name", "quad"}, {"mesh", 0}, {"skin", 0}},
                 {{"name", "root"}, {"children", {2}}},
                 {{"name", "upper"}, {"translation", {0, 0.05, 0}}}}},
      {"skins", {{{"joints", {1, 2}}, {"inverseBindMatrices", 6}}}},
      {"materials", {{{"name", "Skin material"},
                      {"pbrMetallicRoughness", {{"baseColorFactor", {0.9, 0.6, 0.5, 1.0}},
                                                {"roughnessFactor", 0.4}}}}}},
      {"meshes", {{{"name", "quad"},
                   {"extras", {{"targetNames", {"lift", "push"}}}},
                   {"primitives", {{{"attributes", {{"POSITION", 0}, {"JOINTS_0", 4}, {"WEIGHTS_0", 5}}},
                                    {"indices", 1},
                                    {"material", 0},
                                    {"targets", {{{"POSITION", 2}}, {{"POSITION", 3}}}}}}}}}},
      {"accessors", accessors},
      {"bufferViews", b.views},
      {"buffers", {{{"byteLength", b.bytes.size()},
                    {"uri", "data:application/octet-stream;base64," + base64(b.bytes)}}}},
  };
  const fs::path file = temp_path("skinned_quad.gltf");
  std::ofstream(file) << gltf.dump(1);
  return file;
}

TEST(Gltf, SparseAccessorsAndSkinFromAHandWrittenFile) {
  std::string error;
  auto c = load_gltf(write_skinned_quad(), &error);
  ASSERT_TRUE(c.has_value()) << error;
  ASSERT_EQ(c->positions.size(), 4u);
  EXPECT_EQ(c->indices, (std::vector<std::uint32_t>{0, 1, 2, 0, 2, 3}));
  ASSERT_EQ(c->expressions.size(), 2u);
  const auto& lift = c->expressions[static_cast<std::size_t>(c->find_expression("lift"))];
  EXPECT_EQ(lift.vertices, (std::vector<std::uint32_t>{2, 3}));
  EXPECT_NEAR(lift.deltas[0].y, 0.01f, 1e-7f);
  EXPECT_NEAR(lift.deltas[1].y, 0.02f, 1e-7f);
  const auto& push = c->expressions[static_cast<std::size_t>(c->find_expression("push"))];
  EXPECT_EQ(push.vertices, (std::vector<std::uint32_t>{1}));  // dense data kept sparse
  EXPECT_NEAR(push.deltas[0].x, 0.005f, 1e-7f);
  // Normals computed when the file has none.
  EXPECT_NEAR(std::fabs(c->normals[0].z), 1.0f, 1e-5f);
  ASSERT_EQ(c->materials.size(), 1u);
  EXPECT_EQ(c->materials[0].kind, MaterialKind::Skin);
  EXPECT_NEAR(c->materials[0].baseColour.r, 0.9f, 1e-6f);

  ASSERT_EQ(c->joints.size(), 2u);
  EXPECT_EQ(c->joints[0].name, "root");
  EXPECT_EQ(c->joints[0].parent, -1);
  EXPECT_EQ(c->joints[1].name, "upper");
  EXPECT_EQ(c->joints[1].parent, 0);
  EXPECT_NEAR(c->joints[1].restTranslation.y, 0.05f, 1e-6f);
  EXPECT_NEAR(c->joints[1].inverseBind[3].y, -0.05f, 1e-6f);
  ASSERT_EQ(c->jointIndices.size(), 4u);
  EXPECT_EQ(c->jointIndices[2].x, 1);
  EXPECT_EQ(c->jointWeights[2].x, 1.0f);

  // A joint term bends the upper bone: 90 degrees about +Z around (0, 0.05, 0).
  auto mapping = parse_au_mapping(
      R"({"format":"vagus-au-mapping","version":1,"actionUnits":[)"
      R"({"au":5,"both":[{"joint":"upper","axis":[0,0,1],"degrees":90}]},)"
      R"({"au":6,"both":[{"morph":"lift"}]}]})",
      &error);
  ASSERT_TRUE(mapping) << error;
  CharacterRig rig(*c, *mapping);
  EXPECT_TRUE(rig.rig().warnings().empty());
  const DeformedMesh rest = rig.update(FaceState{});
  for (std::size_t i = 0; i < 4; ++i) EXPECT_LT(glm::distance(rest.positions[i], c->positions[i]), 1e-6f);
  FaceState bend;
  bend.actionUnits.set(5, Side::Both, 1.0f);
  const DeformedMesh m = rig.update(bend);
  EXPECT_LT(glm::distance(m.positions[0], c->positions[0]), 1e-6f);
  EXPECT_LT(glm::distance(m.positions[1], c->positions[1]), 1e-6f);
  EXPECT_LT(glm::distance(m.positions[2], glm::vec3(-0.05f, 0.15f, 0.0f)), 1e-5f);
  EXPECT_LT(glm::distance(m.positions[3], glm::vec3(-0.05f, 0.05f, 0.0f)), 1e-5f);
  // Morphs apply before skinning (in bind space).
  FaceState both = bend;
  both.actionUnits.set(6, Side::Both, 1.0f);
  const DeformedMesh mb = rig.update(both);
  EXPECT_LT(glm::distance(mb.positions[2], glm::vec3(-0.06f, 0.15f, 0.0f)), 1e-5f);

  // And the skin survives our own export.
  const fs::path again = temp_path("skinned_quad_again.glb");
  ASSERT_TRUE(save_gltf(*c, again, &error)) << error;
  auto d = load_gltf(again, &error);
  ASSERT_TRUE(d) << error;
  ASSERT_EQ(d->joints.size(), 2u);
  EXPECT_EQ(d->joints[1].parent, 0);
  EXPECT_EQ(d->jointIndices, c->jointIndices);
  EXPECT_EQ(d->jointWeights, c->jointWeights);
  EXPECT_NEAR(d->joints[1].inverseBind[3].y, -0.05f, 1e-6f);
  EXPECT_EQ(d->expressions.size(), 2u);
}

TEST(Gltf, TexturesAreDecodedAndWritten) {
  Character c = test::builtin();
  Texture t;
  t.width = 3;
  t.height = 2;
  t.channels = 4;
  for (int i = 0; i < 6; ++i)
    t.pixels.insert(t.pixels.end(), {static_cast<std::uint8_t>(40 * i), 7, 200, 255});
  c.textures.push_back(t);
  c.materials[0].baseColourMap.texture = 0;
  std::string error;
  const fs::path file = temp_path("textured.glb");
  ASSERT_TRUE(save_gltf(c, file, &error)) << error;
  auto back = load_gltf(file, &error);
  ASSERT_TRUE(back) << error;
  ASSERT_EQ(back->textures.size(), 1u);
  EXPECT_EQ(back->textures[0].width, 3);
  EXPECT_EQ(back->textures[0].height, 2);
  EXPECT_EQ(back->textures[0].pixels, t.pixels);
  EXPECT_EQ(back->materials[0].baseColourMap.texture, 0);
}

TEST(Gltf, BadFilesAreErrorValues) {
  std::string error;
  EXPECT_FALSE(load_gltf("/nonexistent/face.gltf", &error));
  EXPECT_FALSE(error.empty());
  const fs::path bad = temp_path("bad.gltf");
  std::ofstream(bad) << "{\"asset\":{\"version\":\"2.0\"},\"meshes\":[";
  EXPECT_FALSE(load_gltf(bad, &error));
  const fs::path empty = temp_path("empty.gltf");
  std::ofstream(empty) << R"({"asset":{"version":"2.0"}})";
  EXPECT_FALSE(load_gltf(empty, &error));
  EXPECT_NE(error.find("no triangle mesh"), std::string::npos) << error;
}

}  // namespace
}  // namespace vagus
