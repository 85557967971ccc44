// Persistent light and tears (vg:lightShift, vg:tearsShift) and vg:effectorShift
// value="release" on the timeline: shifts move the persistent value over start..end and it
// stays; transient vg:light / vg:tears blend over it; REPLACE freezes a shift where it is; a
// release hands an effector back to the tones without a jump (docs/TIMING.md, Combining
// channels).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "helpers.h"
#include "vagus/physiology.h"

namespace vagus {
namespace {

using test::block_xml;
using test::progress_ids;
using test::has;
using test::Timeline;

constexpr float kEps = 1e-4f;


float override_of(const ChannelTargets& c, Effector e) {
  return c.effectorOverride[static_cast<std::size_t>(e)];
}

// --- vg:lightShift ----------------------------------------------------------------------

TEST(LightShift, RampsOverStartEndAndPersistsAfterItsBlock) {
  Timeline run;
  run.perform(R"(<vg:lightShift id="l" luminance="1000" start="1" end="3"/>)", "b", 0.0);
  EXPECT_NEAR(run.at(0.5).luminance, 100.0f, kEps);  // the default until the shift starts
  EXPECT_NEAR(run.at(1.0).luminance, 100.0f, kEps);
  // Halfway: smoothstep(0.5) = 0.5 of the way from 100 to 1000.
  EXPECT_NEAR(run.at(2.0).luminance, 550.0f, 1e-2f);
  EXPECT_NEAR(run.at(3.0).luminance, 1000.0f, kEps);
  EXPECT_TRUE(has(run.ids, "b:l:start"));
  EXPECT_TRUE(has(run.ids, "b:l:end"));
  EXPECT_TRUE(has(run.ids, "b:end"));
  EXPECT_EQ(run.r.active_blocks(), 0u);
  EXPECT_NEAR(run.at(60.0).luminance, 1000.0f, kEps);
  EXPECT_NEAR(run.r.state().luminance, 1000.0f, kEps);  // what physiology was given
}

TEST(LightShift, AnotherShiftStartsFromWhereTheLightIs) {
  Timeline run;
  run.perform(R"(<vg:lightShift id="l" luminance="1000" start="0" end="2"/>)", "up", 0.0);
  const float midway = run.at(1.0).luminance;
  EXPECT_GT(midway, 100.0f);
  EXPECT_LT(midway, 1000.0f);
  run.perform(R"(<vg:lightShift id="l" luminance="10" start="0" end="2"/>)", "down", 1.0);
  // The second shift takes over from the value the first had reached, without a jump.
  EXPECT_NEAR(run.at(1.0).luminance, midway, 1e-2f);
  EXPECT_NEAR(run.at(3.0).luminance, 10.0f, kEps);
  EXPECT_NEAR(run.at(10.0).luminance, 10.0f, kEps);
}

TEST(LightShift, ATransientLightBlendsOverTheShiftAndReturnsToIt) {
  Timeline run;
  run.perform(R"(<vg:lightShift id="l" luminance="1000" start="0" end="1"/>)", "scene", 0.0);
  run.at(2.0);
  run.perform(R"(<vg:light id="flash" luminance="5000" start="0" end="2"/>)", "flash", 2.0);
  EXPECT_NEAR(run.at(2.0).luminance, 1000.0f, kEps);  // envelope 0 at its start
  // Default layout (face-like, 2 s): attackPeak at 0.2 s, relax at 1.8 s.
  EXPECT_NEAR(run.at(3.0).luminance, 5000.0f, 1e-2f);
  // On the way down it blends toward the shift's value, not toward the default (100).
  EXPECT_NEAR(run.at(3.9).luminance, 1000.0f + 4000.0f * 0.5f, 1e-1f);
  EXPECT_NEAR(run.at(4.0).luminance, 1000.0f, kEps);
  EXPECT_NEAR(run.at(20.0).luminance, 1000.0f, kEps);
  EXPECT_TRUE(has(run.ids, "flash:end"));
}

TEST(LightShift, ReplaceFreezesTheShiftMidRamp) {
  Timeline run;
  run.perform(R"(<vg:lightShift id="l" luminance="2000" start="0" end="4"/>)", "dawn", 0.0);
  const float frozen = run.at(1.0).luminance;
  EXPECT_GT(frozen, 100.0f);
  EXPECT_LT(frozen, 2000.0f);
  run.perform(R"(<wait id="w" start="0" end="0.5"/>)", "cut", 1.0, "REPLACE");
  EXPECT_TRUE(has(run.ids, "dawn:end"));
  EXPECT_NEAR(run.at(2.0).luminance, frozen, 1e-2f);
  EXPECT_NEAR(run.at(30.0).luminance, frozen, 1e-2f);
}

// --- vg:tearsShift ----------------------------------------------------------------------

TEST(TearsShift, PersistsOnItsSideAndFrequencyZeroStopsIt) {
  Timeline run;
  run.perform(R"(<vg:tearsShift id="t" frequency="0.5" side="LEFT" start="0" end="1"/>)", "cry",
              0.0);
  EXPECT_NEAR(run.at(0.5).tearFrequency, 0.25f, kEps);
  const ChannelTargets& held = run.at(10.0);
  EXPECT_NEAR(held.tearFrequency, 0.5f, kEps);
  EXPECT_EQ(held.tearSide, Side::Left);
  EXPECT_TRUE(has(run.ids, "cry:end"));
  EXPECT_EQ(run.r.active_blocks(), 0u);

  run.perform(R"(<vg:tearsShift id="t" frequency="0" start="0" end="2"/>)", "stop", 10.0);
  const ChannelTargets& fading = run.at(11.0);
  EXPECT_NEAR(fading.tearFrequency, 0.25f, kEps);
  EXPECT_EQ(fading.tearSide, Side::Left);  // fading tears keep their side
  EXPECT_NEAR(run.at(12.0).tearFrequency, 0.0f, kEps);
  EXPECT_NEAR(run.at(40.0).tearFrequency, 0.0f, kEps);
}

TEST(TearsShift, ANewSideHoldsFromTheShiftsStart) {
  Timeline run;
  run.perform(R"(<vg:tearsShift id="t" frequency="0.4" side="LEFT" start="0" end="1"/>)", "a",
              0.0);
  run.at(5.0);
  run.perform(R"(<vg:tearsShift id="t" frequency="0.8" side="RIGHT" start="0" end="1"/>)", "b",
              5.0);
  EXPECT_EQ(run.at(5.0).tearSide, Side::Right);
  EXPECT_NEAR(run.at(5.5).tearFrequency, 0.6f, kEps);
  EXPECT_NEAR(run.at(9.0).tearFrequency, 0.8f, kEps);
}

TEST(TearsShift, TransientTearsTakeTheLargerFrequencyOverTheShiftsFloor) {
  Timeline run;
  run.perform(R"(<vg:tearsShift id="t" frequency="0.5" side="LEFT" start="0" end="0.5"/>)",
              "base", 0.0);
  run.at(1.0);
  // Weaker than the floor: the persistent tears stay as they are.
  run.perform(R"(<vg:tears id="weak" frequency="0.2" side="RIGHT" start="0" end="4"/>)", "weak",
              1.0);
  const ChannelTargets& weak = run.at(3.0);
  EXPECT_NEAR(weak.tearFrequency, 0.5f, kEps);
  EXPECT_EQ(weak.tearSide, Side::Left);
  run.at(6.0);
  // Stronger: frequency * envelope where that is larger, on its own side; then back.
  run.perform(R"(<vg:tears id="sob" frequency="3" side="BOTH" start="0" end="4"/>)", "sob", 6.0);
  const ChannelTargets& sob = run.at(8.0);
  EXPECT_NEAR(sob.tearFrequency, 3.0f, kEps);
  EXPECT_EQ(sob.tearSide, Side::Both);
  const ChannelTargets& after = run.at(10.5);
  EXPECT_NEAR(after.tearFrequency, 0.5f, kEps);
  EXPECT_EQ(after.tearSide, Side::Left);
}

TEST(TearsShift, ReplaceFreezesTheShiftMidRamp) {
  Timeline run;
  run.perform(R"(<vg:tearsShift id="t" frequency="2" start="0" end="4"/>)", "well", 0.0);
  const float frozen = run.at(2.0).tearFrequency;
  EXPECT_NEAR(frozen, 1.0f, kEps);
  run.perform(R"(<wait id="w"/>)", "cut", 2.0, "REPLACE");
  EXPECT_TRUE(has(run.ids, "well:end"));
  EXPECT_NEAR(run.at(3.0).tearFrequency, frozen, kEps);
  EXPECT_NEAR(run.at(30.0).tearFrequency, frozen, kEps);
}

TEST(LightAndTearsShifts, MergeBlocksLeaveAnotherClientsBlockRunning) {
  // What the control panel relies on: its light and tears controls end only their own blocks.
  Timeline run;
  run.perform(R"(<vg:emotion id="e" name="happiness" amount="1" start="0" end="20"/>)", "other",
              0.0);
  run.at(1.0);
  for (int i = 0; i < 4; ++i) {
    const double t = 1.0 + i;
    const std::string n = std::to_string(i);
    run.perform(R"(<vg:lightShift id="l" luminance=")" + std::to_string(100 + 500 * i) +
                    R"(" start="0" end="0.3"/><vg:tearsShift id="t" frequency=")" +
                    std::to_string(0.25 * i) + R"(" start="0" end="0.3"/>)",
                "panel" + n, t);
    run.at(t + 0.5);
    EXPECT_TRUE(has(run.ids, "panel" + n + ":end"));
  }
  EXPECT_NEAR(run.r.channel_targets().luminance, 1600.0f, 1e-2f);
  EXPECT_NEAR(run.r.channel_targets().tearFrequency, 0.75f, kEps);
  EXPECT_NEAR(run.r.channel_targets().actionUnits.get(12), 1.0f, kEps);  // happiness, running
  EXPECT_FALSE(has(run.ids, "other:end"));
}

