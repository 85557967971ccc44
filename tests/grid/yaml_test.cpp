// YAML grids: the same tree as JSON, the same validator, YAML 1.2 core scalars, errors with
// the line of the node, and the limits that keep a hostile file cheap to refuse.
#include "vagus_paths.h"  // generated: where the tree lies
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "grid.h"
#include "temp_dir.h"

namespace vagus::grid {
namespace {

namespace fs = std::filesystem;

const fs::path kExamples = fs::path(VAGUS_SOURCE_DIR) / "examples" / "grids";

GridReadResult parse_yaml(const std::string& text, const std::string& file = "test.yaml") {
  return parse_grid(text, file, GridSyntax::Yaml);
}

Grid yaml_ok(const std::string& text) {
  GridReadResult r = parse_yaml(text);
  for (const auto& e : r.errors) ADD_FAILURE() << e;
  EXPECT_TRUE(r.grid.has_value()) << text;
  return r.grid ? *r.grid : Grid{};
}

// The errors of a YAML grid that must fail, one per line.
std::string yaml_errors(const std::string& text) {
  GridReadResult r = parse_yaml(text, "bad.yaml");
  EXPECT_FALSE(r.grid.has_value()) << text;
  std::string all;
  for (const auto& e : r.errors) all += e + "\n";
  return all;
}

const std::string kHead = "format: vagus-grid\nversion: 1\n";

// Two grids mean the same study when they expand to the same items: ids, parameters, BML.
void expect_same_items(const Grid& a, const Grid& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.description, b.description);
  const auto ia = expand(a), ib = expand(b);
  ASSERT_EQ(ia.size(), ib.size());
  for (std::size_t i = 0; i < ia.size(); ++i) {
    EXPECT_EQ(ia[i].index, ib[i].index);
    EXPECT_EQ(ia[i].id, ib[i].id);
    EXPECT_EQ(item_parameters(a, ia[i]), item_parameters(b, ib[i])) << ia[i].id;
    EXPECT_EQ(item_bml(a, ia[i]), item_bml(b, ib[i])) << ia[i].id;
  }
}

TEST(GridYaml, SameGridInJsonAndYamlGivesTheSameItems) {
  const std::string jsonText = R"({
    "format": "vagus-grid", "version": 1, "name": "twins", "description": "one grid, two syntaxes",
    "emotions": ["happiness", "fear", "neutral"],
    "intensities": [0.5, 1],
    "autonomic": ["consistent", "inconsistent", {"name": "calm", "sympathetic": 0, "parasympathetic": 60}],
    "identities": ["mean", {"random": 2, "seed": 5, "sigma": 0.5},
                   {"name": "wide", "weights": [1.5, -0.5, 0.25e1], "melanin": 0.7}],
    "views": ["front", {"name": "left-high", "yaw": 20, "pitch": -10.5, "zoom": 1.2}],
    "lights": [100, {"name": "dim", "luminance": 5, "exposure": 0.6, "sceneExposure": true}],
    "seed": [1, 18446744073709551615],
    "output": {"still": 3.5, "video": 4, "size": "320x240", "fps": 25, "crf": 20, "fxaa": false,
               "character": "builtin"},
    "performance": {"attack": 1.5, "blinks": true, "gaze": "camera"}
  })";
  const std::string yamlText = R"(# The same grid as the JSON above, in block and flow style.
format: vagus-grid
version: 1
name: twins
description: one grid, two syntaxes
emotions: [happiness, fear, neutral]
intensities:
  - 0.5
  - 1
autonomic:
  - consistent
  - inconsistent
  - {name: calm, sympathetic: 0, parasympathetic: 60}
identities:
  - mean
  - random: 2
    seed: 5
    sigma: 0.5
  - name: wide
    weights: [1.5, -0.5, 0.25e1]
    melanin: 0.7
views:
  - front
  - name: left-high
    yaw: 20
    pitch: -10.5
    zoom: 1.2
lights:
  - 100
  - {name: dim, luminance: 5, exposure: 0.6, sceneExposure: true}
seed: [1, 18446744073709551615]
output:
  still: 3.5
  video: 4
  size: 320x240
  fps: 25
  crf: 20
  fxaa: false
  character: builtin
