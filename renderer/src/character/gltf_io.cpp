// glTF 2.0 import and export through tinygltf (the one translation unit that holds its
// implementation, with stb_image / stb_image_write compiled static so they clash with nobody).
//
// Import: every triangle primitive of every mesh node of the default scene, merged into one
// Character (node transforms applied unless skinned; primitives that share a POSITION
// accessor share their vertices); morph targets by name (mesh.extras.targetNames), dense or
// sparse, kept sparse; materials (pbrMetallicRoughness), textures decoded to RGBA8; the first
// skin's joints, parents first. Vagus-specific data (material kinds, eyes, seams, identity
// modes) rides in "extras" and is optional: a foreign file gets guesses from names.
// Export: one mesh, one primitive per submesh, all sharing one set of vertex accessors and one
// set of sparse morph target accessors (expressions, then identities).
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <numeric>

#define GLM_ENABLE_EXPERIMENTAL
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/gtx/matrix_decompose.hpp>

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_INCLUDE_STB_IMAGE
#define TINYGLTF_NO_INCLUDE_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include "vagus/character_io.h"
#include "vagus/rig.h"

namespace vagus {
namespace fs = std::filesystem;
namespace {

// Morph deltas shorter than this (metres) are dropped when a dense target is made sparse.
constexpr float kGltfDeltaEpsilon = 1e-7f;

constexpr std::array<std::pair<MaterialKind, const char*>, 11> kKindNames{{
    {MaterialKind::Skin, "Skin"},
    {MaterialKind::MouthSocket, "MouthSocket"},
    {MaterialKind::GumsTongue, "GumsTongue"},
    {MaterialKind::Teeth, "Teeth"},
    {MaterialKind::Sclera, "Sclera"},
    {MaterialKind::Iris, "Iris"},
    {MaterialKind::LacrimalFluid, "LacrimalFluid"},
    {MaterialKind::EyeBlend, "EyeBlend"},
    {MaterialKind::EyeOcclusion, "EyeOcclusion"},
    {MaterialKind::Eyelashes, "Eyelashes"},
    {MaterialKind::Generic, "Generic"},
}};

const char* kind_name(MaterialKind k) {
  for (const auto& [kind, name] : kKindNames)
    if (kind == k) return name;
  return "Generic";
}

std::string lower(std::string s) {
  for (auto& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

// A foreign material's kind from its name.
MaterialKind guess_kind(const std::string& materialName) {
  const std::string n = lower(materialName);
  auto has = [&](const char* w) { return n.find(w) != std::string::npos; };
  if (has("sclera") || has("eyeball") || has("eye_white")) return MaterialKind::Sclera;
  if (has("iris") || has("pupil") || has("cornea")) return MaterialKind::Iris;
  if (has("lacrimal") || has("tear")) return MaterialKind::LacrimalFluid;
  if (has("occlusion")) return MaterialKind::EyeOcclusion;
  if (has("eyeblend") || has("eye_blend")) return MaterialKind::EyeBlend;
  if (has("lash")) return MaterialKind::Eyelashes;
  if (has("teeth") || has("tooth")) return MaterialKind::Teeth;
  if (has("gum") || has("tongue")) return MaterialKind::GumsTongue;
  if (has("mouth")) return MaterialKind::MouthSocket;
  if (has("skin") || has("face") || has("head") || has("body")) return MaterialKind::Skin;
  return MaterialKind::Generic;
}

MaterialKind kind_from(const tinygltf::Material& m) {
  if (m.extras.IsObject() && m.extras.Has("vagusKind") && m.extras.Get("vagusKind").IsString()) {
    const std::string k = m.extras.Get("vagusKind").Get<std::string>();
    for (const auto& [kind, name] : kKindNames)
      if (k == name) return kind;
  }
  return guess_kind(m.name);
}

// ------------------------------------------------------------------------------ Accessors

// Reads an accessor as floats (count x components), honouring strides, normalised integers
// and sparse substitution. False on anything out of bounds.
bool read_floats(const tinygltf::Model& model, int accessorIndex, int components,
                 std::vector<float>& out, std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = "accessor " + std::to_string(accessorIndex) + ": " + m;
    return false;
  };
  if (accessorIndex < 0 || static_cast<std::size_t>(accessorIndex) >= model.accessors.size())
    return fail("missing");
  const tinygltf::Accessor& a = model.accessors[static_cast<std::size_t>(accessorIndex)];
  if (tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type)) != components)
    return fail("unexpected type");
  const int csize = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.componentType));
  if (csize <= 0) return fail("bad component type");
  out.assign(a.count * static_cast<std::size_t>(components), 0.0f);
  auto convert = [&](const unsigned char* p, int ct, bool normalised) -> float {
    switch (ct) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float f;
        std::memcpy(&f, p, 4);
        return f;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalised ? *p / 255.0f : *p;
      case TINYGLTF_COMPONENT_TYPE_BYTE: {
        const auto v = static_cast<signed char>(*p);
        return normalised ? std::max(v / 127.0f, -1.0f) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        std::uint16_t v;
        std::memcpy(&v, p, 2);
        return normalised ? v / 65535.0f : v;
      }
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        std::int16_t v;
        std::memcpy(&v, p, 2);
        return normalised ? std::max(v / 32767.0f, -1.0f) : v;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        std::uint32_t v;
        std::memcpy(&v, p, 4);
        return static_cast<float>(v);
      }
      default: return 0.0f;
    }
  };
  auto view_span = [&](int viewIndex, std::size_t byteOffset, std::size_t elementBytes,
                       std::size_t count, std::size_t& stride, const unsigned char*& base) {
    if (viewIndex < 0 || static_cast<std::size_t>(viewIndex) >= model.bufferViews.size())
      return false;
    const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(viewIndex)];
    if (v.buffer < 0 || static_cast<std::size_t>(v.buffer) >= model.buffers.size()) return false;
    const auto& data = model.buffers[static_cast<std::size_t>(v.buffer)].data;
    stride = v.byteStride ? v.byteStride : elementBytes;
    const std::size_t start = v.byteOffset + byteOffset;
    const std::size_t need = count ? (count - 1) * stride + elementBytes : 0;
    if (start + need > data.size() || byteOffset + need > v.byteLength) return false;
    base = data.data() + start;
    return true;
  };
  const std::size_t elementBytes = static_cast<std::size_t>(csize * components);
  if (a.bufferView >= 0) {
    std::size_t stride = 0;
    const unsigned char* base = nullptr;
    if (!view_span(a.bufferView, a.byteOffset, elementBytes, a.count, stride, base))
      return fail("out of bounds");
    for (std::size_t i = 0; i < a.count; ++i)
      for (int k = 0; k < components; ++k)
        out[i * static_cast<std::size_t>(components) + static_cast<std::size_t>(k)] =
            convert(base + i * stride + static_cast<std::size_t>(k * csize), a.componentType,
                    a.normalized);
  }
  if (a.sparse.isSparse) {
    const std::size_t n = static_cast<std::size_t>(std::max(0, a.sparse.count));
    const int icsize =
        tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.sparse.indices.componentType));
    if (icsize <= 0) return fail("bad sparse index type");
    std::size_t istride = 0, vstride = 0;
    const unsigned char *ibase = nullptr, *vbase = nullptr;
    if (!view_span(a.sparse.indices.bufferView, static_cast<std::size_t>(a.sparse.indices.byteOffset),
                   static_cast<std::size_t>(icsize), n, istride, ibase) ||
        !view_span(a.sparse.values.bufferView, static_cast<std::size_t>(a.sparse.values.byteOffset),
                   elementBytes, n, vstride, vbase))
      return fail("sparse data out of bounds");
    istride = static_cast<std::size_t>(icsize);  // sparse indices are tightly packed
    vstride = elementBytes;
    for (std::size_t s = 0; s < n; ++s) {
      const auto index = static_cast<std::size_t>(
          convert(ibase + s * istride, a.sparse.indices.componentType, false));
      if (index >= a.count) return fail("sparse index out of range");
      for (int k = 0; k < components; ++k)
        out[index * static_cast<std::size_t>(components) + static_cast<std::size_t>(k)] =
            convert(vbase + s * vstride + static_cast<std::size_t>(k * csize), a.componentType,
                    a.normalized);
    }
  }
  return true;
}

