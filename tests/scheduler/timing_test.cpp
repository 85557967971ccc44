// Timing cases from BML 1.0: every test asserts resolved sync-point times (seconds).
#include "helpers.h"

namespace vagus {
namespace {

using bml::WarningType;
using test::at;
using test::find;
using test::has_warning;
using test::kTol;
using test::schedule;

TEST(Timing, FaceFacsDefaultsOneSecondTenAndNinetyPercent) {
  auto r = schedule(R"(<ext:faceFacs id="f" au="12" amount="0.8"/>)");
  EXPECT_NEAR(at(r, "f", "start"), 0.0, kTol);
  EXPECT_NEAR(at(r, "f", "attackPeak"), 0.1, kTol);
  EXPECT_NEAR(at(r, "f", "relax"), 0.9, kTol);
  EXPECT_NEAR(at(r, "f", "end"), 1.0, kTol);
  EXPECT_NEAR(r.block.end, 1.0, kTol);
}

TEST(Timing, AbsoluteStartIsRelativeToBlockStart) {
  auto r = schedule(R"(<faceLexeme id="f" lexeme="RAISE_BROWS" start="2"/>)", 10.0);
  EXPECT_NEAR(at(r, "f", "start"), 12.0, kTol);
  EXPECT_NEAR(at(r, "f", "attackPeak"), 12.1, kTol);
  EXPECT_NEAR(at(r, "f", "end"), 13.0, kTol);
}

TEST(Timing, StartAndEndGivenScaleTheProportions) {
  auto r = schedule(R"(<faceLexeme id="f" lexeme="RAISE_BROWS" start="1" end="3"/>)");
  EXPECT_NEAR(at(r, "f", "attackPeak"), 1.2, kTol);
  EXPECT_NEAR(at(r, "f", "relax"), 2.8, kTol);
}

TEST(Timing, OnlyEndGivenPlacesByDefaultDuration) {
  auto r = schedule(R"(<faceLexeme id="f" lexeme="RAISE_BROWS" end="2"/>)");
  EXPECT_NEAR(at(r, "f", "start"), 1.0, kTol);
  EXPECT_NEAR(at(r, "f", "attackPeak"), 1.1, kTol);
}

TEST(Timing, OnlyAttackPeakGiven) {
  auto r = schedule(R"(<faceLexeme id="f" lexeme="RAISE_BROWS" attackPeak="0.5"/>)");
  EXPECT_NEAR(at(r, "f", "start"), 0.4, kTol);
  EXPECT_NEAR(at(r, "f", "relax"), 1.3, kTol);
  EXPECT_NEAR(at(r, "f", "end"), 1.4, kTol);
}

TEST(Timing, AttackPeakAndRelaxGivenExtrapolateOutward) {
  auto r = schedule(R"(<faceLexeme id="f" lexeme="RAISE_BROWS" attackPeak="1" relax="3"/>)");
  EXPECT_NEAR(at(r, "f", "start"), 0.9, kTol);
  EXPECT_NEAR(at(r, "f", "end"), 3.1, kTol);
}

TEST(Timing, StartAndRelaxGiven) {
  auto r = schedule(R"(<faceLexeme id="f" lexeme="RAISE_BROWS" start="1" relax="2.6"/>)");
  EXPECT_NEAR(at(r, "f", "attackPeak"), 1.0 + 1.6 / 9.0, kTol);  // 1 + (0.1/0.9) * 1.6
  EXPECT_NEAR(at(r, "f", "end"), 2.7, kTol);
}

TEST(Timing, ReferenceToAnotherBehavioursEnd) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS"/>
                       <faceLexeme id="b" lexeme="LOWER_BROWS" start="a:end"/>)");
  EXPECT_NEAR(at(r, "b", "start"), 1.0, kTol);
  EXPECT_NEAR(at(r, "b", "end"), 2.0, kTol);
  EXPECT_NEAR(r.block.end, 2.0, kTol);
}

TEST(Timing, ReferenceWithPositiveOffset) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS"/>
                       <faceLexeme id="b" lexeme="LOWER_BROWS" start="a:end+0.5"/>)");
  EXPECT_NEAR(at(r, "b", "start"), 1.5, kTol);
}

