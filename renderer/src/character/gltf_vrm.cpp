// VRM (a glTF avatar with a humanoid map and expression presets): VRM 0.x `extensions.VRM`
// and VRM 1.0 `extensions.VRMC_vrm`. The humanoid bones become Character::humanoidBones (VRM
// bone name -> joint), the expression presets Character::expressionPresets. VRM 0.x avatars
// face -Z; they are turned 180 degrees about +Y here so that they face +Z like every other
// character.
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include <glm/gtc/quaternion.hpp>

#include "character/gltf_detail.h"

namespace vagus::gltf_detail {
namespace {

// A VRM file's humanoid map names at most 55 bones (VRM 1.0); more is not a VRM file.
constexpr std::size_t kMaxVrmHumanBones = 128;
// Expression presets (VRM 1.0 defines 18, VRM 0.x 16) and custom groups, and the morph binds
// of one expression.
constexpr std::size_t kMaxVrmExpressions = 256;
constexpr std::size_t kMaxVrmBinds = 256;

const tinygltf::Value* member(const tinygltf::Value& v, const char* key) {
  return v.IsObject() && v.Has(key) ? &v.Get(key) : nullptr;
}

std::optional<int> int_of(const tinygltf::Value* v) {
  if (!v || !v->IsNumber()) return std::nullopt;
  const double d = v->GetNumberAsDouble();
  if (!std::isfinite(d) || d < 0.0 || d > 2147483647.0 || d != std::floor(d)) return std::nullopt;
  return static_cast<int>(d);
}

struct VrmReader {
  const tinygltf::Model& model;
  const std::vector<std::vector<int>>& skinJointToCharacter;  // [skin][k] -> Character::joints
  Character& c;
  std::map<int, int> nodeToJoint;

  // Every skin's joints: a node bound by several skins is one Character joint.
  void map_nodes() {
    for (std::size_t s = 0; s < model.skins.size() && s < skinJointToCharacter.size(); ++s) {
      const auto& joints = model.skins[s].joints;
      const auto& toCharacter = skinJointToCharacter[s];
      for (std::size_t k = 0; k < joints.size() && k < toCharacter.size(); ++k)
        if (toCharacter[k] >= 0) nodeToJoint.emplace(joints[k], toCharacter[k]);
    }
  }

  void add_bone(const std::string& bone, const tinygltf::Value* node) {
    const auto n = int_of(node);
    if (!n) return;
    const auto it = nodeToJoint.find(*n);
    if (it != nodeToJoint.end()) c.humanoidBones.emplace_back(bone, it->second);
  }

  // A bind (mesh, morph target index, weight 0..1) as a Character::expressions name.
  void add_bind(ExpressionPreset& e, std::optional<int> mesh, std::optional<int> index, double weight) {
    if (!mesh || !index || static_cast<std::size_t>(*mesh) >= model.meshes.size()) return;
    const tinygltf::Mesh& m = model.meshes[static_cast<std::size_t>(*mesh)];
    const std::size_t count = m.primitives.empty() ? 0 : m.primitives.front().targets.size();
    if (static_cast<std::size_t>(*index) >= count || !std::isfinite(weight)) return;
    const std::string name = target_names(m, count)[static_cast<std::size_t>(*index)];
    if (c.find_expression(name) < 0) return;
    e.morphs.emplace_back(name, static_cast<float>(std::clamp(weight, 0.0, 1.0)));
  }

  bool binds_fit(const tinygltf::Value* binds, std::string& why) {
    if (binds && binds->IsArray() && binds->ArrayLen() > kMaxVrmBinds) {
      why = "a VRM expression with more than kMaxVrmBinds (" + std::to_string(kMaxVrmBinds) + ") binds";
      return false;
    }
    return true;
  }

  bool vrm0(const tinygltf::Value& vrm, std::string& why) {
    const tinygltf::Value* humanoid = member(vrm, "humanoid");
    const tinygltf::Value* bones = humanoid ? member(*humanoid, "humanBones") : nullptr;
    if (bones && bones->IsArray()) {
      if (bones->ArrayLen() > kMaxVrmHumanBones) {
        why = "VRM humanBones exceed kMaxVrmHumanBones (" + std::to_string(kMaxVrmHumanBones) + ")";
        return false;
      }
      for (std::size_t i = 0; i < bones->ArrayLen(); ++i) {
        const tinygltf::Value& b = bones->Get(static_cast<int>(i));
        const tinygltf::Value* bone = member(b, "bone");
        if (bone && bone->IsString()) add_bone(bone->Get<std::string>(), member(b, "node"));
      }
    }
    const tinygltf::Value* master = member(vrm, "blendShapeMaster");
    const tinygltf::Value* groups = master ? member(*master, "blendShapeGroups") : nullptr;
    if (groups && groups->IsArray()) {
      if (groups->ArrayLen() > kMaxVrmExpressions) {
        why = "VRM blendShapeGroups exceed kMaxVrmExpressions (" + std::to_string(kMaxVrmExpressions) + ")";
        return false;
      }
      for (std::size_t i = 0; i < groups->ArrayLen(); ++i) {
        const tinygltf::Value& g = groups->Get(static_cast<int>(i));
        ExpressionPreset e;
        const tinygltf::Value* preset = member(g, "presetName");
        const tinygltf::Value* name = member(g, "name");
        if (preset && preset->IsString()) e.preset = preset->Get<std::string>();
        // A custom group (presetName "unknown") goes by its own name.
        if ((e.preset.empty() || e.preset == "unknown") && name && name->IsString())
          e.preset = name->Get<std::string>();
        const tinygltf::Value* binds = member(g, "binds");
        if (!binds_fit(binds, why)) return false;
        if (binds && binds->IsArray())
          for (std::size_t k = 0; k < binds->ArrayLen(); ++k) {
            const tinygltf::Value& b = binds->Get(static_cast<int>(k));
            const tinygltf::Value* w = member(b, "weight");
            // VRM 0.x weights are 0..100.
            add_bind(e, int_of(member(b, "mesh")), int_of(member(b, "index")),
                     w && w->IsNumber() ? w->GetNumberAsDouble() / 100.0 : 1.0);
          }
        if (!e.preset.empty()) c.expressionPresets.push_back(std::move(e));
      }
    }
    return true;
  }