bool read_indices(const tinygltf::Model& model, int accessorIndex, std::vector<std::uint32_t>& out,
                  std::string* error) {
  std::vector<float> f;
  if (accessorIndex < 0 || static_cast<std::size_t>(accessorIndex) >= model.accessors.size()) {
    if (error) *error = "index accessor missing";
    return false;
  }
  // Index values up to 2^24 are exact in a float; read integer types directly beyond that.
  const tinygltf::Accessor& a = model.accessors[static_cast<std::size_t>(accessorIndex)];
  if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT && a.bufferView >= 0 &&
      !a.sparse.isSparse) {
    if (static_cast<std::size_t>(a.bufferView) >= model.bufferViews.size()) {
      if (error) *error = "index buffer view missing";
      return false;
    }
    const auto& v = model.bufferViews[static_cast<std::size_t>(a.bufferView)];
    if (v.buffer < 0 || static_cast<std::size_t>(v.buffer) >= model.buffers.size()) {
      if (error) *error = "index buffer missing";
      return false;
    }
    const auto& data = model.buffers[static_cast<std::size_t>(v.buffer)].data;
    const std::size_t stride = v.byteStride ? v.byteStride : 4;
    const std::size_t start = v.byteOffset + a.byteOffset;
    if (a.count && start + (a.count - 1) * stride + 4 > data.size()) {
      if (error) *error = "index accessor out of bounds";
      return false;
    }
    out.resize(a.count);
    for (std::size_t i = 0; i < a.count; ++i) std::memcpy(&out[i], data.data() + start + i * stride, 4);
    return true;
  }
  if (!read_floats(model, accessorIndex, 1, f, error)) return false;
  out.resize(f.size());
  for (std::size_t i = 0; i < f.size(); ++i) out[i] = static_cast<std::uint32_t>(f[i]);
  return true;
}

glm::mat4 node_local(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) {
    glm::dmat4 m;
    std::memcpy(glm::value_ptr(m), n.matrix.data(), sizeof(double) * 16);
    return glm::mat4(m);
  }
  glm::mat4 t(1.0f), r(1.0f), s(1.0f);
  if (n.translation.size() == 3)
    t = glm::translate(glm::mat4(1.0f), glm::vec3(static_cast<float>(n.translation[0]),
                                                  static_cast<float>(n.translation[1]),
                                                  static_cast<float>(n.translation[2])));
  if (n.rotation.size() == 4)
    r = glm::mat4_cast(glm::quat(static_cast<float>(n.rotation[3]), static_cast<float>(n.rotation[0]),
                                 static_cast<float>(n.rotation[1]), static_cast<float>(n.rotation[2])));
  if (n.scale.size() == 3)
    s = glm::scale(glm::mat4(1.0f), glm::vec3(static_cast<float>(n.scale[0]),
                                              static_cast<float>(n.scale[1]),
                                              static_cast<float>(n.scale[2])));
  return t * r * s;
}

void decompose(const glm::mat4& m, glm::vec3& t, glm::quat& r, glm::vec3& s) {
  glm::vec3 skew;
  glm::vec4 perspective;
  if (!glm::decompose(m, s, r, t, skew, perspective)) {
    t = glm::vec3(m[3]);
    r = glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
    s = glm::vec3(1.0f);
  }
}

