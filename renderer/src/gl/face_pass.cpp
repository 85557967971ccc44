#include "gl/face_pass.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "gl/deferred_skin.h"

namespace vagus::gl {
namespace {

constexpr float kDefaultKeySpread = 0.14f;  // radians: the key light's angular sigma (softbox)
constexpr float kDetailRepeat = 14.0f;  // pore tile repeats across the face's UV square
// Pupil diameter behind effectors.pupil 0..1 (the light-reflex range of Pamplona et al.).
constexpr float kPupilMinMm = 1.85f, kPupilMaxMm = 7.89f;

glm::vec3 or_default(glm::vec3 v, glm::vec3 d) { return glm::length(v) > 0.0f ? v : d; }
float or_default(float v, float d) { return v > 0.0f ? v : d; }

}  // namespace

FrameLight frame_light(const LightRig& L, float luminance, glm::vec3 sceneCentre,
                       float sceneRadius) {
  FrameLight f;
  f.keyDir = glm::normalize(or_default(L.keyDirection, {-0.45f, 0.55f, 0.70f}));
  f.fillDir = glm::normalize(or_default(L.fillDirection, {0.65f, 0.05f, 0.75f}));
  f.rimDir = glm::normalize(or_default(L.rimDirection, {0.2f, 0.6f, -0.8f}));
  f.keyColour = or_default(L.keyColour, {1.0f, 0.96f, 0.90f}) * or_default(L.keyIntensity, 2.4f);
  f.fillColour = glm::vec3(0.85f, 0.92f, 1.0f) * or_default(L.fillIntensity, 0.7f);
  f.rimColour = glm::vec3(1.0f, 0.97f, 0.94f) * or_default(L.rimIntensity, 1.4f);
  f.exposure = or_default(L.exposure, 1.0f);
  if (L.useSceneLuminance) f.exposure *= std::clamp(luminance / 100.0f, 0.01f, 100.0f);
  const glm::vec3 up = std::abs(f.keyDir.y) > 0.99f ? glm::vec3(0, 0, 1) : glm::vec3(0, 1, 0);
  const glm::mat4 lightView =
      glm::lookAt(sceneCentre + f.keyDir * sceneRadius * 2.0f, sceneCentre, up);
  const glm::mat4 lightProj = glm::ortho(-sceneRadius, sceneRadius, -sceneRadius, sceneRadius,
                                         sceneRadius, sceneRadius * 3.0f);
  f.viewProj = lightProj * lightView;
  return f;
}

float pixel_footprint(const Camera& camera, int height) {
  const float fovY = camera.fovY > 0.0f ? camera.fovY : glm::radians(25.0f);
  return 2.0f * std::tan(0.5f * fovY) / static_cast<float>(std::max(height, 1));
}

void set_face_uniforms(Program& p, const FaceUniforms& u) {
  const LightRig& L = u.desc.light;
  const FrameLight& f = u.light;
  const Camera& camera = u.camera;
  const float shadowTexelWorld = u.shadow.texel_world();
  glUseProgram(p.id());
  glUniformMatrix4fv(p.uniform("uViewProj"), 1, GL_FALSE, glm::value_ptr(u.viewProj));
  glUniformMatrix4fv(p.uniform("uLightViewProj"), 1, GL_FALSE, glm::value_ptr(f.viewProj));
  glUniform1i(p.uniform("uDebugView"), static_cast<int>(u.desc.debugView));
  glUniform3fv(p.uniform("uCameraPos"), 1, glm::value_ptr(camera.eye));
  glUniform3fv(p.uniform("uKeyDir"), 1, glm::value_ptr(f.keyDir));
  glUniform3fv(p.uniform("uKeyColour"), 1, glm::value_ptr(f.keyColour));
  glUniform3fv(p.uniform("uFillDir"), 1, glm::value_ptr(f.fillDir));
  glUniform3fv(p.uniform("uFillColour"), 1, glm::value_ptr(f.fillColour));
  glUniform3fv(p.uniform("uRimDir"), 1, glm::value_ptr(f.rimDir));
  glUniform3fv(p.uniform("uRimColour"), 1, glm::value_ptr(f.rimColour));
  glUniform1f(p.uniform("uEnvironment"), or_default(L.environment, 0.35f));
  glUniform1f(p.uniform("uExposure"), f.exposure);
  glUniform1f(p.uniform("uShadowTexel"), 1.0f / static_cast<float>(u.shadow.size()));
  // Normal offset of the shadow lookup (1.5 texels) against acne on surfaces facing the light.
  glUniform1f(p.uniform("uShadowNormalOffset"), 1.5f * shadowTexelWorld);
  // Contact-hardening penumbra: the light's depth range, the blur's sigma and a texel in
  // metres, and the key light's spread.
  glUniform1f(p.uniform("uShadowDepthRange"), 2.0f * u.mesh.scene_radius());
  glUniform1f(p.uniform("uShadowSoftness"), shadow_softness(L));
  glUniform1f(p.uniform("uShadowTexelWorld"), shadowTexelWorld);
  glUniform1f(p.uniform("uKeySpread"), L.keySpread == 0.0f       ? kDefaultKeySpread
                                       : std::isfinite(L.keySpread) ? std::max(L.keySpread, 0.0f)
                                                                  : 0.0f);

  const SkinDesc& S = u.desc.skin;
  const Effectors& e = u.state.effectors;
  auto clamp01 = [](float v) { return std::isfinite(v) ? std::clamp(v, 0.0f, 1.0f) : 0.5f; };
  glUniform1f(p.uniform("uMelanin"), clamp01(S.melanin));
  glUniform1f(p.uniform("uSkinTone"), clamp01(e.skinTone));
  glUniform1f(p.uniform("uPerfusionGain"), std::max(S.perfusionGain, 0.0f));
  glUniform1f(p.uniform("uPoreStrength"), std::max(S.poreStrength, 0.0f));
  glUniform1f(p.uniform("uWrinkleStrength"), std::max(S.wrinkleStrength, 0.0f));
  glUniform1f(p.uniform("uFineLines"), std::isfinite(S.fineLines) ? std::clamp(S.fineLines, 0.0f, 4.0f) : 1.0f);
  glUniform1f(p.uniform("uDetailScale"), kDetailRepeat);
  const float irisRadius = u.mesh.iris_radius();
  const float pupil = clamp01(e.pupil);
  const float pupilMm = kPupilMinMm + (kPupilMaxMm - kPupilMinMm) * pupil;
  glUniform1f(p.uniform("uPupil"), pupil);
  glUniform1f(p.uniform("uPupilRadius"), irisRadius * pupilMm / kIrisDiameterMm);
  glUniform1f(p.uniform("uIrisRadius"), irisRadius);
  glUniform1f(p.uniform("uPupilRatio"), pupilMm / kIrisDiameterMm);
  glUniform1f(p.uniform("uScleraRedness"), clamp01(e.scleraRedness));
  glUniform1f(p.uniform("uTearLine"), clamp01(e.tearLine));
  glUniform3fv(p.uniform("uEyeCentreLeft"), 1, glm::value_ptr(u.character.leftEye.centre));
  glUniform3fv(p.uniform("uEyeCentreRight"), 1, glm::value_ptr(u.character.rightEye.centre));
  glUniform1f(p.uniform("uEyeRadius"), u.character.leftEye.radius);
  glUniform3fv(p.uniform("uIrisCentreLeft"), 1, glm::value_ptr(u.mesh.iris_centre_left()));
  glUniform3fv(p.uniform("uIrisCentreRight"), 1, glm::value_ptr(u.mesh.iris_centre_right()));
  glUniform1f(p.uniform("uIrisPlane"), u.mesh.iris_plane());
  const glm::vec2 mouthDepth = u.mesh.mouth_depth();
  glUniform2fv(p.uniform("uMouthDepth"), 1, glm::value_ptr(mouthDepth));
  glUniform1i(p.uniform("uEyeCoat"), u.mesh.eye_coat() ? 1 : 0);
  const glm::vec3 eyeLeft = u.mesh.eye_centre_left(), eyeRight = u.mesh.eye_centre_right();
  glUniform3fv(p.uniform("uEyeCentreWorldLeft"), 1, glm::value_ptr(eyeLeft));
  glUniform3fv(p.uniform("uEyeCentreWorldRight"), 1, glm::value_ptr(eyeRight));

  glUniform1i(p.uniform("uSkinLut"), 0);
  glUniform1i(p.uniform("uDetail"), 1);
  glUniform1i(p.uniform("uSweatTear"), 2);
  glUniform1i(p.uniform("uShadowMap"), 3);
  MaterialTextures::set_units(p);
  // Deferred skin: the G-buffer's units, and a pixel's size for its discontinuity test.
  for (int i = 0; i < kGBufferTargets; ++i)
    glUniform1i(p.uniform(kGBufferSamplers[i]), kGBufferFirstUnit + i);
  glUniform1f(p.uniform("uPixelFootprint"), pixel_footprint(camera, u.height));
  glUniform1i(p.uniform("uMaterial"), static_cast<int>(MaterialKind::Skin));
}

bool FacePass::load(const std::filesystem::path& shaderDir, std::string& error,
                    const std::string& tierDefines) {
  static constexpr const char* kMaterialDefines[kVariantCount - kMaterialVariant] = {
      "#define VAGUS_MATERIAL 1\n",
      "#define VAGUS_MATERIAL 1\n#define VAGUS_OPAQUE 1\n",
      "#define VAGUS_MATERIAL 1\n#define VAGUS_MATERIAL_HAIR 1\n",
      "#define VAGUS_MATERIAL 1\n#define VAGUS_SKIN 1\n",
      "#define VAGUS_MATERIAL 1\n#define VAGUS_SKIN 1\n#define VAGUS_OPAQUE 1\n"};
  // The imported materials' hair cards are lit as the shell hair is (hair_light.glsl).
  std::string library;
  if (!read_shader_library(shaderDir, "hair_light.glsl", library, error)) return false;
  for (int v = 0; v < kVariantCount; ++v) {
    std::string defines;
    if (v == kSkinVariant) {
      defines = "#define VAGUS_SKIN 1\n";
    } else if (v == kDebugVariant) {
      defines = "#define VAGUS_DEBUG 1\n";
    } else if (v < kPartVariantEnd) {
      // One material each: llvmpipe would run every other material's branch too.
      const auto kind = static_cast<MaterialKind>(v - kPartVariant +
                                                  static_cast<int>(MaterialKind::MouthSocket));
      defines = std::string(is_eye_part(kind) ? "#define VAGUS_EYE 1\n" : "#define VAGUS_MOUTH 1\n") +
                "#define VAGUS_PART " + std::to_string(static_cast<int>(kind)) + "\n";
    } else {
      defines = std::string(kMaterialDefines[v - kMaterialVariant]) + library;
    }
    if (!variants_[static_cast<std::size_t>(v)].load(shaderDir, "face.vert", "face.frag", error,
                                                      tierDefines + defines))
      return false;
  }
  return true;
}

bool FacePass::create_targets(int width, int height, int samples, std::string& error) {
  Targets& t = targets_;
  t.framebuffer = GlFramebuffer::create();
  glBindFramebuffer(GL_FRAMEBUFFER, t.framebuffer.id());
  t.colour = GlRenderbuffer::create();
  glBindRenderbuffer(GL_RENDERBUFFER, t.colour.id());
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples > 1 ? samples : 0, GL_RGBA8, width,
                                   height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, t.colour.id());
  t.depth = GlRenderbuffer::create();
  glBindRenderbuffer(GL_RENDERBUFFER, t.depth.id());
  glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples > 1 ? samples : 0,
                                   GL_DEPTH_COMPONENT24, width, height);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, t.depth.id());
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    error = "multisampled framebuffer incomplete at " + std::to_string(width) + "x" +
            std::to_string(height);
    return false;
  }
  return true;
}

