#include "gl/mesh_lod.h"

#include <algorithm>
#include <cmath>

#include <meshoptimizer.h>

namespace vagus::gl {

std::vector<std::uint32_t> coarse_triangles(const std::vector<glm::vec3>& positions,
                                            std::span<const std::uint32_t> indices,
                                            const LodTarget& target, float* errorMetres) {
  if (errorMetres) *errorMetres = 0.0f;
  if (indices.size() < 3 || indices.size() % 3 != 0 || positions.empty()) return {};
  if (!(target.share > 0.0f && target.share < 1.0f) || !(target.maxErrorMetres > 0.0f))
    return {};
  // A bad index in a character file would be read past the positions: refuse the part.
  for (std::uint32_t i : indices)
    if (i >= positions.size()) return {};
  static_assert(sizeof(glm::vec3) == 3 * sizeof(float));
  const float* xyz = &positions[0].x;
  // meshoptimizer measures error relative to the mesh's extent.
  const float scale = meshopt_simplifyScale(xyz, positions.size(), sizeof(glm::vec3));
  if (!(scale > 0.0f) || !std::isfinite(scale)) return {};
  std::size_t wanted = static_cast<std::size_t>(static_cast<float>(indices.size()) * target.share);
  wanted = std::max<std::size_t>(wanted / 3 * 3, 3);
  std::vector<std::uint32_t> out(indices.size());
  float error = 0.0f;
  const std::size_t kept =
      meshopt_simplify(out.data(), indices.data(), indices.size(), xyz, positions.size(),
                       sizeof(glm::vec3), wanted, target.maxErrorMetres / scale,
                       target.lockBorder ? unsigned{meshopt_SimplifyLockBorder} : 0u, &error);
  if (kept == 0 || kept >= indices.size()) return {};
  out.resize(kept);
  if (errorMetres) *errorMetres = std::min(error * scale, target.maxErrorMetres);
  // The vertex cache order meshoptimizer gives a draw: fewer vertex shader runs per triangle.
  meshopt_optimizeVertexCache(out.data(), out.data(), out.size(), positions.size());
  return out;
}

}  // namespace vagus::gl
