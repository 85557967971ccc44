#include "gl/hair_maps.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "gl/skin_maps.h"
#include "vagus/character_io.h"

namespace vagus::gl {
namespace {

constexpr float kPi = 3.14159265f;

bool is_skin_vertex(const Character& c, std::size_t i) {
  return i < c.skinVertexCount && i < c.seam_first();
}

}  // namespace

Skull fit_skull(const Character& c) {
  Skull s;
  if (c.skinVertexCount == 0 || c.leftEye.radius <= 0.0f || c.rightEye.radius <= 0.0f)
    return s;
  s.eyeMid = 0.5f * (c.leftEye.centre + c.rightEye.centre);
  s.interocular = glm::distance(c.leftEye.centre, c.rightEye.centre);
  if (s.interocular <= 1e-4f) return s;
  // The vault starts about half an interocular distance above the eyes (the brows are at a
  // third): below it the face and the temples flatten the sphere.
  const float floorY = s.eyeMid.y + 0.5f * s.interocular;
  std::vector<glm::vec3> vault;
  for (std::size_t i = 0; i < c.positions.size(); ++i)
    if (is_skin_vertex(c, i) && c.positions[i].y >= floorY) vault.push_back(c.positions[i]);
  if (vault.size() < 16 || !fit_sphere(vault.data(), vault.size(), s.centre, s.radius)) return s;
  // A plausible vault is a few interocular distances across; anything else is not a head.
  s.valid = s.radius > 0.8f * s.interocular && s.radius < 4.0f * s.interocular;
  return s;
}

float hairline_elevation(const Hairline& line, float azimuth) {
  // Piecewise linear in |azimuth|: the knots are where the line turns on an adult head.
  const float a = std::min(std::abs(azimuth), kPi);
  struct Knot {
    float azimuth, elevation;
  };
  const std::array<Knot, 9> knots{{{0.00f, line.front},
                                   {0.40f, line.temple},
                                   {0.75f, line.temporal},
                                   {1.12f, line.sideburn},
                                   {1.32f, line.sideburn},
                                   {1.45f, line.overEar},
                                   {1.95f, line.overEar},
                                   {2.30f, line.behindEar},
                                   {kPi, line.nape}}};
  for (std::size_t k = 1; k < knots.size(); ++k) {
    if (a <= knots[k].azimuth) {
      const float t = (a - knots[k - 1].azimuth) / (knots[k].azimuth - knots[k - 1].azimuth);
      return knots[k - 1].elevation + t * (knots[k].elevation - knots[k - 1].elevation);
    }
  }
  return knots.back().elevation;
}

std::vector<std::uint8_t> make_strand_field(int cells, int texelsPerCell, std::uint32_t seed) {
  cells = std::clamp(cells, 1, 64);
  texelsPerCell = std::clamp(texelsPerCell, 1, 16);
  // One root and three random bytes per cell, from a small LCG: the same seed, the same hair.
  std::uint32_t state = seed * 747796405u + 2891336453u;
  auto next = [&state] {
    state = state * 1664525u + 1013904223u;
    return static_cast<float>(state >> 8) / 16777216.0f;
  };
  const std::size_t nc = static_cast<std::size_t>(cells);
  std::vector<glm::vec3> roots(nc * nc * nc);
  std::vector<std::array<std::uint8_t, 3>> random(roots.size());
  for (std::size_t i = 0; i < roots.size(); ++i) {
    roots[i] = glm::vec3(0.1f + 0.8f * next(), 0.1f + 0.8f * next(), 0.1f + 0.8f * next());
    for (auto& b : random[i]) b = static_cast<std::uint8_t>(next() * 255.0f + 0.5f);
  }
  const int size = cells * texelsPerCell;
  const auto n = static_cast<std::size_t>(size);
  std::vector<std::uint8_t> out(n * n * n * 4);
  auto wrap = [cells](int v) { return ((v % cells) + cells) % cells; };
  for (int z = 0; z < size; ++z)
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x) {
        // Texel centres, in cells.
        const glm::vec3 p = (glm::vec3(x, y, z) + 0.5f) / static_cast<float>(texelsPerCell);
        const glm::ivec3 cell(glm::floor(p));
        float best = 1e9f;
        std::size_t nearest = 0;
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              const glm::ivec3 c = cell + glm::ivec3(dx, dy, dz);
              const std::size_t k = (static_cast<std::size_t>(wrap(c.z)) * nc +
                                     static_cast<std::size_t>(wrap(c.y))) * nc +
                                    static_cast<std::size_t>(wrap(c.x));
              const glm::vec3 d = glm::vec3(c) + roots[k] - p;
              const float dd = glm::dot(d, d);
              if (dd < best) {
                best = dd;
                nearest = k;
              }
            }
        std::uint8_t* t = out.data() + ((static_cast<std::size_t>(z) * n + static_cast<std::size_t>(y)) * n +
                                        static_cast<std::size_t>(x)) * 4;
        t[0] = static_cast<std::uint8_t>(std::min(std::sqrt(best) / kStrandFieldRange, 1.0f) * 255.0f + 0.5f);
        t[1] = random[nearest][0];
        t[2] = random[nearest][1];
        t[3] = random[nearest][2];
      }
  return out;
}

