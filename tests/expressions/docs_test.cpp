// The examples in docs/EXPRESSIONS.md are real files: each JSON block reads without issues.
#include "vagus_paths.h"  // generated: where the tree lies
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "vagus/clip.h"
#include "vagus/expressions.h"

namespace vagus {
namespace {

std::vector<std::string> json_blocks(const std::string& markdown) {
  std::vector<std::string> blocks;
  std::size_t pos = 0;
  while ((pos = markdown.find("```json\n", pos)) != std::string::npos) {
    pos += 8;
    const std::size_t end = markdown.find("```", pos);
    if (end == std::string::npos) break;
    blocks.push_back(markdown.substr(pos, end - pos));
    pos = end + 3;
  }
  return blocks;
}

TEST(ExpressionsDoc, ExamplesReadWithoutIssues) {
  std::ifstream in(std::filesystem::path(VAGUS_SOURCE_DIR) / "docs" / "EXPRESSIONS.md");
  ASSERT_TRUE(in) << "docs/EXPRESSIONS.md not found";
  std::stringstream text;
  text << in.rdbuf();
  const auto blocks = json_blocks(text.str());
  int clips = 0, bundles = 0;
  for (const auto& block : blocks) {
    if (block.find("\"vagus-clip\"") != std::string::npos) {
      const ClipReadResult r = read_clip(block, "EXPRESSIONS.md");
      for (const auto& i : r.issues) ADD_FAILURE() << i.to_string();
      EXPECT_TRUE(r.clip.has_value());
      ++clips;
    } else if (block.find("\"vagus-expression\"") != std::string::npos) {
      std::vector<DataIssue> issues;
      EXPECT_TRUE(parse_bundle(block, "EXPRESSIONS.md", issues).has_value());
      for (const auto& i : issues) ADD_FAILURE() << i.to_string();
      ++bundles;
    }
  }
  EXPECT_EQ(clips, 1);
  EXPECT_EQ(bundles, 1);
}

}  // namespace
}  // namespace vagus
