// vg:faceFacsShift on the timeline: placed like faceShift, moves one Action Unit's persistent
// value from where it is to its amount and leaves it there; combined with running behaviours
// by the intensity-channel rule (docs/TIMING.md, Combining channels).
#include <algorithm>
#include <string>
#include <vector>

#include "helpers.h"

namespace vagus {
namespace {

using test::at;
using test::block_xml;
using test::kTol;
using test::progress_ids;
using test::has;
using ShiftRun = test::Timeline;

constexpr float kEps = 1e-4f;


TEST(FaceFacsShiftTiming, DefaultDurationIsFaceShifts) {
  const ScheduleResult r = test::schedule(R"(<vg:faceFacsShift id="s" au="12" amount="1"/>)");
  EXPECT_NEAR(at(r, "s", "start"), 0.0, kTol);
  EXPECT_NEAR(at(r, "s", "end"), 0.5, kTol);  // faceShift's D (docs/TIMING.md)
  EXPECT_TRUE(r.warnings.empty());
}

TEST(FaceFacsShiftTiming, StartAndEndAsGivenAndReferable) {
  const ScheduleResult r = test::schedule(
      R"(<vg:faceFacsShift id="s" au="12" amount="1" start="1" end="2.5"/>
         <ext:faceFacs id="f" au="6" start="s:end" end="s:end+1"/>)",
      3.0);
  EXPECT_NEAR(at(r, "s", "start"), 4.0, kTol);
  EXPECT_NEAR(at(r, "s", "end"), 5.5, kTol);
  EXPECT_NEAR(at(r, "f", "start"), 5.5, kTol);
}

TEST(FaceFacsShiftChannels, RampsOverStartEndAndPersistsAfterTheBlock) {
  ShiftRun run;
  run.perform(R"(<vg:faceFacsShift id="s" au="12" side="LEFT" amount="0.8" start="1" end="2"/>)",
              "b1", 0.0);
  EXPECT_NEAR(run.at(0.5).actionUnits.left[12], 0.0f, kEps);
  EXPECT_NEAR(run.at(1.5).actionUnits.left[12], 0.4f, kEps);  // smoothstep midpoint
  EXPECT_NEAR(run.at(2.0).actionUnits.left[12], 0.8f, kEps);
  EXPECT_NEAR(run.r.channel_targets().actionUnits.right[12], 0.0f, kEps);  // one side only
  EXPECT_TRUE(has(run.ids, "b1:s:start"));
  EXPECT_TRUE(has(run.ids, "b1:s:end"));
  EXPECT_TRUE(has(run.ids, "b1:end"));
  EXPECT_EQ(run.r.active_blocks(), 0u);
  EXPECT_NEAR(run.at(600.0).actionUnits.left[12], 0.8f, kEps);
  EXPECT_NEAR(run.r.state().actionUnits.left[12], 0.8f, kEps);
}

TEST(FaceFacsShiftChannels, DefaultAmountIsFaceFacss) {
  ShiftRun run;
  run.perform(R"(<vg:faceFacsShift id="s" au="4"/>)", "b1", 0.0);
  EXPECT_NEAR(run.at(5.0).actionUnits.get(4), 0.5f, kEps);
}

TEST(FaceFacsShiftChannels, ShiftDownFromAHigherShiftLandsAtTheLowerValue) {
  ShiftRun run;
  run.perform(R"(<vg:faceFacsShift id="up" au="12" amount="0.9" start="0" end="1"/>)", "b1",
              0.0);
  EXPECT_NEAR(run.at(3.0).actionUnits.get(12), 0.9f, kEps);
  run.perform(R"(<vg:faceFacsShift id="down" au="12" amount="0.3" start="0" end="1"/>)", "b2",
              3.0);
  // From the current 0.9, not from 0: halfway is 0.6.
  EXPECT_NEAR(run.at(3.5).actionUnits.get(12), 0.6f, kEps);
  EXPECT_NEAR(run.at(4.0).actionUnits.get(12), 0.3f, kEps);
  EXPECT_NEAR(run.at(60.0).actionUnits.get(12), 0.3f, kEps);
  // And up again from 0.3.
  run.perform(R"(<vg:faceFacsShift id="up" au="12" amount="0.5" start="0" end="1"/>)", "b3",
              60.0);
  EXPECT_NEAR(run.at(60.5).actionUnits.get(12), 0.4f, kEps);
  EXPECT_NEAR(run.at(61.0).actionUnits.get(12), 0.5f, kEps);
}

TEST(FaceFacsShiftChannels, AShiftMidwayStartsFromWhereTheFirstHasGot) {
  ShiftRun run;
  run.perform(R"(<vg:faceFacsShift id="a" au="12" amount="1" start="0" end="1"/>
                 <vg:faceFacsShift id="b" au="12" amount="0" start="0.5" end="1.5"/>)",
              "b1", 0.0);
  run.at(0.5);
  EXPECT_NEAR(run.at(1.0).actionUnits.get(12), 0.25f, kEps);  // halfway from 0.5 to 0
  EXPECT_NEAR(run.at(2.0).actionUnits.get(12), 0.0f, kEps);
}

