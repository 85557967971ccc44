#include "gl/mesh_upload.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>

#include "gl/material_textures.h"
#include "gl/mesh_lod.h"
#include "gl/skin_maps.h"

namespace vagus::gl {
namespace {

bool is_transparent(const Material& m) {
  switch (m.kind) {
    case MaterialKind::Sclera:  // its cornea is clear (see face.frag)
    case MaterialKind::LacrimalFluid:
    case MaterialKind::EyeBlend:
    case MaterialKind::EyeOcclusion:
    case MaterialKind::Eyelashes: return true;
    default: break;
  }
  return m.blended();
}

// Draw order inside each list: skin first (it hides most of the rest: early depth rejects),
// then eyes, then the mouth. Transparent: occlusion, blend, tear line, lashes on top.
int draw_rank(MaterialKind kind) {
  switch (kind) {
    case MaterialKind::Skin: return 0;
    case MaterialKind::Iris: return 2;
    case MaterialKind::Teeth: return 3;
    case MaterialKind::GumsTongue: return 4;
    case MaterialKind::MouthSocket: return 5;
    case MaterialKind::Generic: return 6;
    case MaterialKind::Eyeball: return 7;
    case MaterialKind::Hair: return 14;
    case MaterialKind::Sclera: return 9;
    case MaterialKind::EyeOcclusion: return 10;
    case MaterialKind::EyeBlend: return 11;
    case MaterialKind::LacrimalFluid: return 12;
    case MaterialKind::Eyelashes: return 13;
  }
  return 6;
}

float default_roughness(MaterialKind kind, float fallback) {
  switch (kind) {
    case MaterialKind::Skin: return 0.46f;
    case MaterialKind::Teeth: return 0.25f;
    case MaterialKind::GumsTongue: return 0.3f;
    case MaterialKind::Sclera:
    case MaterialKind::Iris: return 0.08f;
    default: break;
  }
  return fallback;
}

constexpr std::size_t kStatic = 13;  // floats per vertex of the static attributes

// The kinds an imported avatar brings that the built-in heads never do.
bool is_imported_kind(MaterialKind kind) {
  return kind == MaterialKind::Generic || kind == MaterialKind::Hair ||
         kind == MaterialKind::Eyeball;
}

// Static attributes, kStatic floats per vertex: uv, rest position, skin parameters,
// vermilion, face weight (Anatomy::faceWeight; 1 everywhere when it has none, so that a
// textured skin's physiology covers the whole Skin part), the second UV set (the first where
// the character has none).
std::vector<float> static_attributes(const Character& c) {
  const std::size_t n = c.positions.size();
  const std::vector<glm::vec4> skin = compute_skin_attributes(c);
  const std::vector<float> lips = compute_vermilion(c);
  const std::vector<float>& face = c.anatomy.faceWeight;
  const bool hasFace = face.size() == n;
  std::vector<float> data(n * kStatic);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::vec2 uv = i < c.uvs.size() ? c.uvs[i] : glm::vec2(0.0f);
    float* d = data.data() + i * kStatic;
    d[0] = uv.x;
    d[1] = uv.y;
    d[2] = c.positions[i].x;
    d[3] = c.positions[i].y;
    d[4] = c.positions[i].z;
    d[5] = skin[i].x;
    d[6] = skin[i].y;
    d[7] = skin[i].z;
    d[8] = skin[i].w;
    d[9] = lips[i];
    d[10] = hasFace ? (std::isfinite(face[i]) ? std::clamp(face[i], 0.0f, 1.0f) : 0.0f) : 1.0f;
    const glm::vec2 uv1 = c.uvs1.size() == n ? c.uvs1[i] : uv;
    d[11] = uv1.x;
    d[12] = uv1.y;
  }
  return data;
}

// Which parts get coarse triangles, and how coarse (against a pixel of about 0.8 mm on the
// face at 640x480). The mouth interior lies behind the lips: the teeth keep their outlines
// within 0.15 mm (at more, the gap between the front teeth opens), the mouth socket's back
// wall keeps half of its triangles (its highlight shows the facets), and the tongue keeps all
// of them (its highlight moves with its shading normals). The skin's coarse triangles are
// drawn into the 256-texel shadow map alone, whose texels are over 1 mm wide and blurred.
std::optional<LodTarget> coarse_target(const Part& part) {
  if (part.transparent || part.mask) return std::nullopt;
  switch (part.kind) {
    case MaterialKind::Teeth: return LodTarget{0.25f, 1.5e-4f};
    case MaterialKind::MouthSocket: return LodTarget{0.5f, 2.5e-4f};
    case MaterialKind::Skin: return LodTarget{0.25f, 5e-4f};
    default: return std::nullopt;
  }
}

// The submeshes as parts, sorted by draw rank.
std::vector<Part> sorted_parts(const Character& c) {
  std::vector<Part> parts;
  for (const auto& sm : c.submeshes) {
    if (sm.indexCount == 0) continue;
    Part part;
    part.count = static_cast<GLsizei>(sm.indexCount);
    part.offsetBytes = static_cast<std::size_t>(sm.firstIndex) * sizeof(std::uint32_t);
    if (sm.material >= 0 && static_cast<std::size_t>(sm.material) < c.materials.size()) {
      const Material& m = c.materials[static_cast<std::size_t>(sm.material)];
      part.material = sm.material;
      part.kind = m.kind;
      part.baseColour = m.baseColour;
      part.roughness = default_roughness(m.kind, m.roughness);
      part.transparent = is_transparent(m);
      // The skin is closed and faces outward: its back faces are never seen (unless its
      // material says it is double-sided). Eyes are not culled: the built-in head's iris is a
      // one-sided disc wound either way. An imported part is culled unless double-sided.
      part.cull = (m.kind == MaterialKind::Skin || is_imported_kind(m.kind)) && !m.doubleSided;
      part.textured = is_imported_kind(m.kind) ||
                      (m.kind == MaterialKind::Skin && m.baseColourMap.present());
      part.mask = m.alphaMode == AlphaMode::Mask;
      part.blend = m.blended() && (part.textured || m.kind == MaterialKind::Skin);
      // The centroid (for the blended parts' order) and, on an eyeball, the iris centre.
      glm::dvec3 sum(0.0);
      double used = 0.0;
      std::uint32_t front = ~0u;
      for (std::uint32_t k = 0; k < sm.indexCount; ++k) {
        const std::size_t at = static_cast<std::size_t>(sm.firstIndex) + k;
        if (at >= c.indices.size()) break;
        const std::uint32_t v = c.indices[at];
        if (v >= c.positions.size()) continue;
        sum += glm::dvec3(c.positions[v]);
        used += 1.0;
        if (front == ~0u || c.positions[v].z > c.positions[front].z) front = v;
      }
      if (used > 0.0) part.centroid = glm::vec3(sum / used);
      if (m.kind == MaterialKind::Eyeball) {
        if (front != ~0u && front < c.uvs.size()) part.irisUv = c.uvs[front];
        const int t = m.baseColourMap.texture;
        part.irisUvRadius = t >= 0 && static_cast<std::size_t>(t) < c.textures.size()
                                ? measure_iris_uv_radius(c.textures[static_cast<std::size_t>(t)],
                                                         m.baseColourMap, part.irisUv)
                                : kIrisUvRadiusFallback;
      }
    }
    parts.push_back(part);
  }
  std::stable_sort(parts.begin(), parts.end(), [](const Part& a, const Part& b) {
    return draw_rank(a.kind) < draw_rank(b.kind);
  });
  return parts;
}

}  // namespace

