// glTF import completeness, on files built in code: every Material field, KHR_texture_transform,
// texture formats that are not decoded (KTX2, WebP) and their fallbacks, absent images,
// required extensions, several skins, eight influences, normalised integer attributes, the
// avatar makers' material names, and the round trips of all of it through the cache and glTF.
#include <cmath>
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#define GLM_ENABLE_EXPERIMENTAL
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "temp_dir.h"
#include "vagus/character_io.h"
#include "vagus/image_io.h"
#include "vagus/rig.h"

namespace vagus {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path temp_path(const std::string& name) {
  const fs::path dir = test::unique_temp_dir("vagus-gltf-import-test");
  fs::create_directories(dir);
  return dir / name;
}

std::string base64(const std::vector<unsigned char>& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    for (int k = 3; k >= 0; --k) out += kAlphabet[(v >> (6 * k)) & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const unsigned v = (bytes[i] << 16) | (two ? bytes[i + 1] << 8 : 0);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += two ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

// A 1x1 PNG of one colour.
std::vector<unsigned char> png(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  std::string error;
  const std::vector<std::uint8_t> rgba = {r, g, b, 255};
  auto bytes = encode_png(rgba, 1, 1, &error);
  EXPECT_FALSE(bytes.empty()) << error;
  return bytes;
}
std::string png_uri(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  return "data:image/png;base64," + base64(png(r, g, b));
}
// The first bytes of a KTX2 and a WebP file: enough to be recognised, never decoded.
const std::vector<unsigned char> kKtx2 = {0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB, '\r', '\n', 0x1A, '\n', 0, 0, 0, 0};
const std::vector<unsigned char> kWebp = {'R', 'I', 'F', 'F', 8, 0, 0, 0, 'W', 'E', 'B', 'P', 'V', 'P', '8', ' '};

// A glTF document under construction: one buffer of accessors, written as a data: URI.
struct Doc {
  std::vector<unsigned char> bytes;
  json j = {{"asset", {{"version", "2.0"}}},
            {"scene", 0},
            {"scenes", {{{"nodes", json::array()}}}},
            {"nodes", json::array()},
            {"meshes", json::array()},
            {"accessors", json::array()},
            {"bufferViews", json::array()}};

  int view(const void* p, std::size_t n) {
    while (bytes.size() % 4) bytes.push_back(0);
    j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", bytes.size()}, {"byteLength", n}});
    const auto* b = static_cast<const unsigned char*>(p);
    bytes.insert(bytes.end(), b, b + n);
    return static_cast<int>(j["bufferViews"].size()) - 1;
  }
  int accessor(const void* p, std::size_t n, int componentType, std::size_t count, const char* type,
               bool normalised = false) {
    json a = {{"bufferView", view(p, n)},
              {"componentType", componentType},
              {"count", count},
              {"type", type}};
    if (normalised) a["normalized"] = true;
    j["accessors"].push_back(a);
    return static_cast<int>(j["accessors"].size()) - 1;
  }
  int floats(const std::vector<float>& v, const char* type, std::size_t components) {
    return accessor(v.data(), v.size() * 4, 5126, v.size() / components, type);
  }
  // A triangle at `at` (x, y) with POSITION, TEXCOORD_0 and TEXCOORD_1; returns the mesh index.
  int triangle(const std::string& meshName, int material, float x = 0.0f, float y = 0.0f,
               json extraAttributes = json::object()) {
    const int pos = floats({x, y, 0, x + 0.1f, y, 0, x, y + 0.1f, 0}, "VEC3", 3);
    const int uv0 = floats({0, 0, 1, 0, 0, 1}, "VEC2", 2);
    const int uv1 = floats({0.5f, 0.25f, 0.75f, 0.25f, 0.5f, 0.5f}, "VEC2", 2);
    json attributes = {{"POSITION", pos}, {"TEXCOORD_0", uv0}, {"TEXCOORD_1", uv1}};
    attributes.update(extraAttributes);
    json prim = {{"attributes", attributes}};
    if (material >= 0) prim["material"] = material;
    j["meshes"].push_back({{"name", meshName}, {"primitives", {prim}}});
    return static_cast<int>(j["meshes"].size()) - 1;
  }
  int node(json n) {
    j["nodes"].push_back(std::move(n));
    return static_cast<int>(j["nodes"].size()) - 1;
  }
  void root(int n) { j["scenes"][0]["nodes"].push_back(n); }
  std::string text() {
    json d = j;
    d["buffers"] = {{{"byteLength", bytes.size()},
                     {"uri", "data:application/octet-stream;base64," + base64(bytes)}}};
    return d.dump();
  }
  std::optional<Character> load(std::string& error) {
    const std::string t = text();
    return load_gltf_memory(reinterpret_cast<const unsigned char*>(t.data()), t.size(), &error);
  }
};

bool has_note(const Character& c, std::initializer_list<const char*> words) {
  for (const auto& note : c.importNotes) {
    bool all = true;
    for (const char* w : words) all = all && note.find(w) != std::string::npos;
    if (all) return true;
  }
  return false;
}

// Five textures (distinct colours) and one material using each in its own slot.
Doc five_textures() {
  Doc d;
  d.j["images"] = json::array();
  d.j["textures"] = json::array();
  for (int k = 0; k < 5; ++k) {
    d.j["images"].push_back({{"uri", png_uri(static_cast<std::uint8_t>(40 * k), 100, 200)}});
    d.j["textures"].push_back({{"source", k}, {"sampler", 0}});
  }
  d.j["samplers"] = {{{"magFilter", 9729}, {"minFilter", 9987}}};
  d.j["extensionsUsed"] = {"KHR_materials_emissive_strength", "KHR_texture_transform"};
  d.j["materials"] = {{
      {"name", "Wolf3D_Skin"},
      {"pbrMetallicRoughness",
       {{"baseColorFactor", {0.9, 0.6, 0.5, 0.75}},
        {"baseColorTexture", {{"index", 0}}},
        {"metallicFactor", 0.2},
        {"roughnessFactor", 0.8},
        {"metallicRoughnessTexture", {{"index", 4}}}}},
      {"normalTexture", {{"index", 1}, {"scale", 0.7}}},
      {"occlusionTexture", {{"index", 2}, {"strength", 0.6}, {"texCoord", 1}}},
      {"emissiveTexture", {{"index", 3}}},
      {"emissiveFactor", {0.5, 0.25, 1.0}},
      {"extensions", {{"KHR_materials_emissive_strength", {{"emissiveStrength", 4.0}}}}},
      {"alphaMode", "MASK"},
      {"alphaCutoff", 0.3},
      {"doubleSided", true},
  }};
  d.root(d.node({{"mesh", d.triangle("Wolf3D_Head", 0)}}));
  return d;
}

TEST(GltfImport, EveryMaterialFieldIsRead) {
  Doc d = five_textures();
  std::string error;
  const auto c = d.load(error);
  ASSERT_TRUE(c) << error;
  ASSERT_EQ(c->materials.size(), 1u);
  const Material& m = c->materials[0];
  EXPECT_EQ(m.kind, MaterialKind::Skin);
  EXPECT_NEAR(m.baseColour.r, 0.9f, 1e-6f);
  EXPECT_NEAR(m.baseColour.a, 0.75f, 1e-6f);
  EXPECT_NEAR(m.metallic, 0.2f, 1e-6f);
  EXPECT_NEAR(m.roughness, 0.8f, 1e-6f);
  EXPECT_NEAR(m.emissive.r, 2.0f, 1e-6f);  // times the emissive strength
  EXPECT_NEAR(m.emissive.g, 1.0f, 1e-6f);
  EXPECT_NEAR(m.emissive.b, 4.0f, 1e-6f);
  EXPECT_EQ(m.alphaMode, AlphaMode::Mask);
  EXPECT_NEAR(m.alphaCutoff, 0.3f, 1e-6f);
  EXPECT_TRUE(m.doubleSided);
  EXPECT_EQ(m.baseColourMap.texture, 0);
  EXPECT_EQ(m.normalMap.texture, 1);
  EXPECT_NEAR(m.normalScale, 0.7f, 1e-6f);
  EXPECT_EQ(m.occlusionMap.texture, 2);
  EXPECT_EQ(m.occlusionMap.texCoord, 1);
  EXPECT_NEAR(m.occlusionStrength, 0.6f, 1e-6f);
  EXPECT_EQ(m.emissiveMap.texture, 3);
  EXPECT_EQ(m.metallicRoughnessMap.texture, 4);
  EXPECT_EQ(m.baseColourMap.texCoord, 0);
  // Colour maps are sRGB, the others data.
  ASSERT_EQ(c->textures.size(), 5u);
  EXPECT_TRUE(c->textures[0].colour);
  EXPECT_FALSE(c->textures[1].colour);
  EXPECT_FALSE(c->textures[2].colour);
  EXPECT_TRUE(c->textures[3].colour);
  EXPECT_FALSE(c->textures[4].colour);
  EXPECT_EQ(c->textures[2].pixels[0], 80);  // the sampler's texture, decoded
  // The occlusion map reads TEXCOORD_1, so it was loaded.
  ASSERT_EQ(c->uvs1.size(), c->positions.size());
  EXPECT_EQ(c->uvs1[1], glm::vec2(0.75f, 0.25f));
  EXPECT_TRUE(c->importNotes.empty());

  // Defaults where the file says nothing, and no TEXCOORD_1 when no slot needs it.
  Doc plain;
  plain.j["materials"] = {{{"name", "plain"}}};
  plain.root(plain.node({{"mesh", plain.triangle("m", 0)}}));
  const auto p = plain.load(error);
  ASSERT_TRUE(p) << error;
  EXPECT_EQ(p->materials[0].alphaMode, AlphaMode::Opaque);
  EXPECT_FALSE(p->materials[0].doubleSided);
  EXPECT_EQ(p->materials[0].emissive, glm::vec3(0.0f));
  EXPECT_FLOAT_EQ(p->materials[0].metallic, 1.0f);  // glTF's default
  EXPECT_TRUE(p->uvs1.empty());
}

TEST(GltfImport, TextureTransformIsRead) {
  Doc d = five_textures();
  d.j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"] = {
      {"KHR_texture_transform", {{"offset", {0.25, 0.5}}, {"rotation", 1.5}, {"scale", {2.0, 3.0}}, {"texCoord", 1}}}};
  d.j["materials"][0]["normalTexture"]["extensions"] = {{"KHR_texture_transform", {{"scale", {0.5, 0.5}}}}};
  std::string error;
  const auto c = d.load(error);
  ASSERT_TRUE(c) << error;
  const Material& m = c->materials[0];
  EXPECT_EQ(m.baseColourMap.offset, glm::vec2(0.25f, 0.5f));
  EXPECT_FLOAT_EQ(m.baseColourMap.rotation, 1.5f);
  EXPECT_EQ(m.baseColourMap.scale, glm::vec2(2.0f, 3.0f));
  EXPECT_EQ(m.baseColourMap.texCoord, 1);  // the extension's texCoord overrides
  EXPECT_EQ(m.normalMap.scale, glm::vec2(0.5f));
  EXPECT_EQ(m.normalMap.offset, glm::vec2(0.0f));
  EXPECT_EQ(m.normalMap.rotation, 0.0f);
  EXPECT_EQ(m.emissiveMap.scale, glm::vec2(1.0f));
  // Non-numbers and a UV set past TEXCOORD_1 leave defaults and say so.
  d.j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["extensions"]["KHR_texture_transform"] = {
      {"offset", {"a", 1}}, {"texCoord", 3}};
  const auto e = d.load(error);
  ASSERT_TRUE(e) << error;
  EXPECT_EQ(e->materials[0].baseColourMap.offset, glm::vec2(0.0f));
  EXPECT_EQ(e->materials[0].baseColourMap.texCoord, 0);
  EXPECT_TRUE(has_note(*e, {"TEXCOORD_3"}));
}

TEST(GltfImport, Ktx2AndWebpUseTheirFallbackOrAreLeftOutWithAReason) {
  Doc d;
  d.j["extensionsUsed"] = {"KHR_texture_basisu", "EXT_texture_webp"};
  d.j["images"] = {{{"uri", png_uri(10, 20, 30)}},
                   {{"bufferView", d.view(kKtx2.data(), kKtx2.size())}, {"mimeType", "image/ktx2"}},
                   {{"bufferView", d.view(kWebp.data(), kWebp.size())}, {"mimeType", "image/webp"}},
                   {{"uri", "data:image/ktx2;base64," + base64(kKtx2)}}};
  d.j["textures"] = {
      // KTX2 with a PNG fallback: the PNG is used.
      {{"source", 0}, {"extensions", {{"KHR_texture_basisu", {{"source", 1}}}}}},
      // WebP only.
      {{"extensions", {{"EXT_texture_webp", {{"source", 2}}}}}},
      // A KTX2 image named as the source itself, in the buffer and as a data: URI.
      {{"source", 1}},
      {{"source", 3}},
  };
  d.j["materials"] = {{{"name", "Wolf3D_Body"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}},
                      {{"name", "Wolf3D_Outfit_Top"}, {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 1}}}}}},
                      {{"name", "Wolf3D_Hair"}, {"normalTexture", {{"index", 2}}}},
                      {{"name", "Wolf3D_Glasses"}, {"emissiveTexture", {{"index", 3}}}}};
  d.root(d.node({{"mesh", d.triangle("Wolf3D_Body", 0)}}));
  d.root(d.node({{"mesh", d.triangle("Wolf3D_Outfit_Top", 1, 1.0f)}}));
  d.root(d.node({{"mesh", d.triangle("Wolf3D_Hair", 2, 2.0f)}}));
  d.root(d.node({{"mesh", d.triangle("Wolf3D_Glasses", 3, 3.0f)}}));
  std::string error;
  const auto c = d.load(error);
  ASSERT_TRUE(c) << error;  // an unusable texture costs the texture, not the file
  EXPECT_EQ(c->materials[0].baseColourMap.texture, 0);
  ASSERT_EQ(c->textures[0].pixels.size(), 4u);
  EXPECT_EQ(c->textures[0].pixels[1], 20);
  EXPECT_FALSE(c->materials[1].baseColourMap.present());
  EXPECT_FALSE(c->materials[2].normalMap.present());
  EXPECT_TRUE(has_note(*c, {"Wolf3D_Outfit_Top", "base colour", "WebP", "EXT_texture_webp"}));
  EXPECT_TRUE(has_note(*c, {"Wolf3D_Hair", "normal", "KTX2"}));
  EXPECT_TRUE(has_note(*c, {"Wolf3D_Glasses", "emissive", "image/ktx2"}));
  EXPECT_EQ(c->importNotes.size(), 3u);
  // A file that requires the extension (no fallbacks anywhere) still loads, untextured.
  d.j["extensionsRequired"] = {"KHR_texture_basisu"};
  EXPECT_TRUE(d.load(error)) << error;
}

