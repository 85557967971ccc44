// Hostile glTF files, built in code: every accessor, buffer view, image and count is checked
// against its buffer and the named limits of character_io.h before anything is allocated, and
// each refusal says which rule it broke.
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "temp_dir.h"
#include "vagus/character_io.h"
#include "vagus/image_io.h"

namespace vagus {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string base64(const std::string& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const auto v = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                   static_cast<unsigned char>(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += kAlphabet[(v >> (6 * k)) & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const auto v = (static_cast<unsigned char>(bytes[i]) << 16) |
                   (two ? static_cast<unsigned char>(bytes[i + 1]) << 8 : 0);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += two ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

template <class T> void append(std::string& buf, const T& v) {
  buf.append(reinterpret_cast<const char*>(&v), sizeof v);
}

// A valid triangle: POSITION (view 0), u16 indices (view 1), one sparse morph target whose
// index (view 2) and value (view 3) move vertex 1. `extra` is appended to the buffer.
json triangle(const std::string& extra = "") {
  std::string buf;
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) append(buf, f);
  for (std::uint16_t i : {0, 1, 2, 0}) append(buf, i);  // 3 indices + padding
  append(buf, std::uint32_t{1});
  for (float f : {0.f, 0.1f, 0.f}) append(buf, f);
  const std::size_t extraOffset = buf.size();
  buf += extra;
  json j = {{"asset", {{"version", "2.0"}}},
            {"scene", 0},
            {"scenes", {{{"nodes", {0}}}}},
            {"nodes", {{{"mesh", 0}}}},
            {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}, {"targets", {{{"POSITION", 2}}}}}}},
                         {"extras", {{"targetNames", {"jawOpen"}}}}}}},
            {"accessors",
             {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
              {{"bufferView", 1}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}},
              {{"componentType", 5126},
               {"count", 3},
               {"type", "VEC3"},
               {"sparse",
                {{"count", 1},
                 {"indices", {{"bufferView", 2}, {"componentType", 5125}}},
                 {"values", {{"bufferView", 3}}}}}}}},
            {"bufferViews",
             {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
              {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 6}},
              {{"buffer", 0}, {"byteOffset", 44}, {"byteLength", 4}},
              {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 12}}}},
            {"buffers", {{{"byteLength", buf.size()},
                          {"uri", "data:application/octet-stream;base64," + base64(buf)}}}}};
  if (!extra.empty())
    j["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", extraOffset}, {"byteLength", extra.size()}});
  return j;
}

std::optional<Character> load(const json& j, std::string& error) {
  const std::string text = j.dump();
  return load_gltf_memory(reinterpret_cast<const unsigned char*>(text.data()), text.size(), &error);
}

// The file is refused and the message holds `why`.
void expect_refused(const json& j, const std::string& why) {
  std::string error;
  const auto c = load(j, error);
  EXPECT_FALSE(c.has_value());
  EXPECT_NE(error.find(why), std::string::npos) << error;
}

// A PNG header (signature, IHDR) claiming width x height, with a one-byte image body.
std::string png_header(std::uint32_t width, std::uint32_t height) {
  auto be32 = [](std::uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                       static_cast<char>(v)};
  };
  std::string ihdr = "IHDR" + be32(width) + be32(height) + std::string("\x08\x06\x00\x00\x00", 5);
  return std::string("\x89PNG\r\n\x1a\n", 8) + be32(13) + ihdr + be32(0) + be32(1) + "IDAT" + "x" + be32(0);
}

TEST(GltfHostile, TheValidTriangleLoads) {
  std::string error;
  const auto c = load(triangle(), error);
  ASSERT_TRUE(c.has_value()) << error;
  EXPECT_EQ(c->positions.size(), 3u);
  EXPECT_EQ(c->indices.size(), 3u);
  ASSERT_EQ(c->expressions.size(), 1u);
  EXPECT_EQ(c->expressions[0].vertices, std::vector<std::uint32_t>{1});
}

// The attack of the issue: a 1 KB file whose accessor count is 2^40 was allocated first.
TEST(GltfHostile, AccessorCountOf2To40IsRefusedBeforeAllocating) {
  json j = triangle();
  j["accessors"][0]["count"] = 1ull << 40;  // POSITION: the vertex total is checked first
  expect_refused(j, "kMaxGltfVertices");
  j["accessors"][0].erase("bufferView");  // zeros, no data at all: only the limit stops it
  expect_refused(j, "kMaxGltfVertices");
  EXPECT_LT(j.dump().size(), 1024u);
  // Any other accessor: its own limit, then its buffer view.
  j = triangle();
  j["accessors"][1]["count"] = 1ull << 40;
  expect_refused(j, "kMaxGltfAccessorElements");
  j["accessors"][1]["count"] = 1ull << 20;
  expect_refused(j, "overrun buffer view");
}

