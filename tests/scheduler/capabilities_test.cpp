// RealizerOptions::capabilities: a block asking for what the character cannot show gets one
// warningFeedback naming all of it; the rest of the block plays.
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "helpers.h"
#include "vagus/character_capabilities.h"
#include "vagus/realizer.h"

namespace vagus::test {
namespace {

// Drives every AU but those in `lacking`; eyes and head as given.
CharacterCapabilities capabilities(std::vector<int> lacking, bool eyes, bool head) {
  CharacterCapabilities c;
  c.character = "ada";
  c.drives.fill(true);
  c.drives[0] = false;
  for (int au : lacking) c.drives[au] = false;
  c.names[9] = "Nose wrinkler";
  c.names[12] = "Lip corner puller";
  c.hasEyes = eyes;
  c.hasHeadMotion = head;
  return c;
}

std::vector<bml::Warning> warnings_of(Realizer& r) {
  std::vector<bml::Warning> out;
  for (auto& ev : r.take_feedback())
    if (auto* w = std::get_if<bml::Warning>(&ev.feedback)) out.push_back(*w);
  return out;
}

const std::string kBody =
    "<ext:faceFacs id=\"f9\" au=\"9\" amount=\"0.8\" start=\"0\" end=\"2\"/>"
    "<ext:faceFacs id=\"f12\" au=\"12\" amount=\"0.8\" start=\"0\" end=\"2\"/>"
    "<faceLexeme id=\"f4\" lexeme=\"LOWER_BROWS\" start=\"0\" end=\"2\"/>"
    "<gaze id=\"g\" target=\"camera\" start=\"0\" end=\"2\"/>"
    "<head id=\"h\" lexeme=\"NOD\" start=\"0\" end=\"1\"/>";

TEST(Capabilities, OneWarningNamesEveryMissingPartAndTheRestPlays) {
  RealizerOptions o;
  o.synthesizeSpeech = false;
  o.capabilities = capabilities({9}, /*eyes=*/false, /*head=*/true);
  Realizer r(o);
  r.perform(block_xml(kBody, "b1"), 1, 0.0);
  const auto w = warnings_of(r);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].id, "b1");
  EXPECT_EQ(w[0].type, bml::WarningType::BehaviourTypeNotSupported);
  EXPECT_NE(w[0].description.find("character 'ada' lacks AU 9 (nose wrinkler)"), std::string::npos)
      << w[0].description;
  EXPECT_NE(w[0].description.find("gaze: no eyes"), std::string::npos) << w[0].description;
  EXPECT_EQ(w[0].description.find("AU 12"), std::string::npos) << "AU 12 is driven";
  EXPECT_EQ(w[0].description.find("head motion"), std::string::npos) << "the head moves";
  // The block plays: its AUs reach the face as without the check.
  r.step(1.0);
  EXPECT_GT(r.state().actionUnits.get(12), 0.3f);
  EXPECT_GT(r.state().actionUnits.get(9), 0.3f) << "the realizer still asks; the rig shows nothing";
}

TEST(Capabilities, HeadGesturesWithoutAHeadAreNamed) {
  RealizerOptions o;
  o.synthesizeSpeech = false;
  o.capabilities = capabilities({}, /*eyes=*/true, /*head=*/false);
  Realizer r(o);
  r.perform(block_xml("<head id=\"h\" lexeme=\"SHAKE\" start=\"0\" end=\"1\"/>", "b2"), 1, 0.0);
  const auto w = warnings_of(r);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].description.find("character 'ada': head motion: no movable head"),
            std::string::npos)
      << w[0].description;
}

TEST(Capabilities, NoWarningWhenTheCharacterShowsEverythingOrNoneAreGiven) {
  for (bool given : {true, false}) {
    RealizerOptions o;
    o.synthesizeSpeech = false;
    if (given) o.capabilities = capabilities({}, true, true);
    Realizer r(o);
    r.perform(block_xml(kBody, "b3"), 1, 0.0);
    EXPECT_TRUE(warnings_of(r).empty()) << "given " << given;
  }
}

TEST(Capabilities, EachBlockIsToldOnce) {
  RealizerOptions o;
  o.synthesizeSpeech = false;
  o.capabilities = capabilities({9, 12}, true, true);
  Realizer r(o);
  // Two behaviours with AU 9 and one with AU 12: one warning listing each AU once.
  r.perform(block_xml("<ext:faceFacs id=\"a\" au=\"9\" start=\"0\" end=\"1\"/>"
                      "<ext:faceFacs id=\"b\" au=\"9\" start=\"0\" end=\"1\"/>"
                      "<ext:faceFacs id=\"c\" au=\"12\" start=\"0\" end=\"1\"/>",
                      "b4"),
            1, 0.0);
  auto w = warnings_of(r);
  ASSERT_EQ(w.size(), 1u);
  const std::string& d = w[0].description;
  EXPECT_NE(d.find("AU 9 (nose wrinkler), AU 12 (lip corner puller)"), std::string::npos) << d;
  EXPECT_EQ(d.find("AU 9", d.find("AU 9") + 1), std::string::npos) << d;
  r.perform(block_xml("<ext:faceFacs id=\"a\" au=\"9\" start=\"0\" end=\"1\"/>", "b5"), 1, 0.0);
  w = warnings_of(r);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].id, "b5");
}

}  // namespace
}  // namespace vagus::test
