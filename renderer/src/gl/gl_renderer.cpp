// The GL backend: one draw path for the EGL offscreen and the GLFW window contexts.
//
// Per frame: CPU rig -> upload positions/normals (and the TensionMap) -> key-light shadow
// map (variance moments, blurred, mipmapped) -> face pass into a multisampled framebuffer
// (single-sampled: the skin first into the G-buffer and shaded by one full-screen pass;
// opaque parts front to back, then the premultiplied-alpha parts: eye occlusion, eye blend,
// tear line, eyelashes) -> resolve -> optional FXAA -> glReadPixels (and a blit to the
// window). The projection is flipped vertically so the framebuffer's first row is the
// image's top row: no CPU row flip.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <utility>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "gl/deferred_skin.h"
#include "gl/fxaa_pass.h"
#include "gl/gl_api.h"
#include "gl/gl_context.h"
#include "gl/gl_handles.h"
#include "gl/mesh_upload.h"
#include "gl/mouth_occlusion.h"
#include "gl/null_renderer.h"
#include "gl/shader_program.h"
#include "gl/shadow_pass.h"
#include "gl/skin_textures.h"
#include "vagus/renderer.h"
#include "vagus/rig.h"

namespace vagus {
namespace gl {
namespace {

constexpr float kDefaultKeySpread = 0.14f;  // radians: the key light's angular sigma (softbox)
constexpr float kDetailRepeat = 14.0f;  // pore tile repeats across the face's UV square
// Pupil diameter behind effectors.pupil 0..1 (the light-reflex range of Pamplona et al.).
constexpr float kPupilMinMm = 1.85f, kPupilMaxMm = 7.89f;

glm::vec3 or_default(glm::vec3 v, glm::vec3 d) { return glm::length(v) > 0.0f ? v : d; }
float or_default(float v, float d) { return v > 0.0f ? v : d; }

int default_samples(bool software) {
  // llvmpipe's multisampling costs 5-7x a single-sampled frame and FXAA about +50 %
  // (bench_render), so live frames on the software rasteriser are single-sampled; offline
  // rendering asks for FXAA (vagus-render does). GPUs get 4x MSAA.
  return software ? 1 : 4;
}

class GlRenderer final : public Renderer {
 public:
  GlRenderer(const RendererDesc& desc, std::shared_ptr<const Character> character)
      : desc_(desc), character_(std::move(character)) {}
  // The GL objects go with the members, after this: with this renderer's context current.
  ~GlRenderer() override {
    if (context_) context_->make_current();
  }

  bool init(std::string& error);

  Image draw(const FaceState& state) override {
    const auto start = Clock::now();
    context_->make_current();
    timings_ = {};
    // The rig reads only the AUs, eyes, head and identity: an unchanged pose keeps its mesh.
    const bool samePose = poseValid_ && same_pose(state);
    if (!samePose) {
      rig_->update(state);
      remember_pose(state);
    }
    timings_.rigSkipped = samePose;
    auto mark = start;
    auto lap = [&mark](double& into) {
      const auto now = Clock::now();
      into = std::chrono::duration<double, std::milli>(now - mark).count();
      mark = now;
    };
    lap(timings_.rig);
    upload_dynamic(rig_->mesh(), state, !samePose);
    if (desc_.profile) glFinish();
    lap(timings_.upload);
    render(state, mark);
    Image frame;
    frame.width = width_;
    frame.height = height_;
    frame.rgba.resize(static_cast<std::size_t>(width_) * height_ * 4);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, readFbo());
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, frame.rgba.data());
    lap(timings_.readback);
    // The frame has been read back: the query's result is available.
    if (mouth_.active() && desc_.debugView == DebugView::Shaded)
      timings_.mouthHidden = mouth_.hidden();
    present();
    frame.sequence = ++sequence_;
    timings_.total = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    return frame;
  }

  FrameTimings last_timings() const override { return timings_; }

