// glTF 2.0 export: one mesh, one primitive per submesh, all sharing one set of vertex
// accessors (TEXCOORD_1 and JOINTS_1/WEIGHTS_1 when the character has them) and one set of
// sparse morph target accessors (expressions, then identities); every Material field, with
// KHR_texture_transform and KHR_materials_emissive_strength where a material needs them.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <system_error>

#include "character/gltf_detail.h"
#include "vagus/character_io.h"

namespace vagus {
namespace fs = std::filesystem;
using gltf_detail::kind_name;
using gltf_detail::lower;

namespace {

// A texture slot as glTF's textureInfo: index, texCoord and, when the slot has one,
// KHR_texture_transform (`used` then gets the extension). False when there is no texture.
template <class Info>
bool write_slot(const TextureSlot& slot, std::size_t textures, Info& info, bool& transformUsed) {
  if (!slot.present() || static_cast<std::size_t>(slot.texture) >= textures) return false;
  info.index = slot.texture;
  info.texCoord = slot.texCoord;
  if (slot.offset != glm::vec2(0.0f) || slot.scale != glm::vec2(1.0f) || slot.rotation != 0.0f) {
    tinygltf::Value::Object xf;
    xf["offset"] = tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(static_cast<double>(slot.offset.x)),
                                                          tinygltf::Value(static_cast<double>(slot.offset.y))});
    xf["scale"] = tinygltf::Value(tinygltf::Value::Array{tinygltf::Value(static_cast<double>(slot.scale.x)),
                                                         tinygltf::Value(static_cast<double>(slot.scale.y))});
    xf["rotation"] = tinygltf::Value(static_cast<double>(slot.rotation));
    info.extensions["KHR_texture_transform"] = tinygltf::Value(std::move(xf));
    transformUsed = true;
  }
  return true;
}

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
  // quantStep > 0: the values are written as normalised SHORT, value / quantStep.
  int sparse_target(const MorphTarget& t, std::size_t count,
                    const std::vector<std::vector<std::uint32_t>>& copiesOf, float quantStep) {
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
      val.push_back(quantStep > 0.0f ? glm::round(glm::clamp(d / quantStep, -32767.0f, 32767.0f)) : d);
    }
    const int a = accessor(-1, quantStep > 0.0f ? TINYGLTF_COMPONENT_TYPE_SHORT : TINYGLTF_COMPONENT_TYPE_FLOAT,
                           TINYGLTF_TYPE_VEC3, count);
    // min and max hold the stored values, integers for a quantised target.
    set_min_max(a, val.empty() ? std::vector<glm::vec3>{glm::vec3(0.0f)} : val);
    auto& acc = model.accessors[static_cast<std::size_t>(a)];
    acc.normalized = quantStep > 0.0f;
    if (!idx.empty()) {
      acc.sparse.isSparse = true;
      acc.sparse.count = static_cast<int>(idx.size());
      // 16-bit indices whenever every vertex fits them: half the index bytes of a face.
      if (count <= 0x10000) {
        std::vector<std::uint16_t> idx16(idx.begin(), idx.end());
        acc.sparse.indices.bufferView = view(idx16.data(), idx16.size() * 2, 0);
        acc.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
      } else {
        acc.sparse.indices.bufferView = view(idx.data(), idx.size() * 4, 0);
        acc.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
      }
      acc.sparse.indices.byteOffset = 0;
      if (quantStep > 0.0f) {
        std::vector<std::int16_t> q;
        q.reserve(val.size() * 3);
        for (const auto& v : val)
          for (int k = 0; k < 3; ++k) q.push_back(static_cast<std::int16_t>(v[k]));
        acc.sparse.values.bufferView = view(q.data(), q.size() * 2, 0);
      } else {
        acc.sparse.values.bufferView = view(val.data(), val.size() * sizeof(glm::vec3), 0);
      }
      acc.sparse.values.byteOffset = 0;
    } else {
      // A target that moves nothing still needs data: one explicit zero vector per vertex
      // would be wasteful, so point at a single zero delta through sparse with count 1.
      const std::uint32_t zeroIndex = 0;
      const glm::vec3 zero(0.0f);  // 12 zero bytes also hold a SHORT vector's 6
      acc.sparse.isSparse = true;
      acc.sparse.count = 1;
      acc.sparse.indices.bufferView = view(&zeroIndex, 4, 0);
      acc.sparse.indices.byteOffset = 0;
      acc.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
      acc.sparse.values.bufferView = view(&zero, quantStep > 0.0f ? 6 : sizeof zero, 0);
      acc.sparse.values.byteOffset = 0;
    }
    return a;
  }
};

}  // namespace

