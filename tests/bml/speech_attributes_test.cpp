// Speech voice settings: xml:lang (standard, inherited), vg:voice and vg:rate (Vagus).
#include <gtest/gtest.h>

#include "bml_test_util.h"
#include "vagus/bml/ast.h"

namespace vagus::bml {
namespace {

using test::attribute;
using test::block;
using test::find_behaviour;

TEST(SpeechAttributes, LanguageIsInheritedFromTheNearestAncestor) {
  const ParseResult r = parse_block(block(
      R"(<speech id="a"><text>hello</text></speech>
         <required xml:lang="de"><speech id="b"><text>hallo</text></speech></required>
         <speech id="c" xml:lang="FR-ca"><text>salut</text></speech>
         <speech id="d" xml:lang=""><text>hi</text></speech>)",
      R"(xml:lang="en-GB")"));
  ASSERT_TRUE(r.block);
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_EQ(attribute(*find_behaviour(r, "a"), "xml:lang"), "en-gb");
  EXPECT_EQ(attribute(*find_behaviour(r, "b"), "xml:lang"), "de");
  EXPECT_EQ(attribute(*find_behaviour(r, "c"), "xml:lang"), "fr-ca");
  EXPECT_EQ(attribute(*find_behaviour(r, "d"), "xml:lang"), "<absent>");  // explicitly none
}

TEST(SpeechAttributes, NoLanguageGivenLeavesItAbsent) {
  const ParseResult r = parse_block(block(R"(<speech id="a"><text>hello</text></speech>)"));
  ASSERT_TRUE(r.block);
  EXPECT_EQ(attribute(*find_behaviour(r, "a"), "xml:lang"), "<absent>");
  // xml:lang on a non-speech behaviour means nothing to it and is not reported.
  const ParseResult g = parse_block(block(R"(<gaze id="g" target="camera" xml:lang="fr"/>)"));
  EXPECT_TRUE(g.warnings.empty());
  EXPECT_EQ(attribute(*find_behaviour(g, "g"), "xml:lang"), "<absent>");
}

TEST(SpeechAttributes, MalformedLanguageTagIsReported) {
  for (const char* tag : {"en_US", "-en", "en--us", "e1", "toolongsubtag", "en-", "fr ca"}) {
    const ParseResult r = parse_block(
        block(std::string(R"(<speech id="a" xml:lang=")") + tag + R"("><text>hello</text></speech>)"));
    ASSERT_TRUE(r.block) << tag;
    const Behaviour* a = find_behaviour(r, "a");
    ASSERT_NE(a, nullptr) << tag;  // the speech is kept, with the default voice
    EXPECT_EQ(attribute(*a, "xml:lang"), "<absent>") << tag;
    ASSERT_EQ(r.warnings.size(), 1u) << tag;
    EXPECT_EQ(r.warnings[0].type, WarningType::ParsingFailure);
    EXPECT_TRUE(test::contains(r.warnings[0].description, "language tag")) << tag;
  }
}

TEST(SpeechAttributes, VoiceAndRate) {
  const ParseResult r = parse_block(block(
      R"(<speech id="a" vg:voice="en-us" vg:rate="150"><text>hello</text></speech>
         <speech id="b" vg:rate="1000"><text>fast</text></speech>
         <speech id="c" vg:rate="slow"><text>slow</text></speech>)"));
  ASSERT_TRUE(r.block);
  const Behaviour* a = find_behaviour(r, "a");
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(attribute(*a, "vg:voice"), "en-us");
  EXPECT_EQ(attribute(*a, "vg:rate"), "150");
  const Behaviour* b = find_behaviour(r, "b");
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(attribute(*b, "vg:rate"), "450");  // clamped to espeak-ng's range
  EXPECT_NE(test::find_warning(r, WarningType::ParsingFailure, "b1:b"), nullptr);
  const Behaviour* c = find_behaviour(r, "c");
  ASSERT_NE(c, nullptr);  // an unusable optional attribute is ignored
  EXPECT_EQ(attribute(*c, "vg:rate"), "<absent>");
  EXPECT_EQ(r.warnings.size(), 2u);
}

TEST(SpeechAttributes, VoiceSettingsBelongToSpeechOnly) {
  const ParseResult r = parse_block(block(R"(<gaze id="g" target="camera" vg:rate="150"/>)"));
  ASSERT_TRUE(r.block);
  EXPECT_EQ(test::count_warnings(r, WarningType::CustomAttributeNotSupported), 1);
}

}  // namespace
}  // namespace vagus::bml
