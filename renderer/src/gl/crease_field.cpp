#include "gl/crease_field.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace vagus::gl {

CreaseField::CreaseField(const Character& character) {
  vertexCount_ = character.positions.size();
  const std::size_t n = vertexCount_;
  if (character.uvs.size() < n) return;
  for (const Submesh& sm : character.submeshes) {
    if (sm.material < 0 || static_cast<std::size_t>(sm.material) >= character.materials.size() ||
        character.materials[static_cast<std::size_t>(sm.material)].kind != MaterialKind::Skin)
      continue;
    for (std::uint32_t k = 0; k + 2 < sm.indexCount; k += 3) {
      const std::size_t first = static_cast<std::size_t>(sm.firstIndex) + k;
      if (first + 2 >= character.indices.size()) break;
      Triangle t{};
      t.a = character.indices[first];
      t.b = character.indices[first + 1];
      t.c = character.indices[first + 2];
      if (t.a >= n || t.b >= n || t.c >= n) continue;
      const glm::vec2 du1 = character.uvs[t.b] - character.uvs[t.a];
      const glm::vec2 du2 = character.uvs[t.c] - character.uvs[t.a];
      const float det = du1.x * du2.y - du2.x * du1.y;
      const glm::vec3 e1 = character.positions[t.b] - character.positions[t.a];
      const glm::vec3 e2 = character.positions[t.c] - character.positions[t.a];
      const float area = 0.5f * glm::length(glm::cross(e1, e2));
      if (std::abs(det) < kMinArea || area < kMinArea) continue;
      // D = [du1 du2]; D^-1 = [[du2.y, -du2.x], [-du1.y, du1.x]] / det.
      t.inv00 = du2.y / det;
      t.inv01 = -du2.x / det;
      t.inv10 = -du1.y / det;
      t.inv11 = du1.x / det;
      const glm::vec3 ju = e1 * t.inv00 + e2 * t.inv10;
      const glm::vec3 jv = e1 * t.inv01 + e2 * t.inv11;
      t.g0xx = glm::dot(ju, ju);
      t.g0xy = glm::dot(ju, jv);
      t.g0yy = glm::dot(jv, jv);
      const float trace = t.g0xx + t.g0yy;
      if (!(trace > 0.0f) || !std::isfinite(trace)) continue;
      t.invHalfTrace = 2.0f / trace;
      t.weight = area;
      triangles_.push_back(t);
    }
  }
  accumulated_.assign(n, glm::vec3(0.0f));
}

bool CreaseField::compute(std::span<const glm::vec3> current, std::span<glm::vec2> out) const {
  if (current.size() != vertexCount_ || out.size() != vertexCount_ || triangles_.empty())
    return false;
  std::fill(accumulated_.begin(), accumulated_.end(), glm::vec3(0.0f));
  for (const Triangle& t : triangles_) {
    const glm::vec3 e1 = current[t.b] - current[t.a];
    const glm::vec3 e2 = current[t.c] - current[t.a];
    const glm::vec3 ju = e1 * t.inv00 + e2 * t.inv10;
    const glm::vec3 jv = e1 * t.inv01 + e2 * t.inv11;
    const float sxx = (glm::dot(ju, ju) - t.g0xx) * t.invHalfTrace;
    const float sxy = (glm::dot(ju, jv) - t.g0xy) * t.invHalfTrace;
    const float syy = (glm::dot(jv, jv) - t.g0yy) * t.invHalfTrace;
    // Doubled-angle vector of the most negative principal direction, times anisotropy.
    const glm::vec3 q(-0.5f * (sxx - syy) * t.weight, -sxy * t.weight, t.weight);
    accumulated_[t.a] += q;
    accumulated_[t.b] += q;
    accumulated_[t.c] += q;
  }
  for (std::size_t i = 0; i < vertexCount_; ++i) {
    const glm::vec3 acc = accumulated_[i];
    if (!(acc.z > 0.0f)) {
      out[i] = glm::vec2(0.0f);
      continue;
    }
    glm::vec2 q = glm::vec2(acc.x, acc.y) / (acc.z * kSaturation);
    const float len = glm::length(q);
    if (!std::isfinite(len)) q = glm::vec2(0.0f);
    else if (len > 1.0f) q /= len;
    out[i] = q;
  }
  return true;
}

}  // namespace vagus::gl