  bool resize(int width, int height) override {
    if (width < 1 || height < 1 || width > kMaxFrameWidth || height > kMaxFrameHeight)
      return false;
    if (width == width_ && height == height_) return true;
    context_->make_current();
    destroy_targets();
    std::string error;
    const int oldW = width_, oldH = height_;
    width_ = width;
    height_ = height;
    if (!create_targets(error)) {
      width_ = oldW;
      height_ = oldH;
      create_targets(error);
      return false;
    }
    if (context_->has_window()) context_->set_window_size(width, height);
    return true;
  }

  void set_camera(const Camera& camera) override { camera_ = camera; }
  void set_view(CameraView view) override {
    camera_ = camera_preset(view, *character_, static_cast<float>(width_) / height_);
  }
  Camera camera() const override { return camera_; }
  void set_light(const LightRig& light) override { desc_.light = light; }
  void set_skin(const SkinDesc& skin) override {
    const bool reseed = skin.mapSeed != desc_.skin.mapSeed;
    desc_.skin = skin;
    if (reseed) {
      context_->make_current();
      textures_.upload_detail(desc_.skin.mapSeed);
    }
  }
  void set_debug_view(DebugView view) override { desc_.debugView = view; }
  RendererInfo info() const override { return info_; }
  const Character& character() const override { return *character_; }
  int width() const override { return width_; }
  int height() const override { return height_; }
  bool poll_close() override { return context_->poll_close(); }

 private:
  bool create_targets(std::string& error);
  void destroy_targets();
  void upload_static();
  using Clock = std::chrono::steady_clock;
  void upload_dynamic(const DeformedMesh& mesh, const FaceState& state, bool poseChanged);
  // Draws the frame; with RendererDesc::profile, stage times are taken from `mark` on.
  void render(const FaceState& state, Clock::time_point& mark);
  bool same_pose(const FaceState& s) const {
    auto eq = [](const EyeState& a, const EyeState& b) {
      return a.yaw == b.yaw && a.pitch == b.pitch && a.lidClosure == b.lidClosure;
    };
    return s.actionUnits.left == poseAus_.left && s.actionUnits.right == poseAus_.right &&
           eq(s.leftEye, poseLeftEye_) && eq(s.rightEye, poseRightEye_) &&
           s.head.yaw == poseHead_.yaw && s.head.pitch == poseHead_.pitch &&
           s.head.roll == poseHead_.roll && s.identity == poseIdentity_;
  }
  void remember_pose(const FaceState& s) {
    poseAus_ = s.actionUnits;
    poseLeftEye_ = s.leftEye;
    poseRightEye_ = s.rightEye;
    poseHead_ = s.head;
    poseIdentity_ = s.identity;
    poseValid_ = true;
  }
  // skipSkin: the skin is in the G-buffer (deferred), not drawn here.
  void draw_parts(bool transparent, bool skipSkin = false);
  void present();
  GLuint readFbo() const { return fxaa_.output(); }

  RendererDesc desc_;
  std::shared_ptr<const Character> character_;
  std::unique_ptr<Context> context_;
  std::optional<CharacterRig> rig_;
  // Face program variants (see face.frag): skin, eyes, mouth and generic, debug views.
  enum Variant { kSkinVariant, kEyeVariant, kMouthVariant, kDebugVariant, kVariantCount };
  std::array<Program, kVariantCount> face_;
  ShadowPass shadow_;
  FxaaPass fxaa_;
  DeferredSkin deferredSkin_;
  bool deferred_ = false;  // SkinShading::Deferred in effect
  void set_face_uniforms(Program& p, const FaceState& state);
  Program* current_ = nullptr;
  RendererInfo info_;
  Camera camera_;
  int width_ = 0, height_ = 0, samples_ = 1;
  std::uint64_t sequence_ = 0;
  FrameTimings timings_;
  // The rig's inputs of the last update (see same_pose).
  bool poseValid_ = false;
  ActionUnits poseAus_;
  EyeState poseLeftEye_, poseRightEye_;
  HeadPose poseHead_;
  std::vector<float> poseIdentity_;