std::vector<Part> transparent_order(const std::vector<Part>& parts, glm::vec3 eye) {
  std::vector<Part> order;
  for (const Part& p : parts)
    if (p.transparent && !p.blend) order.push_back(p);
  const std::size_t builtIn = order.size();
  for (const Part& p : parts)
    if (p.transparent && p.blend) order.push_back(p);
  std::stable_sort(order.begin() + static_cast<std::ptrdiff_t>(builtIn), order.end(),
                   [eye](const Part& a, const Part& b) {
                     return glm::distance(a.centroid, eye) > glm::distance(b.centroid, eye);
                   });
  return order;
}

bool has_own_hair(const Character& c) {
  for (const Submesh& sm : c.submeshes)
    if (sm.indexCount > 0 && sm.material >= 0 &&
        static_cast<std::size_t>(sm.material) < c.materials.size() &&
        c.materials[static_cast<std::size_t>(sm.material)].kind == MaterialKind::Hair)
      return true;
  return false;
}

bool is_mouth_interior(MaterialKind kind) {
  return kind == MaterialKind::Teeth || kind == MaterialKind::GumsTongue ||
         kind == MaterialKind::MouthSocket;
}

bool is_eye_part(MaterialKind kind) {
  return kind >= MaterialKind::Sclera && kind <= MaterialKind::Eyelashes;
}

