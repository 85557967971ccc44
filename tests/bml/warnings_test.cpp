// Every warning the parser emits, and how each malformed input is answered.
#include <gtest/gtest.h>

#include "bml_test_util.h"

namespace vagus::bml {
namespace {

using test::attribute;
using test::block;
using test::contains;
using test::count_warnings;
using test::dump;
using test::find_behaviour;
using test::find_warning;

constexpr WarningType kParsing = WarningType::ParsingFailure;

// ---- the document as a whole: no block --------------------------------------------------

TEST(NoBlock, NotXml) {
  const ParseResult r = parse_block("this is not <xml");
  EXPECT_FALSE(r.block);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0].type, kParsing);
  EXPECT_TRUE(contains(r.warnings[0].description, "not well-formed")) << dump(r);
}

TEST(NoBlock, EmptyDocument) {
  for (const char* xml : {"", "   \n", "<!-- nothing -->"}) {
    const ParseResult r = parse_block(xml);
    EXPECT_FALSE(r.block) << xml;
    ASSERT_EQ(r.warnings.size(), 1u) << xml;
    EXPECT_EQ(r.warnings[0].type, kParsing);
  }
}

TEST(NoBlock, TruncatedDocumentKeepsTheBlockId) {
  const ParseResult r = parse_block(
      "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"bml7\">"
      "<gaze id=\"g1\" target=\"c\"/>");
  EXPECT_FALSE(r.block);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0].id, "bml7");
  EXPECT_TRUE(contains(r.warnings[0].description, "line 1")) << dump(r);
}

TEST(NoBlock, MismatchedTagsNameTheLine) {
  const ParseResult r = parse_block("<bml id=\"b\">\n<gaze id=\"g\">\n</head>\n</bml>");
  EXPECT_FALSE(r.block);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0].id, "b");
  EXPECT_TRUE(contains(r.warnings[0].description, "line 3")) << dump(r);
}

TEST(NoBlock, RootIsNotBml) {
  const ParseResult r = parse_block(
      "<act xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\"><bml id=\"b1\"/></act>");
  EXPECT_FALSE(r.block);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_TRUE(contains(r.warnings[0].description, "<act>")) << dump(r);
}

TEST(NoBlock, BmlInAForeignNamespace) {
  const ParseResult r = parse_block("<bml xmlns=\"urn:other\" id=\"b1\"/>");
  EXPECT_FALSE(r.block);
  EXPECT_TRUE(contains(r.warnings.at(0).description, "urn:other")) << dump(r);
}

TEST(NoBlock, TwoRootElements) {
  const ParseResult r = parse_block("<bml id=\"a\"/><bml id=\"b\"/>");
  EXPECT_FALSE(r.block);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_TRUE(contains(r.warnings[0].description, "more than one")) << dump(r);
}

TEST(NoBlock, NoId) {
  for (const char* xml : {"<bml/>", "<bml id=\"\"/>", "<bml id=\"  \"><gaze id=\"g\"/></bml>"}) {
    const ParseResult r = parse_block(xml);
    EXPECT_FALSE(r.block) << xml;
    ASSERT_EQ(r.warnings.size(), 1u) << xml;
    EXPECT_EQ(r.warnings[0].type, kParsing);
    EXPECT_EQ(r.warnings[0].id, "");
    EXPECT_TRUE(contains(r.warnings[0].description, "no id"));
  }
}

TEST(NoBlock, BadBlockId) {
  const ParseResult r = parse_block("<bml id=\"my block\"/>");
  EXPECT_FALSE(r.block);
  EXPECT_TRUE(contains(r.warnings.at(0).description, "not a valid id"));
}

TEST(NoBlock, TooLarge) {
  std::string xml = "<bml id=\"big\">";
  xml.append(kMaxDocumentBytes, ' ');
  xml += "</bml>";
  const ParseResult r = parse_block(xml);
  EXPECT_FALSE(r.block);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0].id, "big");
  EXPECT_TRUE(contains(r.warnings[0].description, "exceeds the limit"));
}

