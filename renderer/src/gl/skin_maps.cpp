#include "gl/skin_maps.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

namespace vagus::gl {
namespace {

constexpr double kPi = 3.14159265358979323846;

// d'Eon & Luebke's skin profile: variance (mm^2) and RGB weight of each Gaussian.
struct Gaussian {
  double variance;
  std::array<double, 3> weight;
};
constexpr std::array<Gaussian, 6> kSkinProfile = {{{0.0064, {0.233, 0.455, 0.649}},
                                                   {0.0484, {0.100, 0.336, 0.344}},
                                                   {0.187, {0.118, 0.198, 0.0}},
                                                   {0.567, {0.113, 0.007, 0.007}},
                                                   {1.99, {0.358, 0.004, 0.0}},
                                                   {7.41, {0.078, 0.0, 0.0}}}};

std::uint32_t hash(std::uint32_t x, std::uint32_t y, std::uint32_t seed) {
  std::uint32_t h = x * 0x8da6b343u ^ y * 0xd8163841u ^ seed * 0xcb1ab31fu;
  h ^= h >> 16;
  h *= 0x7feb352du;
  h ^= h >> 15;
  h *= 0x846ca68bu;
  h ^= h >> 16;
  return h;
}

float hash01(std::uint32_t x, std::uint32_t y, std::uint32_t seed) {
  return static_cast<float>(hash(x, y, seed) & 0xffffffu) / 16777215.0f;
}

// Value noise on a lattice of `period` cells per tile, so the tile repeats seamlessly.
float value_noise(float u, float v, int period, std::uint32_t seed) {
  const float x = u * static_cast<float>(period), y = v * static_cast<float>(period);
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0);
  auto wrap = [period](int i) { return static_cast<std::uint32_t>(((i % period) + period) % period); };
  const float a = hash01(wrap(x0), wrap(y0), seed), b = hash01(wrap(x0 + 1), wrap(y0), seed);
  const float c = hash01(wrap(x0), wrap(y0 + 1), seed), d = hash01(wrap(x0 + 1), wrap(y0 + 1), seed);
  const float sx = fx * fx * (3.0f - 2.0f * fx), sy = fy * fy * (3.0f - 2.0f * fy);
  return (a + (b - a) * sx) + ((c + (d - c) * sx) - (a + (b - a) * sx)) * sy;
}

float fbm(float u, float v, int period, int octaves, std::uint32_t seed) {
  float sum = 0.0f, amplitude = 0.5f, norm = 0.0f;
  for (int o = 0; o < octaves; ++o) {
    sum += amplitude * value_noise(u, v, period << o, seed + static_cast<std::uint32_t>(o) * 101u);
    norm += amplitude;
    amplitude *= 0.5f;
  }
  return sum / norm;
}

// Distance to the nearest of one random point per cell (Worley), in cell units, tileable.
float worley(float u, float v, int period, std::uint32_t seed) {
  const float x = u * static_cast<float>(period), y = v * static_cast<float>(period);
  const int cx = static_cast<int>(std::floor(x)), cy = static_cast<int>(std::floor(y));
  float best = 4.0f;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const int gx = cx + dx, gy = cy + dy;
      const auto wx = static_cast<std::uint32_t>(((gx % period) + period) % period);
      const auto wy = static_cast<std::uint32_t>(((gy % period) + period) % period);
      const float px = static_cast<float>(gx) + hash01(wx, wy, seed);
      const float py = static_cast<float>(gy) + hash01(wx, wy, seed ^ 0x5bd1e995u);
      best = std::min(best, std::hypot(px - x, py - y));
    }
  return best;
}

std::uint8_t to_byte(float v) {
  return static_cast<std::uint8_t>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f);
}

}  // namespace

