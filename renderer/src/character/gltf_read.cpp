// glTF 2.0 import through tinygltf: every triangle primitive of every mesh node of the default
// scene, merged into one Character (node transforms applied unless skinned; primitives that
// share a POSITION accessor share their vertices); morph targets by name
// (mesh.extras.targetNames), dense or sparse, kept sparse; materials (pbrMetallicRoughness),
// textures decoded to RGBA8 (external images read from under the file's folder); every skin's
// joints in one list, parents first, up to eight influences per vertex. Vagus-specific data
// (material kinds, eyes, seams, identity modes) rides in "extras" and is optional: a foreign
// file gets guesses from names.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>

#include "character/gltf_detail.h"
#include "vagus/character_io.h"
#include "vagus/rig.h"

namespace vagus {
namespace fs = std::filesystem;
using namespace gltf_detail;
namespace {

// External buffers: read only from under the glTF file's folder, and no larger than
// kMaxGltfFileBytes. With no folder (bytes from memory), nothing is read from disk.
struct FileScope {
  fs::path root;  // lexically normal, absolute; empty: no file may be read
};

bool scoped_file_exists(const std::string& path, void* user) {
  const auto* scope = static_cast<const FileScope*>(user);
  if (scope->root.empty()) return true;  // so that the read is tried, and refused with a reason
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

std::string scoped_expand(const std::string& path, void*) { return path; }

bool scoped_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  const auto* scope = static_cast<const FileScope*>(user);
  auto fail = [&](const std::string& m) {
    if (err) *err += path + ": " + m + "\n";
    return false;
  };
  if (scope->root.empty()) return fail("external files are not read for a glTF in memory");
  const fs::path normal = fs::absolute(fs::path(path)).lexically_normal();
  const auto rel = normal.lexically_relative(scope->root);
  if (rel.empty() || *rel.begin() == "..") return fail("outside the glTF file's folder");
  std::error_code ec;
  const auto size = fs::file_size(normal, ec);
  if (ec) return fail("cannot read");
  if (size > kMaxGltfFileBytes) return fail("larger than kMaxGltfFileBytes");
  std::FILE* f = std::fopen(normal.c_str(), "rb");
  if (!f) return fail("cannot read");
  out->resize(static_cast<std::size_t>(size));
  const bool ok = std::fread(out->data(), 1, out->size(), f) == out->size();
  std::fclose(f);
  return ok || fail("cannot read");
}

// The extensions a file may require: those read here, and the texture formats whose
// textures are left out with a note (a file that needs them loads untextured).
constexpr std::array<const char*, 5> kSupportedRequiredExtensions{
    "KHR_mesh_quantization", "KHR_texture_transform", "KHR_materials_emissive_strength",
    "KHR_texture_basisu", "EXT_texture_webp"};

// A URI's %XX escapes decoded (glTF URIs are RFC 3986).
std::string uri_decode(const std::string& uri) {
  auto hex = [](char ch) {
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
  };
  std::string out;
  for (std::size_t i = 0; i < uri.size(); ++i) {
    if (uri[i] == '%' && i + 2 < uri.size() && hex(uri[i + 1]) >= 0 && hex(uri[i + 2]) >= 0) {
      out += static_cast<char>(hex(uri[i + 1]) * 16 + hex(uri[i + 2]));
      i += 2;
    } else {
      out += uri[i];
    }
  }
  return out;
}

// Images that name an external file (tinygltf leaves them to us): read from under the glTF
// file's folder and decoded through the same bounds as embedded ones. An absent file costs
// its textures (ImageBudget::undecoded), not the character.
bool read_external_images(tinygltf::Model& model, const FileScope& scope, ImageBudget& budget,
                          std::string& why) {
  for (std::size_t i = 0; i < model.images.size(); ++i) {
    tinygltf::Image& img = model.images[i];
    if (img.uri.empty() || !img.image.empty() || img.bufferView >= 0) continue;
    const int index = static_cast<int>(i);
    if (img.uri.rfind("data:", 0) == 0) {  // tinygltf decodes data: URIs of the types it knows
      const std::string type = img.uri.substr(5, std::min<std::size_t>(img.uri.find_first_of(";,"), 64) - 5);
      budget.undecoded[index] = "its image " + std::to_string(i) + " is a data: URI of type " + type +
                                ", which is not decoded (PNG and JPEG are)";
      continue;
    }
    if (scope.root.empty()) {
      budget.undecoded[index] = "its image " + std::to_string(i) + " is the external file " + img.uri +
                                ", which is not read for a glTF in memory";
      continue;
    }
    std::vector<unsigned char> bytes;
    std::string err;
    if (!scoped_read(&bytes, &err, (scope.root / uri_decode(img.uri)).string(), const_cast<FileScope*>(&scope)) ||
        bytes.empty()) {
      budget.undecoded[index] = "its image " + std::to_string(i) + " (" + img.uri +
                                ") cannot be read: absent, empty or outside the glTF file's folder";
      continue;
    }
    if (!load_image_bounded(&img, index, &err, nullptr, 0, 0, bytes.data(), static_cast<int>(bytes.size()),
                            &budget)) {
      why = err;
      return false;
    }
  }
  return true;
}

bool refuse_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "the glTF reader writes no files\n";
  return false;
}

// Mesh nodes of the scene (or every node when there is no scene), ascending.
std::vector<int> scene_mesh_nodes(const tinygltf::Model& model, const NodeTree& nodes) {
  std::vector<int> meshNodes;
  std::vector<int> stack;
  const int scene = model.defaultScene >= 0 ? model.defaultScene : (model.scenes.empty() ? -1 : 0);
  if (scene >= 0 && static_cast<std::size_t>(scene) < model.scenes.size())
    stack = model.scenes[static_cast<std::size_t>(scene)].nodes;
  else
    for (std::size_t i = 0; i < model.nodes.size(); ++i)
      if (nodes.parent[i] < 0) stack.push_back(static_cast<int>(i));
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
  return meshNodes;
}

// The mesh nodes' primitives into one Character: vertices (once per node and POSITION
// accessor), skin weights, morph targets, triangles and submeshes.
struct MeshReader {
  const tinygltf::Model& model;
  const NodeTree& nodes;
  const std::vector<std::vector<int>>& skinJointToCharacter;  // per skin
  const std::vector<glm::mat4>& bindCorrection;                // per skin
  Character& c;
  bool needUv1 = false;  // a material slot uses TEXCOORD_1
  int defaultMaterial = 0;
  bool needDefaultMaterial = false;
  std::map<std::pair<int, int>, std::uint32_t> sharedBase;  // (node, POSITION accessor) -> base
  MorphTargets targets;
  bool hasNormals = true;
  const tinygltf::Value* vagusExtras = nullptr;

