// Loading, caching and writing characters.
//
//   std::string log;
//   vagus::Character c = vagus::load_default_character(&log);  // never fails
//
// load_default_character() takes the first head the asset search path (assets.h) has: a user's
// characters/default.glb, ICT-FaceKit Light (through the binary cache in
// user_cache_dir()/characters), or the compact ICT-FaceKit head the project ships; the built-in
// head only when none is found. The log says which character was loaded and from where. Errors a user can cause (missing or
// malformed files) are values: nullopt plus a message, never an abort.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "vagus/character.h"

namespace vagus {

// The relative paths looked for in each folder of the asset search path, in this order:
// a user's own default head, the full ICT-FaceKit Light, and the compact derivative of it that
// ships in data/assets (all its shapes and identity modes, 16-bit deltas; see its CREDITS.md).
inline constexpr const char* kDefaultCharacterGlb = "characters/default.glb";
inline constexpr const char* kDefaultCharacterGltf = "characters/default.gltf";
inline constexpr const char* kIctNeutralAsset = "ict-facekit/FaceXModel/generic_neutral_mesh.obj";
inline constexpr const char* kIctCompactAsset = "characters/ict-facekit-light.glb";

struct IctImportOptions {
  // Shape vertices that move less than this in every axis (in the OBJ's centimetres: 10 um)
  // count as unmoved: the shapes carry numerical noise far below anything visible.
  float deltaThreshold = 1e-3f;
  int maxIdentityModes = 100;  // identity000 .. identity099, as many as exist
  bool identities = true;
};

// Imports ICT-FaceKit Light from its FaceXModel folder (the neutral OBJ, every expression OBJ,
// identityNNN.obj), converting centimetres to metres.
std::optional<Character> import_ict_facekit(const std::filesystem::path& faceXModelDir,
                                            std::string* error,
                                            const IctImportOptions& options = {});

// The small head generated in code (skin, eyeballs with sclera and iris, lids, jaw and a few
// ARKit-named morph targets), used when no asset is found.
Character make_builtin_head();

// Binary cache of an imported character. The key covers the format version and the size and
// modification time of every source file; a missing, stale, truncated or corrupt cache file
// is reported through nullopt (and a reason), never a crash.
// Bump whenever the importers or the file layout change: old cache files are then rebuilt.
inline constexpr std::uint32_t kCharacterCacheVersion = 2;
bool save_character_cache(const Character& character, const std::filesystem::path& file,
                          std::uint64_t key, std::string* error);
std::optional<Character> load_character_cache(const std::filesystem::path& file,
                                              std::uint64_t key, std::string* error);
// The key of a set of source files (sizes, mtimes, names, cache version).
std::uint64_t source_key(const std::filesystem::path& folder);

struct CachedLoadInfo {
  bool fromCache = false;
  bool rebuilt = false;          // a cache file existed but was unusable
  std::filesystem::path cacheFile;
  double seconds = 0.0;
};
// ICT-FaceKit through the cache: reads the cache when it matches the sources, else imports and
// writes it. cacheDir empty: user_cache_dir()/characters.
std::optional<Character> load_ict_facekit_cached(const std::filesystem::path& faceXModelDir,
                                                 std::string* log, CachedLoadInfo* info = nullptr,
                                                 std::filesystem::path cacheDir = {});

// The first head along the asset search path (see the top of this file), else the built-in head.
Character load_default_character(std::string* log);

// A character by the name tools use: "" (the default above), "ict" (ICT-FaceKit, full or
// compact, never the built-in head),
// "builtin", a .gltf/.glb file, or a character pack folder (vagus/character_pack.h). nullopt when it cannot be loaded; `log` says why (and, on
// success, where it came from).
std::optional<Character> load_character(std::string_view which, std::string* log);

// glTF 2.0 (.gltf with external or embedded buffers, or .glb): meshes (all primitives merged,
// node transforms applied), materials, textures (decoded to RGBA8), morph targets (sparse
// accessors included), skins and joints.
//
// A glTF file is untrusted input: every accessor, buffer view and image is checked against
// its buffer and the limits below before anything is allocated for it, and a file that breaks
// one is refused with a message naming the limit or the rule.
// Larger files are refused (.gltf, .glb and each external buffer): a face is a few tens of MB.
inline constexpr std::uint64_t kMaxGltfFileBytes = 1ull << 30;
// Elements in one accessor (vertices, indices, morph deltas, matrices): 2^24 keeps every
// vertex index exact in a float and is far beyond any face mesh.
inline constexpr std::uint64_t kMaxGltfAccessorElements = 1ull << 24;
// Totals over the whole file, where nodes and primitives may reuse one accessor many times.
inline constexpr std::uint64_t kMaxGltfVertices = 1ull << 24;
inline constexpr std::uint64_t kMaxGltfIndices = 1ull << 26;
inline constexpr std::uint64_t kMaxGltfPrimitives = 1ull << 16;
inline constexpr std::uint64_t kMaxGltfMorphDeltas = 1ull << 25;  // non-zero deltas, all targets
inline constexpr std::uint64_t kMaxGltfNodes = 1ull << 16;
inline constexpr std::uint64_t kMaxGltfJoints = 1024;  // skinned vertices index joints as u16
// An image's decoded width and height, read from its header before it is decoded, and the
// decoded RGBA8 bytes of all images and textures together.
inline constexpr int kMaxGltfImageSide = 8192;
inline constexpr std::uint64_t kMaxGltfImageBytes = 1ull << 30;
// JSON nesting (arrays and objects): the glTF schema needs under 10; the JSON reader recurses.
inline constexpr int kMaxGltfJsonDepth = 64;
// Lines in Character::importNotes, past which one line says that more were left out.
inline constexpr std::size_t kMaxImportNotes = 256;
// The kind of a foreign material from its name, else its mesh's, else its node's (the first
// that says anything): Ready Player Me (Wolf3D_*), VRoid/VRM (FaceMouth, EyeIris, EyeWhite,
// Face_, Body_, Hair_, ...), MPFB/MakeHuman (eyebrow*, eyelashes*, high-poly eyes, teeth*,
// tongue*), Avaturn (avaturn_*) and ICT-style names; Generic when none does.
MaterialKind guess_material_kind(const std::string& materialName, const std::string& meshName = {},
                                 const std::string& nodeName = {});
// What load_gltf reads besides the core: KHR_texture_transform, KHR_materials_emissive_strength,
// KHR_mesh_quantization; KHR_texture_basisu and EXT_texture_webp through a PNG/JPEG fallback
// `source` (a texture without one is left out with a note in Character::importNotes). A file
// whose extensionsRequired names anything else is refused, naming it.
std::optional<Character> load_gltf(const std::filesystem::path& file, std::string* error);
// The same from bytes in memory (.glb when they start with "glTF", else .gltf JSON); buffers
// and images must be embedded (data: URIs or the GLB chunk): nothing is read from disk.
std::optional<Character> load_gltf_memory(const unsigned char* bytes, std::size_t size,
                                          std::string* error);
// Writes a Character as glTF 2.0 (.gltf + embedded buffer, or .glb by extension) with its
// expressions and identities as morph targets (sparse accessors), materials, textures
// (PNG), skin and joints.
struct GltfWriteOptions {
  // Morph deltas as normalised 16-bit integers (KHR_mesh_quantization, named in
  // extensionsRequired). They are scaled to the largest delta component, which the mesh node's
  // scale undoes, so one step is that component / 32767: 1.2 um for ICT-FaceKit. Skinned
  // characters keep float deltas, since glTF ignores a skinned mesh node's transform.
  bool quantiseMorphs = false;
};
bool save_gltf(const Character& character, const std::filesystem::path& file, std::string* error,
               const GltfWriteOptions& options = {});

// Geometry helpers used by the importers.
// Least-squares sphere through points: centre and radius; false if degenerate.
bool fit_sphere(const glm::vec3* points, std::size_t count, glm::vec3& centre, float& radius);

}  // namespace vagus
