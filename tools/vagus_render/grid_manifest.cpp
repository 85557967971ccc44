// vagus_grid, records: manifests (CSV) and their merge, SHA-256 checksums, item files.
#include "grid.h"
#include "grid_detail.h"

#include <algorithm>
#include <array>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>
#include <openssl/evp.h>

#include "vagus/expressions.h"
#include "vagus/sidecar.h"

namespace vagus::grid {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using detail::autonomic_kind;
using detail::kind_name;
using detail::num;
using detail::read_text;
using detail::small_number;
using detail::write_text_atomic;

}  // namespace

// ---- manifests ----

const std::vector<std::string>& manifest_columns() {
  static const std::vector<std::string> columns = {
      "index", "id", "grid", "grid_items", "emotion", "intensity", "autonomic", "autonomic_kind",
      "sympathetic", "parasympathetic", "identity", "identity_kind", "identity_seed",
      "identity_sigma", "identity_weights", "melanin", "view", "yaw_deg", "pitch_deg", "zoom",
      "light", "luminance", "exposure", "key_intensity", "scene_exposure", "light_preset", "hair", "seed", "still_time",
      "video_duration", "width", "height", "fps", "character", "bml", "png", "png_bytes",
      "png_sha256", "mp4", "mp4_bytes", "mp4_sha256", "status", "error"};
  return columns;
}

const char* status_name(ItemResult::Status s) {
  switch (s) {
    case ItemResult::Status::Rendered: return "rendered";
    case ItemResult::Status::Existing: return "existing";
    case ItemResult::Status::Failed: return "failed";
    case ItemResult::Status::Planned: break;
  }
  return "planned";
}

ManifestRow manifest_row(const Grid& g, std::size_t gridItems, const Item& item, const ItemResult& res) {
  const ItemFiles files = item_files(g, item);
  // The tones the item asks for: the bundle's (scaled, maybe swapped), explicit ones, or none.
  std::string s, p;
  if (!item.autonomic.mode) {
    s = num(item.autonomic.sympathetic);
    p = num(item.autonomic.parasympathetic);
  } else if (*item.autonomic.mode != AnsMode::None && item.emotion != "neutral") {
    static const ExpressionLibrary library = ExpressionLibrary::with_builtin();
    const AnsMode mode = *item.autonomic.mode;
    std::optional<ExpressionValue> v;
    for (const auto& b : g.userBundles)
      if (b.name == item.emotion) v = evaluate_bundle(b, item.intensity, mode);
    if (!v) v = library.evaluate(item.emotion, item.intensity, mode);
    if (v) {
      s = num(v->sympathetic);
      p = num(v->parasympathetic);
    }
  }
  std::string weights;
  for (float w : item.identity.weights) weights += (weights.empty() ? "" : ";") + num(w);
  auto file_cols = [](const std::optional<FileRecord>& f, const std::string& name, bool wanted) {
    if (!wanted) return std::array<std::string, 3>{"", "", ""};
    if (!f) return std::array<std::string, 3>{name, "", ""};
    return std::array<std::string, 3>{f->name, std::to_string(f->bytes), f->sha256};
  };
  const auto png = file_cols(res.png, files.png, g.still);
  const auto mp4 = file_cols(res.mp4, files.mp4, g.video);
  return {std::to_string(item.index),
          item.id,
          g.name,
          std::to_string(gridItems),
          item.emotion,
          num(item.intensity),
          item.autonomic.name,
          autonomic_kind(item.autonomic),
          s,
          p,
          item.identity.name,
          kind_name(item.identity.kind),
          item.identity.kind == Identity::Kind::Random ? std::to_string(item.identity.seed) : "",
          item.identity.kind == Identity::Kind::Random ? num(item.identity.sigma) : "",
          weights,
          item.identity.melanin >= 0 ? num(item.identity.melanin) : "",
          item.view.name,
          num(item.view.yawDegrees),
          num(item.view.pitchDegrees),
          num(item.view.zoom),
          item.light.name,
          num(item.light.luminance),
          item.light.exposure > 0 ? num(item.light.exposure) : "",
          item.light.keyIntensity > 0 ? num(item.light.keyIntensity) : "",
          item.light.sceneExposure ? "true" : "false",
          light_preset_name(item.light.preset),
          hair_style_name(item.hair),
          std::to_string(item.seed),
          g.still ? num(g.stillTime) : "",
          g.video ? num(g.videoDuration) : "",
          std::to_string(g.width),
          std::to_string(g.height),
          num(g.frameRate),
          g.character,
          files.bml,
          png[0], png[1], png[2],
          mp4[0], mp4[1], mp4[2],
          status_name(res.status),
          res.error};
}

std::string format_csv(const std::vector<std::string>& header, const std::vector<ManifestRow>& rows) {
  std::string out;
  auto line = [&](const std::vector<std::string>& fields) {
    for (std::size_t i = 0; i < fields.size(); ++i) {
      if (i) out += ',';
      const std::string& f = fields[i];
      if (f.find_first_of(",\"\r\n") == std::string::npos) {
        out += f;
        continue;
      }
      out += '"';
      for (char c : f) {
        if (c == '"') out += '"';
        out += c;
      }
      out += '"';
    }
    out += '\n';
  };
  line(header);
  for (const auto& r : rows) line(r);
  return out;
}