// Iris radius (in the rest mesh, about each eye's optical axis) and the mouth's depth range.
void MeshUpload::measure_eyes_and_mouth(const Character& c) {
  const std::size_t n = c.positions.size();
  float irisMax = 0.0f, irisBack = 0.0f;
  float mouthBack = 1e9f, mouthFront = -1e9f;
  for (const auto& sm : c.submeshes) {
    if (sm.material < 0 || static_cast<std::size_t>(sm.material) >= c.materials.size()) continue;
    const MaterialKind kind = c.materials[static_cast<std::size_t>(sm.material)].kind;
    for (std::uint32_t k = 0; k < sm.indexCount; ++k) {
      const std::uint32_t v = c.indices[sm.firstIndex + k];
      if (v >= n) continue;
      const glm::vec3 p = c.positions[v];
      if (kind == MaterialKind::Iris) {
        const glm::vec3 centre = p.x > 0.0f ? c.leftEye.centre : c.rightEye.centre;
        const glm::vec3 local = p - centre;
        if (local.z > 0.0f) irisMax = std::max(irisMax, std::hypot(local.x, local.y));
        irisBack = std::min(irisBack, local.z);
      } else if (kind == MaterialKind::Teeth || kind == MaterialKind::GumsTongue ||
                 kind == MaterialKind::MouthSocket) {
        mouthBack = std::min(mouthBack, p.z);
        mouthFront = std::max(mouthFront, p.z);
      }
    }
  }
  const float eyeRadius = 0.5f * (c.leftEye.radius + c.rightEye.radius);
  // An Iris mesh reaching behind the eye's centre is a whole eyeball carrying the sclera too
  // (ICT-FaceKit); the Sclera mesh is then a clear coat over it. The iris's radius follows
  // the human eye: 11.7 mm visible iris on a 24 mm eyeball.
  eyeCoat_ = irisBack < -0.5f * eyeRadius;
  irisRadius_ = (irisMax > 0.0f && !eyeCoat_) ? irisMax : eyeRadius * (kIrisDiameterMm / 24.0f);
  irisCentreLeft_ = c.leftEye.centre;
  irisCentreRight_ = c.rightEye.centre;
  if (eyeCoat_) measure_iris_plate(c, eyeRadius);
  if (mouthFront > mouthBack) mouthDepth_ = glm::vec2(mouthBack, mouthFront);
}