// --- vg:effectorShift value="release" ---------------------------------------------------

// Steps from t0 to t1 at 60 Hz and returns the largest change of effector e between ticks.
float largest_step(Timeline& run, Effector e, double t0, double t1) {
  float last = run.r.state().effectors[e];
  float largest = 0.0f;
  for (int k = 1; t0 + k / 60.0 <= t1 + 1e-9; ++k) {
    run.at(t0 + k / 60.0);
    const float v = run.r.state().effectors[e];
    largest = std::max(largest, std::abs(v - last));
    last = v;
  }
  return largest;
}

TEST(EffectorShiftRelease, ReturnsToTheToneDrivenValueContinuouslyAndClearsTheOverride) {
  Timeline run;
  // Tones give skinTone 0.5 + (0 - 60) / 200 = 0.2; the shift holds it at 0.9.
  run.perform(R"(<vg:ansShift id="a" sympathetic="60" start="0" end="0.1"/>
                 <vg:effectorShift id="e" name="skinTone" value="0.9" start="0" end="0.5"/>)",
              "hold", 0.0);
  largest_step(run, Effector::SkinTone, 0.0, 20.0);
  EXPECT_NEAR(run.r.state().effectors.skinTone, 0.9f, kEps);
  EXPECT_NEAR(override_of(run.r.channel_targets(), Effector::SkinTone), 0.9f, kEps);

  run.perform(R"(<vg:effectorShift id="r" name="skinTone" value="release" start="0" end="2"/>)",
              "release", 20.0);
  // Smoothstep over 2 s from 0.9 to 0.2: at most 1.5 * 0.7 / 2 per second, 0.0088 a tick.
  const float during = largest_step(run, Effector::SkinTone, 20.0, 21.99);
  EXPECT_LT(during, 0.0095f);
  EXPECT_GT(during, 0.005f);  // it did move
  EXPECT_FALSE(std::isnan(override_of(run.r.channel_targets(), Effector::SkinTone)));
  // Across the end of the ramp, where the override is dropped: no jump.
  const float across = largest_step(run, Effector::SkinTone, 21.99, 22.2);
  EXPECT_LT(across, 1e-3f);
  EXPECT_TRUE(std::isnan(override_of(run.r.channel_targets(), Effector::SkinTone)));
  EXPECT_NEAR(run.r.state().effectors.skinTone, 0.2f, 1e-3f);
  EXPECT_TRUE(has(run.ids, "release:r:end"));

  // From now on the tones drive it again: a new tone moves the effector.
  run.perform(R"(<vg:ansShift id="a" sympathetic="0" parasympathetic="40" start="0" end="0.1"/>)",
              "tones", 23.0);
  largest_step(run, Effector::SkinTone, 23.0, 60.0);
  EXPECT_TRUE(std::isnan(override_of(run.r.channel_targets(), Effector::SkinTone)));
  EXPECT_NEAR(run.r.state().effectors.skinTone, 0.7f, 1e-3f);
}

