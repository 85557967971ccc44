// The glTF reader's and writer's shared pieces (gltf_*.cpp; the API is vagus/character_io.h).
// A glTF file is untrusted input: every helper here that reads the model checks what it reads
// against its buffers and the limits of character_io.h before it allocates.
//
//   gltf_accessors.cpp  accessors and buffer views, bounds-checked; JSON nesting
//   gltf_images.cpp     tinygltf's and stb's implementation; the bounded image decoder
//   gltf_materials.cpp  material kinds by name, textures and materials
//   gltf_skin.cpp       the node hierarchy and every skin's joints in one list
//   gltf_morph.cpp      morph targets by name, kept sparse
//   gltf_read.cpp       load_gltf, load_gltf_memory: the model into a Character
//   gltf_write.cpp      save_gltf
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <tiny_gltf.h>

#include "vagus/character.h"

namespace vagus::gltf_detail {

// ------------------------------------------------------------------------------ Accessors

// Reads an accessor as floats (count x components), honouring strides, normalised integers
// and sparse substitution. Every size is checked before anything is allocated; false (and
// why) on anything out of bounds or beyond kMaxGltfAccessorElements.
bool read_floats(const tinygltf::Model& model, int accessorIndex, int components,
                 std::vector<float>& out, std::string* error);
// Index accessors: unsigned integers only (glTF 2.0, 3.7.2.1), read exactly.
bool read_indices(const tinygltf::Model& model, int accessorIndex, std::vector<std::uint32_t>& out,
                  std::string* error);
// `count` elements of `elementBytes` inside buffer view `viewIndex`, from `byteOffset`, `stride`
// apart (the view's byteStride, or packed): checked against the view and the view against its
// buffer, in arithmetic that cannot overflow. The first element's address, or nullptr and why.
const unsigned char* view_span(const tinygltf::Model& model, int viewIndex, std::size_t byteOffset,
                               std::size_t elementBytes, std::size_t count, bool packed,
                               std::size_t& stride, std::string& why);
// A float read from a file as an index below `limit`, or nothing (NaN, negative, too large).
std::optional<std::size_t> as_index(float v, std::size_t limit);
// The deepest nesting of arrays and objects in JSON text (strings skipped), stopping early
// past `limit`: checked before the JSON reader, which recurses, sees the text.
int json_depth(const unsigned char* p, std::size_t size, int limit);

// ------------------------------------------------------------------------------ Images

struct ImageBudget {
  const tinygltf::Model* model = nullptr;
  std::uint64_t decodedBytes = 0;  // RGBA8 bytes of the images decoded so far
  // Images left without pixels on purpose, and why: a format that is not decoded (KTX2,
  // WebP), an external file that is absent. Their textures are then unusable, not the file.
  std::map<int, std::string> undecoded;
};
// The bytes' image format when it is one Vagus recognises but does not decode ("KTX2",
// "WebP", ...), else nullptr.
const char* undecoded_format(const unsigned char* bytes, std::size_t size);
// tinygltf's image callback (`user`: an ImageBudget): the image's buffer view checked against
// its buffer (tinygltf 2.7 hands the view over unchecked), its dimensions read from the header
// and bounded before anything is decoded, then decoded to RGBA8.
bool load_image_bounded(tinygltf::Image* image, int index, std::string* err, std::string* warn,
                        int reqWidth, int reqHeight, const unsigned char* bytes, int size,
                        void* user);

// ------------------------------------------------------------------------------ Materials

const char* kind_name(MaterialKind k);
std::string lower(std::string s);
// One name's kind, or nothing when it says nothing (guess_material_kind tries several).
std::optional<MaterialKind> kind_by_name(const std::string& name);
// A line for Character::importNotes, within kMaxImportNotes.
void add_import_note(Character& c, std::string note);
// The model's textures (RGBA8 copies, within kMaxGltfImageBytes) and materials into `c`
// (every field of Material, KHR_texture_transform, KHR_materials_emissive_strength); a
// texture that cannot be used (see ImageBudget::undecoded) leaves its slots empty and a note.
// False and why when the textures exceed the budget.
bool read_textures_and_materials(const tinygltf::Model& model, const ImageBudget& images, Character& c,
                                 std::string& why);

// ------------------------------------------------------------------------------ Nodes, skin

struct NodeTree {
  std::vector<int> parent;       // per node, -1 for a root
  std::vector<glm::mat4> world;  // per node; a cycle (malformed) is cut where it closes
};
NodeTree node_tree(const tinygltf::Model& model);
// Every skin's joints into c.joints, parents first, once per node (skins may share joints);
// skinJointToCharacter[s][k] is the Character::joints index of skins[s].joints[k]. A shared
// joint keeps the first skin's inverse bind matrix; bindCorrection[s] takes skin s's bind
// space into the one the stored matrices expect (identity when they agree), and a vertex of
// skin s is moved by it before it is stored. False and why on a malformed skin.
bool read_skins(const tinygltf::Model& model, const NodeTree& nodes, Character& c,
                std::vector<std::vector<int>>& skinJointToCharacter, std::vector<glm::mat4>& bindCorrection,
                std::string& why);

// ------------------------------------------------------------------------------ Morph targets

// Morph targets (POSITION only) gathered by name across primitives and meshes.
struct MorphTargets {
  std::map<std::string, std::size_t> index;  // name -> entries
  std::vector<std::vector<std::pair<std::uint32_t, glm::vec3>>> entries;
  std::uint64_t deltas = 0;  // kept deltas, all targets (kMaxGltfMorphDeltas)

  // A primitive's targets over its `count` vertices from `base`, transformed by `xf`; false
  // and why on a target of another size or past kMaxGltfMorphDeltas.
  bool add(const tinygltf::Model& model, const tinygltf::Mesh& mesh,
           const tinygltf::Primitive& prim, std::size_t count, std::uint32_t base,
           const glm::mat4& xf, std::string& why);
  // Into c.expressions and c.identities (isIdentity per entry), vertices ascending, seam
  // copies left out (they follow their originals).
  void finish(const std::vector<char>& isIdentity, Character& c);
};
// A mesh's morph target names: mesh.extras.targetNames, else <mesh>_target<N>.
std::vector<std::string> target_names(const tinygltf::Mesh& mesh, std::size_t count);

// ------------------------------------------------------------------------------ VRM (gltf_vrm.cpp)

// VRM 0.x / 1.0 extensions: the humanoid map into c.humanoidBones, the expression presets into
// c.expressionPresets (after the morph targets are read); a VRM 0.x figure is turned to face
// +Z. False and why when the extension exceeds its limits.
bool read_vrm(const tinygltf::Model& model,
              const std::vector<std::vector<int>>& skinJointToCharacter, Character& c,
              std::string& why);

}  // namespace vagus::gltf_detail
