// Evaluation of the timeline into ChannelTargets: envelopes, combination, shifts, tables.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <variant>

#include "helpers.h"
#include "temp_dir.h"

namespace vagus {
namespace {

using test::block_xml;
using test::kTol;

constexpr float kEps = 1e-4f;

struct Timeline {
  Realizer r;
  explicit Timeline(std::string_view body, RealizerOptions o = {}) : r(std::move(o)) {
    r.perform(block_xml(body, "b1"), 1, 0.0);
  }
  const ChannelTargets& at(double t) {
    r.step(t);
    return r.channel_targets();
  }
};

TEST(Envelope, SmoothAttackSustainDecay) {
  TimedBehaviour b;
  b.syncs = {{"start", 1.0}, {"attackPeak", 1.2}, {"relax", 1.8}, {"end", 2.0}};
  EXPECT_DOUBLE_EQ(envelope(b, 0.9), 0.0);
  EXPECT_DOUBLE_EQ(envelope(b, 1.0), 0.0);
  EXPECT_NEAR(envelope(b, 1.1), 0.5, 1e-9);
  EXPECT_NEAR(envelope(b, 1.05), smoothstep01(0.25), 1e-9);
  EXPECT_DOUBLE_EQ(envelope(b, 1.5), 1.0);
  EXPECT_NEAR(envelope(b, 1.9), 0.5, 1e-9);
  EXPECT_DOUBLE_EQ(envelope(b, 2.0), 0.0);
  EXPECT_DOUBLE_EQ(envelope(b, 2.1), 0.0);
  // Smooth: the slope vanishes at the phase boundaries.
  EXPECT_NEAR((envelope(b, 1.2) - envelope(b, 1.2 - 1e-5)) / 1e-5, 0.0, 1e-3);
}

TEST(Channels, FaceFacsFollowsItsEnvelope) {
  Timeline run(R"(<ext:faceFacs id="f" au="12" side="LEFT" amount="0.8"/>)");
  EXPECT_NEAR(run.at(0.05).actionUnits.left[12], 0.4f, kEps);
  EXPECT_NEAR(run.at(0.5).actionUnits.left[12], 0.8f, kEps);
  EXPECT_NEAR(run.r.channel_targets().actionUnits.right[12], 0.0f, kEps);
  EXPECT_NEAR(run.r.state().actionUnits.left[12], 0.8f, kEps);
  EXPECT_NEAR(run.at(0.95).actionUnits.left[12], 0.4f, kEps);
  EXPECT_NEAR(run.at(1.5).actionUnits.left[12], 0.0f, kEps);
}

TEST(Channels, DefaultAmountIsHalf) {
  Timeline run(R"(<faceLexeme id="f" lexeme="LOWER_BROWS"/>)");
  EXPECT_NEAR(run.at(0.5).actionUnits.get(4), 0.5f, kEps);
}

TEST(Channels, OverlappingBehavioursTakeTheMaximum) {
  Timeline run(R"(<ext:faceFacs id="a" au="12" amount="0.3" start="0" end="3"/>
             <ext:faceFacs id="b" au="12" amount="0.8" start="1" end="2"/>)");
  EXPECT_NEAR(run.at(0.5).actionUnits.get(12), 0.3f, kEps);
  EXPECT_NEAR(run.at(1.5).actionUnits.get(12), 0.8f, kEps);
  EXPECT_NEAR(run.at(2.5).actionUnits.get(12), 0.3f, kEps);
}

TEST(Channels, LexemeTableSides) {
  Timeline run(R"(<faceLexeme id="f" lexeme="RAISE_LEFT_BROW" amount="1"/>
             <faceLexeme id="g" lexeme="RAISE_RIGHT_MOUTH_CORNER" amount="1"/>)");
  const auto& au = run.at(0.5).actionUnits;
  EXPECT_NEAR(au.left[1], 1.0f, kEps);
  EXPECT_NEAR(au.left[2], 1.0f, kEps);
  EXPECT_NEAR(au.right[1], 0.0f, kEps);
  EXPECT_NEAR(au.right[12], 1.0f, kEps);
  EXPECT_NEAR(au.left[12], 0.0f, kEps);
}

TEST(Channels, EveryStandardLexemeHasActionUnits) {
  for (const char* l : {"OBLIQUE_BROWS", "RAISE_BROWS", "RAISE_LEFT_BROW", "RAISE_RIGHT_BROW",
                        "LOWER_BROWS", "LOWER_LEFT_MOUTH_CORNER", "LOWER_RIGHT_MOUTH_CORNER",
                        "LOWER_MOUTH_CORNERS", "RAISE_LEFT_MOUTH_CORNER", "RAISE_RIGHT_MOUTH_CORNER",
                        "RAISE_MOUTH_CORNERS", "OPEN_MOUTH", "OPEN_LIPS", "WIDEN_EYES", "CLOSE_EYES"})
    EXPECT_FALSE(lexeme_action_units(l).empty()) << l;
  EXPECT_TRUE(lexeme_action_units("FROWN_WILDLY").empty());
}

TEST(Channels, FaceShiftPersistsAfterItsBlockEnds) {
  Timeline run(R"(<faceShift id="f" lexeme="RAISE_MOUTH_CORNERS" amount="0.6"/>)");
  EXPECT_NEAR(run.at(0.25).actionUnits.get(12), 0.3f, kEps);
  run.at(1.0);
  EXPECT_EQ(run.r.active_blocks(), 0u);
  EXPECT_NEAR(run.at(10.0).actionUnits.get(12), 0.6f, kEps);
  // A transient behaviour rises from the shifted value and falls back to it.
  run.r.perform(block_xml(R"(<ext:faceFacs id="x" au="12" amount="1"/>)", "b2"), 1, 10.0);
  EXPECT_NEAR(run.at(10.05).actionUnits.get(12), 0.8f, kEps);
  EXPECT_NEAR(run.at(12.0).actionUnits.get(12), 0.6f, kEps);
}

TEST(Channels, SecondShiftStartsFromTheFirst) {
  Timeline run(R"(<faceShift id="a" lexeme="RAISE_MOUTH_CORNERS" amount="1" start="0" end="1"/>
             <faceShift id="b" lexeme="RAISE_MOUTH_CORNERS" amount="0" start="0.5" end="1.5"/>)");
  run.at(0.5);
  EXPECT_NEAR(run.at(1.0).actionUnits.get(12), 0.25f, kEps);  // halfway from 0.5 to 0
  EXPECT_NEAR(run.at(2.0).actionUnits.get(12), 0.0f, kEps);
}

TEST(Channels, ReplaceFreezesAShiftMidway) {
  Timeline run(R"(<faceShift id="a" lexeme="RAISE_MOUTH_CORNERS" amount="1" start="0" end="1"/>)");
  run.at(0.5);
  run.r.perform(block_xml("", "b2", "REPLACE"), 1, 0.5);
  EXPECT_NEAR(run.at(3.0).actionUnits.get(12), 0.5f, kEps);
}

TEST(Channels, EmotionPrototypesWithTones) {
  Timeline run(R"(<vg:emotion id="e" name="happiness" amount="1" ans="consistent"/>)");
  const auto& t = run.at(1.0);
  EXPECT_NEAR(t.actionUnits.get(6), 1.0f, kEps);
  EXPECT_NEAR(t.actionUnits.get(12), 1.0f, kEps);
  EXPECT_NEAR(t.parasympathetic, 100.0f, 1e-3f);
  EXPECT_NEAR(t.sympathetic, 0.0f, 1e-3f);

  Timeline fear(R"(<vg:emotion id="e" name="fear" amount="1" ans="inconsistent"/>)");
  const auto& f = fear.at(1.0);
  EXPECT_NEAR(f.actionUnits.get(1), 0.75f, kEps);
  EXPECT_NEAR(f.actionUnits.get(20), 1.0f, kEps);  // at its apex (docs/EXPRESSIONS.md)
  EXPECT_NEAR(f.actionUnits.get(26), 0.6f, kEps);
  EXPECT_NEAR(f.parasympathetic, 100.0f, 1e-3f);  // swapped: fear is S=100 P=0
  EXPECT_NEAR(f.sympathetic, 0.0f, 1e-3f);

  Timeline none(R"(<vg:emotion id="e" name="fear" amount="0.5" ans="none"/>)");
  const auto& n = none.at(1.0);
  EXPECT_NEAR(n.actionUnits.get(4), 0.5f, kEps);  // AU4 at its apex, amount 0.5
  EXPECT_NEAR(n.sympathetic, 0.0f, 1e-3f);
}

TEST(Channels, EmotionsComeFromTheExpressionLibrary) {
  // One source of truth: every built-in bundle, at amount 0.6, gives the library's values.
  const ExpressionLibrary library = ExpressionLibrary::with_builtin();
  ASSERT_FALSE(library.names().empty());
  for (const std::string& name : library.names()) {
    Timeline run("<vg:emotion id=\"e\" name=\"" + name + "\" amount=\"0.6\"/>");
    const auto& t = run.at(1.0);  // sustain
    const auto expected = library.evaluate(name, 0.6f, AnsMode::Consistent);
    ASSERT_TRUE(expected.has_value()) << name;
    for (int au = 1; au <= kMaxActionUnit; ++au) {
      EXPECT_NEAR(t.actionUnits.left[au], expected->actionUnits.left[au], kEps) << name << " AU" << au;
      EXPECT_NEAR(t.actionUnits.right[au], expected->actionUnits.right[au], kEps) << name << " AU" << au;
    }
    EXPECT_NEAR(t.sympathetic, expected->sympathetic, 1e-3f) << name;
    EXPECT_NEAR(t.parasympathetic, expected->parasympathetic, 1e-3f) << name;
  }
}

TEST(Channels, EmotionDefaultsToConsistentTones) {
  Timeline run(R"(<vg:emotion id="e" name="fear"/>)");
  EXPECT_NEAR(run.at(1.0).sympathetic, 100.0f, 1e-3f);
}

TEST(Channels, EmotionAliasAndUserBundle) {
  Timeline joy(R"(<vg:emotion id="e" name="joy" ans="none"/>)");
  EXPECT_NEAR(joy.at(1.0).actionUnits.get(12), 1.0f, kEps);

  const auto dir = vagus::test::unique_temp_dir("vagus-scheduler-bundles");
  std::filesystem::create_directories(dir);
  {
    std::ofstream f(dir / "smirk.json");
    f << R"({"format": "vagus-expression", "version": 1, "name": "smirk",
             "actionUnits": [{"au": 12, "weight": 80, "side": "LEFT"}],
             "ans": {"sympathetic": 10, "parasympathetic": 20}})";
  }
  RealizerOptions o;
  o.expressionDirectories = {dir.string()};
  Timeline smirk(R"(<vg:emotion id="e" name="Smirk" amount="0.5"/>)", o);
  const auto& t = smirk.at(1.0);
  EXPECT_NEAR(t.actionUnits.left[12], 0.4f, kEps);
  EXPECT_NEAR(t.actionUnits.right[12], 0.0f, kEps);
  EXPECT_NEAR(t.parasympathetic, 10.0f, 1e-3f);
  std::filesystem::remove_all(dir);
}

