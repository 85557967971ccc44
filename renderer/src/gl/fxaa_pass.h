// The frame's last steps: the face pass's (multisampled) framebuffer resolved into a
// texture, then, with RendererDesc::fxaa, FXAA (fxaa.frag) into another; readback and the
// window read the last.
#pragma once

#include <filesystem>
#include <string>

#include "gl/gl_handles.h"
#include "gl/shader_program.h"

namespace vagus::gl {

class FxaaPass {
 public:
  bool load(const std::filesystem::path& shaderDir, std::string& error);
  void set_enabled(bool on) { on_ = on; }
  bool create_targets(int width, int height, std::string& error);
  void release_targets();

  // Resolves `source`; then FXAA where `shaded` (debug views are copied unfiltered).
  // `fullScreen`: an empty vertex array.
  void run(GLuint source, int width, int height, bool shaded, const GlVertexArray& fullScreen);
  // The framebuffer holding the finished frame.
  GLuint output() const {
    return on_ ? targets_.fxaaFramebuffer.id() : targets_.resolveFramebuffer.id();
  }

 private:
  struct Targets {
    GlFramebuffer resolveFramebuffer, fxaaFramebuffer;
    GlTexture resolveColour, fxaaColour;
  };
  Program fxaa_;
  bool on_ = false;
  Targets targets_;
};

}  // namespace vagus::gl
