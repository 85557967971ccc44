// TensionMap: per-triangle perimeter change against the rest pose, averaged per vertex.
#include "vagus/tension_map.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <glm/geometric.hpp>

namespace vagus {

TensionMap::TensionMap(std::span<const glm::vec3> rest, std::span<const std::uint32_t> triangles,
                       TensionMapOptions options)
    : options_(options), vertexCount_(rest.size()) {
  if (!(options_.saturation > 0.0f)) options_.saturation = 0.1f;
  std::unordered_map<std::uint64_t, std::uint32_t> edgeIndex;
  edgeIndex.reserve(triangles.size());
  auto edge = [&](std::uint32_t a, std::uint32_t b) {
    if (a > b) std::swap(a, b);
    const std::uint64_t key = (static_cast<std::uint64_t>(a) << 32) | b;
    auto [it, inserted] = edgeIndex.emplace(key, static_cast<std::uint32_t>(edges_.size() / 2));
    if (inserted) {
      edges_.push_back(a);
      edges_.push_back(b);
    }
    return it->second;
  };
  std::vector<std::uint32_t> triVertices;
  for (std::size_t i = 0; i + 2 < triangles.size(); i += 3) {
    const std::uint32_t a = triangles[i], b = triangles[i + 1], c = triangles[i + 2];
    if (a >= rest.size() || b >= rest.size() || c >= rest.size()) continue;
    if (a == b || b == c || c == a) continue;
    const float perimeter = glm::distance(rest[a], rest[b]) + glm::distance(rest[b], rest[c]) +
                            glm::distance(rest[c], rest[a]);
    if (!(perimeter >= options_.minRestPerimeter)) continue;
    triEdges_.push_back(edge(a, b));
    triEdges_.push_back(edge(b, c));
    triEdges_.push_back(edge(c, a));
    restPerimeter_.push_back(perimeter);
    invRestPerimeter_.push_back(1.0f / perimeter);
    triVertices.insert(triVertices.end(), {a, b, c});
  }
  // Incident triangles per vertex, compressed rows.
  vertexStart_.assign(vertexCount_ + 1, 0);
  for (std::uint32_t v : triVertices) ++vertexStart_[v + 1];
  for (std::size_t v = 0; v < vertexCount_; ++v) vertexStart_[v + 1] += vertexStart_[v];
  vertexTriangles_.resize(triVertices.size());
  std::vector<std::uint32_t> fill(vertexStart_.begin(), vertexStart_.end() - 1);
  for (std::size_t i = 0; i < triVertices.size(); ++i)
    vertexTriangles_[fill[triVertices[i]]++] = static_cast<std::uint32_t>(i / 3);
  invCount_.resize(vertexCount_);
  for (std::size_t v = 0; v < vertexCount_; ++v) {
    const std::uint32_t n = vertexStart_[v + 1] - vertexStart_[v];
    invCount_[v] = n > 0 ? 1.0f / static_cast<float>(n) : 0.0f;
  }
  edgeLength_.resize(edges_.size() / 2);
  triTension_.resize(invRestPerimeter_.size());
}

bool TensionMap::compute(std::span<const glm::vec3> current, std::span<glm::vec2> out) const {
  if (current.size() != vertexCount_ || out.size() != vertexCount_) return false;
  const std::size_t edgeCount = edges_.size() / 2;
  for (std::size_t e = 0; e < edgeCount; ++e)
    edgeLength_[e] = glm::distance(current[edges_[2 * e]], current[edges_[2 * e + 1]]);
  const std::size_t triCount = invRestPerimeter_.size();
  for (std::size_t t = 0; t < triCount; ++t) {
    // Summed in the order the rest perimeter was, so the rest pose gives exactly zero.
    const float perimeter = edgeLength_[triEdges_[3 * t]] + edgeLength_[triEdges_[3 * t + 1]] +
                            edgeLength_[triEdges_[3 * t + 2]];
    triTension_[t] = (perimeter - restPerimeter_[t]) * invRestPerimeter_[t];
  }
  const float gain = 1.0f / options_.saturation;
  for (std::size_t v = 0; v < vertexCount_; ++v) {
    float sum = 0.0f;
    for (std::uint32_t i = vertexStart_[v]; i < vertexStart_[v + 1]; ++i)
      sum += triTension_[vertexTriangles_[i]];
    const float t = sum * invCount_[v] * gain;
    out[v] = {std::clamp(t, 0.0f, 1.0f), std::clamp(-t, 0.0f, 1.0f)};
  }
  return true;
}

std::vector<glm::vec2> TensionMap::compute(std::span<const glm::vec3> current) const {
  std::vector<glm::vec2> out(vertexCount_, glm::vec2(0.0f));
  compute(current, out);
  return out;
}

}  // namespace vagus
