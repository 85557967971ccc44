// The hair pass: scalp hair and the brows as shells (Lengyel et al. 2001), the skin's hair-bearing
// triangles drawn again, instanced, each instance a layer pushed out along the deformed
// normal. Layer 0 is the roots' shade, blended by the hair's coverage so the hairline is
// soft; the layers above are alpha-tested strands from a 3D cell pattern in the rest pose,
// slanted down the comb direction so the hair lies as a short crop does. No sorting: the
// layers go inner to outer and write depth. Shaded with the face's lights (face.frag,
// VAGUS_HAIR: Kajiya-Kay strands, the key light's shadow).
#pragma once

#include <filesystem>
#include <string>

#include "gl/face_pass.h"
#include "gl/gl_handles.h"
#include "gl/mesh_upload.h"
#include "gl/shader_program.h"
#include "vagus/character.h"
#include "vagus/renderer.h"

namespace vagus::gl {

class HairPass {
 public:
  // `tierDefines`: the quality tier's (renderer_tier_defines), before the pass's own.
  bool load(const std::filesystem::path& shaderDir, std::string& error,
            const std::string& tierDefines);
  // The hair's layout (hair_maps.h) over the mesh's position and normal buffers; `coarse`:
  // the scalp's full-density inside drawn with coarse triangles (RendererDesc::coarseGeometry).
  void create(const Character& character, const MeshUpload& mesh, bool coarse);
  // Whether there is anything to draw for `hair`.
  bool active(const HairDesc& hair) const {
    return browCount_ > 0 || (hair.style != HairStyle::None && scalpCount_ > 0);
  }
  // Into the bound framebuffer, after the opaque parts; leaves blending off and the
  // mesh's vertex array unbound.
  void draw(const FaceUniforms& u, const HairDesc& hair, CullState& cull);

 private:
  Program program_;
  GlVertexArray vao_;
  GlBuffer strandVbo_, ibo_;
  GlTexture strandField_;
  // The index buffer: the brows' triangles, then the scalp's (coarse ones with `coarse`).
  GLsizei browCount_ = 0, scalpCount_ = 0;
};

}  // namespace vagus::gl