TEST(GltfImport, UnknownRequiredExtensionsAreRefusedByName) {
  Doc d;
  d.root(d.node({{"mesh", d.triangle("m", -1)}}));
  d.j["extensionsUsed"] = {"KHR_draco_mesh_compression", "VENDOR_something"};
  std::string error;
  EXPECT_TRUE(d.load(error)) << error;  // used, not required: ignored
  d.j["extensionsRequired"] = {"KHR_mesh_quantization", "KHR_draco_mesh_compression"};
  EXPECT_FALSE(d.load(error));
  EXPECT_NE(error.find("KHR_draco_mesh_compression"), std::string::npos) << error;
}

TEST(GltfImport, ExternalImagesAreReadAndAbsentOnesAreNoted) {
  Doc d;
  d.j["images"] = {{{"uri", "skin%20colour.png"}}, {{"uri", "missing.png"}}, {{"uri", "../outside.png"}}};
  d.j["textures"] = {{{"source", 0}}, {{"source", 1}}, {{"source", 2}}};
  d.j["materials"] = {{{"name", "skin"},
                       {"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}},
                       {"emissiveTexture", {{"index", 1}}},
                       {"normalTexture", {{"index", 2}}}}};
  d.root(d.node({{"mesh", d.triangle("m", 0)}}));
  const fs::path folder = temp_path("external");
  fs::create_directories(folder);
  const fs::path file = folder / "external.gltf";
  std::ofstream(file) << d.text();
  const auto bytes = png(7, 8, 9);
  std::ofstream(file.parent_path() / "skin colour.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  fs::remove(file.parent_path() / "missing.png");
  // A file that exists, but beside the glTF file's folder: never read.
  std::ofstream(file.parent_path().parent_path() / "outside.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  std::string error;
  const auto c = load_gltf(file, &error);
  ASSERT_TRUE(c) << error;
  ASSERT_EQ(c->materials[0].baseColourMap.texture, 0);
  EXPECT_EQ(c->textures[0].pixels, (std::vector<std::uint8_t>{7, 8, 9, 255}));
  EXPECT_FALSE(c->materials[0].emissiveMap.present());
  EXPECT_TRUE(has_note(*c, {"emissive", "missing.png"}));
  EXPECT_FALSE(c->materials[0].normalMap.present());
  EXPECT_TRUE(has_note(*c, {"normal", "../outside.png", "outside the glTF file's folder"}));
  // load_character passes the notes on to its log.
  std::string log;
  ASSERT_TRUE(load_character(file.string(), &log));
  EXPECT_NE(log.find("missing.png"), std::string::npos) << log;
  // From memory nothing is read from disk: both are notes.
  const auto m = d.load(error);
  ASSERT_TRUE(m) << error;
  EXPECT_FALSE(m->materials[0].baseColourMap.present());
  EXPECT_TRUE(has_note(*m, {"skin%20colour.png", "in memory"}));
}

// Joint world transforms of the posed skeleton, as the Deformer computes them.
glm::mat4 translate(float x, float y, float z) { return glm::translate(glm::mat4(1.0f), glm::vec3(x, y, z)); }

TEST(GltfImport, TwoSkinsShareOneJointList) {
  Doc d;
  // root (0) with children a (1, at y 0.1) and b (2, at x 0.2). Skin 0: root, a. Skin 1: b,
  // root, bound with every vertex 1 m further along -Z than skin 0 (its own bind space).
  const int root = d.node({{"name", "root"}, {"children", {1, 2}}});
  d.node({{"name", "a"}, {"translation", {0, 0.1, 0}}});
  d.node({{"name", "b"}, {"translation", {0.2, 0, 0}}});
  d.root(root);
  const std::vector<float> ibm0 = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1,
                                   1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.1f, 0, 1};
  // inverse(world_b) * T(0, 0, 1), inverse(world_root) * T(0, 0, 1)
  const std::vector<float> ibm1 = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -0.2f, 0, 1, 1,
                                   1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1};
  const int i0 = d.floats(ibm0, "MAT4", 16), i1 = d.floats(ibm1, "MAT4", 16);
  d.j["skins"] = {{{"joints", {0, 1}}, {"inverseBindMatrices", i0}}, {{"joints", {2, 0}}, {"inverseBindMatrices", i1}}};
  const std::uint8_t j0[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};  // skin 0's joint 1: a
  const std::uint8_t j1[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};  // skin 1's joint 0: b
  const std::vector<float> w = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  const int aj0 = d.accessor(j0, sizeof j0, 5121, 3, "VEC4"), aj1 = d.accessor(j1, sizeof j1, 5121, 3, "VEC4");
  const int aw = d.floats(w, "VEC4", 4);
  d.root(d.node({{"mesh", d.triangle("first", -1, 0.0f, 0.1f, {{"JOINTS_0", aj0}, {"WEIGHTS_0", aw}})}, {"skin", 0}}));
  d.root(d.node({{"mesh", d.triangle("second", -1, 0.2f, 0.0f, {{"JOINTS_0", aj1}, {"WEIGHTS_0", aw}})}, {"skin", 1}}));
  std::string error;
  const auto c = d.load(error);
  ASSERT_TRUE(c) << error;
  ASSERT_EQ(c->joints.size(), 3u);  // root once
  std::vector<std::string> names;
  for (const auto& j : c->joints) names.push_back(j.name);
  EXPECT_EQ(names, (std::vector<std::string>{"root", "a", "b"}));
  EXPECT_EQ(c->joints[1].parent, 0);
  EXPECT_EQ(c->joints[2].parent, 0);
  ASSERT_EQ(c->jointIndices.size(), 6u);
  EXPECT_EQ(c->jointIndices[0].x, 1);  // skin 0's joint 1 is a
  EXPECT_EQ(c->jointIndices[3].x, 2);  // skin 1's joint 0 is b
  EXPECT_TRUE(c->importNotes.empty());

  // glTF's skinning of each mesh with its own skin: world(joint) * inverseBind(skin, joint) * v.
  Deformer deformer(*c, DeformerOptions{false});
  RigPose pose;
  DeformedMesh rest;
  deformer.deform(pose, rest);
  EXPECT_LT(glm::distance(rest.positions[0], glm::vec3(0.0f, 0.1f, 0.0f)), 1e-5f);
  EXPECT_LT(glm::distance(rest.positions[3], glm::vec3(0.2f, 0.0f, 1.0f)), 1e-5f);  // skin 1's bind
  // b turned 90 degrees about +Z: the second mesh's vertex at (0.3, 0) goes to (0.2, 0.1, 1).
  const glm::quat turn = glm::angleAxis(glm::half_pi<float>(), glm::vec3(0, 0, 1));
  pose.jointRotations = {c->joints[0].restRotation, c->joints[1].restRotation, turn};
  DeformedMesh posed;
  deformer.deform(pose, posed);
  const glm::vec4 expected = translate(0.2f, 0, 0) * glm::mat4_cast(turn) *
                             glm::make_mat4(ibm1.data()) * glm::vec4(0.3f, 0.0f, 0.0f, 1.0f);
  EXPECT_LT(glm::distance(posed.positions[4], glm::vec3(expected)), 1e-5f);
  EXPECT_LT(glm::distance(posed.positions[4], glm::vec3(0.2f, 0.1f, 1.0f)), 1e-5f);
  EXPECT_LT(glm::distance(posed.positions[0], glm::vec3(0.0f, 0.1f, 0.0f)), 1e-5f);  // a did not move
}

// Eight joints under a root, at x = 0.1 * k; the triangle's first vertex bound to all eight
// equally (JOINTS_0: 1-4, JOINTS_1: 5-8), weights given as `weights` (8 per vertex).
// `plainAround`: an unskinned triangle (at x = 5) before the skeleton and another after.
Doc eight_influences(const std::vector<float>& weights, bool plainAround = false) {
  Doc d;
  if (plainAround) d.root(d.node({{"mesh", d.triangle("before", -1, 5.0f)}}));
  json children = json::array();
  const int root = d.node({{"name", "root"}});
  for (int k = 1; k <= 8; ++k) {
    children.push_back(d.node({{"name", "j" + std::to_string(k)}, {"translation", {0.1 * k, 0, 0}}}));
  }
  d.j["nodes"][static_cast<std::size_t>(root)]["children"] = children;
  d.root(root);
  std::vector<float> ibm;
  for (int k = 0; k <= 8; ++k) {
    const glm::mat4 m = translate(-0.1f * static_cast<float>(k), 0, 0);
    ibm.insert(ibm.end(), &m[0][0], &m[0][0] + 16);
  }
  json skinJoints = json::array({root});
  skinJoints.insert(skinJoints.end(), children.begin(), children.end());
  d.j["skins"] = {{{"joints", skinJoints}, {"inverseBindMatrices", d.floats(ibm, "MAT4", 16)}}};
  const std::uint16_t j0[12] = {1, 2, 3, 4, 1, 2, 3, 4, 1, 2, 3, 4};
  const std::uint16_t j1[12] = {5, 6, 7, 8, 5, 6, 7, 8, 5, 6, 7, 8};
  std::vector<float> w0, w1;
  for (std::size_t v = 0; v < 3; ++v)
    for (std::size_t k = 0; k < 8; ++k) (k < 4 ? w0 : w1).push_back(weights[v * 8 + k]);
  const int aj0 = d.accessor(j0, sizeof j0, 5123, 3, "VEC4"), aj1 = d.accessor(j1, sizeof j1, 5123, 3, "VEC4");
  const int aw0 = d.floats(w0, "VEC4", 4), aw1 = d.floats(w1, "VEC4", 4);
  d.root(d.node({{"mesh", d.triangle("body", -1, 0.0f, 0.0f,
                                     {{"JOINTS_0", aj0}, {"WEIGHTS_0", aw0}, {"JOINTS_1", aj1}, {"WEIGHTS_1", aw1}})},
                 {"skin", 0}}));
  if (plainAround) d.root(d.node({{"mesh", d.triangle("after", -1, 6.0f)}}));
  return d;
}

TEST(GltfImport, EightInfluencesDeformAVertex) {
  std::vector<float> weights(24, 0.125f);
  Doc d = eight_influences(weights);
  std::string error;
  const auto c = d.load(error);
  ASSERT_TRUE(c) << error;
  ASSERT_EQ(c->joints.size(), 9u);
  ASSERT_EQ(c->jointIndices1.size(), 3u);
  ASSERT_EQ(c->jointWeights1.size(), 3u);
  EXPECT_EQ(c->joints[c->jointIndices1[0].w].name, "j8");
  EXPECT_FLOAT_EQ(c->jointWeights1[0].w, 0.125f);
  // j8 (at x = 0.8) turned 90 degrees about +Z: it alone carries vertex 0 (at the origin) to
  // (0.8, -0.8); with an eighth of the weight the vertex goes an eighth of the way.
  Deformer deformer(*c, DeformerOptions{false});
  RigPose pose;
  for (const auto& j : c->joints) pose.jointRotations.push_back(j.restRotation);
  pose.jointRotations[static_cast<std::size_t>(c->jointIndices1[0].w)] =
      glm::angleAxis(glm::half_pi<float>(), glm::vec3(0, 0, 1));
  DeformedMesh m;
  deformer.deform(pose, m);
  EXPECT_LT(glm::distance(m.positions[0], glm::vec3(0.1f, -0.1f, 0.0f)), 1e-5f) << m.positions[0].x;
  // Turning j1 (one of the first four) moves it by its eighth too: all eight are used.
  pose.jointRotations[static_cast<std::size_t>(c->jointIndices[0].x)] =
      glm::angleAxis(glm::half_pi<float>(), glm::vec3(0, 0, 1));
  deformer.deform(pose, m);
  EXPECT_LT(glm::distance(m.positions[0], glm::vec3(0.1f + 0.0125f, -0.1f - 0.0125f, 0.0f)), 1e-5f);
}

TEST(GltfImport, UnskinnedMeshesBesideEightInfluencesKeepTheirPlace) {
  std::string error;
  const auto c = eight_influences(std::vector<float>(24, 0.125f), true).load(error);
  ASSERT_TRUE(c) << error;
  ASSERT_EQ(c->positions.size(), 9u);
  ASSERT_EQ(c->jointIndices.size(), 9u);
  ASSERT_EQ(c->jointWeights1.size(), 9u);
  EXPECT_EQ(c->jointWeights[0], glm::vec4(0.0f));   // "before"
  EXPECT_EQ(c->jointWeights1[3], glm::vec4(0.125f));  // the skinned triangle
  EXPECT_EQ(c->jointWeights1[8], glm::vec4(0.0f));  // "after"
  Deformer deformer(*c, DeformerOptions{false});
  RigPose pose;
  for (const auto& j : c->joints) pose.jointRotations.push_back(j.restRotation);
  pose.jointRotations[8] = glm::angleAxis(glm::half_pi<float>(), glm::vec3(0, 0, 1));
  DeformedMesh m;
  deformer.deform(pose, m);
  EXPECT_EQ(m.positions[0], c->positions[0]);  // unskinned: where the file put it
  EXPECT_EQ(m.positions[8], c->positions[8]);
  EXPECT_LT(glm::distance(m.positions[3], glm::vec3(0.1f, -0.1f, 0.0f)), 1e-5f);
}

TEST(GltfImport, SkinsThatBindSharedJointsApartAreNoted) {
  Doc d;
  const int root = d.node({{"name", "root"}, {"children", {1}}});
  d.node({{"name", "a"}, {"translation", {0, 0.1, 0}}});
  d.root(root);
  const std::vector<float> ibm0 = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1,
                                   1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -0.1f, 0, 1};
  // Skin 1 moves root by +Z and a by +X: no one matrix takes it into skin 0's bind.
  const std::vector<float> ibm1 = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 1, 1,
                                   1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, -0.1f, 0, 1};
  d.j["skins"] = {{{"joints", {0, 1}}, {"inverseBindMatrices", d.floats(ibm0, "MAT4", 16)}},
                  {{"joints", {0, 1}}, {"inverseBindMatrices", d.floats(ibm1, "MAT4", 16)}}};
  const std::uint8_t j[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
  const int aj = d.accessor(j, sizeof j, 5121, 3, "VEC4");
  const int aw = d.floats({1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0}, "VEC4", 4);
  d.root(d.node({{"mesh", d.triangle("first", -1, 0.0f, 0.1f, {{"JOINTS_0", aj}, {"WEIGHTS_0", aw}})}, {"skin", 0}}));
  d.root(d.node({{"mesh", d.triangle("second", -1, 0.0f, 0.1f, {{"JOINTS_0", aj}, {"WEIGHTS_0", aw}})}, {"skin", 1}}));
  std::string error;
  const auto c = d.load(error);
  ASSERT_TRUE(c) << error;
  EXPECT_EQ(c->joints.size(), 2u);
  EXPECT_TRUE(has_note(*c, {"skin 1", "another pose"}));
  EXPECT_EQ(c->positions[3], c->positions[0]);  // left in the first skin's bind
}

