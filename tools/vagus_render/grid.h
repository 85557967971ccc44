// Stimulus sets ("grids"): a JSON or YAML file crossing emotions, intensities, autonomic conditions,
// identities, camera views, lights, hair and seeds; every combination is one item with a stable id
// and a generated BML document, rendered with one reused renderer into stills and/or videos,
// sidecars and a manifest (docs/STIMULI.md).
//
//   vagus::grid::GridReadResult r = vagus::grid::load_grid("figure6.json");
//   if (!r.grid) for (auto& e : r.errors) log(e);
//   std::vector<vagus::grid::Item> items = vagus::grid::expand(*r.grid);
//   std::string bml = vagus::grid::item_bml(*r.grid, items[0]);
//   vagus::grid::RunOptions run{.out = "stimuli", .shard = {1, 4}};
//   int status = vagus::grid::run_grid(*r.grid, run);   // writes manifest-1-of-4.csv
//
// Parsing, expansion, ids, BML, shards and manifests are pure and need no GL; run_grid and
// StimulusRenderer draw through vagus_renderer.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/expressions.h"
#include "vagus/renderer.h"

namespace vagus::grid {

inline constexpr const char* kGridFormat = "vagus-grid";
inline constexpr int kGridVersion = 1;
inline constexpr const char* kItemRecordFormat = "vagus-grid-item";

// Limits, so that a mistaken grid (an axis of thousands) is refused instead of filling a disk.
inline constexpr std::size_t kMaxGridFileBytes = 4u << 20;
inline constexpr std::size_t kMaxGridItems = 100000;
inline constexpr std::size_t kMaxAxisValues = 1000;
inline constexpr int kMaxShards = 10000;
inline constexpr std::size_t kMaxIdentityWeights = 1000;

// Defaults of the grid file's fields (docs/STIMULI.md lists every one).
inline constexpr double kDefaultStillTime = 30.0;   // s: every autonomic sign has settled
inline constexpr double kDefaultAttack = 1.0;       // s from start to the expression's peak
inline constexpr double kDefaultFrameRate = 30.0;
inline constexpr int kDefaultSize = 1024;           // square frames
inline constexpr float kDefaultLuminance = 100.0f;  // cd/m2, the realizer's default
inline constexpr int kDefaultCrf = 18;
// The last time any item can be rendered at: vagus-render's limit of virtual time.
inline constexpr double kMaxItemTime = 600.0;

// How the autonomic signs accompany the expression.
struct Autonomic {
  std::string name;  // "consistent", "inconsistent", "none" or the given name
  // How the bundle's tones go with its AUs; empty: the explicit tones below instead.
  std::optional<AnsMode> mode = AnsMode::Consistent;
  float sympathetic = 0.0f;  // explicit tones only, 0..100
  float parasympathetic = 0.0f;
};

struct Identity {
  enum class Kind { Mean, Random, Weights };
  std::string name;                // "mean", or the given / generated name
  Kind kind = Kind::Mean;
  std::uint64_t seed = 0;          // Random: random_identity's seed; also the skin map seed
  float sigma = 1.0f;              // Random: standard deviation of each mode's weight
  std::vector<float> weights;      // Weights: the PCA weights themselves
  float melanin = -1.0f;           // 0..1; negative: the renderer's default (0.3)
};

struct View {
  std::string name;                // "front", "three-quarter", "profile" or the given name
  float yawDegrees = 0.0f;         // camera orbit to the character's left
  float pitchDegrees = 0.0f;       // camera orbit upward (looking down on the face)
  float zoom = 1.0f;               // > 1: closer
};

struct Light {
  std::string name;                // the given name, or "L<luminance>"
  float luminance = kDefaultLuminance;  // cd/m2, vg:light (the pupillary light reflex)
  float exposure = 0.0f;           // LightRig::exposure; 0: the renderer's default (1)
  float keyIntensity = 0.0f;       // LightRig::keyIntensity; 0: default (2.4)
  bool sceneExposure = false;      // LightRig::useSceneLuminance: the image darkens with it
  LightPreset preset = LightPreset::Studio;  // LightRig::preset
};

struct Grid {
  std::string name = "grid";
  std::string description;
  std::string file;                // where it was read from

  // User expression-bundle directories ("expressions", relative to the grid file), read
  // after the built-in bundles; a later one wins a name.
  std::vector<std::string> expressionDirectories;
  // The user bundles the emotions axis names (not the built-in ones), as read: their AUs and
  // tones are part of each item's parameters, so editing a bundle changes its items' ids.
  std::vector<ExpressionBundle> userBundles;

