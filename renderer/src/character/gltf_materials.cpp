#include "character/gltf_detail.h"

#include <array>
#include <cctype>
#include <utility>

#include "vagus/character_io.h"

namespace vagus::gltf_detail {
namespace {

constexpr std::array<std::pair<MaterialKind, const char*>, 13> kKindNames{{
    {MaterialKind::Skin, "Skin"},
    {MaterialKind::MouthSocket, "MouthSocket"},
    {MaterialKind::GumsTongue, "GumsTongue"},
    {MaterialKind::Teeth, "Teeth"},
    {MaterialKind::Sclera, "Sclera"},
    {MaterialKind::Iris, "Iris"},
    {MaterialKind::LacrimalFluid, "LacrimalFluid"},
    {MaterialKind::EyeBlend, "EyeBlend"},
    {MaterialKind::EyeOcclusion, "EyeOcclusion"},
    {MaterialKind::Eyelashes, "Eyelashes"},
    {MaterialKind::Generic, "Generic"},
    {MaterialKind::Hair, "Hair"},
    {MaterialKind::Eyeball, "Eyeball"},
}};

// A foreign material's kind from its name.
MaterialKind guess_kind(const std::string& materialName) {
  const std::string n = lower(materialName);
  auto has = [&](const char* w) { return n.find(w) != std::string::npos; };
  if (has("sclera") || has("eyeball") || has("eye_white")) return MaterialKind::Sclera;
  if (has("iris") || has("pupil") || has("cornea")) return MaterialKind::Iris;
  if (has("lacrimal") || has("tear")) return MaterialKind::LacrimalFluid;
  if (has("occlusion")) return MaterialKind::EyeOcclusion;
  if (has("eyeblend") || has("eye_blend")) return MaterialKind::EyeBlend;
  if (has("lash")) return MaterialKind::Eyelashes;
  if (has("teeth") || has("tooth")) return MaterialKind::Teeth;
  if (has("gum") || has("tongue")) return MaterialKind::GumsTongue;
  if (has("mouth")) return MaterialKind::MouthSocket;
  if (has("skin") || has("face") || has("head") || has("body")) return MaterialKind::Skin;
  return MaterialKind::Generic;
}

MaterialKind kind_from(const tinygltf::Material& m) {
  if (m.extras.IsObject() && m.extras.Has("vagusKind") && m.extras.Get("vagusKind").IsString()) {
    const std::string k = m.extras.Get("vagusKind").Get<std::string>();
    for (const auto& [kind, name] : kKindNames)
      if (k == name) return kind;
  }
  return guess_kind(m.name);
}

}  // namespace

const char* kind_name(MaterialKind k) {
  for (const auto& [kind, name] : kKindNames)
    if (kind == k) return name;
  return "Generic";
}

std::string lower(std::string s) {
  for (auto& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

bool read_textures_and_materials(const tinygltf::Model& model, Character& c, std::string& why) {
  std::uint64_t textureBytes = 0;
  for (const auto& tex : model.textures) {
    Texture t;
    if (tex.source >= 0 && static_cast<std::size_t>(tex.source) < model.images.size()) {
      const tinygltf::Image& img = model.images[static_cast<std::size_t>(tex.source)];
      if (img.width > 0 && img.height > 0 && img.bits == 8 && img.component >= 1 &&
          img.component <= 4 &&
          img.image.size() >= static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height) *
                                  static_cast<std::size_t>(img.component)) {
        const std::size_t pixels = static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height);
        // Textures may share an image: their copies count against the same budget.
        if (pixels * 4 > kMaxGltfImageBytes - textureBytes) {
          why = "decoded textures exceed kMaxGltfImageBytes (" + std::to_string(kMaxGltfImageBytes) + ")";
          return false;
        }
        textureBytes += pixels * 4;
        t.width = img.width;
        t.height = img.height;
        t.channels = 4;
        t.pixels.resize(pixels * 4);
        for (std::size_t p = 0; p < pixels; ++p) {
          const unsigned char* s = img.image.data() + p * static_cast<std::size_t>(img.component);
          const bool grey = img.component < 3;
          t.pixels[p * 4 + 0] = s[0];
          t.pixels[p * 4 + 1] = grey ? s[0] : s[1];
          t.pixels[p * 4 + 2] = grey ? s[0] : s[2];
          t.pixels[p * 4 + 3] = img.component == 4 ? s[3] : img.component == 2 ? s[1] : 255;
        }
      }
    }
    c.textures.push_back(std::move(t));
  }
  for (const auto& m : model.materials) {
    Material mat;
    mat.name = m.name;
    mat.kind = kind_from(m);
    const auto& pbr = m.pbrMetallicRoughness;
    if (pbr.baseColorFactor.size() == 4)
      mat.baseColour = glm::vec4(static_cast<float>(pbr.baseColorFactor[0]),
                                 static_cast<float>(pbr.baseColorFactor[1]),
                                 static_cast<float>(pbr.baseColorFactor[2]),
                                 static_cast<float>(pbr.baseColorFactor[3]));
    mat.roughness = static_cast<float>(pbr.roughnessFactor);
    mat.metallic = static_cast<float>(pbr.metallicFactor);
    if (pbr.baseColorTexture.index >= 0 &&
        static_cast<std::size_t>(pbr.baseColorTexture.index) < c.textures.size())
      mat.baseColourMap.texture = pbr.baseColorTexture.index;
    mat.alphaMode = m.alphaMode == "BLEND" ? AlphaMode::Blend : m.alphaMode == "MASK" ? AlphaMode::Mask : AlphaMode::Opaque;
    c.materials.push_back(mat);
  }
  return true;
}

}  // namespace vagus::gltf_detail