TEST(GltfHostile, OffsetsThatWouldOverflowAreRefused) {
  json j = triangle();
  j["accessors"][0]["byteOffset"] = 1ull << 62;
  expect_refused(j, "overrun buffer view");
  j = triangle();
  j["bufferViews"][0]["byteOffset"] = (1ull << 62);
  expect_refused(j, "lies outside its buffer");
  j = triangle();
  j["bufferViews"][0]["byteLength"] = 1000;  // longer than the buffer
  expect_refused(j, "lies outside its buffer");
  j = triangle();
  j["accessors"][0]["byteOffset"] = 4;  // 3 VEC3 from 4 need 40 bytes of a 36-byte view
  expect_refused(j, "overrun buffer view");
}

TEST(GltfHostile, StridesOutsideTheSpecAreRefused) {
  json j = triangle();
  j["bufferViews"][0]["byteStride"] = 4;  // shorter than a VEC3 of floats
  expect_refused(j, "byteStride");
  j["bufferViews"][0]["byteStride"] = 256;  // glTF allows at most 252
  expect_refused(j, "byteStride");
}

TEST(GltfHostile, SparseAccessorsAreCheckedToo) {
  json j = triangle();
  j["accessors"][2]["sparse"]["count"] = 4;  // more substitutions than elements
  expect_refused(j, "sparse count");
  j = triangle();
  j["accessors"][2]["sparse"]["count"] = 1ull << 31;
  expect_refused(j, "");
  j = triangle();
  j["accessors"][2]["count"] = 1ull << 40;
  j["accessors"][2]["sparse"]["count"] = 1;
  expect_refused(j, "morph target size differs");  // checked against POSITION before reading
  j = triangle();
  j["accessors"][2]["sparse"]["values"]["byteOffset"] = 8;  // 12 bytes from 8 in a 12-byte view
  expect_refused(j, "sparse data");
  j = triangle();
  j["accessors"][2]["sparse"]["indices"]["componentType"] = 5126;  // float indices
  expect_refused(j, "bad sparse index type");
}

TEST(GltfHostile, SparseIndicesOutOfRangeAreRefused) {
  // Moves vertex 7 of 3.
  std::string buf;
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) append(buf, f);
  for (std::uint16_t i : {0, 1, 2, 0}) append(buf, i);
  append(buf, std::uint32_t{7});
  for (float f : {0.f, 0.1f, 0.f}) append(buf, f);
  json j = triangle();
  j["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(buf);
  expect_refused(j, "sparse index 7 out of range");
}

TEST(GltfHostile, IndicesMustNameVerticesAndBeUnsigned) {
  json j = triangle();
  j["accessors"][1]["count"] = 3;
  j["bufferViews"][1]["byteLength"] = 8;
  j["accessors"][1]["byteOffset"] = 2;  // indices 1, 2, 0 -> fine
  std::string error;
  EXPECT_TRUE(load(j, error).has_value()) << error;
  j = triangle();
  j["accessors"][1]["componentType"] = 5126;  // float indices: NaN would index anything
  j["bufferViews"][1]["byteLength"] = 12;
  j["bufferViews"][1]["byteOffset"] = 0;
  expect_refused(j, "indices must be unsigned scalars");
  j = triangle();
  j["accessors"][0]["count"] = 2;  // index 2 names a vertex that is not there
  j["accessors"][2]["count"] = 2;
  j["accessors"][2].erase("sparse");
  expect_refused(j, "vertex index out of range");
}

TEST(GltfHostile, ImageDimensionsAreBoundedBeforeDecoding) {
  const std::string png = png_header(16384, 16);  // small enough for stb_image, too wide here
  json j = triangle(png);
  j["images"] = {{{"bufferView", 4}, {"mimeType", "image/png"}}};
  j["textures"] = {{{"source", 0}}};
  expect_refused(j, "kMaxGltfImageSide");
  // The same through a data: URI.
  j = triangle();
  j["images"] = {{{"uri", "data:image/png;base64," + base64(png)}}};
  expect_refused(j, "kMaxGltfImageSide");
}

// Found by gltf_fuzz under UBSan: a zero-length IDAT before the image data made stb_image
// memcpy into a null buffer. Empty chunks carry no data, so the image still decodes.
TEST(GltfHostile, EmptyPngDataChunksAreHarmless) {
  std::string error;
  const std::vector<std::uint8_t> rgba = {200, 100, 50, 255};
  const auto encoded = encode_png(rgba, 1, 1, &error);
  ASSERT_FALSE(encoded.empty()) << error;
  std::string png(encoded.begin(), encoded.end());
  const std::size_t idat = png.find("IDAT");
  ASSERT_NE(idat, std::string::npos);
  // length 0, "IDAT", the CRC-32 of "IDAT"
  png.insert(idat - 4, std::string("\0\0\0\0IDAT\x35\xaf\x06\x1e", 12));
  json j = triangle(png);
  j["images"] = {{{"bufferView", 4}, {"mimeType", "image/png"}}};
  j["textures"] = {{{"source", 0}}};
  const auto c = load(j, error);
  ASSERT_TRUE(c.has_value()) << error;
  ASSERT_EQ(c->textures.size(), 1u);
  ASSERT_EQ(c->textures[0].pixels.size(), 4u);
  EXPECT_EQ(c->textures[0].pixels[0], 200);
  EXPECT_EQ(c->textures[0].pixels[2], 50);
  // A chunk whose length runs past the end is left to stb_image, which refuses it.
  png = std::string(encoded.begin(), encoded.end());
  png.insert(idat - 4, std::string("\0\0\0\0IDAT", 8));
  j = triangle(png.substr(0, png.size() - 20));
  j["images"] = {{{"bufferView", 4}, {"mimeType", "image/png"}}};
  EXPECT_FALSE(load(j, error).has_value());
}

