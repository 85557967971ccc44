// The textures an imported avatar's materials bring (Character::textures) on the GPU, and
// the per-draw uniforms of face.frag's VAGUS_MATERIAL (the glTF material of a part: factors,
// the five maps with their KHR_texture_transform, alpha mode, the eyeball's iris). Also the
// plain CPU pieces, testable without GL: the transform's matrix and the iris measured on an
// eye texture.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "gl/gl_handles.h"
#include "gl/mesh_upload.h"
#include "gl/shader_program.h"
#include "vagus/character.h"

namespace vagus::gl {

// The maps on texture units kMaterialFirstUnit + k, k in this order (face.frag's kBaseMap ...).
inline constexpr int kMaterialMapCount = 5;  // base colour, normal, occlusion, emissive, MR
inline constexpr int kMaterialFirstUnit = 8;
// The largest texture edge uploaded; a larger (or malformed) texture counts as absent.
inline constexpr int kMaxMaterialTextureEdge = 8192;

// KHR_texture_transform as a GLSL mat3 (column-major): uv' = T(offset) R(rotation) S(scale) uv,
// the rotation counter-clockwise in UV space whose v runs down the image (u' = c u + s v,
// v' = -s u + c v): offset (0, 1), rotation pi/2, scale 0.5 maps the unit square onto the
// lower-left quadrant, turned, as the extension's example says.
glm::mat3 uv_transform(const TextureSlot& slot);

// Whether a texture holds what its size says: 1..4 channels, edges 1..kMaxMaterialTextureEdge,
// width * height * channels bytes.
bool texture_valid(const Texture& texture);

// An eye texture's iris radius in UV about `centre` (UV, before the slot's transform),
// measured from the texture's darkness: the mean luminance on rings kIrisRingStep apart
// (kIrisRingSamples texels each, kIrisRings rings at most); the iris ends at the first ring
// past the darkest that is brighter than halfway between the darkest and the brightest (the
// sclera). kIrisUvRadiusFallback where the rings differ by less than kIrisMinContrast.
inline constexpr int kIrisRings = 100;
inline constexpr float kIrisRingStep = 0.004f;
inline constexpr int kIrisRingSamples = 32;
inline constexpr float kIrisMinContrast = 0.08f;  // of the luminance's 0..1
inline constexpr float kIrisUvRadiusFallback = 0.1f;
float measure_iris_uv_radius(const Texture& texture, const TextureSlot& slot, glm::vec2 centre);

class MaterialTextures {
 public:
  // Uploads each texture a material uses, as sRGB where it is a colour map (base colour,
  // emissive), linear where it is data; mipmapped, repeating.
  void create(const Character& character);
  // Sets face.frag's material uniforms of `part` in `p` (in use) and binds its maps.
  void bind(Program& p, const Material& m, const Part& part) const;
  // For shadow.frag's VAGUS_ALPHA_TEST: the base colour map (unit kMaterialFirstUnit, white
  // where there is none), its transform, the factor's alpha and the cutoff.
  void bind_alpha_test(Program& p, const Material& m) const;
  // Sets the sampler units of the maps in `p` (once per program).
  static void set_units(Program& p);

 private:
  // 0 where the slot has no valid texture.
  GLuint texture(const TextureSlot& slot, bool srgb) const;
  std::vector<GlTexture> srgb_, linear_;  // by Character::textures index; empty id: not used
  GlTexture white_;
};

}  // namespace vagus::gl