void FacePass::release_targets() { targets_ = {}; }

void FacePass::set_uniforms(const FaceUniforms& u) {
  for (Program& p : variants_) set_face_uniforms(p, u);
}

void FacePass::clear(bool shaded, bool keepDepth) {
  glBindFramebuffer(GL_FRAMEBUFFER, targets_.framebuffer.id());
  // Background: a soft studio grey (sRGB-encoded, like everything in this framebuffer).
  if (shaded) glClearColor(0.16f, 0.17f, 0.19f, 1.0f);
  else glClearColor(0.0f, 0.0f, 0.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | (keepDepth ? 0 : GL_DEPTH_BUFFER_BIT));
  current_ = nullptr;
}

Program& FacePass::part_variant(MaterialKind kind) {
  if (kind == MaterialKind::Skin) return variants_[kSkinVariant];
  const int k = static_cast<int>(kind);
  const int first = static_cast<int>(MaterialKind::MouthSocket);
  const int last = static_cast<int>(MaterialKind::Generic);
  // An untextured Hair or Eyeball part (no texture to read) is shaded as a generic one.
  return variants_[static_cast<std::size_t>(kPartVariant + ((k >= first && k <= last) ? k : last) - first)];
}

Program& FacePass::material_variant(const Part& part) {
  const bool opaque = !part.mask && !part.transparent;
  switch (part.kind) {
    case MaterialKind::Skin:
      return variants_[opaque ? kTexturedSkinOpaqueVariant : kTexturedSkinVariant];
    case MaterialKind::Hair: return variants_[kMaterialHairVariant];
    default: return variants_[opaque ? kMaterialOpaqueVariant : kMaterialVariant];
  }
}