bool parse_csv(std::string_view text, std::vector<std::string>& header,
               std::vector<ManifestRow>& rows, std::string& error) {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> record;
  std::string field;
  bool quoted = false, fieldStarted = false;
  int line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        if (c == '\n') ++line;
        field += c;
      }
      continue;
    }
    if (c == '"') {
      if (fieldStarted && !field.empty()) {
        error = "line " + std::to_string(line) + ": quote inside an unquoted field";
        return false;
      }
      quoted = fieldStarted = true;
    } else if (c == ',') {
      record.push_back(std::move(field));
      field.clear();
      fieldStarted = false;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      record.push_back(std::move(field));
      field.clear();
      fieldStarted = false;
      records.push_back(std::move(record));
      record.clear();
      ++line;
    } else {
      field += c;
      fieldStarted = true;
    }
  }
  if (quoted) {
    error = "line " + std::to_string(line) + ": unterminated quoted field";
    return false;
  }
  if (fieldStarted || !record.empty()) {
    record.push_back(std::move(field));
    records.push_back(std::move(record));
  }
  if (records.empty()) {
    error = "empty file (no header)";
    return false;
  }
  header = std::move(records.front());
  rows.clear();
  for (std::size_t r = 1; r < records.size(); ++r) {
    if (records[r].size() != header.size()) {
      error = "row " + std::to_string(r) + " has " + std::to_string(records[r].size()) +
              " fields, the header " + std::to_string(header.size());
      return false;
    }
    rows.push_back(std::move(records[r]));
  }
  return true;
}

namespace detail {

bool write_text_atomic(const fs::path& file, const std::string& text, std::string& error) {
  fs::path tmp = file;
  tmp += ".part";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out) {
      error = "cannot write " + tmp.string();
      return false;
    }
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    error = "cannot rename to " + file.string() + ": " + ec.message();
    fs::remove(tmp, ec);
    return false;
  }
  return true;
}

std::optional<std::string> read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace detail

namespace {

std::size_t column(const std::string& name) {
  const auto& c = manifest_columns();
  return static_cast<std::size_t>(std::find(c.begin(), c.end(), name) - c.begin());
}

}  // namespace

std::optional<std::size_t> merge_manifests(const std::filesystem::path& dir, std::string& error) {
  std::map<int, std::map<int, fs::path>> byCount;  // N -> i -> file
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    // manifest-<i>-of-<N>.csv
    const std::string name = e.path().filename().string();
    const std::string_view prefix = "manifest-", suffix = ".csv", of = "-of-";
    if (name.size() <= prefix.size() + suffix.size() || name.compare(0, prefix.size(), prefix) != 0 ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const std::string_view middle =
        std::string_view(name).substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    const auto at = middle.find(of);
    if (at == std::string_view::npos) continue;
    const auto i = small_number(middle.substr(0, at)), n = small_number(middle.substr(at + of.size()));
    if (i && n) byCount[*n][*i] = e.path();
  }
  if (ec) {
    error = "cannot list " + dir.string() + ": " + ec.message();
    return std::nullopt;
  }
  if (byCount.empty()) {
    error = "no manifest-<i>-of-<N>.csv in " + dir.string();
    return std::nullopt;
  }
  if (byCount.size() > 1) {
    error = "shard manifests of different shard counts in " + dir.string() + " (";
    for (const auto& [n, files] : byCount) error += " " + std::to_string(n);
    error += " ): remove the stale ones";
    return std::nullopt;
  }
  const int count = byCount.begin()->first;
  const auto& files = byCount.begin()->second;
  for (int i = 1; i <= count; ++i)
    if (!files.count(i)) {
      error = "shard " + std::to_string(i) + " of " + std::to_string(count) + " is missing (" +
              manifest_name({i, count}) + ")";
      return std::nullopt;
    }
  if (files.rbegin()->first > count) {
    error = "manifest-" + std::to_string(files.rbegin()->first) + "-of-" + std::to_string(count) +
            ".csv: shard index beyond the count";
    return std::nullopt;
  }
  std::map<std::size_t, ManifestRow> rows;
  std::set<std::string> ids;
  std::string gridItems;
  const std::size_t cIndex = column("index"), cId = column("id"), cItems = column("grid_items");
  for (const auto& [i, file] : files) {
    auto text = read_text(file);
    if (!text) {
      error = "cannot read " + file.string();
      return std::nullopt;
    }
    std::vector<std::string> header;
    std::vector<ManifestRow> shardRows;
    if (!parse_csv(*text, header, shardRows, error)) {
      error = file.filename().string() + ": " + error;
      return std::nullopt;
    }
    if (header != manifest_columns()) {
      error = file.filename().string() + ": not a vagus grid manifest (other columns)";
      return std::nullopt;
    }
    for (const auto& r : shardRows) {
      char* end = nullptr;
      const unsigned long long k = std::strtoull(r[cIndex].c_str(), &end, 10);
      if (r[cIndex].empty() || *end != '\0') {
        error = file.filename().string() + ": bad index '" + r[cIndex] + "'";
        return std::nullopt;
      }
      if (!in_shard(static_cast<std::size_t>(k), {i, count})) {
        error = file.filename().string() + ": item " + r[cIndex] + " does not belong to shard " +
                std::to_string(i) + " of " + std::to_string(count);
        return std::nullopt;
      }
      if (gridItems.empty()) gridItems = r[cItems];
      if (r[cItems] != gridItems) {
        error = file.filename().string() + ": rows of different grids (grid_items " + r[cItems] +
                " vs " + gridItems + ")";
        return std::nullopt;
      }
      if (!ids.insert(r[cId]).second || !rows.emplace(static_cast<std::size_t>(k), r).second) {
        error = file.filename().string() + ": item " + r[cIndex] + " (" + r[cId] + ") listed twice";
        return std::nullopt;
      }
    }
  }
  const std::size_t expected = gridItems.empty() ? 0 : std::stoull(gridItems);
  if (rows.size() != expected || (!rows.empty() && rows.rbegin()->first + 1 != expected)) {
    error = "the shards hold " + std::to_string(rows.size()) + " items of a grid of " +
            std::to_string(expected) + ": a shard ran with another grid or was cut short";
    return std::nullopt;
  }
  std::vector<ManifestRow> ordered;
  for (auto& [k, r] : rows) ordered.push_back(std::move(r));
  if (!write_text_atomic(dir / "manifest.csv", format_csv(manifest_columns(), ordered), error))
    return std::nullopt;
  return ordered.size();
}

