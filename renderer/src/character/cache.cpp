// The binary character cache and the default-character entry point.
//
// File layout (little-endian, as written by this machine; the magic detects a foreign order):
//   magic "VAGUSCHR" | u32 version | u32 0 | u64 key | u64 payload bytes | u64 payload hash
//   payload: the Character's fields in declaration order, each vector as u64 count + raw
//   elements, each string as u64 length + bytes.
// A file that is short, has another magic, version or key, or whose payload hash differs is
// rejected; the caller then imports again and rewrites it.
#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <system_error>
#include <type_traits>

#include "vagus/assets.h"
#include "vagus/character_io.h"
#include "vagus/character_pack.h"

namespace vagus {
namespace fs = std::filesystem;
namespace {

constexpr char kMagic[8] = {'V', 'A', 'G', 'U', 'S', 'C', 'H', 'R'};
constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 8 + 8 + 8;
// Larger counts than this in a cache file mean corruption (ICT-FaceKit needs under 3e6).
constexpr std::uint64_t kMaxElements = 1ull << 28;
// A cache file is read whole; ICT-FaceKit's is about 20 MB. Larger files are rebuilt.
constexpr std::uint64_t kMaxCacheFileBytes = 1ull << 30;
// The fewest bytes one record of each list takes in the file: a count is checked against the
// bytes left before the list is allocated, so a forged count cannot allocate more than the
// file could describe.
constexpr std::size_t kSubmeshMinBytes = 8 + 4 + 4 * 4;
// A texture slot is written whole: texture, texCoord, offset, scale, rotation.
static_assert(sizeof(TextureSlot) == 4 + 4 + 8 + 8 + 4);
constexpr std::size_t kMaterialSlots = 5;
constexpr std::size_t kMaterialMinBytes =
    8 + 1 + 16 + 4 + 4 + 12 + 1 + 4 + 1 + kMaterialSlots * sizeof(TextureSlot) + 4 + 4;
constexpr std::size_t kTextureMinBytes = 4 * 3 + 8 + 1;
constexpr std::size_t kNoteMinBytes = 8;
constexpr std::size_t kTargetMinBytes = 8 * 3;
constexpr std::size_t kJointMinBytes = 8 + 4 + 12 + 16 + 12 + 64;
// Texture sides beyond this mean corruption (as for glTF images).
constexpr int kMaxCacheTextureSide = kMaxGltfImageSide;

// A 64-bit hash over 8-byte words (FNV-style mixing per word): fast enough to check a 20 MB
// payload in a few milliseconds and to catch truncation and bit rot.
std::uint64_t hash_bytes(const std::uint8_t* data, std::size_t size, std::uint64_t h) {
  constexpr std::uint64_t kPrime = 0x100000001B3ull;
  std::size_t i = 0;
  for (; i + 8 <= size; i += 8) {
    std::uint64_t w;
    std::memcpy(&w, data + i, 8);
    h = (h ^ w) * kPrime;
    h ^= h >> 29;
  }
  for (; i < size; ++i) h = (h ^ data[i]) * kPrime;
  return h;
}
constexpr std::uint64_t kHashSeed = 0xCBF29CE484222325ull;

struct Writer {
  std::vector<std::uint8_t> bytes;
  void raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    bytes.insert(bytes.end(), b, b + n);
  }
  template <class T> void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    raw(&v, sizeof v);
  }
  template <class T> void vec(const std::vector<T>& v) {
    pod<std::uint64_t>(v.size());
    if (!v.empty()) raw(v.data(), v.size() * sizeof(T));
  }
  void str(const std::string& s) {
    pod<std::uint64_t>(s.size());
    raw(s.data(), s.size());
  }
};

struct Reader {
  const std::uint8_t* p;
  const std::uint8_t* end;
  bool ok = true;
  bool raw(void* out, std::size_t n) {
    if (!ok || static_cast<std::size_t>(end - p) < n) return ok = false;
    std::memcpy(out, p, n);
    p += n;
    return true;
  }
  template <class T> bool pod(T& v) { return raw(&v, sizeof v); }
  // A record count: within kMaxElements and within what the bytes left can hold.
  bool count(std::uint64_t& n, std::size_t minRecordBytes) {
    if (!pod(n) || n > kMaxElements || n > static_cast<std::uint64_t>(end - p) / minRecordBytes)
      return ok = false;
    return true;
  }
  template <class T> bool vec(std::vector<T>& v) {
    std::uint64_t n = 0;
    if (!pod(n) || n > kMaxElements || n * sizeof(T) > static_cast<std::uint64_t>(end - p))
      return ok = false;
    v.resize(static_cast<std::size_t>(n));
    return n == 0 || raw(v.data(), static_cast<std::size_t>(n) * sizeof(T));
  }
  bool str(std::string& s) {
    std::uint64_t n = 0;
    if (!pod(n) || n > static_cast<std::uint64_t>(end - p)) return ok = false;
    s.assign(reinterpret_cast<const char*>(p), static_cast<std::size_t>(n));
    p += n;
    return true;
  }
};