TEST(Timing, ReferenceWithNegativeOffsetOverlaps) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS"/>
                       <faceLexeme id="b" lexeme="LOWER_BROWS" start="a:end-0.5"/>)");
  EXPECT_NEAR(at(r, "b", "start"), 0.5, kTol);
}

TEST(Timing, ChainOfThree) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="0.5"/>
                       <faceLexeme id="b" lexeme="LOWER_BROWS" start="a:end"/>
                       <faceLexeme id="c" lexeme="OPEN_LIPS" start="b:relax+0.1"/>)");
  EXPECT_NEAR(at(r, "b", "start"), 1.5, kTol);
  EXPECT_NEAR(at(r, "c", "start"), 2.5, kTol);
  EXPECT_NEAR(r.block.end, 3.5, kTol);
}

TEST(Timing, ForwardReferenceToLaterBehaviour) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="b:end"/>
                       <faceLexeme id="b" lexeme="LOWER_BROWS" start="1"/>)");
  EXPECT_NEAR(at(r, "a", "start"), 2.0, kTol);
}

TEST(Timing, ReferenceSetsAnInnerSyncPoint) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="1"/>
                       <faceLexeme id="b" lexeme="LOWER_BROWS" attackPeak="a:relax"/>)");
  EXPECT_NEAR(at(r, "b", "attackPeak"), 1.9, kTol);
  EXPECT_NEAR(at(r, "b", "start"), 1.8, kTol);
}

TEST(Timing, EndReferencedToAnotherStartGivenOwnStart) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="3"/>
                       <faceLexeme id="b" lexeme="LOWER_BROWS" start="1" end="a:start"/>)");
  EXPECT_NEAR(at(r, "b", "end"), 3.0, kTol);
  EXPECT_NEAR(at(r, "b", "attackPeak"), 1.2, kTol);
}

TEST(Timing, HeadNodDefaultLayout) {
  auto r = schedule(R"(<head id="h" lexeme="NOD"/>)");
  EXPECT_NEAR(at(r, "h", "ready"), 0.1, kTol);
  EXPECT_NEAR(at(r, "h", "strokeStart"), 0.2, kTol);
  EXPECT_NEAR(at(r, "h", "stroke"), 0.4, kTol);
  EXPECT_NEAR(at(r, "h", "strokeEnd"), 0.6, kTol);
  EXPECT_NEAR(at(r, "h", "relax"), 0.7, kTol);
  EXPECT_NEAR(at(r, "h", "end"), 0.9, kTol);
}

TEST(Timing, HeadRepetitionGivesOneStrokePerPeriod) {
  auto r = schedule(R"(<head id="h" lexeme="NOD" repetition="3"/>)");
  EXPECT_NEAR(at(r, "h", "stroke"), 0.4, kTol);
  EXPECT_NEAR(at(r, "h", "stroke:2"), 0.8, kTol);
  EXPECT_NEAR(at(r, "h", "stroke:3"), 1.2, kTol);
  EXPECT_NEAR(at(r, "h", "strokeEnd"), 1.4, kTol);
  EXPECT_NEAR(at(r, "h", "end"), 1.7, kTol);
}

TEST(Timing, ShakeUsesItsOwnPeriod) {
  auto r = schedule(R"(<head id="h" lexeme="SHAKE" repetition="2"/>)");
  EXPECT_NEAR(at(r, "h", "stroke"), 0.35, kTol);
  EXPECT_NEAR(at(r, "h", "stroke:2"), 0.65, kTol);
}

TEST(Timing, ReferenceToSecondStroke) {
  auto r = schedule(R"(<head id="h" lexeme="NOD" repetition="3" start="1"/>
                       <faceLexeme id="f" lexeme="RAISE_BROWS" attackPeak="h:stroke:2"/>)");
  EXPECT_NEAR(at(r, "f", "attackPeak"), 1.8, kTol);
}