  bool read_node(int nodeIdx, std::string& why);
  // A fresh POSITION accessor's `count` vertices from `base` (`count` becomes what was read).
  // `skin`: the node's skin, -1 when it has none.
  bool read_vertices(const tinygltf::Mesh& mesh, const tinygltf::Primitive& prim,
                     int positionAccessor, int skin, const glm::mat4& xf, std::uint32_t base,
                     std::size_t& count, std::string& why);
  // The primitive's skin influences (JOINTS_n/WEIGHTS_n, n < 2) for `count` vertices from `base`.
  void read_influences(const tinygltf::Mesh& mesh, const tinygltf::Primitive& prim, int skin,
                       std::uint32_t base, std::size_t count);
};

bool MeshReader::read_node(int nodeIdx, std::string& why) {
  auto fail = [&](const std::string& m) {
    why = m;
    return false;
  };
  const tinygltf::Node& node = model.nodes[static_cast<std::size_t>(nodeIdx)];
  if (static_cast<std::size_t>(node.mesh) >= model.meshes.size()) return fail("mesh index out of range");
  const tinygltf::Mesh& mesh = model.meshes[static_cast<std::size_t>(node.mesh)];
  if (mesh.extras.IsObject() && mesh.extras.Has("vagus")) vagusExtras = &mesh.extras.Get("vagus");
  const int skin = node.skin >= 0 && static_cast<std::size_t>(node.skin) < model.skins.size() && !c.joints.empty()
                       ? node.skin
                       : -1;
  // glTF: a skinned mesh ignores its node's transform (the joints place it); its vertices move
  // into the bind space the joints' stored inverse bind matrices expect.
  const glm::mat4 xf = skin >= 0 ? bindCorrection[static_cast<std::size_t>(skin)]
                                 : nodes.world[static_cast<std::size_t>(nodeIdx)];
  for (const auto& prim : mesh.primitives) {
    if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;
    auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end()) continue;
    if (pos->second < 0 || static_cast<std::size_t>(pos->second) >= model.accessors.size())
      return fail("POSITION accessor " + std::to_string(pos->second) + " missing");
    if (c.submeshes.size() >= kMaxGltfPrimitives)
      return fail("more than kMaxGltfPrimitives (" + std::to_string(kMaxGltfPrimitives) + ") primitives");
    auto [it, fresh] = sharedBase.try_emplace({nodeIdx, pos->second}, 0u);
    std::uint32_t base = it->second;
    std::size_t count = model.accessors[static_cast<std::size_t>(pos->second)].count;
    if (fresh) {
      // Nodes may instance one accessor many times: the total is bounded before reading.
      if (count > kMaxGltfVertices - c.positions.size())
        return fail("more than kMaxGltfVertices (" + std::to_string(kMaxGltfVertices) + ") vertices");
      base = static_cast<std::uint32_t>(c.positions.size());
      it->second = base;
      if (!read_vertices(mesh, prim, pos->second, skin, xf, base, count, why)) return false;
    }
    // Triangles.
    const std::uint32_t firstIndex = static_cast<std::uint32_t>(c.indices.size());
    std::vector<std::uint32_t> idx;
    if (prim.indices >= 0) {
      if (!read_indices(model, prim.indices, idx, &why)) return false;
    } else {
      idx.resize(count);
      std::iota(idx.begin(), idx.end(), 0u);
    }
    idx.resize(idx.size() / 3 * 3);
    if (idx.size() > kMaxGltfIndices - c.indices.size())
      return fail("more than kMaxGltfIndices (" + std::to_string(kMaxGltfIndices) + ") indices");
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
  return true;
}

bool MeshReader::read_vertices(const tinygltf::Mesh& mesh, const tinygltf::Primitive& prim,
                               int positionAccessor, int skin, const glm::mat4& xf,
                               std::uint32_t base, std::size_t& count, std::string& why) {
  const glm::mat3 nxf = glm::transpose(glm::inverse(glm::mat3(xf)));
  std::vector<float> p, n, uv;
  if (!read_floats(model, positionAccessor, 3, p, &why)) return false;
  count = p.size() / 3;
  for (std::size_t i = 0; i < count; ++i)
    c.positions.push_back(glm::vec3(xf * glm::vec4(p[3 * i], p[3 * i + 1], p[3 * i + 2], 1.0f)));
  std::string attributeWhy;
  if (auto a = prim.attributes.find("NORMAL"); a != prim.attributes.end() &&
                                                read_floats(model, a->second, 3, n, &attributeWhy) &&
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
  const std::size_t uv0First = c.uvs.size();
  if (auto a = prim.attributes.find("TEXCOORD_0"); a != prim.attributes.end() &&
                                                    read_floats(model, a->second, 2, uv, &attributeWhy) &&
                                                    uv.size() == 2 * count) {
    for (std::size_t i = 0; i < count; ++i) c.uvs.emplace_back(uv[2 * i], uv[2 * i + 1]);
  } else {
    c.uvs.resize(c.positions.size(), glm::vec2(0.0f));
  }
  if (needUv1) {
    c.uvs1.resize(base, glm::vec2(0.0f));
    const auto a = prim.attributes.find("TEXCOORD_1");
    if (a != prim.attributes.end() && read_floats(model, a->second, 2, uv, &attributeWhy) && uv.size() == 2 * count) {
      for (std::size_t i = 0; i < count; ++i) c.uvs1.emplace_back(uv[2 * i], uv[2 * i + 1]);
    } else {
      // A map on TEXCOORD_1 over a primitive without it: its TEXCOORD_0 is the nearest meaning.
      c.uvs1.insert(c.uvs1.end(), c.uvs.begin() + static_cast<std::ptrdiff_t>(uv0First), c.uvs.end());
      if (a != prim.attributes.end())
        add_import_note(c, "mesh '" + mesh.name + "': TEXCOORD_1 unreadable (" + attributeWhy + "); TEXCOORD_0 used");
    }
  }
  if (!c.joints.empty()) read_influences(mesh, prim, skin, base, count);
  // Morph targets (POSITION only), by name across primitives and meshes.
  return targets.add(model, mesh, prim, count, base, xf, why);
}

void MeshReader::read_influences(const tinygltf::Mesh& mesh, const tinygltf::Primitive& prim, int skin,
                                 std::uint32_t base, std::size_t count) {
  // Sets n = 0 and 1: influences 1-4 and 5-8. A set that cannot be read is left out with a note.
  std::vector<float> ji[2], jw[2];
  bool have[2] = {false, false};
  for (int set = 0; set < 2 && skin >= 0; ++set) {
    const auto j = prim.attributes.find("JOINTS_" + std::to_string(set));
    const auto w = prim.attributes.find("WEIGHTS_" + std::to_string(set));
    if (j == prim.attributes.end() || w == prim.attributes.end()) break;
    std::string why;
    have[set] = read_floats(model, j->second, 4, ji[set], &why) && read_floats(model, w->second, 4, jw[set], &why) &&
                ji[set].size() == 4 * count && jw[set].size() == 4 * count;
    if (!have[set]) {
      add_import_note(c, "mesh '" + mesh.name + "': JOINTS_" + std::to_string(set) + "/WEIGHTS_" +
                             std::to_string(set) + " unreadable (" + (why.empty() ? "sizes differ" : why) +
                             "); those influences are left out");
      break;
    }
  }
  const std::vector<int>* map = skin >= 0 ? &skinJointToCharacter[static_cast<std::size_t>(skin)] : nullptr;
  const bool eight = have[1] || !c.jointIndices1.empty();
  c.jointIndices.resize(base, glm::u16vec4(0));
  c.jointWeights.resize(base, glm::vec4(0.0f));
  if (eight) {
    c.jointIndices1.resize(base, glm::u16vec4(0));
    c.jointWeights1.resize(base, glm::vec4(0.0f));
  }
  for (std::size_t i = 0; i < count; ++i) {
    glm::u16vec4 j[2]{glm::u16vec4(0), glm::u16vec4(0)};
    glm::vec4 w[2]{glm::vec4(0.0f), glm::vec4(0.0f)};
    float sum = 0.0f;
    for (int set = 0; set < 2; ++set) {
      if (!have[set]) continue;
      for (int k = 0; k < 4; ++k) {
        const std::size_t at = 4 * i + static_cast<std::size_t>(k);
        const float weight = jw[set][at];
        if (!(weight > 0.0f) || !std::isfinite(weight)) continue;  // negative, NaN: no influence
        if (const auto sj = as_index(ji[set][at], map->size())) {
          j[set][k] = static_cast<std::uint16_t>((*map)[*sj]);
          w[set][k] = weight;
          sum += weight;
        }
      }
    }
    // glTF's weights sum to 1; quantised ones (UNSIGNED_BYTE/SHORT) and careless exporters
    // miss by a little or a lot: renormalised, so that a vertex is never scaled by its skin.
    if (sum > 0.0f && std::fabs(sum - 1.0f) > 1e-6f) {
      w[0] /= sum;
      w[1] /= sum;
    }
    c.jointIndices.push_back(j[0]);
    c.jointWeights.push_back(w[0]);
    if (eight) {
      c.jointIndices1.push_back(j[1]);
      c.jointWeights1.push_back(w[1]);
    }
  }
}

// Vagus extras: seams, identity targets, the skin's range, the name.
void read_vagus_extras(const tinygltf::Value& v, const MorphTargets& targets,
                       std::vector<char>& isIdentity, Character& c) {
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
      const auto it = targets.index.find(a.Get(static_cast<int>(k)).IsString()
                                             ? a.Get(static_cast<int>(k)).Get<std::string>()
                                             : std::string());
      if (it != targets.index.end()) isIdentity[it->second] = 1;
    }
  }
  if (v.Has("skinVertexCount") && v.Get("skinVertexCount").IsNumber())
    c.skinVertexCount = static_cast<std::uint32_t>(
        std::clamp(v.Get("skinVertexCount").GetNumberAsInt(), 0, static_cast<int>(c.positions.size())));
  if (v.Has("name") && v.Get("name").IsString()) c.name = v.Get("name").Get<std::string>();
}