TEST(GltfHostile, ImageBufferViewsOutsideTheirBufferAreRefused) {
  json j = triangle(png_header(1, 1));
  j["bufferViews"][4]["byteOffset"] = 1u << 30;  // tinygltf itself would read there
  j["images"] = {{{"bufferView", 4}, {"mimeType", "image/png"}}};
  expect_refused(j, "lies outside its buffer");
}

TEST(GltfHostile, DeepJsonIsRefusedBeforeTheJsonReader) {
  json j = triangle();
  std::string text = j.dump();
  text.insert(text.size() - 1, ",\"extras\":" + std::string(100000, '[') + std::string(100000, ']'));
  std::string error;
  EXPECT_FALSE(load_gltf_memory(reinterpret_cast<const unsigned char*>(text.data()), text.size(), &error));
  EXPECT_NE(error.find("kMaxGltfJsonDepth"), std::string::npos) << error;
}

TEST(GltfHostile, LongNodeChainsAndCyclesEnd) {
  // 20,000 nested nodes: transforms are composed without recursion.
  json j = triangle();
  const int n = 20000;
  j["nodes"] = json::array();
  for (int i = 0; i < n; ++i) {
    json node = {{"translation", {0.0, 0.0, 0.0001}}};
    if (i + 1 < n) node["children"] = {i + 1};
    else node["mesh"] = 0;
    j["nodes"].push_back(node);
  }
  std::string error;
  auto c = load(j, error);
  ASSERT_TRUE(c.has_value()) << error;
  EXPECT_NEAR(c->positions[0].z, 2.0f, 1e-2f);
  // A cycle of joints: ends, and the joints are still placed.
  j = triangle();
  j["nodes"] = {{{"children", {1}}}, {{"children", {0}}}, {{"mesh", 0}, {"skin", 0}}};
  j["scenes"][0]["nodes"] = {2};
  j["skins"] = {{{"joints", {0, 1}}}};
  c = load(j, error);
  ASSERT_TRUE(c.has_value()) << error;
  EXPECT_EQ(c->joints.size(), 2u);
  // More nodes than kMaxGltfNodes.
  j = triangle();
  j["nodes"] = json::array();
  for (std::uint64_t i = 0; i <= kMaxGltfNodes; ++i) j["nodes"].push_back(json::object());
  j["nodes"][0]["mesh"] = 0;
  expect_refused(j, "kMaxGltfNodes");
}

TEST(GltfHostile, ExternalBuffersStayUnderTheFilesFolder) {
  const fs::path dir = test::unique_temp_dir("vagus-gltf-hostile");
  fs::create_directories(dir / "face");
  std::string buf(60, '\0');  // the triangle's layout, all zeros
  std::ofstream(dir / "outside.bin", std::ios::binary) << buf;
  json j = triangle();
  j["buffers"][0] = {{"byteLength", 60}, {"uri", "../outside.bin"}};
  std::ofstream(dir / "face" / "face.gltf") << j.dump();
  std::string error;
  EXPECT_FALSE(load_gltf(dir / "face" / "face.gltf", &error));
  EXPECT_NE(error.find("outside the glTF file's folder"), std::string::npos) << error;
  // Beside the file it is read; from memory nothing is read at all.
  std::ofstream(dir / "face" / "inside.bin", std::ios::binary) << buf;
  j["buffers"][0]["uri"] = "inside.bin";
  std::ofstream(dir / "face" / "face.gltf") << j.dump();
  EXPECT_TRUE(load_gltf(dir / "face" / "face.gltf", &error)) << error;
  expect_refused(j, "external files are not read");
}

TEST(GltfHostile, TruncatedAndForgedGlbHeadersAreRefused) {
  const std::string text = triangle().dump();
  std::string glb = "glTF";
  append(glb, std::uint32_t{2});
  append(glb, std::uint32_t{0xFFFFFFF0u});  // a total length far past the bytes
  append(glb, static_cast<std::uint32_t>(text.size()));
  glb += "JSON" + text;
  std::string error;
  EXPECT_FALSE(load_gltf_memory(reinterpret_cast<const unsigned char*>(glb.data()), glb.size(), &error));
  EXPECT_FALSE(error.empty());
  EXPECT_FALSE(load_gltf_memory(reinterpret_cast<const unsigned char*>(glb.data()), 13, &error));
  EXPECT_FALSE(error.empty());
}

}  // namespace
}  // namespace vagus
