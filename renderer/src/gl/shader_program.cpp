#include "vagus_paths.h"  // generated: where the tree lies
#include "gl/shader_program.h"

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <utility>
#include <vector>

namespace vagus::gl {
namespace {

bool read_text(const std::filesystem::path& file, std::string& text) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  std::ostringstream ss;
  ss << in.rdbuf();
  text = ss.str();
  return true;
}

GLuint compile(GLenum type, const std::filesystem::path& file, const std::string& defines,
               std::string& error) {
  std::string source;
  if (!read_text(file, source)) {
    error = "cannot read shader " + file.string();
    return 0;
  }
  if (!defines.empty()) {
    const auto eol = source.find('\n');
    source.insert(eol == std::string::npos ? source.size() : eol + 1, defines);
  }
  GLuint shader = glCreateShader(type);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<std::size_t>(length > 0 ? length : 1), '\0');
    glGetShaderInfoLog(shader, static_cast<GLsizei>(log.size()), nullptr, log.data());
    error = "compiling " + file.string() + (defines.empty() ? "" : " (" + defines + ")") + ": " +
            log.data();
    glDeleteShader(shader);
    return 0;
  }
  return shader;
}

}  // namespace

bool read_shader_library(const std::filesystem::path& dir, const std::string& name,
                         std::string& text, std::string& error) {
  if (read_text(dir / name, text)) return true;
  error = "cannot read shader library " + (dir / name).string();
  return false;
}

std::filesystem::path shader_dir(const std::string& preferred) {
  if (!preferred.empty()) return preferred;
  if (const char* env = std::getenv("VAGUS_SHADER_DIR"); env && *env) return env;
  return VAGUS_SHADER_DIR;
}

bool Program::load(const std::filesystem::path& dir, const std::string& vertex,
                   const std::string& fragment, std::string& error,
                   const std::string& defines) {
  GLuint vs = compile(GL_VERTEX_SHADER, dir / vertex, defines, error);
  if (!vs) return false;
  GLuint fs = compile(GL_FRAGMENT_SHADER, dir / fragment, defines, error);
  if (!fs) {
    glDeleteShader(vs);
    return false;
  }
  GlProgram program(glCreateProgram());
  glAttachShader(program.id(), vs);
  glAttachShader(program.id(), fs);
  glLinkProgram(program.id());
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(program.id(), GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint length = 0;
    glGetProgramiv(program.id(), GL_INFO_LOG_LENGTH, &length);
    std::vector<char> log(static_cast<std::size_t>(length > 0 ? length : 1), '\0');
    glGetProgramInfoLog(program.id(), static_cast<GLsizei>(log.size()), nullptr, log.data());
    error = "linking " + vertex + " + " + fragment + ": " + log.data();
    return false;
  }
  id_ = std::move(program);
  locations_.clear();
  return true;
}

GLint Program::uniform(const char* name) {
  auto it = locations_.find(name);
  if (it != locations_.end()) return it->second;
  GLint loc = glGetUniformLocation(id_.id(), name);
  locations_.emplace(name, loc);
  return loc;
}

}  // namespace vagus::gl