TEST(EffectorShiftRelease, FollowsTheTonesWhileTheyChangeDuringTheRamp) {
  RealizerOptions o;
  o.instantPhysiology = true;
  Timeline run(o);
  run.perform(R"(<vg:effectorShift id="e" name="sweat" value="0.1"/>)", "hold", 0.0);
  run.at(5.0);
  run.perform(R"(<vg:effectorShift id="r" name="sweat" value="release" start="0" end="2"/>
                 <vg:ansShift id="a" sympathetic="80" start="0.5" end="1.5"/>)",
              "release", 5.0);
  const float largest = largest_step(run, Effector::Sweat, 5.0, 8.0);
  // Sweat = S / 100 goes to 0.8 while the release moves toward it: still no jump.
  EXPECT_LT(largest, 0.03f);
  EXPECT_NEAR(run.r.state().effectors.sweat, 0.8f, 1e-4f);
  EXPECT_TRUE(std::isnan(override_of(run.r.channel_targets(), Effector::Sweat)));
}

TEST(EffectorShiftRelease, ThePupilReturnsToTheLightAndTonesWithoutAJump) {
  RealizerOptions o;
  o.instantPhysiology = true;  // the light reflex settles at once: its term is exact
  Timeline run(o);
  run.perform(R"(<vg:lightShift id="l" luminance="3000" start="0" end="0.1"/>
                 <vg:effectorShift id="p" name="pupil" value="0.9" start="0" end="0.5"/>)",
              "hold", 0.0);
  largest_step(run, Effector::Pupil, 0.0, 3.0);
  EXPECT_NEAR(run.r.state().effectors.pupil, 0.9f, kEps);
  run.perform(R"(<vg:effectorShift id="r" name="pupil" value="release" start="0" end="1"/>)",
              "release", 3.0);
  largest_step(run, Effector::Pupil, 3.0, 3.99);
  const float across = largest_step(run, Effector::Pupil, 3.99, 4.2);
  EXPECT_LT(across, 1e-3f);
  EXPECT_TRUE(std::isnan(override_of(run.r.channel_targets(), Effector::Pupil)));
  EXPECT_LT(run.r.state().effectors.pupil, 0.5f);  // bright light: constricted
}

