// Character packs: an imported avatar in a folder of its own, and what a character can show.
//
//   vagus-character import avatar.glb --out packs/ada     (import_character_pack)
//   packs/ada/character.vgc    the binary cache (save_character_cache), key in character.json
//   packs/ada/character.json   editable: name, source file and hash, licence and credits,
//                              material kinds, AU mapping override, camera framing, landmarks
//   packs/ada/preview.png      a front still (written by the tool that has a GL context)
//
//   std::string log;
//   auto pack = vagus::load_character_pack("packs/ada", &log);   // or load_character("packs/ada")
//
// A pack is untrusted input: every file is size-bounded before it is read (the limits below),
// character.json's nesting is bounded before it is parsed, every field's type is checked, and
// every path it names must stay inside the pack folder (relative, no "..", no links out).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include <glm/glm.hpp>

#include "vagus/character.h"
#include "vagus/character_capabilities.h"
#include "vagus/rig.h"

namespace vagus {

inline constexpr const char* kPackManifest = "character.json";
inline constexpr const char* kPackCache = "character.vgc";
inline constexpr const char* kPackPreview = "preview.png";
inline constexpr const char* kPackFormat = "vagus-character-pack";
inline constexpr int kPackFormatVersion = 1;
// character.json: a few kilobytes in practice; an inline AU mapping is the largest part.
inline constexpr std::uintmax_t kMaxPackManifestBytes = 1u << 20;
// A mapping file the pack names (the built-in ones are under 20 KB).
inline constexpr std::uintmax_t kMaxPackMappingBytes = 1u << 20;
inline constexpr int kMaxPackJsonDepth = 32;
// Strings in character.json (name, licence, credits, paths, material names).
inline constexpr std::size_t kMaxPackStringBytes = 4096;
inline constexpr std::size_t kMaxPackMaterials = 4096;
// (The .vgc is bounded by the cache's own kMaxCacheFileBytes, 1 GiB.)

// Where a character came from, as /status and --explain name it.
enum class CharacterSourceKind : std::uint8_t { Default, Ict, Builtin, Glb, Pack };
const char* character_source_kind_name(CharacterSourceKind kind);  // "default", "ict", ...
// What load_character(which) will read: "" default, "ict", "builtin", a .gltf/.glb file, or a
// folder holding character.json (a pack).
CharacterSourceKind character_source_kind(std::string_view which);

struct CharacterPack {
  // With the manifest's name, material kinds and AU mapping (Character::auMapping) applied.
  Character character;
  std::filesystem::path folder;
  std::string sourceFile;        // the imported file as the manifest names it
  std::string sourceHash;        // "fnv1a64:<16 hex digits>" of its bytes at import
  std::string licence, credits;  // as the manifest holds them (may be empty)
  std::optional<glm::vec3> cameraTarget;  // camera framing overrides (character space, metres)
  std::optional<float> cameraDistance;
};

// Reads a pack folder: the manifest, then the .vgc through load_character_cache with the key
// the manifest holds, then the manifest's overrides. nullopt and the reason in *log when any
// part is missing, malformed or breaks a limit.
std::optional<CharacterPack> load_character_pack(const std::filesystem::path& folder,
                                                 std::string* log);

struct PackImportResult {
  bool ok = false;
  std::string error;
  std::string log;  // what was found and written, one line each
};
// Imports a .glb/.gltf into `folder` (created if absent): character.vgc and character.json.
// Licence and credits come from the glTF's asset.copyright, asset.extras and VRM meta when the
// file has them, else are left empty for the user to fill. An existing character.json is
// replaced. The preview is the caller's (it needs a GL context).
PackImportResult import_character_pack(const std::filesystem::path& gltfFile,
                                       const std::filesystem::path& folder);

// What the rig can show on this character, for RealizerOptions::capabilities: per AU whether
// any of its terms reaches a morph target, a joint, the head pose or (with fitted eyes) the eyes.
CharacterCapabilities character_capabilities(const Character& character, const AuMapping& mapping);

// A report of how the AU rig drives a character: its parts and material kinds, the eyes
// (fitted or not), each AU with the morph targets and joints it reaches and the terms it
// misses, and the targets no AU reaches. vagus-render --explain and vagus-character info print it.
std::string explain_character(const Character& character, const AuMapping& mapping);

}  // namespace vagus