TEST(Timing, ReferenceToStrokeOneIsTheFirstStroke) {
  auto r = schedule(R"(<head id="h" lexeme="NOD" repetition="2"/>
                       <faceLexeme id="f" lexeme="RAISE_BROWS" attackPeak="h:stroke:1"/>)");
  EXPECT_NEAR(at(r, "f", "attackPeak"), 0.4, kTol);
}

TEST(Timing, HeadOnlyStrokeGiven) {
  auto r = schedule(R"(<head id="h" lexeme="NOD" stroke="1"/>)");
  EXPECT_NEAR(at(r, "h", "start"), 0.6, kTol);
  EXPECT_NEAR(at(r, "h", "end"), 1.5, kTol);
}

TEST(Timing, HeadStartAndEndStretchTheStrokes) {
  auto r = schedule(R"(<head id="h" lexeme="NOD" start="1" end="2.8"/>)");
  EXPECT_NEAR(at(r, "h", "stroke"), 1.8, kTol);
  EXPECT_NEAR(at(r, "h", "strokeEnd"), 2.2, kTol);
}

TEST(Timing, GazeDefaults) {
  auto r = schedule(R"(<gaze id="g" target="camera"/>)");
  // From the resting fixation (0, 0, 1) to the camera (0, 0, 0.6): a vergence-only shift.
  const double arrival = predict_gaze_shift_duration(
      gaze_shift_amplitude({0, 0, 1}, kCameraTarget), GazeInfluence::Eyes);
  EXPECT_NEAR(at(r, "g", "ready"), arrival, kTol);
  EXPECT_GT(arrival, OculomotorOptions{}.saccadeLatency);
  EXPECT_NEAR(at(r, "g", "relax"), 1.75, kTol);
  EXPECT_NEAR(at(r, "g", "end"), 2.0, kTol);
}

TEST(Timing, GazeReadyIsThePredictedArrival) {
  // 40 degrees to the side, with the head: longer than a small eyes-only shift.
  const char* body = R"(<vg:target id="side" position="0.84 0 1"/>
      <gaze id="eyes" target="side" start="1"/>
      <gaze id="head" target="side" start="1" influence="HEAD"/>
      <gaze id="span" target="side" start="1" end="9"/>
      <gaze id="given" target="side" start="1" ready="1.1"/>)";
  auto r = schedule(body);
  const Vec3f side{0.84f, 0.0f, 1.0f};
  const float amplitude = gaze_shift_amplitude({0, 0, 1}, side);
  EXPECT_GT(amplitude, 30.0f);
  const double eyes = predict_gaze_shift_duration(amplitude, GazeInfluence::Eyes);
  const double head = predict_gaze_shift_duration(amplitude, GazeInfluence::Head);
  EXPECT_NEAR(at(r, "eyes", "ready"), 1.0 + eyes, kTol);
  EXPECT_NEAR(at(r, "head", "ready"), 1.0 + head, kTol);
  EXPECT_GT(head, eyes);
  // The author's span stretches relax, not the eyes.
  EXPECT_NEAR(at(r, "span", "ready"), 1.0 + eyes, kTol);
  EXPECT_NEAR(at(r, "given", "ready"), 1.1, kTol);
  // Faster eyes arrive sooner.
  auto fast = schedule(R"(<vg:target id="side" position="0.84 0 1"/>
      <gaze id="g" target="side" vg:eyeSpeed="2"/>)");
  EXPECT_LT(at(fast, "g", "ready"), eyes);
}

TEST(Timing, GazeShiftEndIsThePredictedArrival) {
  auto r = schedule(R"(<gazeShift id="g" target="camera" start="1"/>)");
  const double arrival = predict_gaze_shift_duration(
      gaze_shift_amplitude({0, 0, 1}, kCameraTarget), GazeInfluence::Eyes);
  EXPECT_NEAR(at(r, "g", "end"), 1.0 + arrival, kTol);
  // A later gaze of the block starts from the shifted target: back to the camera from the
  // side is the same amplitude as the context's origin to the side would be.
  ScheduleContext ctx;
  ctx.gazeFrom = {0.84f, 0.0f, 1.0f};
  auto moved = schedule(R"(<gaze id="g" target="camera"/>)", 0.0, ctx);
  const double back = predict_gaze_shift_duration(
      gaze_shift_amplitude({0.84f, 0, 1}, kCameraTarget), GazeInfluence::Eyes);
  EXPECT_NEAR(at(moved, "g", "ready"), back, kTol);
  auto chained = schedule(R"(<vg:target id="side" position="0.84 0 1"/>
      <gazeShift id="s" target="side"/><gaze id="g" target="camera" start="2"/>)");
  EXPECT_NEAR(at(chained, "g", "ready"), 2.0 + back, kTol);
}

