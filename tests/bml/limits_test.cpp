// The parser's work per document: linear in the document, stopped by the limits of ast.h, and
// never echoing text that is not well-formed UTF-8. The parser runs on the daemon's clock
// thread, so any of these going wrong freezes the agent for every client.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <string>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "bml_test_util.h"
#include "cpu_time.h"
#include "hostile_bml.h"
#include "vagus/utf8.h"

namespace vagus::bml {
namespace {

using test::block;
using test::contains;
using test::dump;
using test::find_behaviour;
using test::find_sync;
using vagus::test::many_attributes;

constexpr WarningType kParsing = WarningType::ParsingFailure;

// Keeps what free() returns inside the process (glibc: no trimming, no mmap for large
// blocks). Otherwise a parse whose memory rises past malloc's trim threshold (some 100 KB)
// faults every page in afresh each time, and on a virtual machine a page fault can cost tens
// of microseconds: the small document then runs on warm memory and the large on cold, and the
// ratio measures the machine's memory, not the parser.
void keep_freed_memory() {
#if defined(__GLIBC__)
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
#endif
}

// Shortest of a few parses, in seconds: the least disturbed by other work on the machine.
double parse_seconds(const std::string& xml) {
  double best = 1e9;
  for (int i = 0; i < 5; ++i) {
    const double start = vagus::test::thread_cpu_seconds();
    const ParseResult r = parse_block(xml);
    static_cast<void>(r);
    best = std::min(best, vagus::test::thread_cpu_seconds() - start);
  }
  return best;
}

// Every warning is well-formed UTF-8 without control characters, id and description.
void expect_clean_warnings(const ParseResult& r) {
  for (const Warning& w : r.warnings) {
    EXPECT_TRUE(valid_utf8(w.id) && !has_control_characters(w.id)) << w.id;
    EXPECT_TRUE(valid_utf8(w.description) && !has_control_characters(w.description))
        << sanitize_utf8(w.description);
  }
}

// ---- attributes per element ----------------------------------------------------------------

TEST(Limits, EightyThousandAttributesOnOneElementAreRefused) {
  const std::string xml = many_attributes(80000, false);
  ASSERT_GT(xml.size(), 800000u);  // the 0.9 MB document of the attack
  const ParseResult r = parse_block(xml);
  EXPECT_FALSE(r.block);
  ASSERT_EQ(r.warnings.size(), 1u) << dump(r);
  EXPECT_EQ(r.warnings[0].type, kParsing);
  EXPECT_EQ(r.warnings[0].id, "b");
  EXPECT_TRUE(contains(r.warnings[0].description, "kMaxAttributesPerElement")) << dump(r);
  EXPECT_TRUE(contains(r.warnings[0].description, "<wait>")) << dump(r);
}

TEST(Limits, AttributesUpToTheLimitAreRead) {
  // id, end and unknown attributes up to the limit: kept, with (capped) warnings.
  std::string attributes = "id=\"w\" end=\"0.2\"";
  for (std::size_t i = 2; i < kMaxAttributesPerElement; ++i) {
    attributes += " a" + std::to_string(i) + "=\"x\"";
  }
  const ParseResult r = parse_block(block("<wait " + attributes + "/>"));
  ASSERT_TRUE(r.block) << dump(r);
  const Behaviour* w = find_behaviour(r, "w");
  ASSERT_NE(w, nullptr);
  EXPECT_NE(find_sync(*w, "end"), nullptr);

  const ParseResult over = parse_block(block("<wait " + attributes + " last=\"x\"/>"));
  EXPECT_FALSE(over.block);
  EXPECT_TRUE(contains(over.warnings.back().description, "more than 256 attributes"))
      << dump(over);
}

TEST(Limits, RootWithTooManyAttributesIsRefused) {
  std::string attributes;
  for (std::size_t i = 0; i < kMaxAttributesPerElement; ++i) {
    attributes += " xmlns:p" + std::to_string(i) + "=\"urn:x\"";
  }
  const ParseResult r = parse_block(block("<wait id=\"w\"/>", attributes));
  EXPECT_FALSE(r.block);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_TRUE(contains(r.warnings.back().description, "<bml>")) << dump(r);
}

TEST(Limits, ParseTimeGrowsLinearlyWithAttributes) {
  // Eight times the attributes may take at most 24 times as long: linear work gives about 8,
  // the quadratic checks this replaces gave 64 and more.
  keep_freed_memory();
  for (const bool spread : {false, true}) {
    const std::string small = many_attributes(10000, spread);
    const std::string large = many_attributes(80000, spread);
    const double t_small = parse_seconds(small);
    const double t_large = parse_seconds(large);
    EXPECT_LT(t_large, 24 * t_small + 0.002)
        << (spread ? "spread" : "one element") << ": " << t_small << " s for 10k, " << t_large
        << " s for 80k attributes";
  }
  // The spread document is within every limit and parses: 4,000 behaviours.
  const ParseResult r = parse_block(many_attributes(80000, true));
  ASSERT_TRUE(r.block) << dump(r);
  EXPECT_EQ(r.block->behaviours.size(), 4000u);
}

TEST(Limits, DuplicatesAmongManyAttributesAreFound) {
  std::string attributes = "id=\"w\" end=\"0.5\"";
  for (int i = 0; i < 200; ++i) attributes += " a" + std::to_string(i) + "=\"x\"";
  attributes += " a17=\"again\" end=\"9\"";
  const ParseResult r = parse_block(block("<wait " + attributes + "/>"));
  ASSERT_TRUE(r.block) << dump(r);
  const Behaviour* w = find_behaviour(r, "w");
  ASSERT_NE(w, nullptr);
  ASSERT_NE(find_sync(*w, "end"), nullptr);
  EXPECT_EQ(find_sync(*w, "end")->value.seconds, 0.5);  // the first is used
  EXPECT_EQ(w->attributes.at("a17"), "x");
  EXPECT_TRUE(test::has_warning(r, kParsing, "b1:w", "'a17' of <wait> is given twice")) << dump(r);
  EXPECT_TRUE(test::has_warning(r, kParsing, "b1:w", "'end' of <wait> is given twice")) << dump(r);
  // The same name in the own and the vg namespace is one attribute given twice, too; the
  // same vg: name twice keeps the first.
  const ParseResult g = parse_block(block(
      "<gaze id=\"g\" target=\"camera\" vg:fixation=\"0.2\" vg:fixation=\"0.9\"/>"));
  ASSERT_TRUE(g.block) << dump(g);
  EXPECT_EQ(find_behaviour(g, "g")->attributes.at("vg:fixation"), "0.2");
}

TEST(Limits, NamespacesAreResolvedPerElementScope) {
  // A prefix redeclared on an inner element wins there and only there; xml:lang inherits.
  const ParseResult r = parse_block(
      "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" xmlns:v=\"urn:x\" id=\"b\" "
      "xml:lang=\"de\">"
      "<required xmlns:v=\"urn:vagus:bml:1.0\"><v:light id=\"l1\" luminance=\"10\"/></required>"
      "<v:light id=\"l2\" luminance=\"10\"/>"
      "<speech id=\"s\"><text>Hallo</text></speech></bml>");
  ASSERT_TRUE(r.block) << dump(r);
  EXPECT_NE(find_behaviour(r, "l1"), nullptr);
  EXPECT_EQ(find_behaviour(r, "l2"), nullptr);
  EXPECT_TRUE(test::has_warning(r, WarningType::CustomBehaviourNotSupported, "b:l2", "urn:x"))
      << dump(r);
  EXPECT_EQ(find_behaviour(r, "s")->attributes.at("xml:lang"), "de");
}

// ---- other per-block limits ------------------------------------------------------------------

TEST(Limits, SpeechTextPerBlockIsCapped) {
  // Two speeches of 9 KiB each: each alone is fine, together they exceed the block's cap.
  std::string words;  // 9,000 bytes of words
  for (int i = 0; i < 1000; ++i) words += "abcdefghi ";
  const std::string one = "<speech id=\"s1\"><text>" + words + "</text></speech>";
  ASSERT_TRUE(parse_block(block(one)).block);
  const ParseResult r =
      parse_block(block(one + "<speech id=\"s2\"><text>" + words + "</text></speech>"));
  EXPECT_FALSE(r.block);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_EQ(r.warnings.back().type, kParsing);
  EXPECT_EQ(r.warnings.back().id, "b1");
  EXPECT_TRUE(contains(r.warnings.back().description, "kMaxSpeechBytesPerBlock")) << dump(r);
}

TEST(Limits, SpeechSyncMarkersPerBlockAreCapped) {
  auto speech = [](const std::string& id, std::size_t markers) {
    std::string xml = "<speech id=\"" + id + "\"><text>a";
    for (std::size_t i = 0; i < markers; ++i) xml += "<sync id=\"m" + std::to_string(i) + "\"/>";
    return xml + "</text></speech>";
  };
  const std::size_t half = 1024 / 2;  // kMaxSpeechSyncsPerBlock, internal to the parser
  ASSERT_TRUE(parse_block(block(speech("s1", half) + speech("s2", half))).block);
  const ParseResult r = parse_block(block(speech("s1", half) + speech("s2", half + 1)));
  EXPECT_FALSE(r.block);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_TRUE(contains(r.warnings.back().description, "kMaxSpeechSyncsPerBlock")) << dump(r);
}

TEST(Limits, ConstraintPointsPerBlockAreCapped) {
  std::string syncs;
  for (std::size_t i = 0; i < kMaxConstraintPoints; ++i) syncs += "<sync ref=\"w:end\"/>";
  const std::string body = "<wait id=\"w\" end=\"1\"/><wait id=\"v\" end=\"1\"/><constraint id=\"c\">"
                           "<synchronize ref=\"v:end\">";
  const ParseResult r = parse_block(block(body + syncs + "</synchronize></constraint>"));
  EXPECT_FALSE(r.block);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_TRUE(contains(r.warnings.back().description, "kMaxConstraintPoints")) << dump(r);

  syncs.resize(syncs.size() - std::string("<sync ref=\"w:end\"/>").size());
  EXPECT_TRUE(parse_block(block(body + syncs + "</synchronize></constraint>")).block);
}

TEST(Limits, LongValuesAreCutInWarnings) {
  const std::string huge(100000, 'x');
  const ParseResult r = parse_block(block("<faceFacs id=\"f\" au=\"1\" amount=\"" + huge + "\"/>"));
  ASSERT_TRUE(r.block) << dump(r);
  ASSERT_FALSE(r.warnings.empty());
  for (const Warning& w : r.warnings) EXPECT_LT(w.description.size(), 400u) << w.description;
  EXPECT_TRUE(contains(r.warnings[0].description, "(100000 bytes)")) << dump(r);
}

// ---- UTF-8 and control characters -------------------------------------------------------------

TEST(Utf8Input, MalformedIdsAreRefused) {
  const char* const documents[] = {
      // block id
      "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"b\xFF\"><wait id=\"w\"/></bml>",
      // behaviour id: overlong '/'
      "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"b\"><wait id=\"w\xC0\xAF\"/></bml>",
      // speech sync id: a surrogate
      "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"b\"><speech id=\"s\"><text>a "
      "<sync id=\"m\xED\xA0\x80\"/> b</text></speech></bml>",
      // a reference
      "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"b\"><wait id=\"w\"/>"
      "<wait id=\"v\" start=\"w\xE2\x82:end\"/></bml>",
      // an element name
      "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"b\"><wa\xF8it id=\"w\"/></bml>",
  };
  for (const char* xml : documents) {
    const ParseResult r = parse_block(xml);
    static_cast<void>(r);
    EXPECT_FALSE(r.block) << sanitize_utf8(xml);
    ASSERT_EQ(r.warnings.size(), 1u) << sanitize_utf8(dump(r));
    EXPECT_EQ(r.warnings[0].type, kParsing);
    EXPECT_TRUE(contains(r.warnings[0].description, "not UTF-8")) << sanitize_utf8(dump(r));
    expect_clean_warnings(r);
  }
}

TEST(Utf8Input, MalformedTextAndValuesAreRefused) {
  const std::string documents[] = {
      block("<speech id=\"s\"><text>caf\xE9 au lait</text></speech>"),  // Latin-1 byte
      block("<speech id=\"s\"><text>bell &#7; here</text></speech>"),   // control by reference
      block("<speech id=\"s\"><text>raw \x01 control</text></speech>"),
      block("<gaze id=\"g\" target=\"cam\xFF\xFE\"/>"),
      block("<gaze id=\"g\" target=\"a&#27;[31m\"/>"),  // an escape sequence for a terminal
      block("<wait id=\"w\"/>", "characterId=\"\x80\""),
  };
  for (const std::string& xml : documents) {
    const ParseResult r = parse_block(xml);
    static_cast<void>(r);
    EXPECT_FALSE(r.block) << sanitize_utf8(xml);
    ASSERT_EQ(r.warnings.size(), 1u) << sanitize_utf8(dump(r));
    EXPECT_EQ(r.warnings[0].id, "b1");
    expect_clean_warnings(r);
  }
}

TEST(Utf8Input, WellFormedNonAsciiIsKept) {
  const ParseResult r = parse_block(block(
      "<speech id=\"sp\xC3\xA9\"><text>caf\xC3\xA9\t<sync id=\"m\xE2\x82\xAC\"/>\n"
      "na\xC3\xAFve \xF0\x9F\x98\x80</text></speech>",
      "characterId=\"\xE5\xA5\xB3\""));
  ASSERT_TRUE(r.block) << dump(r);
  EXPECT_TRUE(r.warnings.empty()) << dump(r);
  EXPECT_EQ(r.block->characterId, "\xE5\xA5\xB3");
  const Behaviour* s = find_behaviour(r, "sp\xC3\xA9");
  ASSERT_NE(s, nullptr);
  ASSERT_EQ(s->speech.size(), 4u);
  EXPECT_EQ(s->speech[0].text, "caf\xC3\xA9");
  EXPECT_EQ(s->speech[1].text, "m\xE2\x82\xAC");
}

TEST(Utf8Input, BadBytesInANonXmlDocumentAreNotEchoed) {
  // Not XML, and the id in the first tag is malformed: no id rather than the bytes.
  const ParseResult r = parse_block("<bml id=\"b\xFF\"><wait");
  EXPECT_FALSE(r.block);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0].id, "");
  expect_clean_warnings(r);
}

}  // namespace
}  // namespace vagus::bml
