// The GL backend: one draw path for the EGL offscreen and the GLFW window contexts.
//
// Per frame: CPU rig -> MeshUpload (positions, normals, the TensionMap) -> ShadowPass (the
// key light's variance moments, blurred, mipmapped) -> FacePass into a multisampled
// framebuffer (single-sampled: DeferredSkin first, the skin into the G-buffer and shaded by
// one full-screen pass; opaque parts front to back, the mouth interior behind
// MouthOcclusion's query, HairPass's shells, then the premultiplied-alpha parts) -> FxaaPass
// (resolve, optional FXAA) -> the still tier's downsampling -> glReadPixels (and a blit to the
// window). The still tier draws everything at kStillSupersample times the frame's size, and the
// deferred skin through SubsurfacePass. GlRenderer owns the
// passes and sequences them. The projection is flipped vertically so the framebuffer's first row is the image's
// top row: no CPU row flip.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <optional>
#include <utility>

#include <glm/gtc/matrix_transform.hpp>

#include "enum_names.h"
#include "gl/deferred_skin.h"
#include "gl/face_pass.h"
#include "gl/fxaa_pass.h"
#include "gl/gl_api.h"
#include "gl/gl_context.h"
#include "gl/gl_handles.h"
#include "gl/habitual_folds.h"
#include "gl/hair_pass.h"
#include "gl/material_textures.h"
#include "gl/mesh_upload.h"
#include "gl/mouth_occlusion.h"
#include "gl/null_renderer.h"
#include "gl/raster_threads.h"
#include "gl/shader_program.h"
#include "gl/shadow_pass.h"
#include "gl/skin_textures.h"
#include "vagus/renderer.h"
#include "vagus/rig.h"

namespace vagus {
namespace gl {
namespace {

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
    const std::optional<glm::ivec4> scissor = eyes_only_rect(state);
    timings_.partial = scissor.has_value();
    render(state, mark, scissor);
    remember_drawn(state);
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
    ++settings_;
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
    info_.supersample = scale_;
    if (context_->has_window()) context_->set_window_size(width, height);
    return true;
  }

  void set_camera(const Camera& camera) override {
    camera_ = camera;
    ++settings_;
  }
  void set_view(CameraView view) override {
    camera_ = camera_preset(view, *character_, static_cast<float>(width_) / height_);
    ++settings_;
  }
  Camera camera() const override { return camera_; }
  void set_light(const LightRig& light) override {
    desc_.light = apply_light_preset(light);
    ++settings_;
  }
  void set_skin(const SkinDesc& skin) override {
    const bool reseed = skin.mapSeed != desc_.skin.mapSeed;
    desc_.skin = skin;
    ++settings_;
    if (reseed) {
      context_->make_current();
      textures_.upload_detail(desc_.skin.mapSeed);
    }
  }
  void set_hair(const HairDesc& hair) override {
    desc_.hair = hair;
    ++settings_;
  }
  void set_debug_view(DebugView view) override {
    desc_.debugView = view;
    ++settings_;
  }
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
  // Draws the frame; with RendererDesc::profile, stage times are taken from `mark` on. With
  // `scissor` (x, y, width, height in drawn pixels) the face pass touches only that rectangle.
  void render(const FaceState& state, Clock::time_point& mark,
              const std::optional<glm::ivec4>& scissor = std::nullopt);
  // Partial redraw. Where nothing but the eyes changed since the last frame (find_eye_region()),
  // the rectangle on screen that holds every pixel the change can reach; else nullopt.
  std::optional<glm::ivec4> eyes_only_rect(const FaceState& state) const;
  void find_eye_region();
  void remember_drawn(const FaceState& state);
  // The face pass's camera, Y flipped so that row 0 of the framebuffer is the image's top row.
  glm::mat4 face_view_projection() const {
    const float aspect = static_cast<float>(width_) / static_cast<float>(height_);
    return glm::scale(glm::mat4(1.0f), glm::vec3(1.0f, -1.0f, 1.0f)) *
           view_projection(camera_, aspect);
  }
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
  void present();
  bool coarse_geometry() const { return desc_.coarseGeometry && desc_.quality == Quality::Live; }
  GLuint readFbo() const { return scale_ > 1 ? downFramebuffer_.id() : fxaa_.output(); }
  // The still tier's factor for the current size: kStillSupersample, lower where the drawn
  // frame would pass kMaxFrameWidth x kMaxFrameHeight.
  int supersample_for_size() const {
    if (desc_.quality != Quality::Still) return 1;
    int s = kStillSupersample;
    while (s > 1 && (width_ * s > kMaxFrameWidth || height_ * s > kMaxFrameHeight)) --s;
    return s;
  }