TEST(Timing, FaceShiftAndHeadDirectionShiftDefaults) {
  auto r = schedule(R"(<faceShift id="f" lexeme="RAISE_MOUTH_CORNERS"/>
                       <headDirectionShift id="h" target="camera" start="1"/>)");
  EXPECT_NEAR(at(r, "f", "end"), 0.5, kTol);
  EXPECT_NEAR(at(r, "h", "end"), 1.5, kTol);
}

TEST(Timing, WaitDefaultOneSecond) {
  auto r = schedule(R"(<wait id="w"/><faceLexeme id="f" lexeme="OPEN_LIPS" start="w:end"/>)");
  EXPECT_NEAR(at(r, "w", "end"), 1.0, kTol);
  EXPECT_NEAR(at(r, "f", "start"), 1.0, kTol);
}

TEST(Timing, WaitWithExplicitEnd) {
  auto r = schedule(R"(<wait id="w" end="2.5"/>)");
  EXPECT_NEAR(at(r, "w", "start"), 1.5, kTol);
}

TEST(Timing, GestureTimedEvenWithoutBody) {
  auto r = schedule(R"(<gesture id="g" lexeme="BEAT"/>)");
  EXPECT_NEAR(at(r, "g", "stroke"), 0.75, kTol);
  EXPECT_NEAR(at(r, "g", "end"), 1.5, kTol);
  EXPECT_TRUE(has_warning(r, WarningType::BehaviourTypeNotSupported, "bml1:g"));
  EXPECT_FALSE(find(r, "g")->supported);
}

TEST(Timing, PostureAndLocomotionDefaults) {
  auto r = schedule(R"(<posture id="p"><stance type="STANDING"/></posture>
                       <locomotion id="l" target="camera"/>)");
  EXPECT_NEAR(at(r, "p", "ready"), 0.5, kTol);
  EXPECT_NEAR(at(r, "p", "end"), 2.0, kTol);
  EXPECT_NEAR(at(r, "l", "end"), 2.0, kTol);
}

TEST(Timing, VagusExtensionDefaults) {
  auto r = schedule(R"(<vg:ans id="a" sympathetic="80"/>
                       <vg:tears id="t" frequency="0.5"/>
                       <vg:emotion id="e" name="fear"/>
                       <vg:ansShift id="s" parasympathetic="60"/>)");
  EXPECT_NEAR(at(r, "a", "end"), 2.0, kTol);
  EXPECT_NEAR(at(r, "a", "attackPeak"), 0.2, kTol);
  EXPECT_NEAR(at(r, "t", "end"), 5.0, kTol);
  EXPECT_NEAR(at(r, "e", "relax"), 1.8, kTol);
  EXPECT_NEAR(at(r, "s", "end"), 1.0, kTol);
}

TEST(Timing, SpeechWordEstimateAndSyncMarker) {
  // hello: 2 syllables (0.08 + 2 * 0.17), world: 1 syllable (0.08 + 0.17).
  auto r = schedule(R"(<speech id="s"><text>Hello <sync id="tm1"/> world</text></speech>)");
  EXPECT_NEAR(at(r, "s", "tm1"), 0.42, kTol);
  EXPECT_NEAR(at(r, "s", "end"), 0.67, kTol);
}

TEST(Timing, SpeechPunctuationPauses) {
  auto r = schedule(R"(<speech id="s"><text>Yes, no.</text></speech>)");
  EXPECT_NEAR(at(r, "s", "end"), 0.25 + 0.15 + 0.25 + 0.35, kTol);
}