std::vector<float> make_skin_lut(int width, int height) {
  std::vector<float> lut(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
  constexpr int kSteps = 256;  // samples of the ring integral
  std::vector<std::array<double, 3>> profile(kSteps);
  for (int j = 0; j < height; ++j) {
    const double yc = (static_cast<double>(j) + 0.5) / height;
    const double curvature = kLutMaxCurvaturePerMm * yc * yc;  // 1/mm
    const double radius = 1.0 / std::max(curvature, 1e-4);     // mm
    // Profile along the ring: R(2 r sin(x/2)) for x in [-pi, pi].
    std::array<double, 3> norm{0.0, 0.0, 0.0};
    for (int s = 0; s < kSteps; ++s) {
      const double x = -kPi + 2.0 * kPi * (s + 0.5) / kSteps;
      const double d = 2.0 * radius * std::sin(0.5 * x);
      std::array<double, 3> r{0.0, 0.0, 0.0};
      for (const auto& g : kSkinProfile) {
        const double e = std::exp(-d * d / (2.0 * g.variance)) / (2.0 * kPi * g.variance);
        for (int c = 0; c < 3; ++c) r[c] += g.weight[c] * e;
      }
      profile[s] = r;
      for (int c = 0; c < 3; ++c) norm[c] += r[c];
    }
    for (int i = 0; i < width; ++i) {
      const double ndotl = -1.0 + 2.0 * (i + 0.5) / width;
      const double theta = std::acos(std::clamp(ndotl, -1.0, 1.0));
      std::array<double, 3> sum{0.0, 0.0, 0.0};
      for (int s = 0; s < kSteps; ++s) {
        const double x = -kPi + 2.0 * kPi * (s + 0.5) / kSteps;
        const double lit = std::max(std::cos(theta + x), 0.0);
        for (int c = 0; c < 3; ++c) sum[c] += lit * profile[s][c];
      }
      const std::size_t o = (static_cast<std::size_t>(j) * width + i) * 3;
      for (int c = 0; c < 3; ++c)
        lut[o + c] = static_cast<float>(norm[c] > 0.0 ? sum[c] / norm[c] : std::max(ndotl, 0.0));
    }
  }
  return lut;
}

std::vector<std::uint8_t> make_detail_texture(int size, std::uint32_t seed) {
  std::vector<std::uint8_t> pixels(static_cast<std::size_t>(size) * size * 4);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const float u = (static_cast<float>(x) + 0.5f) / static_cast<float>(size);
      const float v = (static_cast<float>(y) + 0.5f) / static_cast<float>(size);
      const float albedo = fbm(u, v, 4, 4, seed);
      // Pores: small round pits at Worley points, over a faint fine grain.
      const float pit = std::clamp(worley(u, v, 40, seed + 7u) / 0.35f, 0.0f, 1.0f);
      const float pores = 0.5f + 0.35f * (pit * pit * (3.0f - 2.0f * pit) - 0.5f) * 2.0f +
                          0.15f * (value_noise(u, v, 128, seed + 9u) - 0.5f);
      // Wrinkles: narrow creases along u, their line wobbling with low-frequency noise.
      const float warp = fbm(u, v, 4, 2, seed + 13u);
      const float phase = static_cast<float>(kPi) * (v * 10.0f + warp * 1.5f);
      const float crease = std::pow(1.0f - std::abs(std::sin(phase)), 5.0f) *
                           (0.6f + 0.4f * value_noise(u, v, 8, seed + 17u));
      // Veins: ridged noise (thin lines where the noise crosses 0.5).
      const float vn = fbm(u, v, 6, 3, seed + 21u);
      const float vein = std::pow(1.0f - std::min(std::abs(vn - 0.5f) * 8.0f, 1.0f), 3.0f);
      const std::size_t o = (static_cast<std::size_t>(y) * size + x) * 4;
      pixels[o + 0] = to_byte(albedo);
      pixels[o + 1] = to_byte(pores);
      pixels[o + 2] = to_byte(crease);
      pixels[o + 3] = to_byte(vein);
    }
  return pixels;
}

namespace {
// Seam copies share their original's position and normal: topology is walked on originals.
std::uint32_t original(const Character& c, std::uint32_t v) {
  const std::uint32_t first = c.seam_first();
  if (v >= first && v - first < c.seamSources.size()) return c.seamSources[v - first];
  return v;
}
}  // namespace

std::vector<float> vertex_curvature(const Character& character) {
  const std::size_t n = character.positions.size();
  std::vector<float> sum(n, 0.0f);
  std::vector<int> count(n, 0);
  const bool haveNormals = character.normals.size() == n;
  for (std::size_t t = 0; t + 2 < character.indices.size(); t += 3) {
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = original(character, character.indices[t + e]);
      const std::uint32_t b = original(character, character.indices[t + (e + 1) % 3]);
      if (a >= n || b >= n || !haveNormals) continue;
      const float len = glm::length(character.positions[a] - character.positions[b]);
      if (len <= 1e-7f) continue;
      const float k = glm::length(character.normals[a] - character.normals[b]) / len;
      sum[a] += k;
      sum[b] += k;
      ++count[a];
      ++count[b];
    }
  }
  for (std::size_t i = 0; i < n; ++i) sum[i] = count[i] ? sum[i] / static_cast<float>(count[i]) : 0.0f;
  for (std::size_t i = character.seam_first(); i < n; ++i) {
    const std::uint32_t src = original(character, static_cast<std::uint32_t>(i));
    if (src < n) sum[i] = sum[src];
  }
  return sum;
}