  MeshUpload mesh_;
  CullState cull_;
  GlVertexArray emptyVao_;
  SkinTextures textures_;
  GlFramebuffer msaaFbo_;
  GlRenderbuffer msaaColour_, msaaDepth_;
  MouthOcclusion mouth_;
  // This frame's light and camera, shared by the program variants' uniforms.
  glm::vec3 frameKeyDir_{0.0f}, frameFillDir_{0.0f}, frameRimDir_{0.0f};
  glm::vec3 frameKeyColour_{0.0f}, frameFillColour_{0.0f}, frameRimColour_{0.0f};
  float frameExposure_ = 1.0f;
  glm::mat4 frameViewProj_{1.0f}, frameLightViewProj_{1.0f};
};

bool GlRenderer::init(std::string& error) {
  const auto start = std::chrono::steady_clock::now();
  width_ = desc_.width ? desc_.width : kDefaultFrameWidth;
  height_ = desc_.height ? desc_.height : kDefaultFrameHeight;
  if (width_ < 1 || height_ < 1 || width_ > kMaxFrameWidth || height_ > kMaxFrameHeight) {
    error = "frame size " + std::to_string(width_) + "x" + std::to_string(height_) +
            " outside 1x1 .. " + std::to_string(kMaxFrameWidth) + "x" +
            std::to_string(kMaxFrameHeight);
    return false;
  }
  if (character_->positions.empty() || character_->indices.empty()) {
    error = "character '" + character_->name + "' has no geometry";
    return false;
  }
  std::string log;
  rig_ = CharacterRig::create(*character_, &log);
  if (!rig_) {
    error = "rig: " + log;
    return false;
  }

  ContextResult made = desc_.backend == Backend::Window
                           ? create_window_context(desc_, width_, height_)
                           : create_offscreen_context(desc_.device);
  if (!made.context) {
    error = made.error;
    return false;
  }
  context_ = std::move(made.context);
  info_.backend = context_->backend_name();
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  info_.device = renderer ? renderer : "unknown";
  info_.version = version ? version : "unknown";
  info_.software = info_.device.find("llvmpipe") != std::string::npos ||
                   info_.device.find("softpipe") != std::string::npos ||
                   info_.device.find("Software") != std::string::npos;
  GLint major = 0, minor = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  if (major * 10 + minor < 45) {
    error = "OpenGL 4.5 needed, the context gives " + info_.version;
    return false;
  }

  const auto dir = shader_dir(desc_.shaderDir);
  static constexpr const char* kVariantDefines[kVariantCount] = {
      "#define VAGUS_SKIN 1\n", "#define VAGUS_EYE 1\n", "#define VAGUS_MOUTH 1\n",
      "#define VAGUS_DEBUG 1\n"};
  for (int v = 0; v < kVariantCount; ++v) {
    if (!face_[static_cast<std::size_t>(v)].load(dir, "face.vert", "face.frag", error,
                                                  kVariantDefines[v]))
      return false;
  }
  if (!deferredSkin_.load(dir, error)) return false;
  if (!shadow_.load(dir, error) || !fxaa_.load(dir, error))
    return false;

  samples_ = desc_.samples > 0 ? desc_.samples : default_samples(info_.software);
  GLint maxSamples = 1;
  glGetIntegerv(GL_MAX_SAMPLES, &maxSamples);
  samples_ = std::clamp(samples_, 1, std::max(1, static_cast<int>(maxSamples)));
  fxaa_.set_enabled(desc_.fxaa);
  info_.samples = samples_;
  // The G-buffer is single-sampled: with MSAA the skin is shaded forward.
  deferred_ = samples_ == 1 && desc_.skinShading != SkinShading::Forward;
  info_.deferredSkin = deferred_;

  upload_static();
  if (!create_targets(error)) return false;
  camera_ = camera_preset(desc_.view, *character_, static_cast<float>(width_) / height_);

  if (desc_.warmUp) {
    // llvmpipe JIT-compiles each program/state at its first draw: pay it here, hidden.
    FaceState neutral;
    neutral.character = character_->name;
    const DeformedMesh& mesh = rig_->update(neutral);
    upload_dynamic(mesh, neutral, true);
    auto mark = Clock::now();
    const DebugView keep = desc_.debugView;
    for (DebugView v : {DebugView::MaterialId, DebugView::Shaded}) {
      desc_.debugView = v;
      render(neutral, mark);
    }
    desc_.debugView = keep;
    std::uint8_t pixel[4];
    glBindFramebuffer(GL_READ_FRAMEBUFFER, readFbo());
    glReadPixels(0, 0, 1, 1, GL_RGBA, GL_UNSIGNED_BYTE, pixel);
  }
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR) {
    error = "OpenGL error " + std::to_string(err) + " during set-up";
    return false;
  }
  info_.startupSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return true;
}