std::vector<std::string> target_names(const tinygltf::Mesh& mesh, std::size_t count) {
  std::vector<std::string> names(count);
  const tinygltf::Value* list = nullptr;
  if (mesh.extras.IsObject() && mesh.extras.Has("targetNames"))
    list = &mesh.extras.Get("targetNames");
  for (std::size_t i = 0; i < count; ++i) {
    if (list && list->IsArray() && i < list->ArrayLen() && list->Get(static_cast<int>(i)).IsString())
      names[i] = list->Get(static_cast<int>(i)).Get<std::string>();
    else
      names[i] = mesh.name + "_target" + std::to_string(i);
  }
  return names;
}

}  // namespace

// ------------------------------------------------------------------------------------ Import

std::optional<Character> load_gltf(const fs::path& file, std::string* error) {
  auto fail = [&](const std::string& m) -> std::optional<Character> {
    if (error) *error = "glTF " + file.string() + ": " + m;
    return std::nullopt;
  };
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  const bool binary = lower(file.extension().string()) == ".glb";
  const bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, file.string())
                         : loader.LoadASCIIFromFile(&model, &err, &warn, file.string());
  if (!ok) return fail(err.empty() ? "cannot load" : err);

  Character c;
  c.name = file.stem().string();
  c.source = file.string();

  // Textures and materials.
  for (const auto& tex : model.textures) {
    Texture t;
    if (tex.source >= 0 && static_cast<std::size_t>(tex.source) < model.images.size()) {
      const tinygltf::Image& img = model.images[static_cast<std::size_t>(tex.source)];
      if (img.width > 0 && img.height > 0 && img.bits == 8 && img.component >= 1 &&
          img.component <= 4 &&
          img.image.size() >= static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) *
                                  static_cast<std::size_t>(img.component)) {
        t.width = img.width;
        t.height = img.height;
        t.channels = 4;
        const std::size_t pixels = static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
        t.pixels.resize(pixels * 4);
        for (std::size_t p = 0; p < pixels; ++p) {
          const unsigned char* s = img.image.data() + p * static_cast<std::size_t>(img.component);
          const bool grey = img.component < 3;
          t.pixels[p * 4 + 0] = s[0];
          t.pixels[p * 4 + 1] = grey ? s[0] : s[1];
          t.pixels[p * 4 + 2] = grey ? s[0] : s[2];
          t.pixels[p * 4 + 3] = img.component == 4 ? s[3] : img.component == 2 ? s[1] : 255;
        }
      }
    }
    c.textures.push_back(std::move(t));
  }
  for (const auto& m : model.materials) {
    Material mat;
    mat.name = m.name;
    mat.kind = kind_from(m);
    const auto& pbr = m.pbrMetallicRoughness;
    if (pbr.baseColorFactor.size() == 4)
      mat.baseColour = glm::vec4(static_cast<float>(pbr.baseColorFactor[0]),
                                 static_cast<float>(pbr.baseColorFactor[1]),
                                 static_cast<float>(pbr.baseColorFactor[2]),
                                 static_cast<float>(pbr.baseColorFactor[3]));
    mat.roughness = static_cast<float>(pbr.roughnessFactor);
    mat.metallic = static_cast<float>(pbr.metallicFactor);
    if (pbr.baseColorTexture.index >= 0 &&
        static_cast<std::size_t>(pbr.baseColorTexture.index) < c.textures.size())
      mat.baseColourTexture = pbr.baseColorTexture.index;
    mat.alphaBlend = m.alphaMode == "BLEND";
    c.materials.push_back(mat);
  }
  const int defaultMaterial = static_cast<int>(c.materials.size());
  bool needDefaultMaterial = false;

  // Skin: the first one; joints ordered parents first.
  std::vector<int> nodeParent(model.nodes.size(), -1);
  for (std::size_t i = 0; i < model.nodes.size(); ++i)
    for (int ch : model.nodes[i].children)
      if (ch >= 0 && static_cast<std::size_t>(ch) < model.nodes.size())
        nodeParent[static_cast<std::size_t>(ch)] = static_cast<int>(i);
  std::vector<glm::mat4> nodeWorld(model.nodes.size(), glm::mat4(1.0f));
  std::vector<int> visit(model.nodes.size(), 0);
  std::function<glm::mat4(int)> world_of = [&](int n) -> glm::mat4 {
    const auto i = static_cast<std::size_t>(n);
    if (visit[i] == 2) return nodeWorld[i];
    if (visit[i] == 1) return glm::mat4(1.0f);  // a cycle: malformed, treat as root
    visit[i] = 1;
    const glm::mat4 parent = nodeParent[i] >= 0 ? world_of(nodeParent[i]) : glm::mat4(1.0f);
    nodeWorld[i] = parent * node_local(model.nodes[i]);
    visit[i] = 2;
    return nodeWorld[i];
  };
  for (std::size_t i = 0; i < model.nodes.size(); ++i) world_of(static_cast<int>(i));

  std::vector<int> skinJointToCharacter;  // skin.joints[k] -> Character::joints index
  if (!model.skins.empty()) {
    const tinygltf::Skin& skin = model.skins.front();
    std::vector<glm::mat4> inverseBind(skin.joints.size(), glm::mat4(1.0f));
    if (skin.inverseBindMatrices >= 0) {
      std::vector<float> ibm;
      if (!read_floats(model, skin.inverseBindMatrices, 16, ibm, &err)) return fail(err);
      for (std::size_t k = 0; k < skin.joints.size() && (k + 1) * 16 <= ibm.size(); ++k)
        inverseBind[k] = glm::make_mat4(ibm.data() + k * 16);
    }
    std::map<int, std::size_t> nodeToSkin;
    for (std::size_t k = 0; k < skin.joints.size(); ++k) {
      if (skin.joints[k] < 0 || static_cast<std::size_t>(skin.joints[k]) >= model.nodes.size())
        return fail("skin joint out of range");
      nodeToSkin[skin.joints[k]] = k;
    }
    auto joint_parent = [&](int node) {
      for (int p = nodeParent[static_cast<std::size_t>(node)]; p >= 0;
           p = nodeParent[static_cast<std::size_t>(p)])
        if (nodeToSkin.count(p)) return p;
      return -1;
    };
    // Depth-first order so that a parent always precedes its children.
    std::vector<std::size_t> order;
    std::vector<char> placed(skin.joints.size(), 0);
    std::function<void(std::size_t)> place = [&](std::size_t k) {
      if (placed[k]) return;
      placed[k] = 1;
      const int p = joint_parent(skin.joints[k]);
      if (p >= 0) place(nodeToSkin[p]);
      order.push_back(k);
    };
    for (std::size_t k = 0; k < skin.joints.size(); ++k) place(k);
    skinJointToCharacter.assign(skin.joints.size(), -1);
    for (std::size_t o = 0; o < order.size(); ++o) skinJointToCharacter[order[o]] = static_cast<int>(o);
    for (std::size_t k : order) {
      const int node = skin.joints[k];
      const tinygltf::Node& n = model.nodes[static_cast<std::size_t>(node)];
      Joint j;
      j.name = n.name.empty() ? "joint" + std::to_string(node) : n.name;
      const int p = joint_parent(node);
      j.parent = p >= 0 ? skinJointToCharacter[nodeToSkin[p]] : -1;
      // A root joint carries the transforms of its non-joint ancestors.
      const glm::mat4 local =
          p >= 0 ? glm::inverse(nodeWorld[static_cast<std::size_t>(p)]) * nodeWorld[static_cast<std::size_t>(node)]
                 : nodeWorld[static_cast<std::size_t>(node)];
      decompose(local, j.restTranslation, j.restRotation, j.restScale);
      j.inverseBind = inverseBind[k];
      c.joints.push_back(j);
    }
  }

  // Mesh nodes of the scene (or every node when there is no scene).
  std::vector<int> meshNodes;
  {
    std::vector<int> stack;
    const int scene = model.defaultScene >= 0 ? model.defaultScene : (model.scenes.empty() ? -1 : 0);
    if (scene >= 0 && static_cast<std::size_t>(scene) < model.scenes.size())
      stack = model.scenes[static_cast<std::size_t>(scene)].nodes;
    else
      for (std::size_t i = 0; i < model.nodes.size(); ++i)
        if (nodeParent[i] < 0) stack.push_back(static_cast<int>(i));
    std::vector<char> seen(model.nodes.size(), 0);
    while (!stack.empty()) {
      const int n = stack.back();
      stack.pop_back();
      if (n < 0 || static_cast<std::size_t>(n) >= model.nodes.size() || seen[static_cast<std::size_t>(n)]) continue;
      seen[static_cast<std::size_t>(n)] = 1;
      if (model.nodes[static_cast<std::size_t>(n)].mesh >= 0) meshNodes.push_back(n);
      for (int ch : model.nodes[static_cast<std::size_t>(n)].children) stack.push_back(ch);
    }
    std::sort(meshNodes.begin(), meshNodes.end());
  }

  std::map<std::pair<int, int>, std::uint32_t> sharedBase;  // (node, POSITION accessor) -> base
  std::map<std::string, std::size_t> targetIndex;
  std::vector<std::vector<std::pair<std::uint32_t, glm::vec3>>> targetEntries;
  std::vector<char> vagusIdentity;
  bool hasNormals = true;
  const tinygltf::Value* vagusExtras = nullptr;

  for (int nodeIdx : meshNodes) {
    const tinygltf::Node& node = model.nodes[static_cast<std::size_t>(nodeIdx)];
    if (static_cast<std::size_t>(node.mesh) >= model.meshes.size()) return fail("mesh index out of range");
    const tinygltf::Mesh& mesh = model.meshes[static_cast<std::size_t>(node.mesh)];
    if (mesh.extras.IsObject() && mesh.extras.Has("vagus")) vagusExtras = &mesh.extras.Get("vagus");
    const bool skinned = node.skin >= 0 && !c.joints.empty();
    // glTF: a skinned mesh ignores its node's transform (the joints place it).
    const glm::mat4 xf = skinned ? glm::mat4(1.0f) : nodeWorld[static_cast<std::size_t>(nodeIdx)];
    const glm::mat3 nxf = glm::transpose(glm::inverse(glm::mat3(xf)));
    for (const auto& prim : mesh.primitives) {
      if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;
      auto pos = prim.attributes.find("POSITION");
      if (pos == prim.attributes.end()) continue;
      auto [it, fresh] = sharedBase.try_emplace({nodeIdx, pos->second}, 0u);
      std::uint32_t base = it->second;
      std::size_t count = model.accessors[static_cast<std::size_t>(pos->second)].count;
      if (fresh) {
        base = static_cast<std::uint32_t>(c.positions.size());
        it->second = base;
        std::vector<float> p, n, uv, jw, ji;
        if (!read_floats(model, pos->second, 3, p, &err)) return fail(err);
        count = p.size() / 3;
        for (std::size_t i = 0; i < count; ++i)
          c.positions.push_back(glm::vec3(xf * glm::vec4(p[3 * i], p[3 * i + 1], p[3 * i + 2], 1.0f)));
        if (auto a = prim.attributes.find("NORMAL"); a != prim.attributes.end() &&
                                                      read_floats(model, a->second, 3, n, &err) &&
                                                      n.size() == 3 * count) {
          for (std::size_t i = 0; i < count; ++i) {
            const glm::vec3 v = nxf * glm::vec3(n[3 * i], n[3 * i + 1], n[3 * i + 2]);
            const float len = glm::length(v);
            c.normals.push_back(len > 0.0f ? v / len : glm::vec3(0.0f, 0.0f, 1.0f));
          }
        } else {
          hasNormals = false;
          c.normals.resize(c.positions.size(), glm::vec3(0.0f, 0.0f, 1.0f));
        }
        if (auto a = prim.attributes.find("TEXCOORD_0"); a != prim.attributes.end() &&
                                                          read_floats(model, a->second, 2, uv, &err) &&
                                                          uv.size() == 2 * count) {
          for (std::size_t i = 0; i < count; ++i) c.uvs.emplace_back(uv[2 * i], uv[2 * i + 1]);
        } else {
          c.uvs.resize(c.positions.size(), glm::vec2(0.0f));
        }
        const bool skinData = skinned && prim.attributes.count("JOINTS_0") && prim.attributes.count("WEIGHTS_0") &&
                              read_floats(model, prim.attributes.at("JOINTS_0"), 4, ji, &err) &&
                              read_floats(model, prim.attributes.at("WEIGHTS_0"), 4, jw, &err) &&
                              ji.size() == 4 * count && jw.size() == 4 * count;
        if (!c.joints.empty()) {
          c.jointIndices.resize(base, glm::u16vec4(0));
          c.jointWeights.resize(base, glm::vec4(0.0f));
          for (std::size_t i = 0; i < count; ++i) {
            glm::u16vec4 j(0);
            glm::vec4 w(0.0f);
            if (skinData)
              for (int k = 0; k < 4; ++k) {
                const auto sj = static_cast<std::size_t>(ji[4 * i + static_cast<std::size_t>(k)]);
                if (sj < skinJointToCharacter.size()) {
                  j[k] = static_cast<std::uint16_t>(skinJointToCharacter[sj]);
                  w[k] = jw[4 * i + static_cast<std::size_t>(k)];
                }
              }
            c.jointIndices.push_back(j);
            c.jointWeights.push_back(w);
          }
        }
        // Morph targets (POSITION only), by name across primitives and meshes.
        const auto names = target_names(mesh, prim.targets.size());
        for (std::size_t t = 0; t < prim.targets.size(); ++t) {
          auto tp = prim.targets[t].find("POSITION");
          if (tp == prim.targets[t].end()) continue;
          std::vector<float> d;
          if (!read_floats(model, tp->second, 3, d, &err)) return fail(err);
          if (d.size() != 3 * count) return fail("morph target size differs from POSITION");
          auto [ti, added] = targetIndex.try_emplace(names[t], targetEntries.size());
          if (added) targetEntries.emplace_back();
          auto& entries = targetEntries[ti->second];
          const glm::mat3 lxf(xf);
          for (std::size_t i = 0; i < count; ++i) {
            const glm::vec3 v = lxf * glm::vec3(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
            if (glm::dot(v, v) > kGltfDeltaEpsilon * kGltfDeltaEpsilon)
              entries.emplace_back(base + static_cast<std::uint32_t>(i), v);
          }
        }
      }
      // Triangles.
      const std::uint32_t firstIndex = static_cast<std::uint32_t>(c.indices.size());
      std::vector<std::uint32_t> idx;
      if (prim.indices >= 0) {
        if (!read_indices(model, prim.indices, idx, &err)) return fail(err);
      } else {
        idx.resize(count);
        std::iota(idx.begin(), idx.end(), 0u);
      }
      idx.resize(idx.size() / 3 * 3);
      std::uint32_t lo = UINT32_MAX, hi = 0;
      for (std::uint32_t i : idx) {
        if (i >= count) return fail("vertex index out of range");
        c.indices.push_back(base + i);
        lo = std::min(lo, base + i);
        hi = std::max(hi, base + i);
      }
      Submesh s;
      s.name = mesh.name.empty() ? "mesh" + std::to_string(node.mesh) : mesh.name;
      if (prim.material >= 0 && static_cast<std::size_t>(prim.material) < model.materials.size()) {
        s.material = prim.material;
        if (!model.materials[static_cast<std::size_t>(prim.material)].name.empty())
          s.name = model.materials[static_cast<std::size_t>(prim.material)].name;
      } else {
        s.material = defaultMaterial;
        needDefaultMaterial = true;
      }
      if (prim.extras.IsObject() && prim.extras.Has("name") && prim.extras.Get("name").IsString())
        s.name = prim.extras.Get("name").Get<std::string>();
      s.firstIndex = firstIndex;
      s.indexCount = static_cast<std::uint32_t>(idx.size());
      s.firstVertex = idx.empty() ? base : lo;
      s.vertexCount = idx.empty() ? 0 : hi - lo + 1;
      c.submeshes.push_back(s);
    }
  }
  if (c.positions.empty()) return fail("no triangle mesh in the default scene");
  if (needDefaultMaterial) {
    Material m;
    m.name = "default";
    c.materials.push_back(m);
  }

  // Vagus extras: seams, identity targets, eyes, skin range.
  std::vector<char> isIdentity(targetEntries.size(), 0);
  if (vagusExtras && vagusExtras->IsObject()) {
    const tinygltf::Value& v = *vagusExtras;
    if (v.Has("seamSources") && v.Get("seamSources").IsArray()) {
      const auto& a = v.Get("seamSources");
      const std::size_t n = a.ArrayLen();
      if (n < c.positions.size()) {
        const std::size_t first = c.positions.size() - n;
        for (std::size_t k = 0; k < n; ++k) {
          const int s = a.Get(static_cast<int>(k)).GetNumberAsInt();
          if (s < 0 || static_cast<std::size_t>(s) >= first) {
            c.seamSources.clear();
            break;
          }
          c.seamSources.push_back(static_cast<std::uint32_t>(s));
        }
      }
    }
    if (v.Has("identityTargets") && v.Get("identityTargets").IsArray()) {
      const auto& a = v.Get("identityTargets");
      for (std::size_t k = 0; k < a.ArrayLen(); ++k) {
        const auto it = targetIndex.find(a.Get(static_cast<int>(k)).IsString()
                                             ? a.Get(static_cast<int>(k)).Get<std::string>()
                                             : std::string());
        if (it != targetIndex.end()) isIdentity[it->second] = 1;
      }
    }
    if (v.Has("skinVertexCount") && v.Get("skinVertexCount").IsNumber())
      c.skinVertexCount = static_cast<std::uint32_t>(
          std::clamp(v.Get("skinVertexCount").GetNumberAsInt(), 0, static_cast<int>(c.positions.size())));
    if (v.Has("name") && v.Get("name").IsString()) c.name = v.Get("name").Get<std::string>();
  }
  std::vector<std::pair<std::string, std::size_t>> byIndex(targetIndex.begin(), targetIndex.end());
  std::sort(byIndex.begin(), byIndex.end(), [](auto& a, auto& b) { return a.second < b.second; });
  const std::uint32_t originals = c.seam_first();
  for (const auto& [name, ti] : byIndex) {
    MorphTarget t;
    t.name = name;
    auto& entries = targetEntries[ti];
    std::sort(entries.begin(), entries.end(), [](auto& a, auto& b) { return a.first < b.first; });
    for (const auto& [vtx, d] : entries) {
      if (vtx >= originals) continue;  // seam copies follow their originals
      if (!t.vertices.empty() && t.vertices.back() == vtx) continue;
      t.vertices.push_back(vtx);
      t.deltas.push_back(d);
    }
    (isIdentity[ti] ? c.identities : c.expressions).push_back(std::move(t));
  }

  // Eyes: fitted to the sclera submeshes, the one at +X being the character's left.
  std::vector<const Submesh*> scleras;
  for (const auto& s : c.submeshes)
    if (c.materials[static_cast<std::size_t>(s.material)].kind == MaterialKind::Sclera) scleras.push_back(&s);
  for (const Submesh* s : scleras) {
    std::vector<glm::vec3> pts;
    std::vector<char> used(c.positions.size(), 0);
    std::uint32_t lo = UINT32_MAX, hi = 0;
    for (std::uint32_t k = s->firstIndex; k < s->firstIndex + s->indexCount; ++k) {
      std::uint32_t v = c.indices[k];
      if (v >= originals) v = c.seamSources[v - originals];
      if (!used[v]) {
        used[v] = 1;
        pts.push_back(c.positions[v]);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    Eye e;
    if (!fit_sphere(pts.data(), pts.size(), e.centre, e.radius)) continue;
    e.firstVertex = lo;
    e.vertexCount = hi - lo + 1;
    // An iris submesh right after the sclera belongs to the same eyeball.
    const auto next = static_cast<std::size_t>(s - c.submeshes.data()) + 1;
    if (next < c.submeshes.size() &&
        c.materials[static_cast<std::size_t>(c.submeshes[next].material)].kind == MaterialKind::Iris) {
      const Submesh& iris = c.submeshes[next];
      for (std::uint32_t k = iris.firstIndex; k < iris.firstIndex + iris.indexCount; ++k) {
        std::uint32_t v = c.indices[k];
        if (v >= originals) v = c.seamSources[v - originals];
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      e.firstVertex = lo;
      e.vertexCount = hi - lo + 1;
    }
    (e.centre.x >= 0.0f ? c.leftEye : c.rightEye) = e;
  }
  if (c.skinVertexCount == 0 && !c.submeshes.empty() &&
      c.materials[static_cast<std::size_t>(c.submeshes.front().material)].kind == MaterialKind::Skin)
    c.skinVertexCount = std::min(originals, c.submeshes.front().firstVertex + c.submeshes.front().vertexCount);
  if (!hasNormals) compute_smooth_normals(c.positions, c.indices, c.seamSources, c.normals);
  return c;
}

// ------------------------------------------------------------------------------------ Export

namespace {

struct GltfWriter {
  tinygltf::Model model;
  std::vector<unsigned char>& data() { return model.buffers[0].data; }

  GltfWriter() { model.buffers.emplace_back(); }

  int view(const void* bytes, std::size_t size, int target) {
    while (data().size() % 4) data().push_back(0);  // keep every view 4-byte aligned
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = data().size();
    v.byteLength = size;
    v.target = target;
    const auto* b = static_cast<const unsigned char*>(bytes);
    data().insert(data().end(), b, b + size);
    model.bufferViews.push_back(v);
    return static_cast<int>(model.bufferViews.size()) - 1;
  }
  int accessor(int bufferView, int componentType, int type, std::size_t count) {
    tinygltf::Accessor a;
    a.bufferView = bufferView;
    a.componentType = componentType;
    a.type = type;
    a.count = count;
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size()) - 1;
  }
  int vec3s(const std::vector<glm::vec3>& v, bool minMax) {
    const int a = accessor(view(v.data(), v.size() * sizeof(glm::vec3), TINYGLTF_TARGET_ARRAY_BUFFER),
                           TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, v.size());
    if (minMax) set_min_max(a, v);
    return a;
  }
  void set_min_max(int accessorIndex, const std::vector<glm::vec3>& v) {
    glm::vec3 lo(v.empty() ? 0.0f : 1e30f), hi(v.empty() ? 0.0f : -1e30f);
    for (const auto& p : v) {
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
    }
    auto& a = model.accessors[static_cast<std::size_t>(accessorIndex)];
    a.minValues = {lo.x, lo.y, lo.z};
    a.maxValues = {hi.x, hi.y, hi.z};
  }
  // A morph target as a sparse accessor over `count` vertices (no base buffer view: zeros).
  int sparse_target(const MorphTarget& t, std::size_t count,
                    const std::vector<std::vector<std::uint32_t>>& copiesOf) {
    std::vector<std::pair<std::uint32_t, glm::vec3>> entries;
    for (std::size_t i = 0; i < t.vertices.size() && i < t.deltas.size(); ++i) {
      entries.emplace_back(t.vertices[i], t.deltas[i]);
      if (t.vertices[i] < copiesOf.size())
        for (std::uint32_t copy : copiesOf[t.vertices[i]]) entries.emplace_back(copy, t.deltas[i]);
    }
    std::sort(entries.begin(), entries.end(), [](auto& a, auto& b) { return a.first < b.first; });
    std::vector<std::uint32_t> idx;
    std::vector<glm::vec3> val;
    for (const auto& [i, d] : entries) {
      idx.push_back(i);
      val.push_back(d);
    }
    const int a = accessor(-1, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, count);
    auto& acc = model.accessors[static_cast<std::size_t>(a)];
    set_min_max(a, val.empty() ? std::vector<glm::vec3>{glm::vec3(0.0f)} : val);
    if (!idx.empty()) {
      acc.sparse.isSparse = true;
      acc.sparse.count = static_cast<int>(idx.size());
      acc.sparse.indices.bufferView = view(idx.data(), idx.size() * 4, 0);
      acc.sparse.indices.byteOffset = 0;
      acc.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
      acc.sparse.values.bufferView = view(val.data(), val.size() * sizeof(glm::vec3), 0);
      acc.sparse.values.byteOffset = 0;
    } else {
      // A target that moves nothing still needs data: one explicit zero vector per vertex
      // would be wasteful, so point at a single zero delta through sparse with count 1.
      const std::uint32_t zeroIndex = 0;
      const glm::vec3 zero(0.0f);
      acc.sparse.isSparse = true;
      acc.sparse.count = 1;
      acc.sparse.indices.bufferView = view(&zeroIndex, 4, 0);
      acc.sparse.indices.byteOffset = 0;
      acc.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
      acc.sparse.values.bufferView = view(&zero, sizeof zero, 0);
      acc.sparse.values.byteOffset = 0;
    }
    return a;
  }
};

}  // namespace

bool save_gltf(const Character& c, const fs::path& file, std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = "glTF export " + file.string() + ": " + m;
    return false;
  };
  if (c.positions.empty()) return fail("empty character");
  const std::size_t n = c.positions.size();
  const std::uint32_t originals = c.seam_first();
  GltfWriter w;
  tinygltf::Model& m = w.model;
  m.asset.version = "2.0";
  m.asset.generator = "Vagus";

  std::vector<std::vector<std::uint32_t>> copiesOf(originals);
  for (std::size_t k = 0; k < c.seamSources.size(); ++k)
    copiesOf[c.seamSources[k]].push_back(originals + static_cast<std::uint32_t>(k));

  const int pos = w.vec3s(c.positions, true);
  std::vector<glm::vec3> normals = c.normals;
  normals.resize(n, glm::vec3(0.0f, 0.0f, 1.0f));
  const int nrm = w.vec3s(normals, false);
  std::vector<glm::vec2> uvs = c.uvs;
  uvs.resize(n, glm::vec2(0.0f));
  const int uv = w.accessor(w.view(uvs.data(), uvs.size() * sizeof(glm::vec2), TINYGLTF_TARGET_ARRAY_BUFFER),
                            TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, n);
  const bool skinned = !c.joints.empty() && c.jointIndices.size() == n && c.jointWeights.size() == n;
  int joints = -1, weights = -1;
  if (skinned) {
    joints = w.accessor(w.view(c.jointIndices.data(), n * sizeof(glm::u16vec4), TINYGLTF_TARGET_ARRAY_BUFFER),
                        TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, n);
    weights = w.accessor(w.view(c.jointWeights.data(), n * sizeof(glm::vec4), TINYGLTF_TARGET_ARRAY_BUFFER),
                         TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, n);
  }
  std::vector<int> targets;
  tinygltf::Value::Array names, identityNames;
  for (const auto& t : c.expressions) {
    targets.push_back(w.sparse_target(t, n, copiesOf));
    names.emplace_back(t.name);
  }
  for (const auto& t : c.identities) {
    targets.push_back(w.sparse_target(t, n, copiesOf));
    names.emplace_back(t.name);
    identityNames.emplace_back(t.name);
  }

  // Textures (PNG, embedded) and materials.
  for (const auto& t : c.textures) {
    tinygltf::Image img;
    const bool valid = t.width > 0 && t.height > 0 && t.channels >= 1 && t.channels <= 4 &&
                       t.pixels.size() == static_cast<std::size_t>(t.width) *
                                              static_cast<std::size_t>(t.height) *
                                              static_cast<std::size_t>(t.channels);
    // A texture whose pixels do not match its size is written as one white pixel, keeping the
    // material's texture indices valid.
    img.width = valid ? t.width : 1;
    img.height = valid ? t.height : 1;
    img.component = valid ? t.channels : 4;
    img.bits = 8;
    img.pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    img.image = valid ? t.pixels : std::vector<unsigned char>{255, 255, 255, 255};
    img.mimeType = "image/png";
    m.images.push_back(std::move(img));
    tinygltf::Texture tex;
    tex.source = static_cast<int>(m.images.size()) - 1;
    m.textures.push_back(tex);
  }
  for (const auto& mat : c.materials) {
    tinygltf::Material g;
    g.name = mat.name;
    g.pbrMetallicRoughness.baseColorFactor = {mat.baseColour.r, mat.baseColour.g, mat.baseColour.b,
                                              mat.baseColour.a};
    g.pbrMetallicRoughness.roughnessFactor = mat.roughness;
    g.pbrMetallicRoughness.metallicFactor = mat.metallic;
    if (mat.baseColourTexture >= 0 && static_cast<std::size_t>(mat.baseColourTexture) < c.textures.size())
      g.pbrMetallicRoughness.baseColorTexture.index = mat.baseColourTexture;
    g.alphaMode = mat.alphaBlend ? "BLEND" : "OPAQUE";
    tinygltf::Value::Object extras;
    extras["vagusKind"] = tinygltf::Value(std::string(kind_name(mat.kind)));
    g.extras = tinygltf::Value(std::move(extras));
    m.materials.push_back(std::move(g));
  }

  tinygltf::Mesh mesh;
  mesh.name = c.name;
  auto add_primitive = [&](std::uint32_t first, std::uint32_t count, int material, const std::string& name) {
    tinygltf::Primitive p;
    p.mode = TINYGLTF_MODE_TRIANGLES;
    p.attributes["POSITION"] = pos;
    p.attributes["NORMAL"] = nrm;
    p.attributes["TEXCOORD_0"] = uv;
    if (skinned) {
      p.attributes["JOINTS_0"] = joints;
      p.attributes["WEIGHTS_0"] = weights;
    }
    p.indices = w.accessor(w.view(c.indices.data() + first, count * 4u, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                           TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, count);
    p.material = material >= 0 && static_cast<std::size_t>(material) < c.materials.size() ? material : -1;
    for (int t : targets) p.targets.push_back({{"POSITION", t}});
    tinygltf::Value::Object extras;
    extras["name"] = tinygltf::Value(name);
    p.extras = tinygltf::Value(std::move(extras));
    mesh.primitives.push_back(std::move(p));
  };
  if (c.submeshes.empty()) {
    add_primitive(0, static_cast<std::uint32_t>(c.indices.size()), 0, c.name);
  }
  for (const auto& s : c.submeshes) {
    if (s.firstIndex + static_cast<std::uint64_t>(s.indexCount) > c.indices.size()) return fail("bad submesh");
    add_primitive(s.firstIndex, s.indexCount, s.material, s.name);
  }
  tinygltf::Value::Object extras, vagus;
  extras["targetNames"] = tinygltf::Value(std::move(names));
  vagus["name"] = tinygltf::Value(c.name);
  vagus["identityTargets"] = tinygltf::Value(std::move(identityNames));
  vagus["skinVertexCount"] = tinygltf::Value(static_cast<int>(c.skinVertexCount));
  {
    tinygltf::Value::Array seams;
    for (std::uint32_t s : c.seamSources) seams.emplace_back(static_cast<int>(s));
    vagus["seamSources"] = tinygltf::Value(std::move(seams));
  }
  extras["vagus"] = tinygltf::Value(std::move(vagus));
  mesh.extras = tinygltf::Value(std::move(extras));
  mesh.weights.assign(targets.size(), 0.0);
  m.meshes.push_back(std::move(mesh));

  tinygltf::Node meshNode;
  meshNode.name = c.name;
  meshNode.mesh = 0;
  tinygltf::Scene scene;
  if (skinned) {
    // Joints become nodes (parents first, as Character keeps them), then the skin.
    const int firstJointNode = 0;
    for (const auto& j : c.joints) {
      tinygltf::Node jn;
      jn.name = j.name;
      jn.translation = {j.restTranslation.x, j.restTranslation.y, j.restTranslation.z};
      jn.rotation = {j.restRotation.x, j.restRotation.y, j.restRotation.z, j.restRotation.w};
      jn.scale = {j.restScale.x, j.restScale.y, j.restScale.z};
      m.nodes.push_back(std::move(jn));
    }
    for (std::size_t i = 0; i < c.joints.size(); ++i) {
      const int p = c.joints[i].parent;
      if (p >= 0 && static_cast<std::size_t>(p) < i)
        m.nodes[static_cast<std::size_t>(p)].children.push_back(firstJointNode + static_cast<int>(i));
      else
        scene.nodes.push_back(firstJointNode + static_cast<int>(i));
    }
    std::vector<glm::mat4> ibm;
    for (const auto& j : c.joints) ibm.push_back(j.inverseBind);
    tinygltf::Skin skin;
    skin.inverseBindMatrices =
        w.accessor(w.view(ibm.data(), ibm.size() * sizeof(glm::mat4), 0), TINYGLTF_COMPONENT_TYPE_FLOAT,
                   TINYGLTF_TYPE_MAT4, ibm.size());
    for (std::size_t i = 0; i < c.joints.size(); ++i) skin.joints.push_back(firstJointNode + static_cast<int>(i));
    m.skins.push_back(std::move(skin));
    meshNode.skin = 0;
  }
  m.nodes.push_back(std::move(meshNode));
  scene.nodes.push_back(static_cast<int>(m.nodes.size()) - 1);
  m.scenes.push_back(std::move(scene));
  m.defaultScene = 0;
  m.buffers[0].data.resize((m.buffers[0].data.size() + 3) / 4 * 4, 0);

  const bool binary = lower(file.extension().string()) == ".glb";
  tinygltf::TinyGLTF writer;
  std::error_code ec;
  if (file.has_parent_path()) fs::create_directories(file.parent_path(), ec);
  if (!writer.WriteGltfSceneToFile(&m, file.string(), /*embedImages=*/true, /*embedBuffers=*/true,
                                   /*prettyPrint=*/!binary, binary))
    return fail("cannot write");
  return true;
}

}  // namespace vagus