std::vector<glm::vec4> compute_skin_attributes(const Character& character) {
  const std::size_t n = character.positions.size();
  std::vector<glm::vec4> out(n, glm::vec4(0.0f, 0.0f, 1.0f, 0.0f));
  const std::size_t skinCount = std::min<std::size_t>(character.skinVertexCount, n);
  if (skinCount == 0) return out;

  // Face frame from the eyes: origin between them, unit = interocular distance.
  glm::vec3 eyeL = character.leftEye.centre, eyeR = character.rightEye.centre;
  float iod = glm::length(eyeL - eyeR);
  glm::vec3 mid = 0.5f * (eyeL + eyeR);
  if (iod < 1e-3f) {  // no fitted eyes: guess from the skin's bounding box
    glm::vec3 lo(1e9f), hi(-1e9f);
    for (std::size_t i = 0; i < skinCount; ++i) {
      lo = glm::min(lo, character.positions[i]);
      hi = glm::max(hi, character.positions[i]);
    }
    iod = 0.063f;
    mid = glm::vec3(0.5f * (lo.x + hi.x), lo.y + 0.62f * (hi.y - lo.y), hi.z - 0.03f);
  }
  auto blob = [](float x, float y, float cx, float cy, float rx, float ry) {
    const float dx = (x - cx) / rx, dy = (y - cy) / ry;
    return std::exp(-(dx * dx + dy * dy));
  };

  const std::vector<float> curvature = vertex_curvature(character);
  const bool haveNormals = character.normals.size() == n;
  for (std::size_t i = 0; i < skinCount; ++i) {
    const glm::vec3 p = (character.positions[i] - mid) / iod;
    const glm::vec3 nrm = haveNormals ? character.normals[i] : glm::vec3(0, 0, 1);
    const float facing = std::clamp(nrm.z * 1.5f + 0.3f, 0.0f, 1.0f);
    const float ax = std::abs(p.x);
    float perf = 0.0f;
    perf += 0.85f * blob(ax, p.y, 0.60f, -0.55f, 0.36f, 0.34f) * facing;  // cheeks
    perf += 0.75f * blob(p.x, p.y, 0.0f, -0.62f, 0.20f, 0.28f) * facing;  // nose
    perf += 1.00f * blob(p.x, p.y, 0.0f, -0.98f, 0.40f, 0.12f) * facing;  // lips
    perf += 0.35f * blob(p.x, p.y, 0.0f, 0.85f, 0.90f, 0.35f) * facing;   // forehead
    perf += 0.25f * blob(p.x, p.y, 0.0f, -1.65f, 0.35f, 0.25f) * facing;  // chin
    // Ears: at the sides of the head, around eye height.
    perf += 0.80f * blob(ax, p.y, 1.35f, -0.35f, 0.22f, 0.55f) *
            std::clamp(std::abs(nrm.x) * 1.5f - 0.2f, 0.0f, 1.0f);
    // Eyebrows: an arch above each eye, thinning toward the tail (ICT has no hair).
    const float along = std::clamp((ax - 0.12f) / 0.80f, 0.0f, 1.0f);
    const float browY = 0.36f + 0.12f * std::sin(along * 2.6f);
    const float browHalf = 0.085f * (1.0f - 0.55f * along);
    const float dy = (p.y - browY) / browHalf;
    const float brow = std::exp(-dy * dy * dy * dy) *
                       std::clamp((ax - 0.10f) / 0.08f, 0.0f, 1.0f) *
                       std::clamp((0.98f - ax) / 0.10f, 0.0f, 1.0f) * facing;
    const float kmm = curvature[i] / 1000.0f;
    const float lutY = std::sqrt(std::clamp(kmm / kLutMaxCurvaturePerMm, 0.0f, 1.0f));
    out[i] = glm::vec4(std::clamp(perf, 0.0f, 1.0f), lutY, 1.0f, std::clamp(brow, 0.0f, 1.0f));
  }

  // Cavity: how far the neighbours' mean lies in front of the vertex (concave folds).
  std::vector<glm::vec3> mean(n, glm::vec3(0.0f));
  std::vector<float> edge(n, 0.0f);
  std::vector<int> count(n, 0);
  for (std::size_t t = 0; t + 2 < character.indices.size(); t += 3)
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = original(character, character.indices[t + e]);
      const std::uint32_t b = original(character, character.indices[t + (e + 1) % 3]);
      if (a >= skinCount || b >= skinCount) continue;
      mean[a] += character.positions[b];
      mean[b] += character.positions[a];
      const float len = glm::length(character.positions[a] - character.positions[b]);
      edge[a] += len;
      edge[b] += len;
      ++count[a];
      ++count[b];
    }
  for (std::size_t i = 0; i < skinCount; ++i) {
    if (!count[i] || !haveNormals) continue;
    const float c = static_cast<float>(count[i]);
    const glm::vec3 d = mean[i] / c - character.positions[i];
    const float concave = glm::dot(d, character.normals[i]) / std::max(edge[i] / c, 1e-7f);
    out[i].z = std::clamp(1.0f - 2.5f * std::max(concave, 0.0f), 0.5f, 1.0f);
  }
  for (std::size_t i = character.seam_first(); i < n; ++i) {
    const std::uint32_t src = original(character, static_cast<std::uint32_t>(i));
    if (src < n) out[i] = out[src];
  }
  return out;
}

