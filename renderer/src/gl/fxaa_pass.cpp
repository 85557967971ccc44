#include "gl/fxaa_pass.h"

namespace vagus::gl {

bool FxaaPass::load(const std::filesystem::path& shaderDir, std::string& error) {
  return fxaa_.load(shaderDir, "fullscreen.vert", "fxaa.frag", error);
}

bool FxaaPass::create_targets(int width, int height, std::string& error) {
  Targets& t = targets_;
  if (!texture_target(GL_RGBA8, width, height, t.resolveColour, t.resolveFramebuffer) ||
      (on_ && !texture_target(GL_RGBA8, width, height, t.fxaaColour, t.fxaaFramebuffer))) {
    error = "colour framebuffer incomplete";
    return false;
  }
  return true;
}

void FxaaPass::release_targets() { targets_ = {}; }

void FxaaPass::run(GLuint source, int width, int height, bool shaded,
                   const GlVertexArray& fullScreen) {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, source);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, targets_.resolveFramebuffer.id());
  glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
  if (on_ && shaded) {
    glBindFramebuffer(GL_FRAMEBUFFER, targets_.fxaaFramebuffer.id());
    glDisable(GL_DEPTH_TEST);
    glUseProgram(fxaa_.id());
    glUniform1i(fxaa_.uniform("uImage"), 0);
    glUniform2f(fxaa_.uniform("uTexel"), 1.0f / width, 1.0f / height);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, targets_.resolveColour.id());
    glBindVertexArray(fullScreen.id());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glEnable(GL_DEPTH_TEST);
  } else if (on_) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, targets_.resolveFramebuffer.id());
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, targets_.fxaaFramebuffer.id());
    glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT,
                      GL_NEAREST);
  }
}

}  // namespace vagus::gl
