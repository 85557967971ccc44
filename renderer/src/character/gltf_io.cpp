// glTF 2.0 import and export through tinygltf (the one translation unit that holds its
// implementation, with stb_image / stb_image_write compiled static so they clash with nobody).
//
// Import: every triangle primitive of every mesh node of the default scene, merged into one
// Character (node transforms applied unless skinned; primitives that share a POSITION
// accessor share their vertices); morph targets by name (mesh.extras.targetNames), dense or
// sparse, kept sparse; materials (pbrMetallicRoughness), textures decoded to RGBA8; the first
// skin's joints, parents first. Vagus-specific data (material kinds, eyes, seams, identity
// modes) rides in "extras" and is optional: a foreign file gets guesses from names.
// Export: one mesh, one primitive per submesh, all sharing one set of vertex accessors and one
// set of sparse morph target accessors (expressions, then identities).
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <functional>
#include <map>
#include <numeric>

#define GLM_ENABLE_EXPERIMENTAL
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <glm/gtx/component_wise.hpp>
#include <glm/gtx/matrix_decompose.hpp>

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_INCLUDE_STB_IMAGE
#define TINYGLTF_NO_INCLUDE_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

#include "vagus/character_io.h"
#include "vagus/rig.h"

namespace vagus {
namespace fs = std::filesystem;
namespace {

// Morph deltas shorter than this (metres) are dropped when a dense target is made sparse.
constexpr float kGltfDeltaEpsilon = 1e-7f;

constexpr std::array<std::pair<MaterialKind, const char*>, 11> kKindNames{{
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
}};

const char* kind_name(MaterialKind k) {
  for (const auto& [kind, name] : kKindNames)
    if (kind == k) return name;
  return "Generic";
}

std::string lower(std::string s) {
  for (auto& ch : s) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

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

// ------------------------------------------------------------------------------ Accessors

// glTF's largest legal byteStride.
constexpr std::size_t kMaxGltfByteStride = 252;

float convert_component(const unsigned char* p, int ct, bool normalised) {
  switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float f;
      std::memcpy(&f, p, 4);
      return f;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalised ? *p / 255.0f : *p;
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      const auto v = static_cast<signed char>(*p);
      return normalised ? std::max(v / 127.0f, -1.0f) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return normalised ? v / 65535.0f : v;
    }
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      std::int16_t v;
      std::memcpy(&v, p, 2);
      return normalised ? std::max(v / 32767.0f, -1.0f) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return static_cast<float>(v);
    }
    default: return 0.0f;
  }
}

std::uint32_t read_unsigned(const unsigned char* p, int ct) {
  switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return *p;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    default: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
  }
}

bool unsigned_index_type(int ct) {
  return ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE || ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
         ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
}

// `count` elements of `elementBytes` inside buffer view `viewIndex`, from `byteOffset`, `stride`
// apart (the view's byteStride, or packed): checked against the view and the view against its
// buffer, in arithmetic that cannot overflow. The first element's address, or nullptr and why.
const unsigned char* view_span(const tinygltf::Model& model, int viewIndex, std::size_t byteOffset,
                               std::size_t elementBytes, std::size_t count, bool packed,
                               std::size_t& stride, std::string& why) {
  if (viewIndex < 0 || static_cast<std::size_t>(viewIndex) >= model.bufferViews.size()) {
    why = "buffer view " + std::to_string(viewIndex) + " missing";
    return nullptr;
  }
  const tinygltf::BufferView& v = model.bufferViews[static_cast<std::size_t>(viewIndex)];
  if (v.buffer < 0 || static_cast<std::size_t>(v.buffer) >= model.buffers.size()) {
    why = "buffer " + std::to_string(v.buffer) + " missing";
    return nullptr;
  }
  const auto& data = model.buffers[static_cast<std::size_t>(v.buffer)].data;
  if (v.byteLength > data.size() || v.byteOffset > data.size() - v.byteLength) {
    why = "buffer view " + std::to_string(viewIndex) + " lies outside its buffer";
    return nullptr;
  }
  stride = packed || v.byteStride == 0 ? elementBytes : v.byteStride;
  if (stride < elementBytes || stride > std::max(kMaxGltfByteStride, elementBytes)) {
    why = "byteStride " + std::to_string(stride) + " does not fit elements of " +
          std::to_string(elementBytes) + " bytes";
    return nullptr;
  }
  if (count > 0) {
    // (count - 1) * stride + elementBytes <= byteLength - byteOffset, without overflow.
    if (byteOffset > v.byteLength || elementBytes > v.byteLength - byteOffset ||
        count - 1 > (v.byteLength - byteOffset - elementBytes) / stride) {
      why = std::to_string(count) + " elements of " + std::to_string(elementBytes) + " bytes overrun buffer view " +
            std::to_string(viewIndex) + " (" + std::to_string(v.byteLength) + " bytes)";
      return nullptr;
    }
  }
  return data.data() + v.byteOffset + byteOffset;
}

// Reads an accessor as floats (count x components), honouring strides, normalised integers
// and sparse substitution. Every size is checked before anything is allocated; false (and
// why) on anything out of bounds or beyond kMaxGltfAccessorElements.
bool read_floats(const tinygltf::Model& model, int accessorIndex, int components,
                 std::vector<float>& out, std::string* error) {
  auto fail = [&](const std::string& m) {
    if (error) *error = "accessor " + std::to_string(accessorIndex) + ": " + m;
    return false;
  };
  if (accessorIndex < 0 || static_cast<std::size_t>(accessorIndex) >= model.accessors.size())
    return fail("missing");
  const tinygltf::Accessor& a = model.accessors[static_cast<std::size_t>(accessorIndex)];
  if (tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type)) != components)
    return fail("unexpected type");
  const int csize = tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.componentType));
  if (csize <= 0) return fail("bad component type");
  if (a.count > kMaxGltfAccessorElements)
    return fail("count " + std::to_string(a.count) + " exceeds kMaxGltfAccessorElements (" +
                std::to_string(kMaxGltfAccessorElements) + ")");
  const std::size_t elementBytes = static_cast<std::size_t>(csize * components);
  const unsigned char* base = nullptr;
  std::size_t stride = 0;
  std::string why;
  if (a.bufferView >= 0 &&
      !(base = view_span(model, a.bufferView, a.byteOffset, elementBytes, a.count, false, stride, why)))
    return fail(why);
  std::size_t n = 0;
  const unsigned char *ibase = nullptr, *vbase = nullptr;
  if (a.sparse.isSparse) {
    if (a.sparse.count < 0 || static_cast<std::size_t>(a.sparse.count) > a.count)
      return fail("sparse count " + std::to_string(a.sparse.count) + " is not within 0 .. count");
    n = static_cast<std::size_t>(a.sparse.count);
    if (!unsigned_index_type(a.sparse.indices.componentType)) return fail("bad sparse index type");
    const int icsize =
        tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.sparse.indices.componentType));
    std::size_t istride = 0, vstride = 0;  // sparse data is tightly packed
    if (a.sparse.indices.byteOffset < 0 || a.sparse.values.byteOffset < 0)
      return fail("negative sparse byteOffset");
    if (!(ibase = view_span(model, a.sparse.indices.bufferView,
                            static_cast<std::size_t>(a.sparse.indices.byteOffset),
                            static_cast<std::size_t>(icsize), n, true, istride, why)) ||
        !(vbase = view_span(model, a.sparse.values.bufferView,
                            static_cast<std::size_t>(a.sparse.values.byteOffset), elementBytes, n,
                            true, vstride, why)))
      return fail("sparse data: " + why);
  }
  // Every bound holds: now the allocation is at most kMaxGltfAccessorElements x 16 floats.
  out.assign(a.count * static_cast<std::size_t>(components), 0.0f);
  if (base)
    for (std::size_t i = 0; i < a.count; ++i)
      for (int k = 0; k < components; ++k)
        out[i * static_cast<std::size_t>(components) + static_cast<std::size_t>(k)] = convert_component(
            base + i * stride + static_cast<std::size_t>(k * csize), a.componentType, a.normalized);
  const auto icsize = static_cast<std::size_t>(
      tinygltf::GetComponentSizeInBytes(static_cast<std::uint32_t>(a.sparse.indices.componentType)));
  for (std::size_t s = 0; s < n; ++s) {
    const std::size_t index = read_unsigned(ibase + s * icsize, a.sparse.indices.componentType);
    if (index >= a.count) return fail("sparse index " + std::to_string(index) + " out of range");
    for (int k = 0; k < components; ++k)
      out[index * static_cast<std::size_t>(components) + static_cast<std::size_t>(k)] = convert_component(
          vbase + s * elementBytes + static_cast<std::size_t>(k * csize), a.componentType, a.normalized);
  }
  return true;
}

