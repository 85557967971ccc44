// Hostile grids: the cartesian product is counted from the axis sizes, overflow-safe, before
// anything is expanded, in JSON and in YAML.
#include <gtest/gtest.h>

#include <string>

#include "grid.h"

namespace vagus::grid {
namespace {

Grid grid_of(std::size_t perAxis) {
  Grid g;
  g.emotions.assign(perAxis, "happiness");
  g.intensities.assign(perAxis, 1.0f);
  g.autonomic.assign(perAxis, Autonomic{});
  g.identities.assign(perAxis, Identity{});
  g.views.assign(perAxis, View{});
  g.lights.assign(perAxis, Light{});
  g.seeds.assign(perAxis, 1);
  return g;
}

TEST(GridHostile, TheProductIsCountedWithoutOverflow) {
  EXPECT_EQ(item_count(grid_of(2)), 128u);
  // 1000^7 = 10^21 items do not fit 64 bits: the count saturates instead of wrapping.
  EXPECT_EQ(item_count(grid_of(1000)), UINT64_MAX);
}

TEST(GridHostile, ExpandMakesNothingBeyondTheLimit) {
  // 10^9 items, asked of expand() directly: it must refuse before making the first one.
  Grid g = grid_of(1);
  g.identities.assign(1000, Identity{});
  g.views.assign(1000, View{});
  g.seeds.assign(1000, 1);
  ASSERT_EQ(item_count(g), 1000000000u);
  EXPECT_TRUE(expand(g).empty());
  // At the limit the count is exact, so parse_grid accepts it.
  g = grid_of(1);
  g.seeds.assign(kMaxGridItems, 1);
  EXPECT_EQ(item_count(g), kMaxGridItems);
}

TEST(GridHostile, YamlAndJsonGridsOverTheLimitAreRefused) {
  std::string seeds;
  for (int s = 1; s <= 1000; ++s) seeds += (s > 1 ? ", " : "") + std::to_string(s);
  const std::string yaml = "format: vagus-grid\nversion: 1\nemotions: [happiness, fear]\n"
                           "identities: [{random: 1000}]\nseed: [" + seeds + "]\n";
  const auto y = parse_grid(yaml, "big.yaml", GridSyntax::Yaml);
  EXPECT_FALSE(y.grid.has_value());
  ASSERT_FALSE(y.errors.empty());
  EXPECT_NE(y.errors.back().find("2000000 items: more than 100000"), std::string::npos) << y.errors.back();
  const std::string json = R"({"format": "vagus-grid", "version": 1, "emotions": ["happiness", "fear"],
      "identities": [{"random": 1000}], "seed": [)" + seeds + "]}";
  const auto j = parse_grid(json, "big.json", GridSyntax::Json);
  EXPECT_FALSE(j.grid.has_value());
  ASSERT_FALSE(j.errors.empty());
  EXPECT_NE(j.errors.back().find("2000000 items: more than 100000"), std::string::npos) << j.errors.back();
}

TEST(GridHostile, NumbersBeyondADoubleAreAnErrorNotAnException) {
  // Found by grid_json_fuzz: nlohmann::json throws out_of_range, not parse_error, for them.
  const auto r = parse_grid(std::string(400, '7'), "long.json", GridSyntax::Json);
  EXPECT_FALSE(r.grid.has_value());
  ASSERT_FALSE(r.errors.empty());
  EXPECT_NE(r.errors[0].find("not a usable JSON grid"), std::string::npos) << r.errors[0];
}

}  // namespace
}  // namespace vagus::grid