// Eyes: fitted to the sclera submeshes, the one at +X being the character's left.
void fit_eyes(Character& c) {
  const std::uint32_t originals = c.seam_first();
  std::vector<const Submesh*> scleras;
  for (const auto& s : c.submeshes)
    if (c.materials[static_cast<std::size_t>(s.material)].kind == MaterialKind::Sclera) scleras.push_back(&s);
  std::vector<char> used(c.positions.size(), 0);  // one buffer: a file may have many scleras
  for (const Submesh* s : scleras) {
    std::vector<glm::vec3> pts;
    std::vector<std::uint32_t> touched;
    std::uint32_t lo = UINT32_MAX, hi = 0;
    for (std::uint32_t k = s->firstIndex; k < s->firstIndex + s->indexCount; ++k) {
      std::uint32_t v = c.indices[k];
      if (v >= originals) v = c.seamSources[v - originals];
      if (!used[v]) {
        used[v] = 1;
        touched.push_back(v);
        pts.push_back(c.positions[v]);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    for (std::uint32_t v : touched) used[v] = 0;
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
}

// Parses glTF bytes with every limit of character_io.h in force. `root`: the folder external
// buffers may be read from (empty: none).
std::optional<Character> load_gltf_bytes(const unsigned char* bytes, std::size_t size, bool binary,
                                         const fs::path& root, const std::string& characterName,
                                         const std::string& source, std::string* error) {
  auto fail = [&](const std::string& m) -> std::optional<Character> {
    if (error) *error = "glTF " + source + ": " + m;
    return std::nullopt;
  };
  if (size > kMaxGltfFileBytes)
    return fail("larger than kMaxGltfFileBytes (" + std::to_string(kMaxGltfFileBytes) + " bytes)");
  // The JSON: the whole text, or the GLB's first chunk (its length checked again by tinygltf).
  const unsigned char* json = bytes;
  std::size_t jsonSize = size;
  if (binary && size >= 20) {
    std::uint32_t chunk = 0;
    std::memcpy(&chunk, bytes + 12, 4);
    jsonSize = std::min<std::size_t>(chunk, size - 20);
    json = bytes + 20;
  }
  if (json_depth(json, jsonSize, kMaxGltfJsonDepth) > kMaxGltfJsonDepth)
    return fail("JSON nested deeper than kMaxGltfJsonDepth (" + std::to_string(kMaxGltfJsonDepth) + ")");

  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  ImageBudget budget{&model, 0};
  loader.SetImageLoader(&load_image_bounded, &budget);
  FileScope scope;
  if (!root.empty()) {
    scope.root = fs::absolute(root).lexically_normal();
    if (!scope.root.has_filename()) scope.root = scope.root.parent_path();  // "dir/." or "dir/"
  }
  loader.SetFsCallbacks({&scoped_file_exists, &scoped_expand, &scoped_read, &refuse_write, &scope});
  std::string err, warn;
  const std::string baseDir = root.string();
  const auto length = static_cast<unsigned int>(size);  // below kMaxGltfFileBytes
  const bool ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes, length, baseDir)
                         : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes),
                                                      length, baseDir);
  if (!ok) return fail(err.empty() ? "cannot load" : err);
  for (const std::string& ext : model.extensionsRequired)
    if (std::find_if(kSupportedRequiredExtensions.begin(), kSupportedRequiredExtensions.end(),
                     [&](const char* s) { return ext == s; }) == kSupportedRequiredExtensions.end())
      return fail("requires the extension " + ext + ", which Vagus does not support");
  if (model.nodes.size() > kMaxGltfNodes)
    return fail(std::to_string(model.nodes.size()) + " nodes exceed kMaxGltfNodes (" +
                std::to_string(kMaxGltfNodes) + ")");
  if (!read_external_images(model, scope, budget, err)) return fail(err);

  Character c;
  c.name = characterName;
  c.source = source;
  if (!read_textures_and_materials(model, budget, c, err)) return fail(err);
  // Skins: every skin's joints in one list, parents first.
  const NodeTree nodes = node_tree(model);
  std::vector<std::vector<int>> skinJointToCharacter;  // [skin][k] -> Character::joints index
  std::vector<glm::mat4> bindCorrection;
  if (!read_skins(model, nodes, c, skinJointToCharacter, bindCorrection, err)) return fail(err);

  MeshReader reader{model, nodes, skinJointToCharacter, bindCorrection, c};
  for (const Material& m : c.materials)
    for (const TextureSlot* t : {&m.baseColourMap, &m.normalMap, &m.occlusionMap, &m.emissiveMap,
                                 &m.metallicRoughnessMap})
      if (t->present() && t->texCoord == 1) reader.needUv1 = true;
  reader.defaultMaterial = static_cast<int>(c.materials.size());
  for (int nodeIdx : scene_mesh_nodes(model, nodes))
    if (!reader.read_node(nodeIdx, err)) return fail(err);
  if (c.positions.empty()) return fail("no triangle mesh in the default scene");
  if (reader.needDefaultMaterial) {
    Material m;
    m.name = "default";
    c.materials.push_back(m);
  }

  std::vector<char> isIdentity(reader.targets.entries.size(), 0);
  if (reader.vagusExtras && reader.vagusExtras->IsObject())
    read_vagus_extras(*reader.vagusExtras, reader.targets, isIdentity, c);
  reader.targets.finish(isIdentity, c);
  if (!read_vrm(model, skinJointToCharacter, c, err)) return fail(err);
  fit_eyes(c);
  const std::uint32_t originals = c.seam_first();
  if (c.skinVertexCount == 0 && !c.submeshes.empty() &&
      c.materials[static_cast<std::size_t>(c.submeshes.front().material)].kind == MaterialKind::Skin)
    c.skinVertexCount = std::min(originals, c.submeshes.front().firstVertex + c.submeshes.front().vertexCount);
  if (!reader.hasNormals) compute_smooth_normals(c.positions, c.indices, c.seamSources, c.normals);
  fit_avatar_eyes(c);  // eyes of eye meshes or joints, where no sclera gave them
  c.anatomy = find_anatomy(c);
  return c;
}