// Index accessors: unsigned integers only (glTF 2.0, 3.7.2.1), read exactly.
bool read_indices(const tinygltf::Model& model, int accessorIndex, std::vector<std::uint32_t>& out,
                  std::string* error) {
  if (accessorIndex < 0 || static_cast<std::size_t>(accessorIndex) >= model.accessors.size()) {
    if (error) *error = "index accessor missing";
    return false;
  }
  const tinygltf::Accessor& a = model.accessors[static_cast<std::size_t>(accessorIndex)];
  if (!unsigned_index_type(a.componentType) || a.type != TINYGLTF_TYPE_SCALAR) {
    if (error) *error = "accessor " + std::to_string(accessorIndex) + ": indices must be unsigned scalars";
    return false;
  }
  if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT && a.bufferView >= 0 &&
      !a.sparse.isSparse) {
    // Beyond 2^24 a float is not exact: read 32-bit indices directly.
    if (a.count > kMaxGltfAccessorElements) {
      if (error)
        *error = "accessor " + std::to_string(accessorIndex) + ": count " + std::to_string(a.count) +
                 " exceeds kMaxGltfAccessorElements (" + std::to_string(kMaxGltfAccessorElements) + ")";
      return false;
    }
    std::size_t stride = 0;
    std::string why;
    const unsigned char* base = view_span(model, a.bufferView, a.byteOffset, 4, a.count, false, stride, why);
    if (!base) {
      if (error) *error = "accessor " + std::to_string(accessorIndex) + ": " + why;
      return false;
    }
    out.resize(a.count);
    for (std::size_t i = 0; i < a.count; ++i) std::memcpy(&out[i], base + i * stride, 4);
    return true;
  }
  std::vector<float> f;
  if (!read_floats(model, accessorIndex, 1, f, error)) return false;
  out.resize(f.size());
  // Unsigned integers below 2^24 (kMaxGltfAccessorElements bounds what they can index).
  for (std::size_t i = 0; i < f.size(); ++i) out[i] = static_cast<std::uint32_t>(f[i]);
  return true;
}

// A float read from a file as an index below `limit`, or nothing (NaN, negative, too large).
std::optional<std::size_t> as_index(float v, std::size_t limit) {
  if (!(v >= 0.0f) || v >= static_cast<float>(limit)) return std::nullopt;
  return static_cast<std::size_t>(v);
}

// The deepest nesting of arrays and objects in JSON text (strings skipped), stopping early
// past `limit`: checked before the JSON reader, which recurses, sees the text.
int json_depth(const unsigned char* p, std::size_t size, int limit) {
  int depth = 0, deepest = 0;
  bool inString = false;
  for (std::size_t i = 0; i < size; ++i) {
    const unsigned char ch = p[i];
    if (inString) {
      if (ch == '\\') ++i;
      else if (ch == '"') inString = false;
    } else if (ch == '"') {
      inString = true;
    } else if (ch == '[' || ch == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > limit) return deepest;
    } else if (ch == ']' || ch == '}') {
      --depth;
    }
  }
  return deepest;
}

// ------------------------------------------------------------------------------ Images

struct ImageBudget {
  const tinygltf::Model* model = nullptr;
  std::uint64_t decodedBytes = 0;  // RGBA8 bytes of the images decoded so far
};

// stb_image copies each IDAT chunk into a buffer it allocates on the first non-empty one, so a
// zero-length IDAT first hands memcpy a null pointer (undefined, though zero bytes). Empty IDAT
// chunks carry nothing (the image data is their concatenation), so they are dropped from a copy.
// Chunks are walked only while their data lies inside the bytes; stb_image judges the rest.
std::vector<unsigned char> without_empty_png_data(const unsigned char* bytes, std::size_t size) {
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size < 8 || std::memcmp(bytes, kSignature, 8) != 0) return {};
  auto be32 = [&](std::size_t at) {
    return (std::uint32_t{bytes[at]} << 24) | (std::uint32_t{bytes[at + 1]} << 16) |
           (std::uint32_t{bytes[at + 2]} << 8) | std::uint32_t{bytes[at + 3]};
  };
  std::vector<unsigned char> out;
  std::size_t at = 8, kept = 0;  // bytes before `kept` are copied, or due to be
  while (at + 8 <= size) {  // length and type; the data and the CRC may be cut short
    const std::uint64_t length = be32(at);
    if (length > size - at - 8) break;
    const std::size_t next = std::min(at + 12 + static_cast<std::size_t>(length), size);
    if (length == 0 && std::memcmp(bytes + at + 4, "IDAT", 4) == 0) {
      out.insert(out.end(), bytes + kept, bytes + at);
      kept = next;
    }
    at = next;
  }
  if (kept == 0) return {};
  out.insert(out.end(), bytes + kept, bytes + size);
  return out;
}

// tinygltf's image callback: the image's buffer view checked against its buffer (tinygltf
// 2.7 hands the view over unchecked), its dimensions read from the header and bounded before
// anything is decoded, then decoded to RGBA8.
bool load_image_bounded(tinygltf::Image* image, const int index, std::string* err, std::string*,
                        int, int, const unsigned char* bytes, int size, void* user) {
  auto* budget = static_cast<ImageBudget*>(user);
  auto fail = [&](const std::string& m) {
    if (err) *err += "image " + std::to_string(index) + ": " + m + "\n";
    return false;
  };
  if (image->bufferView >= 0) {
    std::size_t stride = 0;
    std::string why;
    const auto& views = budget->model->bufferViews;
    if (static_cast<std::size_t>(image->bufferView) >= views.size()) return fail("buffer view missing");
    const std::size_t length = views[static_cast<std::size_t>(image->bufferView)].byteLength;
    if (!view_span(*budget->model, image->bufferView, 0, 1, length, true, stride, why)) return fail(why);
  }
  if (size <= 0) return fail("empty");
  const std::vector<unsigned char> cleaned = without_empty_png_data(bytes, static_cast<std::size_t>(size));
  if (!cleaned.empty()) {
    bytes = cleaned.data();
    size = static_cast<int>(cleaned.size());
  }
  int w = 0, h = 0, comp = 0;
  if (!stbi_info_from_memory(bytes, size, &w, &h, &comp)) return fail("its header cannot be read (an unknown format, or too large to decode)");
  if (w < 1 || h < 1 || w > kMaxGltfImageSide || h > kMaxGltfImageSide)
    return fail(std::to_string(w) + "x" + std::to_string(h) + " exceeds kMaxGltfImageSide (" +
                std::to_string(kMaxGltfImageSide) + ")");
  const std::uint64_t decoded = static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(h) * 4;
  if (decoded > kMaxGltfImageBytes - budget->decodedBytes)
    return fail("decoded images exceed kMaxGltfImageBytes (" + std::to_string(kMaxGltfImageBytes) + ")");
  unsigned char* data = stbi_load_from_memory(bytes, size, &w, &h, &comp, 4);
  if (!data) return fail("cannot decode");
  budget->decodedBytes += decoded;
  image->width = w;
  image->height = h;
  image->component = 4;
  image->bits = 8;
  image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  image->image.assign(data, data + decoded);
  stbi_image_free(data);
  return true;
}

