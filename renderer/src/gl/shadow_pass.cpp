#include "gl/shadow_pass.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>

#include <glm/gtc/type_ptr.hpp>

namespace vagus::gl {
namespace {

constexpr float kDefaultShadowSoftness = 0.0035f;  // metres, Gaussian sigma of the edge
constexpr int kShadowBlurTaps = 4;                 // per side, see shadow_blur.frag
constexpr float kDefaultShadowReuseTexels = 0.5f;
constexpr int kShadowMaxLevel = 4;

}  // namespace

float shadow_softness(const LightRig& light) {
  return light.keyShadowSoftness == 0.0f ? kDefaultShadowSoftness
                                         : std::max(light.keyShadowSoftness, 0.0f);
}

bool ShadowPass::load(const std::filesystem::path& shaderDir, std::string& error) {
  return shadow_.load(shaderDir, "shadow.vert", "shadow.frag", error) &&
         alphaTest_.load(shaderDir, "shadow.vert", "shadow.frag", error,
                         "#define VAGUS_ALPHA_TEST 1\n") &&
         blur_.load(shaderDir, "fullscreen.vert", "shadow_blur.frag", error);
}

void ShadowPass::create(int size, float sceneRadius) {
  size_ = size;
  texelWorld_ = 2.0f * sceneRadius / static_cast<float>(size_);
  // RG32F moments (16-bit floats lack the precision for z^2), linear filtering.
  texture_target(GL_RG32F, size_, size_, moments_, framebuffer_, true);
  // The shaders read levels 0 to 4 (face.frag's kWideShadowLod): the rest is not generated.
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, kShadowMaxLevel);
  depth_ = GlRenderbuffer::create();
  glBindRenderbuffer(GL_RENDERBUFFER, depth_.id());
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, size_, size_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_.id());
  texture_target(GL_RG32F, size_, size_, temp_, tempFramebuffer_);
  blurFramebuffer_ = GlFramebuffer::create();
  glBindFramebuffer(GL_FRAMEBUFFER, blurFramebuffer_.id());
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, moments_.id(), 0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

bool ShadowPass::current(const glm::mat4& lightViewProj, const MeshUpload& mesh,
                         float reuseTexels) const {
  bool current = valid_ && lightViewProj == matrix_;
  if (current && mesh.changed()) {
    const std::vector<glm::vec3>& positions = mesh.positions();
    const float reuse = reuseTexels == 0.0f ? kDefaultShadowReuseTexels : reuseTexels;
    const float limit = reuse * texelWorld_;
    const float limit2 = reuse > 0.0f ? limit * limit : -1.0f;
    const std::size_t n = std::min(positions_.size(), positions.size());
    current = n == positions.size();
    for (std::size_t i = 0; i < n && current; ++i) {
      const glm::vec3 d = positions[i] - positions_[i];
      current = glm::dot(d, d) <= limit2;
    }
  }
  return current;
}

void ShadowPass::draw(const glm::mat4& lightViewProj, const MeshUpload& mesh, CullState& cull,
                      const LightRig& light, const GlVertexArray& fullScreen,
                      const Character& character, const MaterialTextures& textures) {
  valid_ = true;
  matrix_ = lightViewProj;
  positions_ = mesh.positions();
  glFrontFace(GL_CCW);
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_.id());
  glViewport(0, 0, size_, size_);
  glClearColor(1.0f, 1.0f, 0.0f, 0.0f);  // nothing: the far plane (z = 1, z^2 = 1)
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glUseProgram(shadow_.id());
  glUniformMatrix4fv(shadow_.uniform("uLightViewProj"), 1, GL_FALSE,
                     glm::value_ptr(lightViewProj));
  auto casts = [](const Part& part) {
    return !part.transparent &&
           (part.kind == MaterialKind::Skin || part.kind == MaterialKind::Hair);
  };
  for (const Part& part : mesh.parts()) {
    if (!casts(part) || part.mask) continue;
    cull.set(part.cull);
    draw_coarse(part);
  }
  bool alphaTest = false;
  for (const Part& part : mesh.parts()) {
    if (!casts(part) || !part.mask || part.material < 0 ||
        static_cast<std::size_t>(part.material) >= character.materials.size())
      continue;
    if (!alphaTest) {
      glUseProgram(alphaTest_.id());
      glUniformMatrix4fv(alphaTest_.uniform("uLightViewProj"), 1, GL_FALSE,
                         glm::value_ptr(lightViewProj));
      alphaTest = true;
    }
    textures.bind_alpha_test(alphaTest_,
                             character.materials[static_cast<std::size_t>(part.material)]);
    cull.set(part.cull);
    draw_part(part);
  }
  // Separable Gaussian blur of the moments: x into the temporary, y back.
  const float sigma = shadow_softness(light) / texelWorld_;  // texels
  if (sigma > 0.25f) {
    // Taps at +-1..kShadowBlurTaps steps; the kernel reaches 2 sigma.
    const float step = 2.0f * sigma / static_cast<float>(kShadowBlurTaps);
    std::array<float, kShadowBlurTaps + 1> weights{};
    float sum = 0.0f;
    for (int i = 0; i <= kShadowBlurTaps; ++i) {
      const float x = static_cast<float>(i) * step;
      weights[static_cast<std::size_t>(i)] = std::exp(-0.5f * x * x / (sigma * sigma));
      sum += (i == 0 ? 1.0f : 2.0f) * weights[static_cast<std::size_t>(i)];
    }
    for (float& w : weights) w /= sum;
    glDisable(GL_DEPTH_TEST);
    cull.disable();
    glUseProgram(blur_.id());
    glUniform1i(blur_.uniform("uImage"), 0);
    glUniform1fv(blur_.uniform("uWeights"), kShadowBlurTaps + 1, weights.data());
    glActiveTexture(GL_TEXTURE0);
    glBindVertexArray(fullScreen.id());
    const float texel = 1.0f / static_cast<float>(size_);
    glBindFramebuffer(GL_FRAMEBUFFER, tempFramebuffer_.id());
    glBindTexture(GL_TEXTURE_2D, moments_.id());
    glUniform2f(blur_.uniform("uStep"), step * texel, 0.0f);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindFramebuffer(GL_FRAMEBUFFER, blurFramebuffer_.id());
    glBindTexture(GL_TEXTURE_2D, temp_.id());
    glUniform2f(blur_.uniform("uStep"), 0.0f, step * texel);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    mesh.bind();
    glEnable(GL_DEPTH_TEST);
  }
  glBindTexture(GL_TEXTURE_2D, moments_.id());
  glGenerateMipmap(GL_TEXTURE_2D);
}

}  // namespace vagus::gl