TEST(GltfImport, WeightsThatDoNotSumToOneAreRenormalised) {
  // Vertex 0: 0.5 on j1 and 0.25 on j8; the rest: 0.2 on j1 only.
  std::vector<float> weights(24, 0.0f);
  weights[0] = 0.5f;
  weights[7] = 0.25f;
  weights[8] = 0.2f;
  weights[16] = 0.2f;
  std::string error;
  const auto c = eight_influences(weights).load(error);
  ASSERT_TRUE(c) << error;
  EXPECT_NEAR(c->jointWeights[0].x, 2.0f / 3.0f, 1e-6f);
  EXPECT_NEAR(c->jointWeights1[0].w, 1.0f / 3.0f, 1e-6f);
  EXPECT_NEAR(c->jointWeights[1].x, 1.0f, 1e-6f);
  // The Deformer divides by the sum too: a hand-made character keeps its size.
  Character h = *c;
  h.jointWeights[0].x = 1.0f;
  h.jointWeights1[0].w = 0.5f;  // 2 : 1 again, summing to 1.5
  Deformer deformer(h, DeformerOptions{false});
  RigPose pose;
  for (const auto& j : h.joints) pose.jointRotations.push_back(j.restRotation);
  pose.jointRotations[8] = glm::angleAxis(glm::half_pi<float>(), glm::vec3(0, 0, 1));
  DeformedMesh m;
  deformer.deform(pose, m);
  EXPECT_LT(glm::distance(m.positions[0], glm::vec3(0.8f, -0.8f, 0.0f) / 3.0f), 1e-5f);
}