void write_target(Writer& w, const MorphTarget& t) {
  w.str(t.name);
  w.vec(t.vertices);
  w.vec(t.deltas);
}
bool read_target(Reader& r, MorphTarget& t) {
  return r.str(t.name) && r.vec(t.vertices) && r.vec(t.deltas) &&
         t.vertices.size() == t.deltas.size();
}

// The material's texture slots, in the order the file holds them.
std::array<const TextureSlot*, kMaterialSlots> slots(const Material& m) {
  return {&m.baseColourMap, &m.normalMap, &m.occlusionMap, &m.emissiveMap, &m.metallicRoughnessMap};
}
std::array<TextureSlot*, kMaterialSlots> slots(Material& m) {
  return {&m.baseColourMap, &m.normalMap, &m.occlusionMap, &m.emissiveMap, &m.metallicRoughnessMap};
}

std::vector<std::uint8_t> serialise(const Character& c) {
  Writer w;
  w.str(c.name);
  w.str(c.source);
  w.vec(c.positions);
  w.vec(c.normals);
  w.vec(c.uvs);
  w.vec(c.uvs1);
  w.vec(c.indices);
  w.pod<std::uint64_t>(c.submeshes.size());
  for (const auto& s : c.submeshes) {
    w.str(s.name);
    w.pod(s.material);
    w.pod(s.firstIndex);
    w.pod(s.indexCount);
    w.pod(s.firstVertex);
    w.pod(s.vertexCount);
  }
  w.pod<std::uint64_t>(c.materials.size());
  for (const auto& m : c.materials) {
    w.str(m.name);
    w.pod(m.kind);
    w.pod(m.baseColour);
    w.pod(m.roughness);
    w.pod(m.metallic);
    w.pod(m.emissive);
    w.pod(m.alphaMode);
    w.pod(m.alphaCutoff);
    w.pod<std::uint8_t>(m.doubleSided ? 1 : 0);
    for (const TextureSlot* t : slots(m)) w.pod(*t);
    w.pod(m.normalScale);
    w.pod(m.occlusionStrength);
  }
  w.pod<std::uint64_t>(c.textures.size());
  for (const auto& t : c.textures) {
    w.pod(t.width);
    w.pod(t.height);
    w.pod(t.channels);
    w.vec(t.pixels);
    w.pod<std::uint8_t>(t.colour ? 1 : 0);
  }
  w.pod<std::uint64_t>(c.expressions.size());
  for (const auto& t : c.expressions) write_target(w, t);
  w.pod<std::uint64_t>(c.identities.size());
  for (const auto& t : c.identities) write_target(w, t);
  w.pod<std::uint64_t>(c.joints.size());
  for (const auto& j : c.joints) {
    w.str(j.name);
    w.pod(j.parent);
    w.pod(j.restTranslation);
    w.pod(j.restRotation);
    w.pod(j.restScale);
    w.pod(j.inverseBind);
  }
  w.vec(c.jointIndices);
  w.vec(c.jointWeights);
  w.vec(c.jointIndices1);
  w.vec(c.jointWeights1);
  for (const Eye* e : {&c.leftEye, &c.rightEye}) {
    w.pod(e->centre);
    w.pod(e->radius);
    w.pod(e->firstVertex);
    w.pod(e->vertexCount);
  }
  w.pod(c.skinVertexCount);
  w.vec(c.seamSources);
  w.pod<std::uint64_t>(c.importNotes.size());
  for (const auto& note : c.importNotes) w.str(note);
  return std::move(w.bytes);
}