performance:
  attack: 1.5
  blinks: true
  gaze: camera
)";
  const GridReadResult j = parse_grid(jsonText, "twins.json");
  for (const auto& e : j.errors) ADD_FAILURE() << e;
  ASSERT_TRUE(j.grid);
  const Grid y = yaml_ok(yamlText);
  // 2 emotions x 2 intensities x 3 conditions + 2 neutral, x 4 identities x 2 views x 2 lights x 2 seeds.
  EXPECT_EQ(expand(*j.grid).size(), 14u * 4 * 2 * 2 * 2);
  EXPECT_EQ(y.seeds.back(), 18446744073709551615u);
  EXPECT_EQ(y.identities.back().weights, (std::vector<float>{1.5f, -0.5f, 2.5f}));
  EXPECT_FALSE(y.fxaa);
  EXPECT_TRUE(y.lights[1].sceneExposure);
  expect_same_items(*j.grid, y);
}

TEST(GridYaml, EveryYamlExampleIsItsJsonTwin) {
  std::size_t seen = 0;
  for (const auto& e : fs::directory_iterator(kExamples)) {
    const std::string ext = e.path().extension().string();
    if (ext != ".yaml" && ext != ".yml") continue;
    ++seen;
    const GridReadResult y = load_grid(e.path());
    for (const auto& err : y.errors) ADD_FAILURE() << err;
    ASSERT_TRUE(y.grid) << e.path();
    fs::path twin = e.path();
    twin.replace_extension(".json");
    ASSERT_TRUE(fs::exists(twin)) << e.path() << " has no JSON twin";
    const GridReadResult j = load_grid(twin);
    ASSERT_TRUE(j.grid) << twin;
    expect_same_items(*j.grid, *y.grid);
  }
  EXPECT_GE(seen, 1u);
}

TEST(GridYaml, TheDocumentedExampleParses) {
  std::ifstream in(fs::path(VAGUS_SOURCE_DIR) / "docs" / "STIMULI.md");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const std::size_t from = doc.find("```yaml\n");
  ASSERT_NE(from, std::string::npos) << "docs/STIMULI.md has no YAML example";
  const std::size_t to = doc.find("```", from + 8);
  ASSERT_NE(to, std::string::npos);
  const Grid g = yaml_ok(doc.substr(from + 8, to - from - 8));
  EXPECT_EQ(g.description, "Folded text: the lines join with spaces.");
  EXPECT_EQ(expand(g).size(), 2u * 2 * 3 * 2);
}

TEST(GridYaml, SyntaxErrorsCarryTheirLine) {
  // The flow sequence opened on line 3 is never closed; yaml-cpp notices on line 4.
  const std::string e = yaml_errors(kHead + "emotions: [fear, happiness\nviews: front\n");
  EXPECT_NE(e.find("bad.yaml:4: not YAML: "), std::string::npos) << e;
  // A tab in the indentation: line 4.
  const std::string tab = yaml_errors(kHead + "output:\n\tstill: 3\n");
  EXPECT_NE(tab.find("bad.yaml:4: not YAML: "), std::string::npos) << tab;
  EXPECT_NE(yaml_errors("").find("bad.yaml:1: not YAML: no document"), std::string::npos);
  EXPECT_NE(yaml_errors(kHead + "---\n" + kHead).find("one document wanted, found more"), std::string::npos);
  EXPECT_NE(yaml_errors("- format\n- vagus-grid\n").find("bad.yaml:1: /: a grid is a YAML mapping"),
            std::string::npos);
}

// yaml-cpp 0.7's YAML::LoadAll never returns on these (a document that consumes no token,
// over and over); the reader counts documents itself and ends, with an error.
TEST(GridYaml, InputsThatHangLoadAllEnd) {
  for (const std::string& text : std::vector<std::string>{",\n", "[a]\n,\n,\n", ",\n,\n" + kHead}) {
    const std::string e = yaml_errors(text);
    EXPECT_NE(e.find("bad.yaml:"), std::string::npos) << text;
  }
}

