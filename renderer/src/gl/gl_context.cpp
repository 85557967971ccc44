#include "gl/gl_context.h"

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <system_error>
#include <vector>

#include <EGL/egl.h>
#include <EGL/eglext.h>
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "vagus/assets.h"

namespace vagus::gl {
namespace {

bool env_true(const char* name) {
  const char* v = std::getenv(name);
  return v && *v && std::strcmp(v, "0") != 0 && std::strcmp(v, "false") != 0;
}

bool has_extension(const char* list, const char* name) {
  if (!list) return false;
  const std::size_t n = std::strlen(name);
  for (const char* p = list; (p = std::strstr(p, name)) != nullptr; p += n) {
    const bool startOk = p == list || p[-1] == ' ';
    const bool endOk = p[n] == ' ' || p[n] == '\0';
    if (startOk && endOk) return true;
  }
  return false;
}

std::string egl_error_string(EGLint code) {
  switch (code) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    default: break;
  }
  return "EGL error 0x" + std::to_string(code);
}

class EglContext final : public Context {
 public:
  EglContext(EGLDisplay display, EGLContext context, std::string platform)
      : display_(display), context_(context), platform_(std::move(platform)) {}
  ~EglContext() override {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
    eglTerminate(display_);
  }
  void make_current() override {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_);
  }
  void present() override {}
  bool poll_close() override { return false; }
  void drawable_size(int& width, int& height) override { width = height = 0; }
  bool has_window() const override { return false; }
  void set_window_size(int, int) override {}
  std::string backend_name() const override { return "egl-offscreen (" + platform_ + ")"; }

 private:
  EGLDisplay display_;
  EGLContext context_;
  std::string platform_;
};

// Picks an EGL device: with EGL_MESA_device_software for software, without it otherwise.
EGLDisplay display_from_devices(bool software, std::string& platform) {
  const char* clientExt = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!has_extension(clientExt, "EGL_EXT_device_enumeration") ||
      !has_extension(clientExt, "EGL_EXT_platform_device"))
    return EGL_NO_DISPLAY;
  auto queryDevices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  auto queryDeviceString = reinterpret_cast<PFNEGLQUERYDEVICESTRINGEXTPROC>(
      eglGetProcAddress("eglQueryDeviceStringEXT"));
  auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!queryDevices || !queryDeviceString || !getPlatformDisplay) return EGL_NO_DISPLAY;
  EGLint count = 0;
  if (!queryDevices(0, nullptr, &count) || count <= 0) return EGL_NO_DISPLAY;
  std::vector<EGLDeviceEXT> devices(static_cast<std::size_t>(count));
  queryDevices(count, devices.data(), &count);
  for (EGLint i = 0; i < count; ++i) {
    const char* ext = queryDeviceString(devices[static_cast<std::size_t>(i)], EGL_EXTENSIONS);
    const bool isSoftware = has_extension(ext, "EGL_MESA_device_software");
    if (isSoftware != software) continue;
    EGLDisplay d = getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, devices[static_cast<std::size_t>(i)],
                                      nullptr);
    if (d != EGL_NO_DISPLAY) {
      platform = software ? "device, software" : "device " + std::to_string(i);
      return d;
    }
  }
  return EGL_NO_DISPLAY;
}

EGLDisplay surfaceless_display() {
  const char* clientExt = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (!has_extension(clientExt, "EGL_MESA_platform_surfaceless")) return EGL_NO_DISPLAY;
  auto getPlatformDisplay = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (!getPlatformDisplay) return EGL_NO_DISPLAY;
  return getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
}

class GlfwContext final : public Context {
 public:
  explicit GlfwContext(GLFWwindow* window) : window_(window) {}
  ~GlfwContext() override {
    glfwDestroyWindow(window_);
    glfwTerminate();
  }
  void make_current() override { glfwMakeContextCurrent(window_); }
  void present() override { glfwSwapBuffers(window_); }
  bool poll_close() override {
    glfwPollEvents();
    return glfwWindowShouldClose(window_) != 0;
  }
  void drawable_size(int& width, int& height) override {
    glfwGetFramebufferSize(window_, &width, &height);
  }
  bool has_window() const override { return true; }
  void set_window_size(int width, int height) override {
    glfwSetWindowSize(window_, width, height);
  }
  std::string backend_name() const override { return "glfw-window"; }

 private:
  GLFWwindow* window_;
};

}  // namespace