void GlRenderer::upload_static() {
  const Character& c = *character_;
  mesh_.upload_static(c);

  mouth_.create(c);
  emptyVao_ = GlVertexArray::create();

  textures_.create(desc_.skin.mapSeed);

  shadow_.create(desc_.shadowMapSize > 0 ? std::clamp(desc_.shadowMapSize, 64, 8192)
                                         : kDefaultShadowMapSize,
                 mesh_.scene_radius());
}

bool GlRenderer::create_targets(std::string& error) {
  msaaFbo_ = GlFramebuffer::create();
  glBindFramebuffer(GL_FRAMEBUFFER, msaaFbo_.id());
  msaaColour_ = GlRenderbuffer::create();
  glBindRenderbuffer(GL_RENDERBUFFER, msaaColour_.id());
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples_ > 1 ? samples_ : 0, GL_RGBA8,
                                   width_, height_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaaColour_.id());
  msaaDepth_ = GlRenderbuffer::create();
  glBindRenderbuffer(GL_RENDERBUFFER, msaaDepth_.id());
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples_ > 1 ? samples_ : 0,
                                   GL_DEPTH_COMPONENT24, width_, height_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msaaDepth_.id());
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    error = "multisampled framebuffer incomplete at " + std::to_string(width_) + "x" +
            std::to_string(height_);
    return false;
  }
  if (deferred_ && !deferredSkin_.create_targets(width_, height_, msaaDepth_.id(), error))
    return false;
  if (!fxaa_.create_targets(width_, height_, error)) return false;
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  return true;
}

void GlRenderer::destroy_targets() {
  msaaFbo_.reset();
  msaaColour_.reset();
  msaaDepth_.reset();
  fxaa_.release_targets();
  deferredSkin_.release_targets();
}

void GlRenderer::upload_dynamic(const DeformedMesh& mesh, const FaceState& state,
                                bool poseChanged) {
  mesh_.upload_dynamic(mesh, poseChanged);
  if (mesh_.changed()) mouth_.mesh_moved();

  textures_.update_sweat_tear(state.sweatTear);
}

void GlRenderer::draw_parts(bool transparent, bool skipSkin) {
  const bool idView = desc_.debugView != DebugView::Shaded;
  bool inMouth = false;
  for (const Part& part : mesh_.parts()) {
    if (part.transparent != transparent) continue;
    if (skipSkin && part.kind == MaterialKind::Skin) continue;
    cull_.set(part.cull);
    if (idView && part.transparent && part.kind != MaterialKind::Sclera) continue;
    const bool mouth = !transparent && mouth_.active() && is_mouth_interior(part.kind);
    if (mouth && !inMouth) {
      mouth_.begin(*character_, mesh_, shadow_.depth_program(), frameViewProj_, cull_);
      current_ = nullptr;
      inMouth = true;
    } else if (!mouth && inMouth) {
      glEndConditionalRender();
      inMouth = false;
    }
    Program* program = &face_[kDebugVariant];
    if (!idView) {
      switch (part.kind) {
        case MaterialKind::Skin: program = &face_[kSkinVariant]; break;
        case MaterialKind::Sclera:
        case MaterialKind::Iris:
        case MaterialKind::LacrimalFluid:
        case MaterialKind::EyeBlend:
        case MaterialKind::EyeOcclusion:
        case MaterialKind::Eyelashes: program = &face_[kEyeVariant]; break;
        default: program = &face_[kMouthVariant]; break;
      }
    }
    if (program != current_) {
      glUseProgram(program->id());
      current_ = program;
    }
    glUniform1i(program->uniform("uMaterial"), static_cast<int>(part.kind));
    glUniform4fv(program->uniform("uBaseColour"), 1, glm::value_ptr(part.baseColour));
    glUniform1f(program->uniform("uRoughness"), part.roughness);
    draw_part(part);
  }
  if (inMouth) glEndConditionalRender();
}

