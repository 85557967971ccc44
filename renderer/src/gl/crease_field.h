// CreaseField: the direction wrinkles run in, per skin vertex, from the deformation.
//
// Skin folds across the direction it is compressed in (forehead lines lie across the
// vertical push of the brows, crow's feet radiate from the eye corner). Per skin triangle
// the metric tensor of the UV -> position map, G = J^T J, is compared with the rest pose's;
// S = (G - G0) / (tr G0 / 2) is the relative change of squared length along each UV
// direction. Its most negative principal direction is the compression direction. Each vertex
// averages the deviatoric part of S over its triangles (area-weighted) and stores it in the
// doubled-angle form q = -((Sxx - Syy) / 2, Sxy) / kSaturation, clamped to length 1:
// q = (cos 2a, sin 2a) * anisotropy, where a is the compression direction's angle in UV space.
// The doubled angle makes the sign-less direction interpolate correctly across a triangle.
// Approximation: UV maps of faces are close to conformal, so S is taken in UV coordinates
// directly rather than solving the generalised eigenproblem against G0.
// CPU only, no GL; compute() allocates nothing.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "vagus/character.h"

namespace vagus::gl {

class CreaseField {
 public:
  // Relative anisotropic change of squared length that saturates |q| at 1 (0.2: about 10 %
  // shorter along one direction than along the other).
  static constexpr float kSaturation = 0.2f;
  // Triangles whose UV or rest area is below this are degenerate and left out.
  static constexpr float kMinArea = 1e-14f;

  CreaseField() = default;
  // Uses the triangles of the Skin submeshes that have UVs.
  explicit CreaseField(const Character& character);

  // `current`: vertex_count() positions; `out`: vertex_count() entries, q per vertex ((0, 0)
  // off the skin). false (and nothing written) on a size mismatch or an empty field.
  bool compute(std::span<const glm::vec3> current, std::span<glm::vec2> out) const;

  std::size_t vertex_count() const { return vertexCount_; }
  std::size_t triangle_count() const { return triangles_.size(); }

 private:
  struct Triangle {
    std::uint32_t a, b, c;
    float inv00, inv01, inv10, inv11;  // inverse of the UV edge matrix [ub-ua, uc-ua]
    float g0xx, g0xy, g0yy;            // rest metric in UV coordinates
    float invHalfTrace;                // 2 / tr G0
    float weight;                      // rest area
  };
  std::size_t vertexCount_ = 0;
  std::vector<Triangle> triangles_;
  mutable std::vector<glm::vec3> accumulated_;  // scratch: q sum and weight per vertex
};

}  // namespace vagus::gl