bool glb_magic(const unsigned char* bytes, std::size_t size) {
  return size >= 4 && std::memcmp(bytes, "glTF", 4) == 0;
}

}  // namespace

std::optional<Character> load_gltf(const fs::path& file, std::string* error) {
  auto fail = [&](const std::string& m) -> std::optional<Character> {
    if (error) *error = "glTF " + file.string() + ": " + m;
    return std::nullopt;
  };
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (ec) return fail("cannot read: " + ec.message());
  if (size > kMaxGltfFileBytes)
    return fail("larger than kMaxGltfFileBytes (" + std::to_string(kMaxGltfFileBytes) + " bytes)");
  std::vector<unsigned char> bytes(static_cast<std::size_t>(size));
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (!f) return fail("cannot read");
  const bool read = std::fread(bytes.data(), 1, bytes.size(), f) == bytes.size();
  std::fclose(f);
  if (!read) return fail("cannot read");
  const bool binary = lower(file.extension().string()) == ".glb" || glb_magic(bytes.data(), bytes.size());
  fs::path root = file.parent_path();
  if (root.empty()) root = ".";
  return load_gltf_bytes(bytes.data(), bytes.size(), binary, root, file.stem().string(), file.string(), error);
}

std::optional<Character> load_gltf_memory(const unsigned char* bytes, std::size_t size, std::string* error) {
  return load_gltf_bytes(bytes, size, glb_magic(bytes, size), {}, "memory", "(memory)", error);
}

}  // namespace vagus