// External buffers: read only from under the glTF file's folder, and no larger than
// kMaxGltfFileBytes. With no folder (bytes from memory), nothing is read from disk.
struct FileScope {
  fs::path root;  // lexically normal, absolute; empty: no file may be read
};

bool scoped_file_exists(const std::string& path, void* user) {
  const auto* scope = static_cast<const FileScope*>(user);
  if (scope->root.empty()) return true;  // so that the read is tried, and refused with a reason
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

std::string scoped_expand(const std::string& path, void*) { return path; }

bool scoped_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  const auto* scope = static_cast<const FileScope*>(user);
  auto fail = [&](const std::string& m) {
    if (err) *err += path + ": " + m + "\n";
    return false;
  };
  if (scope->root.empty()) return fail("external files are not read for a glTF in memory");
  const fs::path normal = fs::absolute(fs::path(path)).lexically_normal();
  const auto rel = normal.lexically_relative(scope->root);
  if (rel.empty() || *rel.begin() == "..") return fail("outside the glTF file's folder");
  std::error_code ec;
  const auto size = fs::file_size(normal, ec);
  if (ec) return fail("cannot read");
  if (size > kMaxGltfFileBytes) return fail("larger than kMaxGltfFileBytes");
  std::FILE* f = std::fopen(normal.c_str(), "rb");
  if (!f) return fail("cannot read");
  out->resize(static_cast<std::size_t>(size));
  const bool ok = std::fread(out->data(), 1, out->size(), f) == out->size();
  std::fclose(f);
  return ok || fail("cannot read");
}

bool refuse_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "the glTF reader writes no files\n";
  return false;
}

glm::mat4 node_local(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) {
    glm::dmat4 m;
    std::memcpy(glm::value_ptr(m), n.matrix.data(), sizeof(double) * 16);
    return glm::mat4(m);
  }
  glm::mat4 t(1.0f), r(1.0f), s(1.0f);
  if (n.translation.size() == 3)
    t = glm::translate(glm::mat4(1.0f), glm::vec3(static_cast<float>(n.translation[0]),
                                                  static_cast<float>(n.translation[1]),
                                                  static_cast<float>(n.translation[2])));
  if (n.rotation.size() == 4)
    r = glm::mat4_cast(glm::quat(static_cast<float>(n.rotation[3]), static_cast<float>(n.rotation[0]),
                                 static_cast<float>(n.rotation[1]), static_cast<float>(n.rotation[2])));
  if (n.scale.size() == 3)
    s = glm::scale(glm::mat4(1.0f), glm::vec3(static_cast<float>(n.scale[0]),
                                              static_cast<float>(n.scale[1]),
                                              static_cast<float>(n.scale[2])));
  return t * r * s;
}

void decompose(const glm::mat4& m, glm::vec3& t, glm::quat& r, glm::vec3& s) {
  glm::vec3 skew;
  glm::vec4 perspective;
  if (!glm::decompose(m, s, r, t, skew, perspective)) {
    t = glm::vec3(m[3]);
    r = glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
    s = glm::vec3(1.0f);
  }
}

std::vector<std::string> target_names(const tinygltf::Mesh& mesh, std::size_t count) {
  std::vector<std::string> names(count);
  const tinygltf::Value* list = nullptr;
  if (mesh.extras.IsObject() && mesh.extras.Has("targetNames"))
    list = &mesh.extras.Get("targetNames");
  for (std::size_t i = 0; i < count; ++i) {
    if (list && list->IsArray() && i < list->ArrayLen() && list->Get(static_cast<int>(i)).IsString())
      names[i] = list->Get(static_cast<int>(i)).Get<std::string>();
    else
      names[i] = mesh.name + "_target" + std::to_string(i);
  }
  return names;
}

}  // namespace

// ------------------------------------------------------------------------------------ Import