TEST(Channels, UnknownEmotionGivesTheLibraryReason) {
  Realizer r;
  r.perform(block_xml(R"(<vg:emotion id="e" name="schadenfreude"/>)", "b1"), 1, 0.0);
  bool found = false;
  for (const auto& ev : r.take_feedback())
    if (const auto* w = std::get_if<bml::Warning>(&ev.feedback))
      if (w->type == bml::WarningType::CannotCreateBehaviour && w->id == "b1:e") {
        found = true;
        EXPECT_NE(w->description.find("happiness"), std::string::npos) << w->description;
      }
  EXPECT_TRUE(found);
  r.step(1.0);
  for (int au = 1; au <= kMaxActionUnit; ++au)
    EXPECT_EQ(r.channel_targets().actionUnits.get(au), 0.0f);
}

TEST(Channels, FaceLexemeCanPlayABundle) {
  Timeline run(R"(<faceLexeme id="f" lexeme="vg:happiness" amount="0.4"/>)");
  const auto& t = run.at(0.5);
  EXPECT_NEAR(t.actionUnits.get(6), 0.4f, kEps);
  EXPECT_NEAR(t.actionUnits.get(12), 0.4f, kEps);
  EXPECT_NEAR(t.parasympathetic, 0.0f, 1e-3f);  // a lexeme moves AUs only
  Timeline shift(R"(<faceShift id="f" lexeme="vg:fear" amount="1"/>)");
  EXPECT_NEAR(shift.at(5.0).actionUnits.get(20), 1.0f, kEps);
}