bool deserialise(Reader& r, Character& c) {
  std::uint64_t n = 0;
  if (!(r.str(c.name) && r.str(c.source) && r.vec(c.positions) && r.vec(c.normals) &&
        r.vec(c.uvs) && r.vec(c.uvs1) && r.vec(c.indices)))
    return false;
  if (!r.count(n, kSubmeshMinBytes)) return false;
  c.submeshes.resize(static_cast<std::size_t>(n));
  for (auto& s : c.submeshes)
    if (!(r.str(s.name) && r.pod(s.material) && r.pod(s.firstIndex) && r.pod(s.indexCount) &&
          r.pod(s.firstVertex) && r.pod(s.vertexCount)))
      return false;
  if (!r.count(n, kMaterialMinBytes)) return false;
  c.materials.resize(static_cast<std::size_t>(n));
  for (auto& m : c.materials) {
    std::uint8_t doubleSided = 0;
    if (!(r.str(m.name) && r.pod(m.kind) && r.pod(m.baseColour) && r.pod(m.roughness) &&
          r.pod(m.metallic) && r.pod(m.emissive) && r.pod(m.alphaMode) && r.pod(m.alphaCutoff) &&
          r.pod(doubleSided)))
      return false;
    m.doubleSided = doubleSided != 0;
    for (TextureSlot* t : slots(m))
      if (!r.pod(*t)) return false;
    if (!(r.pod(m.normalScale) && r.pod(m.occlusionStrength))) return false;
  }
  if (!r.count(n, kTextureMinBytes)) return false;
  c.textures.resize(static_cast<std::size_t>(n));
  for (auto& t : c.textures) {
    std::uint8_t colour = 1;
    if (!(r.pod(t.width) && r.pod(t.height) && r.pod(t.channels) && r.vec(t.pixels) && r.pod(colour)))
      return false;
    t.colour = colour != 0;
  }
  for (auto* list : {&c.expressions, &c.identities}) {
    if (!r.count(n, kTargetMinBytes)) return false;
    list->resize(static_cast<std::size_t>(n));
    for (auto& t : *list)
      if (!read_target(r, t)) return false;
  }
  if (!r.count(n, kJointMinBytes)) return false;
  c.joints.resize(static_cast<std::size_t>(n));
  for (auto& j : c.joints)
    if (!(r.str(j.name) && r.pod(j.parent) && r.pod(j.restTranslation) && r.pod(j.restRotation) &&
          r.pod(j.restScale) && r.pod(j.inverseBind)))
      return false;
  if (!(r.vec(c.jointIndices) && r.vec(c.jointWeights) && r.vec(c.jointIndices1) && r.vec(c.jointWeights1)))
    return false;
  for (Eye* e : {&c.leftEye, &c.rightEye})
    if (!(r.pod(e->centre) && r.pod(e->radius) && r.pod(e->firstVertex) && r.pod(e->vertexCount)))
      return false;
  if (!(r.pod(c.skinVertexCount) && r.vec(c.seamSources))) return false;
  if (!r.count(n, kNoteMinBytes)) return false;
  c.importNotes.resize(static_cast<std::size_t>(n));
  for (auto& note : c.importNotes)
    if (!r.str(note)) return false;
  return r.ok && r.p == r.end;
}

