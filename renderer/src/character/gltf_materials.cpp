#include "character/gltf_detail.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <initializer_list>
#include <optional>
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

}  // namespace

// A kind from one name (a material's, its mesh's or its node's), or nothing when the name
// says nothing. Checked in order: the specific names of the avatar makers (Ready Player Me's
// Wolf3D_*, VRoid's FaceMouth/EyeIris/EyeWhite/..., MPFB's eyebrow/eyelashes/high-poly eyes,
// Avaturn's avaturn_*) before the general words they contain ("FaceEyelash" is no skin).
std::optional<MaterialKind> kind_by_name(const std::string& name) {
  const std::string n = lower(name);
  auto has = [&](std::initializer_list<const char*> words) {
    for (const char* w : words)
      if (n.find(w) != std::string::npos) return true;
    return false;
  };
  if (n.empty()) return std::nullopt;
  if (has({"lash", "eyeline"})) return MaterialKind::Eyelashes;
  if (has({"eyebrow", "facebrow"})) return MaterialKind::Hair;
  // Clothes and props: named so on purpose, so that a garment on a mesh called "Body" (VRoid
  // puts clothes and skin in one mesh) stays Generic.
  if (has({"wolf3d_outfit", "wolf3d_glasses", "avaturn_look", "avaturn_shoes", "avaturn_glasses",
           "outfit", "cloth", "glasses", "shoes", "tops", "bottoms", "accessor"}))
    return MaterialKind::Generic;
  if (has({"hair", "beard", "mustache", "moustache"})) return MaterialKind::Hair;
  if (has({"eyehighlight"})) return MaterialKind::EyeBlend;
  // Textured eyes: Ready Player Me's and MPFB's eyeball spheres, VRoid's iris and white layers.
  if (has({"wolf3d_eye", "eyeiris", "eyewhite", "highpolyeyes", "high-poly", "high_poly", "highpoly",
           "lowpolyeyes", "low-poly", "low_poly", "lowpoly"}))
    return MaterialKind::Eyeball;
  if (has({"sclera", "eyeball", "eye_white"})) return MaterialKind::Sclera;
  if (has({"iris", "pupil", "cornea"})) return MaterialKind::Iris;
  if (has({"lacrimal", "tear"})) return MaterialKind::LacrimalFluid;
  if (has({"occlusion"})) return MaterialKind::EyeOcclusion;
  if (has({"eyeblend", "eye_blend"})) return MaterialKind::EyeBlend;
  if (has({"teeth", "tooth"})) return MaterialKind::Teeth;
  if (has({"gum", "tongue"})) return MaterialKind::GumsTongue;
  if (has({"mouth"})) return MaterialKind::MouthSocket;
  if (has({"skin", "face", "head", "body"})) return MaterialKind::Skin;
  if (has({"eyes"})) return MaterialKind::Eyeball;
  return std::nullopt;
}

namespace {

MaterialKind kind_from(const tinygltf::Material& m, const std::string& meshName,
                       const std::string& nodeName) {
  if (m.extras.IsObject() && m.extras.Has("vagusKind") && m.extras.Get("vagusKind").IsString()) {
    const std::string k = m.extras.Get("vagusKind").Get<std::string>();
    for (const auto& [kind, name] : kKindNames)
      if (k == name) return kind;
  }
  return guess_material_kind(m.name, meshName, nodeName);
}

// A number from a JSON value, when it is one and finite.
std::optional<float> number(const tinygltf::Value& v) {
  if (!v.IsNumber()) return std::nullopt;
  const double d = v.GetNumberAsDouble();
  if (!std::isfinite(d) || std::fabs(d) > 1e30) return std::nullopt;
  return static_cast<float>(d);
}
float finite_or(double v, float fallback) {
  return std::isfinite(v) && std::fabs(v) <= 1e30 ? static_cast<float>(v) : fallback;
}

const tinygltf::Value* extension(const tinygltf::ExtensionMap& m, const char* name) {
  const auto it = m.find(name);
  return it != m.end() && it->second.IsObject() ? &it->second : nullptr;
}

// Image formats a texture may name through an extension instead of `source`, which Vagus does
// not decode: the texture is then used only through a fallback `source` (PNG or JPEG).
constexpr std::array<std::pair<const char*, const char*>, 4> kUndecodedTextureExtensions{{
    {"KHR_texture_basisu", "KTX2"},
    {"EXT_texture_webp", "WebP"},
    {"EXT_texture_avif", "AVIF"},
    {"MSFT_texture_dds", "DDS"},
}};

}  // namespace