TEST(Channels, AnsTransientAndShift) {
  Timeline run(R"(<vg:ansShift id="s" sympathetic="40" start="0" end="1"/>
             <vg:ans id="a" sympathetic="90" start="2" end="4"/>)");
  EXPECT_NEAR(run.at(1.5).sympathetic, 40.0f, 1e-3f);
  EXPECT_NEAR(run.at(3.0).sympathetic, 90.0f, 1e-3f);
  EXPECT_NEAR(run.at(5.0).sympathetic, 40.0f, 1e-3f);
  EXPECT_NEAR(run.r.channel_targets().parasympathetic, 0.0f, 1e-3f);
}

TEST(Channels, EffectorOverrideOnlyWhileRunning) {
  Timeline run(R"(<vg:effector id="e" name="sweat" value="0.9" start="0" end="2"/>)");
  EXPECT_NEAR(run.at(1.0).effectorOverride[static_cast<int>(Effector::Sweat)], 0.9f, kEps);
  EXPECT_TRUE(std::isnan(run.r.channel_targets().effectorOverride[static_cast<int>(Effector::Pupil)]));
  EXPECT_TRUE(std::isnan(run.at(3.0).effectorOverride[static_cast<int>(Effector::Sweat)]));
}

TEST(Channels, EffectorShiftPersists) {
  Timeline run(R"(<vg:effectorShift id="e" name="skinTone" value="0.8"/>)");
  run.at(0.0);
  EXPECT_NEAR(run.at(5.0).effectorOverride[static_cast<int>(Effector::SkinTone)], 0.8f, kEps);
}