TEST(NoBlock, TooManyBehaviours) {
  std::string body;
  for (std::size_t i = 0; i <= kMaxParsedBehaviours; ++i) {
    body += "<wait id=\"w" + std::to_string(i) + "\"/>";
  }
  const ParseResult r = parse_block(block(body));
  EXPECT_FALSE(r.block);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_TRUE(contains(r.warnings.back().description, "more than")) << dump(r);
  EXPECT_EQ(r.warnings.back().id, "b1");
}

TEST(NoBlock, RequiredBehaviourThatCannotBeParsed) {
  const ParseResult r = parse_block(
      block("<gaze id=\"g1\" target=\"c\"/><required><ext:faceFacs id=\"f1\" au=\"x\"/>"
            "</required>"));
  EXPECT_FALSE(r.block);
  ASSERT_EQ(r.warnings.size(), 2u) << dump(r);
  EXPECT_EQ(r.warnings[0].id, "b1:f1");
  EXPECT_EQ(r.warnings[1].id, "b1");
  EXPECT_TRUE(contains(r.warnings[1].description, "required 'f1'")) << dump(r);
}

TEST(NoBlock, RequiredUnknownElement) {
  const ParseResult r =
      parse_block(block("<required><x:foo xmlns:x=\"urn:x\" id=\"a\"/></required>"));
  EXPECT_FALSE(r.block);
  EXPECT_NE(find_warning(r, WarningType::CustomBehaviourNotSupported, "b1:a"), nullptr);
}

TEST(NoBlock, RequiredConstraintThatCannotBeParsed) {
  const ParseResult r = parse_block(
      block("<required><constraint id=\"c1\"><before ref=\"a:end\"><sync ref=\"b:??\"/>"
            "</before></constraint></required>"));
  EXPECT_FALSE(r.block);
  EXPECT_NE(find_warning(r, kParsing, "b1:c1"), nullptr) << dump(r);
}

// ---- one behaviour dropped, the rest of the block kept -----------------------------------

TEST(Dropped, BehaviourWithoutId) {
  const ParseResult r = parse_block(block("<gaze target=\"c\"/><head id=\"h\" lexeme=\"NOD\"/>"));
  ASSERT_TRUE(r.block);
  EXPECT_EQ(r.block->behaviours.size(), 1u);
  const Warning* w = find_warning(r, kParsing, "b1");
  ASSERT_TRUE(w) << dump(r);
  EXPECT_TRUE(contains(w->description, "<gaze> has no id"));
}

TEST(Dropped, BadBehaviourId) {
  const ParseResult r = parse_block(block("<gaze id=\"g:1\" target=\"c\"/>"));
  ASSERT_TRUE(r.block);
  EXPECT_TRUE(r.block->behaviours.empty());
  EXPECT_EQ(count_warnings(r, kParsing), 1);
}

TEST(Dropped, DuplicateIds) {
  const ParseResult r = parse_block(block(
      "<gaze id=\"x\" target=\"c\"/>\n<head id=\"x\" lexeme=\"NOD\"/>"
      "<constraint id=\"x\"><after ref=\"x:end\"><sync ref=\"y:start\"/></after></constraint>"
      "<wait id=\"y\"/>"));
  ASSERT_TRUE(r.block);
  ASSERT_EQ(r.block->behaviours.size(), 2u);
  EXPECT_EQ(r.block->behaviours[0].type, BehaviourType::Gaze);
  EXPECT_TRUE(r.block->constraints.empty());
  EXPECT_EQ(count_warnings(r, kParsing), 2) << dump(r);
  const Warning* w = find_warning(r, kParsing, "b1:x");
  ASSERT_TRUE(w);
  EXPECT_TRUE(contains(w->description, "already used at line 1")) << w->description;
}

