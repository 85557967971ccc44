// The character's mesh on the GPU: the static attributes (uv, rest position, skin
// parameters), positions and normals rewritten in place when the rig moves them, the wrinkle
// attribute (TensionMap and CreaseField), the indices, and the parts (submeshes with their
// materials' shading inputs) in draw order. Also what the rest mesh tells the passes: its
// bounds, the iris radius and the mouth's depth range.
#pragma once

#include <cstddef>
#include <vector>

#include <glm/glm.hpp>

#include "gl/crease_field.h"
#include "gl/gl_api.h"
#include "gl/gl_handles.h"
#include "vagus/character.h"
#include "vagus/rig.h"
#include "vagus/tension_map.h"

namespace vagus::gl {

inline constexpr float kIrisDiameterMm = 11.7f;  // adult human mean (horizontal visible iris)

struct Part {
  GLsizei count = 0;
  std::size_t offsetBytes = 0;
  // The live tier's coarse triangles over the same vertices (mesh_lod.h): the mouth interior
  // and the shadow casters; count 0 where the part has none (draw_coarse draws the fine ones).
  GLsizei coarseCount = 0;
  std::size_t coarseOffsetBytes = 0;
  MaterialKind kind = MaterialKind::Generic;
  glm::vec4 baseColour{0.8f};
  float roughness = 0.5f;
  bool transparent = false;
  bool cull = false;
  int material = -1;  // index into Character::materials, -1: none
  // Shaded with its glTF material (face.frag's VAGUS_MATERIAL, MaterialTextures): Generic,
  // Hair and Eyeball parts, and Skin with a base colour texture.
  bool textured = false;
  bool mask = false;   // AlphaMode::Mask: alpha-tested, in the shadow map too
  bool blend = false;  // AlphaMode::Blend of an imported kind: drawn back to front
  glm::vec3 centroid{0.0f};  // of the vertices its triangles use, rest pose
  // Eyeball: the iris centre in UV (the UV of the part's front-most vertex, max +Z in the
  // rest pose) and its radius in UV (measure_iris_uv_radius on the base colour texture).
  glm::vec2 irisUv{0.5f};
  float irisUvRadius = 0.0f;
};

// The transparent parts in drawing order: the built-in kinds' (eye occlusion, eye blend,
// tear line, lashes) in their rank order, then the blended ones (Part::blend) back to front
// by the distance of their centroids from `eye`.
std::vector<Part> transparent_order(const std::vector<Part>& parts, glm::vec3 eye);
// Whether the character brings hair of its own (a Hair part): the shells stay off.
bool has_own_hair(const Character& character);

// Draws a part's triangles through the bound vertex array.
inline void draw_part(const Part& part) {
  glDrawElements(GL_TRIANGLES, part.count, GL_UNSIGNED_INT,
                 reinterpret_cast<void*>(part.offsetBytes));
}

// The part's coarse triangles where it has them, else its own.
inline void draw_coarse(const Part& part) {
  if (part.coarseCount == 0) return draw_part(part);
  glDrawElements(GL_TRIANGLES, part.coarseCount, GL_UNSIGNED_INT,
                 reinterpret_cast<void*>(part.coarseOffsetBytes));
}

// Teeth, gums and tongue, mouth socket: hidden behind the lips unless the mouth is open.
bool is_mouth_interior(MaterialKind kind);
// Sclera, iris, tear film, eye blend, eye occlusion and lashes: the built-in eye's parts.
bool is_eye_part(MaterialKind kind);

// GL_CULL_FACE as last set, so that the passes switch it only where a part needs the other.
class CullState {
 public:
  void set(bool cull) {
    if (cull == on_) return;
    if (cull) glEnable(GL_CULL_FACE);
    else glDisable(GL_CULL_FACE);
    on_ = cull;
  }
  // Off, whatever it was.
  void disable() {
    glDisable(GL_CULL_FACE);
    on_ = false;
  }
  bool on() const { return on_; }

 private:
  bool on_ = false;
};

class MeshUpload {
 public:
  // The rest mesh into new buffers and the vertex array that reads them; `coarse`: with the
  // parts' coarse triangles too (Part::coarseCount).
  void upload_static(const Character& character, bool coarse);
  // The deformed mesh. Its positions are compared with the last upload: an unchanged mesh
  // keeps its buffers and its TensionMap (and, see ShadowPass, its shadow map).
  void upload_dynamic(const DeformedMesh& mesh, bool poseChanged);
  // The habitual folds (habitual_folds.h), one per vertex, into attribute 11; without them
  // the attribute reads 0 (no fine lines).
  void upload_folds(const std::vector<glm::vec3>& folds);

  void bind() const { glBindVertexArray(vao_.id()); }
  const std::vector<Part>& parts() const { return parts_; }
  // Whether the last upload_dynamic moved a vertex.
  bool changed() const { return changed_; }
  // The positions of the last upload that moved a vertex (empty before the first).
  const std::vector<glm::vec3>& positions() const { return lastPositions_; }

  glm::vec3 scene_centre() const { return sceneCentre_; }
  float scene_radius() const { return sceneRadius_; }
  float iris_radius() const { return irisRadius_; }
  // The Sclera mesh is a clear coat over a whole eyeball that carries the sclera too (see
  // measure_eyes_and_mouth).
  bool eye_coat() const { return eyeCoat_; }
  glm::vec2 mouth_depth() const { return mouthDepth_; }
  // Rest-pose points on each iris's optical axis (at the eye centre's depth); the eye
  // centres unless the iris was measured on a whole eyeball.
  glm::vec3 iris_centre_left() const { return irisCentreLeft_; }
  glm::vec3 iris_centre_right() const { return irisCentreRight_; }
  // The iris plane's rest z in front of the eye centres (0: none measured).
  float iris_plane() const { return irisPlane_; }
  glm::vec3 eye_centre_left() const { return eyeWorldLeft_; }
  glm::vec3 eye_centre_right() const { return eyeWorldRight_; }
  // The head's rotation in the last upload (DeformedMesh::head).
  const glm::mat3& head_rotation() const { return headRotation_; }
  // The deformed positions and normals (vec3 each), for passes with their own vertex arrays.
  GLuint position_buffer() const { return positionVbo_.id(); }
  GLuint normal_buffer() const { return normalVbo_.id(); }

 private:
  void measure_eyes_and_mouth(const Character& c);
  void measure_iris_plate(const Character& c, float eyeRadius);

  std::size_t vertexCount_ = 0;
  std::vector<Part> parts_;
  GlVertexArray vao_;
  GlBuffer positionVbo_, normalVbo_, staticVbo_, tensionVbo_, foldsVbo_, ibo_;
  std::vector<glm::vec4> tension_;  // stretch, compression, crease orientation (CreaseField)
  std::vector<glm::vec2> tensionScalar_;
  std::vector<glm::vec2> crease_;
  TensionMap tensionMap_;  // TensionMap of the deformed skin against the rest pose
  CreaseField creaseField_;
  std::vector<glm::vec3> lastPositions_;
  bool changed_ = true;

  glm::vec3 sceneCentre_{0.0f};
  float sceneRadius_ = 0.2f;
  float irisRadius_ = 0.0057f;
  bool eyeCoat_ = false;
  glm::vec2 mouthDepth_{0.0f, 0.01f};
  glm::vec3 eyeWorldLeft_{0.0f}, eyeWorldRight_{0.0f};
  glm::vec3 irisCentreLeft_{0.0f}, irisCentreRight_{0.0f};
  float irisPlane_ = 0.0f;
  glm::mat3 headRotation_{1.0f};
};

}  // namespace vagus::gl