TEST(GltfImport, NormalisedAndQuantisedAttributes) {
  Doc d;
  d.j["extensionsUsed"] = {"KHR_mesh_quantization"};
  d.j["extensionsRequired"] = {"KHR_mesh_quantization"};
  const int root = d.node({{"name", "root"}, {"children", {1}}});
  d.node({{"name", "tip"}, {"translation", {0, 1, 0}}});
  d.root(root);
  d.j["skins"] = {{{"joints", {0, 1}}}};
  // Positions as SHORT integers (KHR_mesh_quantization), 8 bytes apart; normals as normalised
  // BYTE, TEXCOORD_0 as normalised UNSIGNED_SHORT, weights as normalised UNSIGNED_BYTE/SHORT.
  const std::int16_t pos[12] = {0, 0, 0, 0, 2, 0, 0, 0, 0, 3, 0, 0};  // (0,0,0) (2,0,0) (0,3,0), padded
  const std::int8_t nrm[12] = {0, 0, 127, 0, 0, 0, 127, 0, 0, 0, -128, 0};
  const std::uint16_t uv[6] = {0, 65535, 65535, 0, 32768, 32768};
  const std::uint8_t joints[12] = {0, 1, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0};
  const std::uint8_t w8[12] = {128, 127, 0, 0, 255, 0, 0, 0, 100, 50, 0, 0};
  const std::uint16_t w16[12] = {32768, 32767, 0, 0, 65535, 0, 0, 0, 20000, 10000, 0, 0};
  const int aPos = d.accessor(pos, sizeof pos, 5122, 3, "VEC3");
  d.j["bufferViews"][static_cast<std::size_t>(aPos)]["byteStride"] = 8;
  const int aNrm = d.accessor(nrm, sizeof nrm, 5120, 3, "VEC3", true);
  d.j["bufferViews"][static_cast<std::size_t>(aNrm)]["byteStride"] = 4;
  const int aUv = d.accessor(uv, sizeof uv, 5123, 3, "VEC2", true);
  const int aJ = d.accessor(joints, sizeof joints, 5121, 3, "VEC4");
  const int aW8 = d.accessor(w8, sizeof w8, 5121, 3, "VEC4", true);
  const int aW16 = d.accessor(w16, sizeof w16, 5123, 3, "VEC4", true);
  d.j["meshes"] = {{{"name", "q"},
                    {"primitives", {{{"attributes", {{"POSITION", aPos}, {"NORMAL", aNrm}, {"TEXCOORD_0", aUv},
                                                     {"JOINTS_0", aJ}, {"WEIGHTS_0", aW8}}}}}}}};
  d.root(d.node({{"mesh", 0}, {"skin", 0}}));
  std::string error;
  auto c = d.load(error);
  ASSERT_TRUE(c) << error;
  EXPECT_EQ(c->positions[1], glm::vec3(2, 0, 0));
  EXPECT_EQ(c->positions[2], glm::vec3(0, 3, 0));
  EXPECT_NEAR(c->normals[0].z, 1.0f, 1e-6f);
  EXPECT_NEAR(c->normals[2].z, -1.0f, 1e-6f);  // -128 clamps to -1
  EXPECT_NEAR(c->uvs[0].y, 1.0f, 1e-6f);
  EXPECT_NEAR(c->uvs[2].x, 32768.0f / 65535.0f, 1e-6f);
  // 128/255 + 127/255 = 1: kept; 100/255 + 50/255: renormalised to 2/3 and 1/3.
  EXPECT_NEAR(c->jointWeights[0].x, 128.0f / 255.0f, 1e-6f);
  EXPECT_NEAR(c->jointWeights[0].y, 127.0f / 255.0f, 1e-6f);
  EXPECT_NEAR(c->jointWeights[1].x, 1.0f, 1e-6f);
  EXPECT_NEAR(c->jointWeights[2].x, 2.0f / 3.0f, 1e-6f);
  EXPECT_NEAR(c->jointWeights[2].y, 1.0f / 3.0f, 1e-6f);
  EXPECT_EQ(c->jointIndices[2].x, 1);
  EXPECT_TRUE(c->jointIndices1.empty());  // four influences: nothing more allocated
  d.j["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"] = aW16;
  c = d.load(error);
  ASSERT_TRUE(c) << error;
  EXPECT_NEAR(c->jointWeights[0].x, 32768.0f / 65535.0f, 1e-6f);
  EXPECT_NEAR(c->jointWeights[2].x, 2.0f / 3.0f, 1e-6f);
  // An accessor that overruns its view is still refused before anything is allocated; for
  // influences it costs them, with a note.
  d.j["accessors"][static_cast<std::size_t>(aW16)]["count"] = 1u << 20;
  c = d.load(error);
  ASSERT_TRUE(c) << error;
  EXPECT_TRUE(has_note(*c, {"WEIGHTS_0", "overrun"}));
  EXPECT_EQ(c->jointWeights[0], glm::vec4(0.0f));
}

