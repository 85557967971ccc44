// Every behaviour element, its timing attributes and its own attributes.
#include <gtest/gtest.h>

#include "bml_test_util.h"

namespace vagus::bml {
namespace {

using test::attribute;
using test::block;
using test::dump;
using test::find_behaviour;
using test::find_sync;

ParseResult parse_clean(const std::string& xml) {
  ParseResult result = parse_block(xml);
  EXPECT_TRUE(result.block) << dump(result);
  EXPECT_TRUE(result.warnings.empty()) << dump(result);
  return result;
}

TEST(Block, SimpleBlock) {
  const ParseResult r = parse_clean(block("<faceLexeme id=\"f1\" lexeme=\"RAISE_BROWS\"/>",
                                          "characterId=\"ict\" composition=\"APPEND\""));
  ASSERT_TRUE(r.block);
  EXPECT_EQ(r.block->id, "b1");
  EXPECT_EQ(r.block->characterId, "ict");
  EXPECT_EQ(r.block->composition, Composition::Append);
  ASSERT_EQ(r.block->behaviours.size(), 1u);
  EXPECT_EQ(r.block->behaviours[0].type, BehaviourType::FaceLexeme);
  EXPECT_EQ(r.block->behaviours[0].line, 1);
}

TEST(Block, EmptyBlockIsValid) {
  const ParseResult r = parse_clean(block(""));
  ASSERT_TRUE(r.block);
  EXPECT_TRUE(r.block->behaviours.empty());
  EXPECT_EQ(r.block->composition, Composition::Merge);
}

TEST(Block, CompositionIsCaseInsensitive) {
  EXPECT_EQ(parse_clean(block("", "composition=\"replace\"")).block->composition,
            Composition::Replace);
  EXPECT_EQ(parse_clean(block("", "composition=\" Merge \"")).block->composition,
            Composition::Merge);
  EXPECT_EQ(parse_clean(block("", "composition=\"aPPend\"")).block->composition,
            Composition::Append);
}

TEST(Block, NoNamespaceIsReadAsCore) {
  const ParseResult r = parse_clean("<bml id=\"b1\"><gaze id=\"g1\" target=\"camera\"/></bml>");
  ASSERT_TRUE(r.block);
  EXPECT_EQ(r.block->behaviours.size(), 1u);
}

TEST(Block, PrefixedCoreNamespace) {
  const ParseResult r = parse_clean(
      "<b:bml xmlns:b=\"http://www.bml-initiative.org/bml/bml-1.0\" b:id=\"b1\">"
      "<b:head b:id=\"h1\" lexeme=\"nod\"/></b:bml>");
  ASSERT_TRUE(r.block);
  EXPECT_EQ(r.block->id, "b1");
  ASSERT_EQ(r.block->behaviours.size(), 1u);
  EXPECT_EQ(attribute(r.block->behaviours[0], "lexeme"), "NOD");
}

TEST(Block, LineNumbersFollowTheDocument) {
  const ParseResult r = parse_clean(
      "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"b1\">\n"
      "  <gaze id=\"g1\" target=\"camera\"/>\n\n"
      "  <head id=\"h1\" lexeme=\"NOD\"/>\n</bml>");
  EXPECT_EQ(find_behaviour(r, "g1")->line, 2);
  EXPECT_EQ(find_behaviour(r, "h1")->line, 4);
}

TEST(Behaviours, BehaviourTypeNamesMatchElements) {
  EXPECT_STREQ(behaviour_type_name(BehaviourType::HeadDirectionShift), "headDirectionShift");
  EXPECT_STREQ(behaviour_type_name(BehaviourType::Target), "target");
}

struct ElementCase {
  const char* xml;
  BehaviourType type;
};

class EveryElement : public ::testing::TestWithParam<ElementCase> {};

TEST_P(EveryElement, ParsesWithoutWarnings) {
  const ParseResult r = parse_clean(block(GetParam().xml));
  ASSERT_TRUE(r.block);
  ASSERT_EQ(r.block->behaviours.size(), 1u) << GetParam().xml;
  EXPECT_EQ(r.block->behaviours[0].type, GetParam().type);
  EXPECT_EQ(r.block->behaviours[0].id, "x");
  EXPECT_FALSE(r.block->behaviours[0].required);
}

INSTANTIATE_TEST_SUITE_P(
    AllTypes, EveryElement,
    ::testing::Values(
        ElementCase{"<face id=\"x\" lexeme=\"RAISE_BROWS\"/>", BehaviourType::Face},
        ElementCase{"<faceLexeme id=\"x\" lexeme=\"OPEN_MOUTH\" amount=\"0.5\"/>",
                    BehaviourType::FaceLexeme},
        ElementCase{"<faceShift id=\"x\" lexeme=\"LOWER_BROWS\"/>", BehaviourType::FaceShift},
        ElementCase{"<ext:faceFacs id=\"x\" au=\"12\" side=\"LEFT\" amount=\"1\"/>",
                    BehaviourType::FaceFacs},
        ElementCase{"<faceFacs id=\"x\" au=\"1\"/>", BehaviourType::FaceFacs},
        ElementCase{"<gaze id=\"x\" target=\"camera\" influence=\"HEAD\"/>",
                    BehaviourType::Gaze},
        ElementCase{"<gazeShift id=\"x\" target=\"t1\"/>", BehaviourType::GazeShift},
        ElementCase{"<head id=\"x\" lexeme=\"SHAKE\" repetition=\"3\"/>", BehaviourType::Head},
        ElementCase{"<headDirectionShift id=\"x\" target=\"t1\"/>",
                    BehaviourType::HeadDirectionShift},
        ElementCase{"<posture id=\"x\"><stance type=\"STANDING\"/></posture>",
                    BehaviourType::Posture},
        ElementCase{"<postureShift id=\"x\"><pose part=\"ARMS\" lexeme=\"ARMS_CROSSED\"/>"
                    "</postureShift>",
                    BehaviourType::PostureShift},
        ElementCase{"<gesture id=\"x\" lexeme=\"BEAT\" mode=\"RIGHT_HAND\"/>",
                    BehaviourType::Gesture},
        ElementCase{"<pointing id=\"x\" target=\"t1\" mode=\"LEFT_HAND\"/>",
                    BehaviourType::Pointing},
        ElementCase{"<speech id=\"x\"><text>Hello world</text></speech>",
                    BehaviourType::Speech},
        ElementCase{"<wait id=\"x\" start=\"1\" end=\"2\"/>", BehaviourType::Wait},
        ElementCase{"<locomotion id=\"x\" target=\"door\" manner=\"WALK\"/>",
                    BehaviourType::Locomotion},
        ElementCase{"<vg:ans id=\"x\" sympathetic=\"80\" parasympathetic=\"10\"/>",
                    BehaviourType::Ans},
        ElementCase{"<vg:ansShift id=\"x\" parasympathetic=\"60\"/>", BehaviourType::AnsShift},
        ElementCase{"<vg:effector id=\"x\" name=\"sweat\" value=\"0.7\"/>",
                    BehaviourType::Effector},
        ElementCase{"<vg:effectorShift id=\"x\" name=\"pupil\" value=\"0.2\"/>",
                    BehaviourType::EffectorShift},
        ElementCase{"<vg:tears id=\"x\" frequency=\"0.5\" side=\"BOTH\"/>",
                    BehaviourType::Tears},
        ElementCase{"<vg:tears id=\"x\"/>", BehaviourType::Tears},
        ElementCase{"<vg:emotion id=\"x\" name=\"fear\" amount=\"0.8\" ans=\"consistent\"/>",
                    BehaviourType::Emotion},
        ElementCase{"<vg:light id=\"x\" luminance=\"250\"/>", BehaviourType::Light},
        ElementCase{"<vg:appraisal id=\"x\" novelty=\"0.9\" pleasantness=\"-0.5\" "
                    "goalConduciveness=\"-1\" copingPotential=\"0.2\" "
                    "normCompatibility=\"1\"/>",
                    BehaviourType::Appraisal},
        ElementCase{"<vg:animation id=\"x\" name=\"smile_loop\" speed=\"1.5\" amount=\"1\"/>",
                    BehaviourType::Animation},
        ElementCase{"<vg:target id=\"x\" position=\"0.1 0.2 0.6\"/>", BehaviourType::Target},
        ElementCase{"<ans xmlns=\"urn:vagus:bml:1.0\" id=\"x\" sympathetic=\"1\"/>",
                    BehaviourType::Ans}));

// Timing attributes: which names are sync points of which type.
struct TimingCase {
  const char* xml;
  std::vector<const char*> syncs;
};

class TimingAttributes : public ::testing::TestWithParam<TimingCase> {};

TEST_P(TimingAttributes, AreRecordedInDocumentOrder) {
  const ParseResult r = parse_clean(block(GetParam().xml));
  ASSERT_TRUE(r.block);
  ASSERT_EQ(r.block->behaviours.size(), 1u);
  const Behaviour& b = r.block->behaviours[0];
  ASSERT_EQ(b.timing.size(), GetParam().syncs.size()) << GetParam().xml;
  for (std::size_t i = 0; i < b.timing.size(); ++i) {
    EXPECT_EQ(b.timing[i].sync, GetParam().syncs[i]);
    EXPECT_TRUE(b.timing[i].value.seconds || b.timing[i].value.ref);
  }
  // Time attributes never end up among the plain attributes.
  for (const char* sync : GetParam().syncs) EXPECT_EQ(b.attributes.count(sync), 0u);
}

INSTANTIATE_TEST_SUITE_P(
    AllFamilies, TimingAttributes,
    ::testing::Values(
        TimingCase{"<faceLexeme id=\"x\" lexeme=\"OPEN_LIPS\" start=\"0\" attackPeak=\"0.2\" "
                   "relax=\"0.8\" end=\"1\"/>",
                   {"start", "attackPeak", "relax", "end"}},
        TimingCase{"<ext:faceFacs id=\"x\" au=\"4\" end=\"2\" start=\"1\"/>", {"end", "start"}},
        TimingCase{"<faceShift id=\"x\" lexeme=\"RAISE_BROWS\" start=\"1\" end=\"2\"/>",
                   {"start", "end"}},
        TimingCase{"<gaze id=\"x\" target=\"c\" start=\"0\" ready=\"0.3\" relax=\"1\" "
                   "end=\"2\"/>",
                   {"start", "ready", "relax", "end"}},
        TimingCase{"<head id=\"x\" lexeme=\"NOD\" start=\"0\" ready=\"0.1\" "
                   "strokeStart=\"0.2\" stroke=\"0.3\" strokeEnd=\"0.4\" relax=\"0.5\" "
                   "end=\"0.6\"/>",
                   {"start", "ready", "strokeStart", "stroke", "strokeEnd", "relax", "end"}},
        TimingCase{"<gesture id=\"x\" lexeme=\"BEAT\" stroke=\"s1:w2\"/>", {"stroke"}},
        TimingCase{"<pointing id=\"x\" target=\"t\" strokeEnd=\"1\"/>", {"strokeEnd"}},
        TimingCase{"<posture id=\"x\" ready=\"1\"><stance type=\"SITTING\"/></posture>",
                   {"ready"}},
        TimingCase{"<locomotion id=\"x\" target=\"t\" start=\"1\" end=\"9\"/>",
                   {"start", "end"}},
        TimingCase{"<vg:ans id=\"x\" sympathetic=\"5\" attackPeak=\"1\"/>", {"attackPeak"}},
        TimingCase{"<vg:effectorShift id=\"x\" name=\"sweat\" value=\"1\" start=\"1\"/>",
                   {"start"}},
        TimingCase{"<vg:target id=\"x\" position=\"0 0 1\" start=\"0\"/>", {"start"}},
        TimingCase{"<speech id=\"x\" start=\"1\" w2=\"2\"><text>one <sync id=\"w2\"/> two"
                   "</text></speech>",
                   {"start", "w2"}}));

TEST(Timing, ReferencesAreParsedIntoTheAst) {
  const ParseResult r = parse_clean(
      block("<gaze id=\"g1\" target=\"c\"/>"
            "<head id=\"h1\" lexeme=\"NOD\" stroke=\"g1:ready + 0.25\" end=\"bml0:s1:end\"/>"));
  const Behaviour* h = find_behaviour(r, "h1");
  ASSERT_TRUE(h);
  const SyncSpec* stroke = find_sync(*h, "stroke");
  ASSERT_TRUE(stroke && stroke->value.ref);
  EXPECT_EQ(stroke->value.ref->behaviour, "g1");
  EXPECT_EQ(stroke->value.ref->sync, "ready");
  EXPECT_DOUBLE_EQ(stroke->value.ref->offset, 0.25);
  const SyncSpec* end = find_sync(*h, "end");
  ASSERT_TRUE(end && end->value.ref);
  EXPECT_EQ(end->value.ref->block, "bml0");
}

TEST(Speech, TokensAndSyncMarkers) {
  const ParseResult r = parse_clean(
      block("<speech id=\"s1\"><text>Hello <sync id=\"tm1\"/>dear\n  world<sync id=\"tm2\"/>"
            "</text></speech>"));
  const Behaviour* s = find_behaviour(r, "s1");
  ASSERT_TRUE(s);
  ASSERT_EQ(s->speech.size(), 5u);
  EXPECT_EQ(s->speech[0].kind, SpeechToken::Kind::Word);
  EXPECT_EQ(s->speech[0].text, "Hello");
  EXPECT_EQ(s->speech[1].kind, SpeechToken::Kind::Sync);
  EXPECT_EQ(s->speech[1].text, "tm1");
  EXPECT_EQ(s->speech[2].text, "dear");
  EXPECT_EQ(s->speech[3].text, "world");
  EXPECT_EQ(s->speech[4].kind, SpeechToken::Kind::Sync);
  EXPECT_EQ(s->speech[4].text, "tm2");
}

TEST(Speech, EntitiesCdataAndForeignMarkup) {
  const ParseResult r = parse_clean(
      block("<speech id=\"s1\"><text>Tom &amp; Jerry <![CDATA[<3>]]> "
            "<ssml:emphasis xmlns:ssml=\"http://www.w3.org/2001/10/synthesis\">really"
            "</ssml:emphasis></text><description priority=\"1\" type=\"x\">ignored"
            "</description></speech>"));
  const Behaviour* s = find_behaviour(r, "s1");
  ASSERT_TRUE(s);
  ASSERT_EQ(s->speech.size(), 5u);
  EXPECT_EQ(s->speech[1].text, "&");
  EXPECT_EQ(s->speech[3].text, "<3>");
  EXPECT_EQ(s->speech[4].text, "really");
}

TEST(Attributes, EnumeratedValuesAreNormalised) {
  const ParseResult r = parse_clean(block(
      "<faceLexeme id=\"f\" lexeme=\"raise_brows\"/>"
      "<ext:faceFacs id=\"a\" au=\"12\" side=\"left\"/>"
      "<gaze id=\"g\" target=\"camera\" influence=\"Head\" offsetDirection=\"upLeft\" "
      "offsetAngle=\"10\"/>"
      "<gesture id=\"ge\" lexeme=\"beat\" mode=\"both_hands\"/>"
      "<vg:effector id=\"e\" name=\"SKINTONE\" value=\"0.3\"/>"
      "<vg:emotion id=\"em\" name=\"Happiness\" ans=\"INCONSISTENT\"/>"
      "<vg:tears id=\"t\" side=\"Right\"/>"
      "<posture id=\"p\"><stance type=\"sitting\"/><pose part=\"left_arm\" "
      "lexeme=\"arms_akimbo\"/></posture>"));
  EXPECT_EQ(attribute(*find_behaviour(r, "f"), "lexeme"), "RAISE_BROWS");
  EXPECT_EQ(attribute(*find_behaviour(r, "a"), "side"), "LEFT");
  EXPECT_EQ(attribute(*find_behaviour(r, "g"), "influence"), "HEAD");
  EXPECT_EQ(attribute(*find_behaviour(r, "g"), "offsetDirection"), "UPLEFT");
  EXPECT_EQ(attribute(*find_behaviour(r, "g"), "offsetAngle"), "10");
  EXPECT_EQ(attribute(*find_behaviour(r, "ge"), "lexeme"), "BEAT");
  EXPECT_EQ(attribute(*find_behaviour(r, "ge"), "mode"), "BOTH_HANDS");
  // Vagus names keep their documented spelling.
  EXPECT_EQ(attribute(*find_behaviour(r, "e"), "name"), "skinTone");
  // Bundle names are an open set (user bundles): kept as written, matched by the library.
  EXPECT_EQ(attribute(*find_behaviour(r, "em"), "name"), "Happiness");
  EXPECT_EQ(attribute(*find_behaviour(r, "em"), "ans"), "inconsistent");
  EXPECT_EQ(attribute(*find_behaviour(r, "t"), "side"), "RIGHT");
  EXPECT_EQ(attribute(*find_behaviour(r, "p"), "stance"), "SITTING");
  EXPECT_EQ(attribute(*find_behaviour(r, "p"), "pose.LEFT_ARM"), "ARMS_AKIMBO");
}

TEST(Attributes, NumbersAreKeptAsWritten) {
  const ParseResult r = parse_clean(
      block("<vg:ans id=\"a\" sympathetic=\" 7.5e1 \" parasympathetic=\"0\"/>"
            "<ext:faceFacs id=\"f\" au=\"12.0\" amount=\".25\"/>"
            "<head id=\"h\" lexeme=\"NOD\" repetition=\"+2\"/>"));
  EXPECT_EQ(attribute(*find_behaviour(r, "a"), "sympathetic"), "7.5e1");
  EXPECT_EQ(attribute(*find_behaviour(r, "f"), "au"), "12");
  EXPECT_EQ(attribute(*find_behaviour(r, "f"), "amount"), ".25");
  EXPECT_EQ(attribute(*find_behaviour(r, "h"), "repetition"), "2");
}

TEST(Attributes, GazeAndPointingTargets) {
  const ParseResult r = parse_clean(
      block("<gaze id=\"g\" target=\" camera \"/><pointing id=\"p\" target=\"Cup 2\"/>"
            "<headDirectionShift id=\"h\" target=\"t1\"/>"));
  EXPECT_EQ(attribute(*find_behaviour(r, "g"), "target"), "camera");
  EXPECT_EQ(attribute(*find_behaviour(r, "p"), "target"), "Cup 2");
  EXPECT_EQ(attribute(*find_behaviour(r, "h"), "target"), "t1");
}

TEST(Attributes, HeadDirectionByAngles) {
  const ParseResult r = parse_clean(
      block("<headDirectionShift id=\"h\" yaw=\"45\" pitch=\"-10\"/>"
            "<gaze id=\"g\" target=\"c\" influence=\"neck\"/>"));
  EXPECT_EQ(attribute(*find_behaviour(r, "h"), "yaw"), "45");
  EXPECT_EQ(attribute(*find_behaviour(r, "h"), "target"), "<absent>");
  EXPECT_EQ(attribute(*find_behaviour(r, "g"), "influence"), "NECK");
}

TEST(Attributes, TargetNameAndPosition) {
  const ParseResult r = parse_clean(
      block("<vg:target id=\"t1\" name=\"cup\" position=\" 0.5  -0.25\t1e-1 \"/>"
            "<vg:target name=\"door\" position=\"1 0 3\"/>"
            "<vg:target id=\"lamp\" position=\"0 2 0\"/>"));
  const Behaviour* t1 = find_behaviour(r, "t1");
  ASSERT_TRUE(t1);
  EXPECT_EQ(attribute(*t1, "name"), "cup");
  EXPECT_EQ(attribute(*t1, "position"), "0.5 -0.25 0.1");
  // Named by name alone: the name is also its id.
  const Behaviour* door = find_behaviour(r, "door");
  ASSERT_TRUE(door);
  EXPECT_EQ(attribute(*door, "name"), "door");
  // Named by id alone: the id is also its name.
  EXPECT_EQ(attribute(*find_behaviour(r, "lamp"), "name"), "lamp");
}

TEST(Attributes, AppraisalChecksAllKept) {
  const ParseResult r = parse_clean(
      block("<vg:appraisal id=\"a\" novelty=\"1\" pleasantness=\"-1\" "
            "goalConduciveness=\"0.5\" copingPotential=\"-0.5\" normCompatibility=\"0\"/>"));
  const Behaviour* a = find_behaviour(r, "a");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->attributes.size(), 5u);
  EXPECT_EQ(attribute(*a, "goalConduciveness"), "0.5");
}

TEST(Attributes, AppraisalCopingDimensionsAmountAndAns) {
  const ParseResult r = parse_clean(
      block("<vg:appraisal id=\"a\" control=\"-0.5\" power=\"0.7\" amount=\"0.8\" "
            "ans=\"None\"/>"));
  const Behaviour* a = find_behaviour(r, "a");
  ASSERT_TRUE(a);
  EXPECT_EQ(attribute(*a, "control"), "-0.5");
  EXPECT_EQ(attribute(*a, "power"), "0.7");
  EXPECT_EQ(attribute(*a, "amount"), "0.8");
  EXPECT_EQ(attribute(*a, "ans"), "none");
}

TEST(Attributes, AnyEmotionNameIsAccepted) {
  const ParseResult r = parse_clean(block("<vg:emotion id=\"e\" name=\" my_bundle \"/>"));
  EXPECT_EQ(attribute(*find_behaviour(r, "e"), "name"), "my_bundle");
}

TEST(Attributes, AnimationRepeat) {
  const ParseResult r =
      parse_clean(block("<vg:animation id=\"a\" name=\"nod_smile\" repeat=\"3\"/>"));
  EXPECT_EQ(attribute(*find_behaviour(r, "a"), "repeat"), "3");
  const ParseResult clamped = parse_block(block("<vg:animation id=\"a\" name=\"x\" repeat=\"0\"/>"));
  ASSERT_TRUE(clamped.block);
  EXPECT_EQ(attribute(*find_behaviour(clamped, "a"), "repeat"), "1");
  EXPECT_FALSE(clamped.warnings.empty());
}

TEST(Attributes, OculomotorSettingsOnGaze) {
  const ParseResult r = parse_clean(
      block("<gaze id=\"g\" target=\"camera\" vg:blinkRate=\"26\" vg:fixation=\"0.7\" "
            "vg:eyeSpeed=\"2\"/><gazeShift id=\"s\" target=\"camera\" vg:blinkRate=\"10\"/>"));
  const Behaviour* g = find_behaviour(r, "g");
  ASSERT_TRUE(g);
  EXPECT_EQ(attribute(*g, "vg:blinkRate"), "26");
  EXPECT_EQ(attribute(*g, "vg:fixation"), "0.7");
  EXPECT_EQ(attribute(*g, "vg:eyeSpeed"), "2");
  EXPECT_EQ(attribute(*find_behaviour(r, "s"), "vg:blinkRate"), "10");
}

TEST(Attributes, OculomotorSettingsAreCheckedAndOnlyOnGaze) {
  const ParseResult r = parse_block(
      block("<gaze id=\"g\" target=\"camera\" vg:eyeSpeed=\"9\" vg:fixation=\"lots\"/>"
            "<faceLexeme id=\"f\" lexeme=\"RAISE_BROWS\" vg:blinkRate=\"20\"/>"
            "<gaze id=\"h\" target=\"camera\" blinkRate=\"20\"/>"));
  ASSERT_TRUE(r.block);
  const Behaviour* g = find_behaviour(r, "g");
  ASSERT_TRUE(g);
  EXPECT_EQ(attribute(*g, "vg:eyeSpeed"), "4");  // clamped to 0.25..4
  EXPECT_EQ(g->attributes.count("vg:fixation"), 0u);
  EXPECT_EQ(find_behaviour(r, "f")->attributes.count("vg:blinkRate"), 0u);
  int custom = 0;
  for (const auto& w : r.warnings) custom += w.type == WarningType::CustomAttributeNotSupported;
  EXPECT_EQ(custom, 2);  // vg:blinkRate on faceLexeme, unprefixed blinkRate on gaze
  EXPECT_GE(r.warnings.size(), 4u);
}

TEST(Attributes, AnimationAndLight) {
  const ParseResult r = parse_clean(block(
      "<vg:animation id=\"a\" name=\"blink_twice\" speed=\"0.5\"/>"
      "<vg:light id=\"l\" luminance=\"1000\" start=\"2\"/>"));
  EXPECT_EQ(attribute(*find_behaviour(r, "a"), "name"), "blink_twice");
  EXPECT_EQ(attribute(*find_behaviour(r, "a"), "speed"), "0.5");
  EXPECT_EQ(attribute(*find_behaviour(r, "l"), "luminance"), "1000");
}

TEST(Attributes, OwnNamespacePrefixIsTheSameAttribute) {
  const ParseResult r = parse_clean(block("<vg:ans vg:id=\"a\" vg:sympathetic=\"10\"/>"));
  const Behaviour* a = find_behaviour(r, "a");
  ASSERT_TRUE(a);
  EXPECT_EQ(attribute(*a, "sympathetic"), "10");
}

TEST(Attributes, XmlNamespaceAttributesAreMarkup) {
  const ParseResult r =
      parse_clean(block("<speech id=\"s\" xml:lang=\"en\"><text xml:space=\"preserve\">Hi"
                        "</text></speech>"));
  // xml:space is markup; xml:lang is the speech's language (it picks the voice).
  const auto& attributes = find_behaviour(r, "s")->attributes;
  ASSERT_EQ(attributes.size(), 1u);
  EXPECT_EQ(attributes.at("xml:lang"), "en");
}

TEST(Required, MarksBehavioursAndConstraints) {
  const ParseResult r = parse_clean(
      block("<gaze id=\"g1\" target=\"c\"/>"
            "<required><head id=\"h1\" lexeme=\"NOD\"/>"
            "<constraint id=\"c1\"><synchronize><sync ref=\"g1:start\"/><sync ref=\"h1:start\"/>"
            "</synchronize></constraint></required>"
            "<constraint id=\"c2\"><before ref=\"g1:end\"><sync ref=\"h1:end\"/></before>"
            "</constraint>"));
  ASSERT_TRUE(r.block);
  EXPECT_FALSE(find_behaviour(r, "g1")->required);
  EXPECT_TRUE(find_behaviour(r, "h1")->required);
  ASSERT_EQ(r.block->constraints.size(), 2u);
  EXPECT_TRUE(r.block->constraints[0].required);
  EXPECT_FALSE(r.block->constraints[1].required);
}

TEST(Constraints, SynchronizeBeforeAfter) {
  const ParseResult r = parse_clean(block(
      "<gaze id=\"g1\" target=\"c\"/><head id=\"h1\" lexeme=\"NOD\"/>"
      "<speech id=\"s1\"><text>a <sync id=\"m\"/> b</text></speech>"
      "<constraint id=\"c1\">"
      "  <synchronize ref=\"s1:m\"><sync ref=\"h1:stroke\"/><sync ref=\"g1:ready+0.1\"/>"
      "  </synchronize>"
      "  <before ref=\"s1:end\"><sync ref=\"g1:end\"/><sync ref=\"h1:end\"/></before>"
      "  <after ref=\"s1:start\"><sync ref=\"h1:start - 0.2\"/></after>"
      "</constraint>"
      "<constraint id=\"c2\"><synchronize><sync ref=\"g1:start\"/><sync ref=\"1.5\"/>"
      "</synchronize></constraint>"));
  ASSERT_TRUE(r.block);
  const auto& cs = r.block->constraints;
  ASSERT_EQ(cs.size(), 4u);
  EXPECT_EQ(cs[0].kind, Constraint::Kind::Synchronize);
  EXPECT_EQ(cs[0].id, "c1");
  ASSERT_TRUE(cs[0].anchor && cs[0].anchor->ref);
  EXPECT_EQ(cs[0].anchor->ref->sync, "m");
  ASSERT_EQ(cs[0].members.size(), 2u);
  EXPECT_DOUBLE_EQ(cs[0].members[1].ref->offset, 0.1);
  EXPECT_EQ(cs[1].kind, Constraint::Kind::Before);
  EXPECT_EQ(cs[1].members.size(), 2u);
  EXPECT_EQ(cs[2].kind, Constraint::Kind::After);
  EXPECT_DOUBLE_EQ(cs[2].members[0].ref->offset, -0.2);
  EXPECT_EQ(cs[3].id, "c2");
  EXPECT_FALSE(cs[3].anchor);
  ASSERT_TRUE(cs[3].members[1].seconds);
  EXPECT_DOUBLE_EQ(*cs[3].members[1].seconds, 1.5);
}

TEST(Constraints, IdIsOptional) {
  const ParseResult r = parse_clean(
      block("<constraint><after ref=\"a:end\"><sync ref=\"b:start\"/></after></constraint>"));
  ASSERT_EQ(r.block->constraints.size(), 1u);
  EXPECT_TRUE(r.block->constraints[0].id.empty());
}

TEST(Block, NonAsciiIdsAndUtf8Text) {
  const ParseResult r = parse_clean(
      "\xEF\xBB\xBF<bml id=\"bloc_\xC3\xA9t\xC3\xA9\"><speech id=\"parole\">"
      "<text>Caf\xC3\xA9 cr\xC3\xA8me <sync id=\"m\xC3\xAAme\"/> ok</text></speech>"
      "<gaze id=\"g\" target=\"c\" start=\"parole:m\xC3\xAAme\"/></bml>");
  ASSERT_TRUE(r.block);
  EXPECT_EQ(r.block->id, "bloc_\xC3\xA9t\xC3\xA9");
  EXPECT_EQ(find_behaviour(r, "parole")->speech.at(0).text, "Caf\xC3\xA9");
  EXPECT_EQ(find_behaviour(r, "g")->timing.at(0).value.ref->sync, "m\xC3\xAAme");
}

TEST(Timing, WhitespaceInsideReferences) {
  const ParseResult r =
      parse_clean(block("<wait id=\"w\" start=\" bml0 : g1 : end \" end=\"w:start +\n 2\"/>"));
  const Behaviour* w = find_behaviour(r, "w");
  ASSERT_TRUE(w);
  EXPECT_EQ(w->timing.at(0).value.ref->block, "bml0");
  EXPECT_EQ(w->timing.at(0).value.ref->behaviour, "g1");
  EXPECT_DOUBLE_EQ(w->timing.at(1).value.ref->offset, 2.0);
}

TEST(Namespaces, CommentsAndProcessingInstructionsAreIgnored) {
  const ParseResult r = parse_clean(
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?><!-- a block -->"
      "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"b1\"><!-- gaze -->"
      "<?vagus note?><gaze id=\"g1\" target=\"c\"/></bml>");
  EXPECT_EQ(r.block->behaviours.size(), 1u);
}

TEST(Namespaces, DefaultNamespaceRedeclaredOnABehaviour) {
  const ParseResult r = parse_clean(block(
      "<faceFacs xmlns=\"http://www.bml-initiative.org/bml/coreextensions-1.0\" id=\"f\" "
      "au=\"6\"/>"));
  EXPECT_EQ(find_behaviour(r, "f")->type, BehaviourType::FaceFacs);
}

}  // namespace
}  // namespace vagus::bml
