// Deferred skin (SkinShading::Deferred): the skin's attributes and depth into a G-buffer
// (skin_gbuffer.frag), then its shading by one full-screen pass (face.frag with
// VAGUS_DEFERRED). The G-buffer is single-sampled: with MSAA the skin is shaded forward.
// With subsurface scattering (the still tier), the shading pass writes the diffuse and the
// specular apart and SubsurfacePass scatters the diffuse before they are added.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "gl/gl_handles.h"
#include "gl/mesh_upload.h"
#include "gl/shader_program.h"
#include "gl/subsurface.h"

namespace vagus::gl {

inline constexpr int kGBufferTargets = 3;  // see skin_gbuffer.frag
// face.frag reads the G-buffer through these samplers, on units kGBufferFirstUnit and on.
inline constexpr int kGBufferFirstUnit = 4;
inline constexpr const char* kGBufferSamplers[kGBufferTargets] = {"uGPosition", "uGSurface",
                                                                  "uGSkin"};

class DeferredSkin {
 public:
  // `tierDefines` go to every program (the quality tier's); `subsurface` adds the scattering.
  bool load(const std::filesystem::path& shaderDir, std::string& error,
            const std::string& tierDefines, bool subsurface);
  // The G-buffer, sharing `depth` (the colour pass's depth buffer): the skin's depth stays
  // for the eyes, the mouth and its occlusion query.
  bool create_targets(int width, int height, GLuint depth, std::string& error);
  void release_targets();

  // Both read the face uniforms (set_face_uniforms).
  Program& gbuffer_program() { return gbuffer_; }
  Program& shading_program() { return shading_; }

  // Whether a part is shaded here: the opaque built-in skin (a textured skin is shaded
  // forward with its material, FacePass).
  static bool takes(const Part& part) {
    return part.kind == MaterialKind::Skin && !part.transparent && !part.textured;
  }
  // The opaque skin parts into the G-buffer, every target cleared first.
  void fill(const std::vector<Part>& parts, CullState& cull);
  // The skin's shading from the G-buffer into `colour`, whose depth is the G-buffer's (left
  // bound). `fullScreen`: an empty vertex array; the mesh's is bound again after. The
  // scattering's taps are spaced by `cameraPos` and `pixelFootprint` (a pixel's world size at
  // unit distance).
  void shade(CullState& cull, const GlVertexArray& fullScreen, const MeshUpload& mesh,
             GLuint colour, const glm::vec3& cameraPos, float pixelFootprint);

 private:
  struct Targets {
    GlFramebuffer framebuffer;
    std::array<GlTexture, kGBufferTargets> textures;
  };
  Program gbuffer_, shading_, composite_;
  Targets targets_;
  bool subsurface_ = false;
  SubsurfacePass sss_;
};

}  // namespace vagus::gl