  RendererDesc desc_;
  std::shared_ptr<const Character> character_;
  // Declared before the passes: it outlives their GL objects.
  std::unique_ptr<Context> context_;
  std::optional<CharacterRig> rig_;
  RendererInfo info_;
  Camera camera_;
  int width_ = 0, height_ = 0, samples_ = 1;
  // The frame is drawn at scale_ times its size (the still tier), then averaged down.
  int scale_ = 1, drawWidth_ = 0, drawHeight_ = 0;
  GlTexture downColour_;
  GlFramebuffer downFramebuffer_;
  bool deferred_ = false;  // SkinShading::Deferred in effect
  std::uint64_t sequence_ = 0;
  FrameTimings timings_;
  // The rig's inputs of the last update (see same_pose).
  bool poseValid_ = false;
  ActionUnits poseAus_;
  EyeState poseLeftEye_, poseRightEye_;
  HeadPose poseHead_;
  std::vector<float> poseIdentity_;

  // Partial redraw (eyes_only_rect): the vertices near the eyes, those among them whose
  // moving keeps the change near the eyes, and what the last frame showed.
  std::vector<std::uint32_t> eyeRegion_;
  std::vector<bool> eyeCore_;
  std::vector<glm::vec3> drawnPositions_;
  FaceState drawn_;
  std::uint64_t settings_ = 0, drawnSettings_ = 0;  // settings_ counts every setter's change
  bool drawnValid_ = false;

