// Character packs (vagus/character_pack.h): import of a glTF avatar into a folder of its own,
// and reading it back as untrusted input.
#include "vagus/character_pack.h"

#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>

#include "character/gltf_detail.h"
#include "vagus/character_io.h"

namespace vagus {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::array<const char*, 5> kSourceKindNames = {"default", "ict", "builtin", "glb", "pack"};
// The glTF JSON read for licence and credits: the .gltf itself or the .glb's JSON chunk.
constexpr std::uintmax_t kMaxGltfJsonBytes = 64u << 20;
constexpr std::size_t kHashChunk = 1u << 20;

bool ends_with_ci(std::string_view s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i])
      return false;
  return true;
}

// The whole file, refused before it is read when it is larger than `limit`.
bool read_bounded(const fs::path& file, std::uintmax_t limit, std::string& out, std::string& why) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) {
    why = file.string() + ": not found";
    return false;
  }
  const std::uintmax_t size = fs::file_size(file, ec);
  if (ec || size > limit) {
    why = file.string() + ": larger than " + std::to_string(limit) + " bytes";
    return false;
  }
  std::ifstream in(file, std::ios::binary);
  out.assign(static_cast<std::size_t>(size), '\0');
  if (!in || !in.read(out.data(), static_cast<std::streamsize>(size))) {
    why = file.string() + ": cannot be read";
    return false;
  }
  return true;
}

// FNV-1a, 64 bits, of the file's bytes read in chunks: the source's identity at import.
std::optional<std::uint64_t> file_hash(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  std::uint64_t h = 1469598103934665603ull;
  std::vector<char> buf(kHashChunk);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const auto got = static_cast<std::size_t>(in.gcount());
    for (std::size_t i = 0; i < got; ++i) {
      h ^= static_cast<unsigned char>(buf[i]);
      h *= 1099511628211ull;
    }
  }
  return h;
}

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::optional<std::uint64_t> parse_hex64(const std::string& s) {
  if (s.size() != 16) return std::nullopt;
  std::uint64_t v = 0;
  for (char ch : s) {
    const int d = std::isdigit(static_cast<unsigned char>(ch)) ? ch - '0'
                  : (ch >= 'a' && ch <= 'f')                   ? ch - 'a' + 10
                                                               : -1;
    if (d < 0) return std::nullopt;
    v = (v << 4) | static_cast<std::uint64_t>(d);
  }
  return v;
}

// The .vgc key of a pack: the cache format version and the source's content hash.
std::uint64_t pack_key(std::uint64_t contentHash) {
  return contentHash ^ (0x9e3779b97f4a7c15ull * (kCharacterCacheVersion + 1ull));
}

std::optional<MaterialKind> kind_from_name(const std::string& name) {
  for (int k = 0; k <= static_cast<int>(MaterialKind::Eyeball); ++k)
    if (name == gltf_detail::kind_name(static_cast<MaterialKind>(k)))
      return static_cast<MaterialKind>(k);
  return std::nullopt;
}

// A path the manifest names, resolved inside the pack folder: relative, no "..", and (links
// resolved) still under the folder. nullopt and why otherwise.
std::optional<fs::path> confined(const fs::path& folder, const std::string& relative,
                                 std::string& why) {
  const fs::path rel(relative);
  if (relative.empty() || rel.is_absolute() || rel.has_root_name() || rel.has_root_directory()) {
    why = "path '" + relative + "' must be relative to the pack folder";
    return std::nullopt;
  }
  for (const auto& part : rel)
    if (part == "..") {
      why = "path '" + relative + "' must not leave the pack folder (..)";
      return std::nullopt;
    }
  std::error_code ec;
  const fs::path root = fs::weakly_canonical(folder, ec);
  const fs::path full = fs::weakly_canonical(folder / rel, ec);
  if (ec) {
    why = "path '" + relative + "' cannot be resolved";
    return std::nullopt;
  }
  const auto r = root.lexically_normal().string(), f = full.lexically_normal().string();
  if (f.size() <= r.size() || f.compare(0, r.size(), r) != 0 || (f[r.size()] != '/' && r.back() != '/')) {
    why = "path '" + relative + "' leads out of the pack folder";
    return std::nullopt;
  }
  return full;
}