TEST(GltfImport, KindsFromTheAvatarMakersNames) {
  struct Case {
    const char* material;
    const char* mesh;
    MaterialKind kind;
  };
  const Case cases[] = {
      // Ready Player Me
      {"Wolf3D_Skin", "Wolf3D_Head", MaterialKind::Skin},
      {"Wolf3D_Body", "Wolf3D_Body", MaterialKind::Skin},
      {"Wolf3D_Eye", "EyeLeft", MaterialKind::Eyeball},
      {"Wolf3D_Teeth", "Wolf3D_Teeth", MaterialKind::Teeth},
      {"Wolf3D_Hair", "Wolf3D_Hair", MaterialKind::Hair},
      {"Wolf3D_Beard", "Wolf3D_Beard", MaterialKind::Hair},
      {"Wolf3D_Outfit_Top", "Wolf3D_Outfit_Top", MaterialKind::Generic},
      {"Wolf3D_Glasses", "Wolf3D_Glasses", MaterialKind::Generic},
      // VRoid / VRM
      {"N00_000_00_FaceMouth_00_FACE (Instance)", "Face", MaterialKind::MouthSocket},
      {"N00_000_00_EyeIris_00_EYE (Instance)", "Face", MaterialKind::Eyeball},
      {"N00_000_00_EyeHighlight_00_EYE (Instance)", "Face", MaterialKind::EyeBlend},
      {"N00_000_00_EyeWhite_00_EYE (Instance)", "Face", MaterialKind::Eyeball},
      {"N00_000_00_Face_00_SKIN (Instance)", "Face", MaterialKind::Skin},
      {"N00_000_00_Body_00_SKIN (Instance)", "Body", MaterialKind::Skin},
      {"N00_000_Hair_00_HAIR (Instance)", "Hair001", MaterialKind::Hair},
      {"N00_000_00_HairBack_00_HAIR (Instance)", "Body", MaterialKind::Hair},
      {"N00_000_00_FaceBrow_00_FACE (Instance)", "Face", MaterialKind::Hair},
      {"N00_000_00_FaceEyelash_00_FACE (Instance)", "Face", MaterialKind::Eyelashes},
      {"N00_001_01_Tops_01_CLOTH (Instance)", "Body", MaterialKind::Generic},  // not the mesh's Skin
      // MPFB / MakeHuman
      {"Eyebrow001", "Eyebrow001", MaterialKind::Hair},
      {"Eyelashes02", "Eyelashes02", MaterialKind::Eyelashes},
      {"brown", "HighPolyEyes", MaterialKind::Eyeball},
      {"Teeth_base", "Teeth_base", MaterialKind::Teeth},
      {"Tongue01", "Tongue01", MaterialKind::GumsTongue},
      // Avaturn
      {"avaturn_body_material", "avaturn_body", MaterialKind::Skin},
      {"avaturn_hair_0_material", "avaturn_hair_0", MaterialKind::Hair},
      {"avaturn_look_0_material", "avaturn_look_0", MaterialKind::Generic},
      // The mesh's name where the material's says nothing.
      {"Material.001", "Hair", MaterialKind::Hair},
      {"Material.002", "Teeth", MaterialKind::Teeth},
      {"Material.003", "Box", MaterialKind::Generic},
      // The older guesses still hold.
      {"Sclera", "", MaterialKind::Sclera},
      {"Iris", "", MaterialKind::Iris},
      {"lacrimal fluid", "", MaterialKind::LacrimalFluid},
      {"EyeOcclusion", "", MaterialKind::EyeOcclusion},
      {"eyeblend", "", MaterialKind::EyeBlend},
      {"Gums", "", MaterialKind::GumsTongue},
      {"Mouth socket", "", MaterialKind::MouthSocket},
      {"Head skin", "", MaterialKind::Skin},
  };
  for (const Case& k : cases)
    EXPECT_EQ(guess_material_kind(k.material, k.mesh), k.kind) << k.material << " on " << k.mesh;
  EXPECT_EQ(guess_material_kind("Material", "Mesh", "Hair_node"), MaterialKind::Hair);  // the node's name

  // Through a file: the mesh name reaches the guess.
  Doc d;
  d.j["materials"] = {{{"name", "Material.001"}}, {{"name", "Wolf3D_Eye"}}};
  d.root(d.node({{"name", "n0"}, {"mesh", d.triangle("Hair", 0)}}));
  d.root(d.node({{"name", "n1"}, {"mesh", d.triangle("EyeLeft", 1, 1.0f)}}));
  std::string error;
  const auto c = d.load(error);
  ASSERT_TRUE(c) << error;
  EXPECT_EQ(c->materials[0].kind, MaterialKind::Hair);
  EXPECT_EQ(c->materials[1].kind, MaterialKind::Eyeball);
}

