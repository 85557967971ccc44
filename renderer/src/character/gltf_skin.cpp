#include "character/gltf_detail.h"

#include <cmath>
#include <cstring>

#define GLM_ENABLE_EXPERIMENTAL
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/gtx/matrix_decompose.hpp>

#include "vagus/character_io.h"

namespace vagus::gltf_detail {
namespace {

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

}  // namespace

NodeTree node_tree(const tinygltf::Model& model) {
  NodeTree t;
  t.parent.assign(model.nodes.size(), -1);
  for (std::size_t i = 0; i < model.nodes.size(); ++i)
    for (int ch : model.nodes[i].children)
      if (ch >= 0 && static_cast<std::size_t>(ch) < model.nodes.size())
        t.parent[static_cast<std::size_t>(ch)] = static_cast<int>(i);
  t.world.assign(model.nodes.size(), glm::mat4(1.0f));
  // Without recursion: a file may chain kMaxGltfNodes nodes. A cycle (malformed) is cut
  // where it closes, the node there treated as a root.
  std::vector<char> visit(model.nodes.size(), 0);  // 0 new, 1 on the current chain, 2 done
  std::vector<std::size_t> chain;
  for (std::size_t i = 0; i < model.nodes.size(); ++i) {
    chain.clear();
    int n = static_cast<int>(i);
    while (n >= 0 && visit[static_cast<std::size_t>(n)] == 0) {
      visit[static_cast<std::size_t>(n)] = 1;
      chain.push_back(static_cast<std::size_t>(n));
      n = t.parent[static_cast<std::size_t>(n)];
    }
    glm::mat4 parent = n >= 0 && visit[static_cast<std::size_t>(n)] == 2 ? t.world[static_cast<std::size_t>(n)]
                                                                        : glm::mat4(1.0f);
    for (auto k = chain.rbegin(); k != chain.rend(); ++k) {
      t.world[*k] = parent * node_local(model.nodes[*k]);
      visit[*k] = 2;
      parent = t.world[*k];
    }
  }
  return t;
}

bool read_skins(const tinygltf::Model& model, const NodeTree& nodes, Character& c,
                std::vector<std::vector<int>>& skinJointToCharacter, std::vector<glm::mat4>& bindCorrection,
                std::string& why) {
  skinJointToCharacter.assign(model.skins.size(), {});
  bindCorrection.assign(model.skins.size(), glm::mat4(1.0f));
  if (model.skins.empty()) return true;
  // Every skin's joint nodes, once each: the first skin that names a node gives its bind.
  std::map<int, std::size_t> nodeToJoint;  // node -> index in jointNodes
  std::vector<int> jointNodes;
  std::vector<glm::mat4> jointBind;
  for (std::size_t s = 0; s < model.skins.size(); ++s) {
    const tinygltf::Skin& skin = model.skins[s];
    if (skin.joints.size() > kMaxGltfJoints) {
      why = "skin " + std::to_string(s) + ": " + std::to_string(skin.joints.size()) +
            " joints exceed kMaxGltfJoints (" + std::to_string(kMaxGltfJoints) + ")";
      return false;
    }
    std::vector<glm::mat4> inverseBind(skin.joints.size(), glm::mat4(1.0f));
    if (skin.inverseBindMatrices >= 0) {
      std::vector<float> ibm;
      if (!read_floats(model, skin.inverseBindMatrices, 16, ibm, &why)) return false;
      for (std::size_t k = 0; k < skin.joints.size() && (k + 1) * 16 <= ibm.size(); ++k)
        inverseBind[k] = glm::make_mat4(ibm.data() + k * 16);
    }
    for (const int node : skin.joints)
      if (node < 0 || static_cast<std::size_t>(node) >= model.nodes.size()) {
        why = "skin joint out of range";
        return false;
      }
    // A skin that binds joints an earlier skin named otherwise than it: one matrix that takes
    // its bind space into theirs, when one exists (skins of one armature placed apart). Its
    // vertices move by it, and the joints it brings keep matrices in that same space.
    bool haveCorrection = false, agree = true;
    glm::mat4 correction(1.0f);
    for (std::size_t k = 0; k < skin.joints.size(); ++k) {
      const auto known = nodeToJoint.find(skin.joints[k]);
      if (known == nodeToJoint.end()) continue;
      const glm::mat4 ck = glm::inverse(jointBind[known->second]) * inverseBind[k];
      if (!haveCorrection) {
        correction = ck;
        haveCorrection = true;
        continue;
      }
      for (int col = 0; col < 4; ++col)
        for (int row = 0; row < 4; ++row)
          if (!(std::fabs(ck[col][row] - correction[col][row]) <= 1e-4f)) agree = false;
    }
    for (int col = 0; col < 4; ++col)
      for (int row = 0; row < 4; ++row) agree = agree && std::isfinite(correction[col][row]);
    agree = agree && std::fabs(glm::determinant(correction)) > 1e-12f;  // invertible
    if (haveCorrection && !agree) {
      correction = glm::mat4(1.0f);
      add_import_note(c, "skin " + std::to_string(s) +
                             " binds the joints it shares with an earlier skin in another pose; "
                             "its vertices follow the earlier skin's bind");
    }
    bindCorrection[s] = correction;
    const glm::mat4 uncorrect = glm::inverse(correction);
    for (std::size_t k = 0; k < skin.joints.size(); ++k) {
      if (!nodeToJoint.try_emplace(skin.joints[k], jointNodes.size()).second) continue;
      if (jointNodes.size() >= kMaxGltfJoints) {
        why = "the skins' joints together exceed kMaxGltfJoints (" + std::to_string(kMaxGltfJoints) + ")";
        return false;
      }
      jointNodes.push_back(skin.joints[k]);
      jointBind.push_back(inverseBind[k] * uncorrect);
    }
  }
  const std::vector<int>& nodeParent = nodes.parent;
  const std::vector<glm::mat4>& nodeWorld = nodes.world;
  // The nearest joint above a node; at most one step per node, so that a cycle ends.
  auto joint_parent = [&](int node) {
    std::size_t steps = 0;
    for (int p = nodeParent[static_cast<std::size_t>(node)]; p >= 0 && steps < model.nodes.size();
         p = nodeParent[static_cast<std::size_t>(p)], ++steps)
      if (nodeToJoint.count(p)) return p;
    return -1;
  };
  // Parents before their children, without recursion.
  std::vector<std::size_t> order, chain;
  std::vector<char> placed(jointNodes.size(), 0);
  for (std::size_t k = 0; k < jointNodes.size(); ++k) {
    chain.clear();
    for (std::size_t j = k; !placed[j];) {
      placed[j] = 1;
      chain.push_back(j);
      const int p = joint_parent(jointNodes[j]);
      if (p < 0) break;
      j = nodeToJoint[p];
    }
    order.insert(order.end(), chain.rbegin(), chain.rend());
  }
  std::vector<int> jointToCharacter(jointNodes.size(), -1);
  for (std::size_t o = 0; o < order.size(); ++o) jointToCharacter[order[o]] = static_cast<int>(o);
  for (std::size_t k : order) {
    const int node = jointNodes[k];
    const tinygltf::Node& n = model.nodes[static_cast<std::size_t>(node)];
    Joint j;
    j.name = n.name.empty() ? "joint" + std::to_string(node) : n.name;
    const int p = joint_parent(node);
    j.parent = p >= 0 ? jointToCharacter[nodeToJoint[p]] : -1;
    // Parents first: a cycle of joints (malformed) is cut where it would break that.
    if (j.parent >= static_cast<int>(c.joints.size())) j.parent = -1;
    // A root joint carries the transforms of its non-joint ancestors.
    const glm::mat4 local =
        p >= 0 ? glm::inverse(nodeWorld[static_cast<std::size_t>(p)]) * nodeWorld[static_cast<std::size_t>(node)]
               : nodeWorld[static_cast<std::size_t>(node)];
    decompose(local, j.restTranslation, j.restRotation, j.restScale);
    j.inverseBind = jointBind[k];
    c.joints.push_back(j);
  }
  for (std::size_t s = 0; s < model.skins.size(); ++s) {
    const tinygltf::Skin& skin = model.skins[s];
    skinJointToCharacter[s].resize(skin.joints.size());
    for (std::size_t k = 0; k < skin.joints.size(); ++k)
      skinJointToCharacter[s][k] = jointToCharacter[nodeToJoint[skin.joints[k]]];
  }
  return true;
}

}  // namespace vagus::gltf_detail
