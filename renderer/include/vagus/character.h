// Character: a face mesh with its parts, materials, morph targets (expressions and identity
// modes), eyes and joints, in character space (metres, +Y up, +Z toward the viewer, +X to the
// character's left). Imported from ICT-FaceKit, glTF 2.0, or generated (the built-in head).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "vagus/anatomy.h"

namespace vagus {

// What a part of the mesh is; selects the shading model.
enum class MaterialKind : std::uint8_t {
  Skin,           // face, head and neck
  MouthSocket,
  GumsTongue,
  Teeth,
  Sclera,
  Iris,
  LacrimalFluid,  // the tear line
  EyeBlend,
  EyeOcclusion,
  Eyelashes,
  Generic,        // anything a glTF file brings that is none of the above
  Hair,           // an imported avatar's hair cards or hair cap: textured, alpha-tested or blended
  Eyeball,        // an imported avatar's textured eyeball (sclera and iris in one texture)
};

// glTF's alphaMode: OPAQUE, MASK (alpha-tested at alphaCutoff) or BLEND.
enum class AlphaMode : std::uint8_t { Opaque, Mask, Blend };

// A texture as a material uses it: which one, which UV set, and KHR_texture_transform
// (uv' = translate(offset) * rotate(rotation) * scale(scale) * uv, as the extension defines).
struct TextureSlot {
  int texture = -1;  // index into Character::textures, -1: none
  int texCoord = 0;  // TEXCOORD_n
  glm::vec2 offset{0.0f}, scale{1.0f};
  float rotation = 0.0f;  // radians
  bool present() const { return texture >= 0; }
};

struct Material {
  std::string name;
  MaterialKind kind = MaterialKind::Generic;
  glm::vec4 baseColour{0.8f, 0.8f, 0.8f, 1.0f};  // linear RGBA
  float roughness = 0.5f;
  float metallic = 0.0f;
  glm::vec3 emissive{0.0f};  // linear, times KHR_materials_emissive_strength
  AlphaMode alphaMode = AlphaMode::Opaque;
  float alphaCutoff = 0.5f;  // AlphaMode::Mask
  bool doubleSided = false;
  TextureSlot baseColourMap;         // sRGB
  TextureSlot normalMap;             // tangent space; normalScale scales its x and y
  float normalScale = 1.0f;
  TextureSlot occlusionMap;          // red channel; occlusionStrength blends it in
  float occlusionStrength = 1.0f;
  TextureSlot emissiveMap;           // sRGB
  TextureSlot metallicRoughnessMap;  // green: roughness, blue: metallic (linear)
  bool blended() const { return alphaMode == AlphaMode::Blend; }
};

struct Texture {
  int width = 0, height = 0, channels = 4;
  std::vector<std::uint8_t> pixels;  // row 0 first, 8 bits per channel, sRGB for colour
  // sRGB colour (a base colour or emissive map); false: linear data (normal, occlusion,
  // metallic-roughness), when only data slots use it.
  bool colour = true;
};

// A contiguous run of triangles drawn with one material.
struct Submesh {
  std::string name;          // "Face", "Eyeball left", ...
  int material = 0;          // index into Character::materials
  std::uint32_t firstIndex = 0, indexCount = 0;    // into Character::indices
  std::uint32_t firstVertex = 0, vertexCount = 0;  // the vertices its triangles use
};

// A morph target stored sparse: only the vertices it moves.
struct MorphTarget {
  std::string name;
  std::vector<std::uint32_t> vertices;  // ascending vertex indices
  std::vector<glm::vec3> deltas;        // position delta per listed vertex
};

struct Joint {
  std::string name;
  int parent = -1;
  glm::vec3 restTranslation{0.0f};
  glm::quat restRotation{1.0f, 0.0f, 0.0f, 0.0f};
  glm::vec3 restScale{1.0f};
  glm::mat4 inverseBind{1.0f};
};

struct Eye {
  glm::vec3 centre{0.0f};  // rotation centre fitted to the sclera
  float radius = 0.012f;
  std::uint32_t firstVertex = 0, vertexCount = 0;  // the eyeball (sclera + iris) vertices
};

// A VRM expression preset (VRM 0.x blendShapeMaster.blendShapeGroups' presetName, VRM 1.0
// expressions.preset's key: "joy"/"happy", "blink", "a", ...) and the morph targets it sets,
// by Character::expressions name, with their weight (0..1).
struct ExpressionPreset {
  std::string preset;
  std::vector<std::pair<std::string, float>> morphs;
};

struct Character {
  std::string name;    // "ict-facekit", "builtin-head", or the glTF file's stem
  std::string source;  // where it was loaded from
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
  std::vector<glm::vec2> uvs;
  std::vector<glm::vec2> uvs1;  // TEXCOORD_1: empty unless a material slot uses texCoord 1
  std::vector<std::uint32_t> indices;  // triangles
  std::vector<Submesh> submeshes;
  std::vector<Material> materials;
  std::vector<Texture> textures;
  std::vector<MorphTarget> expressions;  // ARKit-style names (browInnerUp_L, jawOpen, ...)
  std::vector<MorphTarget> identities;   // identity (PCA) modes, weights in FaceState::identity
  std::vector<Joint> joints;             // empty for ICT-FaceKit and the built-in head
  std::vector<glm::u16vec4> jointIndices;  // per vertex, when skinned
  std::vector<glm::vec4> jointWeights;     // per vertex, all eight influences summing to 1
  // Influences five to eight (glTF JOINTS_1/WEIGHTS_1): empty unless the file has them, else
  // per vertex like jointIndices (zero weights where a vertex has four or fewer).
  std::vector<glm::u16vec4> jointIndices1;
  std::vector<glm::vec4> jointWeights1;
  Eye leftEye, rightEye;
  std::uint32_t skinVertexCount = 0;  // vertices [0, skinVertexCount) are face/head/neck skin
  // UV seams: the last seamSources.size() vertices are copies, with their own UV, of vertex
  // seamSources[k]; they share its position, normal and deformation. Morph targets list only
  // the original vertices (for ICT-FaceKit, vertex i < 26,719 is ICT vertex i).
  std::vector<std::uint32_t> seamSources;
  // A VRM file's humanoid map: VRM bone name ("head", "leftUpperArm", ...) -> joints index.
  std::vector<std::pair<std::string, int>> humanoidBones;
  std::vector<ExpressionPreset> expressionPresets;  // a VRM file's expression presets
  // Joints by role, head, face region and landmarks (anatomy.h): filled by the loaders with
  // find_anatomy, never cached.
  Anatomy anatomy;
  // What an importer left out and why (a texture in a format it does not decode, an absent
  // image file, a bind it could not honour): the character loads without it, and tools show
  // these lines to the user.
  std::vector<std::string> importNotes;
  // A character pack's AU mapping (the mapping file format, rig.h), which default_au_mapping
  // then uses; empty: the built-in mapping. Set by load_character_pack, never cached.
  std::string auMapping;