HairLayout compute_hair_layout(const Character& c, const Hairline& line) {
  HairLayout out;
  out.skull = fit_skull(c);
  out.strands.assign(c.positions.size(), glm::vec4(0.0f));
  out.shape.assign(c.positions.size(), glm::vec4(0.0f));
  if (!out.skull.valid) return out;
  // The brows where the skin paints them (compute_skin_attributes' eyebrow density).
  const std::vector<glm::vec4> skin = compute_skin_attributes(c);
  const Skull& s = out.skull;
  auto elevation = [&](const glm::vec3& p) {
    const glm::vec3 d = glm::normalize(p - s.centre);
    return std::asin(std::clamp(d.y, -1.0f, 1.0f));
  };
  const float eyeElevation = elevation(s.eyeMid);
  // The crown's whorl: at the back of the vault's top, where the hair parts every way.
  const glm::vec3 whorl = glm::normalize(glm::vec3(0.0f, std::sin(1.05f), -std::cos(1.05f)));
  const std::size_t n = c.positions.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t src = i >= c.seam_first() ? c.seamSources[i - c.seam_first()] : i;
    if (!is_skin_vertex(c, src)) continue;
    const glm::vec3 d = glm::normalize(c.positions[src] - s.centre);
    const glm::vec3 nrm = src < c.normals.size() ? glm::normalize(c.normals[src]) : d;
    auto tangent = [&nrm](glm::vec3 v, glm::vec3 fallback) {
      v -= nrm * glm::dot(nrm, v);
      const float len = glm::length(v);
      return len > 1e-5f ? v / len : fallback;
    };
    const float brow = skin[src].w;
    if (brow > 0.02f) {
      // Out from the midline, rising over the brow's head and falling toward its tail.
      const float side = c.positions[src].x >= s.eyeMid.x ? 1.0f : -1.0f;
      const float along = std::clamp((std::abs(c.positions[src].x - s.eyeMid.x) / s.interocular -
                                      0.12f) / 0.8f, 0.0f, 1.0f);
      const glm::vec3 comb =
          tangent(glm::vec3(side, 0.45f - 0.9f * along, 0.0f), glm::vec3(side, 0.0f, 0.0f));
      out.strands[i] = glm::vec4(comb, std::min(brow, 1.0f));
      out.shape[i] = glm::vec4(0.0f, kBrowLean, kBrowCell, 0.0f);
      continue;
    }
    const float azimuth = std::atan2(d.x, d.z);
    const float rel = std::asin(std::clamp(d.y, -1.0f, 1.0f)) - eyeElevation;
    const float edge = hairline_elevation(line, azimuth);
    const float t = std::clamp((rel - edge + line.feather) / (2.0f * line.feather), 0.0f, 1.0f);
    const float coverage = t * t * (3.0f - 2.0f * t);
    if (coverage <= 0.0f) continue;
    // Away from the whorl and a little down, in the skin's tangent plane.
    const glm::vec3 comb =
        tangent((d - whorl) + glm::vec3(0.0f, -0.35f, 0.0f), glm::vec3(0.0f, -1.0f, 0.0f));
    out.strands[i] = glm::vec4(comb, coverage);
    const float up = std::clamp((rel - line.overEar) / line.taperHeight, 0.0f, 1.0f);
    const float length = line.sideLength + (1.0f - line.sideLength) * up * up * (3.0f - 2.0f * up);
    out.shape[i] = glm::vec4(length, kScalpLean, kScalpCell, 1.0f);
  }
  std::vector<std::uint32_t> scalp;
  for (const Submesh& sm : c.submeshes) {
    if (sm.material < 0 || static_cast<std::size_t>(sm.material) >= c.materials.size() ||
        c.materials[sm.material].kind != MaterialKind::Skin)
      continue;
    for (std::uint32_t k = sm.firstIndex; k + 2 < sm.firstIndex + sm.indexCount; k += 3) {
      const std::uint32_t a = c.indices[k], b = c.indices[k + 1], e = c.indices[k + 2];
      if (a >= n || b >= n || e >= n) continue;
      if (std::max({out.strands[a].w, out.strands[b].w, out.strands[e].w}) <= 0.0f) continue;
      const bool brow = std::max({out.shape[a].y, out.shape[b].y, out.shape[e].y}) == kBrowLean;
      (brow ? out.indices : scalp).insert(brow ? out.indices.end() : scalp.end(), {a, b, e});
    }
  }
  out.browIndexCount = out.indices.size();
  out.indices.insert(out.indices.end(), scalp.begin(), scalp.end());
  return out;
}

}  // namespace vagus::gl
