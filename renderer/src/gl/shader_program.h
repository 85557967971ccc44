// GLSL programs loaded from the shader folder at run time.
#pragma once

#include <filesystem>
#include <string>
#include <unordered_map>

#include "gl/gl_api.h"
#include "gl/gl_handles.h"

namespace vagus::gl {

// The shader folder: `preferred` if not empty, else $VAGUS_SHADER_DIR, else the build's
// shaders/ (compile definition VAGUS_SHADER_DIR).
std::filesystem::path shader_dir(const std::string& preferred);

// A library of functions (no #version, no uniforms of its own) to pass with a program's
// defines, which Program::load inserts after each source's #version line: hair_light.glsl.
// false and a message when it cannot be read.
bool read_shader_library(const std::filesystem::path& dir, const std::string& name,
                         std::string& text, std::string& error);

// Move-only (its GlProgram deletes the program).
class Program {
 public:
  // Compiles and links <dir>/<vertex> and <dir>/<fragment>; false and a message with the
  // driver's log on failure.
  // `defines` ("#define X 1\n" lines) go right after each source's #version line.
  bool load(const std::filesystem::path& dir, const std::string& vertex,
            const std::string& fragment, std::string& error, const std::string& defines = {});
  GLuint id() const { return id_.id(); }
  // Uniform location, cached; -1 (silently ignored by glUniform*) when the linker dropped it.
  GLint uniform(const char* name);

 private:
  GlProgram id_;
  std::unordered_map<std::string, GLint> locations_;
};

}  // namespace vagus::gl
