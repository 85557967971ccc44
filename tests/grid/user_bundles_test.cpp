// A grid over user expression bundles ("expressions": directories beside the grid file): the
// emotions axis names them, their content is part of each item's id, and the item's BML plays
// them in a realizer given the grid's directories.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "grid.h"
#include "temp_dir.h"
#include "vagus/realizer.h"

namespace vagus::grid {
namespace {

namespace fs = std::filesystem;

void write(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

const char* kGrid = R"({"format": "vagus-grid", "version": 1, "name": "user",
  "expressions": ["bundles"], "emotions": ["smirk", "happiness"], "intensities": [1],
  "autonomic": ["consistent"]})";

std::string smirk(int weight) {
  return R"({"format": "vagus-expression", "version": 1, "name": "smirk",
    "actionUnits": [{"au": 12, "side": "LEFT", "weight": )" + std::to_string(weight) +
         R"(}, {"au": 14, "side": "LEFT", "weight": 40}], "ans": {"sympathetic": 20, "parasympathetic": 10}})";
}

GridReadResult load(const fs::path& dir) { return load_grid(dir / "grid.json"); }

TEST(GridUserBundles, NamedPlayedAndPartOfTheId) {
  const fs::path dir = vagus::test::unique_temp_dir("vagus_grid_user_bundles");
  fs::remove_all(dir);
  write(dir / "grid.json", kGrid);
  write(dir / "bundles" / "smirk.json", smirk(70));
  const GridReadResult r = load(dir);
  ASSERT_TRUE(r.grid) << (r.errors.empty() ? "" : r.errors[0]);
  const Grid& g = *r.grid;
  ASSERT_EQ(g.userBundles.size(), 1u);  // happiness is the built-in one
  EXPECT_EQ(g.userBundles[0].name, "smirk");
  const auto items = expand(g);
  ASSERT_EQ(items.size(), 2u);
  const Item& item = items[0].emotion == "smirk" ? items[0] : items[1];
  EXPECT_NE(item_parameters(g, item).find("\"bundle\""), std::string::npos);
  const Item& builtin = items[0].emotion == "smirk" ? items[1] : items[0];
  EXPECT_EQ(item_parameters(g, builtin).find("\"bundle\""), std::string::npos);

  // The BML plays the user bundle in a realizer that has the grid's directories.
  RealizerOptions options;
  options.synthesizeSpeech = false;
  options.expressionDirectories = g.expressionDirectories;
  Realizer realizer(options);
  realizer.perform(item_bml(g, item), 1, 0.0);
  for (int k = 0; k <= 60; ++k) realizer.step(g.stillTime * k / 60.0);
  for (const auto& ev : realizer.take_feedback())
    EXPECT_FALSE(std::holds_alternative<bml::Warning>(ev.feedback)) << to_xml(ev.feedback);
  EXPECT_NEAR(realizer.state().actionUnits.left[12], 0.7f, 0.02f);
  EXPECT_NEAR(realizer.state().actionUnits.right[12], 0.0f, 1e-6);

  // Editing the bundle gives the item a new id; the built-in item keeps its own.
  write(dir / "bundles" / "smirk.json", smirk(50));
  const GridReadResult edited = load(dir);
  ASSERT_TRUE(edited.grid);
  const auto again = expand(*edited.grid);
  const Item& item2 = again[0].emotion == "smirk" ? again[0] : again[1];
  const Item& builtin2 = again[0].emotion == "smirk" ? again[1] : again[0];
  EXPECT_NE(item2.id, item.id);
  EXPECT_EQ(builtin2.id, builtin.id);
  fs::remove_all(dir);
}

TEST(GridUserBundles, BadDirectoriesAndUnknownNamesAreErrors) {
  const fs::path dir = vagus::test::unique_temp_dir("vagus_grid_user_bundles_bad");
  fs::remove_all(dir);
  write(dir / "grid.json", R"({"format": "vagus-grid", "version": 1, "expressions": ["nowhere"], "emotions": ["smirk"]})");
  GridReadResult r = load(dir);
  ASSERT_FALSE(r.grid);
  std::string all;
  for (const auto& e : r.errors) all += e + "\n";
  EXPECT_NE(all.find("/expressions/0"), std::string::npos) << all;
  EXPECT_NE(all.find("is not a directory"), std::string::npos) << all;
  EXPECT_NE(all.find("unknown emotion 'smirk'"), std::string::npos) << all;
  write(dir / "grid.json", R"({"format": "vagus-grid", "version": 1, "expressions": "bundles"})");
  r = load(dir);
  ASSERT_FALSE(r.grid);
  EXPECT_NE(r.errors[0].find("wants an array of directories"), std::string::npos) << r.errors[0];
  fs::remove_all(dir);
}

}  // namespace
}  // namespace vagus::grid
