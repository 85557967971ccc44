#include "gl/hair_pass.h"

#include <algorithm>
#include <array>
#include <vector>

#include <glm/gtc/type_ptr.hpp>

#include "enum_names.h"
#include "gl/hair_maps.h"
#include "gl/mesh_lod.h"

namespace vagus {

namespace {
constexpr std::array<const char*, 2> kHairStyleNames{"none", "short"};
}  // namespace

const char* hair_style_name(HairStyle style) { return detail::enum_name(kHairStyleNames, style); }

bool parse_hair_style(const std::string& name, HairStyle& style) {
  return detail::parse_enum_name(kHairStyleNames, name, style);
}

namespace gl {
namespace {

constexpr glm::vec3 kDefaultHairColour{0.030f, 0.019f, 0.012f};  // dark brown, linear
constexpr float kDefaultHairLength = 0.014f;  // metres at the crown
// Layer 0 floats this far above the skin, clear of its depth.
constexpr float kRootLift = 0.0003f;

// The strand lattice's tile: 16 cells (14 mm) a side, 4 texels per cell, 1 MiB.
constexpr int kStrandFieldCells = 16;
constexpr int kStrandFieldTexelsPerCell = 4;
constexpr GLenum kStrandFieldUnit = GL_TEXTURE4;

// Rest position, comb direction, coverage, shape, and the root layer's sag (hair.vert).
constexpr std::size_t kStrandFloats = 12;

// The scalp's full density, where coarse triangles may stand in for fine ones (a vertex's
// coverage, HairLayout::strands' w), and how coarse they are: at most 0.4 mm off the fine
// surface, against hairs of 14 mm.
constexpr float kFullCoverage = 0.999f;
constexpr LodTarget kScalpLod{0.25f, 4e-4f, true};

// What the shells are drawn over: the brows' triangles, then the scalp's. With `coarse` the
// scalp's band at the hairline stays whole (its coverage and length change from vertex to
// vertex, which coarse triangles would smear) and its full-density inside is simplified up to
// the band (its border locked, so the two meet without a crack).
struct HairIndices {
  std::vector<std::uint32_t> indices;
  std::size_t brows = 0, scalp = 0;
  float errorMetres = 0.0f;  // how far the scalp's coarse facets leave the skin
  std::vector<bool> coarse;  // per vertex: a corner of a coarse facet
};
HairIndices hair_indices(const Character& c, const HairLayout& layout, bool coarse) {
  const auto& in = layout.indices;
  HairIndices out;
  out.brows = std::min(layout.browIndexCount, in.size()) / 3 * 3;
  out.indices = in;
  out.indices.resize(out.brows + (in.size() - out.brows) / 3 * 3);
  out.scalp = out.indices.size() - out.brows;
  if (!coarse) return out;
  std::vector<std::uint32_t> band, inside;
  auto full = [&](std::uint32_t v) {
    return v < layout.strands.size() && layout.strands[v].w >= kFullCoverage;
  };
  for (std::size_t k = out.brows; k < out.indices.size(); k += 3) {
    const bool whole = full(in[k]) && full(in[k + 1]) && full(in[k + 2]);
    std::vector<std::uint32_t>& to = whole ? inside : band;
    to.insert(to.end(), in.begin() + static_cast<std::ptrdiff_t>(k),
              in.begin() + static_cast<std::ptrdiff_t>(k + 3));
  }
  float error = 0.0f;
  const std::vector<std::uint32_t> simplified =
      coarse_triangles(c.positions, inside, kScalpLod, &error);
  if (simplified.empty()) return out;
  out.indices.resize(out.brows);
  out.indices.insert(out.indices.end(), band.begin(), band.end());
  out.indices.insert(out.indices.end(), simplified.begin(), simplified.end());
  out.scalp = band.size() + simplified.size();
  out.errorMetres = error;
  out.coarse.assign(c.positions.size(), false);
  for (std::uint32_t v : simplified) out.coarse[v] = true;
  return out;
}

}  // namespace

bool HairPass::load(const std::filesystem::path& dir, std::string& error,
                    const std::string& tierDefines) {
  std::string library;
  return read_shader_library(dir, "hair_light.glsl", library, error) &&
         program_.load(dir, "hair.vert", "face.frag", error,
                       tierDefines + "#define VAGUS_HAIR 1\n" + library);
}

void HairPass::create(const Character& c, const MeshUpload& mesh, bool coarse) {
  const HairLayout layout = compute_hair_layout(c);
  const HairIndices hair = hair_indices(c, layout, coarse);
  browCount_ = static_cast<GLsizei>(hair.brows);
  scalpCount_ = static_cast<GLsizei>(hair.scalp);
  if (browCount_ + scalpCount_ == 0) return;
  std::vector<float> data(c.positions.size() * kStrandFloats);
  for (std::size_t i = 0; i < c.positions.size(); ++i) {
    float* d = data.data() + i * kStrandFloats;
    const glm::vec4& s = layout.strands[i];
    d[0] = c.positions[i].x;
    d[1] = c.positions[i].y;
    d[2] = c.positions[i].z;
    d[3] = s.x;
    d[4] = s.y;
    d[5] = s.z;
    d[6] = s.w;
    for (int k = 0; k < 4; ++k) d[7 + k] = layout.shape[i][k];
    // A coarse facet of the convex scalp sinks up to its error under the skin: the root
    // layer rises by as much at its corners (hair.vert).
    d[11] = i < hair.coarse.size() && hair.coarse[i] ? hair.errorMetres : 0.0f;
  }
  vao_ = GlVertexArray::create();
  glBindVertexArray(vao_.id());
  glBindBuffer(GL_ARRAY_BUFFER, mesh.position_buffer());
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
  glBindBuffer(GL_ARRAY_BUFFER, mesh.normal_buffer());
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
  strandVbo_ = GlBuffer::create();
  glBindBuffer(GL_ARRAY_BUFFER, strandVbo_.id());
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)),
               data.data(), GL_STATIC_DRAW);
  constexpr GLsizei kStride = kStrandFloats * sizeof(float);
  glEnableVertexAttribArray(3);
  glVertexAttribPointer(3, 3, GL_FLOAT, GL_FALSE, kStride, nullptr);
  glEnableVertexAttribArray(7);
  glVertexAttribPointer(7, 4, GL_FLOAT, GL_FALSE, kStride,
                        reinterpret_cast<void*>(3 * sizeof(float)));
  glEnableVertexAttribArray(8);
  glVertexAttribPointer(8, 4, GL_FLOAT, GL_FALSE, kStride,
                        reinterpret_cast<void*>(7 * sizeof(float)));
  glEnableVertexAttribArray(12);
  glVertexAttribPointer(12, 1, GL_FLOAT, GL_FALSE, kStride,
                        reinterpret_cast<void*>(11 * sizeof(float)));
  glBindVertexArray(0);

  const std::vector<std::uint8_t> field =
      make_strand_field(kStrandFieldCells, kStrandFieldTexelsPerCell, 1u);
  const int size = kStrandFieldCells * kStrandFieldTexelsPerCell;
  strandField_ = GlTexture::create();
  glActiveTexture(kStrandFieldUnit);
  glBindTexture(GL_TEXTURE_3D, strandField_.id());
  glTexImage3D(GL_TEXTURE_3D, 0, GL_RGBA8, size, size, size, 0, GL_RGBA, GL_UNSIGNED_BYTE,
               field.data());
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_3D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  for (GLenum wrap : {GL_TEXTURE_WRAP_S, GL_TEXTURE_WRAP_T, GL_TEXTURE_WRAP_R})
    glTexParameteri(GL_TEXTURE_3D, wrap, GL_REPEAT);
  glActiveTexture(GL_TEXTURE0);

  glBindVertexArray(vao_.id());
  ibo_ = GlBuffer::create();
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_.id());
  glBufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(hair.indices.size() * sizeof(std::uint32_t)),
               hair.indices.data(), GL_STATIC_DRAW);
  glBindVertexArray(0);
}

