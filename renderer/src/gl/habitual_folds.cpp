#include "gl/habitual_folds.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <span>
#include <utility>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "gl/crease_field.h"
#include "vagus/face_state.h"
#include "vagus/tension_map.h"

namespace vagus::gl {
namespace {

// The actions whose folds stay as fine lines (habitual_folds.h), each at its apex.
struct FoldPose {
  std::initializer_list<int> aus;
  float headPitch = 0.0f;  // radians: the neck folds when the head bows or lifts
};
const std::array<FoldPose, 9> kFoldPoses = {{
    {{1, 2}},        // forehead lines
    {{4}},           // glabellar lines
    {{6, 7}},        // crow's feet, the lines under the eyes
    {{9}},           // the bridge of the nose
    {{10, 12}},      // the nasolabial fold
    {{18, 23, 24}},  // lip lines
    {{17}},          // the chin
    {{}, 0.35f},     // the neck, bowed
    {{}, -0.35f},    // and lifted
}};

}  // namespace

std::vector<glm::vec3> habitual_folds(const Character& character, CharacterRig& rig) {
  const std::size_t n = character.positions.size();
  std::vector<glm::vec3> out(n, glm::vec3(0.0f));
  if (n == 0 || character.indices.empty()) return out;
  const TensionMap tension(character.positions, character.indices);
  const CreaseField creases(character);
  if (creases.vertex_count() != n || creases.triangle_count() == 0) return out;
  std::vector<glm::vec2> compression(n), q(n);
  // Per vertex: sum of c^2 q, sum of c^2, deepest c.
  std::vector<glm::vec2> direction(n, glm::vec2(0.0f));
  std::vector<float> weight(n, 0.0f);
  for (const FoldPose& pose : kFoldPoses) {
    FaceState state;
    state.character = character.name;
    for (int au : pose.aus) state.actionUnits.set(au, Side::Both, 1.0f);
    state.head.pitch = pose.headPitch;
    const DeformedMesh& mesh = rig.update(state);
    if (!tension.compute(mesh.positions, compression) || !creases.compute(mesh.positions, q))
      continue;
    for (std::size_t i = 0; i < n; ++i) {
      const float c = compression[i].y;
      if (!(c > 0.0f)) continue;
      direction[i] += c * c * q[i];
      weight[i] += c * c;
      out[i].z = std::max(out[i].z, std::min(c, 1.0f));
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (weight[i] <= 0.0f) continue;
    const glm::vec2 d = direction[i] / weight[i];
    const float length = glm::length(d);
    // Folds that ran every way (no direction) leave no line.
    if (length < 1e-3f) {
      out[i] = glm::vec3(0.0f);
      continue;
    }
    out[i] = glm::vec3(d / length, out[i].z * std::min(length / 0.3f, 1.0f));
  }
  return out;
}

}  // namespace vagus::gl