void add_import_note(Character& c, std::string note) {
  if (c.importNotes.size() < kMaxImportNotes)
    c.importNotes.push_back(std::move(note));
  else if (c.importNotes.size() == kMaxImportNotes)
    c.importNotes.push_back("further notes left out (kMaxImportNotes: " + std::to_string(kMaxImportNotes) + ")");
}

const char* kind_name(MaterialKind k) {
  for (const auto& [kind, name] : kKindNames)
    if (kind == k) return name;
  return "Generic";
}

std::string lower(std::string s) {
  for (auto& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

bool read_textures_and_materials(const tinygltf::Model& model, const ImageBudget& images, Character& c,
                                 std::string& why) {
  std::uint64_t textureBytes = 0;
  std::vector<std::string> unusable(model.textures.size());  // why a texture has no pixels
  for (std::size_t ti = 0; ti < model.textures.size(); ++ti) {
    const tinygltf::Texture& tex = model.textures[ti];
    Texture t;
    if (tex.source < 0) {
      unusable[ti] = "it has no image";
      for (const auto& [ext, format] : kUndecodedTextureExtensions)
        if (extension(tex.extensions, ext))
          unusable[ti] = std::string("its only image is ") + format + " (" + ext +
                         "), which is not decoded; a PNG or JPEG `source` beside it would be used";
    } else if (static_cast<std::size_t>(tex.source) >= model.images.size()) {
      unusable[ti] = "its image " + std::to_string(tex.source) + " is missing";
    } else if (const auto skipped = images.undecoded.find(tex.source); skipped != images.undecoded.end()) {
      unusable[ti] = skipped->second;
    } else {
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
      } else {
        unusable[ti] = "its image " + std::to_string(tex.source) + " has no decoded pixels";
      }
    }
    c.textures.push_back(std::move(t));
  }

  // The mesh and node that first use each material: their names count when the material's
  // own name says nothing ("Material.001" on a mesh called "Hair").
  std::vector<std::pair<std::string, std::string>> users(model.materials.size());
  std::vector<char> named(model.materials.size(), 0);
  auto note_users = [&](int meshIndex, const std::string& nodeName) {
    if (meshIndex < 0 || static_cast<std::size_t>(meshIndex) >= model.meshes.size()) return;
    const tinygltf::Mesh& mesh = model.meshes[static_cast<std::size_t>(meshIndex)];
    for (const auto& prim : mesh.primitives)
      if (prim.material >= 0 && static_cast<std::size_t>(prim.material) < users.size() &&
          !named[static_cast<std::size_t>(prim.material)]) {
        named[static_cast<std::size_t>(prim.material)] = 1;
        users[static_cast<std::size_t>(prim.material)] = {mesh.name, nodeName};
      }
  };
  for (const auto& node : model.nodes) note_users(node.mesh, node.name);
  for (std::size_t k = 0; k < model.meshes.size(); ++k) note_users(static_cast<int>(k), "");

  std::vector<char> usedAsColour(c.textures.size(), 0), usedAsData(c.textures.size(), 0);
  for (std::size_t mi = 0; mi < model.materials.size(); ++mi) {
    const tinygltf::Material& m = model.materials[mi];
    Material mat;
    mat.name = m.name;
    mat.kind = kind_from(m, users[mi].first, users[mi].second);
    const std::string label = "material " + std::to_string(mi) + (m.name.empty() ? "" : " '" + m.name + "'");
    // A texture reference with its texCoord and KHR_texture_transform; a texture that cannot
    // be used leaves the slot empty (the material renders without it) and says why.
    auto slot = [&](int index, int texCoord, const tinygltf::ExtensionMap& exts, const char* slotName,
                    bool colour, TextureSlot& out) {
      if (index < 0) return;
      if (static_cast<std::size_t>(index) >= c.textures.size()) {
        add_import_note(c, label + ": its " + slotName + " map names texture " + std::to_string(index) +
                               ", which the file lacks; it renders without it");
        return;
      }
      const auto ti = static_cast<std::size_t>(index);
      if (c.textures[ti].pixels.empty()) {
        add_import_note(c, label + " renders without its " + slotName + " map: texture " +
                               std::to_string(index) + ": " + unusable[ti]);
        return;
      }
      out.texture = index;
      out.texCoord = texCoord;
      if (const tinygltf::Value* xf = extension(exts, "KHR_texture_transform")) {
        auto vec2 = [&](const char* key, glm::vec2& v) {
          if (!xf->Has(key) || !xf->Get(key).IsArray() || xf->Get(key).ArrayLen() != 2) return;
          const auto x = number(xf->Get(key).Get(0)), y = number(xf->Get(key).Get(1));
          if (x && y) v = glm::vec2(*x, *y);
        };
        vec2("offset", out.offset);
        vec2("scale", out.scale);
        if (xf->Has("rotation"))
          if (const auto r = number(xf->Get("rotation"))) out.rotation = *r;
        if (xf->Has("texCoord"))
          if (const auto tc = number(xf->Get("texCoord"))) out.texCoord = static_cast<int>(*tc);
      }
      if (out.texCoord < 0 || out.texCoord > 1) {
        add_import_note(c, label + ": its " + slotName + " map uses TEXCOORD_" + std::to_string(out.texCoord) +
                               "; only TEXCOORD_0 and TEXCOORD_1 are read, so it uses TEXCOORD_0");
        out.texCoord = 0;
      }
      (colour ? usedAsColour : usedAsData)[ti] = 1;
    };
    const auto& pbr = m.pbrMetallicRoughness;
    if (pbr.baseColorFactor.size() == 4)
      for (int k = 0; k < 4; ++k)
        mat.baseColour[k] = std::clamp(finite_or(pbr.baseColorFactor[static_cast<std::size_t>(k)], 1.0f), 0.0f, 1.0f);
    mat.roughness = std::clamp(finite_or(pbr.roughnessFactor, 1.0f), 0.0f, 1.0f);
    mat.metallic = std::clamp(finite_or(pbr.metallicFactor, 1.0f), 0.0f, 1.0f);
    slot(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord, pbr.baseColorTexture.extensions,
         "base colour", true, mat.baseColourMap);
    slot(pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord,
         pbr.metallicRoughnessTexture.extensions, "metallic-roughness", false, mat.metallicRoughnessMap);
    slot(m.normalTexture.index, m.normalTexture.texCoord, m.normalTexture.extensions, "normal", false,
         mat.normalMap);
    mat.normalScale = finite_or(m.normalTexture.scale, 1.0f);
    slot(m.occlusionTexture.index, m.occlusionTexture.texCoord, m.occlusionTexture.extensions, "occlusion",
         false, mat.occlusionMap);
    mat.occlusionStrength = std::clamp(finite_or(m.occlusionTexture.strength, 1.0f), 0.0f, 1.0f);
    slot(m.emissiveTexture.index, m.emissiveTexture.texCoord, m.emissiveTexture.extensions, "emissive", true,
         mat.emissiveMap);
    float emissiveStrength = 1.0f;
    if (const tinygltf::Value* es = extension(m.extensions, "KHR_materials_emissive_strength");
        es && es->Has("emissiveStrength"))
      if (const auto v = number(es->Get("emissiveStrength")); v && *v >= 0.0f) emissiveStrength = *v;
    if (m.emissiveFactor.size() == 3)
      for (int k = 0; k < 3; ++k)
        mat.emissive[k] =
            std::clamp(finite_or(m.emissiveFactor[static_cast<std::size_t>(k)], 0.0f), 0.0f, 1.0f) * emissiveStrength;
    mat.alphaMode = m.alphaMode == "BLEND" ? AlphaMode::Blend : m.alphaMode == "MASK" ? AlphaMode::Mask : AlphaMode::Opaque;
    mat.alphaCutoff = std::max(0.0f, finite_or(m.alphaCutoff, 0.5f));
    mat.doubleSided = m.doubleSided;
    c.materials.push_back(mat);
  }
  for (std::size_t t = 0; t < c.textures.size(); ++t) c.textures[t].colour = usedAsColour[t] || !usedAsData[t];
  return true;
}

}  // namespace vagus::gltf_detail

namespace vagus {

MaterialKind guess_material_kind(const std::string& materialName, const std::string& meshName,
                                 const std::string& nodeName) {
  for (const std::string* name : {&materialName, &meshName, &nodeName})
    if (const auto k = gltf_detail::kind_by_name(*name)) return *k;
  return MaterialKind::Generic;
}

}  // namespace vagus