TEST(Timing, SpeechStretchedBetweenStartAndEnd) {
  auto r = schedule(
      R"(<speech id="s" start="1" end="2.34"><text>Hello <sync id="tm1"/> world</text></speech>)");
  EXPECT_NEAR(at(r, "s", "tm1"), 1.0 + 0.42 * 2.0, kTol);
}

TEST(Timing, ReferenceToSpeechSyncPoint) {
  auto r = schedule(R"(<speech id="s" start="0.5"><text>Look <sync id="here"/> there</text></speech>
                       <head id="h" lexeme="NOD" stroke="s:here"/>)");
  EXPECT_NEAR(at(r, "s", "here"), 0.75, kTol);
  EXPECT_NEAR(at(r, "h", "stroke"), 0.75, kTol);
}

TEST(Timing, BehaviourEndsOnSpeechEnd) {
  auto r = schedule(R"(<speech id="s"><text>one two three</text></speech>
                       <faceLexeme id="f" lexeme="RAISE_BROWS" start="s:start" end="s:end"/>)");
  EXPECT_NEAR(at(r, "f", "end"), 0.75, kTol);
}

TEST(Timing, SynchronizeTwoUnconstrainedBehaviours) {
  auto r = schedule(R"(<head id="h" lexeme="NOD"/>
                       <faceLexeme id="f" lexeme="RAISE_BROWS"/>
                       <constraint id="c"><synchronize>
                         <sync ref="h:stroke"/><sync ref="f:attackPeak"/>
                       </synchronize></constraint>)");
  EXPECT_NEAR(at(r, "h", "stroke"), 0.4, kTol);
  EXPECT_NEAR(at(r, "f", "attackPeak"), 0.4, kTol);
  EXPECT_NEAR(at(r, "f", "start"), 0.3, kTol);
}

TEST(Timing, SynchronizeLedByTheConstrainedMember) {
  auto r = schedule(R"(<faceLexeme id="f" lexeme="RAISE_BROWS"/>
                       <head id="h" lexeme="NOD" stroke="2"/>
                       <constraint id="c"><synchronize>
                         <sync ref="f:attackPeak"/><sync ref="h:stroke"/>
                       </synchronize></constraint>)");
  EXPECT_NEAR(at(r, "f", "attackPeak"), 2.0, kTol);
}

TEST(Timing, SynchronizeWithAnchorRef) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="1"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS"/>
                       <constraint id="c"><synchronize ref="a:end">
                         <sync ref="b:start"/>
                       </synchronize></constraint>)");
  EXPECT_NEAR(at(r, "b", "start"), 2.0, kTol);
}

TEST(Timing, SynchronizeMemberWithOffset) {
  // The points a:end and b:start+0.5 coincide, so b starts half a second before a ends.
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="1"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS"/>
                       <constraint id="c"><synchronize>
                         <sync ref="a:end"/><sync ref="b:start+0.5"/>
                       </synchronize></constraint>)");
  EXPECT_NEAR(at(r, "b", "start"), 1.5, kTol);
}

TEST(Timing, SynchronizeThreeMembers) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="1"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS"/>
                       <head id="h" lexeme="NOD"/>
                       <constraint id="c"><synchronize>
                         <sync ref="b:attackPeak"/><sync ref="a:relax"/><sync ref="h:stroke"/>
                       </synchronize></constraint>)");
  EXPECT_NEAR(at(r, "b", "attackPeak"), 1.9, kTol);
  EXPECT_NEAR(at(r, "h", "stroke"), 1.9, kTol);
}

TEST(Timing, AfterMovesAFloatingBehaviour) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="1"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS"/>
                       <constraint id="c"><after ref="a:end"><sync ref="b:start"/></after></constraint>)");
  EXPECT_NEAR(at(r, "b", "start"), 2.0, kTol);
}

TEST(Timing, BeforeAlreadySatisfiedChangesNothing) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="3"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS"/>
                       <constraint id="c"><before ref="a:start"><sync ref="b:end"/></before></constraint>)");
  EXPECT_NEAR(at(r, "b", "start"), 0.0, kTol);
}