TEST(Dropped, BadTimeReference) {
  const ParseResult r = parse_block(
      block("<gesture id=\"g1\" lexeme=\"BEAT\" stroke=\"s1:w2+\"/><wait id=\"w\"/>"));
  ASSERT_TRUE(r.block);
  EXPECT_FALSE(find_behaviour(r, "g1"));
  EXPECT_TRUE(find_behaviour(r, "w"));
  const Warning* w = find_warning(r, kParsing, "b1:g1");
  ASSERT_TRUE(w) << dump(r);
  EXPECT_TRUE(contains(w->description, "stroke='s1:w2+'"));
  EXPECT_TRUE(contains(w->description, "bad offset"));
}

TEST(Dropped, BadAbsoluteTime) {
  const ParseResult r = parse_block(block("<wait id=\"w\" end=\"2 seconds\"/>"));
  ASSERT_TRUE(r.block);
  EXPECT_TRUE(r.block->behaviours.empty());
  EXPECT_NE(find_warning(r, kParsing, "b1:w"), nullptr);
}

struct MissingCase {
  const char* xml;
  const char* needs;
};

class MissingRequiredAttribute : public ::testing::TestWithParam<MissingCase> {};

TEST_P(MissingRequiredAttribute, DropsTheBehaviour) {
  const ParseResult r = parse_block(block(GetParam().xml));
  ASSERT_TRUE(r.block);
  EXPECT_TRUE(r.block->behaviours.empty()) << GetParam().xml;
  EXPECT_TRUE(test::has_warning(r, kParsing, "b1:x", GetParam().needs)) << dump(r);
}

INSTANTIATE_TEST_SUITE_P(
    Attributes, MissingRequiredAttribute,
    ::testing::Values(MissingCase{"<faceLexeme id=\"x\"/>", "'lexeme'"},
                      MissingCase{"<face id=\"x\" amount=\"1\"/>", "'lexeme'"},
                      MissingCase{"<faceShift id=\"x\"/>", "'lexeme'"},
                      MissingCase{"<ext:faceFacs id=\"x\" amount=\"1\"/>", "'au'"},
                      MissingCase{"<gaze id=\"x\"/>", "'target'"},
                      MissingCase{"<gazeShift id=\"x\" target=\"\"/>", "is empty"},
                      MissingCase{"<head id=\"x\"/>", "'lexeme'"},
                      MissingCase{"<headDirectionShift id=\"x\"/>", "at least one of target, yaw"},
                      MissingCase{"<gesture id=\"x\"/>", "'lexeme'"},
                      MissingCase{"<pointing id=\"x\"/>", "'target'"},
                      MissingCase{"<locomotion id=\"x\"/>", "'target'"},
                      MissingCase{"<posture id=\"x\"/>", "<stance> or a <pose>"},
                      MissingCase{"<postureShift id=\"x\"><stance type=\"FLYING\"/>"
                                  "</postureShift>",
                                  "<stance> or a <pose>"},
                      MissingCase{"<vg:ans id=\"x\"/>", "at least one of sympathetic"},
                      MissingCase{"<vg:ansShift id=\"x\" sympathetic=\"lots\"/>",
                                  "not a number"},
                      MissingCase{"<vg:effector id=\"x\" value=\"1\"/>", "'name'"},
                      MissingCase{"<vg:effector id=\"x\" name=\"heart\" value=\"1\"/>",
                                  "not one of skinTone, pupil"},
                      MissingCase{"<vg:effectorShift id=\"x\" name=\"pupil\"/>", "'value'"},
                      MissingCase{"<vg:emotion id=\"x\" amount=\"1\"/>", "'name'"},
                      MissingCase{"<vg:light id=\"x\"/>", "'luminance'"},
                      MissingCase{"<vg:appraisal id=\"x\"/>", "at least one of novelty"},
                      MissingCase{"<vg:animation id=\"x\"/>", "'name'"},
                      MissingCase{"<vg:target id=\"x\"/>", "'position'"},
                      MissingCase{"<vg:target id=\"x\" position=\"1 2\"/>", "three numbers"},
                      MissingCase{"<vg:target id=\"x\" position=\"1 2 z\"/>", "three numbers"},
                      MissingCase{"<ext:faceFacs id=\"x\" au=\"12.5\"/>", "whole number"},
                      MissingCase{"<ext:faceFacs id=\"x\" au=\"0\"/>", "outside 1..99"},
                      MissingCase{"<ext:faceFacs id=\"x\" au=\"200\"/>", "outside 1..99"},
                      MissingCase{"<faceLexeme id=\"x\" lexeme=\"raise brows\"/>",
                                  "not a lexeme name"}));

