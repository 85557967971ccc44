#include "character/gltf_detail.h"

#include <algorithm>
#include <cstring>

#include "vagus/character_io.h"

namespace vagus::gltf_detail {
namespace {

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

}  // namespace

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

std::optional<std::size_t> as_index(float v, std::size_t limit) {
  if (!(v >= 0.0f) || v >= static_cast<float>(limit)) return std::nullopt;
  return static_cast<std::size_t>(v);
}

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

}  // namespace vagus::gltf_detail