// Structural checks a payload that hashed right must still pass before anyone indexes with it.
bool consistent(const Character& c) {
  const std::size_t n = c.positions.size();
  if (c.normals.size() != n || c.uvs.size() != n || c.seamSources.size() > n) return false;
  if (!c.uvs1.empty() && c.uvs1.size() != n) return false;
  if (c.indices.size() % 3 != 0) return false;
  for (std::uint32_t i : c.indices)
    if (i >= n) return false;
  const std::size_t originals = n - c.seamSources.size();
  for (std::uint32_t s : c.seamSources)
    if (s >= originals) return false;
  for (const auto* list : {&c.expressions, &c.identities})
    for (const auto& t : *list)
      for (std::uint32_t v : t.vertices)
        if (v >= originals) return false;
  for (const auto* list : {&c.expressions, &c.identities})
    for (const auto& t : *list)
      if (!std::is_sorted(t.vertices.begin(), t.vertices.end())) return false;
  for (const auto& s : c.submeshes)
    if (s.firstIndex + static_cast<std::uint64_t>(s.indexCount) > c.indices.size() ||
        s.firstVertex + static_cast<std::uint64_t>(s.vertexCount) > n || s.material < 0 ||
        static_cast<std::size_t>(s.material) >= c.materials.size())
      return false;
  for (const auto& m : c.materials) {
    if (static_cast<std::uint8_t>(m.kind) > static_cast<std::uint8_t>(MaterialKind::Eyeball) ||
        static_cast<std::uint8_t>(m.alphaMode) > static_cast<std::uint8_t>(AlphaMode::Blend))
      return false;
    // Every slot: a texture that exists (or none), and a UV set the character has.
    for (const TextureSlot* t : slots(m))
      if (t->texture < -1 || (t->present() && static_cast<std::size_t>(t->texture) >= c.textures.size()) ||
          t->texCoord < 0 || t->texCoord > 1 || (t->present() && t->texCoord == 1 && c.uvs1.empty()))
        return false;
  }
  // A texture is uploaded as width x height x channels bytes: its pixels must be exactly that.
  for (const auto& t : c.textures) {
    if (t.width == 0 && t.height == 0 && t.pixels.empty()) continue;  // an image that did not load
    if (t.width < 1 || t.height < 1 || t.width > kMaxCacheTextureSide || t.height > kMaxCacheTextureSide ||
        t.channels < 1 || t.channels > 4 ||
        t.pixels.size() != static_cast<std::uint64_t>(t.width) * static_cast<std::uint64_t>(t.height) *
                               static_cast<std::uint64_t>(t.channels))
      return false;
  }
  for (std::size_t j = 0; j < c.joints.size(); ++j)  // parents first
    if (c.joints[j].parent < -1 || c.joints[j].parent >= static_cast<int>(j)) return false;
  if (!c.jointIndices.empty() || !c.jointWeights.empty()) {
    if (c.jointIndices.size() != n || c.jointWeights.size() != n) return false;
    for (const auto& ji : c.jointIndices)
      for (int k = 0; k < 4; ++k)
        if (ji[k] >= c.joints.size() && !c.joints.empty()) return false;
  }
  if (!c.jointIndices1.empty() || !c.jointWeights1.empty()) {
    if (c.jointIndices1.size() != n || c.jointWeights1.size() != n || c.jointIndices.size() != n) return false;
    for (const auto& ji : c.jointIndices1)
      for (int k = 0; k < 4; ++k)
        if (ji[k] >= c.joints.size()) return false;
  }
  if (c.skinVertexCount > n) return false;
  for (const Eye* e : {&c.leftEye, &c.rightEye})
    if (e->firstVertex + static_cast<std::uint64_t>(e->vertexCount) > originals) return false;
  return true;
}

// The importer's notes as log lines.
std::string import_notes(const Character& c) {
  std::string out;
  for (const auto& note : c.importNotes) out += "character: " + c.name + ": " + note + "\n";
  return out;
}

std::uint64_t mix(std::uint64_t h, std::uint64_t v) { return hash_bytes(reinterpret_cast<const std::uint8_t*>(&v), 8, h); }

}  // namespace

bool save_character_cache(const Character& character, const fs::path& file, std::uint64_t key,
                          std::string* error) {
  const std::vector<std::uint8_t> payload = serialise(character);
  Writer header;
  header.raw(kMagic, 8);
  header.pod<std::uint32_t>(kCharacterCacheVersion);
  header.pod<std::uint32_t>(0);
  header.pod<std::uint64_t>(key);
  header.pod<std::uint64_t>(payload.size());
  header.pod<std::uint64_t>(hash_bytes(payload.data(), payload.size(), kHashSeed));
  std::error_code ec;
  fs::create_directories(file.parent_path(), ec);
  // Write beside the target, then rename: a reader never sees half a file.
  const fs::path tmp = file.string() + ".tmp" + std::to_string(
      std::chrono::steady_clock::now().time_since_epoch().count());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) {
    if (error) *error = "cache: cannot write " + tmp.string();
    return false;
  }
  bool ok = std::fwrite(header.bytes.data(), 1, header.bytes.size(), f) == header.bytes.size() &&
            std::fwrite(payload.data(), 1, payload.size(), f) == payload.size();
  ok = (std::fclose(f) == 0) && ok;
  if (ok) fs::rename(tmp, file, ec);
  if (!ok || ec) {
    fs::remove(tmp, ec);
    if (error) *error = "cache: cannot write " + file.string();
    return false;
  }
  return true;
}