TEST(Dropped, EmptySpeech) {
  for (const char* body : {"<speech id=\"x\"/>", "<speech id=\"x\"><text/></speech>",
                           "<speech id=\"x\"><text>  \n </text></speech>",
                           "<speech id=\"x\"><text><sync id=\"a\"/></text></speech>"}) {
    const ParseResult r = parse_block(block(body));
    ASSERT_TRUE(r.block) << body;
    EXPECT_TRUE(r.block->behaviours.empty()) << body;
    EXPECT_NE(find_warning(r, kParsing, "b1:x"), nullptr) << body << dump(r);
  }
}

// ---- values clamped, attributes ignored ----------------------------------------------------

struct ClampCase {
  const char* xml;
  const char* name;
  const char* value;
};

class OutOfRange : public ::testing::TestWithParam<ClampCase> {};

TEST_P(OutOfRange, IsClampedWithAWarning) {
  const ParseResult r = parse_block(block(GetParam().xml));
  const Behaviour* b = find_behaviour(r, "x");
  ASSERT_TRUE(b) << dump(r);
  EXPECT_EQ(attribute(*b, GetParam().name), GetParam().value);
  const Warning* w = find_warning(r, kParsing, "b1:x");
  ASSERT_TRUE(w) << dump(r);
  EXPECT_TRUE(contains(w->description, "clamped to")) << w->description;
}

INSTANTIATE_TEST_SUITE_P(
    Ranges, OutOfRange,
    ::testing::Values(
        ClampCase{"<ext:faceFacs id=\"x\" au=\"12\" amount=\"1.5\"/>", "amount", "1"},
        ClampCase{"<ext:faceFacs id=\"x\" au=\"12\" amount=\"-0.2\"/>", "amount", "0"},
        ClampCase{"<faceLexeme id=\"x\" lexeme=\"OPEN_LIPS\" amount=\"3\"/>", "amount", "1"},
        ClampCase{"<head id=\"x\" lexeme=\"NOD\" repetition=\"0\"/>", "repetition", "1"},
        ClampCase{"<head id=\"x\" lexeme=\"NOD\" repetition=\"1000\"/>", "repetition", "20"},
        ClampCase{"<gaze id=\"x\" target=\"c\" offsetAngle=\"270\"/>", "offsetAngle", "180"},
        ClampCase{"<headDirectionShift id=\"x\" yaw=\"-200\"/>", "yaw", "-180"},
        ClampCase{"<vg:ans id=\"x\" sympathetic=\"150\"/>", "sympathetic", "100"},
        ClampCase{"<vg:ansShift id=\"x\" parasympathetic=\"-5\"/>", "parasympathetic", "0"},
        ClampCase{"<vg:effector id=\"x\" name=\"sweat\" value=\"2\"/>", "value", "1"},
        ClampCase{"<vg:tears id=\"x\" frequency=\"50\"/>", "frequency", "10"},
        ClampCase{"<vg:tears id=\"x\" frequency=\"-1\"/>", "frequency", "0"},
        ClampCase{"<vg:emotion id=\"x\" name=\"anger\" amount=\"7\"/>", "amount", "1"},
        ClampCase{"<vg:light id=\"x\" luminance=\"-3\"/>", "luminance", "0"},
        ClampCase{"<vg:light id=\"x\" luminance=\"1e9\"/>", "luminance", "100000"},
        ClampCase{"<vg:appraisal id=\"x\" novelty=\"2\"/>", "novelty", "1"},
        ClampCase{"<vg:appraisal id=\"x\" pleasantness=\"-2\"/>", "pleasantness", "-1"},
        ClampCase{"<vg:animation id=\"x\" name=\"a\" speed=\"0\"/>", "speed", "0.01"},
        ClampCase{"<vg:animation id=\"x\" name=\"a\" amount=\"1.2\"/>", "amount", "1"}));

