// TensionMap: where the skin stretches and where it compresses, for wrinkles (paper, 3.1).
//
//   vagus::TensionMap map(restPositions, triangleIndices);
//   map.compute(currentPositions, tension);   // per vertex: x stretch, y compression, 0..1
//
// Per triangle the perimeter |T| = |a-b| + |b-c| + |c-a|; its tension is the relative change
// (|T1| - |T0|) / |T0| against the rest pose. Each vertex averages the tension of the
// triangles around it; stretch = max(t, 0) / saturation and compression = max(-t, 0) /
// saturation, each clamped to 0..1 (the renderer stores stretch in red, compression in blue).
// Edges are shared between triangles, so each edge length is computed once per call.
// CPU only, no GL; compute() allocates nothing, and uses scratch inside the map, so one map
// is not to be computed from two threads at once.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace vagus {

struct TensionMapOptions {
  // Relative perimeter change that saturates a channel at 1 (0.1: 10 % longer or shorter).
  float saturation = 0.1f;
  // Triangles whose rest perimeter is below this (degenerate) are left out.
  float minRestPerimeter = 1e-9f;
};

class TensionMap {
 public:
  TensionMap() = default;
  // Triangle indices out of range of `rest` drop their triangle.
  TensionMap(std::span<const glm::vec3> rest, std::span<const std::uint32_t> triangles,
             TensionMapOptions options = {});

  // `current` must have vertex_count() positions, `out` vertex_count() entries; returns
  // false (and writes nothing) otherwise. Vertices in no triangle get (0, 0).
  bool compute(std::span<const glm::vec3> current, std::span<glm::vec2> out) const;
  std::vector<glm::vec2> compute(std::span<const glm::vec3> current) const;

  std::size_t vertex_count() const { return vertexCount_; }
  std::size_t triangle_count() const { return triEdges_.size() / 3; }
  std::size_t edge_count() const { return edges_.size() / 2; }

 private:
  TensionMapOptions options_;
  std::size_t vertexCount_ = 0;
  std::vector<std::uint32_t> edges_;      // vertex pairs
  std::vector<std::uint32_t> triEdges_;   // three edge indices per triangle
  std::vector<float> restPerimeter_, invRestPerimeter_;  // per triangle
  // Vertex -> incident triangles (CSR), and 1 / count.
  std::vector<std::uint32_t> vertexStart_, vertexTriangles_;
  std::vector<float> invCount_;
  mutable std::vector<float> edgeLength_, triTension_;  // scratch, sized at construction
};

}  // namespace vagus
