// Hostile character cache files, built in code with a correct header and payload hash (the
// hash detects bit rot, not forgery): every count read from the file is checked against the
// bytes left and the named limits before anything is allocated, and what is read must be
// consistent before anyone indexes with it.
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>

#include "temp_dir.h"
#include "vagus/character_io.h"

namespace vagus {
namespace {

namespace fs = std::filesystem;

constexpr std::uint64_t kKey = 42;

// The cache's payload hash (cache.cpp's file layout), so that forged payloads get past it.
std::uint64_t payload_hash(const std::string& data) {
  std::uint64_t h = 0xCBF29CE484222325ull;
  constexpr std::uint64_t kPrime = 0x100000001B3ull;
  std::size_t i = 0;
  for (; i + 8 <= data.size(); i += 8) {
    std::uint64_t w;
    std::memcpy(&w, data.data() + i, 8);
    h = (h ^ w) * kPrime;
    h ^= h >> 29;
  }
  for (; i < data.size(); ++i) h = (h ^ static_cast<unsigned char>(data[i])) * kPrime;
  return h;
}

struct Payload {
  std::string bytes;
  template <class T> Payload& pod(const T& v) {
    bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
    return *this;
  }
  Payload& count(std::uint64_t n) { return pod(n); }
};

fs::path write_cache(const std::string& payload) {
  const fs::path dir = test::unique_temp_dir("vagus-cache-hostile");
  fs::create_directories(dir);
  const fs::path file = dir / "character.bin";
  std::ofstream out(file, std::ios::binary);
  out.write("VAGUSCHR", 8);
  const std::uint32_t version = kCharacterCacheVersion, reserved = 0;
  const std::uint64_t size = payload.size(), hash = payload_hash(payload);
  out.write(reinterpret_cast<const char*>(&version), 4);
  out.write(reinterpret_cast<const char*>(&reserved), 4);
  out.write(reinterpret_cast<const char*>(&kKey), 8);
  out.write(reinterpret_cast<const char*>(&size), 8);
  out.write(reinterpret_cast<const char*>(&hash), 8);
  out << payload;
  return file;
}

// name, source, then empty positions, normals, uvs, uvs1 and indices.
Payload empty_mesh() {
  Payload p;
  p.count(0).count(0).count(0).count(0).count(0).count(0).count(0);
  return p;
}

// The rest of a payload after `textures`: no targets, joints, skinning (influences 1-4 and
// 5-8), eyes at 0, no seams, no import notes.
void finish(Payload& p) {
  p.count(0).count(0).count(0).count(0).count(0).count(0).count(0);
  for (int e = 0; e < 2; ++e) p.pod(glm::vec3(0.0f)).pod(0.01f).pod(std::uint32_t{0}).pod(std::uint32_t{0});
  p.pod(std::uint32_t{0}).count(0).count(0);
}

TEST(CacheHostile, AWellFormedForgeryLoads) {
  // The control: the forging helpers above produce a file the reader accepts.
  Payload p = empty_mesh();
  p.count(0).count(0).count(0);  // submeshes, materials, textures
  finish(p);
  std::string error;
  EXPECT_TRUE(load_character_cache(write_cache(p.bytes), kKey, &error).has_value()) << error;
}

TEST(CacheHostile, CountsBeyondTheFileAreRefusedBeforeAllocating) {
  // 2^27 submeshes (under the element limit) in a file of a few bytes: resized first, this
  // asked for gigabytes.
  Payload p = empty_mesh();
  p.count(1ull << 27);
  std::string error;
  EXPECT_FALSE(load_character_cache(write_cache(p.bytes), kKey, &error).has_value());
  EXPECT_NE(error.find("malformed payload"), std::string::npos) << error;
  // The same for materials, textures, morph targets and joints.
  for (int list = 0; list < 5; ++list) {
    Payload q = empty_mesh();
    for (int k = 0; k < list; ++k) q.count(0);
    q.count(1ull << 26);
    EXPECT_FALSE(load_character_cache(write_cache(q.bytes), kKey, &error).has_value()) << list;
  }
}

TEST(CacheHostile, TexturesMustHoldTheirPixels) {
  // 4096 x 4096 RGBA announced, 4 bytes present: the renderer would upload 64 MB from them.
  Payload p = empty_mesh();
  p.count(0).count(0).count(1);
  p.pod(4096).pod(4096).pod(4).count(4).pod(std::uint32_t{0xFFFFFFFFu}).pod(std::uint8_t{1});
  finish(p);
  std::string error;
  EXPECT_FALSE(load_character_cache(write_cache(p.bytes), kKey, &error).has_value());
  EXPECT_NE(error.find("malformed payload"), std::string::npos) << error;
}

TEST(CacheHostile, MaterialsMustNameTexturesThatExist) {
  Payload p = empty_mesh();
  p.count(0).count(1);  // no submeshes, one material naming texture 5
  p.count(0).pod(MaterialKind::Skin).pod(glm::vec4(1.0f)).pod(0.5f).pod(0.0f).pod(glm::vec3(0.0f));
  p.pod(AlphaMode::Opaque).pod(0.5f).pod(std::uint8_t{0});
  TextureSlot slot;
  slot.texture = 5;
  p.pod(slot);
  for (int k = 0; k < 4; ++k) p.pod(TextureSlot{});
  p.pod(1.0f).pod(1.0f);  // normalScale, occlusionStrength
  p.count(0);  // no textures
  finish(p);
  std::string error;
  EXPECT_FALSE(load_character_cache(write_cache(p.bytes), kKey, &error).has_value());
}

TEST(CacheHostile, OversizedFilesAreRefusedUnread) {
  const fs::path dir = test::unique_temp_dir("vagus-cache-hostile");
  fs::create_directories(dir);
  const fs::path file = dir / "huge.bin";
  { std::ofstream(file, std::ios::binary) << "VAGUSCHR"; }
  fs::resize_file(file, (1ull << 30) + 1);  // sparse: costs no disk
  std::string error;
  EXPECT_FALSE(load_character_cache(file, kKey, &error).has_value());
  EXPECT_NE(error.find("kMaxCacheFileBytes"), std::string::npos) << error;
}

}  // namespace
}  // namespace vagus