// On a whole eyeball the iris is its flattened front, the plate: the vertices within 6 % of
// the radius of the frontmost. Its centre is the optical axis (the sclera's fitted sphere,
// bulged by the cornea, sits off it by a millimetre or more), its extent the iris radius and
// its depth the iris plane (the plate has a hole for the pupil, seen through to the ball's back).
void MeshUpload::measure_iris_plate(const Character& c, float eyeRadius) {
  const std::size_t n = c.positions.size();
  float front[2] = {-1e9f, -1e9f};
  auto each_iris_vertex = [&](auto&& f) {
    for (const auto& sm : c.submeshes) {
      if (sm.material < 0 || static_cast<std::size_t>(sm.material) >= c.materials.size()) continue;
      if (c.materials[static_cast<std::size_t>(sm.material)].kind != MaterialKind::Iris) continue;
      for (std::uint32_t k = 0; k < sm.indexCount; ++k) {
        const std::uint32_t v = c.indices[sm.firstIndex + k];
        if (v >= n) continue;
        const glm::vec3 p = c.positions[v];
        const int side = p.x > 0.0f ? 0 : 1;
        f(side, p - (side == 0 ? c.leftEye.centre : c.rightEye.centre));
      }
    }
  };
  each_iris_vertex([&](int side, glm::vec3 local) { front[side] = std::max(front[side], local.z); });
  glm::vec2 sum[2] = {glm::vec2(0.0f), glm::vec2(0.0f)};
  float count[2] = {0.0f, 0.0f};
  const float depth = 0.06f * eyeRadius;
  each_iris_vertex([&](int side, glm::vec3 local) {
    if (local.z < front[side] - depth) return;
    sum[side] += glm::vec2(local);
    count[side] += 1.0f;
  });
  if (count[0] < 8.0f || count[1] < 8.0f) return;
  const glm::vec2 axis[2] = {sum[0] / count[0], sum[1] / count[1]};
  float reach = 0.0f;
  each_iris_vertex([&](int side, glm::vec3 local) {
    if (local.z >= front[side] - depth)
      reach = std::max(reach, glm::length(glm::vec2(local) - axis[side]));
  });
  irisCentreLeft_ = c.leftEye.centre + glm::vec3(axis[0], 0.0f);
  irisCentreRight_ = c.rightEye.centre + glm::vec3(axis[1], 0.0f);
  irisRadius_ = std::clamp(reach, 0.3f * eyeRadius, irisRadius_);
  irisPlane_ = 0.5f * (front[0] + front[1]) - 0.5f * depth;
}

void MeshUpload::upload_static(const Character& c, bool coarse) {
  const std::size_t n = c.positions.size();
  vertexCount_ = n;

  // Scene bounds for the shadow map.
  glm::vec3 lo(1e9f), hi(-1e9f);
  for (const auto& p : c.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  sceneCentre_ = 0.5f * (lo + hi);
  sceneRadius_ = std::max(0.5f * glm::length(hi - lo), 0.01f);

  const std::vector<float> data = static_attributes(c);
  measure_eyes_and_mouth(c);
  parts_ = sorted_parts(c);

  vao_ = GlVertexArray::create();
  glBindVertexArray(vao_.id());
  // Positions and normals: one buffer each, allocated once and overwritten in place
  // (glBufferSubData straight from the rig's arrays: no interleaving copy, no re-allocation).
  positionVbo_ = GlBuffer::create();
  glBindBuffer(GL_ARRAY_BUFFER, positionVbo_.id());
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n * sizeof(glm::vec3)),
               c.positions.data(), GL_DYNAMIC_DRAW);
  glEnableVertexAttribArray(0);
  glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
  std::vector<glm::vec3> restNormals(c.normals);
  restNormals.resize(n, glm::vec3(0.0f, 0.0f, 1.0f));
  normalVbo_ = GlBuffer::create();
  glBindBuffer(GL_ARRAY_BUFFER, normalVbo_.id());
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n * sizeof(glm::vec3)),
               restNormals.data(), GL_DYNAMIC_DRAW);
  glEnableVertexAttribArray(1);
  glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
  staticVbo_ = GlBuffer::create();
  glBindBuffer(GL_ARRAY_BUFFER, staticVbo_.id());
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(float)),
               data.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(2);
  constexpr GLsizei kStride = kStatic * sizeof(float);
  glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, kStride, nullptr);
  glEnableVertexAttribArray(3);
  glVertexAttribPointer(3, 3, GL_FLOAT, GL_FALSE, kStride,
                        reinterpret_cast<void*>(2 * sizeof(float)));
  glEnableVertexAttribArray(4);
  glVertexAttribPointer(4, 4, GL_FLOAT, GL_FALSE, kStride,
                        reinterpret_cast<void*>(5 * sizeof(float)));
  glEnableVertexAttribArray(6);
  glVertexAttribPointer(6, 1, GL_FLOAT, GL_FALSE, kStride,
                        reinterpret_cast<void*>(9 * sizeof(float)));
  glEnableVertexAttribArray(9);
  glVertexAttribPointer(9, 1, GL_FLOAT, GL_FALSE, kStride,
                        reinterpret_cast<void*>(10 * sizeof(float)));
  glEnableVertexAttribArray(10);
  glVertexAttribPointer(10, 2, GL_FLOAT, GL_FALSE, kStride,
                        reinterpret_cast<void*>(11 * sizeof(float)));
  tension_.assign(n, glm::vec4(0.0f));
  tensionScalar_.assign(n, glm::vec2(0.0f));
  crease_.assign(n, glm::vec2(0.0f));
  tensionMap_ = TensionMap(c.positions, c.indices);
  creaseField_ = CreaseField(c);
  tensionVbo_ = GlBuffer::create();
  glBindBuffer(GL_ARRAY_BUFFER, tensionVbo_.id());
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(n * sizeof(glm::vec4)), tension_.data(),
               GL_DYNAMIC_DRAW);
  glEnableVertexAttribArray(5);
  glVertexAttribPointer(5, 4, GL_FLOAT, GL_FALSE, sizeof(glm::vec4), nullptr);
  // The coarse triangles follow the character's own in one index buffer.
  std::vector<std::uint32_t> indices = c.indices;
  for (Part& part : parts_) {
    const auto target = coarse ? coarse_target(part) : std::nullopt;
    if (!target) continue;
    const std::size_t first = part.offsetBytes / sizeof(std::uint32_t);
    const std::span<const std::uint32_t> own(c.indices.data() + first,
                                             static_cast<std::size_t>(part.count));
    const std::vector<std::uint32_t> fewer = coarse_triangles(c.positions, own, *target);
    if (fewer.empty()) continue;
    part.coarseCount = static_cast<GLsizei>(fewer.size());
    part.coarseOffsetBytes = indices.size() * sizeof(std::uint32_t);
    indices.insert(indices.end(), fewer.begin(), fewer.end());
  }
  ibo_ = GlBuffer::create();
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, ibo_.id());
  glBufferData(GL_ELEMENT_ARRAY_BUFFER,
               static_cast<GLsizeiptr>(indices.size() * sizeof(std::uint32_t)), indices.data(),
               GL_STATIC_DRAW);
  glBindVertexArray(0);
}