namespace {

// Parses glTF bytes with every limit of character_io.h in force. `root`: the folder external
// buffers may be read from (empty: none).
std::optional<Character> load_gltf_bytes(const unsigned char* bytes, std::size_t size, bool binary,
                                         const fs::path& root, const std::string& characterName,
                                         const std::string& source, std::string* error) {
  auto fail = [&](const std::string& m) -> std::optional<Character> {
    if (error) *error = "glTF " + source + ": " + m;
    return std::nullopt;
  };
  if (size > kMaxGltfFileBytes)
    return fail("larger than kMaxGltfFileBytes (" + std::to_string(kMaxGltfFileBytes) + " bytes)");
  // The JSON: the whole text, or the GLB's first chunk (its length checked again by tinygltf).
  const unsigned char* json = bytes;
  std::size_t jsonSize = size;
  if (binary && size >= 20) {
    std::uint32_t chunk = 0;
    std::memcpy(&chunk, bytes + 12, 4);
    jsonSize = std::min<std::size_t>(chunk, size - 20);
    json = bytes + 20;
  }
  if (json_depth(json, jsonSize, kMaxGltfJsonDepth) > kMaxGltfJsonDepth)
    return fail("JSON nested deeper than kMaxGltfJsonDepth (" + std::to_string(kMaxGltfJsonDepth) + ")");

  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  ImageBudget budget{&model, 0};
  loader.SetImageLoader(&load_image_bounded, &budget);
  FileScope scope;
  if (!root.empty()) {
    scope.root = fs::absolute(root).lexically_normal();
    if (!scope.root.has_filename()) scope.root = scope.root.parent_path();  // "dir/." or "dir/"
  }
  loader.SetFsCallbacks({&scoped_file_exists, &scoped_expand, &scoped_read, &refuse_write, &scope});
  std::string err, warn;
  const std::string baseDir = root.string();
  const auto length = static_cast<unsigned int>(size);  // below kMaxGltfFileBytes
  const bool ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes, length, baseDir)
                         : loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes),
                                                      length, baseDir);
  if (!ok) return fail(err.empty() ? "cannot load" : err);
  if (model.nodes.size() > kMaxGltfNodes)
    return fail(std::to_string(model.nodes.size()) + " nodes exceed kMaxGltfNodes (" +
                std::to_string(kMaxGltfNodes) + ")");
  if (!model.skins.empty() && model.skins.front().joints.size() > kMaxGltfJoints)
    return fail(std::to_string(model.skins.front().joints.size()) + " joints exceed kMaxGltfJoints (" +
                std::to_string(kMaxGltfJoints) + ")");

  Character c;
  c.name = characterName;
  c.source = source;
  std::uint64_t textureBytes = 0;

  // Textures and materials.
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
        if (pixels * 4 > kMaxGltfImageBytes - textureBytes)
          return fail("decoded textures exceed kMaxGltfImageBytes (" + std::to_string(kMaxGltfImageBytes) + ")");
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
      mat.baseColourTexture = pbr.baseColorTexture.index;
    mat.alphaBlend = m.alphaMode == "BLEND";
    c.materials.push_back(mat);
  }
  const int defaultMaterial = static_cast<int>(c.materials.size());
  bool needDefaultMaterial = false;

  // Skin: the first one; joints ordered parents first.
  std::vector<int> nodeParent(model.nodes.size(), -1);
  for (std::size_t i = 0; i < model.nodes.size(); ++i)
    for (int ch : model.nodes[i].children)
      if (ch >= 0 && static_cast<std::size_t>(ch) < model.nodes.size())
        nodeParent[static_cast<std::size_t>(ch)] = static_cast<int>(i);
  std::vector<glm::mat4> nodeWorld(model.nodes.size(), glm::mat4(1.0f));
  {
    // Without recursion: a file may chain kMaxGltfNodes nodes. A cycle (malformed) is cut
    // where it closes, the node there treated as a root.
    std::vector<char> visit(model.nodes.size(), 0);  // 0 new, 1 on the current chain, 2 done
    std::vector<std::size_t> chain;
    for (std::size_t i = 0; i < model.nodes.size(); ++i) {
      chain.clear();
      int n = static_cast<int>(i);
      while (n >= 0 && visit[static_cast<std::size_t>(n)] == 0) {
        visit[static_cast<std::size_t>(n)] = 1;
        chain.push_back(static_cast<std::size_t>(n));
        n = nodeParent[static_cast<std::size_t>(n)];
      }
      glm::mat4 parent = n >= 0 && visit[static_cast<std::size_t>(n)] == 2 ? nodeWorld[static_cast<std::size_t>(n)]
                                                                          : glm::mat4(1.0f);
      for (auto k = chain.rbegin(); k != chain.rend(); ++k) {
        nodeWorld[*k] = parent * node_local(model.nodes[*k]);
        visit[*k] = 2;
        parent = nodeWorld[*k];
      }
    }
  }

  std::vector<int> skinJointToCharacter;  // skin.joints[k] -> Character::joints index
  if (!model.skins.empty()) {
    const tinygltf::Skin& skin = model.skins.front();
    std::vector<glm::mat4> inverseBind(skin.joints.size(), glm::mat4(1.0f));
    if (skin.inverseBindMatrices >= 0) {
      std::vector<float> ibm;
      if (!read_floats(model, skin.inverseBindMatrices, 16, ibm, &err)) return fail(err);
      for (std::size_t k = 0; k < skin.joints.size() && (k + 1) * 16 <= ibm.size(); ++k)
        inverseBind[k] = glm::make_mat4(ibm.data() + k * 16);
    }
    std::map<int, std::size_t> nodeToSkin;
    for (std::size_t k = 0; k < skin.joints.size(); ++k) {
      if (skin.joints[k] < 0 || static_cast<std::size_t>(skin.joints[k]) >= model.nodes.size())
        return fail("skin joint out of range");
      nodeToSkin[skin.joints[k]] = k;
    }
    // The nearest joint above a node; at most one step per node, so that a cycle ends.
    auto joint_parent = [&](int node) {
      std::size_t steps = 0;
      for (int p = nodeParent[static_cast<std::size_t>(node)]; p >= 0 && steps < model.nodes.size();
           p = nodeParent[static_cast<std::size_t>(p)], ++steps)
        if (nodeToSkin.count(p)) return p;
      return -1;
    };
    // Parents before their children, without recursion.
    std::vector<std::size_t> order, chain;
    std::vector<char> placed(skin.joints.size(), 0);
    for (std::size_t k = 0; k < skin.joints.size(); ++k) {
      chain.clear();
      for (std::size_t j = k; !placed[j];) {
        placed[j] = 1;
        chain.push_back(j);
        const int p = joint_parent(skin.joints[j]);
        if (p < 0) break;
        j = nodeToSkin[p];
      }
      order.insert(order.end(), chain.rbegin(), chain.rend());
    }
    skinJointToCharacter.assign(skin.joints.size(), -1);
    for (std::size_t o = 0; o < order.size(); ++o) skinJointToCharacter[order[o]] = static_cast<int>(o);
    for (std::size_t k : order) {
      const int node = skin.joints[k];
      const tinygltf::Node& n = model.nodes[static_cast<std::size_t>(node)];
      Joint j;
      j.name = n.name.empty() ? "joint" + std::to_string(node) : n.name;
      const int p = joint_parent(node);
      j.parent = p >= 0 ? skinJointToCharacter[nodeToSkin[p]] : -1;
      // Parents first: a cycle of joints (malformed) is cut where it would break that.
      if (j.parent >= static_cast<int>(c.joints.size())) j.parent = -1;
      // A root joint carries the transforms of its non-joint ancestors.
      const glm::mat4 local =
          p >= 0 ? glm::inverse(nodeWorld[static_cast<std::size_t>(p)]) * nodeWorld[static_cast<std::size_t>(node)]
                 : nodeWorld[static_cast<std::size_t>(node)];
      decompose(local, j.restTranslation, j.restRotation, j.restScale);
      j.inverseBind = inverseBind[k];
      c.joints.push_back(j);
    }
  }

  // Mesh nodes of the scene (or every node when there is no scene).
  std::vector<int> meshNodes;
  {
    std::vector<int> stack;
    const int scene = model.defaultScene >= 0 ? model.defaultScene : (model.scenes.empty() ? -1 : 0);
    if (scene >= 0 && static_cast<std::size_t>(scene) < model.scenes.size())
      stack = model.scenes[static_cast<std::size_t>(scene)].nodes;
    else
      for (std::size_t i = 0; i < model.nodes.size(); ++i)
        if (nodeParent[i] < 0) stack.push_back(static_cast<int>(i));
    std::vector<char> seen(model.nodes.size(), 0);
    while (!stack.empty()) {
      const int n = stack.back();
      stack.pop_back();
      if (n < 0 || static_cast<std::size_t>(n) >= model.nodes.size() || seen[static_cast<std::size_t>(n)]) continue;
      seen[static_cast<std::size_t>(n)] = 1;
      if (model.nodes[static_cast<std::size_t>(n)].mesh >= 0) meshNodes.push_back(n);
      for (int ch : model.nodes[static_cast<std::size_t>(n)].children) stack.push_back(ch);
    }
    std::sort(meshNodes.begin(), meshNodes.end());
  }

  std::map<std::pair<int, int>, std::uint32_t> sharedBase;  // (node, POSITION accessor) -> base
  std::map<std::string, std::size_t> targetIndex;
  std::vector<std::vector<std::pair<std::uint32_t, glm::vec3>>> targetEntries;
  std::vector<char> vagusIdentity;
  bool hasNormals = true;
  std::uint64_t morphDeltas = 0;
  const tinygltf::Value* vagusExtras = nullptr;

  for (int nodeIdx : meshNodes) {
    const tinygltf::Node& node = model.nodes[static_cast<std::size_t>(nodeIdx)];
    if (static_cast<std::size_t>(node.mesh) >= model.meshes.size()) return fail("mesh index out of range");
    const tinygltf::Mesh& mesh = model.meshes[static_cast<std::size_t>(node.mesh)];
    if (mesh.extras.IsObject() && mesh.extras.Has("vagus")) vagusExtras = &mesh.extras.Get("vagus");
    const bool skinned = node.skin >= 0 && !c.joints.empty();
    // glTF: a skinned mesh ignores its node's transform (the joints place it).
    const glm::mat4 xf = skinned ? glm::mat4(1.0f) : nodeWorld[static_cast<std::size_t>(nodeIdx)];
    const glm::mat3 nxf = glm::transpose(glm::inverse(glm::mat3(xf)));
    for (const auto& prim : mesh.primitives) {
      if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;
      auto pos = prim.attributes.find("POSITION");
      if (pos == prim.attributes.end()) continue;
      if (pos->second < 0 || static_cast<std::size_t>(pos->second) >= model.accessors.size())
        return fail("POSITION accessor " + std::to_string(pos->second) + " missing");
      if (c.submeshes.size() >= kMaxGltfPrimitives)
        return fail("more than kMaxGltfPrimitives (" + std::to_string(kMaxGltfPrimitives) + ") primitives");
      auto [it, fresh] = sharedBase.try_emplace({nodeIdx, pos->second}, 0u);
      std::uint32_t base = it->second;
      std::size_t count = model.accessors[static_cast<std::size_t>(pos->second)].count;
      if (fresh) {
        // Nodes may instance one accessor many times: the total is bounded before reading.
        if (count > kMaxGltfVertices - c.positions.size())
          return fail("more than kMaxGltfVertices (" + std::to_string(kMaxGltfVertices) + ") vertices");
        base = static_cast<std::uint32_t>(c.positions.size());
        it->second = base;
        std::vector<float> p, n, uv, jw, ji;
        if (!read_floats(model, pos->second, 3, p, &err)) return fail(err);
        count = p.size() / 3;
        for (std::size_t i = 0; i < count; ++i)
          c.positions.push_back(glm::vec3(xf * glm::vec4(p[3 * i], p[3 * i + 1], p[3 * i + 2], 1.0f)));
        if (auto a = prim.attributes.find("NORMAL"); a != prim.attributes.end() &&
                                                      read_floats(model, a->second, 3, n, &err) &&
                                                      n.size() == 3 * count) {
          for (std::size_t i = 0; i < count; ++i) {
            const glm::vec3 v = nxf * glm::vec3(n[3 * i], n[3 * i + 1], n[3 * i + 2]);
            const float len = glm::length(v);
            c.normals.push_back(len > 0.0f ? v / len : glm::vec3(0.0f, 0.0f, 1.0f));
          }
        } else {
          hasNormals = false;
          c.normals.resize(c.positions.size(), glm::vec3(0.0f, 0.0f, 1.0f));
        }
        if (auto a = prim.attributes.find("TEXCOORD_0"); a != prim.attributes.end() &&
                                                          read_floats(model, a->second, 2, uv, &err) &&
                                                          uv.size() == 2 * count) {
          for (std::size_t i = 0; i < count; ++i) c.uvs.emplace_back(uv[2 * i], uv[2 * i + 1]);
        } else {
          c.uvs.resize(c.positions.size(), glm::vec2(0.0f));
        }
        const bool skinData = skinned && prim.attributes.count("JOINTS_0") && prim.attributes.count("WEIGHTS_0") &&
                              read_floats(model, prim.attributes.at("JOINTS_0"), 4, ji, &err) &&
                              read_floats(model, prim.attributes.at("WEIGHTS_0"), 4, jw, &err) &&
                              ji.size() == 4 * count && jw.size() == 4 * count;
        if (!c.joints.empty()) {
          c.jointIndices.resize(base, glm::u16vec4(0));
          c.jointWeights.resize(base, glm::vec4(0.0f));
          for (std::size_t i = 0; i < count; ++i) {
            glm::u16vec4 j(0);
            glm::vec4 w(0.0f);
            if (skinData)
              for (int k = 0; k < 4; ++k) {
                if (const auto sj = as_index(ji[4 * i + static_cast<std::size_t>(k)], skinJointToCharacter.size())) {
                  j[k] = static_cast<std::uint16_t>(skinJointToCharacter[*sj]);
                  w[k] = jw[4 * i + static_cast<std::size_t>(k)];
                }
              }
            c.jointIndices.push_back(j);
            c.jointWeights.push_back(w);
          }
        }
        // Morph targets (POSITION only), by name across primitives and meshes.
        const auto names = target_names(mesh, prim.targets.size());
        for (std::size_t t = 0; t < prim.targets.size(); ++t) {
          auto tp = prim.targets[t].find("POSITION");
          if (tp == prim.targets[t].end()) continue;
          if (tp->second < 0 || static_cast<std::size_t>(tp->second) >= model.accessors.size() ||
              model.accessors[static_cast<std::size_t>(tp->second)].count != count)
            return fail("morph target size differs from POSITION");
          std::vector<float> d;
          if (!read_floats(model, tp->second, 3, d, &err)) return fail(err);
          auto [ti, added] = targetIndex.try_emplace(names[t], targetEntries.size());
          if (added) targetEntries.emplace_back();
          auto& entries = targetEntries[ti->second];
          const glm::mat3 lxf(xf);
          for (std::size_t i = 0; i < count; ++i) {
            const glm::vec3 v = lxf * glm::vec3(d[3 * i], d[3 * i + 1], d[3 * i + 2]);
            if (glm::dot(v, v) > kGltfDeltaEpsilon * kGltfDeltaEpsilon) {
              if (++morphDeltas > kMaxGltfMorphDeltas)
                return fail("more than kMaxGltfMorphDeltas (" + std::to_string(kMaxGltfMorphDeltas) +
                            ") morph deltas");
              entries.emplace_back(base + static_cast<std::uint32_t>(i), v);
            }
          }
        }
      }
      // Triangles.
      const std::uint32_t firstIndex = static_cast<std::uint32_t>(c.indices.size());
      std::vector<std::uint32_t> idx;
      if (prim.indices >= 0) {
        if (!read_indices(model, prim.indices, idx, &err)) return fail(err);
      } else {
        idx.resize(count);
        std::iota(idx.begin(), idx.end(), 0u);
      }
      idx.resize(idx.size() / 3 * 3);
      if (idx.size() > kMaxGltfIndices - c.indices.size())
        return fail("more than kMaxGltfIndices (" + std::to_string(kMaxGltfIndices) + ") indices");
      std::uint32_t lo = UINT32_MAX, hi = 0;
      for (std::uint32_t i : idx) {
        if (i >= count) return fail("vertex index out of range");
        c.indices.push_back(base + i);
        lo = std::min(lo, base + i);
        hi = std::max(hi, base + i);
      }
      Submesh s;
      s.name = mesh.name.empty() ? "mesh" + std::to_string(node.mesh) : mesh.name;
      if (prim.material >= 0 && static_cast<std::size_t>(prim.material) < model.materials.size()) {
        s.material = prim.material;
        if (!model.materials[static_cast<std::size_t>(prim.material)].name.empty())
          s.name = model.materials[static_cast<std::size_t>(prim.material)].name;
      } else {
        s.material = defaultMaterial;
        needDefaultMaterial = true;
      }
      if (prim.extras.IsObject() && prim.extras.Has("name") && prim.extras.Get("name").IsString())
        s.name = prim.extras.Get("name").Get<std::string>();
      s.firstIndex = firstIndex;
      s.indexCount = static_cast<std::uint32_t>(idx.size());
      s.firstVertex = idx.empty() ? base : lo;
      s.vertexCount = idx.empty() ? 0 : hi - lo + 1;
      c.submeshes.push_back(s);
    }
  }
  if (c.positions.empty()) return fail("no triangle mesh in the default scene");
  if (needDefaultMaterial) {
    Material m;
    m.name = "default";
    c.materials.push_back(m);
  }

  // Vagus extras: seams, identity targets, eyes, skin range.
  std::vector<char> isIdentity(targetEntries.size(), 0);
  if (vagusExtras && vagusExtras->IsObject()) {
    const tinygltf::Value& v = *vagusExtras;
    if (v.Has("seamSources") && v.Get("seamSources").IsArray()) {
      const auto& a = v.Get("seamSources");
      const std::size_t n = a.ArrayLen();
      if (n < c.positions.size()) {
        const std::size_t first = c.positions.size() - n;
        for (std::size_t k = 0; k < n; ++k) {
          const int s = a.Get(static_cast<int>(k)).GetNumberAsInt();
          if (s < 0 || static_cast<std::size_t>(s) >= first) {
            c.seamSources.clear();
            break;
          }
          c.seamSources.push_back(static_cast<std::uint32_t>(s));
        }
      }
    }
    if (v.Has("identityTargets") && v.Get("identityTargets").IsArray()) {
      const auto& a = v.Get("identityTargets");
      for (std::size_t k = 0; k < a.ArrayLen(); ++k) {
        const auto it = targetIndex.find(a.Get(static_cast<int>(k)).IsString()
                                             ? a.Get(static_cast<int>(k)).Get<std::string>()
                                             : std::string());
        if (it != targetIndex.end()) isIdentity[it->second] = 1;
      }
    }
    if (v.Has("skinVertexCount") && v.Get("skinVertexCount").IsNumber())
      c.skinVertexCount = static_cast<std::uint32_t>(
          std::clamp(v.Get("skinVertexCount").GetNumberAsInt(), 0, static_cast<int>(c.positions.size())));
    if (v.Has("name") && v.Get("name").IsString()) c.name = v.Get("name").Get<std::string>();
  }
  std::vector<std::pair<std::string, std::size_t>> byIndex(targetIndex.begin(), targetIndex.end());
  std::sort(byIndex.begin(), byIndex.end(), [](auto& a, auto& b) { return a.second < b.second; });
  const std::uint32_t originals = c.seam_first();
  for (const auto& [name, ti] : byIndex) {
    MorphTarget t;
    t.name = name;
    auto& entries = targetEntries[ti];
    std::sort(entries.begin(), entries.end(), [](auto& a, auto& b) { return a.first < b.first; });
    for (const auto& [vtx, d] : entries) {
      if (vtx >= originals) continue;  // seam copies follow their originals
      if (!t.vertices.empty() && t.vertices.back() == vtx) continue;
      t.vertices.push_back(vtx);
      t.deltas.push_back(d);
    }
    (isIdentity[ti] ? c.identities : c.expressions).push_back(std::move(t));
  }

  // Eyes: fitted to the sclera submeshes, the one at +X being the character's left.
  std::vector<const Submesh*> scleras;
  for (const auto& s : c.submeshes)
    if (c.materials[static_cast<std::size_t>(s.material)].kind == MaterialKind::Sclera) scleras.push_back(&s);
  std::vector<char> used(c.positions.size(), 0);  // one buffer: a file may have many scleras
  for (const Submesh* s : scleras) {
    std::vector<glm::vec3> pts;
    std::vector<std::uint32_t> touched;
    std::uint32_t lo = UINT32_MAX, hi = 0;
    for (std::uint32_t k = s->firstIndex; k < s->firstIndex + s->indexCount; ++k) {
      std::uint32_t v = c.indices[k];
      if (v >= originals) v = c.seamSources[v - originals];
      if (!used[v]) {
        used[v] = 1;
        touched.push_back(v);
        pts.push_back(c.positions[v]);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
    for (std::uint32_t v : touched) used[v] = 0;
    Eye e;
    if (!fit_sphere(pts.data(), pts.size(), e.centre, e.radius)) continue;
    e.firstVertex = lo;
    e.vertexCount = hi - lo + 1;
    // An iris submesh right after the sclera belongs to the same eyeball.
    const auto next = static_cast<std::size_t>(s - c.submeshes.data()) + 1;
    if (next < c.submeshes.size() &&
        c.materials[static_cast<std::size_t>(c.submeshes[next].material)].kind == MaterialKind::Iris) {
      const Submesh& iris = c.submeshes[next];
      for (std::uint32_t k = iris.firstIndex; k < iris.firstIndex + iris.indexCount; ++k) {
        std::uint32_t v = c.indices[k];
        if (v >= originals) v = c.seamSources[v - originals];
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      e.firstVertex = lo;
      e.vertexCount = hi - lo + 1;
    }
    (e.centre.x >= 0.0f ? c.leftEye : c.rightEye) = e;
  }
  if (c.skinVertexCount == 0 && !c.submeshes.empty() &&
      c.materials[static_cast<std::size_t>(c.submeshes.front().material)].kind == MaterialKind::Skin)
    c.skinVertexCount = std::min(originals, c.submeshes.front().firstVertex + c.submeshes.front().vertexCount);
  if (!hasNormals) compute_smooth_normals(c.positions, c.indices, c.seamSources, c.normals);
  return c;
}

bool glb_magic(const unsigned char* bytes, std::size_t size) {
  return size >= 4 && std::memcmp(bytes, "glTF", 4) == 0;
}

}  // namespace

std::optional<Character> load_gltf(const fs::path& file, std::string* error) {
  auto fail = [&](const std::string& m) -> std::optional<Character> {
    if (error) *error = "glTF " + file.string() + ": " + m;
    return std::nullopt;
  };
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (ec) return fail("cannot read: " + ec.message());
  if (size > kMaxGltfFileBytes)
    return fail("larger than kMaxGltfFileBytes (" + std::to_string(kMaxGltfFileBytes) + " bytes)");
  std::vector<unsigned char> bytes(static_cast<std::size_t>(size));
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (!f) return fail("cannot read");
  const bool read = std::fread(bytes.data(), 1, bytes.size(), f) == bytes.size();
  std::fclose(f);
  if (!read) return fail("cannot read");
  const bool binary = lower(file.extension().string()) == ".glb" || glb_magic(bytes.data(), bytes.size());
  fs::path root = file.parent_path();
  if (root.empty()) root = ".";
  return load_gltf_bytes(bytes.data(), bytes.size(), binary, root, file.stem().string(), file.string(), error);
}

std::optional<Character> load_gltf_memory(const unsigned char* bytes, std::size_t size, std::string* error) {
  return load_gltf_bytes(bytes, size, glb_magic(bytes, size), {}, "memory", "(memory)", error);
}

// ------------------------------------------------------------------------------------ Export

namespace {

struct GltfWriter {
  tinygltf::Model model;
  std::vector<unsigned char>& data() { return model.buffers[0].data; }

  GltfWriter() { model.buffers.emplace_back(); }

  int view(const void* bytes, std::size_t size, int target) {
    while (data().size() % 4) data().push_back(0);  // keep every view 4-byte aligned
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = data().size();
    v.byteLength = size;
    v.target = target;
    const auto* b = static_cast<const unsigned char*>(bytes);
    data().insert(data().end(), b, b + size);
    model.bufferViews.push_back(v);
    return static_cast<int>(model.bufferViews.size()) - 1;
  }
  int accessor(int bufferView, int componentType, int type, std::size_t count) {
    tinygltf::Accessor a;
    a.bufferView = bufferView;
    a.componentType = componentType;
    a.type = type;
    a.count = count;
    model.accessors.push_back(a);
    return static_cast<int>(model.accessors.size()) - 1;
  }
  int vec3s(const std::vector<glm::vec3>& v, bool minMax) {
    const int a = accessor(view(v.data(), v.size() * sizeof(glm::vec3), TINYGLTF_TARGET_ARRAY_BUFFER),
                           TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, v.size());
    if (minMax) set_min_max(a, v);
    return a;
  }
  void set_min_max(int accessorIndex, const std::vector<glm::vec3>& v) {
    glm::vec3 lo(v.empty() ? 0.0f : 1e30f), hi(v.empty() ? 0.0f : -1e30f);
    for (const auto& p : v) {
      lo = glm::min(lo, p);
      hi = glm::max(hi, p);
    }
    auto& a = model.accessors[static_cast<std::size_t>(accessorIndex)];
    a.minValues = {lo.x, lo.y, lo.z};
    a.maxValues = {hi.x, hi.y, hi.z};
  }
  // A morph target as a sparse accessor over `count` vertices (no base buffer view: zeros).
  // quantStep > 0: the values are written as normalised SHORT, value / quantStep.
  int sparse_target(const MorphTarget& t, std::size_t count,
                    const std::vector<std::vector<std::uint32_t>>& copiesOf, float quantStep) {
    std::vector<std::pair<std::uint32_t, glm::vec3>> entries;
    for (std::size_t i = 0; i < t.vertices.size() && i < t.deltas.size(); ++i) {
      entries.emplace_back(t.vertices[i], t.deltas[i]);
      if (t.vertices[i] < copiesOf.size())
        for (std::uint32_t copy : copiesOf[t.vertices[i]]) entries.emplace_back(copy, t.deltas[i]);
    }
    std::sort(entries.begin(), entries.end(), [](auto& a, auto& b) { return a.first < b.first; });
    std::vector<std::uint32_t> idx;
    std::vector<glm::vec3> val;
    for (const auto& [i, d] : entries) {
      idx.push_back(i);
      val.push_back(quantStep > 0.0f ? glm::round(glm::clamp(d / quantStep, -32767.0f, 32767.0f)) : d);
    }
    const int a = accessor(-1, quantStep > 0.0f ? TINYGLTF_COMPONENT_TYPE_SHORT : TINYGLTF_COMPONENT_TYPE_FLOAT,
                           TINYGLTF_TYPE_VEC3, count);
    // min and max hold the stored values, integers for a quantised target.
    set_min_max(a, val.empty() ? std::vector<glm::vec3>{glm::vec3(0.0f)} : val);
    auto& acc = model.accessors[static_cast<std::size_t>(a)];
    acc.normalized = quantStep > 0.0f;
    if (!idx.empty()) {
      acc.sparse.isSparse = true;
      acc.sparse.count = static_cast<int>(idx.size());
      // 16-bit indices whenever every vertex fits them: half the index bytes of a face.
      if (count <= 0x10000) {
        std::vector<std::uint16_t> idx16(idx.begin(), idx.end());
        acc.sparse.indices.bufferView = view(idx16.data(), idx16.size() * 2, 0);
        acc.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
      } else {
        acc.sparse.indices.bufferView = view(idx.data(), idx.size() * 4, 0);
        acc.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
      }
      acc.sparse.indices.byteOffset = 0;
      if (quantStep > 0.0f) {
        std::vector<std::int16_t> q;
        q.reserve(val.size() * 3);
        for (const auto& v : val)
          for (int k = 0; k < 3; ++k) q.push_back(static_cast<std::int16_t>(v[k]));
        acc.sparse.values.bufferView = view(q.data(), q.size() * 2, 0);
      } else {
        acc.sparse.values.bufferView = view(val.data(), val.size() * sizeof(glm::vec3), 0);
      }
      acc.sparse.values.byteOffset = 0;
    } else {
      // A target that moves nothing still needs data: one explicit zero vector per vertex
      // would be wasteful, so point at a single zero delta through sparse with count 1.
      const std::uint32_t zeroIndex = 0;
      const glm::vec3 zero(0.0f);  // 12 zero bytes also hold a SHORT vector's 6
      acc.sparse.isSparse = true;
      acc.sparse.count = 1;
      acc.sparse.indices.bufferView = view(&zeroIndex, 4, 0);
      acc.sparse.indices.byteOffset = 0;
      acc.sparse.indices.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
      acc.sparse.values.bufferView = view(&zero, quantStep > 0.0f ? 6 : sizeof zero, 0);
      acc.sparse.values.byteOffset = 0;
    }
    return a;
  }
};

}  // namespace

bool save_gltf(const Character& c, const fs::path& file, std::string* error,
               const GltfWriteOptions& options) {
  auto fail = [&](const std::string& m) {
    if (error) *error = "glTF export " + file.string() + ": " + m;
    return false;
  };
  if (c.positions.empty()) return fail("empty character");
  const std::size_t n = c.positions.size();
  const std::uint32_t originals = c.seam_first();
  GltfWriter w;
  tinygltf::Model& m = w.model;
  m.asset.version = "2.0";
  m.asset.generator = "Vagus";

  std::vector<std::vector<std::uint32_t>> copiesOf(originals);
  for (std::size_t k = 0; k < c.seamSources.size(); ++k)
    copiesOf[c.seamSources[k]].push_back(originals + static_cast<std::uint32_t>(k));

  const bool skinned = !c.joints.empty() && c.jointIndices.size() == n && c.jointWeights.size() == n;
  // Quantised morphs: every delta is stored as a multiple of quantStep in mesh units of
  // `scale` metres, scale = the largest delta component; the mesh node scales back.
  float scale = 1.0f, quantStep = 0.0f;
  if (options.quantiseMorphs && !skinned) {
    float largest = 0.0f;
    for (const auto* list : {&c.expressions, &c.identities})
      for (const auto& t : *list)
        for (const auto& d : t.deltas) largest = std::max(largest, glm::compMax(glm::abs(d)));
    if (largest > 0.0f && std::isfinite(largest)) {
      scale = largest;
      quantStep = 1.0f / 32767.0f;
    }
  }
  std::vector<glm::vec3> meshPositions = c.positions;
  for (auto& p : meshPositions) p /= scale;
  const int pos = w.vec3s(meshPositions, true);
  std::vector<glm::vec3> normals = c.normals;
  normals.resize(n, glm::vec3(0.0f, 0.0f, 1.0f));
  const int nrm = w.vec3s(normals, false);
  std::vector<glm::vec2> uvs = c.uvs;
  uvs.resize(n, glm::vec2(0.0f));
  const int uv = w.accessor(w.view(uvs.data(), uvs.size() * sizeof(glm::vec2), TINYGLTF_TARGET_ARRAY_BUFFER),
                            TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, n);
  int joints = -1, weights = -1;
  if (skinned) {
    joints = w.accessor(w.view(c.jointIndices.data(), n * sizeof(glm::u16vec4), TINYGLTF_TARGET_ARRAY_BUFFER),
                        TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, n);
    weights = w.accessor(w.view(c.jointWeights.data(), n * sizeof(glm::vec4), TINYGLTF_TARGET_ARRAY_BUFFER),
                         TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, n);
  }
  std::vector<int> targets;
  tinygltf::Value::Array names, identityNames;
  auto in_mesh_units = [&](const MorphTarget& t) {
    if (scale == 1.0f) return t;
    MorphTarget local = t;
    for (auto& d : local.deltas) d /= scale;
    return local;
  };
  for (const auto& t : c.expressions) {
    targets.push_back(w.sparse_target(in_mesh_units(t), n, copiesOf, quantStep));
    names.emplace_back(t.name);
  }
  for (const auto& t : c.identities) {
    targets.push_back(w.sparse_target(in_mesh_units(t), n, copiesOf, quantStep));
    names.emplace_back(t.name);
    identityNames.emplace_back(t.name);
  }

  // Textures (PNG, embedded) and materials.
  for (const auto& t : c.textures) {
    tinygltf::Image img;
    const bool valid = t.width > 0 && t.height > 0 && t.channels >= 1 && t.channels <= 4 &&
                       t.pixels.size() == static_cast<std::size_t>(t.width) *
                                              static_cast<std::size_t>(t.height) *
                                              static_cast<std::size_t>(t.channels);
    // A texture whose pixels do not match its size is written as one white pixel, keeping the
    // material's texture indices valid.
    img.width = valid ? t.width : 1;
    img.height = valid ? t.height : 1;
    img.component = valid ? t.channels : 4;
    img.bits = 8;
    img.pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    img.image = valid ? t.pixels : std::vector<unsigned char>{255, 255, 255, 255};
    img.mimeType = "image/png";
    m.images.push_back(std::move(img));
    tinygltf::Texture tex;
    tex.source = static_cast<int>(m.images.size()) - 1;
    m.textures.push_back(tex);
  }
  for (const auto& mat : c.materials) {
    tinygltf::Material g;
    g.name = mat.name;
    g.pbrMetallicRoughness.baseColorFactor = {mat.baseColour.r, mat.baseColour.g, mat.baseColour.b,
                                              mat.baseColour.a};
    g.pbrMetallicRoughness.roughnessFactor = mat.roughness;
    g.pbrMetallicRoughness.metallicFactor = mat.metallic;
    if (mat.baseColourTexture >= 0 && static_cast<std::size_t>(mat.baseColourTexture) < c.textures.size())
      g.pbrMetallicRoughness.baseColorTexture.index = mat.baseColourTexture;
    g.alphaMode = mat.alphaBlend ? "BLEND" : "OPAQUE";
    tinygltf::Value::Object extras;
    extras["vagusKind"] = tinygltf::Value(std::string(kind_name(mat.kind)));
    g.extras = tinygltf::Value(std::move(extras));
    m.materials.push_back(std::move(g));
  }

  tinygltf::Mesh mesh;
  mesh.name = c.name;
  auto add_primitive = [&](std::uint32_t first, std::uint32_t count, int material, const std::string& name) {
    tinygltf::Primitive p;
    p.mode = TINYGLTF_MODE_TRIANGLES;
    p.attributes["POSITION"] = pos;
    p.attributes["NORMAL"] = nrm;
    p.attributes["TEXCOORD_0"] = uv;
    if (skinned) {
      p.attributes["JOINTS_0"] = joints;
      p.attributes["WEIGHTS_0"] = weights;
    }
    if (n <= 0x10000) {  // 16-bit indices when every vertex fits them
      const std::vector<std::uint16_t> idx16(c.indices.begin() + first, c.indices.begin() + first + count);
      p.indices = w.accessor(w.view(idx16.data(), count * 2u, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR, count);
    } else {
      p.indices = w.accessor(w.view(c.indices.data() + first, count * 4u, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                             TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, count);
    }
    p.material = material >= 0 && static_cast<std::size_t>(material) < c.materials.size() ? material : -1;
    for (int t : targets) p.targets.push_back({{"POSITION", t}});
    tinygltf::Value::Object extras;
    extras["name"] = tinygltf::Value(name);
    p.extras = tinygltf::Value(std::move(extras));
    mesh.primitives.push_back(std::move(p));
  };
  if (c.submeshes.empty()) {
    add_primitive(0, static_cast<std::uint32_t>(c.indices.size()), 0, c.name);
  }
  for (const auto& s : c.submeshes) {
    if (s.firstIndex + static_cast<std::uint64_t>(s.indexCount) > c.indices.size()) return fail("bad submesh");
    add_primitive(s.firstIndex, s.indexCount, s.material, s.name);
  }
  tinygltf::Value::Object extras, vagus;
  extras["targetNames"] = tinygltf::Value(std::move(names));
  vagus["name"] = tinygltf::Value(c.name);
  vagus["identityTargets"] = tinygltf::Value(std::move(identityNames));
  vagus["skinVertexCount"] = tinygltf::Value(static_cast<int>(c.skinVertexCount));
  {
    tinygltf::Value::Array seams;
    for (std::uint32_t s : c.seamSources) seams.emplace_back(static_cast<int>(s));
    vagus["seamSources"] = tinygltf::Value(std::move(seams));
  }
  extras["vagus"] = tinygltf::Value(std::move(vagus));
  mesh.extras = tinygltf::Value(std::move(extras));
  mesh.weights.assign(targets.size(), 0.0);
  m.meshes.push_back(std::move(mesh));

  tinygltf::Node meshNode;
  meshNode.name = c.name;
  meshNode.mesh = 0;
  if (scale != 1.0f) meshNode.scale = {scale, scale, scale};
  if (quantStep > 0.0f) {
    m.extensionsUsed.push_back("KHR_mesh_quantization");
    m.extensionsRequired.push_back("KHR_mesh_quantization");
  }
  tinygltf::Scene scene;
  if (skinned) {
    // Joints become nodes (parents first, as Character keeps them), then the skin.
    const int firstJointNode = 0;
    for (const auto& j : c.joints) {
      tinygltf::Node jn;
      jn.name = j.name;
      jn.translation = {j.restTranslation.x, j.restTranslation.y, j.restTranslation.z};
      jn.rotation = {j.restRotation.x, j.restRotation.y, j.restRotation.z, j.restRotation.w};
      jn.scale = {j.restScale.x, j.restScale.y, j.restScale.z};
      m.nodes.push_back(std::move(jn));
    }
    for (std::size_t i = 0; i < c.joints.size(); ++i) {
      const int p = c.joints[i].parent;
      if (p >= 0 && static_cast<std::size_t>(p) < i)
        m.nodes[static_cast<std::size_t>(p)].children.push_back(firstJointNode + static_cast<int>(i));
      else
        scene.nodes.push_back(firstJointNode + static_cast<int>(i));
    }
    std::vector<glm::mat4> ibm;
    for (const auto& j : c.joints) ibm.push_back(j.inverseBind);
    tinygltf::Skin skin;
    skin.inverseBindMatrices =
        w.accessor(w.view(ibm.data(), ibm.size() * sizeof(glm::mat4), 0), TINYGLTF_COMPONENT_TYPE_FLOAT,
                   TINYGLTF_TYPE_MAT4, ibm.size());
    for (std::size_t i = 0; i < c.joints.size(); ++i) skin.joints.push_back(firstJointNode + static_cast<int>(i));
    m.skins.push_back(std::move(skin));
    meshNode.skin = 0;
  }
  m.nodes.push_back(std::move(meshNode));
  scene.nodes.push_back(static_cast<int>(m.nodes.size()) - 1);
  m.scenes.push_back(std::move(scene));
  m.defaultScene = 0;
  m.buffers[0].data.resize((m.buffers[0].data.size() + 3) / 4 * 4, 0);

  const bool binary = lower(file.extension().string()) == ".glb";
  tinygltf::TinyGLTF writer;
  std::error_code ec;
  if (file.has_parent_path()) fs::create_directories(file.parent_path(), ec);
  if (!writer.WriteGltfSceneToFile(&m, file.string(), /*embedImages=*/true, /*embedBuffers=*/true,
                                   /*prettyPrint=*/!binary, binary))
    return fail("cannot write");
  return true;
}

}  // namespace vagus