TEST(Ignored, BadOptionalValueKeepsTheBehaviour) {
  const ParseResult r = parse_block(block(
      "<ext:faceFacs id=\"f\" au=\"12\" side=\"MIDDLE\" amount=\"much\"/>"
      "<gaze id=\"g\" target=\"c\" influence=\"FEET\"/>"));
  const Behaviour* f = find_behaviour(r, "f");
  ASSERT_TRUE(f) << dump(r);
  EXPECT_EQ(attribute(*f, "side"), "<absent>");
  EXPECT_EQ(attribute(*f, "amount"), "<absent>");
  ASSERT_TRUE(find_behaviour(r, "g"));
  EXPECT_EQ(count_warnings(r, kParsing), 3) << dump(r);
  EXPECT_TRUE(contains(r.warnings[0].description, "not one of LEFT, RIGHT, BOTH"));
}

TEST(Ignored, BadComposition) {
  const ParseResult r = parse_block(block("", "composition=\"SOMETIMES\""));
  ASSERT_TRUE(r.block);
  EXPECT_EQ(r.block->composition, Composition::Merge);
  const Warning* w = find_warning(r, kParsing, "b1");
  ASSERT_TRUE(w);
  EXPECT_TRUE(contains(w->description, "MERGE used"));
}

TEST(Ignored, ForeignAttributeOnAKnownBehaviour) {
  const ParseResult r = parse_block(block(
      "<gaze xmlns:x=\"urn:x\" id=\"g\" target=\"c\" x:speed=\"2\" vg:speed=\"3\"/>"));
  const Behaviour* g = find_behaviour(r, "g");
  ASSERT_TRUE(g);
  EXPECT_EQ(g->attributes.size(), 1u);  // target only
  EXPECT_EQ(count_warnings(r, WarningType::CustomAttributeNotSupported), 2) << dump(r);
  EXPECT_TRUE(contains(r.warnings[0].description, "urn:x"));
}

TEST(Ignored, ForeignAttributeOnTheBlock) {
  const ParseResult r = parse_block(block("", "xmlns:x=\"urn:x\" x:priority=\"1\" mode=\"a\""));
  ASSERT_TRUE(r.block);
  EXPECT_EQ(count_warnings(r, WarningType::CustomAttributeNotSupported), 2) << dump(r);
}

TEST(Ignored, UnknownAttributeOfTheOwnNamespaceIsKeptAndReported) {
  const ParseResult r =
      parse_block(block("<gesture id=\"g\" lexeme=\"BEAT\" stroke_start=\"1\" color=\"red\"/>"));
  const Behaviour* g = find_behaviour(r, "g");
  ASSERT_TRUE(g);
  EXPECT_EQ(attribute(*g, "stroke_start"), "1");
  EXPECT_EQ(attribute(*g, "color"), "red");
  EXPECT_TRUE(g->timing.empty());
  EXPECT_EQ(count_warnings(r, WarningType::CustomAttributeNotSupported), 2) << dump(r);
}

