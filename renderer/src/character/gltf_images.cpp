// tinygltf's implementation lives in this file alone, with stb_image and stb_image_write
// compiled static so that they clash with nobody; it decodes images through
// load_image_bounded, which bounds them first.
#include "character/gltf_detail.h"

#include <algorithm>
#include <cstring>

#include "vagus/character_io.h"

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>
#define STB_IMAGE_WRITE_STATIC
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>
// The declarations came with gltf_detail.h; this include adds the implementation.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_INCLUDE_STB_IMAGE
#define TINYGLTF_NO_INCLUDE_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>

namespace vagus::gltf_detail {
namespace {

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

}  // namespace

const char* undecoded_format(const unsigned char* bytes, std::size_t size) {
  static constexpr unsigned char kKtx2[12] = {0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB, '\r', '\n', 0x1A, '\n'};
  if (size >= 12 && std::memcmp(bytes, kKtx2, 12) == 0) return "KTX2";
  if (size >= 12 && std::memcmp(bytes, "RIFF", 4) == 0 && std::memcmp(bytes + 8, "WEBP", 4) == 0) return "WebP";
  if (size >= 12 && std::memcmp(bytes + 4, "ftypavif", 8) == 0) return "AVIF";
  if (size >= 4 && std::memcmp(bytes, "DDS ", 4) == 0) return "DDS";
  return nullptr;
}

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
  // A format that is recognised but not decoded costs its textures, not the file.
  if (const char* format = undecoded_format(bytes, static_cast<std::size_t>(size))) {
    budget->undecoded[index] = std::string("its image ") + std::to_string(index) + " is " + format +
                               ", which is not decoded (give the texture a PNG or JPEG fallback `source`)";
    image->image.clear();
    image->width = image->height = 0;
    return true;
  }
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

}  // namespace vagus::gltf_detail