  MeshUpload mesh_;
  SkinTextures textures_;
  MaterialTextures materials_;
  bool ownHair_ = false;  // the character brings Hair parts: no shells unless asked for
  ShadowPass shadow_;
  DeferredSkin deferredSkin_;
  FacePass face_;
  HairPass hair_;
  MouthOcclusion mouth_;
  FxaaPass fxaa_;
  CullState cull_;
  GlVertexArray emptyVao_;  // the full-screen passes' triangle needs no attributes
};

bool GlRenderer::init(std::string& error) {
  const auto start = std::chrono::steady_clock::now();
  desc_.light = apply_light_preset(desc_.light);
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
  const bool still = desc_.quality == Quality::Still;
  const std::string tier = still ? "#define VAGUS_STILL 1\n" : "";
  // The still tier supersamples instead of multisampling, so the skin is deferred and
  // scattered on every device.
  samples_ = still ? 1 : desc_.samples > 0 ? desc_.samples : default_samples(info_.software);
  GLint maxSamples = 1;
  glGetIntegerv(GL_MAX_SAMPLES, &maxSamples);
  samples_ = std::clamp(samples_, 1, std::max(1, static_cast<int>(maxSamples)));
  fxaa_.set_enabled(desc_.fxaa);
  info_.samples = samples_;
  upload_static();
  mesh_.upload_folds(habitual_folds(*character_, *rig_));
  find_eye_region();
  // The G-buffer is single-sampled: with MSAA the skin is shaded forward. A character whose
  // skin is all textured (an imported avatar's) has nothing to defer, and skips clearing it.
  deferred_ = samples_ == 1 && desc_.skinShading != SkinShading::Forward &&
              std::any_of(mesh_.parts().begin(), mesh_.parts().end(),
                          [](const Part& p) { return DeferredSkin::takes(p); });
  info_.deferredSkin = deferred_;
  info_.quality = desc_.quality;
  info_.subsurface = still && deferred_;
  if (!face_.load(dir, error, tier) || !hair_.load(dir, error, tier) ||
      !deferredSkin_.load(dir, error, tier, info_.subsurface) || !shadow_.load(dir, error) ||
      !fxaa_.load(dir, error))
    return false;
  if (!create_targets(error)) return false;
  info_.supersample = scale_;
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
  // After the warm-up: the rasteriser threads have started and named themselves.
  if (info_.software && desc_.pinRasteriserThreads)
    info_.pinnedThreads = pin_rasteriser_threads().threads;
  info_.startupSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return true;
}

// Partial redraw. A frame may be drawn over the last one where every vertex that moved by more
// than kTailMetres lies within kEyeCoreRadii eyeball radii of an eye centre (rest pose) or on
// one of the eyes' parts: the lids and the eyeballs. Blend shapes fade out in long tails of
// tiny moves, which may reach further (they are in the rectangle too, and too small to move a
// shadow). The rectangle drawn holds the box around those vertices and every vertex that
// moved, where they were and where they are, grown by kRingMarginMetres (a moved vertex
// changes its neighbours' normals and wrinkles a ring or two out, and the lids' shadows fall
// close by). Past kPartialMaxShare of the frame the whole frame is drawn.
constexpr float kEyeCoreRadii = 2.4f;
constexpr float kTailMetres = 5e-4f;  // under half a texel of the 256 shadow map
constexpr float kRingMarginMetres = 0.006f;
constexpr float kPartialMaxShare = 0.5f;

void GlRenderer::find_eye_region() {
  const Character& c = *character_;
  const float radius = c.leftEye.radius;
  eyeRegion_.clear();
  eyeCore_.assign(c.positions.size(), false);
  if (!(radius > 0.0f)) return;
  for (std::size_t i = 0; i < c.positions.size(); ++i) {
    const float d = std::min(glm::length(c.positions[i] - c.leftEye.centre),
                             glm::length(c.positions[i] - c.rightEye.centre)) / radius;
    eyeCore_[i] = d < kEyeCoreRadii;
  }
  // The eyes' effectors shade every vertex of the eyes' parts, wherever the fitted eyes are.
  for (const Submesh& sm : c.submeshes) {
    if (sm.material < 0 || static_cast<std::size_t>(sm.material) >= c.materials.size()) continue;
    const MaterialKind kind = c.materials[static_cast<std::size_t>(sm.material)].kind;
    if (!is_eye_part(kind) && kind != MaterialKind::Eyeball) continue;
    for (std::uint32_t k = sm.firstIndex; k < sm.firstIndex + sm.indexCount && k < c.indices.size(); ++k)
      if (c.indices[k] < eyeCore_.size()) eyeCore_[c.indices[k]] = true;
  }
  for (std::size_t i = 0; i < eyeCore_.size(); ++i)
    if (eyeCore_[i]) eyeRegion_.push_back(static_cast<std::uint32_t>(i));
}

std::optional<glm::ivec4> GlRenderer::eyes_only_rect(const FaceState& s) const {
  if (desc_.quality != Quality::Live || desc_.debugView != DebugView::Shaded || !drawnValid_ ||
      settings_ != drawnSettings_ || eyeRegion_.empty())
    return std::nullopt;
  // What reaches the shaders other than through the vertices (the eyes' own effectors, the
  // pupil, the sclera's redness and the tear line, shade only the eyes).
  const FaceState& d = drawn_;
  if (s.effectors.skinTone != d.effectors.skinTone || s.effectors.sweat != d.effectors.sweat ||
      s.luminance != d.luminance || s.sweatTear.width != d.sweatTear.width ||
      s.sweatTear.height != d.sweatTear.height || s.sweatTear.revision != d.sweatTear.revision ||
      s.character != d.character)
    return std::nullopt;
  // The action units, head and identity reach the picture only through the vertices.
  const std::vector<glm::vec3>& now = rig_->mesh().positions;
  if (now.size() != drawnPositions_.size() || now.size() != eyeCore_.size()) return std::nullopt;
  glm::vec3 lo(1e9f), hi(-1e9f);
  auto hold = [&](glm::vec3 p) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  };
  for (std::uint32_t i : eyeRegion_) {
    hold(now[i]);
    hold(drawnPositions_[i]);
  }
  for (std::size_t i = 0; i < now.size(); ++i) {
    if (now[i] == drawnPositions_[i]) continue;
    if (!eyeCore_[i] && glm::length(now[i] - drawnPositions_[i]) > kTailMetres)
      return std::nullopt;
    hold(now[i]);
    hold(drawnPositions_[i]);
  }
  lo -= glm::vec3(kRingMarginMetres);
  hi += glm::vec3(kRingMarginMetres);
  const glm::mat4 viewProj = face_view_projection();
  glm::vec2 pixelLo(1e9f), pixelHi(-1e9f);
  for (int corner = 0; corner < 8; ++corner) {
    const glm::vec3 p((corner & 1) ? hi.x : lo.x, (corner & 2) ? hi.y : lo.y,
                      (corner & 4) ? hi.z : lo.z);
    const glm::vec4 clip = viewProj * glm::vec4(p, 1.0f);
    if (!(clip.w > 1e-6f)) return std::nullopt;  // reaches behind the camera: draw it all
    const glm::vec2 px = (glm::vec2(clip) / clip.w * 0.5f + 0.5f) *
                         glm::vec2(static_cast<float>(drawWidth_), static_cast<float>(drawHeight_));
    pixelLo = glm::min(pixelLo, px);
    pixelHi = glm::max(pixelHi, px);
  }
  const int x0 = std::max(0, static_cast<int>(std::floor(pixelLo.x)) - 1);
  const int y0 = std::max(0, static_cast<int>(std::floor(pixelLo.y)) - 1);
  const int x1 = std::min(drawWidth_, static_cast<int>(std::ceil(pixelHi.x)) + 1);
  const int y1 = std::min(drawHeight_, static_cast<int>(std::ceil(pixelHi.y)) + 1);
  if (x1 <= x0 || y1 <= y0) return glm::ivec4(0, 0, 0, 0);  // the eyes are off the frame
  if (static_cast<float>(x1 - x0) * static_cast<float>(y1 - y0) >
      kPartialMaxShare * static_cast<float>(drawWidth_) * static_cast<float>(drawHeight_))
    return std::nullopt;
  return glm::ivec4(x0, y0, x1 - x0, y1 - y0);
}

