#pragma once
// Coarse index lists for the live tier (MeshUpload, ShadowPass, HairPass). On llvmpipe the
// vertex work and the triangle set-up run on the drawing thread alone, and a head's mouth
// interior, its shadow casters and its hair shells are tens of thousands of triangles each,
// most far under a pixel at 640x480 or in a 256² shadow map. A coarse list keeps the same
// vertices (the rig deforms them as before), only fewer triangles between them.
#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec3.hpp>

namespace vagus::gl {

struct LodTarget {
  float share = 0.25f;         // of the triangles to keep at most
  float maxErrorMetres = 5e-4f;  // how far the coarse surface may leave the fine one
  bool lockBorder = false;  // keep every open edge's vertices (where the part meets another)
};

// The triangles `indices` (a list of triangles over `positions`, rest pose) simplified toward
// target.share of their count, never past target.maxErrorMetres (meshoptimizer's quadric
// simplifier; UV seams stay where they are, and open borders with lockBorder). Every index names a vertex that
// `indices` used. Empty where nothing could be removed, or the input is not triangles.
// `errorMetres`, where given, receives how far the result strays (at most the target's).
std::vector<std::uint32_t> coarse_triangles(const std::vector<glm::vec3>& positions,
                                            std::span<const std::uint32_t> indices,
                                            const LodTarget& target,
                                            float* errorMetres = nullptr);

}  // namespace vagus::gl