// Typed field access with one error style: "character.json: <field>: <what is wrong>".
struct Fields {
  std::string why;
  bool fail(const std::string& field, const std::string& what) {
    if (why.empty()) why = std::string(kPackManifest) + ": " + field + ": " + what;
    return false;
  }
  bool string(const json& j, const char* key, std::string& out, bool required = false) {
    if (!j.contains(key)) return required ? fail(key, "missing") : true;
    const json& v = j[key];
    if (!v.is_string()) return fail(key, "must be a string");
    const auto& s = v.get_ref<const std::string&>();
    if (s.size() > kMaxPackStringBytes)
      return fail(key, "longer than kMaxPackStringBytes (" + std::to_string(kMaxPackStringBytes) + ")");
    out = s;
    return true;
  }
};

// Licence and credits from the glTF's own JSON: asset.copyright, asset.extras (author,
// license/licence, title, source), VRM 0.x meta and VRM 1.0 meta. Anything unreadable: empty.
void read_gltf_credits(const fs::path& file, std::string& licence, std::string& credits,
                       std::string& log) {
  std::string bytes, why;
  std::ifstream in(file, std::ios::binary);
  if (!in) return;
  char header[20];
  std::string text;
  if (in.read(header, 20) && std::string_view(header, 4) == "glTF") {
    std::uint32_t len = 0, type = 0;
    for (int i = 0; i < 4; ++i) {
      len |= static_cast<std::uint32_t>(static_cast<unsigned char>(header[12 + i])) << (8 * i);
      type |= static_cast<std::uint32_t>(static_cast<unsigned char>(header[16 + i])) << (8 * i);
    }
    if (type != 0x4E4F534Au || len > kMaxGltfJsonBytes) return;  // "JSON"
    text.assign(len, '\0');
    if (!in.read(text.data(), len)) return;
  } else if (!read_bounded(file, kMaxGltfJsonBytes, text, why)) {
    return;
  }
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  if (gltf_detail::json_depth(p, text.size(), kMaxGltfJsonDepth) > kMaxGltfJsonDepth) return;
  const json j = json::parse(text, nullptr, false);
  if (!j.is_object()) return;
  auto str = [](const json& o, const char* key) -> std::string {
    if (!o.is_object() || !o.contains(key) || !o[key].is_string()) return {};
    std::string s = o[key].get<std::string>();
    if (s.size() > kMaxPackStringBytes) s.resize(kMaxPackStringBytes);
    return s;
  };
  auto add = [](std::string& to, const std::string& what) {
    if (what.empty() || to.find(what) != std::string::npos) return;
    to += (to.empty() ? "" : "; ") + what;
  };
  if (j.contains("asset") && j["asset"].is_object()) {
    const json& a = j["asset"];
    add(credits, str(a, "copyright"));
    if (a.contains("extras")) {
      const json& x = a["extras"];
      add(credits, str(x, "title"));
      add(credits, str(x, "author"));
      add(credits, str(x, "source"));
      add(licence, str(x, "license"));
      add(licence, str(x, "licence"));
    }
  }
  if (j.contains("extensions") && j["extensions"].is_object()) {
    const json& e = j["extensions"];
    if (e.contains("VRM") && e["VRM"].is_object() && e["VRM"].contains("meta")) {
      const json& m = e["VRM"]["meta"];
      add(credits, str(m, "title"));
      add(credits, str(m, "author"));
      add(licence, str(m, "licenseName"));
      add(licence, str(m, "otherLicenseUrl"));
    }
    if (e.contains("VRMC_vrm") && e["VRMC_vrm"].is_object() && e["VRMC_vrm"].contains("meta")) {
      const json& m = e["VRMC_vrm"]["meta"];
      add(credits, str(m, "name"));
      if (m.is_object() && m.contains("authors") && m["authors"].is_array())
        for (const auto& a : m["authors"])
          if (a.is_string() && a.get_ref<const std::string&>().size() <= kMaxPackStringBytes)
            add(credits, a.get<std::string>());
      add(credits, str(m, "copyrightInformation"));
      add(licence, str(m, "licenseUrl"));
    }
  }
  log += "licence: " + (licence.empty() ? std::string("(none in the file: fill it in)") : licence) +
         "\ncredits: " + (credits.empty() ? std::string("(none in the file: fill it in)") : credits) +
         "\n";
}

}  // namespace

const char* character_source_kind_name(CharacterSourceKind kind) {
  return kSourceKindNames[static_cast<std::size_t>(kind)];
}

CharacterSourceKind character_source_kind(std::string_view which) {
  if (which.empty()) return CharacterSourceKind::Default;
  if (which == "ict") return CharacterSourceKind::Ict;
  if (which == "builtin") return CharacterSourceKind::Builtin;
  if (ends_with_ci(which, ".gltf") || ends_with_ci(which, ".glb") || ends_with_ci(which, ".vrm"))
    return CharacterSourceKind::Glb;
  return CharacterSourceKind::Pack;
}