TEST(Timing, BeforeMovesAFloatingAnchor) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS" start="2"/>
                       <constraint id="c"><before ref="a:start"><sync ref="b:end"/></before></constraint>)");
  EXPECT_NEAR(at(r, "a", "start"), 3.0, kTol);
}

TEST(Timing, BeforeAndAfterContradictionDropsTheMember) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="1"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS" start="0.5"/>
                       <constraint id="c"><after ref="a:end"><sync ref="b:start"/></after></constraint>)");
  EXPECT_EQ(find(r, "b"), nullptr);
  EXPECT_TRUE(has_warning(r, WarningType::ImpossibleToSchedule, "bml1:b"));
  EXPECT_NEAR(at(r, "a", "start"), 1.0, kTol);
}

TEST(Timing, ConflictingBeforeAndAfterOnOneFloatingBehaviour) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="2"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS"/>
                       <constraint id="c1"><after ref="a:end"><sync ref="b:start"/></after></constraint>
                       <constraint id="c2"><before ref="a:start"><sync ref="b:end"/></before></constraint>)");
  EXPECT_EQ(find(r, "b"), nullptr);
  EXPECT_NE(find(r, "a"), nullptr);
}

TEST(Timing, CycleDropsBothBehaviours) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="b:end"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS" start="a:end"/>
                       <faceLexeme id="c" lexeme="LOWER_BROWS"/>)");
  EXPECT_EQ(find(r, "a"), nullptr);
  EXPECT_EQ(find(r, "b"), nullptr);
  EXPECT_NE(find(r, "c"), nullptr);
  EXPECT_TRUE(has_warning(r, WarningType::ImpossibleToSchedule, "bml1:a"));
  EXPECT_TRUE(has_warning(r, WarningType::ImpossibleToSchedule, "bml1:b"));
}

TEST(Timing, DecreasingSyncPointsAreImpossible) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="2" end="1"/>)");
  EXPECT_EQ(find(r, "a"), nullptr);
  EXPECT_TRUE(has_warning(r, WarningType::ImpossibleToSchedule, "bml1:a"));
  EXPECT_NEAR(r.block.end, 0.0, kTol);
}

TEST(Timing, ReferenceToMissingBehaviourDrops) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="ghost:end"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS"/>)");
  EXPECT_EQ(find(r, "a"), nullptr);
  ASSERT_TRUE(has_warning(r, WarningType::ImpossibleToSchedule, "bml1:a"));
  EXPECT_NE(r.warnings.front().description.find("ghost"), std::string::npos);
  EXPECT_NE(find(r, "b"), nullptr);
}

TEST(Timing, ReferenceToMissingSyncPointDrops) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS" start="a:stroke"/>)");
  EXPECT_EQ(find(r, "b"), nullptr);
  EXPECT_TRUE(has_warning(r, WarningType::ImpossibleToSchedule, "bml1:b"));
}

TEST(Timing, ReferenceToMissingStrokeRepetitionDrops) {
  auto r = schedule(R"(<head id="h" lexeme="NOD" repetition="2"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS" start="h:stroke:3"/>)");
  EXPECT_EQ(find(r, "b"), nullptr);
}

TEST(Timing, TimeBeforeBlockStartIsImpossible) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS" start="a:start-0.5"/>)", 4.0);
  EXPECT_EQ(find(r, "b"), nullptr);
  EXPECT_TRUE(has_warning(r, WarningType::ImpossibleToSchedule, "bml1:b"));
}

TEST(Timing, NegativeAbsoluteStartIsImpossible) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="-1"/>)", 2.0);
  EXPECT_EQ(find(r, "a"), nullptr);
  EXPECT_TRUE(has_warning(r, WarningType::ImpossibleToSchedule, "bml1:a"));
}

TEST(Timing, OnlyEndBeforeDefaultDurationIsImpossible) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" end="0.5"/>)");
  EXPECT_EQ(find(r, "a"), nullptr);
}

