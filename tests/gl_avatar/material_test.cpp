// An imported avatar's materials as the GL renderer draws them (face.frag's VAGUS_MATERIAL):
// small characters built here, a quad or a low pyramid each, with textures made here, seen
// straight on by a fixed camera.
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <set>

#include <gtest/gtest.h>

#include "gl/material_textures.h"
#include "gl/mesh_upload.h"
#include "vagus/character_io.h"
#include "vagus/renderer.h"

namespace vagus {
namespace {

constexpr int kSize = 64;  // frame edge, pixels

using Texel = std::array<std::uint8_t, 4>;

int add_texture(Character& c, int w, int h, const std::function<Texel(float u, float v)>& f) {
  Texture t;
  t.width = w;
  t.height = h;
  t.channels = 4;
  t.pixels.resize(static_cast<std::size_t>(w) * h * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Texel p = f((x + 0.5f) / w, (y + 0.5f) / h);
      for (int k = 0; k < 4; ++k) t.pixels[(static_cast<std::size_t>(y) * w + x) * 4 + k] = p[k];
    }
  c.textures.push_back(std::move(t));
  return static_cast<int>(c.textures.size()) - 1;
}

int add_material(Character& c, const Material& m) {
  c.materials.push_back(m);
  return static_cast<int>(c.materials.size()) - 1;
}

// A square facing +Z at depth z, `half` metres from its centre to each edge; UV (0, 0) at its
// top-left (glTF's image origin). apex > 0: a fifth vertex in the middle, that far toward the
// viewer (the front-most vertex an eyeball's iris centre is taken from).
void add_quad(Character& c, int material, float z, float half = 0.1f, float apex = 0.0f) {
  const auto first = static_cast<std::uint32_t>(c.positions.size());
  const glm::vec2 corners[4] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (const glm::vec2& k : corners) {
    c.positions.emplace_back(k.x * half, k.y * half, z);
    c.normals.emplace_back(0.0f, 0.0f, 1.0f);
    c.uvs.emplace_back(0.5f + 0.5f * k.x, 0.5f - 0.5f * k.y);
  }
  Submesh sm;
  sm.name = "part " + std::to_string(c.submeshes.size());
  sm.material = material;
  sm.firstIndex = static_cast<std::uint32_t>(c.indices.size());
  sm.firstVertex = first;
  if (apex > 0.0f) {
    c.positions.emplace_back(0.0f, 0.0f, z + apex);
    c.normals.emplace_back(0.0f, 0.0f, 1.0f);
    c.uvs.emplace_back(0.5f, 0.5f);
    for (std::uint32_t k = 0; k < 4; ++k)
      for (std::uint32_t v : {first + k, first + (k + 1) % 4, first + 4}) c.indices.push_back(v);
    sm.vertexCount = 5;
  } else {
    for (std::uint32_t v : {0u, 1u, 2u, 0u, 2u, 3u}) c.indices.push_back(first + v);
    sm.vertexCount = 4;
  }
  sm.indexCount = static_cast<std::uint32_t>(c.indices.size()) - sm.firstIndex;
  c.submeshes.push_back(sm);
}

struct Shot {
  std::unique_ptr<Renderer> renderer;
  Image frame;
};

RendererDesc desc_for_tests() {
  RendererDesc d;
  d.backend = Backend::Offscreen;
  d.width = kSize;
  d.height = kSize;
  d.samples = 1;
  d.warmUp = false;
  d.hair.style = HairStyle::None;
  return d;
}

std::unique_ptr<Renderer> make_renderer(const Character& c, const RendererDesc& d = desc_for_tests(),
                                        glm::vec3 eye = {0.0f, 0.0f, 0.6f}) {
  CreateResult made = create_renderer(d, std::make_shared<const Character>(c));
  EXPECT_TRUE(made.renderer) << made.error;
  if (!made.renderer) return nullptr;
  Camera cam;
  cam.eye = eye;
  cam.target = glm::vec3(0.0f);
  made.renderer->set_camera(cam);
  return std::move(made.renderer);
}

FaceState state_of(const Character& c) {
  FaceState s;
  s.character = c.name;
  return s;
}

Image draw(const Character& c, const RendererDesc& d = desc_for_tests(),
           glm::vec3 eye = {0.0f, 0.0f, 0.6f}) {
  auto r = make_renderer(c, d, eye);
  if (!r) return {};
  return r->draw(state_of(c));
}

struct Px {
  int r = 0, g = 0, b = 0;
};
Px at(const Image& f, int x, int y) {
  const std::uint8_t* p = f.rgba.data() + (static_cast<std::size_t>(y) * f.width + x) * 4;
  return {p[0], p[1], p[2]};
}
// Mean over a box of half-size 3 around (x, y).
Px mean_at(const Image& f, int x, int y) {
  int r = 0, g = 0, b = 0, n = 0;
  for (int dy = -3; dy <= 3; ++dy)
    for (int dx = -3; dx <= 3; ++dx) {
      const Px p = at(f, x + dx, y + dy);
      r += p.r;
      g += p.g;
      b += p.b;
      ++n;
    }
  return {r / n, g / n, b / n};
}
int diff(Px a, Px b) { return std::abs(a.r - b.r) + std::abs(a.g - b.g) + std::abs(a.b - b.b); }
double luma(Px p) { return 0.2126 * p.r + 0.7152 * p.g + 0.0722 * p.b; }

Material generic(glm::vec4 base = glm::vec4(1.0f)) {
  Material m;
  m.name = "generic";
  m.kind = MaterialKind::Generic;
  m.baseColour = base;
  m.roughness = 0.8f;
  return m;
}

// The quad's left and right quarters and the frame's background corner.
constexpr int kLeft = kSize / 2 - 12, kRight = kSize / 2 + 12, kMid = kSize / 2;

TEST(ImportedMaterial, BaseColourTextureShowsItsColour) {
  Character c;
  c.name = "quad";
  Material m = generic();
  m.baseColourMap.texture = add_texture(c, 8, 8, [](float, float) { return Texel{40, 200, 60, 255}; });
  add_quad(c, add_material(c, m), 0.0f);
  const Px p = mean_at(draw(c), kMid, kMid);
  EXPECT_GT(p.g, p.r + 60) << p.r << " " << p.g << " " << p.b;
  EXPECT_GT(p.g, p.b + 60);
  // Without the texture the white factor shows: no green cast.
  c.materials[0].baseColourMap = {};
  const Px plain = mean_at(draw(c), kMid, kMid);
  EXPECT_LT(std::abs(plain.g - plain.r), 40) << plain.r << " " << plain.g << " " << plain.b;
}

TEST(ImportedMaterial, SecondUvSetIsReadWhereTheSlotSaysSo) {
  // Left half red, right half green; TEXCOORD_0 lies in the red half, TEXCOORD_1 in the green.
  Character c;
  c.name = "quad";
  Material m = generic();
  m.baseColourMap.texture = add_texture(c, 8, 8, [](float u, float) {
    return u < 0.5f ? Texel{220, 30, 30, 255} : Texel{30, 220, 30, 255};
  });
  add_quad(c, add_material(c, m), 0.0f);
  for (auto& uv : c.uvs) uv.x = 0.1f + 0.3f * uv.x;
  c.uvs1 = c.uvs;
  for (auto& uv : c.uvs1) uv.x += 0.5f;
  const Px first = mean_at(draw(c), kMid, kMid);
  EXPECT_GT(first.r, first.g + 60) << first.r << " " << first.g;
  c.materials[0].baseColourMap.texCoord = 1;
  const Px second = mean_at(draw(c), kMid, kMid);
  EXPECT_GT(second.g, second.r + 60) << second.r << " " << second.g;
}

TEST(ImportedMaterial, MalformedTextureCountsAsAbsent) {
  // Fewer bytes than its size says, an edge past the limit, an index past the list: the
  // factor's colour is drawn, nothing is read out of bounds.
  Character c;
  c.name = "quad";
  Material m = generic({0.1f, 0.1f, 0.9f, 1.0f});
  m.baseColourMap.texture = add_texture(c, 8, 8, [](float, float) { return Texel{250, 250, 0, 255}; });
  c.textures[0].pixels.resize(10);
  m.normalMap.texture = 7;
  Texture huge;
  huge.width = gl::kMaxMaterialTextureEdge + 1;
  huge.height = 1;
  EXPECT_FALSE(gl::texture_valid(huge));
  EXPECT_FALSE(gl::texture_valid(c.textures[0]));
  add_quad(c, add_material(c, m), 0.0f);
  const Px p = mean_at(draw(c), kMid, kMid);
  EXPECT_GT(p.b, p.r + 40) << p.r << " " << p.g << " " << p.b;
}

TEST(ImportedMaterial, UvTransformShiftsTheTexture) {
  Character c;
  c.name = "quad";
  Material m = generic();
  m.baseColourMap.texture = add_texture(c, 16, 16, [](float u, float) {
    return u < 0.5f ? Texel{220, 30, 30, 255} : Texel{30, 30, 220, 255};
  });
  add_quad(c, add_material(c, m), 0.0f);
  const Image before = draw(c);
  EXPECT_GT(mean_at(before, kLeft, kMid).r, mean_at(before, kLeft, kMid).b + 60);
  EXPECT_GT(mean_at(before, kRight, kMid).b, mean_at(before, kRight, kMid).r + 60);
  c.materials[0].baseColourMap.offset = glm::vec2(0.5f, 0.0f);
  const Image after = draw(c);
  EXPECT_GT(mean_at(after, kLeft, kMid).b, mean_at(after, kLeft, kMid).r + 60);
  EXPECT_GT(mean_at(after, kRight, kMid).r, mean_at(after, kRight, kMid).b + 60);
}

TEST(ImportedMaterial, UvTransformIsTheExtensions) {
  // KHR_texture_transform's example: offset (0, 1), a quarter turn, half scale take the unit
  // square onto its lower-left quadrant (v runs down the image).
  TextureSlot s;
  s.offset = {0.0f, 1.0f};
  s.rotation = 1.57079632679f;
  s.scale = {0.5f, 0.5f};
  const glm::mat3 m = gl::uv_transform(s);
  auto map = [&](glm::vec2 uv) { return glm::vec2(m * glm::vec3(uv, 1.0f)); };
  for (glm::vec2 uv : {glm::vec2(0, 0), glm::vec2(1, 0), glm::vec2(0, 1), glm::vec2(1, 1)}) {
    const glm::vec2 q = map(uv);
    EXPECT_GT(q.x, -1e-5f);
    EXPECT_LT(q.x, 0.5f + 1e-5f);
    EXPECT_GT(q.y, 0.5f - 1e-5f);
    EXPECT_LT(q.y, 1.0f + 1e-5f);
  }
  EXPECT_NEAR(map({1, 0}).x, 0.0f, 1e-5f);
  EXPECT_NEAR(map({1, 0}).y, 0.5f, 1e-5f);
}

TEST(ImportedMaterial, MaskDiscardsBelowTheCutoff) {
  Character c;
  c.name = "quad";
  Material m = generic();
  m.alphaMode = AlphaMode::Mask;
  m.alphaCutoff = 0.5f;
  m.baseColourMap.texture = add_texture(c, 16, 16, [](float u, float) {
    return Texel{230, 230, 230, static_cast<std::uint8_t>(u < 0.5f ? 40 : 255)};
  });
  add_quad(c, add_material(c, m), 0.0f);
  const Image masked = draw(c);
  const Px background = at(masked, 1, 1);
  EXPECT_LT(diff(mean_at(masked, kLeft, kMid), background), 4);
  EXPECT_GT(diff(mean_at(masked, kRight, kMid), background), 60);
  c.materials[0].alphaMode = AlphaMode::Opaque;
  const Image opaque = draw(c);
  EXPECT_GT(diff(mean_at(opaque, kLeft, kMid), background), 60);
}

TEST(ImportedMaterial, BlendMixesBackToFront) {
  // Two half-transparent quads, the front (blue) one listed first: drawn back to front the
  // nearer colour dominates; drawn in list order the farther would.
  Character c;
  c.name = "quads";
  Material blue = generic({0.0f, 0.0f, 1.0f, 0.5f});
  blue.alphaMode = AlphaMode::Blend;
  blue.roughness = 1.0f;
  Material red = generic({1.0f, 0.0f, 0.0f, 0.5f});
  red.alphaMode = AlphaMode::Blend;
  red.roughness = 1.0f;
  add_quad(c, add_material(c, blue), 0.02f);
  add_quad(c, add_material(c, red), -0.02f);
  const Px both = mean_at(draw(c), kMid, kMid);
  EXPECT_GT(both.b, both.r + 15) << both.r << " " << both.g << " " << both.b;
  // The red one shows through the blue: without it (alpha 0) there is less red.
  c.materials[1].baseColour.a = 0.0f;
  const Px front = mean_at(draw(c), kMid, kMid);
  EXPECT_GT(both.r, front.r + 15) << both.r << " " << front.r;
  // And the blue one is see-through: opaque, it hides the background (less of its grey).
  c.materials[0].alphaMode = AlphaMode::Opaque;
  const Px solid = mean_at(draw(c), kMid, kMid);
  EXPECT_GT(solid.b, front.b + 15) << solid.b << " " << front.b;
}

TEST(ImportedMaterial, DoubleSidedIsSeenFromBehind) {
  Character c;
  c.name = "quad";
  Material m = generic({0.9f, 0.9f, 0.9f, 1.0f});
  add_quad(c, add_material(c, m), 0.0f);
  const glm::vec3 behind{0.0f, 0.0f, -0.6f};
  const Image culled = draw(c, desc_for_tests(), behind);
  const Px background = at(culled, 1, 1);
  EXPECT_LT(diff(mean_at(culled, kMid, kMid), background), 4);
  c.materials[0].doubleSided = true;
  const Image seen = draw(c, desc_for_tests(), behind);
  EXPECT_GT(diff(mean_at(seen, kMid, kMid), background), 30);
}

TEST(ImportedMaterial, EmissiveBrightensInTheDark) {
  Character c;
  c.name = "quad";
  Material m = generic({0.5f, 0.5f, 0.5f, 1.0f});
  m.emissive = glm::vec3(1.0f, 0.8f, 0.6f);
  // Glowing on the right half only.
  m.emissiveMap.texture = add_texture(c, 16, 16, [](float u, float) {
    return u < 0.5f ? Texel{0, 0, 0, 255} : Texel{255, 255, 255, 255};
  });
  add_quad(c, add_material(c, m), 0.0f);
  RendererDesc d = desc_for_tests();
  d.light.keyIntensity = d.light.fillIntensity = d.light.rimIntensity = 1e-4f;
  d.light.environment = 1e-4f;
  const Image dark = draw(c, d);
  EXPECT_LT(luma(mean_at(dark, kLeft, kMid)), 20.0);
  EXPECT_GT(luma(mean_at(dark, kRight, kMid)), luma(mean_at(dark, kLeft, kMid)) + 80.0);
}

TEST(ImportedMaterial, HairCardTakesItsTextureColour) {
  Character c;
  c.name = "hair card";
  Material m;
  m.name = "hair";
  m.kind = MaterialKind::Hair;
  m.baseColour = glm::vec4(1.0f);
  m.alphaMode = AlphaMode::Mask;
  m.doubleSided = true;
  m.baseColourMap.texture = add_texture(c, 16, 16, [](float, float) {
    return Texel{120, 70, 30, 255};
  });
  add_quad(c, add_material(c, m), 0.0f);
  EXPECT_TRUE(gl::has_own_hair(c));
  const Px p = mean_at(draw(c), kMid, kMid);
  EXPECT_GT(p.r, p.g + 10) << p.r << " " << p.g << " " << p.b;
  EXPECT_GT(p.g, p.b + 5);
  EXPECT_LT(p.b, 150);  // not a white slab
}

TEST(ImportedMaterial, NormalMapTiltsTowardTheKeyLight) {
  // The key light comes from the character's right (-X, +Y, +Z). A normal map tilting the
  // normal toward -X (against +u) catches more of it than one tilting it toward +X.
  auto lit = [](std::uint8_t x) {
    Character c;
    c.name = "quad";
    Material m = generic({0.7f, 0.7f, 0.7f, 1.0f});
    m.normalMap.texture = add_texture(c, 8, 8, [x](float, float) {
      return Texel{x, 128, 217, 255};
    });
    add_quad(c, add_material(c, m), 0.0f);
    return luma(mean_at(draw(c), kMid, kMid));
  };
  const double towardKey = lit(38), away = lit(217);
  EXPECT_GT(towardKey, away + 10.0) << towardKey << " " << away;
}

TEST(ImportedMaterial, OcclusionDarkensTheAmbient) {
  Character c;
  c.name = "quad";
  Material m = generic({0.8f, 0.8f, 0.8f, 1.0f});
  m.occlusionMap.texture = add_texture(c, 16, 16, [](float u, float) {
    return u < 0.5f ? Texel{0, 0, 0, 255} : Texel{255, 255, 255, 255};
  });
  add_quad(c, add_material(c, m), 0.0f);
  RendererDesc d = desc_for_tests();  // the sky and the ground only
  d.light.keyIntensity = d.light.fillIntensity = d.light.rimIntensity = 1e-4f;
  d.light.environment = 1.0f;
  const Image f = draw(c, d);
  EXPECT_LT(luma(mean_at(f, kLeft, kMid)), luma(mean_at(f, kRight, kMid)) - 30.0);
}

TEST(ImportedMaterial, MetallicFromItsMapLosesTheDiffuse) {
  Character c;
  c.name = "quad";
  Material m = generic({0.8f, 0.3f, 0.2f, 1.0f});
  m.metallic = 1.0f;
  m.roughness = 1.0f;
  // Blue: metallic (left half metal), green: roughness (0.8 everywhere).
  m.metallicRoughnessMap.texture = add_texture(c, 16, 16, [](float u, float) {
    return Texel{0, 204, static_cast<std::uint8_t>(u < 0.5f ? 255 : 0), 255};
  });
  add_quad(c, add_material(c, m), 0.0f);
  const Image f = draw(c);
  EXPECT_LT(luma(mean_at(f, kLeft, kMid)), luma(mean_at(f, kRight, kMid)) - 20.0);
}

TEST(ImportedMaterial, OwnHairTurnsTheShellsOff) {
  // The default head with one triangle of its skin given a Hair material: the character
  // brings its own hair, so the shells (and their brows) stay off unless asked for.
  std::string log;
  Character c = load_default_character(&log);
  ASSERT_FALSE(c.submeshes.empty());
  Material hair;
  hair.name = "hair";
  hair.kind = MaterialKind::Hair;
  const int material = add_material(c, hair);
  Submesh sm = c.submeshes.front();
  sm.name = "hair";
  sm.material = material;
  sm.indexCount = 3;
  c.submeshes.push_back(sm);
  ASSERT_TRUE(gl::has_own_hair(c));
  auto hair_pixels = [&](bool over) {
    RendererDesc d;
    d.backend = Backend::Offscreen;
    d.width = 96;
    d.height = 96;
    d.samples = 1;
    d.warmUp = false;
    d.debugView = DebugView::MaterialId;
    d.hair.overOwnHair = over;
    CreateResult made = create_renderer(d, std::make_shared<const Character>(c));
    EXPECT_TRUE(made.renderer) << made.error;
    if (!made.renderer) return std::size_t{0};
    const Image ids = made.renderer->draw(state_of(c));
    std::size_t n = 0;
    for (std::size_t i = 0; i + 3 < ids.rgba.size(); i += 4)
      n += std::abs(ids.rgba[i] - kHairIdColour[0]) < 3 &&
           std::abs(ids.rgba[i + 1] - kHairIdColour[1]) < 3 &&
           std::abs(ids.rgba[i + 2] - kHairIdColour[2]) < 3;
    return n;
  };
  const std::size_t own = hair_pixels(false), shells = hair_pixels(true);
  EXPECT_GT(shells, 200u);
  EXPECT_LT(own * 5, shells) << own << " " << shells;
}

TEST(ImportedMaterial, MaskedHairCastsOnlyWhatItDraws) {
  // A hair card 4 cm before a wall, the key light from the upper left (the character's
  // right): the card's shadow falls below it and to the right. Its left half masked away
  // casts nothing there.
  auto spot = [](std::uint8_t leftAlpha) {
    Character c;
    c.name = "card and wall";
    add_quad(c, add_material(c, generic({0.8f, 0.8f, 0.8f, 1.0f})), 0.0f, 0.1f);
    Material m;
    m.name = "hair";
    m.kind = MaterialKind::Hair;
    m.alphaMode = AlphaMode::Mask;
    m.baseColourMap.texture = add_texture(c, 16, 16, [leftAlpha](float u, float) {
      return Texel{90, 60, 30, u < 0.5f ? leftAlpha : std::uint8_t{255}};
    });
    add_quad(c, add_material(c, m), 0.04f, 0.04f);
    RendererDesc d = desc_for_tests();
    d.light.fillIntensity = d.light.rimIntensity = 0.1f;
    d.light.environment = 0.1f;
    const Image f = draw(c, d);
    // The wall just below the card's left half, in that half's shadow only.
    return luma(at(f, 34, 42)) + luma(at(f, 36, 42)) + luma(at(f, 34, 43)) + luma(at(f, 36, 43));
  };
  const double shadowed = spot(255), open = spot(0);
  EXPECT_GT(open, shadowed + 200.0) << open << " " << shadowed;
}

Character textured_skin(float faceWeight) {
  Character c;
  c.name = "skin";
  Material m;
  m.name = "skin";
  m.kind = MaterialKind::Skin;
  m.baseColour = glm::vec4(1.0f);
  m.baseColourMap.texture = add_texture(c, 8, 8, [](float, float) {
    return Texel{200, 150, 130, 255};
  });
  add_quad(c, add_material(c, m), 0.0f);
  c.skinVertexCount = static_cast<std::uint32_t>(c.positions.size());
  if (faceWeight >= 0.0f) c.anatomy.faceWeight.assign(c.positions.size(), faceWeight);
  return c;
}

double redness(const Character& c, float skinTone) {
  auto r = make_renderer(c);
  if (!r) return 0.0;
  FaceState s = state_of(c);
  s.effectors.skinTone = skinTone;
  const Px p = mean_at(r->draw(s), kMid, kMid);
  return static_cast<double>(p.r) / std::max(1, p.g);
}

TEST(ImportedMaterial, TexturedSkinFlushes) {
  // No face region found (empty faceWeight): the whole Skin part takes the physiology.
  const Character whole = textured_skin(-1.0f);
  const double flushed = redness(whole, 1.0f), pale = redness(whole, 0.0f);
  EXPECT_GT(flushed, pale + 0.04) << flushed << " " << pale;
  // Outside the face region (faceWeight 0) the texture stays as it is.
  const Character outside = textured_skin(0.0f);
  EXPECT_NEAR(redness(outside, 1.0f), redness(outside, 0.0f), 0.02);
}

TEST(ImportedMaterial, SweatShinesOnTexturedSkin) {
  // The key light from the camera: its highlight lies in the quad's middle, sharper and
  // brighter where the skin is wet; outside the face region (faceWeight 0) nothing changes.
  auto highlight = [](const Character& c, bool sweat) {
    RendererDesc d = desc_for_tests();
    d.light.keyDirection = glm::vec3(0.0f, 0.0f, 1.0f);
    auto r = make_renderer(c, d);
    if (!r) return 0.0;
    FaceState s = state_of(c);
    if (sweat) {
      s.sweatTear.width = s.sweatTear.height = 8;
      s.sweatTear.rg.assign(8 * 8 * 2, 0);
      for (std::size_t i = 1; i < s.sweatTear.rg.size(); i += 2) s.sweatTear.rg[i] = 255;
      s.sweatTear.revision = 1;
    }
    return luma(mean_at(r->draw(s), kMid, kMid));
  };
  const Character face = textured_skin(-1.0f);
  const double wet = highlight(face, true), dry = highlight(face, false);
  EXPECT_GT(wet, dry + 10.0) << wet << " " << dry;
  const Character outside = textured_skin(0.0f);
  EXPECT_NEAR(highlight(outside, true), highlight(outside, false), 1.0);
}

TEST(ImportedMaterial, TensionWrinklesOnTexturedSkin) {
  // AU4 (browDown_L here) squeezes the skin to half its width: the TensionMap's compression
  // draws creases across it; outside the face region it stays smooth. Counted: the pixels of
  // the squeezed skin darker than the smooth skin's by 4 or more.
  auto creased = [](float faceWeight) {
    Character c = textured_skin(faceWeight);
    MorphTarget squeeze;
    squeeze.name = "browDown_L";
    for (std::uint32_t v = 0; v < 4; ++v) {
      squeeze.vertices.push_back(v);
      squeeze.deltas.emplace_back(-0.5f * c.positions[v].x, 0.0f, 0.0f);
    }
    c.expressions.push_back(squeeze);
    RendererDesc d = desc_for_tests();
    d.light.keyIntensity = 1.0f;  // below the tone curve's shoulder
    auto r = make_renderer(c, d);
    if (!r) return std::size_t{0};
    FaceState s = state_of(c);
    const Image smooth = r->draw(s);
    s.actionUnits.set(4, Side::Left, 1.0f);
    const Image squeezed = r->draw(s);
    std::size_t n = 0;
    for (int y = 20; y < 44; ++y)
      for (int x = 22; x < 42; ++x) n += luma(at(squeezed, x, y)) < luma(at(smooth, x, y)) - 4.0;
    return n;
  };
  const std::size_t face = creased(-1.0f), outside = creased(0.0f);
  EXPECT_GT(face, 60u) << face;  // of 480
  EXPECT_EQ(outside, 0u);
}

// An eye texture: white sclera, a brown iris of radius 0.3 in UV and the texture's own pupil
// (0.42 of the iris) about the UV square's centre.
Character eyeball() {
  Character c;
  c.name = "eyeball";
  Material m;
  m.name = "eye";
  m.kind = MaterialKind::Eyeball;
  m.baseColour = glm::vec4(1.0f);
  m.baseColourMap.texture = add_texture(c, 128, 128, [](float u, float v) {
    const float r = std::hypot(u - 0.5f, v - 0.5f);
    if (r < 0.3f * 0.42f) return Texel{5, 5, 5, 255};
    if (r < 0.3f) return Texel{120, 80, 40, 255};
    return Texel{235, 235, 230, 255};
  });
  add_quad(c, add_material(c, m), 0.0f, 0.1f, 0.01f);
  return c;
}

TEST(ImportedMaterial, EyeballIrisMeasuredOnItsTexture) {
  const Character c = eyeball();
  const float radius = gl::measure_iris_uv_radius(c.textures[0], c.materials[0].baseColourMap,
                                                  glm::vec2(0.5f));
  EXPECT_NEAR(radius, 0.3f, 0.015f);
  // A flat texture gives no edge: the fallback.
  Texture flat;
  flat.width = flat.height = 4;
  flat.pixels.assign(64, 128);
  EXPECT_EQ(gl::measure_iris_uv_radius(flat, {}, glm::vec2(0.5f)), gl::kIrisUvRadiusFallback);
}

std::size_t dark_pixels(const Image& f) {
  std::size_t n = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) n += luma(at(f, x, y)) < 25.0;
  return n;
}

TEST(ImportedMaterial, EyeballPupilGrows) {
  const Character c = eyeball();
  auto r = make_renderer(c);
  ASSERT_TRUE(r);
  FaceState s = state_of(c);
  s.effectors.pupil = 0.0f;
  const std::size_t small = dark_pixels(r->draw(s));
  s.effectors.pupil = 1.0f;
  const std::size_t large = dark_pixels(r->draw(s));
  EXPECT_GT(large, small * 3) << small << " " << large;
  EXPECT_GT(small, 0u);
}

TEST(ImportedMaterial, ScleraRednessTintsTheSclera) {
  const Character c = eyeball();
  RendererDesc d = desc_for_tests();
  d.light.keyIntensity = 0.5f;  // a white sclera under the default key saturates
  auto r = make_renderer(c, d);
  ASSERT_TRUE(r);
  FaceState s = state_of(c);
  s.effectors.scleraRedness = 0.0f;
  const Px calm = mean_at(r->draw(s), 14, 14);
  s.effectors.scleraRedness = 1.0f;
  const Px red = mean_at(r->draw(s), 14, 14);
  EXPECT_GT(red.r - red.g, calm.r - calm.g + 15) << calm.r << " " << calm.g << " / " << red.r
                                                  << " " << red.g;
}

TEST(ImportedMaterial, MaterialIdColours) {
  const auto hair = material_id_colour(MaterialKind::Hair);
  EXPECT_EQ(hair, kHairIdColour);
  std::set<std::array<std::uint8_t, 3>> all;
  for (int k = 0; k <= static_cast<int>(MaterialKind::Eyeball); ++k)
    all.insert(material_id_colour(static_cast<MaterialKind>(k)));
  EXPECT_EQ(all.size(), static_cast<std::size_t>(MaterialKind::Eyeball) + 1);

  Character c;
  c.name = "ids";
  Material h;
  h.kind = MaterialKind::Hair;
  h.alphaMode = AlphaMode::Blend;
  Material e;
  e.kind = MaterialKind::Eyeball;
  add_quad(c, add_material(c, h), 0.0f, 0.05f);
  for (glm::vec3& p : c.positions) p.x -= 0.06f;
  add_quad(c, add_material(c, e), 0.0f, 0.05f);
  for (std::size_t i = 4; i < c.positions.size(); ++i) c.positions[i].x += 0.06f;
  RendererDesc d = desc_for_tests();
  d.debugView = DebugView::MaterialId;
  const Image ids = draw(c, d);
  auto is = [&](int x, std::array<std::uint8_t, 3> want) {
    const Px p = at(ids, x, kMid);
    return std::abs(p.r - want[0]) < 3 && std::abs(p.g - want[1]) < 3 &&
           std::abs(p.b - want[2]) < 3;
  };
  EXPECT_TRUE(is(kSize / 2 - 14, kHairIdColour));
  EXPECT_TRUE(is(kSize / 2 + 14, material_id_colour(MaterialKind::Eyeball)));
}

}  // namespace
}  // namespace vagus
