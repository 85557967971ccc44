// vg:faceFacsShift: faceShift by Action Unit number, in the Vagus namespace. It parses into
// BehaviourType::FaceShift with faceFacs's attributes and a shift's sync points.
#include <gtest/gtest.h>

#include "bml_test_util.h"
#include "vagus/bml/ast.h"

namespace vagus::bml {
namespace {

using test::attribute;
using test::block;
using test::dump;
using test::find_behaviour;
using test::find_sync;
using test::has_warning;

constexpr WarningType kParsing = WarningType::ParsingFailure;

TEST(FaceFacsShift, ParsesIntoFaceShiftWithItsAttributes) {
  const ParseResult r = parse_block(block(
      "<vg:faceFacsShift id=\"s\" au=\"12\" side=\"left\" amount=\".75\" start=\"0.5\" "
      "end=\"s0:end+1\"/><wait id=\"s0\" start=\"0\" end=\"1\"/>"));
  ASSERT_TRUE(r.block) << dump(r);
  EXPECT_TRUE(r.warnings.empty()) << dump(r);
  const Behaviour* s = find_behaviour(r, "s");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->type, BehaviourType::FaceShift);
  EXPECT_EQ(attribute(*s, "au"), "12");
  EXPECT_EQ(attribute(*s, "side"), "LEFT");  // canonical spelling
  EXPECT_EQ(attribute(*s, "amount"), ".75");
  EXPECT_EQ(attribute(*s, "lexeme"), "<absent>");
  const SyncSpec* start = find_sync(*s, "start");
  ASSERT_TRUE(start);
  EXPECT_DOUBLE_EQ(*start->value.seconds, 0.5);
  const SyncSpec* end = find_sync(*s, "end");
  ASSERT_TRUE(end && end->value.ref);
  EXPECT_EQ(end->value.ref->behaviour, "s0");
  EXPECT_DOUBLE_EQ(end->value.ref->offset, 1.0);
}

TEST(FaceFacsShift, OnlyInTheVagusNamespace) {
  // Core and core-extension namespaces do not define it: the usual answers for each.
  const ParseResult core = parse_block(block("<faceFacsShift id=\"s\" au=\"12\"/>"));
  ASSERT_TRUE(core.block);
  EXPECT_TRUE(core.block->behaviours.empty());
  EXPECT_TRUE(has_warning(core, kParsing, "b1:s", "not a BML 1.0 element")) << dump(core);
  const ParseResult ext = parse_block(block("<ext:faceFacsShift id=\"s\" au=\"12\"/>"));
  ASSERT_TRUE(ext.block);
  EXPECT_TRUE(ext.block->behaviours.empty());
  EXPECT_TRUE(has_warning(ext, WarningType::CustomBehaviourNotSupported, "b1:s", "not supported"))
      << dump(ext);
}

TEST(FaceFacsShift, CoreFaceShiftStillNeedsALexeme) {
  // The au form is the Vagus element's; the standard faceShift is unchanged.
  const ParseResult r = parse_block(block("<faceShift id=\"x\" au=\"12\"/>"));
  ASSERT_TRUE(r.block);
  EXPECT_TRUE(r.block->behaviours.empty());
  EXPECT_TRUE(has_warning(r, kParsing, "b1:x", "'lexeme'")) << dump(r);
}

struct Refused {
  const char* xml;
  const char* says;
};

class FaceFacsShiftRefused : public ::testing::TestWithParam<Refused> {};

TEST_P(FaceFacsShiftRefused, DropsTheBehaviourWithAParsingFailure) {
  const ParseResult r = parse_block(block(GetParam().xml));
  ASSERT_TRUE(r.block);
  EXPECT_TRUE(r.block->behaviours.empty()) << GetParam().xml;
  EXPECT_TRUE(has_warning(r, kParsing, "b1:x", GetParam().says)) << dump(r);
}

INSTANTIATE_TEST_SUITE_P(
    Attributes, FaceFacsShiftRefused,
    ::testing::Values(Refused{"<vg:faceFacsShift id=\"x\" amount=\"1\"/>", "'au'"},
                      Refused{"<vg:faceFacsShift id=\"x\" au=\"\"/>", "au"},
                      Refused{"<vg:faceFacsShift id=\"x\" au=\"12.5\"/>", "whole number"},
                      Refused{"<vg:faceFacsShift id=\"x\" au=\"0\"/>", "outside 1..99"},
                      Refused{"<vg:faceFacsShift id=\"x\" au=\"100\"/>", "outside 1..99"},
                      Refused{"<vg:faceFacsShift id=\"x\" au=\"twelve\"/>", "au"},
                      Refused{"<vg:faceFacsShift id=\"x\" au=\"12\" start=\"y:\"/>",
                              "behaviour skipped"}));

TEST(FaceFacsShift, WithoutIdIsDropped) {
  const ParseResult r = parse_block(block("<vg:faceFacsShift au=\"12\"/>"));
  ASSERT_TRUE(r.block);
  EXPECT_TRUE(r.block->behaviours.empty());
  ASSERT_EQ(r.warnings.size(), 1u) << dump(r);
  EXPECT_EQ(r.warnings[0].type, kParsing);
  EXPECT_TRUE(test::contains(r.warnings[0].description, "<vg:faceFacsShift> has no id")) << dump(r);
}

TEST(FaceFacsShift, AmountIsClampedAndABadSideIgnored) {
  const ParseResult r = parse_block(block(
      "<vg:faceFacsShift id=\"x\" au=\"4\" amount=\"1.5\"/>"
      "<vg:faceFacsShift id=\"y\" au=\"4\" amount=\"-1\" side=\"MIDDLE\"/>"));
  const Behaviour* x = find_behaviour(r, "x");
  const Behaviour* y = find_behaviour(r, "y");
  ASSERT_TRUE(x && y) << dump(r);
  EXPECT_EQ(attribute(*x, "amount"), "1");
  EXPECT_TRUE(has_warning(r, kParsing, "b1:x", "clamped to 1")) << dump(r);
  EXPECT_EQ(attribute(*y, "amount"), "0");
  EXPECT_EQ(attribute(*y, "side"), "<absent>");
  EXPECT_TRUE(has_warning(r, kParsing, "b1:y", "not one of LEFT, RIGHT, BOTH")) << dump(r);
}

TEST(FaceFacsShift, HasStartAndEndOnly) {
  // A shift has no envelope: attackPeak and relax are not its sync points.
  const ParseResult r = parse_block(
      block("<vg:faceFacsShift id=\"x\" au=\"12\" attackPeak=\"0.1\" relax=\"0.5\" end=\"1\"/>"));
  const Behaviour* x = find_behaviour(r, "x");
  ASSERT_TRUE(x) << dump(r);
  EXPECT_EQ(find_sync(*x, "attackPeak"), nullptr);
  EXPECT_EQ(find_sync(*x, "relax"), nullptr);
  EXPECT_NE(find_sync(*x, "end"), nullptr);
  EXPECT_TRUE(has_warning(r, WarningType::CustomAttributeNotSupported, "b1:x",
                          "'attackPeak' is not a sync point"))
      << dump(r);
  EXPECT_TRUE(has_warning(r, WarningType::CustomAttributeNotSupported, "b1:x",
                          "'relax' is not a sync point"))
      << dump(r);
}

TEST(FaceFacsShift, UnknownAttributeIsWarnedAbout) {
  // As on every known element: kept in the AST, answered with CUSTOM_ATTRIBUTE_NOT_SUPPORTED.
  const ParseResult r =
      parse_block(block("<vg:faceFacsShift id=\"x\" au=\"12\" lexeme=\"RAISE_BROWS\"/>"));
  const Behaviour* x = find_behaviour(r, "x");
  ASSERT_TRUE(x) << dump(r);
  EXPECT_EQ(attribute(*x, "au"), "12");
  EXPECT_TRUE(has_warning(r, WarningType::CustomAttributeNotSupported, "b1:x",
                          "'lexeme' is not an attribute"))
      << dump(r);
}

}  // namespace
}  // namespace vagus::bml