// ---- SHA-256 (OpenSSL libcrypto, EVP) ----

namespace {

// One EVP digest context: released on every path, so a failed read leaks nothing.
class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new()) {
    ok_ = ctx_ != nullptr && EVP_DigestInit_ex(ctx_, EVP_sha256(), nullptr) == 1;
  }
  ~Sha256() { EVP_MD_CTX_free(ctx_); }
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(const void* p, std::size_t n) {
    if (ok_ && n > 0) ok_ = EVP_DigestUpdate(ctx_, p, n) == 1;
  }
  std::optional<std::string> hex() {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int size = 0;
    if (!ok_ || EVP_DigestFinal_ex(ctx_, digest, &size) != 1) return std::nullopt;
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string out;
    out.reserve(2 * size);
    for (unsigned int i = 0; i < size; ++i) {
      out += kDigits[digest[i] >> 4];
      out += kDigits[digest[i] & 15];
    }
    return out;
  }

 private:
  EVP_MD_CTX* ctx_;
  bool ok_ = false;
};

}  // namespace

std::string sha256_hex(const void* data, std::size_t bytes) {
  Sha256 s;
  s.update(data, bytes);
  // libcrypto fails only when it cannot allocate its context: no digest to give.
  return s.hex().value_or(std::string());
}

std::optional<std::string> sha256_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  Sha256 s;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    s.update(buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) return std::nullopt;
  return s.hex();
}

// ---- files and records ----

ItemFiles item_files(const Grid& g, const Item& item) {
  ItemFiles f;
  f.bml = item.id + ".bml";
  if (g.still) {
    f.png = item.id + ".png";
    f.stillSidecar = item.id + ".json";
  }
  if (g.video) {
    f.mp4 = item.id + ".mp4";
    f.videoSidecar = item.id + ".video.json";
  }
  f.record = item.id + ".item.json";
  return f;
}

bool item_complete(const std::filesystem::path& dir, const Grid& g, const Item& item, ItemResult& result) {
  const ItemFiles files = item_files(g, item);
  auto text = read_text(dir / files.record);
  if (!text) return false;
  json rec = json::parse(*text, nullptr, false);
  if (rec.is_discarded() || !rec.is_object() || rec.value("format", "") != kItemRecordFormat ||
      rec.value("id", "") != item.id || !rec.contains("files") || !rec["files"].is_array())
    return false;
  std::map<std::string, FileRecord> listed;
  for (const auto& f : rec["files"]) {
    if (!f.is_object() || !f.contains("name") || !f["name"].is_string() || !f.contains("bytes") ||
        !f["bytes"].is_number_unsigned() || !f.contains("sha256") || !f["sha256"].is_string())
      return false;
    FileRecord r{f["name"].get<std::string>(), f["bytes"].get<std::uint64_t>(), f["sha256"].get<std::string>()};
    std::error_code ec;
    const auto size = fs::file_size(dir / r.name, ec);
    if (ec || size != r.bytes) return false;
    listed[r.name] = r;
  }
  // Every file this grid asks of the item must be listed (a grid that added video since).
  for (const std::string* name : {&files.bml, &files.png, &files.stillSidecar, &files.mp4, &files.videoSidecar})
    if (!name->empty() && !listed.count(*name)) return false;
  result = {};
  result.status = ItemResult::Status::Existing;
  if (!files.png.empty()) result.png = listed[files.png];
  if (!files.mp4.empty()) result.mp4 = listed[files.mp4];
  return true;
}

}  // namespace vagus::grid