TEST(GridYaml, FieldErrorsNameThePointerAndTheLine) {
  // A wrong type on the key's line.
  std::string e = yaml_errors(kHead + "emotions: fear\nintensities: \"high\"\n");
  EXPECT_NE(e.find("bad.yaml:4: /intensities: wants a number, got string"), std::string::npos) << e;
  // An item of a block sequence on its own line.
  e = yaml_errors(kHead + "emotions: fear\nintensities:\n  - 0.5\n  - high\n");
  EXPECT_NE(e.find("bad.yaml:6: /intensities/1: wants a number, got string"), std::string::npos) << e;
  // A value out of range inside a nested mapping.
  e = yaml_errors(kHead + "views:\n  - front\n  - name: up\n    pitch: 95\n");
  EXPECT_NE(e.find("bad.yaml:6: /views/1/pitch: value 95 outside -80 .. 80"), std::string::npos) << e;
  // A missing field has no node: the line of the mapping it is missing from.
  e = yaml_errors(kHead + "autonomic:\n  - consistent\n  - sympathetic: 10\n");
  EXPECT_NE(e.find("bad.yaml:5: /autonomic/1/parasympathetic: required"), std::string::npos) << e;
  // Unknown fields too, and every problem at once.
  e = yaml_errors(kHead + "emotion: fear\nseed: [1, -2]\n");
  EXPECT_NE(e.find("bad.yaml:3: /emotion: unknown field"), std::string::npos) << e;
  EXPECT_NE(e.find("bad.yaml:4: /seed/1: wants a non-negative integer"), std::string::npos) << e;
  // A field required at the top is reported at the root's line.
  e = yaml_errors("version: 1\n");
  EXPECT_NE(e.find("bad.yaml:1: /format: must be \"vagus-grid\""), std::string::npos) << e;
}

TEST(GridYaml, ScalarsResolveByTheCoreSchema) {
  // Quoted scalars are strings whatever they hold: "true" is refused where a bool is needed ...
  std::string e = yaml_errors(kHead + "output:\n  fxaa: \"true\"\n");
  EXPECT_NE(e.find("bad.yaml:4: /output/fxaa: wants true or false"), std::string::npos) << e;
  e = yaml_errors(kHead + "performance: {blinks: 'false'}\n");
  EXPECT_NE(e.find("/performance/blinks: wants true or false"), std::string::npos) << e;
  // ... and accepted where a string is; a plain true is a bool and no name.
  Grid g = yaml_ok(kHead + "name: \"true\"\ndescription: 'null'\nperformance: {gaze: \"true\", blinks: True}\n"
                           "output: {fxaa: FALSE}\n");
  EXPECT_EQ(g.name, "true");
  EXPECT_EQ(g.description, "null");
  EXPECT_EQ(g.gaze, "true");
  EXPECT_TRUE(g.blinks);
  EXPECT_FALSE(g.fxaa);
  EXPECT_NE(yaml_errors(kHead + "name: true\n").find("/name: wants a non-empty string"), std::string::npos);
  // null and ~ and an empty value are null; a description wants a string.
  for (const char* v : {"~", "null", "NULL", ""})
    EXPECT_NE(yaml_errors(kHead + "description: " + v + "\n").find("bad.yaml:3: /description: wants a string"),
              std::string::npos)
        << v;
  // YAML 1.1's yes/no/on/off are strings in 1.2: a bool field refuses them.
  EXPECT_NE(yaml_errors(kHead + "output: {fxaa: yes}\n").find("wants true or false"), std::string::npos);
  EXPECT_EQ(yaml_ok(kHead + "description: yes\n").description, "yes");
  // Integers: decimal with a sign, 0o octal, 0x hex; integers stay integers.
  g = yaml_ok(kHead + "seed: [+3, 0o17, 0x1F, 007]\n");
  EXPECT_EQ(g.seeds, (std::vector<std::uint64_t>{3, 15, 31, 7}));
  EXPECT_NE(yaml_errors(kHead + "seed: 1.0\n").find("/seed: wants a non-negative integer"), std::string::npos);
  EXPECT_NE(yaml_errors(kHead + "seed: -1\n").find("/seed: wants a non-negative integer"), std::string::npos);
  // The size array wants integers: [320, 240] yes, [320.0, 240] no, as in JSON.
  g = yaml_ok(kHead + "output: {size: [320, 240]}\n");
  EXPECT_EQ(g.width, 320);
  EXPECT_NE(yaml_errors(kHead + "output: {size: [320.0, 240]}\n").find("/output/size"), std::string::npos);
  // Floats: .5, 1., exponents; .inf and .nan are numbers a range refuses.
  g = yaml_ok(kHead + "emotions: fear\nintensities: [.5, 1., 25e-2]\n");
  EXPECT_EQ(g.intensities, (std::vector<float>{0.5f, 1.0f, 0.25f}));
  EXPECT_NE(yaml_errors(kHead + "intensities: .inf\n").find("/intensities: value inf outside 0 .. 1"),
            std::string::npos);
  EXPECT_NE(yaml_errors(kHead + "intensities: .NaN\n").find("/intensities: value nan outside 0 .. 1"),
            std::string::npos);
  EXPECT_NE(yaml_errors(kHead + "intensities: 1e999\n").find("bad.yaml:3: /intensities: number '1e999' out of range"),
            std::string::npos);
  // Not numbers by the core schema: strings.
  for (const char* v : {"1_000", "0b101", "1.2.3", "-0x10", "e5", ".", "+"})
    EXPECT_NE(yaml_errors(kHead + "intensities: " + v + "\n").find("wants a number, got string"), std::string::npos)
        << v;
}

