// Character packs (vagus/character_pack.h): import, reading back with the manifest's overrides,
// the manifest as untrusted input, and what a character can show (capabilities, explain).
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "fixtures.h"
#include "vagus/character_io.h"
#include "vagus/character_pack.h"
#include "vagus/rig.h"

namespace vagus::test {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path scratch(const std::string& name) {
  const fs::path d = unique_temp_dir("vagus-pack-test") / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string read(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
void write(const fs::path& f, const std::string& text) {
  std::ofstream(f, std::ios::binary | std::ios::trunc) << text;
}

// The built-in head as a .gltf whose asset names a copyright and a licence, imported into a pack.
fs::path imported_pack(const std::string& name) {
  const fs::path dir = scratch(name);
  const fs::path gltf = dir / "head.gltf";
  std::string error;
  EXPECT_TRUE(save_gltf(builtin(), gltf, &error)) << error;
  json j = json::parse(read(gltf));
  j["asset"]["copyright"] = "(c) Ada Example";
  j["asset"]["extras"] = {{"license", "CC-BY-4.0"}};
  write(gltf, j.dump());
  const fs::path pack = dir / "pack";
  const PackImportResult r = import_character_pack(gltf, pack);
  EXPECT_TRUE(r.ok) << r.error;
  return pack;
}

json manifest(const fs::path& pack) { return json::parse(read(pack / kPackManifest)); }
void set_manifest(const fs::path& pack, const json& j) { write(pack / kPackManifest, j.dump(2)); }

// Loading fails, and the log says `why`.
void expect_refused(const fs::path& pack, const std::string& why) {
  std::string log;
  EXPECT_FALSE(load_character_pack(pack, &log).has_value()) << why;
  EXPECT_NE(log.find(why), std::string::npos) << log;
}

TEST(CharacterPack, ImportWritesTheCacheAndAnEditableManifest) {
  const fs::path pack = imported_pack("import");
  EXPECT_TRUE(fs::is_regular_file(pack / kPackCache));
  const json j = manifest(pack);
  EXPECT_EQ(j["format"], kPackFormat);
  EXPECT_EQ(j["version"], kPackFormatVersion);
  EXPECT_EQ(j["name"], "builtin-head");
  EXPECT_EQ(j["source"]["file"], "head.gltf");
  EXPECT_EQ(j["source"]["hash"].get<std::string>().rfind("fnv1a64:", 0), 0u);
  EXPECT_EQ(j["credits"], "(c) Ada Example");
  EXPECT_EQ(j["licence"], "CC-BY-4.0");
  EXPECT_TRUE(j["auMapping"].is_null());
  EXPECT_TRUE(j["camera"]["target"].is_null());
  EXPECT_TRUE(j["landmarks"].is_object() && j["landmarks"].empty());
  // Every material by name with its kind, as the importer guessed it.
  ASSERT_TRUE(j["materials"].is_object());
  EXPECT_EQ(j["materials"].size(), builtin().materials.size());
  for (const auto& m : builtin().materials) EXPECT_TRUE(j["materials"].contains(m.name)) << m.name;
}

TEST(CharacterPack, ReadsBackTheSameCharacterWithTheManifestsOverrides) {
  const fs::path pack = imported_pack("overrides");
  std::string log;
  auto p = load_character_pack(pack, &log);
  ASSERT_TRUE(p) << log;
  EXPECT_EQ(p->character.positions.size(), builtin().positions.size());
  EXPECT_EQ(p->character.expressions.size(), builtin().expressions.size());
  EXPECT_EQ(p->licence, "CC-BY-4.0");
  EXPECT_EQ(p->sourceFile, "head.gltf");
  EXPECT_EQ(p->character.source, pack.string());

  json j = manifest(pack);
  j["name"] = "ada";
  const std::string firstMaterial = builtin().materials.front().name;
  j["materials"][firstMaterial] = "Generic";
  j["camera"] = {{"target", {0.0, 0.05, 0.0}}, {"distance", 0.7}};
  set_manifest(pack, j);
  p = load_character_pack(pack, &log);
  ASSERT_TRUE(p) << log;
  EXPECT_EQ(p->character.name, "ada");
  EXPECT_EQ(p->character.materials.front().kind, MaterialKind::Generic);
  ASSERT_TRUE(p->cameraTarget && p->cameraDistance);
  EXPECT_FLOAT_EQ(p->cameraTarget->y, 0.05f);
  EXPECT_FLOAT_EQ(*p->cameraDistance, 0.7f);
  // load_character takes the folder too, and knows it for a pack.
  EXPECT_EQ(character_source_kind(pack.string()), CharacterSourceKind::Pack);
  auto c = load_character(pack.string(), &log);
  ASSERT_TRUE(c) << log;
  EXPECT_EQ(c->name, "ada");
}

TEST(CharacterPack, AnInlineOrFileMappingDrivesTheRig) {
  const fs::path pack = imported_pack("mapping");
  json j = manifest(pack);
  const json mapping = {{"format", "vagus-au-mapping"},
                        {"version", 1},
                        {"name", "smile-only"},
                        {"actionUnits",
                         {{{"au", 12}, {"name", "Lip corner puller"},
                           {"left", {{{"morph", "mouthSmile_L"}}}},
                           {"right", {{{"morph", "mouthSmile_R"}}}}},
                          {{"au", 9}, {"name", "Nose wrinkler"},
                           {"both", {{{"morph", "noSuchShape"}}}}}}}};
  j["auMapping"] = mapping;
  set_manifest(pack, j);
  std::string log;
  auto p = load_character_pack(pack, &log);
  ASSERT_TRUE(p) << log;
  auto m = default_au_mapping(p->character, &log);
  ASSERT_TRUE(m) << log;
  EXPECT_EQ(m->name, "smile-only");
  const CharacterCapabilities caps = character_capabilities(p->character, *m);
  EXPECT_TRUE(caps.drives_au(12));
  EXPECT_FALSE(caps.drives_au(9));
  EXPECT_FALSE(caps.drives_au(4)) << "not in this mapping";
  EXPECT_EQ(caps.names[9], "Nose wrinkler");

  // The same mapping as a file in the pack.
  write(pack / "rig.json", mapping.dump());
  j["auMapping"] = "rig.json";
  set_manifest(pack, j);
  p = load_character_pack(pack, &log);
  ASSERT_TRUE(p) << log;
  m = default_au_mapping(p->character, &log);
  ASSERT_TRUE(m) << log;
  EXPECT_EQ(m->name, "smile-only");
}

TEST(CharacterPack, TheManifestIsUntrustedInput) {
  const fs::path pack = imported_pack("hostile");
  const json good = manifest(pack);
  auto with = [&](const char* key, const json& value) {
    json j = good;
    j[key] = value;
    set_manifest(pack, j);
  };
  with("name", 5);
  expect_refused(pack, "name: must be a string");
  with("name", std::string(kMaxPackStringBytes + 1, 'x'));
  expect_refused(pack, "kMaxPackStringBytes");
  with("materials", {{"skin", "Velvet"}});
  expect_refused(pack, "unknown kind 'Velvet'");
  with("materials", json::array());
  expect_refused(pack, "materials: must be an object");
  with("auMapping", "/etc/passwd");
  expect_refused(pack, "must be relative");
  with("auMapping", "../outside.json");
  expect_refused(pack, "must not leave the pack folder");
  with("auMapping", 3);
  expect_refused(pack, "auMapping: must be null");
  with("auMapping", {{"format", "vagus-au-mapping"}, {"version", 1}, {"actionUnits", 7}});
  expect_refused(pack, "auMapping:");
  with("camera", {{"distance", -1}});
  expect_refused(pack, "camera.distance");
  with("camera", {{"target", {1, 2}}});
  expect_refused(pack, "camera.target");
  with("landmarks", "none");
  expect_refused(pack, "landmarks: must be an object");
  with("format", "something-else");
  expect_refused(pack, "format is not");
  with("version", 2);
  expect_refused(pack, "version must be");
  with("cacheKey", "xyz");
  expect_refused(pack, "cacheKey: must be 16 hex digits");
  // A key the cache file was not written with: the cache refuses it.
  with("cacheKey", "0000000000000001");
  expect_refused(pack, "import the avatar again");

  // A link out of the folder is refused like "..".
  const fs::path outside = pack.parent_path() / "outside.json";
  write(outside, "{}");
  fs::create_symlink(outside, pack / "link.json");
  with("auMapping", "link.json");
  expect_refused(pack, "leads out of the pack folder");

  // Nesting is bounded before the parser sees it, and size before the file is read.
  std::string deep(kMaxPackJsonDepth + 1, '[');
  write(pack / kPackManifest, "{\"x\":" + deep + std::string(kMaxPackJsonDepth + 1, ']') + "}");
  expect_refused(pack, "kMaxPackJsonDepth");
  write(pack / kPackManifest, std::string(kMaxPackManifestBytes + 1, ' '));
  expect_refused(pack, "larger than");
  write(pack / kPackManifest, "{not json");
  expect_refused(pack, "not valid JSON");
  fs::remove(pack / kPackManifest);
  expect_refused(pack, "not found");
  expect_refused(pack / "absent", "not a folder");
}

TEST(CharacterPack, ImportRefusesWhatIsNotAGltfFile) {
  const fs::path dir = scratch("refuse");
  write(dir / "notes.txt", "hello");
  EXPECT_FALSE(import_character_pack(dir / "notes.txt", dir / "pack").ok);
  write(dir / "bad.glb", "glTF garbage");
  const auto r = import_character_pack(dir / "bad.glb", dir / "pack");
  EXPECT_FALSE(r.ok);
  EXPECT_FALSE(r.error.empty());
  EXPECT_FALSE(fs::exists(dir / "pack" / kPackManifest));
}

TEST(CharacterCapabilities, FollowTheRigOnTheCharacter) {
  std::string log;
  auto m = default_au_mapping(builtin(), &log);
  ASSERT_TRUE(m) << log;
  CharacterCapabilities caps = character_capabilities(builtin(), *m);
  EXPECT_EQ(caps.character, "builtin-head");
  EXPECT_TRUE(caps.hasEyes);
  EXPECT_TRUE(caps.hasHeadMotion);
  for (int au : {1, 9, 12, 26, 45, 51, 61}) EXPECT_TRUE(caps.drives_au(au)) << au;
  EXPECT_EQ(caps.names[9], "Nose wrinkler");

  // Without the nose shapes AU 9 reaches nothing; without eyes the eye AUs turn nothing.
  Character c = builtin();
  std::erase_if(c.expressions, [](const MorphTarget& t) { return t.name.rfind("noseSneer", 0) == 0; });
  c.leftEye.vertexCount = c.rightEye.vertexCount = 0;
  caps = character_capabilities(c, *m);
  EXPECT_FALSE(caps.drives_au(9));
  EXPECT_FALSE(caps.hasEyes);
  EXPECT_FALSE(caps.drives_au(61));
  EXPECT_TRUE(caps.drives_au(12));

  const std::string text = explain_character(c, *m);
  EXPECT_NE(text.find("eyes: not fitted"), std::string::npos) << text;
  EXPECT_NE(text.find("NOT DRIVEN | missing: noseSneer_L"), std::string::npos) << text;
  EXPECT_NE(text.find("action units not driven: AU9"), std::string::npos) << text;
  const std::string full = explain_character(builtin(), *m);
  EXPECT_NE(full.find("eyes: fitted"), std::string::npos) << full;
  EXPECT_NE(full.find("mouthSmile_L"), std::string::npos) << full;
  EXPECT_NE(full.find("action units not driven: none"), std::string::npos) << full;
  EXPECT_NE(full.find("Skin"), std::string::npos) << "parts with their material kinds: " << full;
}

}  // namespace
}  // namespace vagus::test