TEST(Ignored, SyncPointOfAnotherType) {
  const ParseResult r =
      parse_block(block("<faceLexeme id=\"f\" lexeme=\"OPEN_LIPS\" stroke=\"1\"/>"));
  const Behaviour* f = find_behaviour(r, "f");
  ASSERT_TRUE(f);
  EXPECT_TRUE(f->timing.empty());
  const Warning* w = find_warning(r, WarningType::CustomAttributeNotSupported, "b1:f");
  ASSERT_TRUE(w);
  EXPECT_TRUE(contains(w->description, "not a sync point of <faceLexeme> (start, attackPeak"));
}

TEST(Ignored, UndeclaredAttributePrefix) {
  const ParseResult r = parse_block(block("<gaze id=\"g\" target=\"c\" q:x=\"1\"/>"));
  ASSERT_TRUE(find_behaviour(r, "g"));
  EXPECT_EQ(count_warnings(r, kParsing), 1) << dump(r);
}

TEST(Ignored, RepeatedAttributeThroughAPrefix) {
  const ParseResult r = parse_block(block("<vg:ans id=\"a\" sympathetic=\"10\" "
                                          "vg:sympathetic=\"90\"/>"));
  const Behaviour* a = find_behaviour(r, "a");
  ASSERT_TRUE(a);
  EXPECT_EQ(attribute(*a, "sympathetic"), "10");
  EXPECT_TRUE(contains(r.warnings.at(0).description, "given twice"));
}

TEST(Ignored, SpeechSyncProblems) {
  const ParseResult r = parse_block(block(
      "<speech id=\"s\"><text>a <sync/> b <sync id=\"m\"/> c <sync id=\"m\"/> d "
      "<sync id=\"start\"/> e <sync id=\"9x\"/></text><text>again</text><foo/></speech>"));
  const Behaviour* s = find_behaviour(r, "s");
  ASSERT_TRUE(s) << dump(r);
  int syncs = 0;
  for (const SpeechToken& t : s->speech) syncs += t.kind == SpeechToken::Kind::Sync;
  EXPECT_EQ(syncs, 1);
  EXPECT_EQ(s->speech.size(), 6u);  // five words and the one good marker
  EXPECT_EQ(count_warnings(r, kParsing), 6) << dump(r);
}

TEST(Ignored, StrayChildrenAndText) {
  const ParseResult r = parse_block(block(
      "hello<gaze id=\"g\" target=\"c\"><lexeme/><x:y xmlns:x=\"urn:x\"/>"
      "<description type=\"t\"/></gaze>"));
  ASSERT_TRUE(find_behaviour(r, "g"));
  EXPECT_EQ(count_warnings(r, kParsing), 2) << dump(r);  // the text and <lexeme>
}

TEST(Ignored, PostureChildren) {
  const ParseResult r = parse_block(block(
      "<posture id=\"p\"><stance type=\"STANDING\"/><stance type=\"SITTING\"/>"
      "<pose part=\"ARMS\"/><pose part=\"HEAD\" lexeme=\"TILTED\"/>"
      "<pose part=\"HEAD\" lexeme=\"UP\"/><stanza/></posture>"));
  const Behaviour* p = find_behaviour(r, "p");
  ASSERT_TRUE(p) << dump(r);
  EXPECT_EQ(attribute(*p, "stance"), "STANDING");
  EXPECT_EQ(attribute(*p, "pose.HEAD"), "TILTED");
  EXPECT_EQ(count_warnings(r, kParsing), 4) << dump(r);
}

// ---- unknown elements ---------------------------------------------------------------------

TEST(UnknownElement, ForeignNamespaceBehaviour) {
  const ParseResult r = parse_block(block(
      "<x:blush xmlns:x=\"urn:x\" id=\"z\"/><gaze id=\"g\" target=\"c\"/>"));
  ASSERT_TRUE(r.block);
  EXPECT_EQ(r.block->behaviours.size(), 1u);
  const Warning* w = find_warning(r, WarningType::CustomBehaviourNotSupported, "b1:z");
  ASSERT_TRUE(w) << dump(r);
  EXPECT_TRUE(contains(w->description, "urn:x"));
}