void GlRenderer::render(const FaceState& state, Clock::time_point& mark) {
  auto lap = [&](double& into) {
    if (!desc_.profile) return;
    glFinish();
    const auto now = Clock::now();
    into = std::chrono::duration<double, std::milli>(now - mark).count();
    mark = now;
  };
  const LightRig& L = desc_.light;
  const glm::vec3 keyDir = glm::normalize(or_default(L.keyDirection, {-0.45f, 0.55f, 0.70f}));
  const glm::vec3 fillDir = glm::normalize(or_default(L.fillDirection, {0.65f, 0.05f, 0.75f}));
  const glm::vec3 rimDir = glm::normalize(or_default(L.rimDirection, {0.2f, 0.6f, -0.8f}));
  const glm::vec3 keyColour = or_default(L.keyColour, {1.0f, 0.96f, 0.90f}) *
                              or_default(L.keyIntensity, 2.4f);
  const glm::vec3 fillColour = glm::vec3(0.85f, 0.92f, 1.0f) * or_default(L.fillIntensity, 0.7f);
  const glm::vec3 rimColour = glm::vec3(1.0f, 0.97f, 0.94f) * or_default(L.rimIntensity, 1.4f);
  float exposure = or_default(L.exposure, 1.0f);
  if (L.useSceneLuminance) exposure *= std::clamp(state.luminance / 100.0f, 0.01f, 100.0f);

  // The light's view: orthographic, fitted to the character's bounding sphere.
  const glm::vec3 sceneCentre = mesh_.scene_centre();
  const float sceneRadius = mesh_.scene_radius();
  const glm::vec3 up = std::abs(keyDir.y) > 0.99f ? glm::vec3(0, 0, 1) : glm::vec3(0, 1, 0);
  const glm::mat4 lightView =
      glm::lookAt(sceneCentre + keyDir * sceneRadius * 2.0f, sceneCentre, up);
  const glm::mat4 lightProj = glm::ortho(-sceneRadius, sceneRadius, -sceneRadius, sceneRadius,
                                         sceneRadius, sceneRadius * 3.0f);
  const glm::mat4 lightViewProj = lightProj * lightView;
  frameKeyDir_ = keyDir;
  frameFillDir_ = fillDir;
  frameRimDir_ = rimDir;
  frameKeyColour_ = keyColour;
  frameFillColour_ = fillColour;
  frameRimColour_ = rimColour;
  frameExposure_ = exposure;
  frameLightViewProj_ = lightViewProj;

  mesh_.bind();
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  cull_.disable();
  glCullFace(GL_BACK);

  // Shadow pass; skipped while the light is still and no vertex moved by more than
  // shadowReuseTexels texels since the map was drawn (a sub-texel change is invisible
  // through the soft filter).
  const bool shaded = desc_.debugView == DebugView::Shaded;
  const bool shadowCurrent = shadow_.current(lightViewProj, mesh_, desc_.shadowReuseTexels);
  timings_.shadowReused = shaded && shadowCurrent;
  if (shaded && !shadowCurrent) shadow_.draw(lightViewProj, mesh_, cull_, L, emptyVao_);
  lap(timings_.shadow);

  // Face pass. Flip Y so row 0 of the framebuffer is the image's top row.
  const float aspect = static_cast<float>(width_) / static_cast<float>(height_);
  const glm::mat4 viewProj = glm::scale(glm::mat4(1.0f), glm::vec3(1.0f, -1.0f, 1.0f)) *
                             view_projection(camera_, aspect);
  frameViewProj_ = viewProj;

  glViewport(0, 0, width_, height_);
  glFrontFace(GL_CW);  // the flip mirrors the winding
  for (auto& f : face_) set_face_uniforms(f, state);
  const bool deferred = deferred_ && shaded;
  if (deferred) {
    // The skin's attributes (and its depth) into the G-buffer.
    set_face_uniforms(deferredSkin_.gbuffer_program(), state);
    set_face_uniforms(deferredSkin_.shading_program(), state);
    deferredSkin_.fill(mesh_.parts(), cull_);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, msaaFbo_.id());
  // Background: a soft studio grey (sRGB-encoded, like everything in this framebuffer).
  if (shaded) glClearColor(0.16f, 0.17f, 0.19f, 1.0f);
  else glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | (deferred ? 0 : GL_DEPTH_BUFFER_BIT));
  current_ = nullptr;
  textures_.bind();
  glActiveTexture(GL_TEXTURE3);
  glBindTexture(GL_TEXTURE_2D, shadow_.moments());

  if (deferred) deferredSkin_.shade(cull_, emptyVao_, mesh_);
  draw_parts(false, deferred);
  {
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    draw_parts(true);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
  }
  glFrontFace(GL_CCW);
  lap(timings_.face);

  // Resolve (and FXAA).
  fxaa_.run(msaaFbo_.id(), width_, height_, shaded, emptyVao_);
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  lap(timings_.post);
}

