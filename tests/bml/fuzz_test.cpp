// Random truncations and mutations of valid documents: the parser never crashes or throws,
// and whatever it returns is consistent.
#include "vagus_paths.h"  // generated: where the tree lies
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "bml_test_util.h"

namespace vagus::bml {
namespace {

const std::string& rich_document() {
  static const std::string xml = test::block(
      "<gaze id=\"g1\" target=\"camera\" influence=\"HEAD\" start=\"0.2\" ready=\"0.5\"/>\n"
      "<speech id=\"s1\" start=\"g1:ready+0.1\"><text>Hello <sync id=\"w1\"/> there "
      "<sync id=\"w2\"/>friend</text></speech>\n"
      "<head id=\"h1\" lexeme=\"NOD\" repetition=\"2\" stroke=\"s1:w1\" "
      "end=\"s1:end - 0.2\"/>\n"
      "<required><ext:faceFacs id=\"f1\" au=\"12\" side=\"BOTH\" amount=\"0.8\" "
      "attackPeak=\"h1:stroke:2\"/></required>\n"
      "<vg:ans id=\"a1\" sympathetic=\"80\" parasympathetic=\"20\" start=\"bml0:x:end\"/>\n"
      "<vg:effectorShift id=\"e1\" name=\"skinTone\" value=\"0.3\"/>\n"
      "<vg:target id=\"t1\" position=\"0.1 0.2 0.6\"/>\n"
      "<posture id=\"p1\"><stance type=\"STANDING\"/><pose part=\"ARMS\" "
      "lexeme=\"ARMS_CROSSED\"/></posture>\n"
      "<constraint id=\"c1\"><synchronize ref=\"s1:w2\"><sync ref=\"g1:relax\"/>"
      "</synchronize><before ref=\"s1:end\"><sync ref=\"a1:end\"/></before></constraint>\n",
      "characterId=\"ict\" composition=\"APPEND\"");
  return xml;
}

// Checks the invariants of any parse result.
void check_consistent(const ParseResult& r, const std::string& input) {
  if (!r.block) {
    ASSERT_FALSE(r.warnings.empty()) << "no block and no reason for:\n" << input;
  }
  EXPECT_LE(r.warnings.size(), kMaxWarnings + 2);
  for (const Warning& w : r.warnings) {
    EXPECT_FALSE(w.description.empty());
    EXPECT_STRNE(warning_type_name(w.type), "");
  }
  if (!r.block) return;
  EXPECT_FALSE(r.block->id.empty());
  std::set<std::string> ids;
  for (const Behaviour& b : r.block->behaviours) {
    EXPECT_FALSE(b.id.empty());
    EXPECT_TRUE(ids.insert(b.id).second) << "duplicate id " << b.id;
    for (const SyncSpec& s : b.timing) {
      EXPECT_NE(s.value.seconds.has_value(), s.value.ref.has_value());
    }
    if (b.type == BehaviourType::Speech) {
      EXPECT_FALSE(b.speech.empty());
    }
  }
  for (const Constraint& c : r.block->constraints) {
    EXPECT_FALSE(c.members.empty());
  }
}

TEST(Fuzz, EveryTruncation) {
  const std::string& xml = rich_document();
  const ParseResult full = parse_block(xml);
  ASSERT_TRUE(full.block) << test::dump(full);
  EXPECT_TRUE(full.warnings.empty()) << test::dump(full);
  EXPECT_EQ(full.block->behaviours.size(), 8u);
  for (std::size_t n = 0; n < xml.size(); ++n) {
    const std::string prefix = xml.substr(0, n);
    const ParseResult r = parse_block(prefix);
    EXPECT_FALSE(r.block) << "a truncated document is not a block: " << prefix;
    check_consistent(r, prefix);
  }
}

TEST(Fuzz, RandomMutations) {
  const std::string& xml = rich_document();
  std::mt19937 rng(20201020);  // fixed seed: failures reproduce
  const std::string alphabet = "<>/=\"':+-.0123456789eE \n\t&;abcxyz_!?[]";
  std::uniform_int_distribution<int> pick_op(0, 4);
  std::uniform_int_distribution<std::size_t> pick_char(0, alphabet.size() - 1);
  int parsed_blocks = 0;
  for (int round = 0; round < 4000; ++round) {
    std::string mutated = xml;
    const int edits = 1 + static_cast<int>(rng() % 6);
    for (int e = 0; e < edits && !mutated.empty(); ++e) {
      std::uniform_int_distribution<std::size_t> pos(0, mutated.size() - 1);
      const std::size_t p = pos(rng);
      switch (pick_op(rng)) {
        case 0: mutated[p] = alphabet[pick_char(rng)]; break;       // replace
        case 1: mutated.insert(p, 1, alphabet[pick_char(rng)]); break;  // insert
        case 2: mutated.erase(p, 1 + rng() % 8); break;             // delete a run
        case 3: {                                                   // duplicate a run
          const std::string run = mutated.substr(p, 1 + rng() % 40);
          mutated.insert(std::min(mutated.size(), p + run.size()), run);
          break;
        }
        default: mutated[p] = static_cast<char>(rng() % 256); break;  // any byte
      }
    }
    const ParseResult r = parse_block(mutated);
    check_consistent(r, mutated);
    parsed_blocks += r.block.has_value();
  }
  // Sanity: many single edits leave a parseable block, so the loop reaches deep code paths.
  EXPECT_GT(parsed_blocks, 100);
}

TEST(Fuzz, RandomTimeValues) {
  std::mt19937 rng(7);
  const std::string alphabet = "ab1:+-. eE0_9";
  for (int round = 0; round < 20000; ++round) {
    std::string text;
    const int n = static_cast<int>(rng() % 16);
    for (int i = 0; i < n; ++i) text += alphabet[rng() % alphabet.size()];
    std::string error;
    const std::optional<TimeValue> v = parse_time_value(text, &error);
    if (v) {
      EXPECT_NE(v->seconds.has_value(), v->ref.has_value()) << text;
      if (v->ref) {
        EXPECT_FALSE(v->ref->behaviour.empty()) << text;
        EXPECT_FALSE(v->ref->sync.empty()) << text;
        EXPECT_GE(v->ref->index, 0);
      }
    } else {
      EXPECT_FALSE(error.empty()) << text;
    }
  }
}

TEST(Fuzz, DeepNestingAndHugeAttributes) {
  std::string deep = "<bml id=\"b\">";
  for (int i = 0; i < 20000; ++i) deep += "<required>";
  for (int i = 0; i < 20000; ++i) deep += "</required>";
  deep += "</bml>";
  check_consistent(parse_block(deep), "deep nesting");

  // Many words: read up to kMaxSpeechBytesPerBlock, refused beyond it.
  auto wide = [](std::size_t words) {
    std::string xml = "<bml id=\"b\"><speech id=\"s\"><text>";
    for (std::size_t i = 0; i < words; ++i) xml += "w ";
    return xml + "</text></speech></bml>";
  };
  const ParseResult r = parse_block(wide(kMaxSpeechBytesPerBlock));
  ASSERT_TRUE(r.block);
  EXPECT_EQ(r.block->behaviours.at(0).speech.size(), kMaxSpeechBytesPerBlock);
  const ParseResult over = parse_block(wide(50000));
  EXPECT_FALSE(over.block);
  check_consistent(over, "too many words");
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::vector<std::filesystem::path> xml_files(const std::filesystem::path& dir) {
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().extension() == ".xml") {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

const std::filesystem::path kExamples =
    std::filesystem::path(VAGUS_SOURCE_DIR) / "bml_schema" / "examples";

TEST(SchemaExamples, ValidExamplesParseWithoutWarnings) {
  const auto files = xml_files(kExamples);
  EXPECT_GE(files.size(), 29u);  // one per element, plus the combined ones
  for (const auto& file : files) {
    const ParseResult r = parse_block(read_file(file));
    EXPECT_TRUE(r.block) << file << "\n" << test::dump(r);
    EXPECT_TRUE(r.warnings.empty()) << file << "\n" << test::dump(r);
    if (r.block) {
      EXPECT_FALSE(r.block->behaviours.empty()) << file;
    }
  }
}

TEST(SchemaExamples, EveryBehaviourTypeHasAnExample) {
  std::set<BehaviourType> seen;
  for (const auto& file : xml_files(kExamples)) {
    const ParseResult r = parse_block(read_file(file));
    if (!r.block) continue;
    for (const Behaviour& b : r.block->behaviours) seen.insert(b.type);
  }
  for (int t = 0; t <= static_cast<int>(kLastBehaviourType); ++t) {
    EXPECT_EQ(seen.count(static_cast<BehaviourType>(t)), 1u)
        << behaviour_type_name(static_cast<BehaviourType>(t));
  }
}

TEST(SchemaExamples, InvalidExamplesAreAnsweredWithWarnings) {
  const auto files = xml_files(kExamples / "invalid");
  EXPECT_GE(files.size(), 5u);
  for (const auto& file : files) {
    const ParseResult r = parse_block(read_file(file));
    EXPECT_FALSE(r.warnings.empty()) << file;
  }
}

}  // namespace
}  // namespace vagus::bml
