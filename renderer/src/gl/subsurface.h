// The still tier's screen-space separable subsurface scattering (Jimenez, Zsolnai, Jarabo et
// al., "Separable Subsurface Scattering", 2015): the skin's diffuse light, blurred along x and
// then y by a 1-D kernel fitted to skin's diffusion profile, before the specular is added.
// The profile is d'Eon and Luebke's sum of six Gaussians (GPU Gems 3, ch. 14), whose red
// reaches millimetres and whose blue barely leaves the point of entry.
#pragma once

#include <array>
#include <filesystem>
#include <string>

#include <glm/glm.hpp>

#include "gl/gl_handles.h"
#include "gl/shader_program.h"
#include "vagus/renderer.h"

namespace vagus::gl {

// One tap of the kernel: its RGB weight and its offset from the centre in millimetres on the
// skin. The weights of each channel sum to 1 (the blur moves light, it makes none).
struct SssTap {
  glm::vec3 weight{0.0f};
  float offsetMm = 0.0f;
};
using SssKernel = std::array<SssTap, kSssSamples>;
// The passes read their inputs on these texture units, past the materials' (the skin LUT,
// detail and shadow units stay bound for the parts drawn after).
inline constexpr int kSssFirstUnit = 13;
// Tap 0 is the centre; the others lie either side, denser near the centre (the profile's
// mass is there), out to kSssRangeMm.
inline constexpr float kSssRangeMm = 6.0f;
SssKernel sss_kernel();
// The profile's 1-D value at `mm` from the point of entry, per channel (each channel's
// Gaussians' weights sum to 1).
glm::vec3 skin_profile(float mm);

// The scattering over the deferred skin's pixels (DeferredSkin runs it): its shading pass
// (face.frag with VAGUS_SSS) writes the diffuse and the specular apart into shading's
// targets; blur() scatters the diffuse along x into a temporary and along y back; the
// composite (face.frag with VAGUS_SSS_COMPOSITE) adds the specular and tone maps.
class SubsurfacePass {
 public:
  bool load(const std::filesystem::path& shaderDir, std::string& error);
  // The diffuse, specular and temporary targets (RGBA16F), sharing `depth`: every pass is a
  // full-screen triangle at the far plane tested GREATER against the skin's depth.
  bool create_targets(int width, int height, GLuint depth, std::string& error);
  void release_targets();
  // Clears the targets and binds the shading pass's framebuffer.
  void begin_shading();
  // The two blur passes, with the depth test already GREATER and the full-screen vertex
  // array bound. `pixelFootprint`: a pixel's world size at unit distance; `positions`: the
  // G-buffer's world positions, bound on `positionsUnit`.
  void blur(const glm::vec3& cameraPos, float pixelFootprint, int positionsUnit);
  GLuint diffuse() const { return targets_.diffuse.id(); }
  GLuint specular() const { return targets_.specular.id(); }

 private:
  struct Targets {
    GlFramebuffer shading, horizontal, vertical;
    GlTexture diffuse, specular, temporary;
  };
  Program blur_;
  Targets targets_;
  SssKernel kernel_{};
};

}  // namespace vagus::gl