TEST(EffectorShiftRelease, ReleasingAnEffectorTheTonesDriveChangesNothing) {
  Timeline run;
  run.perform(R"(<vg:effectorShift id="r" name="sweat" value="release" start="0" end="1"/>)",
              "release", 0.0);
  EXPECT_TRUE(std::isnan(override_of(run.at(0.5), Effector::Sweat)));
  EXPECT_TRUE(std::isnan(override_of(run.at(2.0), Effector::Sweat)));
  EXPECT_TRUE(has(run.ids, "release:r:end"));
  EXPECT_TRUE(run.warnings.empty()) << run.dump();
}

TEST(EffectorShiftRelease, ReplaceMidReleaseHoldsWhereItGot) {
  RealizerOptions o;
  o.instantPhysiology = true;
  Timeline run(o);
  run.perform(R"(<vg:effectorShift id="e" name="scleraRedness" value="1"/>)", "hold", 0.0);
  run.at(5.0);
  run.perform(R"(<vg:effectorShift id="r" name="scleraRedness" value="release" start="0" end="2"/>)",
              "release", 5.0);
  const float mid = override_of(run.at(6.0), Effector::ScleraRedness);
  EXPECT_NEAR(mid, 0.75f, kEps);  // halfway from 1 to the tone-driven 0.5
  run.perform(R"(<wait id="w"/>)", "cut", 6.0, "REPLACE");
  EXPECT_NEAR(override_of(run.at(7.0), Effector::ScleraRedness), mid, kEps);
  EXPECT_NEAR(override_of(run.at(30.0), Effector::ScleraRedness), mid, kEps);
}

// --- malformed values -------------------------------------------------------------------