TEST(GltfImport, AFileWithoutAFaceLoadsAndAnimates) {
  Doc d;
  d.j["materials"] = {{{"name", "Wolf3D_Body"}}};
  d.root(d.node({{"mesh", d.triangle("Wolf3D_Body", 0)}}));
  std::string error;
  const auto c = d.load(error);
  ASSERT_TRUE(c) << error;
  EXPECT_TRUE(c->expressions.empty());
  auto rig = CharacterRig::create(*c, &error);
  ASSERT_TRUE(rig) << error;
  FaceState state;
  state.actionUnits.set(12, Side::Both, 1.0f);
  state.actionUnits.set(26, Side::Both, 1.0f);
  const DeformedMesh& m = rig->update(state);
  ASSERT_EQ(m.positions.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_TRUE(std::isfinite(m.positions[i].x));
}

// A character with every new field set to something other than its default.
Character rich_character() {
  std::vector<float> weights(24, 0.0f);
  for (std::size_t k = 0; k < 8; ++k) weights[k] = 0.125f;
  weights[8] = weights[16] = 1.0f;
  Doc d = eight_influences(weights);
  std::string error;
  auto c = d.load(error);
  EXPECT_TRUE(c) << error;
  Character ch = *c;
  Texture colour, data;
  colour.width = data.width = colour.height = data.height = 1;
  colour.pixels = {200, 100, 50, 255};
  data.pixels = {128, 128, 255, 255};
  data.colour = false;
  ch.textures = {colour, data};
  Material m;
  m.name = "Wolf3D_Hair";
  m.kind = MaterialKind::Hair;
  m.baseColour = glm::vec4(0.5f, 0.25f, 0.125f, 0.5f);
  m.roughness = 0.25f;
  m.metallic = 0.75f;
  m.emissive = glm::vec3(3.0f, 1.5f, 0.0f);
  m.alphaMode = AlphaMode::Mask;
  m.alphaCutoff = 0.375f;
  m.doubleSided = true;
  m.baseColourMap = {0, 0, glm::vec2(0.25f, 0.5f), glm::vec2(2.0f, 4.0f), 0.5f};
  m.normalMap = {1, 1, glm::vec2(0.0f), glm::vec2(1.0f), 0.0f};
  m.normalScale = 0.5f;
  m.occlusionMap = {1, 0, glm::vec2(0.0f), glm::vec2(0.5f), 0.0f};
  m.occlusionStrength = 0.25f;
  m.emissiveMap = {0, 1, glm::vec2(0.125f, 0.0f), glm::vec2(1.0f), -0.25f};
  m.metallicRoughnessMap = {1, 0, glm::vec2(0.0f), glm::vec2(1.0f), 0.0f};
  ch.materials = {m};
  for (auto& s : ch.submeshes) s.material = 0;
  ch.uvs1 = {glm::vec2(0.5f, 0.25f), glm::vec2(0.75f, 0.25f), glm::vec2(0.5f, 0.5f)};
  ch.importNotes = {"a note"};
  return ch;
}

void expect_same_material(const Material& a, const Material& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.baseColour, b.baseColour);
  EXPECT_EQ(a.roughness, b.roughness);
  EXPECT_EQ(a.metallic, b.metallic);
  EXPECT_LT(glm::distance(a.emissive, b.emissive), 1e-6f);
  EXPECT_EQ(a.alphaMode, b.alphaMode);
  EXPECT_EQ(a.alphaCutoff, b.alphaCutoff);
  EXPECT_EQ(a.doubleSided, b.doubleSided);
  EXPECT_EQ(a.normalScale, b.normalScale);
  EXPECT_EQ(a.occlusionStrength, b.occlusionStrength);
  const TextureSlot* sa[] = {&a.baseColourMap, &a.normalMap, &a.occlusionMap, &a.emissiveMap, &a.metallicRoughnessMap};
  const TextureSlot* sb[] = {&b.baseColourMap, &b.normalMap, &b.occlusionMap, &b.emissiveMap, &b.metallicRoughnessMap};
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(sa[k]->texture, sb[k]->texture) << k;
    EXPECT_EQ(sa[k]->texCoord, sb[k]->texCoord) << k;
    EXPECT_EQ(sa[k]->offset, sb[k]->offset) << k;
    EXPECT_EQ(sa[k]->scale, sb[k]->scale) << k;
    EXPECT_EQ(sa[k]->rotation, sb[k]->rotation) << k;
  }
}