std::optional<Character> load_character_cache(const fs::path& file, std::uint64_t key,
                                              std::string* error) {
  auto fail = [&](const std::string& why) -> std::optional<Character> {
    if (error) *error = "cache " + file.string() + ": " + why;
    return std::nullopt;
  };
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (!f) return fail("absent");
  std::vector<std::uint8_t> bytes;
  std::fseek(f, 0, SEEK_END);
  const long size = std::ftell(f);
  std::fseek(f, 0, SEEK_SET);
  if (size > 0 && static_cast<std::uint64_t>(size) > kMaxCacheFileBytes) {
    std::fclose(f);
    return fail("larger than kMaxCacheFileBytes (" + std::to_string(kMaxCacheFileBytes) + ")");
  }
  if (size > 0) {
    bytes.resize(static_cast<std::size_t>(size));
    if (std::fread(bytes.data(), 1, bytes.size(), f) != bytes.size()) bytes.clear();
  }
  std::fclose(f);
  if (bytes.size() < kHeaderBytes) return fail("truncated header");
  Reader h{bytes.data(), bytes.data() + kHeaderBytes};
  char magic[8];
  std::uint32_t version = 0, reserved = 0;
  std::uint64_t fileKey = 0, payloadSize = 0, payloadHash = 0;
  h.raw(magic, 8);
  h.pod(version);
  h.pod(reserved);
  h.pod(fileKey);
  h.pod(payloadSize);
  h.pod(payloadHash);
  if (std::memcmp(magic, kMagic, 8) != 0) return fail("not a character cache");
  if (version != kCharacterCacheVersion) return fail("format version " + std::to_string(version));
  if (fileKey != key) return fail("stale (sources changed)");
  if (payloadSize != bytes.size() - kHeaderBytes) return fail("truncated payload");
  const std::uint8_t* payload = bytes.data() + kHeaderBytes;
  if (hash_bytes(payload, payloadSize, kHashSeed) != payloadHash) return fail("corrupt payload");
  Character c;
  Reader r{payload, payload + payloadSize};
  if (!deserialise(r, c) || !consistent(c)) return fail("malformed payload");
  c.anatomy = find_anatomy(c);  // not cached: found again from what was read
  return c;
}

std::uint64_t source_key(const fs::path& folder) {
  std::vector<std::pair<std::string, std::uint64_t>> entries;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    const std::string ext = e.path().extension().string();
    if (ext != ".obj" && ext != ".mtl" && ext != ".json") continue;
    std::uint64_t h = mix(kHashSeed, e.file_size(ec));
    const auto t = fs::last_write_time(e.path(), ec);
    h = mix(h, static_cast<std::uint64_t>(t.time_since_epoch().count()));
    entries.emplace_back(e.path().filename().string(), h);
  }
  std::sort(entries.begin(), entries.end());
  std::uint64_t key = mix(kHashSeed, kCharacterCacheVersion);
  for (const auto& [name, h] : entries) {
    key = hash_bytes(reinterpret_cast<const std::uint8_t*>(name.data()), name.size(), key);
    key = mix(key, h);
  }
  return key;
}

std::optional<Character> load_ict_facekit_cached(const fs::path& dir, std::string* log,
                                                 CachedLoadInfo* info, fs::path cacheDir) {
  const auto start = std::chrono::steady_clock::now();
  CachedLoadInfo local;
  CachedLoadInfo& out = info ? *info : local;
  out = {};
  if (cacheDir.empty()) cacheDir = user_cache_dir() / "characters";
  out.cacheFile = cacheDir / "ict-facekit.vgc";
  const IctImportOptions options;
  std::uint64_t key = source_key(dir);
  // The import options and the source folder are part of what the cache holds.
  key = mix(key, static_cast<std::uint64_t>(options.deltaThreshold * 1e9f));
  key = mix(key, static_cast<std::uint64_t>(options.maxIdentityModes));
  std::error_code absEc;
  const fs::path absolute = fs::absolute(dir, absEc);
  const std::string dirName = (absEc ? dir : absolute).lexically_normal().string();
  key = hash_bytes(reinterpret_cast<const std::uint8_t*>(dirName.data()), dirName.size(), key);

  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  std::string why;
  std::error_code ec;
  const bool existed = fs::exists(out.cacheFile, ec);
  if (auto c = load_character_cache(out.cacheFile, key, &why)) {
    out.fromCache = true;
    out.seconds = elapsed();
    if (log) *log += "character: ict-facekit from cache " + out.cacheFile.string() + "\n";
    return c;
  }
  out.rebuilt = existed;
  if (log && existed) *log += "character: " + why + "; importing again\n";
  std::string err;
  auto c = import_ict_facekit(dir, &err, options);
  if (!c) {
    if (log) *log += "character: " + err + "\n";
    return std::nullopt;
  }
  if (!save_character_cache(*c, out.cacheFile, key, &err) && log)
    *log += "character: " + err + " (continuing without a cache)\n";
  out.seconds = elapsed();
  if (log) *log += "character: ict-facekit imported from " + dir.string() + "\n";
  return c;
}