PackImportResult import_character_pack(const fs::path& gltfFile, const fs::path& folder) {
  PackImportResult r;
  const std::string file = gltfFile.string();
  if (!ends_with_ci(file, ".glb") && !ends_with_ci(file, ".gltf") && !ends_with_ci(file, ".vrm")) {
    r.error = file + ": import takes a .glb, .gltf or .vrm file";
    return r;
  }
  std::string error;
  auto c = load_gltf(gltfFile, &error);
  if (!c) {
    r.error = error;
    return r;
  }
  const auto hash = file_hash(gltfFile);
  if (!hash) {
    r.error = file + ": cannot be read";
    return r;
  }
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec || !fs::is_directory(folder, ec)) {
    r.error = folder.string() + ": cannot create the folder";
    return r;
  }
  const std::uint64_t key = pack_key(*hash);
  if (!save_character_cache(*c, folder / kPackCache, key, &error)) {
    r.error = error;
    return r;
  }
  r.log += "wrote " + (folder / kPackCache).string() + "\n";
  std::string licence, credits;
  read_gltf_credits(gltfFile, licence, credits, r.log);

  // Field order kept as written here, for the person who edits the file.
  using ordered = nlohmann::ordered_json;
  ordered materials = ordered::object();
  for (const auto& m : c->materials)
    if (!m.name.empty()) materials[m.name] = gltf_detail::kind_name(m.kind);
  ordered manifest = {
      {"format", kPackFormat},
      {"version", kPackFormatVersion},
      {"name", c->name},
      {"source", {{"file", gltfFile.filename().string()}, {"hash", "fnv1a64:" + hex64(*hash)}}},
      {"cacheKey", hex64(key)},
      {"licence", licence},
      {"credits", credits},
      {"materials", materials},
      {"auMapping", nullptr},
      {"camera", {{"target", nullptr}, {"distance", nullptr}}},
      {"landmarks", ordered::object()},
  };
  const fs::path out = folder / kPackManifest;
  const fs::path tmp = folder / (std::string(kPackManifest) + ".tmp");
  {
    std::ofstream o(tmp, std::ios::trunc);
    o << manifest.dump(2, ' ', false, ordered::error_handler_t::replace) << '\n';
    if (!o) {
      r.error = tmp.string() + ": cannot be written";
      return r;
    }
  }
  fs::rename(tmp, out, ec);
  if (ec) {
    r.error = out.string() + ": cannot be written";
    return r;
  }
  r.log += "wrote " + out.string() + " (" + std::to_string(c->materials.size()) + " materials, " +
           std::to_string(c->expressions.size()) + " morph targets)\n";
  r.ok = true;
  return r;
}

