// Stimulus grids without GL: parsing, expansion, ids, generated BML, shards, manifests.
#include "vagus_paths.h"  // generated: where the tree lies
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include <pugixml.hpp>

#include "grid.h"
#include "temp_dir.h"
#include "vagus/bml/ast.h"
#include "vagus/character_io.h"
#include "vagus/realizer.h"

namespace vagus::grid {
namespace {

namespace fs = std::filesystem;

const fs::path kExamples = fs::path(VAGUS_SOURCE_DIR) / "examples" / "grids";

Grid parse_ok(const std::string& text) {
  GridReadResult r = parse_grid(text, "test.json");
  for (const auto& e : r.errors) ADD_FAILURE() << e;
  EXPECT_TRUE(r.grid.has_value());
  return r.grid ? *r.grid : Grid{};
}

// The errors of a grid that must fail, joined (so a test can look for a phrase).
std::string parse_errors(const std::string& text) {
  GridReadResult r = parse_grid(text, "bad.json");
  EXPECT_FALSE(r.grid.has_value()) << text;
  std::string all;
  for (const auto& e : r.errors) all += e + "\n";
  return all;
}

std::string header(const std::string& body) {
  return R"({"format": "vagus-grid", "version": 1)" + std::string(body.empty() ? "" : ", ") + body + "}";
}

TEST(GridParse, DefaultsOfAMinimalGrid) {
  const Grid g = parse_ok(header(""));
  EXPECT_EQ(g.emotions, std::vector<std::string>{"neutral"});
  ASSERT_EQ(g.autonomic.size(), 1u);
  EXPECT_EQ(g.autonomic[0].mode, AnsMode::Consistent);
  ASSERT_EQ(g.identities.size(), 1u);
  EXPECT_EQ(g.identities[0].kind, Identity::Kind::Mean);
  ASSERT_EQ(g.views.size(), 1u);
  EXPECT_EQ(g.views[0].name, "front");
  ASSERT_EQ(g.lights.size(), 1u);
  EXPECT_EQ(g.lights[0].luminance, kDefaultLuminance);
  EXPECT_EQ(g.seeds, std::vector<std::uint64_t>{1});
  EXPECT_TRUE(g.still);
  EXPECT_EQ(g.stillTime, kDefaultStillTime);
  EXPECT_FALSE(g.video);
  EXPECT_EQ(g.width, kDefaultSize);
  EXPECT_EQ(g.height, kDefaultSize);
  EXPECT_EQ(g.frameRate, kDefaultFrameRate);
  EXPECT_FALSE(g.blinks);
  EXPECT_EQ(g.gaze, "camera");
  EXPECT_EQ(expand(g).size(), 1u);
}

TEST(GridParse, EveryExampleParses) {
  // Item counts as docs/STIMULI.md states them.
  const std::map<std::string, std::size_t> counts = {
      {"figure6.json", 4}, {"paper_set.json", 348}, {"tiny.json", 2}, {"video.json", 16},
      {"facs-validation.json", 137}};
  std::size_t seen = 0;
  for (const auto& e : fs::directory_iterator(kExamples)) {
    if (e.path().extension() != ".json") continue;
    ++seen;
    const GridReadResult r = load_grid(e.path());
    for (const auto& err : r.errors) ADD_FAILURE() << err;
    ASSERT_TRUE(r.grid) << e.path();
    const auto want = counts.find(e.path().filename().string());
    ASSERT_NE(want, counts.end()) << e.path() << " is not listed in docs/STIMULI.md's examples";
    EXPECT_EQ(expand(*r.grid).size(), want->second) << e.path();
  }
  EXPECT_EQ(seen, counts.size());
}

TEST(GridExpand, Figure6IsHappinessAndFearConsistentAndInconsistent) {
  const GridReadResult r = load_grid(kExamples / "figure6.json");
  ASSERT_TRUE(r.grid);
  const auto items = expand(*r.grid);
  ASSERT_EQ(items.size(), 4u);
  EXPECT_EQ(items[0].emotion, "happiness");
  EXPECT_EQ(items[0].autonomic.mode, AnsMode::Consistent);
  EXPECT_EQ(items[1].emotion, "happiness");
  EXPECT_EQ(items[1].autonomic.mode, AnsMode::Inconsistent);
  EXPECT_EQ(items[2].emotion, "fear");
  EXPECT_EQ(items[3].autonomic.mode, AnsMode::Inconsistent);
  // The manifest states the tones of each condition: Figure 6's values.
  const std::size_t s = std::find(manifest_columns().begin(), manifest_columns().end(), "sympathetic") -
                        manifest_columns().begin();
  const auto row = [&](std::size_t i) { return manifest_row(*r.grid, items.size(), items[i], {}); };
  EXPECT_EQ(row(0)[s], "0");
  EXPECT_EQ(row(0)[s + 1], "100");
  EXPECT_EQ(row(1)[s], "100");
  EXPECT_EQ(row(1)[s + 1], "0");
  EXPECT_EQ(row(2)[s], "100");
  EXPECT_EQ(row(3)[s + 1], "100");
  // Its fear is the paper's own, AU20 at 0.38 (the built-in bundle has 0.75).
  ASSERT_EQ(r.grid->userBundles.size(), 1u);
  EXPECT_EQ(r.grid->userBundles[0].name, "fear");
  for (const auto& a : r.grid->userBundles[0].actionUnits)
    EXPECT_FLOAT_EQ(a.weight, a.au == 20 ? 38.0f : 75.0f) << a.au;
}

TEST(GridExpand, CountsAreTheProductOfTheAxes) {
  const Grid g = parse_ok(header(R"(
    "emotions": ["happiness", "fear"], "intensities": [0.25, 0.5, 1],
    "autonomic": ["consistent", "inconsistent", {"name": "calm", "sympathetic": 0, "parasympathetic": 60}],
    "identities": [{"random": 2, "seed": 5}, "mean", {"name": "wide", "weights": [1.5, -0.5]}],
    "views": ["front", "profile", {"name": "high", "pitch": 20, "zoom": 1.5}],
    "lights": [100, 10], "seed": [1, 2])"));
  EXPECT_EQ(expand(g).size(), 2u * 3 * 3 * 4 * 3 * 2 * 2);
  ASSERT_EQ(g.identities.size(), 4u);
  EXPECT_EQ(g.identities[0].name, "r5");
  EXPECT_EQ(g.identities[1].name, "r6");
  EXPECT_EQ(g.identities[3].weights, (std::vector<float>{1.5f, -0.5f}));
  // Index order: the last axis (seed) varies fastest.
  const auto items = expand(g);
  EXPECT_EQ(items[0].seed, 1u);
  EXPECT_EQ(items[1].seed, 2u);
  EXPECT_EQ(items[0].light.name, items[1].light.name);
  for (std::size_t i = 0; i < items.size(); ++i) EXPECT_EQ(items[i].index, i);
}

TEST(GridExpand, NeutralCollapsesIntensitiesAndBundleTones) {
  const Grid g = parse_ok(header(R"(
    "emotions": ["neutral", "sadness"], "intensities": [0.5, 1],
    "autonomic": ["consistent", "inconsistent", "none", {"name": "aroused", "sympathetic": 90, "parasympathetic": 0}])"));
  const auto items = expand(g);
  // neutral: one face without tones and one with explicit tones; sadness: 2 x 4.
  ASSERT_EQ(items.size(), 2u + 8u);
  EXPECT_EQ(items[0].autonomic.mode, AnsMode::None);
  EXPECT_EQ(items[1].autonomic.name, "aroused");
  EXPECT_EQ(items[0].intensity, 0.0f);
}

TEST(GridIds, UniqueReadableAndStable) {
  const std::string text = header(R"("emotions": ["joy", "fear"], "intensities": [0.5, 1], "autonomic": ["consistent", "none"], "views": ["front", "three-quarter"])");
  const auto a = expand(parse_ok(text)), b = expand(parse_ok(text));
  ASSERT_EQ(a.size(), 16u);
  std::set<std::string> ids;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].id, b[i].id);
    EXPECT_TRUE(ids.insert(a[i].id).second) << a[i].id;
    for (char c : a[i].id) EXPECT_TRUE(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-') << a[i].id;
  }
  // The alias resolves to the bundle; the slug names every axis value.
  EXPECT_EQ(a[0].emotion, "happiness");
  EXPECT_EQ(a[0].id.rfind("happiness_50_consistent_mean_front_l100_s1_", 0), 0u) << a[0].id;

  // An id belongs to the item's parameters, not to its place: reordering axes keeps it.
  const auto reordered = expand(parse_ok(header(R"("emotions": ["fear", "happiness"], "intensities": [1, 0.5], "autonomic": ["none", "consistent"], "views": ["three-quarter", "front"])")));
  std::set<std::string> ids2;
  for (const auto& it : reordered) ids2.insert(it.id);
  EXPECT_EQ(ids, ids2);

  // Any render setting changes every id (old files are never taken for new ones).
  const auto bigger = expand(parse_ok(header(R"("emotions": ["joy", "fear"], "intensities": [0.5, 1], "autonomic": ["consistent", "none"], "views": ["front", "three-quarter"], "output": {"size": "512x512"})")));
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NE(a[i].id, bigger[i].id);
}

TEST(GridExpand, HairIsAnAxisWithItsOwnIdsAndManifestColumn) {
  const Grid g = parse_ok(header(R"("emotions": ["fear"], "hair": ["short", "none"], "seed": [1, 2])"));
  ASSERT_EQ(g.hair, (std::vector<HairStyle>{HairStyle::Short, HairStyle::None}));
  const auto items = expand(g);
  ASSERT_EQ(items.size(), 4u);
  // Crossed before the seed (which varies fastest).
  EXPECT_EQ(items[0].hair, HairStyle::Short);
  EXPECT_EQ(items[1].hair, HairStyle::Short);
  EXPECT_EQ(items[2].hair, HairStyle::None);
  // The default keeps the slug short; the bald head says so, and the hash differs.
  EXPECT_EQ(items[0].id.rfind("fear_100_consistent_mean_front_l100_s1_", 0), 0u) << items[0].id;
  EXPECT_EQ(items[2].id.rfind("fear_100_consistent_mean_front_l100_hair-none_s1_", 0), 0u) << items[2].id;
  EXPECT_NE(item_parameters(g, items[0]), item_parameters(g, items[2]));
  const auto& columns = manifest_columns();
  const auto col = std::find(columns.begin(), columns.end(), "hair") - columns.begin();
  ASSERT_LT(static_cast<std::size_t>(col), columns.size());
  EXPECT_EQ(manifest_row(g, items.size(), items[0], {})[static_cast<std::size_t>(col)], "short");
  EXPECT_EQ(manifest_row(g, items.size(), items[2], {})[static_cast<std::size_t>(col)], "none");
  // Without the axis, every item has the default's short hair.
  for (const auto& it : expand(parse_ok(header(R"("emotions": ["fear"])"))))
    EXPECT_EQ(it.hair, HairStyle::Short);
  EXPECT_NE(parse_errors(header(R"("hair": ["long"])")).find("/hair/0: 'long' is not short or none"),
            std::string::npos);
  EXPECT_NE(parse_errors(header(R"("hair": ["none", "none"])")).find("given twice"), std::string::npos);
  EXPECT_NE(parse_errors(header(R"("hair": [])")).find("/hair: an axis needs at least one value"),
            std::string::npos);
}

TEST(GridExpand, LightsNameTheirPreset) {
  const Grid g = parse_ok(header(R"("lights": [100, {"luminance": 100, "preset": "even"}])"));
  ASSERT_EQ(g.lights.size(), 2u);
  EXPECT_EQ(g.lights[0].preset, LightPreset::Studio);
  EXPECT_EQ(g.lights[1].preset, LightPreset::Even);
  EXPECT_EQ(g.lights[1].name, "L100-even");
  const auto items = expand(g);
  ASSERT_EQ(items.size(), 2u);
  EXPECT_NE(items[0].id, items[1].id);
  const auto& columns = manifest_columns();
  const auto col = static_cast<std::size_t>(
      std::find(columns.begin(), columns.end(), "light_preset") - columns.begin());
  ASSERT_LT(col, columns.size());
  EXPECT_EQ(manifest_row(g, 2, items[1], {})[col], "even");
  EXPECT_NE(parse_errors(header(R"("lights": [{"preset": "noir"}])")).find("/lights/0/preset: 'noir' is not studio or even"),
            std::string::npos);
}

TEST(GridIds, HashesAreTheStandardOnes) {
  // FNV-1a 64 and SHA-256 test vectors: ids and checksums mean the same on every platform.
  EXPECT_EQ(fnv1a64(""), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a64("a"), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(sha256_hex("", 0), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc", 3), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const std::string two = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
  EXPECT_EQ(sha256_hex(two.data(), two.size()),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  const std::string million(1000000, 'a');
  EXPECT_EQ(sha256_hex(million.data(), million.size()),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(GridParse, BadFilesGiveClearErrors) {
  EXPECT_NE(parse_errors("{\n  \"format\": \"vagus-grid\",\n  oops\n}").find("bad.json:3: not JSON"), std::string::npos);
  EXPECT_NE(parse_errors(R"({"format": "other", "version": 1})").find("/format: must be \"vagus-grid\""), std::string::npos);
  EXPECT_NE(parse_errors(header(R"("emotion": ["fear"])")).find("/emotion: unknown field"), std::string::npos);
  const std::string unknown = parse_errors(header(R"("emotions": ["fear", "glee"])"));
  EXPECT_NE(unknown.find("/emotions/1: unknown emotion 'glee'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("happiness"), std::string::npos) << unknown;  // the known names
  EXPECT_NE(parse_errors(header(R"("intensities": [0.5, 1.5])")).find("/intensities/1: value 1.5 outside 0 .. 1"), std::string::npos);
  EXPECT_NE(parse_errors(header(R"("views": [])")).find("/views: an axis needs at least one value"), std::string::npos);
  EXPECT_NE(parse_errors(header(R"("views": ["side"])")).find("/views/0: 'side' is not front"), std::string::npos);
  EXPECT_NE(parse_errors(header(R"("autonomic": [{"sympathetic": 10}])")).find("/autonomic/0/parasympathetic: required"), std::string::npos);
  EXPECT_NE(parse_errors(header(R"("autonomic": ["consistent", "consistent"])")).find("two values named 'consistent'"), std::string::npos);
  EXPECT_NE(parse_errors(header(R"("identities": [{"weights": [1]}])")).find("need a name"), std::string::npos);
  EXPECT_NE(parse_errors(header(R"("output": {"video": 2, "size": "101x100"})")).find("even width and height"), std::string::npos);
  EXPECT_NE(parse_errors(header(R"("output": {"still": false})")).find("nothing to render"), std::string::npos);
  EXPECT_NE(parse_errors(header(R"("output": {"size": "5000x10"})")).find("/output/size"), std::string::npos);
  EXPECT_NE(parse_errors(header(R"("seed": [1, -2])")).find("/seed/1: wants a non-negative integer"), std::string::npos);
  EXPECT_NE(parse_errors(header(R"("performance": {"blinks": false, "gaze": ""})")).find("needs a gaze target"), std::string::npos);
}

TEST(GridParse, TooManyItemsAreRefused) {
  const std::string e = parse_errors(header(R"(
      "intensities": [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0],
      "emotions": ["happiness", "sadness", "fear", "anger", "disgust", "surprise", "contempt"],
      "identities": [{"random": 1000}], "seed": [1, 2])"));
  EXPECT_NE(e.find("140000 items: more than 100000"), std::string::npos) << e;
  const std::string missing = load_grid("/nonexistent/grid.json").errors.at(0);
  EXPECT_NE(missing.find("/nonexistent/grid.json: cannot read"), std::string::npos);
}

// The generated BML is realized without a single warning and asks for what the item says.
FaceState perform(const Grid& g, const Item& item, double t) {
  const std::string xml = item_bml(g, item);
  const auto parsed = bml::parse_block(xml);
  for (const auto& w : parsed.warnings) ADD_FAILURE() << w.id << ": " << w.description << "\n" << xml;
  Realizer realizer(RealizerOptions{.seed = item.seed, .synthesizeSpeech = false});
  realizer.perform(xml, 1, 0.0);
  for (double s = 0.0; s < t; s += 0.1) realizer.step(s);
  realizer.step(t);
  for (const auto& ev : realizer.take_feedback())
    EXPECT_FALSE(std::holds_alternative<bml::Warning>(ev.feedback)) << to_xml(ev.feedback);
  return realizer.state();
}

TEST(GridBml, ItemsAskForTheirEmotionTonesAndLight) {
  const Grid g = parse_ok(header(R"(
    "emotions": ["happiness", "neutral"], "intensities": [0.5],
    "autonomic": ["consistent", "inconsistent", "none", {"name": "x", "sympathetic": 30, "parasympathetic": 70}],
    "lights": [100, 20], "output": {"still": 3})"));
  const auto items = expand(g);
  int checked = 0;
  for (const auto& it : items) {
    const FaceState s = perform(g, it, g.stillTime);
    const bool happy = it.emotion == "happiness";
    EXPECT_NEAR(s.actionUnits.get(12), happy ? 0.5f : 0.0f, 1e-4f) << it.id;
    EXPECT_NEAR(s.actionUnits.get(6), happy ? 0.5f : 0.0f, 1e-4f) << it.id;
    float S = 0, P = 0;
    if (!it.autonomic.mode) {  // explicit tones
      S = 30;
      P = 70;
    } else {
      switch (*it.autonomic.mode) {
        case AnsMode::Consistent: P = happy ? 50 : 0; break;
        case AnsMode::Inconsistent: S = happy ? 50 : 0; break;
        case AnsMode::None: break;
      }
    }
    EXPECT_NEAR(s.sympathetic, S, 1e-3f) << it.id;
    EXPECT_NEAR(s.parasympathetic, P, 1e-3f) << it.id;
    EXPECT_NEAR(s.luminance, it.light.luminance, 1e-3f) << it.id;
    // Blinks are off: the eyes are open on every still.
    EXPECT_EQ(s.blinkCount, 0u) << it.id;
    ++checked;
  }
  EXPECT_EQ(checked, 2 * 4 * 2 - 2 * 2);  // neutral: none + x, times two lights
}

TEST(GridBml, UserNamesCannotBreakTheDocument) {
  const Grid g = parse_ok(header(R"("emotions": ["fear"], "output": {"still": 1},
      "autonomic": [{"name": "calm -- <b>&amp; 'x'", "sympathetic": 10, "parasympathetic": 90}])"));
  const auto items = expand(g);
  ASSERT_EQ(items.size(), 1u);
  EXPECT_EQ(items[0].id.find_first_of("<>&' "), std::string::npos) << items[0].id;
  const FaceState s = perform(g, items[0], 1.0);
  EXPECT_NEAR(s.parasympathetic, 90.0f, 1e-3f);
}

TEST(GridBml, BlinksOnLeaveTheBlinkProcessRunning) {
  const Grid g = parse_ok(header(R"("emotions": ["fear"], "output": {"still": 20}, "performance": {"blinks": true})"));
  EXPECT_GT(perform(g, expand(g)[0], 20.0).blinkCount, 0u);
}

TEST(GridViews, PresetsMatchTheRenderersAndOrbitsKeepTheDistance) {
  const Character head = make_builtin_head();
  const Grid g = parse_ok(header(R"("views": ["front", "three-quarter", "profile", {"name": "z", "yaw": -20, "pitch": 15, "zoom": 2}])"));
  const CameraView presets[] = {CameraView::Front, CameraView::ThreeQuarter, CameraView::Profile};
  for (int i = 0; i < 3; ++i) {
    const Camera want = camera_preset(presets[i], head, 1.0f);
    const Camera got = view_camera(g.views[static_cast<std::size_t>(i)], head, 1.0f);
    EXPECT_NEAR(glm::length(want.eye - got.eye), 0.0f, 1e-5f) << g.views[static_cast<std::size_t>(i)].name;
    EXPECT_EQ(want.nearPlane, got.nearPlane);
    EXPECT_EQ(want.farPlane, got.farPlane);
    EXPECT_NEAR(glm::length(want.target - got.target), 0.0f, 1e-6f);
  }
  const Camera front = view_camera(g.views[0], head, 1.0f), z = view_camera(g.views[3], head, 1.0f);
  EXPECT_NEAR(glm::length(z.eye - z.target), 0.5f * glm::length(front.eye - front.target), 1e-4f);
  EXPECT_GT(z.eye.y - z.target.y, front.eye.y - front.target.y);  // pitch up: from above
  EXPECT_LT(z.eye.x - z.target.x, 0.0f);                          // negative yaw: the right
}

TEST(GridIdentity, RandomWeightsAreSeededAndNamedOnesTruncated) {
  Identity r{"r3", Identity::Kind::Random, 3, 1.0f, {}, -1.0f};
  EXPECT_EQ(identity_weights(r, 10), identity_weights(r, 10));
  EXPECT_EQ(identity_weights(r, 10).size(), 10u);
  Identity r4 = r;
  r4.seed = 4;
  EXPECT_NE(identity_weights(r, 10), identity_weights(r4, 10));
  Identity named{"n", Identity::Kind::Weights, 0, 1.0f, {0.5f, 1.0f, -1.0f}, -1.0f};
  EXPECT_EQ(identity_weights(named, 2), (std::vector<float>{0.5f, 1.0f}));
  EXPECT_TRUE(identity_weights(Identity{}, 10).empty());
}

TEST(GridShards, PartitionIsWholeAndDisjoint) {
  const Grid g = parse_ok(header(R"("emotions": ["happiness", "fear", "anger"], "intensities": [0.3, 0.6, 1], "seed": [1, 2, 3])"));
  const auto items = expand(g);
  ASSERT_EQ(items.size(), 27u);
  for (int n = 1; n <= 30; ++n) {
    std::vector<int> owners(items.size(), 0);
    for (int i = 1; i <= n; ++i)
      for (const auto& it : items)
        if (in_shard(it.index, {i, n})) ++owners[it.index];
    for (int o : owners) EXPECT_EQ(o, 1) << "N = " << n;
  }
  EXPECT_EQ(manifest_name({1, 1}), "manifest.csv");
  EXPECT_EQ(manifest_name({2, 8}), "manifest-2-of-8.csv");
}

TEST(GridShards, ShardTextIsChecked) {
  ASSERT_TRUE(parse_shard("1/2"));
  EXPECT_EQ(parse_shard("2/2")->index, 2);
  EXPECT_EQ(parse_shard("7/100")->count, 100);
  for (const char* bad : {"0/2", "3/2", "1/0", "1", "/2", "a/b", "1/2/3", " 1/2", "1/99999"})
    EXPECT_FALSE(parse_shard(bad)) << bad;
}

TEST(GridManifest, CsvRoundTripsQuotesCommasAndNewlines) {
  const std::vector<std::string> head = {"a", "b", "c"};
  const std::vector<ManifestRow> rows = {{"plain", "with,comma", "with \"quotes\""}, {"", "two\nlines", "x"}};
  std::vector<std::string> h;
  std::vector<ManifestRow> r;
  std::string error;
  ASSERT_TRUE(parse_csv(format_csv(head, rows), h, r, error)) << error;
  EXPECT_EQ(h, head);
  EXPECT_EQ(r, rows);
  EXPECT_FALSE(parse_csv("a,b\n1,2,3\n", h, r, error));
  EXPECT_NE(error.find("row 1 has 3 fields"), std::string::npos);
  EXPECT_FALSE(parse_csv("a\n\"open\n", h, r, error));
}

class ManifestMerge : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = vagus::test::unique_temp_dir("vagus_grid_merge_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    grid = parse_ok(header(R"("emotions": ["happiness", "fear"], "intensities": [0.5, 1], "lights": [100, 10, 1])"));
    items = expand(grid);
  }
  void TearDown() override { fs::remove_all(dir); }
  void write_shards(int n, int skip = 0) {
    for (int i = 1; i <= n; ++i) {
      if (i == skip) continue;
      std::vector<ManifestRow> rows;
      for (const auto& it : items)
        if (in_shard(it.index, {i, n})) rows.push_back(manifest_row(grid, items.size(), it, {}));
      std::ofstream(dir / manifest_name({i, n})) << format_csv(manifest_columns(), rows);
    }
  }
  std::string whole() const {
    std::vector<ManifestRow> rows;
    for (const auto& it : items) rows.push_back(manifest_row(grid, items.size(), it, {}));
    return format_csv(manifest_columns(), rows);
  }
  std::string read(const fs::path& p) const {
    std::ifstream in(p);
    return {std::istreambuf_iterator<char>(in), {}};
  }
  fs::path dir;
  Grid grid;
  std::vector<Item> items;
};

TEST_F(ManifestMerge, ShardsJoinIntoTheWholeManifest) {
  ASSERT_EQ(items.size(), 12u);
  write_shards(5);
  std::string error;
  const auto n = merge_manifests(dir, error);
  ASSERT_TRUE(n) << error;
  EXPECT_EQ(*n, 12u);
  EXPECT_EQ(read(dir / "manifest.csv"), whole());
}

TEST_F(ManifestMerge, MissingShardIsRefused) {
  write_shards(3, 2);
  std::string error;
  EXPECT_FALSE(merge_manifests(dir, error));
  EXPECT_NE(error.find("shard 2 of 3 is missing"), std::string::npos) << error;
  EXPECT_FALSE(fs::exists(dir / "manifest.csv"));
}

TEST_F(ManifestMerge, MixedShardCountsAndForeignRowsAreRefused) {
  write_shards(2);
  write_shards(3);
  std::string error;
  EXPECT_FALSE(merge_manifests(dir, error));
  EXPECT_NE(error.find("different shard counts"), std::string::npos) << error;

  fs::remove_all(dir);
  fs::create_directories(dir);
  write_shards(2);
  // A row of shard 1 copied into shard 2.
  std::string two = read(dir / manifest_name({2, 2}));
  const std::string one = read(dir / manifest_name({1, 2}));
  two += one.substr(one.find('\n') + 1, one.find('\n', one.find('\n') + 1) - one.find('\n'));
  std::ofstream(dir / manifest_name({2, 2})) << two;
  EXPECT_FALSE(merge_manifests(dir, error));
  EXPECT_NE(error.find("does not belong to shard 2 of 2"), std::string::npos) << error;
}

TEST_F(ManifestMerge, ShortShardIsRefused) {
  write_shards(2);
  std::string one = read(dir / manifest_name({1, 2}));
  one.erase(one.rfind('\n', one.size() - 2) + 1);  // drop the last row
  std::ofstream(dir / manifest_name({1, 2})) << one;
  std::string error;
  EXPECT_FALSE(merge_manifests(dir, error));
  EXPECT_NE(error.find("11 items of a grid of 12"), std::string::npos) << error;
}

TEST_F(ManifestMerge, CompleteItemsNeedTheirRecordAndEveryFile) {
  const Item& it = items[0];
  const ItemFiles f = item_files(grid, it);
  ItemResult r;
  EXPECT_FALSE(item_complete(dir, grid, it, r));
  auto put = [&](const std::string& name, const std::string& text) { std::ofstream(dir / name) << text; };
  put(f.bml, "<bml/>");
  put(f.png, "png bytes");
  put(f.stillSidecar, "{}");
  const std::string record = std::string(R"({"format": "vagus-grid-item", "version": 1, "id": ")") + it.id +
                             R"(", "files": [{"name": ")" + f.bml + R"(", "bytes": 6, "sha256": "a"},
                             {"name": ")" + f.png + R"(", "bytes": 9, "sha256": "b"},
                             {"name": ")" + f.stillSidecar + R"(", "bytes": 2, "sha256": "c"}]})";
  put(f.record, record);
  ASSERT_TRUE(item_complete(dir, grid, it, r));
  EXPECT_EQ(r.status, ItemResult::Status::Existing);
  ASSERT_TRUE(r.png);
  EXPECT_EQ(r.png->sha256, "b");
  put(f.png, "png");  // cut short
  EXPECT_FALSE(item_complete(dir, grid, it, r));
  put(f.png, "png bytes");
  EXPECT_TRUE(item_complete(dir, grid, it, r));
  put(f.record, record.substr(0, record.size() / 2));  // a torn record
  EXPECT_FALSE(item_complete(dir, grid, it, r));
  EXPECT_FALSE(item_complete(dir, grid, items[1], r));
}

TEST(GridBml, GazeTargetTextIsEscapedNotRefused) {
  // Markup characters in a user's target name are escaped into the generated BML: the gaze
  // asks for exactly that name, and the document still parses.
  const std::string name = "lab \"A\" <&> 'B'";
  const Grid g = parse_ok(header(R"("performance": {"gaze": "lab \"A\" <&> 'B'"})"));
  ASSERT_EQ(g.gaze, name);
  const auto items = expand(g);
  ASSERT_FALSE(items.empty());
  const std::string xml = item_bml(g, items[0]);
  pugi::xml_document doc;
  ASSERT_TRUE(doc.load_string(xml.c_str())) << xml;
  const auto gaze = doc.document_element().child("gazeShift");
  ASSERT_TRUE(gaze) << xml;
  EXPECT_EQ(std::string(gaze.attribute("target").value()), name);
}

// examples/grids/facs-validation.yaml: FACSGen's validation design, for FACS coders.
TEST(GridParse, TheFacsValidationSetIsAusSidesAndCombinationsAtBToE) {
  const GridReadResult r = load_grid(kExamples / "facs-validation.yaml");
  for (const auto& err : r.errors) ADD_FAILURE() << err;
  ASSERT_TRUE(r.grid);
  const auto items = expand(*r.grid);
  // The neutral face once, then 17 single AUs, 4 one-sided ones and 13 combinations at B-E.
  ASSERT_EQ(items.size(), 1u + 34u * 4u);
  std::set<std::string> emotions;
  std::set<float> intensities;
  for (const auto& it : items) {
    emotions.insert(it.emotion);
    if (it.emotion != "neutral") intensities.insert(it.intensity);
    EXPECT_EQ(it.autonomic.mode, AnsMode::None) << it.id;
  }
  for (const char* e : {"au1", "au26", "au12-left", "au1-2-4", "au4-5-7-23", "au9-15-16"})
    EXPECT_TRUE(emotions.count(e)) << e;
  EXPECT_EQ(intensities, (std::set<float>{0.25f, 0.5f, 0.75f, 1.0f}));
}

}  // namespace
}  // namespace vagus::grid