TEST(Timing, DependentOfDroppedBehaviourIsDropped) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="2" end="1"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS" start="a:end"/>
                       <faceLexeme id="c" lexeme="LOWER_BROWS" start="b:end"/>)");
  EXPECT_EQ(find(r, "b"), nullptr);
  EXPECT_EQ(find(r, "c"), nullptr);
  EXPECT_TRUE(has_warning(r, WarningType::ImpossibleToSchedule, "bml1:c"));
}

TEST(Timing, SelfReferenceSetsDuration) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="1" end="a:start+3"/>)");
  EXPECT_NEAR(at(r, "a", "end"), 4.0, kTol);
  EXPECT_NEAR(at(r, "a", "attackPeak"), 1.3, kTol);
}

TEST(Timing, SelfReferenceWithoutOtherTimes) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" end="a:start+2"/>)");
  EXPECT_NEAR(at(r, "a", "start"), 0.0, kTol);
  EXPECT_NEAR(at(r, "a", "end"), 2.0, kTol);
}

TEST(Timing, CrossBlockReference) {
  ScheduleContext ctx;
  ctx.external = [](std::string_view blk, std::string_view beh, std::string_view sync) -> std::optional<double> {
    if (blk == "bml0" && beh == "s" && sync == "end") return 7.5;
    return std::nullopt;
  };
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="bml0:s:end+0.5"/>)", 5.0, ctx);
  EXPECT_NEAR(at(r, "a", "start"), 8.0, kTol);
  EXPECT_NEAR(r.block.end, 9.0, kTol);
}

TEST(Timing, CrossBlockReferenceToUnknownBlockDrops) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="nope:s:end"/>)");
  EXPECT_EQ(find(r, "a"), nullptr);
  EXPECT_TRUE(has_warning(r, WarningType::ImpossibleToSchedule, "bml1:a"));
}

TEST(Timing, ReferenceNamingOwnBlockIsInternal) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="1"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS" start="bml1:a:end"/>)");
  EXPECT_NEAR(at(r, "b", "start"), 2.0, kTol);
}

TEST(Timing, TargetIsInstantaneous) {
  auto r = schedule(R"(<vg:target id="t" name="cup" position="0.2 -0.1 0.5" start="1"/>)");
  EXPECT_NEAR(at(r, "t", "start"), 1.0, kTol);
  EXPECT_NEAR(at(r, "t", "end"), 1.0, kTol);
  ASSERT_EQ(r.targets.size(), 1u);
  EXPECT_EQ(r.targets[0].first, "cup");
  EXPECT_NEAR(r.targets[0].second.x, 0.2f, 1e-6f);
}

TEST(Timing, AppraisalCoversItsChecks) {
  // Novelty alone: onset 0.1 s + attack 0.2 s, held 0.5 s, released 0.3 s.
  auto r = schedule(R"(<vg:appraisal id="a" novelty="0.5"/>)");
  EXPECT_NEAR(at(r, "a", "relax"), 0.9, kTol);
  EXPECT_NEAR(at(r, "a", "end"), 1.2, kTol);
  EXPECT_FALSE(has_warning(r, WarningType::CustomBehaviourNotSupported, "bml1:a"));
  // With the last check (norm compatibility, onset 1.0 s) relax waits for its peak.
  auto all = schedule(R"(<vg:appraisal id="a" novelty="1" normCompatibility="-1"/>)");
  EXPECT_NEAR(at(all, "a", "relax"), 1.0 + 0.2 + kAppraisalHoldSeconds, kTol);
  EXPECT_NEAR(at(all, "a", "end"), 1.2 + kAppraisalHoldSeconds + kAppraisalReleaseSeconds, kTol);
}

TEST(Timing, ConflictingSynchronizeAndAttributeDrops) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="1"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS" start="5"/>
                       <constraint id="c"><synchronize>
                         <sync ref="a:start"/><sync ref="b:start"/>
                       </synchronize></constraint>)");
  EXPECT_EQ(find(r, "b"), nullptr);
  EXPECT_NE(find(r, "a"), nullptr);
}