bool save_gltf(const Character& c, const fs::path& file, std::string* error,
               const GltfWriteOptions& options) {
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

  const bool skinned = !c.joints.empty() && c.jointIndices.size() == n && c.jointWeights.size() == n;
  // Quantised morphs: every delta is stored as a multiple of quantStep in mesh units of
  // `scale` metres, scale = the largest delta component; the mesh node scales back.
  float scale = 1.0f, quantStep = 0.0f;
  if (options.quantiseMorphs && !skinned) {
    float largest = 0.0f;
    for (const auto* list : {&c.expressions, &c.identities})
      for (const auto& t : *list)
        for (const auto& d : t.deltas)
          largest = std::max({largest, std::fabs(d.x), std::fabs(d.y), std::fabs(d.z)});
    if (largest > 0.0f && std::isfinite(largest)) {
      scale = largest;
      quantStep = 1.0f / 32767.0f;
    }
  }
  std::vector<glm::vec3> meshPositions = c.positions;
  for (auto& p : meshPositions) p /= scale;
  const int pos = w.vec3s(meshPositions, true);
  std::vector<glm::vec3> normals = c.normals;
  normals.resize(n, glm::vec3(0.0f, 0.0f, 1.0f));
  const int nrm = w.vec3s(normals, false);
  std::vector<glm::vec2> uvs = c.uvs;
  uvs.resize(n, glm::vec2(0.0f));
  const int uv = w.accessor(w.view(uvs.data(), uvs.size() * sizeof(glm::vec2), TINYGLTF_TARGET_ARRAY_BUFFER),
                            TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, n);
  int uv1 = -1;
  if (c.uvs1.size() == n)
    uv1 = w.accessor(w.view(c.uvs1.data(), n * sizeof(glm::vec2), TINYGLTF_TARGET_ARRAY_BUFFER),
                     TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, n);
  int joints = -1, weights = -1, joints1 = -1, weights1 = -1;
  if (skinned) {
    joints = w.accessor(w.view(c.jointIndices.data(), n * sizeof(glm::u16vec4), TINYGLTF_TARGET_ARRAY_BUFFER),
                        TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, n);
    weights = w.accessor(w.view(c.jointWeights.data(), n * sizeof(glm::vec4), TINYGLTF_TARGET_ARRAY_BUFFER),
                         TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, n);
    if (c.jointIndices1.size() == n && c.jointWeights1.size() == n) {
      joints1 = w.accessor(w.view(c.jointIndices1.data(), n * sizeof(glm::u16vec4), TINYGLTF_TARGET_ARRAY_BUFFER),
                           TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, n);
      weights1 = w.accessor(w.view(c.jointWeights1.data(), n * sizeof(glm::vec4), TINYGLTF_TARGET_ARRAY_BUFFER),
                            TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, n);
    }
  }
  std::vector<int> targets;
  tinygltf::Value::Array names, identityNames;
  auto in_mesh_units = [&](const MorphTarget& t) {
    if (scale == 1.0f) return t;
    MorphTarget local = t;
    for (auto& d : local.deltas) d /= scale;
    return local;
  };
  for (const auto& t : c.expressions) {
    targets.push_back(w.sparse_target(in_mesh_units(t), n, copiesOf, quantStep));
    names.emplace_back(t.name);
  }
  for (const auto& t : c.identities) {
    targets.push_back(w.sparse_target(in_mesh_units(t), n, copiesOf, quantStep));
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
  bool transformUsed = false, strengthUsed = false;
  const std::size_t textures = c.textures.size();
  for (const auto& mat : c.materials) {
    tinygltf::Material g;
    g.name = mat.name;
    auto& pbr = g.pbrMetallicRoughness;
    pbr.baseColorFactor = {mat.baseColour.r, mat.baseColour.g, mat.baseColour.b, mat.baseColour.a};
    pbr.roughnessFactor = mat.roughness;
    pbr.metallicFactor = mat.metallic;
    write_slot(mat.baseColourMap, textures, pbr.baseColorTexture, transformUsed);
    write_slot(mat.metallicRoughnessMap, textures, pbr.metallicRoughnessTexture, transformUsed);
    if (write_slot(mat.normalMap, textures, g.normalTexture, transformUsed)) g.normalTexture.scale = mat.normalScale;
    if (write_slot(mat.occlusionMap, textures, g.occlusionTexture, transformUsed))
      g.occlusionTexture.strength = mat.occlusionStrength;
    write_slot(mat.emissiveMap, textures, g.emissiveTexture, transformUsed);
    // emissiveFactor is at most 1: brighter emission is the factor times the strength.
    const float strength = std::max({mat.emissive.r, mat.emissive.g, mat.emissive.b, 1.0f});
    g.emissiveFactor = {mat.emissive.r / strength, mat.emissive.g / strength, mat.emissive.b / strength};
    if (strength > 1.0f) {
      tinygltf::Value::Object es;
      es["emissiveStrength"] = tinygltf::Value(static_cast<double>(strength));
      g.extensions["KHR_materials_emissive_strength"] = tinygltf::Value(std::move(es));
      strengthUsed = true;
    }
    g.alphaMode = mat.alphaMode == AlphaMode::Blend ? "BLEND" : mat.alphaMode == AlphaMode::Mask ? "MASK" : "OPAQUE";
    g.alphaCutoff = mat.alphaCutoff;
    g.doubleSided = mat.doubleSided;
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
    if (uv1 >= 0) p.attributes["TEXCOORD_1"] = uv1;
    if (skinned) {
      p.attributes["JOINTS_0"] = joints;
      p.attributes["WEIGHTS_0"] = weights;
    }
    if (joints1 >= 0) {
      p.attributes["JOINTS_1"] = joints1;
      p.attributes["WEIGHTS_1"] = weights1;
    }
    if (n <= 0x10000) {  // 16-bit indices when every vertex fits them
      const std::vector<std::uint16_t> idx16(c.indices.begin() + first, c.indices.begin() + first + count);
      p.indices = w.accessor(w.view(idx16.data(), count * 2u, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, count);
    } else {
      p.indices = w.accessor(w.view(c.indices.data() + first, count * 4u, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, count);
    }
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
  if (scale != 1.0f) meshNode.scale = {scale, scale, scale};
  if (transformUsed) m.extensionsUsed.push_back("KHR_texture_transform");
  if (strengthUsed) m.extensionsUsed.push_back("KHR_materials_emissive_strength");
  if (quantStep > 0.0f) {
    m.extensionsUsed.push_back("KHR_mesh_quantization");
    m.extensionsRequired.push_back("KHR_mesh_quantization");
  }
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