TEST(GridYaml, TagsAnchorsAndMergeKeys) {
  // Core tags are honoured and checked; others refused.
  Grid g = yaml_ok(kHead + "name: !!str 5\ndescription: !!str null\nseed: !!int 7\nintensities: !!float 1\n"
                           "emotions: fear\noutput: {fxaa: !!bool false}\n");
  EXPECT_EQ(g.name, "5");
  EXPECT_EQ(g.description, "null");
  EXPECT_FALSE(g.fxaa);
  EXPECT_NE(yaml_errors(kHead + "seed: !!float 1\n").find("/seed: wants a non-negative integer"), std::string::npos);
  EXPECT_NE(yaml_errors(kHead + "output: {fxaa: !!bool yes}\n").find("'yes' is not a !!bool"), std::string::npos);
  EXPECT_EQ(g.seeds, std::vector<std::uint64_t>{7});
  EXPECT_NE(yaml_errors(kHead + "seed: !!int seven\n").find("bad.yaml:3: /seed: 'seven' is not a !!int"),
            std::string::npos);
  EXPECT_NE(yaml_errors(kHead + "name: !color red\n").find("bad.yaml:3: /name: unsupported tag '!color'"),
            std::string::npos);
  // Anchors and aliases read as copies of the anchored node.
  g = yaml_ok(kHead + "name: &n twin\ndescription: *n\nemotions: [&e fear]\n"
                      "views: [&v {name: up, pitch: 20}]\nlights: [100]\n");
  EXPECT_EQ(g.description, "twin");
  ASSERT_EQ(g.views.size(), 1u);
  EXPECT_EQ(g.views[0].pitchDegrees, 20.0f);
  // Merge keys are not read (yaml-cpp 0.7 has none): said plainly, never silently dropped.
  const std::string e = yaml_errors(kHead + "output: &o {still: 5}\nperformance:\n  <<: *o\n");
  EXPECT_NE(e.find("bad.yaml:5: /performance/<<: merge keys are not read"), std::string::npos) << e;
}

TEST(GridYaml, DuplicateKeysAreErrors) {
  const std::string e = yaml_errors(kHead + "emotions: fear\nname: a\nemotions: happiness\n");
  EXPECT_NE(e.find("bad.yaml:5: /emotions: duplicate key (first on line 3)"), std::string::npos) << e;
  // Quoting does not make another key.
  EXPECT_NE(yaml_errors(kHead + "output: {still: 5, 'still': 6}\n").find("/output/still: duplicate key"),
            std::string::npos);
}

