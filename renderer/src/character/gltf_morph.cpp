#include "character/gltf_detail.h"

#include <algorithm>

#include "vagus/character_io.h"

namespace vagus::gltf_detail {
namespace {

// Morph deltas shorter than this (metres) are dropped when a dense target is made sparse.
constexpr float kGltfDeltaEpsilon = 1e-7f;

}  // namespace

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

bool MorphTargets::add(const tinygltf::Model& model, const tinygltf::Mesh& mesh,
                       const tinygltf::Primitive& prim, std::size_t count, std::uint32_t base,
                       const glm::mat4& xf, std::string& why) {
  const auto names = target_names(mesh, prim.targets.size());
  for (std::size_t t = 0; t < prim.targets.size(); ++t) {
    auto tp = prim.targets[t].find("POSITION");
    if (tp == prim.targets[t].end()) continue;
    if (tp->second < 0 || static_cast<std::size_t>(tp->second) >= model.accessors.size() ||
        model.accessors[static_cast<std::size_t>(tp->second)].count != count) {
      why = "morph target size differs from POSITION";
      return false;
    }
    std::vector<float> d;
    if (!read_floats(model, tp->second, 3, d, &why)) return false;
    auto [ti, added] = index.try_emplace(names[t], entries.size());
    if (added) entries.emplace_back();
    auto& target = entries[ti->second];
    const glm::mat3 lxf(xf);
    for (std::size_t i = 0; i < count; ++i) {
      const glm::vec3 v = lxf * glm::vec3(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
      if (glm::dot(v, v) > kGltfDeltaEpsilon * kGltfDeltaEpsilon) {
        if (++deltas > kMaxGltfMorphDeltas) {
          why = "more than kMaxGltfMorphDeltas (" + std::to_string(kMaxGltfMorphDeltas) +
                ") morph deltas";
          return false;
        }
        target.emplace_back(base + static_cast<std::uint32_t>(i), v);
      }
    }
  }
  return true;
}

void MorphTargets::finish(const std::vector<char>& isIdentity, Character& c) {
  std::vector<std::pair<std::string, std::size_t>> byIndex(index.begin(), index.end());
  std::sort(byIndex.begin(), byIndex.end(), [](auto& a, auto& b) { return a.second < b.second; });
  const std::uint32_t originals = c.seam_first();
  for (const auto& [name, ti] : byIndex) {
    MorphTarget t;
    t.name = name;
    auto& list = entries[ti];
    std::sort(list.begin(), list.end(), [](auto& a, auto& b) { return a.first < b.first; });
    for (const auto& [vtx, d] : list) {
      if (vtx >= originals) continue;  // seam copies follow their originals
      if (!t.vertices.empty() && t.vertices.back() == vtx) continue;
      t.vertices.push_back(vtx);
      t.deltas.push_back(d);
    }
    (isIdentity[ti] ? c.identities : c.expressions).push_back(std::move(t));
  }
}

}  // namespace vagus::gltf_detail