TEST(GltfImport, NewFieldsSurviveTheCache) {
  const Character c = rich_character();
  const fs::path file = temp_path("rich.vgc");
  std::string error;
  ASSERT_TRUE(save_character_cache(c, file, 7, &error)) << error;
  const auto back = load_character_cache(file, 7, &error);
  ASSERT_TRUE(back) << error;
  ASSERT_EQ(back->materials.size(), 1u);
  expect_same_material(back->materials[0], c.materials[0]);
  EXPECT_EQ(back->uvs1, c.uvs1);
  EXPECT_EQ(back->jointIndices1, c.jointIndices1);
  EXPECT_EQ(back->jointWeights1, c.jointWeights1);
  EXPECT_EQ(back->importNotes, c.importNotes);
  ASSERT_EQ(back->textures.size(), 2u);
  EXPECT_TRUE(back->textures[0].colour);
  EXPECT_FALSE(back->textures[1].colour);

  // Every slot is validated: a texture index past the list (or a UV set the character lacks)
  // is a malformed cache, never an index the renderer follows.
  for (int k = 0; k < 5; ++k) {
    Character bad = c;
    Material& m = bad.materials[0];
    TextureSlot* slots[] = {&m.baseColourMap, &m.normalMap, &m.occlusionMap, &m.emissiveMap, &m.metallicRoughnessMap};
    slots[k]->texture = 2;
    ASSERT_TRUE(save_character_cache(bad, file, 7, &error)) << error;
    EXPECT_FALSE(load_character_cache(file, 7, &error)) << "slot " << k;
    EXPECT_NE(error.find("malformed payload"), std::string::npos) << error;
  }
  Character noUv1 = c;
  noUv1.uvs1.clear();
  ASSERT_TRUE(save_character_cache(noUv1, file, 7, &error)) << error;
  EXPECT_FALSE(load_character_cache(file, 7, &error));
  Character badJoint = c;
  badJoint.jointIndices1[1].z = 99;
  ASSERT_TRUE(save_character_cache(badJoint, file, 7, &error)) << error;
  EXPECT_FALSE(load_character_cache(file, 7, &error));
}

TEST(GltfImport, NewFieldsSurviveTheGltfWriter) {
  const Character c = rich_character();
  const fs::path file = temp_path("rich.glb");
  std::string error;
  ASSERT_TRUE(save_gltf(c, file, &error)) << error;
  const auto back = load_gltf(file, &error);
  ASSERT_TRUE(back) << error;
  ASSERT_EQ(back->materials.size(), 1u);
  expect_same_material(back->materials[0], c.materials[0]);
  EXPECT_EQ(back->uvs1, c.uvs1);
  EXPECT_EQ(back->jointIndices, c.jointIndices);
  EXPECT_EQ(back->jointWeights, c.jointWeights);
  EXPECT_EQ(back->jointIndices1, c.jointIndices1);
  EXPECT_EQ(back->jointWeights1, c.jointWeights1);
  ASSERT_EQ(back->textures.size(), 2u);
  EXPECT_TRUE(back->textures[0].colour);
  EXPECT_FALSE(back->textures[1].colour);  // used only by data slots
  EXPECT_TRUE(back->importNotes.empty());
}

}  // namespace
}  // namespace vagus