void GlRenderer::remember_drawn(const FaceState& state) {
  drawnValid_ = desc_.quality == Quality::Live && desc_.debugView == DebugView::Shaded;
  if (!drawnValid_) return;  // no partial redraw: nothing to keep
  drawnPositions_ = rig_->mesh().positions;
  drawn_ = without_map_pixels(state);
  drawnSettings_ = settings_;
}

void GlRenderer::upload_static() {
  const Character& c = *character_;
  mesh_.upload_static(c, coarse_geometry());
  materials_.create(c);
  face_.set_materials(c, materials_);
  ownHair_ = has_own_hair(c);
  mouth_.create(c);
  hair_.create(c, mesh_, coarse_geometry());
  emptyVao_ = GlVertexArray::create();
  textures_.create(desc_.skin.mapSeed);
  shadow_.create(desc_.shadowMapSize > 0 ? std::clamp(desc_.shadowMapSize, 64, 8192)
                                         : kDefaultShadowMapSize,
                 mesh_.scene_radius());
}

bool GlRenderer::create_targets(std::string& error) {
  scale_ = supersample_for_size();
  drawWidth_ = width_ * scale_;
  drawHeight_ = height_ * scale_;
  if (!face_.create_targets(drawWidth_, drawHeight_, samples_, error)) return false;
  if (deferred_ && !deferredSkin_.create_targets(drawWidth_, drawHeight_, face_.depth(), error))
    return false;
  if (!fxaa_.create_targets(drawWidth_, drawHeight_, error)) return false;
  if (scale_ > 1 && !texture_target(GL_RGBA8, width_, height_, downColour_, downFramebuffer_)) {
    error = "downsampling framebuffer incomplete at " + std::to_string(width_) + "x" +
            std::to_string(height_);
    return false;
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  return true;
}

void GlRenderer::destroy_targets() {
  downFramebuffer_ = {};
  downColour_ = {};
  face_.release_targets();
  fxaa_.release_targets();
  deferredSkin_.release_targets();
}

void GlRenderer::upload_dynamic(const DeformedMesh& mesh, const FaceState& state,
                                bool poseChanged) {
  mesh_.upload_dynamic(mesh, poseChanged);
  if (mesh_.changed()) mouth_.mesh_moved();
  textures_.update_sweat_tear(state.sweatTear);
}

void GlRenderer::render(const FaceState& state, Clock::time_point& mark,
                        const std::optional<glm::ivec4>& scissor) {
  auto lap = [&](double& into) {
    if (!desc_.profile) return;
    glFinish();
    const auto now = Clock::now();
    into = std::chrono::duration<double, std::milli>(now - mark).count();
    mark = now;
  };
  timings_.faceSkin = timings_.faceParts = timings_.faceHair = timings_.faceBlended = 0.0;
  const FrameLight light =
      frame_light(desc_.light, state.luminance, mesh_.scene_centre(), mesh_.scene_radius());

  mesh_.bind();
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LEQUAL);
  cull_.disable();
  glCullFace(GL_BACK);

  // Shadow pass; skipped while the light is still and no vertex moved by more than
  // shadowReuseTexels texels since the map was drawn (a sub-texel change is invisible
  // through the soft filter).
  const bool shaded = desc_.debugView == DebugView::Shaded;
  const bool shadowCurrent = shadow_.current(light.viewProj, mesh_, desc_.shadowReuseTexels);
  timings_.shadowReused = shaded && shadowCurrent;
  if (shaded && !shadowCurrent)
    shadow_.draw(light.viewProj, mesh_, cull_, desc_.light, emptyVao_, *character_, materials_);
  lap(timings_.shadow);

  // Face pass.
  const glm::mat4 viewProj = face_view_projection();
  glViewport(0, 0, drawWidth_, drawHeight_);
  if (scissor) {
    // Only the eyes changed: the rest of the last frame (its colour, depth and G-buffer)
    // stays as it was drawn.
    glEnable(GL_SCISSOR_TEST);
    glScissor((*scissor)[0], (*scissor)[1], (*scissor)[2], (*scissor)[3]);
  }
  glFrontFace(GL_CW);  // the flip mirrors the winding
  const FaceUniforms uniforms{desc_, camera_, *character_, mesh_, shadow_,
                              light, state,   viewProj,    drawHeight_};
  face_.set_uniforms(uniforms);
  const bool deferred = deferred_ && shaded;
  if (deferred) {
    // The skin's attributes (and its depth) into the G-buffer.
    set_face_uniforms(deferredSkin_.gbuffer_program(), uniforms);
    set_face_uniforms(deferredSkin_.shading_program(), uniforms);
    deferredSkin_.fill(mesh_.parts(), cull_);
  }
  face_.clear(shaded, deferred);
  textures_.bind();
  glActiveTexture(GL_TEXTURE3);
  glBindTexture(GL_TEXTURE_2D, shadow_.moments());

  if (deferred) {
    deferredSkin_.shade(cull_, emptyVao_, mesh_, face_.framebuffer(), camera_.eye,
                        pixel_footprint(camera_, drawHeight_));
  }
  lap(timings_.faceSkin);
  std::function<void()> beginMouth;
  if (mouth_.active())
    beginMouth = [&] {
      mouth_.begin(*character_, mesh_, shadow_.depth_program(), viewProj, cull_);
    };
  const bool idView = !shaded;
  face_.draw_parts(mesh_.parts(), false, deferred, idView, cull_, beginMouth);
  lap(timings_.faceParts);
  const bool shells = hair_.active(desc_.hair) && (!ownHair_ || desc_.hair.overOwnHair);
  if ((shaded || desc_.debugView == DebugView::MaterialId) && shells) {
    hair_.draw(uniforms, desc_.hair, cull_);
    face_.forget_program();
    mesh_.bind();
  }
  lap(timings_.faceHair);
  {
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    // Blended parts back to front (after the built-in transparent ones), depth-tested.
    face_.draw_parts(transparent_order(mesh_.parts(), camera_.eye), true, false, idView, cull_,
                     beginMouth);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
  }
  glFrontFace(GL_CCW);
  glDisable(GL_SCISSOR_TEST);
  lap(timings_.faceBlended);
  timings_.face = timings_.faceSkin + timings_.faceParts + timings_.faceHair + timings_.faceBlended;

  // Resolve (and FXAA), then the still tier's average of each scale_ x scale_ block (a linear
  // blit halves exactly: each frame pixel's centre falls between four drawn ones).
  fxaa_.run(face_.framebuffer(), drawWidth_, drawHeight_, shaded, emptyVao_);
  if (scale_ > 1) {
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fxaa_.output());
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, downFramebuffer_.id());
    glBlitFramebuffer(0, 0, drawWidth_, drawHeight_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT,
                      GL_LINEAR);
  }
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  lap(timings_.post);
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

const char* quality_name(Quality quality) { return detail::enum_name(kQualityNames, quality); }

bool parse_quality(const std::string& name, Quality& quality) {
  return detail::parse_enum_name(kQualityNames, name, quality);
}

CreateResult create_renderer(const RendererDesc& desc, std::shared_ptr<const Character> character) {
  if (!character) return {nullptr, "no character"};
  if (desc.backend == Backend::Null) return gl::create_null_renderer(desc, std::move(character));
  auto renderer = std::make_unique<gl::GlRenderer>(desc, std::move(character));
  std::string error;
  if (!renderer->init(error)) return {nullptr, error};
  return {std::move(renderer), {}};
}

}  // namespace vagus
