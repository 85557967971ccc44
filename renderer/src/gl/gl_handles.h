// Move-only owners of OpenGL object names: each deletes its object when it goes, so no pass
// counts or lists its handles. They must go while their context is current (GlRenderer makes
// it current in its destructor, before its members are destroyed). And two texture helpers.
#pragma once

#include <utility>

#include "gl/gl_api.h"

namespace vagus::gl {

template <class Kind>
class GlHandle {
 public:
  GlHandle() = default;
  // Takes the name `id` (0: none).
  explicit GlHandle(GLuint id) : id_(id) {}
  // A new name (glGen*: the object itself comes to be at its first bind).
  static GlHandle create() { return GlHandle(Kind::create()); }
  GlHandle(GlHandle&& other) noexcept : id_(std::exchange(other.id_, 0)) {}
  GlHandle& operator=(GlHandle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, 0);
    }
    return *this;
  }
  GlHandle(const GlHandle&) = delete;
  GlHandle& operator=(const GlHandle&) = delete;
  ~GlHandle() { reset(); }

  GLuint id() const { return id_; }
  explicit operator bool() const { return id_ != 0; }
  void reset() {
    if (id_) Kind::destroy(id_);
    id_ = 0;
  }

 private:
  GLuint id_ = 0;
};

namespace handle_kind {
// The object kinds named by glGen* and freed by glDelete*, one name at a time.
template <void (*Gen)(GLsizei, GLuint*), void (*Delete)(GLsizei, const GLuint*)>
struct Named {
  static GLuint create() {
    GLuint id = 0;
    Gen(1, &id);
    return id;
  }
  static void destroy(GLuint id) { Delete(1, &id); }
};
// Programs are made by glCreateProgram (see Program::load): no create() here.
struct Program {
  static void destroy(GLuint id) { glDeleteProgram(id); }
};
}  // namespace handle_kind

using GlTexture = GlHandle<handle_kind::Named<glGenTextures, glDeleteTextures>>;
using GlBuffer = GlHandle<handle_kind::Named<glGenBuffers, glDeleteBuffers>>;
using GlVertexArray = GlHandle<handle_kind::Named<glGenVertexArrays, glDeleteVertexArrays>>;
using GlFramebuffer = GlHandle<handle_kind::Named<glGenFramebuffers, glDeleteFramebuffers>>;
using GlRenderbuffer = GlHandle<handle_kind::Named<glGenRenderbuffers, glDeleteRenderbuffers>>;
using GlQuery = GlHandle<handle_kind::Named<glGenQueries, glDeleteQueries>>;
using GlProgram = GlHandle<handle_kind::Program>;

// The bound GL_TEXTURE_2D's sampling: `minFilter`, linear magnification, `wrap` along s and t.
void set_texture_sampling(GLint minFilter, GLint wrap);

// A linearly filtered, edge-clamped texture of `format` as the colour attachment of a new
// framebuffer (left bound); true when the framebuffer is complete. With mipmaps, its whole
// chain is allocated (level 0 is the attachment) and filtered trilinearly.
bool texture_target(GLenum format, int width, int height, GlTexture& texture,
                    GlFramebuffer& framebuffer, bool mipmaps = false);

}  // namespace vagus::gl
