// The binary character cache: round trip, stale keys, truncated and corrupt files.
#include <cstdio>
#include <fstream>

#include "fixtures.h"
#include "temp_dir.h"

namespace vagus {
namespace {

namespace fs = std::filesystem;

fs::path temp_file(const std::string& name) {
  const fs::path dir = vagus::test::unique_temp_dir("vagus-cache-test");
  fs::create_directories(dir);
  return dir / name;
}

void expect_same_target(const MorphTarget& a, const MorphTarget& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.deltas, b.deltas);
}

void expect_same(const Character& a, const Character& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.source, b.source);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.uvs, b.uvs);
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_EQ(a.seamSources, b.seamSources);
  EXPECT_EQ(a.skinVertexCount, b.skinVertexCount);
  ASSERT_EQ(a.submeshes.size(), b.submeshes.size());
  for (std::size_t i = 0; i < a.submeshes.size(); ++i) {
    EXPECT_EQ(a.submeshes[i].name, b.submeshes[i].name);
    EXPECT_EQ(a.submeshes[i].material, b.submeshes[i].material);
    EXPECT_EQ(a.submeshes[i].firstIndex, b.submeshes[i].firstIndex);
    EXPECT_EQ(a.submeshes[i].indexCount, b.submeshes[i].indexCount);
    EXPECT_EQ(a.submeshes[i].firstVertex, b.submeshes[i].firstVertex);
    EXPECT_EQ(a.submeshes[i].vertexCount, b.submeshes[i].vertexCount);
  }
  ASSERT_EQ(a.materials.size(), b.materials.size());
  for (std::size_t i = 0; i < a.materials.size(); ++i) {
    EXPECT_EQ(a.materials[i].name, b.materials[i].name);
    EXPECT_EQ(a.materials[i].kind, b.materials[i].kind);
    EXPECT_EQ(a.materials[i].baseColour, b.materials[i].baseColour);
    EXPECT_EQ(a.materials[i].alphaMode, b.materials[i].alphaMode);
  }
  ASSERT_EQ(a.expressions.size(), b.expressions.size());
  for (std::size_t i = 0; i < a.expressions.size(); ++i)
    expect_same_target(a.expressions[i], b.expressions[i]);
  ASSERT_EQ(a.identities.size(), b.identities.size());
  for (std::size_t i = 0; i < a.identities.size(); ++i)
    expect_same_target(a.identities[i], b.identities[i]);
  EXPECT_EQ(a.leftEye.centre, b.leftEye.centre);
  EXPECT_EQ(a.leftEye.radius, b.leftEye.radius);
  EXPECT_EQ(a.rightEye.firstVertex, b.rightEye.firstVertex);
  EXPECT_EQ(a.rightEye.vertexCount, b.rightEye.vertexCount);
}

std::vector<char> read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
void write_all(const fs::path& p, const std::vector<char>& bytes, std::size_t count) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(count));
}

TEST(CharacterCache, RoundTripKeepsEveryField) {
  Character c = make_builtin_head();
  // Fields the built-in head leaves empty, so that the format carries them too.
  c.identities.push_back(c.expressions.front());
  c.identities.back().name = "identity000";
  c.textures.push_back(Texture{2, 1, 4, {1, 2, 3, 4, 5, 6, 7, 8}});
  c.seamSources = {};
  const fs::path file = temp_file("roundtrip.vgc");
  std::string error;
  ASSERT_TRUE(save_character_cache(c, file, 1234, &error)) << error;
  auto back = load_character_cache(file, 1234, &error);
  ASSERT_TRUE(back.has_value()) << error;
  expect_same(c, *back);
  ASSERT_EQ(back->textures.size(), 1u);
  EXPECT_EQ(back->textures[0].pixels, c.textures[0].pixels);
}