void GlRenderer::set_face_uniforms(Program& p, const FaceState& state) {
  const LightRig& L = desc_.light;
  const glm::vec3 keyDir = frameKeyDir_, fillDir = frameFillDir_, rimDir = frameRimDir_;
  const glm::vec3 keyColour = frameKeyColour_, fillColour = frameFillColour_,
                  rimColour = frameRimColour_;
  const float exposure = frameExposure_;
  const glm::mat4 viewProj = frameViewProj_, lightViewProj = frameLightViewProj_;
  glUseProgram(p.id());
  glUniformMatrix4fv(p.uniform("uViewProj"), 1, GL_FALSE, glm::value_ptr(viewProj));
  glUniformMatrix4fv(p.uniform("uLightViewProj"), 1, GL_FALSE, glm::value_ptr(lightViewProj));
  glUniform1i(p.uniform("uDebugView"), static_cast<int>(desc_.debugView));
  glUniform3fv(p.uniform("uCameraPos"), 1, glm::value_ptr(camera_.eye));
  glUniform3fv(p.uniform("uKeyDir"), 1, glm::value_ptr(keyDir));
  glUniform3fv(p.uniform("uKeyColour"), 1, glm::value_ptr(keyColour));
  glUniform3fv(p.uniform("uFillDir"), 1, glm::value_ptr(fillDir));
  glUniform3fv(p.uniform("uFillColour"), 1, glm::value_ptr(fillColour));
  glUniform3fv(p.uniform("uRimDir"), 1, glm::value_ptr(rimDir));
  glUniform3fv(p.uniform("uRimColour"), 1, glm::value_ptr(rimColour));
  glUniform1f(p.uniform("uEnvironment"), or_default(L.environment, 0.35f));
  glUniform1f(p.uniform("uExposure"), exposure);
  const float shadowTexelWorld = shadow_.texel_world();
  glUniform1f(p.uniform("uShadowTexel"), 1.0f / static_cast<float>(shadow_.size()));
  // Normal offset of the shadow lookup (1.5 texels) against acne on surfaces facing the light.
  glUniform1f(p.uniform("uShadowNormalOffset"), 1.5f * shadowTexelWorld);
  // Contact-hardening penumbra: the light's depth range, the blur's sigma and a texel in
  // metres, and the key light's spread.
  glUniform1f(p.uniform("uShadowDepthRange"), 2.0f * mesh_.scene_radius());
  glUniform1f(p.uniform("uShadowSoftness"), shadow_softness(L));
  glUniform1f(p.uniform("uShadowTexelWorld"), shadowTexelWorld);
  glUniform1f(p.uniform("uKeySpread"), L.keySpread == 0.0f       ? kDefaultKeySpread
                                       : std::isfinite(L.keySpread) ? std::max(L.keySpread, 0.0f)
                                                                  : 0.0f);

  const SkinDesc& S = desc_.skin;
  const Effectors& e = state.effectors;
  auto clamp01 = [](float v) { return std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.5f; };
  glUniform1f(p.uniform("uMelanin"), clamp01(S.melanin));
  glUniform1f(p.uniform("uSkinTone"), clamp01(e.skinTone));
  glUniform1f(p.uniform("uPerfusionGain"), std::max(S.perfusionGain, 0.0f));
  glUniform1f(p.uniform("uPoreStrength"), std::max(S.poreStrength, 0.0f));
  glUniform1f(p.uniform("uWrinkleStrength"), std::max(S.wrinkleStrength, 0.0f));
  glUniform1f(p.uniform("uDetailScale"), kDetailRepeat);
  const float pupil = clamp01(e.pupil);
  const float pupilMm = kPupilMinMm + (kPupilMaxMm - kPupilMinMm) * pupil;
  glUniform1f(p.uniform("uPupil"), pupil);
  const float irisRadius = mesh_.iris_radius();
  glUniform1f(p.uniform("uPupilRadius"), irisRadius * pupilMm / kIrisDiameterMm);
  glUniform1f(p.uniform("uIrisRadius"), irisRadius);
  glUniform1f(p.uniform("uScleraRedness"), clamp01(e.scleraRedness));
  glUniform1f(p.uniform("uTearLine"), clamp01(e.tearLine));
  glUniform3fv(p.uniform("uEyeCentreLeft"), 1, glm::value_ptr(character_->leftEye.centre));
  glUniform3fv(p.uniform("uEyeCentreRight"), 1, glm::value_ptr(character_->rightEye.centre));
  const glm::vec2 mouthDepth = mesh_.mouth_depth();
  glUniform2fv(p.uniform("uMouthDepth"), 1, glm::value_ptr(mouthDepth));
  glUniform1i(p.uniform("uEyeCoat"), mesh_.eye_coat() ? 1 : 0);
  const glm::vec3 eyeLeft = mesh_.eye_centre_left(), eyeRight = mesh_.eye_centre_right();
  glUniform3fv(p.uniform("uEyeCentreWorldLeft"), 1, glm::value_ptr(eyeLeft));
  glUniform3fv(p.uniform("uEyeCentreWorldRight"), 1, glm::value_ptr(eyeRight));

  glUniform1i(p.uniform("uSkinLut"), 0);
  glUniform1i(p.uniform("uDetail"), 1);
  glUniform1i(p.uniform("uSweatTear"), 2);
  glUniform1i(p.uniform("uShadowMap"), 3);
  // Deferred skin: the G-buffer's units, and a pixel's size for its discontinuity test.
  for (int i = 0; i < kGBufferTargets; ++i)
    glUniform1i(p.uniform(kGBufferSamplers[i]), kGBufferFirstUnit + i);
  const float fovY = camera_.fovY > 0.0f ? camera_.fovY : glm::radians(25.0f);
  glUniform1f(p.uniform("uPixelFootprint"),
              2.0f * std::tan(0.5f * fovY) / static_cast<float>(height_));
  glUniform1i(p.uniform("uMaterial"), static_cast<int>(MaterialKind::Skin));
}

void GlRenderer::present() {
  if (!context_->has_window()) return;
  int w = 0, h = 0;
  context_->drawable_size(w, h);
  if (w > 0 && h > 0) {
    // The image is stored top row first; the window's origin is bottom left: flip in the blit.
    glBindFramebuffer(GL_READ_FRAMEBUFFER, readFbo());
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glBlitFramebuffer(0, 0, width_, height_, 0, h, w, 0, GL_COLOR_BUFFER_BIT, GL_LINEAR);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
  }
  context_->present();
}

}  // namespace
}  // namespace gl

CreateResult create_renderer(const RendererDesc& desc, std::shared_ptr<const Character> character) {
  if (!character) return {nullptr, "no character"};
  if (desc.backend == Backend::Null) return gl::create_null_renderer(desc, std::move(character));
  auto renderer = std::make_unique<gl::GlRenderer>(desc, std::move(character));
  std::string error;
  if (!renderer->init(error)) return {nullptr, error};
  return {std::move(renderer), {}};
}

}  // namespace vagus