void FacePass::draw_parts(const std::vector<Part>& parts, bool transparent, bool skipSkin,
                          bool idView, CullState& cull,
                          const std::function<void()>& beginMouth) {
  bool inMouth = false;
  for (const Part& part : parts) {
    if (part.transparent != transparent) continue;
    const bool textured = part.textured && character_ && textures_ && part.material >= 0 &&
                          static_cast<std::size_t>(part.material) < character_->materials.size();
    if (skipSkin && part.kind == MaterialKind::Skin && !textured) continue;
    if (idView && part.transparent && part.kind != MaterialKind::Sclera && !textured) continue;
    cull.set(part.cull);
    const bool mouth = !transparent && beginMouth && is_mouth_interior(part.kind);
    if (mouth && !inMouth) {
      beginMouth();
      current_ = nullptr;
      inMouth = true;
    } else if (!mouth && inMouth) {
      glEndConditionalRender();
      inMouth = false;
    }
    Program* program = &variants_[kDebugVariant];
    if (textured) {
      program = &material_variant(part);
    } else if (!idView) {
      program = &part_variant(part.kind);
    }
    if (program != current_) {
      glUseProgram(program->id());
      current_ = program;
    }
    glUniform1i(program->uniform("uMaterial"), static_cast<int>(part.kind));
    if (textured) {
      textures_->bind(*program, character_->materials[static_cast<std::size_t>(part.material)],
                      part);
    } else {
      glUniform4fv(program->uniform("uBaseColour"), 1, glm::value_ptr(part.baseColour));
      glUniform1f(program->uniform("uRoughness"), part.roughness);
    }
    // The mouth interior's coarse triangles, where it has them (the live tier's); the skin's
    // are for the shadow map alone.
    if (is_mouth_interior(part.kind)) draw_coarse(part);
    else draw_part(part);
  }
  if (inMouth) glEndConditionalRender();
}

}  // namespace vagus::gl