  // The first seam copy; every vertex below it is an original.
  std::uint32_t seam_first() const {
    return static_cast<std::uint32_t>(positions.size() - seamSources.size());
  }

  // By name, else by the other spelling of its side: ICT-FaceKit and Vagus's mappings write
  // `eyeBlink_L`, Apple's ARKit list and the avatars exported with it (Ready Player Me, VRoid,
  // Avaturn) `eyeBlinkLeft`; either finds the other.
  int find_expression(const std::string& name) const {
    if (const int i = find_expression_exactly(name); i >= 0) return i;
    const auto ends = [&](const char* suffix) {
      const std::size_t n = std::char_traits<char>::length(suffix);
      return name.size() > n && name.compare(name.size() - n, n, suffix) == 0;
    };
    if (ends("_L")) return find_expression_exactly(name.substr(0, name.size() - 2) + "Left");
    if (ends("_R")) return find_expression_exactly(name.substr(0, name.size() - 2) + "Right");
    if (ends("Left")) return find_expression_exactly(name.substr(0, name.size() - 4) + "_L");
    if (ends("Right")) return find_expression_exactly(name.substr(0, name.size() - 5) + "_R");
    return -1;
  }
  int find_expression_exactly(const std::string& name) const {
    for (std::size_t i = 0; i < expressions.size(); ++i)
      if (expressions[i].name == name) return static_cast<int>(i);
    return -1;
  }
};

}  // namespace vagus
