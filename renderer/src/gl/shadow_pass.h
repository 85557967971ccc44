// The key light's variance shadow map (Donnelly & Lauritzen 2006): moments (z, z^2) of the
// skin seen from the light, blurred by a separable Gaussian so that the penumbra is soft and
// one bilinear fetch shades a pixel, then mipmapped (face.frag widens the penumbra with the
// distance to the occluder through them).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "gl/gl_handles.h"
#include "gl/mesh_upload.h"
#include "gl/material_textures.h"
#include "gl/shader_program.h"
#include "vagus/renderer.h"

namespace vagus::gl {

inline constexpr int kDefaultShadowMapSize = 256;

// LightRig::keyShadowSoftness with its default: the Gaussian sigma of the edge, in metres.
float shadow_softness(const LightRig& light);

class ShadowPass {
 public:
  bool load(const std::filesystem::path& shaderDir, std::string& error);
  // The map, `size` texels square, over a scene of `sceneRadius` metres.
  void create(int size, float sceneRadius);

  // Whether the map drawn last still holds: the same light, and no vertex moved by more than
  // `reuseTexels` texels (RendererDesc::shadowReuseTexels) since: a sub-texel change is
  // invisible through the soft filter.
  bool current(const glm::mat4& lightViewProj, const MeshUpload& mesh, float reuseTexels) const;
  // Draws the moments of the skin and of an imported avatar's hair (the eyes, teeth and
  // tongue lie inside the skin; blended parts cast nothing), alpha-masked parts through their
  // base colour's alpha; blurs and mipmaps them. `fullScreen`: an empty vertex array.
  // The opaque casters are drawn with their coarse triangles where they have them
  // (Part::coarseCount: the live tier's).
  void draw(const glm::mat4& lightViewProj, const MeshUpload& mesh, CullState& cull,
            const LightRig& light, const GlVertexArray& fullScreen, const Character& character,
            const MaterialTextures& textures);

  GLuint moments() const { return moments_.id(); }
  int size() const { return size_; }
  float texel_world() const { return texelWorld_; }  // one texel in metres
  // The moments program, through uLightViewProj: with colour writes masked, the mouth's proxy
  // boxes are drawn with it too.
  Program& depth_program() { return shadow_; }

 private:
  Program shadow_, blur_, alphaTest_;
  int size_ = kDefaultShadowMapSize;
  float texelWorld_ = 0.0f;
  // framebuffer_: moments + depth; the blur goes moments -> temp (x) -> moments (y).
  GlFramebuffer framebuffer_, tempFramebuffer_, blurFramebuffer_;
  GlRenderbuffer depth_;
  GlTexture moments_, temp_;
  bool valid_ = false;
  glm::mat4 matrix_{0.0f};
  std::vector<glm::vec3> positions_;  // the mesh the map was drawn from
};

}  // namespace vagus::gl