TEST(Timing, EmptyBlockEndsAtItsStart) {
  auto r = schedule("", 3.0);
  EXPECT_TRUE(r.block.behaviours.empty());
  EXPECT_NEAR(r.block.start, 3.0, kTol);
  EXPECT_NEAR(r.block.end, 3.0, kTol);
}

TEST(Required, FailingRequiredBehaviourFailsTheBlock) {
  auto r = schedule(R"(<required><faceLexeme id="a" lexeme="RAISE_BROWS" start="ghost:end"/></required>
                       <faceLexeme id="b" lexeme="OPEN_LIPS"/>)");
  EXPECT_TRUE(r.failed);
  EXPECT_TRUE(has_warning(r, WarningType::ImpossibleToSchedule, "bml1"));
}

TEST(Required, FailingRequiredConstraintFailsTheBlock) {
  auto r = schedule(R"(<faceLexeme id="a" lexeme="RAISE_BROWS" start="1"/>
                       <faceLexeme id="b" lexeme="OPEN_LIPS" start="0.5"/>
                       <required><constraint id="c"><after ref="a:end"><sync ref="b:start"/></after></constraint></required>)");
  EXPECT_TRUE(r.failed);
}

TEST(Required, SatisfiedRequiredPartRuns) {
  auto r = schedule(R"(<required><faceLexeme id="a" lexeme="RAISE_BROWS"/></required>
                       <faceLexeme id="b" lexeme="OPEN_LIPS" start="ghost:end"/>)");
  EXPECT_FALSE(r.failed);
  EXPECT_NE(find(r, "a"), nullptr);
  EXPECT_EQ(find(r, "b"), nullptr);
}

TEST(Targets, UnknownGazeTargetIsNoSuchTarget) {
  auto r = schedule(R"(<gaze id="g" target="moon"/><faceLexeme id="f" lexeme="OPEN_LIPS" start="g:ready"/>)");
  EXPECT_EQ(find(r, "g"), nullptr);
  EXPECT_TRUE(has_warning(r, WarningType::NoSuchTarget, "bml1:g"));
  EXPECT_EQ(find(r, "f"), nullptr);  // its reference went with it
}

TEST(Targets, TargetDefinedInTheSameBlockIsKnown) {
  auto r = schedule(R"(<vg:target id="t" name="cup" position="0.2 0 0.5"/><gaze id="g" target="cup"/>)");
  EXPECT_NE(find(r, "g"), nullptr);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(Targets, PartialGazeInfluenceWarns) {
  auto r = schedule(R"(<gaze id="g" target="camera" influence="WAIST"/>)");
  EXPECT_NE(find(r, "g"), nullptr);
  EXPECT_TRUE(has_warning(r, WarningType::BehaviourTypeNotSupported, "bml1:g"));
}

TEST(Layout, SyllableEstimate) {
  EXPECT_EQ(estimate_syllables("time"), 1);
  EXPECT_EQ(estimate_syllables("table"), 2);
  EXPECT_EQ(estimate_syllables("realizer"), 3);
  EXPECT_EQ(estimate_syllables("a"), 1);
  EXPECT_EQ(estimate_syllables("--"), 0);
  EXPECT_NEAR(estimate_word_duration("world"), 0.25, kTol);
  EXPECT_NEAR(estimate_word_duration("world."), 0.6, kTol);
}

TEST(Layout, EverySyncLayoutIsOrderedAndNormalised) {
  for (int t = 0; t <= static_cast<int>(bml::kLastBehaviourType); ++t) {
    bml::Behaviour b;
    b.type = static_cast<bml::BehaviourType>(t);
    const SyncLayout l = default_layout(b);
    ASSERT_GE(l.syncs.size(), 2u);
    EXPECT_EQ(l.syncs.front().first, "start");
    EXPECT_EQ(l.syncs.back().first, "end");
    EXPECT_DOUBLE_EQ(l.syncs.front().second, 0.0);
    for (std::size_t i = 1; i < l.syncs.size(); ++i)
      EXPECT_LE(l.syncs[i - 1].second, l.syncs[i].second) << bml::behaviour_type_name(b.type);
    EXPECT_GE(l.duration, 0.0);
  }
}

}  // namespace
}  // namespace vagus