TEST(FaceFacsShiftChannels, AmountZeroReleasesBothSides) {
  ShiftRun run;
  run.perform(R"(<vg:faceFacsShift id="l" au="2" side="LEFT" amount="0.7" start="0" end="0.2"/>
                 <vg:faceFacsShift id="r" au="2" side="RIGHT" amount="0.4" start="0" end="0.2"/>)",
              "b1", 0.0);
  const auto& held = run.at(1.0).actionUnits;
  EXPECT_NEAR(held.left[2], 0.7f, kEps);
  EXPECT_NEAR(held.right[2], 0.4f, kEps);
  run.perform(R"(<vg:faceFacsShift id="off" au="2" amount="0" start="0" end="0.2"/>)", "b2", 1.0);
  const auto& released = run.at(2.0).actionUnits;
  EXPECT_NEAR(released.left[2], 0.0f, kEps);
  EXPECT_NEAR(released.right[2], 0.0f, kEps);
}

TEST(FaceFacsShiftChannels, ARunningFaceFacsCombinesByTheLargestRequest) {
  ShiftRun run;
  run.perform(R"(<vg:faceFacsShift id="s" au="12" amount="0.4" start="0" end="0.5"/>)", "b1",
              0.0);
  EXPECT_NEAR(run.at(1.0).actionUnits.get(12), 0.4f, kEps);
  // Another block's transient rises from the shifted value: lerp(0.4, 0.8, w).
  run.perform(R"(<ext:faceFacs id="f" au="12" amount="0.8" start="0" attackPeak="1" relax="9" end="10"/>)",
              "other", 1.0);
  EXPECT_NEAR(run.at(1.5).actionUnits.get(12), 0.6f, kEps);  // w = 0.5
  EXPECT_NEAR(run.at(3.0).actionUnits.get(12), 0.8f, kEps);
  // A MERGE shift of the same AU under it: the faceFacs still asks for 0.8 and is the largest
  // request, and its block runs on.
  run.perform(R"(<vg:faceFacsShift id="s" au="12" amount="0.1" start="0" end="0.5"/>)", "b2",
              3.0);
  EXPECT_NEAR(run.at(4.0).actionUnits.get(12), 0.8f, kEps);
  EXPECT_TRUE(has(run.ids, "b2:end"));
  EXPECT_FALSE(has(run.ids, "other:end"));
  // The faceFacs's release falls back to the new shifted value, lerp(0.1, 0.8, w).
  EXPECT_NEAR(run.at(10.5).actionUnits.get(12), 0.45f, kEps);  // w = 0.5 halfway down
  EXPECT_NEAR(run.at(11.0).actionUnits.get(12), 0.1f, kEps);
  EXPECT_TRUE(has(run.ids, "other:end"));
  EXPECT_NEAR(run.at(30.0).actionUnits.get(12), 0.1f, kEps);
}

TEST(FaceFacsShiftChannels, ShiftsOfOtherActionUnitsLeaveARunningBlockAlone) {
  // What the control panel relies on: a MERGE block of shifts ends only itself.
  ShiftRun run;
  run.perform(R"(<vg:emotion id="e" name="happiness" amount="1" start="0" end="20"/>)", "other",
              0.0);
  run.at(1.0);
  for (int i = 0; i < 5; ++i) {
    const double t = 1.0 + i;
    run.perform(R"(<vg:faceFacsShift id="s" au="4" amount=")" + std::to_string(0.2 * i) +
                    R"(" start="0" end="0.1"/>)",
                "pose" + std::to_string(i), t);
    run.at(t + 0.5);
    EXPECT_TRUE(has(run.ids, "pose" + std::to_string(i) + ":end"));
  }
  EXPECT_NEAR(run.r.channel_targets().actionUnits.get(4), 0.8f, kEps);
  EXPECT_NEAR(run.r.channel_targets().actionUnits.get(12), 1.0f, kEps);  // happiness, running
  EXPECT_FALSE(has(run.ids, "other:end"));
  run.at(20.0);
  EXPECT_TRUE(has(run.ids, "other:end"));
}

}  // namespace
}  // namespace vagus