void MeshUpload::upload_folds(const std::vector<glm::vec3>& folds) {
  if (folds.size() != vertexCount_) return;
  glBindVertexArray(vao_.id());
  foldsVbo_ = GlBuffer::create();
  glBindBuffer(GL_ARRAY_BUFFER, foldsVbo_.id());
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(folds.size() * sizeof(glm::vec3)),
               folds.data(), GL_STATIC_DRAW);
  glEnableVertexAttribArray(11);
  glVertexAttribPointer(11, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
  glBindVertexArray(0);
}

void MeshUpload::upload_dynamic(const DeformedMesh& mesh, bool poseChanged) {
  const std::size_t n = vertexCount_;
  changed_ = poseChanged && mesh.positions.size() == n &&
             (lastPositions_.size() != n ||
              std::memcmp(lastPositions_.data(), mesh.positions.data(),
                          n * sizeof(glm::vec3)) != 0);
  if (changed_) {
    lastPositions_ = mesh.positions;
    glBindBuffer(GL_ARRAY_BUFFER, positionVbo_.id());
    glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(n * sizeof(glm::vec3)),
                    mesh.positions.data());
    if (mesh.normals.size() == n) {
      glBindBuffer(GL_ARRAY_BUFFER, normalVbo_.id());
      glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(n * sizeof(glm::vec3)),
                      mesh.normals.data());
    }
    // Wrinkles: compression (and stretch) per vertex and the direction creases run in.
    const bool tension = tensionMap_.compute(mesh.positions, tensionScalar_);
    const bool crease = creaseField_.compute(mesh.positions, crease_);
    if (tension || crease) {
      for (std::size_t i = 0; i < n; ++i)
        tension_[i] = glm::vec4(tension ? tensionScalar_[i] : glm::vec2(0.0f),
                                crease ? crease_[i] : glm::vec2(0.0f));
      glBindBuffer(GL_ARRAY_BUFFER, tensionVbo_.id());
      glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(n * sizeof(glm::vec4)),
                      tension_.data());
    }
  }
  eyeWorldLeft_ = mesh.leftEyeCentre;
  eyeWorldRight_ = mesh.rightEyeCentre;
  headRotation_ = glm::mat3(mesh.head);
}

}  // namespace vagus::gl
