// GL contexts: offscreen EGL (surfaceless platform or an enumerated EGL device) and a GLFW
// window. Both give an OpenGL 4.5 core context; the renderer draws into its own framebuffer
// objects either way, so the draw path is the same.
#pragma once

#include <memory>
#include <string>

#include "vagus/renderer.h"

namespace vagus::gl {

class Context {
 public:
  virtual ~Context() = default;
  virtual void make_current() = 0;
  // Window: shows the default framebuffer. Offscreen: nothing.
  virtual void present() = 0;
  virtual bool poll_close() = 0;
  // The default framebuffer's size (window) or 0, 0 (offscreen).
  virtual void drawable_size(int& width, int& height) = 0;
  virtual bool has_window() const = 0;
  virtual void set_window_size(int width, int height) = 0;
  virtual std::string backend_name() const = 0;
};

struct ContextResult {
  std::unique_ptr<Context> context;
  std::string error;
};

// Sets MESA_SHADER_CACHE_DIR to <user cache>/mesa-shader-cache unless the caller set it,
// so llvmpipe's compiled shaders survive between runs (warm start).
void ensure_shader_cache_dir();

// Whether the caller asked for the software rasteriser (preference or environment).
bool wants_software(DevicePreference preference);

ContextResult create_offscreen_context(DevicePreference preference);
ContextResult create_window_context(const RendererDesc& desc, int width, int height);

}  // namespace vagus::gl