namespace {

// The ICT-FaceKit head from one asset folder: the full asset (through the cache) or, failing
// that, the compact derivative that ships in data/assets. nullopt: the folder has neither, or
// what it has is unusable (the log says why).
std::optional<Character> ict_from_folder(const fs::path& folder, std::string* log) {
  std::error_code ec;
  const fs::path neutral = folder / kIctNeutralAsset;
  if (fs::exists(neutral, ec)) {
    std::string local;
    auto c = load_ict_facekit_cached(neutral.parent_path(), &local);
    if (log) *log += local;
    if (c) return c;
  }
  const fs::path compact = folder / kIctCompactAsset;
  if (fs::exists(compact, ec)) {
    std::string error;
    auto c = load_gltf(compact, &error);
    if (c) {
      if (log) *log += "character: " + c->name + " (compact) from " + compact.string() + "\n";
      return c;
    }
    if (log) *log += "character: " + error + "\n";
  }
  return std::nullopt;
}

}  // namespace

Character load_default_character(std::string* log) {
  // Folder by folder, so that an earlier folder's head comes first: a user's default.glb, then
  // the full ICT-FaceKit, then its compact derivative.
  for (const auto& folder : asset_search_path()) {
    std::error_code ec;
    for (const char* name : {kDefaultCharacterGlb, kDefaultCharacterGltf}) {
      const fs::path file = folder / name;
      if (!fs::exists(file, ec)) continue;
      std::string error;
      if (auto c = load_gltf(file, &error)) {
        if (log) *log += "character: " + c->name + " from " + file.string() + "\n" + import_notes(*c);
        return std::move(*c);
      }
      if (log) *log += "character: " + error + " (skipped)\n";
    }
    if (auto c = ict_from_folder(folder, log)) return std::move(*c);
  }
  if (log)
    *log += "character: no head along the asset search path (" + std::string(kIctNeutralAsset) +
            ", " + kIctCompactAsset + "); using the built-in head\n";
  Character c = make_builtin_head();
  if (log) *log += "character: builtin-head (generated)\n";
  return c;
}

std::optional<Character> load_character(std::string_view which, std::string* log) {
  auto ends_with = [&](std::string_view suffix) {
    if (which.size() < suffix.size()) return false;
    for (std::size_t i = 0; i < suffix.size(); ++i)
      if (std::tolower(static_cast<unsigned char>(which[which.size() - suffix.size() + i])) !=
          suffix[i])
        return false;
    return true;
  };
  if (which.empty()) return load_default_character(log);
  if (which == "builtin") return make_builtin_head();
  if (which == "ict") {
    for (const auto& folder : asset_search_path())
      if (auto c = ict_from_folder(folder, log)) return c;
    if (log)
      *log += "ICT-FaceKit not found along the asset search path (VAGUS_ASSETS): neither " +
              std::string(kIctNeutralAsset) + " nor " + kIctCompactAsset;
    return std::nullopt;
  }
  if (ends_with(".gltf") || ends_with(".glb") || ends_with(".vrm")) {  // VRM is a .glb
    std::string error;
    auto c = load_gltf(std::filesystem::path(std::string(which)), &error);
    if (log) *log += c ? import_notes(*c) : error;
    return c;
  }
  // A folder: a character pack (vagus/character_pack.h).
  std::error_code ec;
  if (std::filesystem::is_directory(std::filesystem::path(std::string(which)), ec)) {
    auto pack = load_character_pack(std::filesystem::path(std::string(which)), log);
    if (!pack) return std::nullopt;
    return std::move(pack->character);
  }
  if (log)
    *log += "unknown character '" + std::string(which) +
            "' (ict, builtin, a .gltf/.glb file or a character pack folder)";
  return std::nullopt;
}

}  // namespace vagus
