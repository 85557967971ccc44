#include "gl/material_textures.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <glm/gtc/type_ptr.hpp>

namespace vagus::gl {
namespace {

constexpr const char* kUvTransformNames[kMaterialMapCount] = {
    "uUvTransform[0]", "uUvTransform[1]", "uUvTransform[2]", "uUvTransform[3]",
    "uUvTransform[4]"};
constexpr const char* kMapSamplers[kMaterialMapCount] = {
    "uBaseColourMap", "uNormalMap", "uOcclusionMap", "uEmissiveMap", "uMetalRoughMap"};

// The slots in face.frag's order, and whether each is a colour (sRGB) map.
const TextureSlot* slot_of(const Material& m, int k) {
  switch (k) {
    case 0: return &m.baseColourMap;
    case 1: return &m.normalMap;
    case 2: return &m.occlusionMap;
    case 3: return &m.emissiveMap;
    default: return &m.metallicRoughnessMap;
  }
}
bool is_colour_map(int k) { return k == 0 || k == 3; }

template <class V>
bool finite(const V& v) {
  for (int i = 0; i < V::length(); ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

// RGBA8 from 1..4 channels: grey, grey + alpha, RGB, RGBA.
std::vector<std::uint8_t> to_rgba(const Texture& t) {
  const std::size_t n = static_cast<std::size_t>(t.width) * static_cast<std::size_t>(t.height);
  const auto ch = static_cast<std::size_t>(t.channels);
  std::vector<std::uint8_t> out(n * 4);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* s = t.pixels.data() + i * ch;
    std::uint8_t* d = out.data() + i * 4;
    d[0] = s[0];
    d[1] = ch >= 3 ? s[1] : s[0];
    d[2] = ch >= 3 ? s[2] : s[0];
    d[3] = ch == 4 ? s[3] : ch == 2 ? s[1] : 255;
  }
  return out;
}

float srgb_to_linear(std::uint8_t v) {
  const float c = static_cast<float>(v) / 255.0f;
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

}  // namespace

glm::mat3 uv_transform(const TextureSlot& slot) {
  const float r = std::isfinite(slot.rotation) ? slot.rotation : 0.0f;
  const float c = std::cos(r), s = std::sin(r);
  const glm::vec2 sc = finite(slot.scale) ? slot.scale : glm::vec2(1.0f);
  const glm::vec2 off = finite(slot.offset) ? slot.offset : glm::vec2(0.0f);
  // Columns: the images of u, of v and the translation.
  return glm::mat3(glm::vec3(c * sc.x, -s * sc.x, 0.0f), glm::vec3(s * sc.y, c * sc.y, 0.0f),
                   glm::vec3(off, 1.0f));
}

bool texture_valid(const Texture& t) {
  if (t.width < 1 || t.height < 1 || t.width > kMaxMaterialTextureEdge ||
      t.height > kMaxMaterialTextureEdge || t.channels < 1 || t.channels > 4)
    return false;
  return t.pixels.size() == static_cast<std::size_t>(t.width) *
                                static_cast<std::size_t>(t.height) *
                                static_cast<std::size_t>(t.channels);
}

float measure_iris_uv_radius(const Texture& t, const TextureSlot& slot, glm::vec2 centre) {
  if (!texture_valid(t) || !finite(centre)) return kIrisUvRadiusFallback;
  const glm::mat3 m = uv_transform(slot);
  const auto ch = static_cast<std::size_t>(t.channels);
  auto luminance = [&](glm::vec2 uv) {
    const glm::vec2 q = glm::vec2(m * glm::vec3(uv, 1.0f));
    const float fu = q.x - std::floor(q.x), fv = q.y - std::floor(q.y);  // REPEAT
    const int x = std::min(static_cast<int>(fu * static_cast<float>(t.width)), t.width - 1);
    const int y = std::min(static_cast<int>(fv * static_cast<float>(t.height)), t.height - 1);
    const std::uint8_t* p =
        t.pixels.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(t.width) +
                           static_cast<std::size_t>(x)) * ch;
    if (ch < 3) return srgb_to_linear(p[0]);
    return 0.2126f * srgb_to_linear(p[0]) + 0.7152f * srgb_to_linear(p[1]) +
           0.0722f * srgb_to_linear(p[2]);
  };
  std::vector<float> rings(kIrisRings);
  for (int k = 0; k < kIrisRings; ++k) {
    const float r = kIrisRingStep * static_cast<float>(k + 1);
    float sum = 0.0f;
    for (int j = 0; j < kIrisRingSamples; ++j) {
      const float a = 6.2831853f * static_cast<float>(j) / kIrisRingSamples;
      sum += luminance(centre + r * glm::vec2(std::cos(a), std::sin(a)));
    }
    rings[static_cast<std::size_t>(k)] = sum / kIrisRingSamples;
  }
  const auto darkest = std::min_element(rings.begin(), rings.end());
  const float brightest = *std::max_element(rings.begin(), rings.end());
  if (brightest - *darkest < kIrisMinContrast) return kIrisUvRadiusFallback;
  const float half = 0.5f * (*darkest + brightest);
  for (auto it = darkest; it != rings.end(); ++it)
    if (*it >= half)
      return kIrisRingStep * static_cast<float>(it - rings.begin() + 1);
  return kIrisUvRadiusFallback;
}

void MaterialTextures::create(const Character& c) {
  srgb_.clear();
  linear_.clear();
  srgb_.resize(c.textures.size());
  linear_.resize(c.textures.size());
  auto upload = [&](const TextureSlot& slot, bool srgb) {
    if (slot.texture < 0 || static_cast<std::size_t>(slot.texture) >= c.textures.size()) return;
    const auto i = static_cast<std::size_t>(slot.texture);
    GlTexture& tex = srgb ? srgb_[i] : linear_[i];
    if (tex.id() != 0 || !texture_valid(c.textures[i])) return;
    const Texture& t = c.textures[i];
    const std::vector<std::uint8_t> rgba = to_rgba(t);
    tex = GlTexture::create();
    glBindTexture(GL_TEXTURE_2D, tex.id());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    // Row 0 first, as glTF's UV (0, 0) is the image's top-left: the UVs read it unflipped.
    glTexImage2D(GL_TEXTURE_2D, 0, srgb ? GL_SRGB8_ALPHA8 : GL_RGBA8, t.width, t.height, 0,
                 GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    glGenerateMipmap(GL_TEXTURE_2D);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_REPEAT);
  };
  for (const Material& m : c.materials)
    for (int k = 0; k < kMaterialMapCount; ++k) upload(*slot_of(m, k), is_colour_map(k));
  const std::uint8_t white[4] = {255, 255, 255, 255};
  white_ = GlTexture::create();
  glBindTexture(GL_TEXTURE_2D, white_.id());
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, 1, 1, 0, GL_RGBA, GL_UNSIGNED_BYTE, white);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glBindTexture(GL_TEXTURE_2D, 0);
}

GLuint MaterialTextures::texture(const TextureSlot& slot, bool srgb) const {
  if (slot.texture < 0 || static_cast<std::size_t>(slot.texture) >= srgb_.size()) return 0;
  const auto i = static_cast<std::size_t>(slot.texture);
  return (srgb ? srgb_[i] : linear_[i]).id();
}

void MaterialTextures::set_units(Program& p) {
  for (int k = 0; k < kMaterialMapCount; ++k)
    glUniform1i(p.uniform(kMapSamplers[k]), kMaterialFirstUnit + k);
}

void MaterialTextures::bind(Program& p, const Material& m, const Part& part) const {
  int mask = 0, uv1 = 0;
  for (int k = 0; k < kMaterialMapCount; ++k) {
    const TextureSlot& slot = *slot_of(m, k);
    const GLuint id = texture(slot, is_colour_map(k));
    glActiveTexture(GL_TEXTURE0 + static_cast<GLenum>(kMaterialFirstUnit + k));
    glBindTexture(GL_TEXTURE_2D, id != 0 ? id : white_.id());
    if (id != 0) mask |= 1 << k;
    if (slot.texCoord == 1) uv1 |= 1 << k;
    const glm::mat3 uv = uv_transform(slot);
    glUniformMatrix3fv(p.uniform(kUvTransformNames[k]), 1, GL_FALSE, glm::value_ptr(uv));
  }
  glActiveTexture(GL_TEXTURE0);
  auto or_value = [](float v, float d) { return std::isfinite(v) ? v : d; };
  glm::vec4 base = finite(m.baseColour) ? m.baseColour : glm::vec4(0.8f);
  glUniform1i(p.uniform("uMapMask"), mask);
  glUniform1i(p.uniform("uTexCoordMask"), uv1);
  glUniform4fv(p.uniform("uBaseColour"), 1, glm::value_ptr(glm::clamp(base, 0.0f, 1.0f)));
  glUniform1f(p.uniform("uRoughness"), std::clamp(or_value(m.roughness, 0.5f), 0.0f, 1.0f));
  glUniform1f(p.uniform("uMetallic"), std::clamp(or_value(m.metallic, 0.0f), 0.0f, 1.0f));
  const glm::vec3 emissive =
      finite(m.emissive) ? glm::max(m.emissive, 0.0f) : glm::vec3(0.0f);
  glUniform3fv(p.uniform("uEmissive"), 1, glm::value_ptr(emissive));
  glUniform1i(p.uniform("uAlphaMode"), static_cast<int>(m.alphaMode));
  glUniform1f(p.uniform("uAlphaCutoff"), or_value(m.alphaCutoff, 0.5f));
  glUniform1f(p.uniform("uNormalScale"), or_value(m.normalScale, 1.0f));
  glUniform1f(p.uniform("uOcclusionStrength"), or_value(m.occlusionStrength, 1.0f));
  glUniform2fv(p.uniform("uIrisUv"), 1, glm::value_ptr(part.irisUv));
  glUniform1f(p.uniform("uIrisUvRadius"), part.irisUvRadius);
}

void MaterialTextures::bind_alpha_test(Program& p, const Material& m) const {
  const GLuint id = texture(m.baseColourMap, true);
  glActiveTexture(GL_TEXTURE0 + static_cast<GLenum>(kMaterialFirstUnit));
  glBindTexture(GL_TEXTURE_2D, id != 0 ? id : white_.id());
  glActiveTexture(GL_TEXTURE0);
  glUniform1i(p.uniform("uBaseColourMap"), kMaterialFirstUnit);
  const glm::mat3 uv = uv_transform(m.baseColourMap);
  glUniformMatrix3fv(p.uniform("uUvTransform"), 1, GL_FALSE, glm::value_ptr(uv));
  glUniform1i(p.uniform("uBaseUv1"), m.baseColourMap.texCoord == 1 ? 1 : 0);
  glUniform4fv(p.uniform("uBaseColour"), 1, glm::value_ptr(m.baseColour));
  glUniform1f(p.uniform("uAlphaCutoff"), std::isfinite(m.alphaCutoff) ? m.alphaCutoff : 0.5f);
}

}  // namespace vagus::gl