TEST(ShiftValues, MalformedValuesAreParsingFailuresWithTheReason) {
  Timeline run;
  run.perform(R"(<vg:lightShift id="l1" luminance="bright"/>
                 <vg:lightShift id="l2"/>
                 <vg:lightShift id="l3" luminance="1e9" start="0" end="0.5"/>
                 <vg:tearsShift id="t1"/>
                 <vg:tearsShift id="t2" frequency="-1"/>
                 <vg:tearsShift id="t3" frequency="0.3" side="UP" start="0" end="0.5"/>
                 <vg:effectorShift id="e1" name="pupil" value="releas"/>
                 <vg:effectorShift id="e2" name="pupil" value="1.5" start="0" end="0.5"/>)",
              "bad", 0.0);
  using bml::WarningType;
  constexpr auto kParsing = WarningType::ParsingFailure;
  EXPECT_TRUE(run.warned(kParsing, "bad:l1", "is not a number: behaviour skipped")) << run.dump();
  EXPECT_TRUE(run.warned(kParsing, "bad:l2", "needs attribute 'luminance'")) << run.dump();
  EXPECT_TRUE(run.warned(kParsing, "bad:l3", "outside 0..100000: clamped to 100000")) << run.dump();
  EXPECT_TRUE(run.warned(kParsing, "bad:t1", "needs attribute 'frequency'")) << run.dump();
  EXPECT_TRUE(run.warned(kParsing, "bad:t2", "outside 0..10: clamped to 0")) << run.dump();
  EXPECT_TRUE(run.warned(kParsing, "bad:t3", "is not one of LEFT, RIGHT, BOTH: ignored"))
      << run.dump();
  EXPECT_TRUE(run.warned(kParsing, "bad:e1", "is not a number or one of release")) << run.dump();
  EXPECT_TRUE(run.warned(kParsing, "bad:e2", "clamped to 1")) << run.dump();
  // What was usable plays: the clamped light, the tears on the default side, the pupil at 1.
  const ChannelTargets& c = run.at(1.0);
  EXPECT_NEAR(c.luminance, 1.0e5f, 1.0f) << run.dump();
  EXPECT_NEAR(c.tearFrequency, 0.3f, kEps);
  EXPECT_EQ(c.tearSide, Side::Both);
  EXPECT_NEAR(override_of(c, Effector::Pupil), 1.0f, kEps);
}

TEST(ShiftValues, TheShiftsHaveStartAndEndOnly) {
  Timeline run;
  run.perform(R"(<vg:lightShift id="l" luminance="500" attackPeak="0.2"/>)", "b", 0.0);
  EXPECT_TRUE(run.warned(bml::WarningType::CustomAttributeNotSupported, "b:l",
                         "is not a sync point of <vg:lightShift> (start, end)"))
      << run.dump();
  run.at(2.0);
  EXPECT_TRUE(has(run.ids, "b:l:start"));
  EXPECT_TRUE(has(run.ids, "b:l:end"));
  EXPECT_FALSE(has(run.ids, "b:l:attackPeak"));
}

TEST(ShiftValues, PredictionsNameTheShiftsWithTheirStartAndEnd) {
  Realizer r;
  r.perform(block_xml(R"(<vg:lightShift id="l" luminance="500" start="0.5" end="1.5"/>
                         <vg:tearsShift id="t" frequency="1"/>
                         <vg:effectorShift id="e" name="sweat" value="release" start="0" end="2"/>)",
                      "b"),
            1, 0.0);
  const PredictionFeedback* p = nullptr;
  const std::vector<FeedbackEvent> events = r.take_feedback();
  for (const auto& e : events)
    if (auto* f = std::get_if<PredictionFeedback>(&e.feedback)) p = f;
  ASSERT_NE(p, nullptr);
  ASSERT_EQ(p->behaviours.size(), 3u);
  auto syncs = [](const PredictedBehaviour& b) {
    std::string out;
    for (const auto& s : b.syncs) out += s.sync + "@" + std::to_string(s.globalTime) + " ";
    return out;
  };
  EXPECT_EQ(p->behaviours[0].type, "lightShift");
  EXPECT_EQ(syncs(p->behaviours[0]), "start@0.500000 end@1.500000 ");
  EXPECT_EQ(p->behaviours[1].type, "tearsShift");
  EXPECT_EQ(syncs(p->behaviours[1]), "start@0.000000 end@1.000000 ");  // default 1 s
  EXPECT_EQ(p->behaviours[2].type, "effectorShift");
  EXPECT_NEAR(p->globalEnd, 2.0, 1e-9);
}

// --- vg:faceFacsShift and a stray lexeme ------------------------------------------------

TEST(FaceFacsShiftLexeme, AStrayLexemeIsWarnedAboutAndNotPlayed) {
  Timeline run;
  run.perform(R"(<vg:faceFacsShift id="s" au="12" amount="0.6" lexeme="RAISE_BROWS" end="0.5"/>)",
              "b", 0.0);
  EXPECT_TRUE(run.warned(bml::WarningType::CustomAttributeNotSupported, "b:s",
                         "'lexeme' is not an attribute"))
      << run.dump();
  const ChannelTargets& c = run.at(2.0);
  EXPECT_NEAR(c.actionUnits.get(12), 0.6f, kEps);
  EXPECT_NEAR(c.actionUnits.get(1), 0.0f, kEps);  // RAISE_BROWS would be AU1 + AU2
  EXPECT_NEAR(c.actionUnits.get(2), 0.0f, kEps);
}

}  // namespace
}  // namespace vagus