void HairPass::draw(const FaceUniforms& u, const HairDesc& hair, CullState& cull) {
  if (!active(hair)) return;
  const int shells = hair.shells > 0 ? std::clamp(hair.shells, 2, kMaxHairShells)
                                     : kDefaultHairShells;
  glUseProgram(program_.id());
  set_face_uniforms(program_, u);
  const glm::vec3 colour = glm::length(hair.colour) > 0.0f ? hair.colour : kDefaultHairColour;
  glUniform3fv(program_.uniform("uHairColour"), 1, glm::value_ptr(glm::max(colour, 0.0f)));
  glUniform1f(program_.uniform("uHairLength"),
              hair.length > 0.0f ? std::min(hair.length, 0.1f) : kDefaultHairLength);
  glUniform1f(program_.uniform("uBrowLength"), kBrowLength);
  glUniform1i(program_.uniform("uShellCount"), shells);
  glUniform1i(program_.uniform("uStrandField"), 4);
  glUniform1f(program_.uniform("uStrandFieldCells"), static_cast<float>(kStrandFieldCells));
  glActiveTexture(kStrandFieldUnit);
  glBindTexture(GL_TEXTURE_3D, strandField_.id());
  glActiveTexture(GL_TEXTURE0);
  glUniformMatrix3fv(program_.uniform("uHeadRotation"), 1, GL_FALSE,
                     glm::value_ptr(u.mesh.head_rotation()));
  cull.set(true);
  glEnable(GL_BLEND);
  glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  glUniform1f(program_.uniform("uRootLift"), kRootLift);
  glBindVertexArray(vao_.id());
  // The bald head keeps its brows (the first of the indices).
  const GLsizei count = browCount_ + (hair.style == HairStyle::None ? 0 : scalpCount_);
  glDrawElementsInstanced(GL_TRIANGLES, count, GL_UNSIGNED_INT, nullptr, shells);
  glBindVertexArray(0);
  glDisable(GL_BLEND);
}

}  // namespace gl
}  // namespace vagus