TEST(UnknownElement, UnknownVagusOrCoreExtensionElement) {
  const ParseResult r = parse_block(block("<vg:heartbeat id=\"z\"/><ext:bodyFacs id=\"y\"/>"));
  ASSERT_TRUE(r.block);
  EXPECT_TRUE(r.block->behaviours.empty());
  EXPECT_EQ(count_warnings(r, WarningType::CustomBehaviourNotSupported), 2) << dump(r);
}

TEST(UnknownElement, CoreNamespaceMisspelling) {
  const ParseResult r = parse_block(block("<faceLexem id=\"z\" lexeme=\"OPEN_LIPS\"/>"));
  ASSERT_TRUE(r.block);
  EXPECT_TRUE(r.block->behaviours.empty());
  const Warning* w = find_warning(r, kParsing, "b1:z");
  ASSERT_TRUE(w) << dump(r);
  EXPECT_TRUE(contains(w->description, "not a BML 1.0 element"));
}

TEST(UnknownElement, NamesAreCaseSensitive) {
  const ParseResult r = parse_block(block("<Gaze id=\"g\" target=\"c\"/>"
                                          "<gaze ID=\"h\" target=\"c\"/>"));
  ASSERT_TRUE(r.block);
  EXPECT_TRUE(r.block->behaviours.empty()) << dump(r);
  EXPECT_EQ(count_warnings(r, kParsing), 2) << dump(r);
}

TEST(UnknownElement, CoreBehaviourInTheVagusNamespace) {
  const ParseResult r = parse_block(block("<vg:gaze id=\"g\" target=\"c\"/>"));
  EXPECT_NE(find_warning(r, WarningType::CustomBehaviourNotSupported, "b1:g"), nullptr);
}

TEST(UnknownElement, UndeclaredPrefix) {
  const ParseResult r = parse_block(block("<zz:gaze id=\"g\" target=\"c\"/>"));
  ASSERT_TRUE(r.block);
  EXPECT_NE(find_warning(r, kParsing, "b1:g"), nullptr) << dump(r);
}

// ---- constraints ----------------------------------------------------------------------------

TEST(ConstraintWarnings, EachBadGroupIsDroppedAlone) {
  const ParseResult r = parse_block(block(
      "<constraint id=\"c\" kind=\"x\">"
      "<synchronize><sync ref=\"a:start\"/></synchronize>"
      "<before><sync ref=\"a:start\"/></before>"
      "<after ref=\"a:end\"/>"
      "<synchronize ref=\"a:start\"><sync ref=\"b:end:\"/></synchronize>"
      "<synchronize><sync/><sync ref=\"b:end\"/></synchronize>"
      "<synchronise/>"
      "<after ref=\"a:end\"><sync ref=\"b:start\"/><other/></after>"
      "</constraint>"
      "<constraint id=\"d\"/>"));
  ASSERT_TRUE(r.block);
  ASSERT_EQ(r.block->constraints.size(), 1u) << dump(r);
  EXPECT_EQ(r.block->constraints[0].kind, Constraint::Kind::After);
  EXPECT_EQ(count_warnings(r, WarningType::CustomAttributeNotSupported), 1) << dump(r);
  // 5 bad groups, <synchronise>, <other>, and the empty constraint d.
  EXPECT_EQ(count_warnings(r, kParsing), 8) << dump(r);
  EXPECT_NE(find_warning(r, kParsing, "b1:d"), nullptr);
}

TEST(ConstraintWarnings, BadId) {
  const ParseResult r = parse_block(
      block("<constraint id=\"1c\"><after ref=\"a:end\"><sync ref=\"b:start\"/></after>"
            "</constraint>"));
  ASSERT_TRUE(r.block);
  EXPECT_TRUE(r.block->constraints.empty());
  EXPECT_EQ(count_warnings(r, kParsing), 1);
}