void ensure_shader_cache_dir() {
  if (std::getenv("MESA_SHADER_CACHE_DIR")) return;
  std::error_code ec;
  const auto dir = user_cache_dir() / "mesa-shader-cache";
  std::filesystem::create_directories(dir, ec);
  if (!ec) setenv("MESA_SHADER_CACHE_DIR", dir.c_str(), 0);
}

bool wants_software(DevicePreference preference) {
  switch (preference) {
    case DevicePreference::Software: return true;
    case DevicePreference::Hardware: return false;
    case DevicePreference::Default: break;
  }
  return env_true("VAGUS_SOFTWARE_GL") || env_true("LIBGL_ALWAYS_SOFTWARE");
}

ContextResult create_offscreen_context(DevicePreference preference) {
  ensure_shader_cache_dir();
  const bool software = wants_software(preference);
  // Mesa reads this when the display initialises: it forces llvmpipe on the surfaceless path.
  if (software) setenv("LIBGL_ALWAYS_SOFTWARE", "1", 0);

  std::string platform;
  EGLDisplay display = display_from_devices(software, platform);
  if (display == EGL_NO_DISPLAY && !software) display = display_from_devices(true, platform);
  EGLint major = 0, minor = 0;
  if (display != EGL_NO_DISPLAY && !eglInitialize(display, &major, &minor)) {
    display = EGL_NO_DISPLAY;
  }
  if (display == EGL_NO_DISPLAY) {
    display = surfaceless_display();
    platform = "surfaceless";
    if (display == EGL_NO_DISPLAY)
      return {nullptr, "EGL: neither device enumeration nor EGL_MESA_platform_surfaceless"};
    if (!eglInitialize(display, &major, &minor))
      return {nullptr, "EGL: eglInitialize failed: " + egl_error_string(eglGetError())};
  }
  const char* displayExt = eglQueryString(display, EGL_EXTENSIONS);
  if (!has_extension(displayExt, "EGL_KHR_surfaceless_context")) {
    eglTerminate(display);
    return {nullptr, "EGL: EGL_KHR_surfaceless_context is missing"};
  }
  if (!eglBindAPI(EGL_OPENGL_API)) {
    eglTerminate(display);
    return {nullptr, "EGL: OpenGL API not available"};
  }
  const EGLint configAttribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_RED_SIZE, 8,
                                  EGL_GREEN_SIZE, 8, EGL_BLUE_SIZE, 8, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint configs = 0;
  // No config is fine too (EGL_KHR_no_config_context): we never create a surface.
  if (!eglChooseConfig(display, configAttribs, &config, 1, &configs) || configs == 0)
    config = nullptr;
  const EGLint contextAttribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                                   EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                   EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, contextAttribs);
  if (context == EGL_NO_CONTEXT) {
    const std::string why = egl_error_string(eglGetError());
    eglTerminate(display);
    return {nullptr, "EGL: no OpenGL 4.5 core context: " + why};
  }
  if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context)) {
    const std::string why = egl_error_string(eglGetError());
    eglDestroyContext(display, context);
    eglTerminate(display);
    return {nullptr, "EGL: eglMakeCurrent failed: " + why};
  }
  return {std::make_unique<EglContext>(display, context, platform), {}};
}

ContextResult create_window_context(const RendererDesc& desc, int width, int height) {
  ensure_shader_cache_dir();
  if (wants_software(desc.device)) setenv("LIBGL_ALWAYS_SOFTWARE", "1", 0);
  static std::mutex errorMutex;
  static std::string lastError;
  glfwSetErrorCallback([](int code, const char* text) {
    std::lock_guard lock(errorMutex);
    lastError = "GLFW error " + std::to_string(code) + ": " + (text ? text : "");
  });
  if (!glfwInit()) {
    std::lock_guard lock(errorMutex);
    return {nullptr, "GLFW: cannot initialise (no X display?) " + lastError};
  }
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, desc.windowVisible ? GLFW_TRUE : GLFW_FALSE);
  glfwWindowHint(GLFW_SAMPLES, 0);  // the renderer's own framebuffer is multisampled
  glfwWindowHint(GLFW_DEPTH_BITS, 0);
  const std::string title = desc.windowTitle.empty() ? "Vagus" : desc.windowTitle;
  GLFWwindow* window = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (!window) {
    std::lock_guard lock(errorMutex);
    std::string why = lastError;
    glfwTerminate();
    return {nullptr, "GLFW: no OpenGL 4.5 core window: " + why};
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(desc.vsync ? 1 : 0);
  return {std::make_unique<GlfwContext>(window), {}};
}

}  // namespace vagus::gl
