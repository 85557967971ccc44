// The face pass: the parts into the frame's framebuffer (multisampled or not; single-sampled,
// the skin may be shaded from the G-buffer already, see DeferredSkin) with the face program
// variants of face.frag: the opaque parts front to back, then the premultiplied-alpha parts
// (eye occlusion, eye blend, tear line, eyelashes). Also the uniforms every face program reads.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "gl/gl_handles.h"
#include "gl/material_textures.h"
#include "gl/mesh_upload.h"
#include "gl/shader_program.h"
#include "gl/shadow_pass.h"
#include "vagus/character.h"
#include "vagus/face_state.h"
#include "vagus/renderer.h"

namespace vagus::gl {

// This frame's lights (the LightRig with its defaults) and the key light's view:
// orthographic, fitted to the scene's bounding sphere.
struct FrameLight {
  glm::vec3 keyDir{0.0f}, fillDir{0.0f}, rimDir{0.0f};
  glm::vec3 keyColour{0.0f}, fillColour{0.0f}, rimColour{0.0f};
  float exposure = 1.0f;
  glm::mat4 viewProj{1.0f};
};
FrameLight frame_light(const LightRig& light, float luminance, glm::vec3 sceneCentre,
                       float sceneRadius);

// What the face programs read (see set_face_uniforms), gathered once per frame.
struct FaceUniforms {
  const RendererDesc& desc;  // the light rig, the skin and the debug view
  const Camera& camera;
  const Character& character;
  const MeshUpload& mesh;
  const ShadowPass& shadow;
  const FrameLight& light;
  const FaceState& state;
  glm::mat4 viewProj{1.0f};
  int height = 0;
};
// Uses `p` and sets every uniform the face programs declare; texture units 0..3 hold the
// skin LUT, the detail, the sweat/tear texture and the shadow map, kMaterialFirstUnit.. an
// imported part's maps (MaterialTextures::bind, per draw).
void set_face_uniforms(Program& p, const FaceUniforms& u);
// A pixel's world size at unit distance for `camera` on a frame `height` pixels high
// (face.frag's uPixelFootprint, SubsurfacePass's tap spacing).
float pixel_footprint(const Camera& camera, int height);

class FacePass {
 public:
  // `tierDefines`: the quality tier's, before each variant's own.
  bool load(const std::filesystem::path& shaderDir, std::string& error,
            const std::string& tierDefines);
  // The character's materials and their textures, for the textured parts (Part::textured);
  // both outlive the pass.
  void set_materials(const Character& character, const MaterialTextures& textures) {
    character_ = &character;
    textures_ = &textures;
  }
  // The frame's colour and depth buffers, with `samples` samples (1: single-sampled).
  bool create_targets(int width, int height, int samples, std::string& error);
  void release_targets();
  GLuint framebuffer() const { return targets_.framebuffer.id(); }
  GLuint depth() const { return targets_.depth.id(); }

  void set_uniforms(const FaceUniforms& u);
  // Binds the framebuffer and clears it: the background, and the depth unless it is kept
  // (it holds the skin's from the G-buffer).
  void clear(bool shaded, bool keepDepth);
  // The opaque or the transparent parts (skipSkin: the skin is shaded from the G-buffer; a
  // textured skin is not in it). Textured parts draw in the MaterialId view too, alpha-tested.
  // `beginMouth`, where the mouth's occlusion is tested, begins each run of mouth interior
  // parts (MouthOcclusion::begin); the run ends its conditional rendering.
  void draw_parts(const std::vector<Part>& parts, bool transparent, bool skipSkin, bool idView,
                  CullState& cull, const std::function<void()>& beginMouth);
  // Another pass used its own program: the next draw binds one of these again.
  void forget_program() { current_ = nullptr; }

 private:
  // The program variants (see face.frag): skin, debug views, one for each built-in part
  // (VAGUS_PART: the eye's and the mouth's materials, and the untextured generic), and the
  // imported materials: Generic and Eyeball, hair cards, textured skin, each with alpha (mask
  // and blend) and the first and last also opaque (no discard, so depth is tested early).
  enum Variant {
    kSkinVariant,
    kDebugVariant,
    // MaterialKind::MouthSocket .. MaterialKind::Generic, in that order.
    kPartVariant,
    kPartVariantEnd = kPartVariant + static_cast<int>(MaterialKind::Generic) -
                      static_cast<int>(MaterialKind::MouthSocket) + 1,
    kMaterialVariant = kPartVariantEnd,
    kMaterialOpaqueVariant,
    kMaterialHairVariant,
    kTexturedSkinVariant,
    kTexturedSkinOpaqueVariant,
    kVariantCount
  };
  Program& part_variant(MaterialKind kind);  // an untextured part's
  Program& material_variant(const Part& part);
  std::array<Program, kVariantCount> variants_;
  Program* current_ = nullptr;
  const Character* character_ = nullptr;
  const MaterialTextures* textures_ = nullptr;
  struct Targets {
    GlFramebuffer framebuffer;
    GlRenderbuffer colour, depth;
  };
  Targets targets_;
};

}  // namespace vagus::gl