TEST(Channels, LightAndTears) {
  Timeline run(R"(<vg:light id="l" luminance="1000" start="0" end="4"/>
             <vg:tears id="t" frequency="0.5" side="LEFT" start="0" end="4"/>)");
  const auto& t = run.at(2.0);
  EXPECT_NEAR(t.luminance, 1000.0f, 1e-2f);
  EXPECT_NEAR(t.tearFrequency, 0.5f, kEps);
  EXPECT_EQ(t.tearSide, Side::Left);
  const auto& after = run.at(5.0);
  EXPECT_NEAR(after.luminance, 100.0f, 1e-3f);
  EXPECT_NEAR(after.tearFrequency, 0.0f, kEps);
}

TEST(Channels, GazeAtCameraThenBackToTheShiftedTarget) {
  Timeline run(R"(<vg:target id="t" name="cup" position="0.3 -0.2 0.4"/>
             <gazeShift id="s" target="cup" start="0"/>
             <gaze id="g" target="camera" start="1" influence="HEAD"/>)");
  const auto& a = run.at(0.5);
  ASSERT_TRUE(a.gaze.has_value());
  EXPECT_EQ(a.gaze->targetName, "cup");
  EXPECT_NEAR(a.gaze->target.x, 0.3f, kEps);
  const auto& b = run.at(1.5);
  ASSERT_TRUE(b.gaze.has_value());
  EXPECT_EQ(b.gaze->targetName, "camera");
  EXPECT_NEAR(b.gaze->target.z, 0.6f, kEps);
  EXPECT_EQ(b.gaze->influence, GazeInfluence::Head);
  // ready: the predicted arrival from the cup (the block's gazeShift) to the camera.
  EXPECT_NEAR(b.gaze->ready,
              1.0 + predict_gaze_shift_duration(
                        gaze_shift_amplitude({0.3f, -0.2f, 0.4f}, kCameraTarget), GazeInfluence::Head),
              kTol);
  const auto& c = run.at(2.9);  // after the gaze's relax (2.75)
  EXPECT_EQ(c.gaze->targetName, "cup");
  const auto& d = run.at(20.0);
  EXPECT_EQ(d.gaze->targetName, "cup");
}

