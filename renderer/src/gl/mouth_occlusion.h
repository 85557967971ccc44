// The mouth interior is drawn only when its proxy shows past the skin (an occlusion query,
// then conditional rendering): about 19k of ICT's 52k triangles. The proxy is one box per
// cell of a kMouthGrid x kMouthGrid grid over the interior's frontal extent: each box holds
// the triangles whose rest centroid falls in its cell, so together they hold every mouth
// triangle, and they hug its shape (one box would poke through the cheeks).
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "gl/gl_handles.h"
#include "gl/mesh_upload.h"
#include "gl/shader_program.h"
#include "vagus/character.h"

namespace vagus::gl {

class MouthOcclusion {
 public:
  // The mouth triangles of the rest mesh, their cells and the boxes' buffers. A character
  // without a mouth interior gets no query: active() is false.
  void create(const Character& character);
  bool active() const { return static_cast<bool>(query_); }
  // The mesh moved: the boxes are fitted again before the next query.
  void mesh_moved() { dirty_ = true; }

  // Draws the boxes, invisible, against the depth of what is drawn so far (the skin) with
  // `depthOnly` (a program taking uLightViewProj) and makes the following draws conditional
  // on any sample of them passing (until glEndConditionalRender). The boxes contain every
  // mouth triangle, so boxes hidden behind the lips hide them all. Leaves the mesh's vertex
  // array bound.
  void begin(const Character& character, const MeshUpload& mesh, Program& depthOnly,
             const glm::mat4& viewProj, const CullState& cull);
  // Whether no sample of the boxes passed; only once the frame has been read back (the
  // result is then available).
  bool hidden() const;

 private:
  static constexpr int kMouthGrid = 8;
  void update_boxes(const Character& character, const MeshUpload& mesh);

  std::vector<std::uint32_t> triangles_;  // first index of each mouth triangle
  std::vector<std::uint8_t> cells_;       // its cell
  int boxes_ = 0;
  GlVertexArray vao_;
  GlBuffer vbo_, ibo_;
  GlQuery query_;
  bool dirty_ = true;
};

}  // namespace vagus::gl