  bool vrm1(const tinygltf::Value& vrm, std::string& why) {
    const tinygltf::Value* humanoid = member(vrm, "humanoid");
    const tinygltf::Value* bones = humanoid ? member(*humanoid, "humanBones") : nullptr;
    if (bones && bones->IsObject()) {
      const auto keys = bones->Keys();
      if (keys.size() > kMaxVrmHumanBones) {
        why = "VRMC_vrm humanBones exceed kMaxVrmHumanBones (" + std::to_string(kMaxVrmHumanBones) + ")";
        return false;
      }
      for (const auto& k : keys) add_bone(k, member(bones->Get(k), "node"));
    }
    const tinygltf::Value* expressions = member(vrm, "expressions");
    const tinygltf::Value* presets = expressions ? member(*expressions, "preset") : nullptr;
    if (presets && presets->IsObject()) {
      const auto keys = presets->Keys();
      if (keys.size() > kMaxVrmExpressions) {
        why = "VRMC_vrm expressions exceed kMaxVrmExpressions (" + std::to_string(kMaxVrmExpressions) + ")";
        return false;
      }
      for (const auto& key : keys) {
        ExpressionPreset e;
        e.preset = key;
        const tinygltf::Value* binds = member(presets->Get(key), "morphTargetBinds");
        if (!binds_fit(binds, why)) return false;
        if (binds && binds->IsArray())
          for (std::size_t k = 0; k < binds->ArrayLen(); ++k) {
            const tinygltf::Value& b = binds->Get(static_cast<int>(k));
            const auto node = int_of(member(b, "node"));
            std::optional<int> mesh;
            if (node && static_cast<std::size_t>(*node) < model.nodes.size() &&
                model.nodes[static_cast<std::size_t>(*node)].mesh >= 0)
              mesh = model.nodes[static_cast<std::size_t>(*node)].mesh;
            const tinygltf::Value* w = member(b, "weight");
            add_bind(e, mesh, int_of(member(b, "index")), w && w->IsNumber() ? w->GetNumberAsDouble() : 1.0);
          }
        c.expressionPresets.push_back(std::move(e));
      }
    }
    return true;
  }
};

// The whole character turned 180 degrees about +Y: (x, y, z) -> (-x, y, -z) for positions,
// normals and morph deltas; the root joints' rest transforms turned with it and every inverse
// bind matrix composed with the inverse turn, so skinning gives the turned figure.
void turn_about_y(Character& c) {
  auto turn = [](glm::vec3& v) {
    v.x = -v.x;
    v.z = -v.z;
  };
  for (auto& p : c.positions) turn(p);
  for (auto& n : c.normals) turn(n);
  for (auto* list : {&c.expressions, &c.identities})
    for (auto& t : *list)
      for (auto& d : t.deltas) turn(d);
  const glm::quat q = glm::angleAxis(3.14159265358979f, glm::vec3(0.0f, 1.0f, 0.0f));
  const glm::mat4 m = glm::mat4_cast(q);
  const glm::mat4 inverse = glm::transpose(m);
  for (auto& j : c.joints) {
    if (j.parent < 0) {
      turn(j.restTranslation);
      j.restRotation = glm::normalize(q * j.restRotation);
    }
    j.inverseBind = j.inverseBind * inverse;
  }
}

}  // namespace

bool read_vrm(const tinygltf::Model& model, const std::vector<std::vector<int>>& skinJointToCharacter, Character& c,
              std::string& why) {
  VrmReader r{model, skinJointToCharacter, c, {}};
  const auto v0 = model.extensions.find("VRM");
  const auto v1 = model.extensions.find("VRMC_vrm");
  if (v0 == model.extensions.end() && v1 == model.extensions.end()) return true;
  r.map_nodes();
  if (v1 != model.extensions.end()) return r.vrm1(v1->second, why);
  if (!r.vrm0(v0->second, why)) return false;
  turn_about_y(c);
  return true;
}

}  // namespace vagus::gltf_detail