TEST(Channels, TargetRegisteredInOneBlockServesTheNext) {
  Timeline run(R"(<vg:target id="t" name="door" position="-1 0 1"/>)");
  run.at(0.5);
  run.r.perform(block_xml(R"(<gaze id="g" target="door"/>)", "b2"), 1, 0.5);
  EXPECT_EQ(test::count_warnings(run.r.take_feedback(), bml::WarningType::NoSuchTarget), 0);
  EXPECT_EQ(run.at(1.0).gaze->targetName, "door");
}

TEST(Channels, HeadGestureCarriesItsSyncTimes) {
  Timeline run(R"(<head id="h" lexeme="SHAKE" repetition="2" amount="0.7" start="1"/>)");
  EXPECT_TRUE(run.at(0.5).headGestures.empty());
  const auto& t = run.at(1.2);
  ASSERT_EQ(t.headGestures.size(), 1u);
  const HeadGesture& g = t.headGestures[0];
  EXPECT_EQ(g.lexeme, HeadLexeme::Shake);
  EXPECT_EQ(g.repetition, 2);
  EXPECT_NEAR(g.amount, 0.7f, kEps);
  EXPECT_NEAR(g.start, 1.0, kTol);
  EXPECT_NEAR(g.stroke, 1.35, kTol);
  EXPECT_NEAR(g.strokeEnd, 1.8, kTol);
  EXPECT_NEAR(g.end, 2.1, kTol);
  EXPECT_TRUE(run.at(3.0).headGestures.empty());
}

TEST(Channels, HeadDirectionShiftPersists) {
  Timeline run(R"(<vg:target id="t" name="left" position="1 0 1"/>
             <headDirectionShift id="h" target="left"/>)");
  run.at(0.0);
  EXPECT_NEAR(run.at(0.25).headDirection.yaw, 0.5f * 0.785398f, 1e-3f);
  EXPECT_NEAR(run.at(9.0).headDirection.yaw, 0.785398f, 1e-4f);
}

TEST(Channels, UnsupportedBehavioursLeaveTheFaceAlone) {
  Timeline run(R"(<vg:animation id="a" name="no_such_clip"/><gesture id="g" lexeme="BEAT"/>)");
  const auto& t = run.at(0.5);
  for (int au = 1; au <= kMaxActionUnit; ++au) EXPECT_EQ(t.actionUnits.get(au), 0.0f) << au;
}

TEST(Determinism, SameInputSameStates) {
  const std::string body = R"(<vg:emotion id="e" name="fear" amount="0.8" ans="consistent"/>
      <gaze id="g" target="camera" start="0.3"/><head id="h" lexeme="NOD" repetition="2"/>
      <vg:tears id="t" frequency="1"/>)";
  auto run = [&] {
    Realizer r({.seed = 42});
    r.perform(block_xml(body, "b1"), 1, 0.0);
    std::vector<FaceState> out;
    for (int i = 0; i <= 120; ++i) {
      r.step(i / 30.0);
      out.push_back(r.state());
    }
    return out;
  };
  auto a = run(), b = run();
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].actionUnits.left, b[i].actionUnits.left) << i;
    EXPECT_EQ(a[i].leftEye.yaw, b[i].leftEye.yaw) << i;
    EXPECT_EQ(a[i].head.pitch, b[i].head.pitch) << i;
    EXPECT_EQ(a[i].sympathetic, b[i].sympathetic) << i;
    EXPECT_EQ(a[i].effectors.pupil, b[i].effectors.pupil) << i;
  }
}

}  // namespace
}  // namespace vagus