std::vector<float> compute_vermilion(const Character& character) {
  const std::size_t n = character.positions.size();
  std::vector<float> out(n, 0.0f);
  const std::size_t skinCount = std::min<std::size_t>(character.skinVertexCount, n);
  const glm::vec3 eyeL = character.leftEye.centre, eyeR = character.rightEye.centre;
  const float iod = glm::length(eyeL - eyeR);
  if (skinCount == 0 || iod < 1e-3f) return out;
  const glm::vec3 mid = 0.5f * (eyeL + eyeR);
  auto frame = [&](std::uint32_t v) { return (character.positions[v] - mid) / iod; };

  // Boundary edges of the skin: used by one skin triangle only (seam copies welded).
  std::unordered_map<std::uint64_t, int> edgeUse;
  for (std::size_t t = 0; t + 2 < character.indices.size(); t += 3) {
    std::uint32_t v[3];
    bool skin = true;
    for (int e = 0; e < 3; ++e) {
      v[e] = original(character, character.indices[t + static_cast<std::size_t>(e)]);
      skin = skin && v[e] < skinCount;
    }
    if (!skin) continue;
    for (int e = 0; e < 3; ++e) {
      const std::uint32_t a = std::min(v[e], v[(e + 1) % 3]), b = std::max(v[e], v[(e + 1) % 3]);
      ++edgeUse[(static_cast<std::uint64_t>(a) << 32) | b];
    }
  }
  // The mouth's opening: boundary vertices below the nose and above the chin, near the midline.
  std::vector<glm::vec2> lipLine;
  float halfWidth = 0.0f, lineY = 0.0f;
  for (const auto& [key, uses] : edgeUse) {
    if (uses != 1) continue;
    for (std::uint32_t v : {static_cast<std::uint32_t>(key >> 32),
                            static_cast<std::uint32_t>(key & 0xffffffffu)}) {
      const glm::vec3 p = frame(v);
      if (std::abs(p.x) > 0.75f || p.y < -1.4f || p.y > -0.7f) continue;
      lipLine.emplace_back(p.x, p.y);
      halfWidth = std::max(halfWidth, std::abs(p.x));
      lineY += p.y;
    }
  }
  if (lipLine.size() < 4 || halfWidth < 0.1f) return out;
  lineY /= static_cast<float>(lipLine.size());
  const bool haveNormals = character.normals.size() == n;
  for (std::size_t i = 0; i < skinCount; ++i) {
    const glm::vec3 p = frame(static_cast<std::uint32_t>(i));
    const float along = std::abs(p.x) / halfWidth;
    if (along > 1.15f || std::abs(p.y - lineY) > 0.4f) continue;
    if (haveNormals && character.normals[i].z < -0.3f) continue;  // the back of the head
    float d2 = 1e9f;
    for (const glm::vec2& q : lipLine) {
      const glm::vec2 d(p.x - q.x, p.y - q.y);
      d2 = std::min(d2, glm::dot(d, d));
    }
    const float d = std::sqrt(d2);
    const float height = (p.y > lineY ? 0.13f : 0.15f) * (1.0f - 0.6f * along * along);
    const float band = 1.0f - glm::smoothstep(height * 0.8f, height * 1.1f, d);
    const float corner = 1.0f - glm::smoothstep(0.92f, 1.08f, along);
    out[i] = std::clamp(band * corner, 0.0f, 1.0f);
  }
  for (std::size_t i = character.seam_first(); i < n; ++i) {
    const std::uint32_t src = original(character, static_cast<std::uint32_t>(i));
    if (src < n) out[i] = out[src];
  }
  return out;
}

}  // namespace vagus::gl
