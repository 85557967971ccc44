#include "gl/mouth_occlusion.h"

#include <algorithm>
#include <array>
#include <limits>

#include <glm/gtc/type_ptr.hpp>

namespace vagus::gl {

void MouthOcclusion::create(const Character& c) {
  const std::size_t n = c.positions.size();
  glm::vec2 mouthLo(std::numeric_limits<float>::max());
  glm::vec2 mouthHi(-std::numeric_limits<float>::max());
  for (const auto& sm : c.submeshes) {
    if (sm.material < 0 || static_cast<std::size_t>(sm.material) >= c.materials.size() ||
        !is_mouth_interior(c.materials[static_cast<std::size_t>(sm.material)].kind))
      continue;
    for (std::uint32_t k = 0; k + 2 < sm.indexCount; k += 3) {
      const std::uint32_t first = sm.firstIndex + k;
      if (first + 2 >= c.indices.size() || c.indices[first] >= n || c.indices[first + 1] >= n ||
          c.indices[first + 2] >= n)
        continue;
      triangles_.push_back(first);
      for (int e = 0; e < 3; ++e) {
        const glm::vec3 p = c.positions[c.indices[first + static_cast<std::uint32_t>(e)]];
        mouthLo = glm::min(mouthLo, glm::vec2(p));
        mouthHi = glm::max(mouthHi, glm::vec2(p));
      }
    }
  }
  for (std::uint32_t first : triangles_) {
    const glm::vec3 centroid = (c.positions[c.indices[first]] + c.positions[c.indices[first + 1]] +
                                c.positions[c.indices[first + 2]]) / 3.0f;
    const glm::vec2 t = (glm::vec2(centroid) - mouthLo) / glm::max(mouthHi - mouthLo, 1e-6f);
    const int cx = std::clamp(static_cast<int>(t.x * kMouthGrid), 0, kMouthGrid - 1);
    const int cy = std::clamp(static_cast<int>(t.y * kMouthGrid), 0, kMouthGrid - 1);
    cells_.push_back(static_cast<std::uint8_t>(cy * kMouthGrid + cx));
  }
  if (triangles_.empty()) return;
  static constexpr std::uint16_t kBoxIndices[36] = {
      0, 1, 2, 2, 1, 3, 4, 6, 5, 5, 6, 7, 0, 4, 1, 1, 4, 5,
      2, 3, 6, 6, 3, 7, 0, 2, 4, 4, 2, 6, 1, 5, 3, 3, 5, 7};
  constexpr int kCells = kMouthGrid * kMouthGrid;
  std::vector<std::uint16_t> indices;
  for (int box = 0; box < kCells; ++box)
    for (std::uint16_t i : kBoxIndices) indices.push_back(static_cast<std::uint16_t>(box * 8 + i));
  vao_ = GlVertexArray::create();
  glBindVertexArray(vao_.id());
  vbo_ = GlBuffer::create();
  glBindBuffer(GL_ARRAY_BUFFER, vbo_.id());
  glBufferData(GL_ARRAY_BUFFER, kCells * 8 * sizeof(glm::vec3), nullptr, GL_DYNAMIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
  ibo_ = GlBuffer::create();
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_.id());
  glBufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(indices.size() * sizeof(std::uint16_t)), indices.data(),
               GL_STATIC_DRAW);
  glBindVertexArray(0);
  query_ = GlQuery::create();
}

void MouthOcclusion::update_boxes(const Character& c, const MeshUpload& mesh) {
  const std::vector<glm::vec3>& p =
      mesh.positions().size() == c.positions.size() ? mesh.positions() : c.positions;
  constexpr int kCells = kMouthGrid * kMouthGrid;
  std::array<glm::vec3, kCells> lo, hi;
  lo.fill(glm::vec3(std::numeric_limits<float>::max()));
  hi.fill(glm::vec3(-std::numeric_limits<float>::max()));
  for (std::size_t t = 0; t < triangles_.size(); ++t) {
    const std::uint8_t cell = cells_[t];
    for (std::uint32_t e = 0; e < 3; ++e) {
      const glm::vec3 v = p[c.indices[triangles_[t] + e]];
      lo[cell] = glm::min(lo[cell], v);
      hi[cell] = glm::max(hi[cell], v);
    }
  }
  // Empty cells collapse to nothing; filled ones get a millimetre of margin.
  std::vector<glm::vec3> corners;
  corners.reserve(kCells * 8);
  boxes_ = 0;
  for (int cell = 0; cell < kCells; ++cell) {
    if (lo[cell].x > hi[cell].x) continue;
    const glm::vec3 a = lo[cell] - glm::vec3(0.001f), b = hi[cell] + glm::vec3(0.001f);
    for (int k = 0; k < 8; ++k)
      corners.emplace_back(k & 1 ? b.x : a.x, k & 2 ? b.y : a.y, k & 4 ? b.z : a.z);
    ++boxes_;
  }
  glBindBuffer(GL_ARRAY_BUFFER, vbo_.id());
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(corners.size() * sizeof(glm::vec3)),
                  corners.data());
  dirty_ = false;
}

void MouthOcclusion::begin(const Character& character, const MeshUpload& mesh,
                           Program& depthOnly, const glm::mat4& viewProj,
                           const CullState& cull) {
  if (dirty_) update_boxes(character, mesh);
  glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
  glDepthMask(GL_FALSE);
  const bool culled = cull.on();
  if (culled) glDisable(GL_CULL_FACE);
  glUseProgram(depthOnly.id());
  glUniformMatrix4fv(depthOnly.uniform("uLightViewProj"), 1, GL_FALSE, glm::value_ptr(viewProj));
  glBindVertexArray(vao_.id());
  glBeginQuery(GL_ANY_SAMPLES_PASSED, query_.id());
  glDrawElements(GL_TRIANGLES, 36 * boxes_, GL_UNSIGNED_SHORT, nullptr);
  glEndQuery(GL_ANY_SAMPLES_PASSED);
  mesh.bind();
  if (culled) glEnable(GL_CULL_FACE);
  glDepthMask(GL_TRUE);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glBeginConditionalRender(query_.id(), GL_QUERY_WAIT);
}

bool MouthOcclusion::hidden() const {
  GLuint passed = 1;
  glGetQueryObjectuiv(query_.id(), GL_QUERY_RESULT, &passed);
  return passed == 0;
}

}  // namespace vagus::gl
