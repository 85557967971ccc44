#include "gl/deferred_skin.h"

#include <cstddef>

namespace vagus::gl {

bool DeferredSkin::load(const std::filesystem::path& shaderDir, std::string& error,
                        const std::string& tierDefines, bool subsurface) {
  subsurface_ = subsurface;
  const std::string deferred = tierDefines + "#define VAGUS_SKIN 1\n#define VAGUS_DEFERRED 1\n";
  if (!gbuffer_.load(shaderDir, "face.vert", "skin_gbuffer.frag", error, tierDefines) ||
      !shading_.load(shaderDir, "fullscreen.vert", "face.frag", error,
                     deferred + (subsurface ? "#define VAGUS_SSS 1\n" : "")))
    return false;
  return !subsurface ||
         (sss_.load(shaderDir, error) &&
          composite_.load(shaderDir, "fullscreen.vert", "face.frag", error,
                          deferred + "#define VAGUS_SSS_COMPOSITE 1\n"));
}

bool DeferredSkin::create_targets(int width, int height, GLuint depth, std::string& error) {
  static constexpr GLenum kFormats[kGBufferTargets] = {GL_RGBA32F, GL_RGBA32UI, GL_RGBA8};
  targets_.framebuffer = GlFramebuffer::create();
  glBindFramebuffer(GL_FRAMEBUFFER, targets_.framebuffer.id());
  std::array<GLenum, kGBufferTargets> attachments{};
  for (int i = 0; i < kGBufferTargets; ++i) {
    GlTexture& tex = targets_.textures[static_cast<std::size_t>(i)];
    tex = GlTexture::create();
    glBindTexture(GL_TEXTURE_2D, tex.id());
    glTexStorage2D(GL_TEXTURE_2D, 1, kFormats[i], width, height);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    attachments[static_cast<std::size_t>(i)] = GL_COLOR_ATTACHMENT0 + static_cast<GLenum>(i);
    glFramebufferTexture2D(GL_FRAMEBUFFER, attachments[static_cast<std::size_t>(i)],
                           GL_TEXTURE_2D, tex.id(), 0);
  }
  glDrawBuffers(kGBufferTargets, attachments.data());
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    error = "G-buffer incomplete at " + std::to_string(width) + "x" + std::to_string(height);
    return false;
  }
  return !subsurface_ || sss_.create_targets(width, height, depth, error);
}

void DeferredSkin::release_targets() {
  targets_ = {};
  sss_.release_targets();
}

void DeferredSkin::fill(const std::vector<Part>& parts, CullState& cull) {
  glBindFramebuffer(GL_FRAMEBUFFER, targets_.framebuffer.id());
  // Every target is cleared (the integer one cannot take glClear): pixels beside the skin
  // enter the shading pass's screen-space differences, which must not depend on what an
  // earlier frame left there (its discontinuity test sees a cleared neighbour as far away).
  const GLfloat zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
  const GLuint zeroBits[4] = {0u, 0u, 0u, 0u};
  glClearBufferfv(GL_COLOR, 0, zero);
  glClearBufferuiv(GL_COLOR, 1, zeroBits);
  glClearBufferfv(GL_COLOR, 2, zero);
  glClear(GL_DEPTH_BUFFER_BIT);
  glUseProgram(gbuffer_.id());
  for (const Part& part : parts) {
    if (!takes(part)) continue;
    cull.set(part.cull);
    draw_part(part);
  }
}

// One full-screen triangle just in front of the far plane, passing the depth test (GREATER,
// no writes) only where the skin lies, so the rasteriser's early depth test skips the
// background in whole blocks.
void DeferredSkin::shade(CullState& cull, const GlVertexArray& fullScreen,
                         const MeshUpload& mesh, GLuint colour, const glm::vec3& cameraPos,
                         float pixelFootprint) {
  for (int i = 0; i < kGBufferTargets; ++i) {
    glActiveTexture(GL_TEXTURE0 + static_cast<GLenum>(kGBufferFirstUnit + i));
    glBindTexture(GL_TEXTURE_2D, targets_.textures[static_cast<std::size_t>(i)].id());
  }
  if (subsurface_) sss_.begin_shading();
  glUseProgram(shading_.id());
  cull.disable();
  glDepthFunc(GL_GREATER);
  glDepthMask(GL_FALSE);
  glBindVertexArray(fullScreen.id());
  glDrawArrays(GL_TRIANGLES, 0, 3);
  if (subsurface_) {
    sss_.blur(cameraPos, pixelFootprint, kGBufferFirstUnit);  // uGPosition's unit
    glBindFramebuffer(GL_FRAMEBUFFER, colour);
    glUseProgram(composite_.id());
    glUniform1i(composite_.uniform("uSssDiffuse"), kSssFirstUnit);
    glUniform1i(composite_.uniform("uSssSpecular"), kSssFirstUnit + 1);
    glActiveTexture(GL_TEXTURE0 + kSssFirstUnit);
    glBindTexture(GL_TEXTURE_2D, sss_.diffuse());
    glActiveTexture(GL_TEXTURE0 + kSssFirstUnit + 1);
    glBindTexture(GL_TEXTURE_2D, sss_.specular());
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }
  mesh.bind();
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_LEQUAL);
}

}  // namespace vagus::gl