TEST(CharacterCache, StaleTruncatedAndCorruptFilesAreRejected) {
  const Character c = make_builtin_head();
  const fs::path file = temp_file("bad.vgc");
  std::string error;
  ASSERT_TRUE(save_character_cache(c, file, 99, &error)) << error;
  EXPECT_FALSE(load_character_cache(file, 100, &error));
  EXPECT_NE(error.find("stale"), std::string::npos) << error;

  const auto bytes = read_all(file);
  ASSERT_GT(bytes.size(), 1000u);
  for (std::size_t keep : {std::size_t{0}, std::size_t{10}, std::size_t{40}, bytes.size() / 2,
                           bytes.size() - 1}) {
    write_all(file, bytes, keep);
    EXPECT_FALSE(load_character_cache(file, 99, &error)) << "truncated to " << keep;
  }
  auto flipped = bytes;
  flipped[bytes.size() / 3] ^= 0x10;
  write_all(file, flipped, flipped.size());
  EXPECT_FALSE(load_character_cache(file, 99, &error));
  EXPECT_NE(error.find("corrupt"), std::string::npos) << error;
  auto notOurs = bytes;
  notOurs[0] = 'X';
  write_all(file, notOurs, notOurs.size());
  EXPECT_FALSE(load_character_cache(file, 99, &error));
  EXPECT_FALSE(load_character_cache(temp_file("absent.vgc"), 99, &error));
  // The intact file still loads.
  write_all(file, bytes, bytes.size());
  EXPECT_TRUE(load_character_cache(file, 99, &error)) << error;
}

TEST(CharacterCache, IctColdWarmAndCorruptRebuild) {
  auto dir = test::ict_dir();
  if (!dir) GTEST_SKIP() << "ICT-FaceKit not found along the asset search path";
  const fs::path cacheDir = vagus::test::unique_temp_dir("vagus-cache-test") / "ict";
  fs::remove_all(cacheDir);
  std::string log;
  CachedLoadInfo info;
  auto cold = load_ict_facekit_cached(*dir, &log, &info, cacheDir);
  ASSERT_TRUE(cold) << log;
  EXPECT_FALSE(info.fromCache);
  EXPECT_FALSE(info.rebuilt);
  ASSERT_TRUE(fs::exists(info.cacheFile));

  auto warm = load_ict_facekit_cached(*dir, &log, &info, cacheDir);
  ASSERT_TRUE(warm) << log;
  EXPECT_TRUE(info.fromCache);
  EXPECT_LT(info.seconds, 2.0);
  expect_same(*cold, *warm);

  // Damage the cache: it is detected, the character imported again and the file rewritten.
  auto bytes = read_all(info.cacheFile);
  bytes[bytes.size() / 2] ^= 0x5A;
  write_all(info.cacheFile, bytes, bytes.size());
  log.clear();
  auto rebuilt = load_ict_facekit_cached(*dir, &log, &info, cacheDir);
  ASSERT_TRUE(rebuilt) << log;
  EXPECT_FALSE(info.fromCache);
  EXPECT_TRUE(info.rebuilt);
  EXPECT_NE(log.find("corrupt"), std::string::npos) << log;
  write_all(info.cacheFile, bytes, bytes.size() / 3);  // truncated
  rebuilt = load_ict_facekit_cached(*dir, &log, &info, cacheDir);
  ASSERT_TRUE(rebuilt) << log;
  EXPECT_TRUE(info.rebuilt);
  auto again = load_ict_facekit_cached(*dir, &log, &info, cacheDir);
  ASSERT_TRUE(again);
  EXPECT_TRUE(info.fromCache);
  expect_same(*cold, *again);
}

TEST(CharacterCache, SourceKeyFollowsTheFiles) {
  const fs::path dir = vagus::test::unique_temp_dir("vagus-cache-test") / "key";
  fs::remove_all(dir);
  fs::create_directories(dir);
  { std::ofstream(dir / "a.obj") << "v 0 0 0\n"; }
  const std::uint64_t k1 = source_key(dir);
  EXPECT_EQ(k1, source_key(dir));
  { std::ofstream(dir / "a.obj") << "v 0 0 0\nv 1 1 1\n"; }
  EXPECT_NE(k1, source_key(dir));
  const std::uint64_t k2 = source_key(dir);
  { std::ofstream(dir / "b.obj") << "v 0 0 0\n"; }
  EXPECT_NE(k2, source_key(dir));
}

}  // namespace
}  // namespace vagus