TEST(Limits, RequiredNestingIsBounded) {
  std::string body;
  for (int i = 0; i < 40; ++i) body += "<required>";
  body += "<wait id=\"w\"/>";
  for (int i = 0; i < 40; ++i) body += "</required>";
  const ParseResult r = parse_block(block(body));
  EXPECT_FALSE(r.block);
  EXPECT_TRUE(test::has_warning(r, kParsing, "b1", "nested more than 32 deep")) << dump(r);

  // Shallow nesting is read as plain <required>.
  const ParseResult shallow =
      parse_block(block("<required><required><wait id=\"w\"/></required></required>"));
  ASSERT_TRUE(shallow.block) << dump(shallow);
  EXPECT_TRUE(shallow.block->behaviours.at(0).required);
}

TEST(Robustness, EntitiesAreNotExpandedFromADoctype) {
  // No DTD processing: a "billion laughs" document stays small and harmless.
  const ParseResult r = parse_block(
      "<!DOCTYPE bml [<!ENTITY a \"aaaaaaaaaa\"><!ENTITY b \"&a;&a;&a;&a;&a;&a;\">]>"
      "<bml id=\"b1\"><speech id=\"s\"><text>&b; word</text></speech></bml>");
  ASSERT_TRUE(r.block) << dump(r);
  const Behaviour* s = find_behaviour(r, "s");
  ASSERT_TRUE(s);
  EXPECT_LT(s->speech.at(0).text.size(), 10u);
}

TEST(Robustness, NulBytesAndControlCharacters) {
  static const char kWithNul[] = "<bml id=\"b1\">\0<gaze/></bml>";
  const std::string xml(kWithNul, sizeof kWithNul - 1);
  const ParseResult r = parse_block(xml);
  EXPECT_FALSE(r.warnings.empty());
  const ParseResult r2 = parse_block(std::string_view("\x01\x02\xff\xfe<bml", 8));
  EXPECT_FALSE(r2.block);
  EXPECT_EQ(r2.warnings.size(), 1u);
}

// ---- limits ------------------------------------------------------------------------------

TEST(Limits, WarningsAreCapped) {
  std::string body;
  for (std::size_t i = 0; i < kMaxWarnings + 50; ++i) {
    body += "<gaze id=\"g" + std::to_string(i) + "\"/>";
  }
  const ParseResult r = parse_block(block(body));
  ASSERT_TRUE(r.block);
  EXPECT_EQ(r.warnings.size(), kMaxWarnings + 1);
  EXPECT_TRUE(contains(r.warnings.back().description, "not reported"));
}

TEST(Limits, CappedWarningsStillExplainAMissingBlock) {
  std::string body;
  for (std::size_t i = 0; i < kMaxWarnings + 5; ++i) {
    body += "<gaze id=\"g" + std::to_string(i) + "\"/>";
  }
  const ParseResult r = parse_block(block(body + "<required><gaze id=\"r\"/></required>"));
  EXPECT_FALSE(r.block);
  EXPECT_TRUE(contains(r.warnings.back().description, "block not performed"));
}

TEST(Warnings, DescriptionsNameTheLine) {
  const ParseResult r = parse_block(block("\n\n<gaze id=\"g\"/>"));
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_TRUE(contains(r.warnings[0].description, "line 3: ")) << r.warnings[0].description;
}

TEST(Warnings, AreInDocumentOrder) {
  const ParseResult r = parse_block(block(
      "<gaze id=\"a\"/><x:q xmlns:x=\"urn:x\" id=\"b\"/><head id=\"c\"/>"));
  ASSERT_EQ(r.warnings.size(), 3u) << dump(r);
  EXPECT_EQ(r.warnings[0].id, "b1:a");
  EXPECT_EQ(r.warnings[1].id, "b1:b");
  EXPECT_EQ(r.warnings[2].id, "b1:c");
}

}  // namespace
}  // namespace vagus::bml