  // The axes, crossed in this order (the last varies fastest).
  std::vector<std::string> emotions{"neutral"};  // bundle names, or "neutral"
  std::vector<float> intensities{1.0f};          // vg:emotion amount, 0..1
  std::vector<Autonomic> autonomic;              // default: consistent
  std::vector<Identity> identities;              // default: mean
  std::vector<View> views;                       // default: front
  std::vector<Light> lights;                     // default: 100 cd/m2
  std::vector<HairStyle> hair{HairStyle::Short};  // scalp hair: short, none
  std::vector<std::uint64_t> seeds{1};

  // What each item becomes.
  bool still = true;
  double stillTime = kDefaultStillTime;
  bool video = false;
  double videoDuration = 0.0;      // seconds, > 0 when video
  int width = kDefaultSize, height = kDefaultSize;
  double frameRate = kDefaultFrameRate;
  int samples = 0;                 // MSAA; 0: the renderer's default
  bool fxaa = true;
  Quality quality = Quality::Still;  // /output/quality: "still" (the default) or "live"
  int crf = kDefaultCrf;
  std::string character;           // "", "ict", "builtin", a .gltf/.glb file or a pack folder

  // The performance.
  double attack = kDefaultAttack;  // start -> attackPeak of the emotion
  bool blinks = false;             // false: vg:blinkRate="0", open eyes on every still
  std::string gaze = "camera";     // gazeShift target; "" leaves the gaze alone
};

struct GridReadResult {
  std::optional<Grid> grid;
  // "file: /pointer: message" (JSON), "file:line: /pointer: message" (YAML), "file:line: not
  // JSON|YAML: ..." for syntax errors; empty when grid is set.
  std::vector<std::string> errors;
};

// The syntax a grid file is written in. YAML is converted into the same JSON tree and then
// read by the same validator, so a grid means the same in either syntax.
enum class GridSyntax {
  Auto,  // by the file name: Yaml for ".yaml" / ".yml" (any case), else Json
  Json,
  Yaml,
};
// Json or Yaml for a file name (never Auto).
GridSyntax grid_syntax_of(const std::string& file);

// Limits of a YAML grid beyond kMaxGridFileBytes. yaml-cpp keeps an alias as a second reference
// to the anchored node, and reading the tree expands it into a copy: a few lines of nested
// aliases (an "alias bomb") would expand to billions of nodes. Counted as expanded, so the
// limit bounds the time and memory of reading whatever the file holds.
inline constexpr std::size_t kMaxYamlNodes = 1u << 20;  // keys and values, aliases expanded
inline constexpr int kMaxYamlDepth = 64;                // nested collections (a grid needs 4)

// Reads a grid (format "vagus-grid", version 1). Every problem is collected, never thrown:
// unknown fields, wrong types, out-of-range values, unknown emotions (the known names are
// listed), empty axes, too many items; for YAML also syntax errors, duplicate keys,
// unsupported tags and the limits above. YAML errors carry the line of the node concerned.
GridReadResult parse_grid(std::string_view text, const std::string& file = "grid.json",
                          GridSyntax syntax = GridSyntax::Auto);
// Reads the file in the syntax its name says (grid_syntax_of).
GridReadResult load_grid(const std::filesystem::path& file);

struct Item {
  std::size_t index = 0;           // position in the full expansion
  std::string id;                  // slug + "_" + hash: stable while its parameters are
  std::string emotion;
  float intensity = 1.0f;
  Autonomic autonomic;
  Identity identity;
  View view;
  Light light;
  HairStyle hair = HairStyle::Short;
  std::uint64_t seed = 1;
};

// Every combination, in axis order. "neutral" takes one intensity (0) and autonomic
// conditions that drive no tones collapse with it, so no two items render the same thing.
// Nothing when the grid would make more than kMaxGridItems (parse_grid refuses such a grid).
std::vector<Item> expand(const Grid& grid);
// How many items expand() makes, counted from the axis sizes without making them (saturating
// at UINT64_MAX).
std::uint64_t item_count(const Grid& grid);

// The parameters that make an item's files: its axes and every grid-wide render setting,
// as canonical JSON (sorted keys). The id's hash is taken over this text.
std::string item_parameters(const Grid& grid, const Item& item);
// FNV-1a, 64 bits.
std::uint64_t fnv1a64(std::string_view text);

// The BML document of an item (vg:emotion, vg:ansShift, vg:light, gazeShift).
std::string item_bml(const Grid& grid, const Item& item);

// The time the performance must last to: the still and the end of the video.
double item_hold_time(const Grid& grid);

// The identity weights an item renders with for a character with `modes` identity modes.
std::vector<float> identity_weights(const Identity& identity, std::size_t modes);

// The camera of a view: the front preset orbited by yaw and pitch about its target, then
// moved `zoom` times closer.
Camera view_camera(const View& view, const Character& character, float aspect);

// ---- shards ----

struct Shard {
  int index = 1;  // 1-based
  int count = 1;
};
// "i/N" with 1 <= i <= N <= kMaxShards.
std::optional<Shard> parse_shard(std::string_view text);
// Item index k belongs to shard i of N when k mod N == i - 1: a deterministic partition.
inline bool in_shard(std::size_t itemIndex, const Shard& shard) {
  return itemIndex % static_cast<std::size_t>(shard.count) ==
         static_cast<std::size_t>(shard.index - 1);
}
// "manifest.csv" for 1/1, else "manifest-<i>-of-<N>.csv".
std::string manifest_name(const Shard& shard);

// ---- manifests ----

// The manifest's columns, in order (docs/STIMULI.md).
const std::vector<std::string>& manifest_columns();

// One row per item, values in manifest_columns() order.
using ManifestRow = std::vector<std::string>;

struct FileRecord {
  std::string name;                // file name inside the output directory
  std::uint64_t bytes = 0;
  std::string sha256;              // lower-case hex
};

struct ItemResult {
  enum class Status { Rendered, Existing, Failed, Planned };
  Status status = Status::Planned;
  std::string error;
  std::optional<FileRecord> png, mp4;
};
const char* status_name(ItemResult::Status s);  // "rendered", "existing", "failed", "planned"

ManifestRow manifest_row(const Grid& grid, std::size_t gridItems, const Item& item,
                         const ItemResult& result);

// RFC 4180 CSV: a header line then one line per row, fields quoted when they need it.
std::string format_csv(const std::vector<std::string>& header, const std::vector<ManifestRow>& rows);
// false (and why) for malformed CSV or rows of another width than the header.
bool parse_csv(std::string_view text, std::vector<std::string>& header,
               std::vector<ManifestRow>& rows, std::string& error);

// Joins DIR/manifest-<i>-of-<N>.csv (every i of one N) into DIR/manifest.csv, by item index.
// Refuses missing or duplicated shards, other headers, duplicated ids, and a union that is
// not the whole grid (grid_items). Returns the number of rows written, or nullopt and why.
std::optional<std::size_t> merge_manifests(const std::filesystem::path& dir, std::string& error);

// ---- checksums ----

std::string sha256_hex(const void* data, std::size_t bytes);
std::optional<std::string> sha256_file(const std::filesystem::path& file);

// ---- rendering ----

// The files of an item inside the output directory.
struct ItemFiles {
  std::string bml, png, stillSidecar, mp4, videoSidecar, record;
};
ItemFiles item_files(const Grid& grid, const Item& item);

// True when the item's record (written last, by rename) exists, names this item and every
// file it lists is there with the recorded size; fills `result` from the record.
bool item_complete(const std::filesystem::path& dir, const Grid& grid, const Item& item,
                   ItemResult& result);

// One renderer for a whole grid (start-up once), drawing item after item.
class StimulusRenderer {
 public:
  // nullptr and why when the character or the renderer cannot be made.
  static std::unique_ptr<StimulusRenderer> create(const Grid& grid, DevicePreference device,
                                                  std::string& error);
  ~StimulusRenderer();

  // Renders the item into dir (BML, PNG and/or MP4, sidecars, then the record).
  ItemResult render(const Item& item, const std::filesystem::path& dir);

  Renderer& renderer();
  const RendererInfo& info() const;

 private:
  struct Impl;
  explicit StimulusRenderer(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

struct RunOptions {
  std::filesystem::path out;
  Shard shard;
  bool dryRun = false;             // list what would be done; write nothing
  DevicePreference device = DevicePreference::Default;
  bool quiet = false;
};

// Renders the grid's items of one shard into options.out, skipping complete ones, and writes
// the shard's manifest. 0 when every item is rendered or existing, 1 when one failed, 2 for
// a usage problem.
int run_grid(const Grid& grid, const RunOptions& options);

}  // namespace vagus::grid