std::optional<CharacterPack> load_character_pack(const fs::path& folder, std::string* log) {
  auto fail = [&](const std::string& why) -> std::optional<CharacterPack> {
    if (log) *log += "character pack " + folder.string() + ": " + why + "\n";
    return std::nullopt;
  };
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return fail("not a folder");
  std::string text, why;
  if (!read_bounded(folder / kPackManifest, kMaxPackManifestBytes, text, why)) return fail(why);
  const auto* p = reinterpret_cast<const unsigned char*>(text.data());
  if (gltf_detail::json_depth(p, text.size(), kMaxPackJsonDepth) > kMaxPackJsonDepth)
    return fail(std::string(kPackManifest) + ": nested deeper than kMaxPackJsonDepth (" +
                std::to_string(kMaxPackJsonDepth) + ")");
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) return fail(std::string(kPackManifest) + ": not valid JSON");
  if (!j.is_object()) return fail(std::string(kPackManifest) + ": must be a JSON object");

  Fields f;
  std::string format;
  if (!f.string(j, "format", format, true)) return fail(f.why);
  if (format != kPackFormat) return fail(std::string(kPackManifest) + ": format is not " + kPackFormat);
  if (!j.contains("version") || !j["version"].is_number_integer() ||
      j["version"].get<long long>() != kPackFormatVersion)
    return fail(std::string(kPackManifest) + ": version must be " + std::to_string(kPackFormatVersion));

  CharacterPack pack;
  pack.folder = folder;
  std::string name, keyText;
  if (!f.string(j, "name", name) || !f.string(j, "cacheKey", keyText, true) ||
      !f.string(j, "licence", pack.licence) || !f.string(j, "credits", pack.credits))
    return fail(f.why);
  const auto key = parse_hex64(keyText);
  if (!key) return fail(std::string(kPackManifest) + ": cacheKey: must be 16 hex digits");
  if (j.contains("source")) {
    const json& s = j["source"];
    if (!s.is_object()) return fail(std::string(kPackManifest) + ": source: must be an object");
    if (!f.string(s, "file", pack.sourceFile) || !f.string(s, "hash", pack.sourceHash))
      return fail(f.why);
  }
  // Kinds by material name, checked before the character is read.
  std::vector<std::pair<std::string, MaterialKind>> kinds;
  std::string auMapping;  // checked here, parsed again by default_au_mapping
  if (j.contains("materials")) {
    const json& m = j["materials"];
    if (!m.is_object()) return fail(std::string(kPackManifest) + ": materials: must be an object");
    if (m.size() > kMaxPackMaterials)
      return fail(std::string(kPackManifest) + ": materials: more than kMaxPackMaterials (" +
                  std::to_string(kMaxPackMaterials) + ")");
    for (const auto& [matName, kindJson] : m.items()) {
      if (!kindJson.is_string())
        return fail(std::string(kPackManifest) + ": materials: '" + matName + "' must be a kind name");
      const auto kind = kind_from_name(kindJson.get<std::string>());
      if (!kind)
        return fail(std::string(kPackManifest) + ": materials: '" + matName + "': unknown kind '" +
                    kindJson.get<std::string>() + "'");
      kinds.emplace_back(matName, *kind);
    }
  }
  if (j.contains("auMapping") && !j["auMapping"].is_null()) {
    const json& a = j["auMapping"];
    std::string mappingText, error;
    if (a.is_string()) {
      const std::string rel = a.get<std::string>();
      if (rel.size() > kMaxPackStringBytes) return fail(std::string(kPackManifest) + ": auMapping: path too long");
      const auto file = confined(folder, rel, why);
      if (!file) return fail(std::string(kPackManifest) + ": auMapping: " + why);
      if (!read_bounded(*file, kMaxPackMappingBytes, mappingText, why)) return fail("auMapping: " + why);
    } else if (a.is_object()) {
      mappingText = a.dump();
    } else {
      return fail(std::string(kPackManifest) +
                  ": auMapping: must be null, a path in the pack or a mapping object");
    }
    if (!parse_au_mapping(mappingText, &error))
      return fail(std::string(kPackManifest) + ": auMapping: " + error);
    auMapping = std::move(mappingText);
  }
  if (j.contains("camera") && !j["camera"].is_null()) {
    const json& cam = j["camera"];
    if (!cam.is_object()) return fail(std::string(kPackManifest) + ": camera: must be an object");
    if (cam.contains("target") && !cam["target"].is_null()) {
      const json& t = cam["target"];
      if (!t.is_array() || t.size() != 3 || !t[0].is_number() || !t[1].is_number() ||
          !t[2].is_number())
        return fail(std::string(kPackManifest) + ": camera.target: must be [x, y, z] in metres");
      const glm::vec3 v(t[0].get<float>(), t[1].get<float>(), t[2].get<float>());
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z))
        return fail(std::string(kPackManifest) + ": camera.target: must be finite");
      pack.cameraTarget = v;
    }
    if (cam.contains("distance") && !cam["distance"].is_null()) {
      const json& d = cam["distance"];
      if (!d.is_number() || !(d.get<double>() > 0.0) || !(d.get<double>() <= 100.0))
        return fail(std::string(kPackManifest) + ": camera.distance: must be metres in (0, 100]");
      pack.cameraDistance = d.get<float>();
    }
  }
  // Reserved for the anatomy's landmarks: an object when present.
  if (j.contains("landmarks") && !j["landmarks"].is_null() && !j["landmarks"].is_object())
    return fail(std::string(kPackManifest) + ": landmarks: must be an object");

  std::string error;
  auto c = load_character_cache(folder / kPackCache, *key, &error);
  if (!c)
    return fail(std::string(kPackCache) + ": " + error +
                " (import the avatar again: vagus-character import FILE --out " + folder.string() + ")");
  if (!name.empty()) c->name = name;
  c->source = folder.string();
  c->auMapping = std::move(auMapping);
  for (auto& m : c->materials)
    for (const auto& [matName, kind] : kinds)
      if (m.name == matName) m.kind = kind;
  pack.character = std::move(*c);
  if (log)
    *log += "character: " + pack.character.name + " (pack) from " + folder.string() +
            (pack.sourceFile.empty() ? std::string() : ", imported from " + pack.sourceFile) + "\n";
  return pack;
}

}  // namespace vagus