TEST(GridYaml, AliasBombsAndDeepNestingAreRefusedQuickly) {
  // Nine levels of nine aliases each expand to 9^9 (387 million) nodes from 600 bytes.
  std::string bomb = kHead + "a0: &a0 [x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i <= 9; ++i) {
    const std::string p = "*a" + std::to_string(i - 1);
    bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [" + p;
    for (int k = 1; k < 9; ++k) bomb += ", " + p;
    bomb += "]\n";
  }
  const auto start = std::chrono::steady_clock::now();
  const std::string e = yaml_errors(bomb);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_NE(e.find("YAML nodes once aliases are expanded (kMaxYamlNodes): an alias bomb?"), std::string::npos) << e;
  EXPECT_EQ(e.find("unknown field"), std::string::npos) << "nothing of the bomb may reach the reader";
  // At most kMaxYamlNodes steps of counting; generous for a shared machine and sanitizers.
  EXPECT_LT(seconds, 10.0);

  // Collections nested past kMaxYamlDepth, and far past it (yaml-cpp's own parser guard).
  const auto nested = [](int depth) {
    return kHead + "description: " + std::string(static_cast<std::size_t>(depth), '[') +
           std::string(static_cast<std::size_t>(depth), ']') + "\n";
  };
  EXPECT_EQ(yaml_errors(nested(kMaxYamlDepth - 1)).find("nested"), std::string::npos);  // a type error only
  EXPECT_NE(yaml_errors(nested(kMaxYamlDepth)).find("bad.yaml:3: collections nested deeper than 64 (kMaxYamlDepth)"),
            std::string::npos);
  EXPECT_NE(yaml_errors(nested(5000)).find("bad.yaml:3: not YAML: collections nested deeper than the parser's limit"),
            std::string::npos);
  // The size bound holds before any parsing.
  const std::string big = kHead + "description: " + std::string(kMaxGridFileBytes, 'x') + "\n";
  EXPECT_NE(yaml_errors(big).find("larger than"), std::string::npos);
}

TEST(GridYaml, BadBytesAreErrorsNotCrashes) {
  // Invalid UTF-8 in a plain scalar: refused (item_parameters could not dump it).
  std::string e = yaml_errors(kHead + "name: caf\xe9\n");
  EXPECT_NE(e.find("not valid UTF-8"), std::string::npos) << e;
  e = yaml_errors(kHead + "? [a, b]\n: 1\n");
  EXPECT_NE(e.find("a key must be a string"), std::string::npos) << e;
  // Valid UTF-8 and escapes pass.
  EXPECT_EQ(yaml_ok(kHead + "name: \"caf\\u00e9\"\ndescription: café\n").description, "café");
}

TEST(GridYaml, LoadGridPicksTheSyntaxByExtension) {
  EXPECT_EQ(grid_syntax_of("a/b/grid.yml"), GridSyntax::Yaml);
  EXPECT_EQ(grid_syntax_of("grid.YAML"), GridSyntax::Yaml);
  EXPECT_EQ(grid_syntax_of("grid.Yml"), GridSyntax::Yaml);
  EXPECT_EQ(grid_syntax_of("grid.json"), GridSyntax::Json);
  EXPECT_EQ(grid_syntax_of("yaml"), GridSyntax::Json);
  EXPECT_EQ(grid_syntax_of("grid.yaml.json"), GridSyntax::Json);

  const fs::path dir = vagus::test::unique_temp_dir("vagus-grid-yaml");
  fs::create_directories(dir);
  const std::string text = kHead + "name: picked\nemotions: [fear]\n";
  for (const char* name : {"grid.yml", "GRID.YAML"}) {
    std::ofstream(dir / name) << text;
    const GridReadResult r = load_grid(dir / name);
    for (const auto& e : r.errors) ADD_FAILURE() << e;
    ASSERT_TRUE(r.grid) << name;
    EXPECT_EQ(r.grid->name, "picked");
    EXPECT_EQ(r.grid->file, (dir / name).string());
  }
  // The same text in a .json file is read as JSON, and is not JSON.
  std::ofstream(dir / "grid.json") << text;
  const GridReadResult j = load_grid(dir / "grid.json");
  ASSERT_FALSE(j.grid);
  EXPECT_NE(j.errors.at(0).find("not JSON"), std::string::npos);
  // parse_grid's syntax argument wins over the name; Auto goes by it.
  EXPECT_TRUE(parse_grid(text, "grid.txt", GridSyntax::Yaml).grid);
  EXPECT_TRUE(parse_grid(text, "grid.yml").grid);
  EXPECT_FALSE(parse_grid(text, "grid.txt").grid);
  // And a YAML error names the file it was loaded from, with the line.
  std::ofstream(dir / "bad.yml") << kHead + "intensities: high\n";
  const GridReadResult b = load_grid(dir / "bad.yml");
  ASSERT_FALSE(b.grid);
  EXPECT_NE(b.errors.at(0).find((dir / "bad.yml").string() + ":3: /intensities: wants a number"), std::string::npos)
      << b.errors.at(0);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vagus::grid
