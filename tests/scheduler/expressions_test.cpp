// The expression layer on the timeline: vg:appraisal expanded into timed faceFacs/vg:ans,
// vg:animation playing key-frame clips, and the oculomotor settings of gaze behaviours.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <variant>

#include "helpers.h"
#include "temp_dir.h"

namespace vagus {
namespace {

using bml::WarningType;
using test::at;
using test::block_xml;
using test::find;
using test::has_warning;
using test::kTol;
using test::schedule;

constexpr float kEps = 1e-4f;

std::vector<FeedbackEvent> perform(Realizer& r, std::string_view body, double now = 0.0) {
  r.perform(block_xml(body, "b1"), 1, now);
  return r.take_feedback();
}

const bml::Warning* warning_of(const std::vector<FeedbackEvent>& events, WarningType type,
                               std::string_view id) {
  for (const auto& e : events)
    if (const auto* w = std::get_if<bml::Warning>(&e.feedback))
      if (w->type == type && w->id == id) return w;
  return nullptr;
}

// ---- vg:appraisal ---------------------------------------------------------------------------

TEST(Appraisal, ExpandsIntoTimedChecksInOrder) {
  auto r = schedule(R"(<vg:appraisal id="a" novelty="1" pleasantness="-1" start="0.5"/>)");
  EXPECT_FALSE(has_warning(r, WarningType::CustomBehaviourNotSupported, "bml1:a"));
  const auto table = AppraisalTable::builtin();
  ASSERT_TRUE(table.table.has_value());
  const double attack = table.table->attack;
  // Novelty (onset 0.1 s): AU1, AU2, AU5, AU26 and its tones, before pleasantness (0.3 s).
  std::vector<std::string> ids;
  for (const auto& b : r.block.behaviours) ids.push_back(b.id());
  ASSERT_GE(ids.size(), 3u);
  EXPECT_EQ(ids[0], "a");
  EXPECT_EQ(ids[1], "a_novelty_au1");
  EXPECT_NEAR(at(r, "a_novelty_au1", "start"), 0.6, kTol);
  EXPECT_NEAR(at(r, "a_novelty_au1", "attackPeak"), 0.6 + attack, kTol);
  EXPECT_NEAR(at(r, "a_novelty_ans", "start"), 0.6, kTol);
  EXPECT_NEAR(at(r, "a_pleasantness_au4", "start"), 0.8, kTol);
  EXPECT_NEAR(at(r, "a_pleasantness_au4", "relax"), at(r, "a", "relax"), kTol);
  EXPECT_NEAR(at(r, "a_pleasantness_au4", "end"), at(r, "a", "end"), kTol);
  // Check order in the document: every novelty behaviour before every pleasantness one.
  std::size_t lastNovelty = 0, firstPleasantness = ids.size();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i].rfind("a_novelty", 0) == 0) lastNovelty = i;
    if (ids[i].rfind("a_pleasantness", 0) == 0) firstPleasantness = std::min(firstPleasantness, i);
  }
  EXPECT_LT(lastNovelty, firstPleasantness);
  for (const auto& b : r.block.behaviours)
    if (b.id() != "a") {
      EXPECT_EQ(b.expandedFrom, "a") << b.id();
    }
}

TEST(Appraisal, RelaxWaitsForTheLastCheckUnlessTheAuthorSaysOtherwise) {
  const auto table = AppraisalTable::builtin();
  ASSERT_TRUE(table.table.has_value());
  bml::ParseResult p = bml::parse_block(block_xml(R"(<vg:appraisal id="a" novelty="1" power="-1"/>)"));
  ASSERT_TRUE(p.block);
  const AppraisalExpansion e = expand_appraisal(p.block->behaviours[0], *table.table);
  auto r = schedule_block(*p.block, {});
  EXPECT_GE(at(r, "a", "relax"), e.minimumDuration - kTol);
  EXPECT_NEAR(at(r, "a", "relax"), e.minimumDuration + kAppraisalHoldSeconds, kTol);
  // An author's end too short for the late checks: those checks cannot be placed (their
  // start would follow their relax) and are answered; the early ones and the anchor remain.
  auto tight = schedule(R"(<vg:appraisal id="a" novelty="1" power="-1" start="0" end="0.5"/>)");
  ASSERT_NE(find(tight, "a"), nullptr);
  EXPECT_NE(find(tight, "a_novelty_au1"), nullptr);
  EXPECT_EQ(find(tight, "a_copingPotential_au1"), nullptr);
  EXPECT_TRUE(has_warning(tight, WarningType::ImpossibleToSchedule, "bml1:a_copingPotential"));
}

TEST(Appraisal, ExpandedSyncPointsCanBeReferenced) {
  auto r = schedule(R"(<vg:appraisal id="a" novelty="1"/>
                       <faceLexeme id="f" lexeme="OPEN_LIPS" start="a_novelty_au1:attackPeak"/>)");
  EXPECT_NEAR(at(r, "f", "start"), at(r, "a_novelty_au1", "attackPeak"), kTol);
}

TEST(Appraisal, AnsNoneAndAmount) {
  auto none = schedule(R"(<vg:appraisal id="a" novelty="1" ans="none"/>)");
  EXPECT_EQ(find(none, "a_novelty_ans"), nullptr);
  EXPECT_NE(find(none, "a_novelty_au1"), nullptr);

  Realizer full, half;
  perform(full, R"(<vg:appraisal id="a" novelty="1"/>)");
  perform(half, R"(<vg:appraisal id="a" novelty="1" amount="0.5"/>)");
  full.step(0.6);
  half.step(0.6);
  EXPECT_GT(full.channel_targets().actionUnits.get(1), 0.1f);
  EXPECT_NEAR(half.channel_targets().actionUnits.get(1),
              0.5f * full.channel_targets().actionUnits.get(1), kEps);
  EXPECT_NEAR(half.channel_targets().sympathetic, 0.5f * full.channel_targets().sympathetic, 1e-3f);
}

TEST(Appraisal, FeedbackForEveryExpandedBehaviourAndAusAtTheOnsetsInOrder) {
  Realizer r;
  auto first = perform(r, R"(<vg:appraisal id="a" novelty="1" pleasantness="-1"/>)");
  const PredictionFeedback* prediction = nullptr;
  for (const auto& e : first)
    if (const auto* pf = std::get_if<PredictionFeedback>(&e.feedback)) prediction = pf;
  ASSERT_NE(prediction, nullptr);
  bool predicted = false;
  for (const auto& b : prediction->behaviours) predicted = predicted || b.id == "a_pleasantness_au4";
  EXPECT_TRUE(predicted);

  // Before novelty's onset nothing; between the onsets novelty only; then pleasantness.
  r.step(0.05);
  EXPECT_EQ(r.channel_targets().actionUnits.get(1), 0.0f);
  r.step(0.25);
  EXPECT_GT(r.channel_targets().actionUnits.get(1), 0.0f);  // novelty: brows up
  EXPECT_EQ(r.channel_targets().actionUnits.get(4), 0.0f);  // unpleasant: not yet
  EXPECT_GT(r.channel_targets().sympathetic, 0.0f);
  r.step(0.45);
  EXPECT_GT(r.channel_targets().actionUnits.get(4), 0.0f);
  r.step(10.0);
  EXPECT_EQ(r.channel_targets().actionUnits.get(4), 0.0f);

  std::vector<std::pair<std::string, double>> syncs;
  std::vector<FeedbackEvent> all = first;  // the block and the appraisal start at once
  for (auto& e : r.take_feedback()) all.push_back(std::move(e));
  for (const auto& e : all)
    if (const auto* s = std::get_if<SyncPointProgress>(&e.feedback)) syncs.emplace_back(s->id, s->time);
  auto time_of = [&](const std::string& id) {
    for (const auto& [n, t] : syncs)
      if (n == id) return t;
    ADD_FAILURE() << "no feedback for " << id;
    return -1.0;
  };
  EXPECT_NEAR(time_of("b1:a:start"), 0.0, kTol);
  EXPECT_NEAR(time_of("b1:a_novelty_au1:start"), 0.1, kTol);
  EXPECT_NEAR(time_of("b1:a_novelty_ans:attackPeak"), 0.3, kTol);
  EXPECT_NEAR(time_of("b1:a_pleasantness_au4:start"), 0.3, kTol);
  EXPECT_NEAR(time_of("b1:a_pleasantness_au4:end"), time_of("b1:a:end"), kTol);
  for (std::size_t i = 1; i < syncs.size(); ++i) EXPECT_LE(syncs[i - 1].second, syncs[i].second + kTol);
}

// ---- vg:animation ---------------------------------------------------------------------------

// A clip written for the tests: linear ramps whose values are easy to predict.
struct ClipDir {
  std::filesystem::path dir = vagus::test::unique_temp_dir("vagus-scheduler-clips");
  ClipDir() {
    std::filesystem::create_directories(dir);
    std::ofstream f(dir / "ramp.json");
    f << R"({"format": "vagus-clip", "version": 1, "name": "ramp",
      "tracks": [
        {"type": "au", "au": 12, "side": "LEFT", "keys": [{"time": 0, "value": 0}, {"time": 1, "value": 1}]},
        {"type": "tone", "tone": "sympathetic", "keys": [{"time": 0, "value": 0}, {"time": 1, "value": 80}]},
        {"type": "effector", "effector": "pupil", "keys": [{"time": 0, "value": 0.9}]},
        {"type": "head", "axis": "yaw", "keys": [{"time": 0, "value": 0}, {"time": 1, "value": 20}]}
      ],
      "gaze": [{"time": 0, "target": "camera"}]})";
  }
  ~ClipDir() { std::filesystem::remove_all(dir); }
  RealizerOptions options() const {
    RealizerOptions o;
    o.clipDirectories = {dir.string()};
    return o;
  }
};

TEST(Animation, ClipLengthSpeedAndRepeatSetTheDefaultEnd) {
  const ClipLibrary clips = ClipLibrary::with_builtin();
  const Clip* clip = clips.find("nod_smile");
  ASSERT_NE(clip, nullptr);
  auto r = schedule(R"(<vg:animation id="a" name="nod_smile" start="1"/>
                       <vg:animation id="b" name="nod_smile" speed="2" repeat="3" start="1"/>)");
  EXPECT_NEAR(at(r, "a", "end"), 1.0 + clip->duration(), kTol);
  EXPECT_NEAR(at(r, "b", "end"), 1.0 + clip->duration() / 2.0 * 3.0, kTol);
  // Unenveloped by default: attackPeak at start, relax at end.
  EXPECT_NEAR(at(r, "a", "attackPeak"), 1.0, kTol);
  EXPECT_NEAR(at(r, "a", "relax"), at(r, "a", "end"), kTol);
  ASSERT_TRUE(find(r, "b")->animation.has_value());
  EXPECT_EQ(find(r, "b")->repeat, 3);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(Animation, MissingClipIsCannotCreateWithTheReason) {
  auto r = schedule(R"(<vg:animation id="a" name="no_such_clip"/>)");
  ASSERT_NE(find(r, "a"), nullptr);
  EXPECT_FALSE(find(r, "a")->supported);
  EXPECT_NEAR(at(r, "a", "end"), 1.0, kTol);  // timed like a 1 s face behaviour
  bool reason = false;
  for (const auto& w : r.warnings)
    reason = reason || (w.type == WarningType::CannotCreateBehaviour && w.id == "bml1:a" &&
                        w.description.find("nod_smile") != std::string::npos);
  EXPECT_TRUE(reason);
}

TEST(Animation, BadClipFileGivesItsError) {
  const auto dir = vagus::test::unique_temp_dir("vagus-scheduler-badclip");
  std::filesystem::create_directories(dir);
  { std::ofstream(dir / "broken.json") << R"({"format": "vagus-clip", "version": 1, "tracks": [)"; }
  RealizerOptions o;
  o.clipDirectories = {dir.string()};
  Realizer r(o);
  const auto events = perform(r, R"(<vg:animation id="a" name="broken"/>)");
  const bml::Warning* w = warning_of(events, WarningType::CannotCreateBehaviour, "b1:a");
  ASSERT_NE(w, nullptr);
  EXPECT_NE(w->description.find("broken"), std::string::npos) << w->description;
  std::filesystem::remove_all(dir);
}

TEST(Animation, SamplingFillsTheChannels) {
  ClipDir clips;
  Realizer r(clips.options());
  const auto events = perform(r, R"(<vg:animation id="a" name="ramp" amount="0.5" start="1"/>)");
  EXPECT_EQ(warning_of(events, WarningType::CannotCreateBehaviour, "b1:a"), nullptr);
  r.step(1.5);
  const ChannelTargets& t = r.channel_targets();
  EXPECT_NEAR(t.actionUnits.left[12], 0.25f, kEps);  // 0.5 along the ramp, amount 0.5
  EXPECT_NEAR(t.actionUnits.right[12], 0.0f, kEps);
  EXPECT_NEAR(t.sympathetic, 20.0f, 1e-3f);
  // Effectors scale about their neutral value (pupil 0.5).
  EXPECT_NEAR(t.effectorOverride[static_cast<int>(Effector::Pupil)], 0.5f + 0.5f * 0.4f, kEps);
  EXPECT_NEAR(t.headDirection.yaw, 0.5f * 0.5f * 20.0f * 3.14159265f / 180.0f, 1e-4f);
  ASSERT_TRUE(t.gaze.has_value());
  EXPECT_EQ(t.gaze->targetName, "camera");
  // After the clip: nothing left.
  r.step(3.0);
  EXPECT_EQ(r.channel_targets().actionUnits.left[12], 0.0f);
  EXPECT_TRUE(std::isnan(r.channel_targets().effectorOverride[static_cast<int>(Effector::Pupil)]));
  EXPECT_NEAR(r.channel_targets().headDirection.yaw, 0.0f, 1e-6f);
}

TEST(Animation, SpeedRepeatAndHoldAfterTheLastPlay) {
  ClipDir clips;
  Realizer r(clips.options());
  perform(r, R"(<vg:animation id="a" name="ramp" speed="2" repeat="2"/>
                <vg:animation id="b" name="ramp" start="0" end="3"/>)");
  r.step(0.75);  // a: second play, clip time 0.5; b: clip time 0.75
  EXPECT_NEAR(r.channel_targets().actionUnits.left[12], 0.75f, kEps);  // the larger request
  r.step(2.5);   // b holds its last key until its end
  EXPECT_NEAR(r.channel_targets().actionUnits.left[12], 1.0f, kEps);

  Realizer fast(clips.options());
  perform(fast, R"(<vg:animation id="a" name="ramp" speed="2" repeat="2"/>)");
  fast.step(0.75);
  EXPECT_NEAR(fast.channel_targets().actionUnits.left[12], 0.5f, kEps);
  fast.step(0.2);  // the clock never runs backwards: still 0.75
  fast.step(0.95);
  EXPECT_NEAR(fast.channel_targets().actionUnits.left[12], 0.9f, kEps);
}

TEST(Animation, CombinesWithOtherBehavioursByTheChannelRule) {
  ClipDir clips;
  Realizer r(clips.options());
  perform(r, R"(<ext:faceFacs id="f" au="12" side="LEFT" amount="0.6" start="0" end="4"/>
                <vg:animation id="a" name="ramp" start="1"/>)");
  r.step(1.2);  // clip 0.2 < faceFacs 0.6
  EXPECT_NEAR(r.channel_targets().actionUnits.left[12], 0.6f, kEps);
  r.step(1.9);  // clip 0.9 > 0.6
  EXPECT_NEAR(r.channel_targets().actionUnits.left[12], 0.9f, kEps);
}

// ---- oculomotor settings --------------------------------------------------------------------

TEST(Oculomotor, GazeSettingsHoldWhileItRunsShiftSettingsPersist) {
  Realizer r;
  perform(r, R"(<gaze id="g" target="camera" start="0" end="2" vg:blinkRate="30" vg:eyeSpeed="2"/>
                <gazeShift id="s" target="camera" start="3" vg:fixation="0.6" vg:blinkRate="10"/>)");
  r.step(0.5);
  EXPECT_NEAR(r.channel_targets().blinkRatePerMinute, 30.0f, kEps);
  EXPECT_NEAR(r.channel_targets().eyeSpeed, 2.0f, kEps);
  EXPECT_TRUE(std::isnan(r.channel_targets().fixationPercentage));
  r.step(2.5);
  EXPECT_TRUE(std::isnan(r.channel_targets().blinkRatePerMinute));
  EXPECT_TRUE(std::isnan(r.channel_targets().eyeSpeed));
  r.step(3.5);
  EXPECT_NEAR(r.channel_targets().fixationPercentage, 0.6f, kEps);
  EXPECT_NEAR(r.channel_targets().blinkRatePerMinute, 10.0f, kEps);
  r.step(60.0);
  EXPECT_NEAR(r.channel_targets().fixationPercentage, 0.6f, kEps);
  EXPECT_NEAR(r.state().time, 60.0, 1e-9);
}

TEST(Oculomotor, LatestGazeWinsAndOverridesTheShift) {
  Realizer r;
  perform(r, R"(<gazeShift id="s" target="camera" start="0" vg:blinkRate="10"/>
                <gaze id="a" target="camera" start="1" end="5" vg:blinkRate="20"/>
                <gaze id="b" target="camera" start="2" end="3" vg:blinkRate="40"/>)");
  r.step(1.5);
  EXPECT_NEAR(r.channel_targets().blinkRatePerMinute, 20.0f, kEps);
  r.step(2.5);
  EXPECT_NEAR(r.channel_targets().blinkRatePerMinute, 40.0f, kEps);
  r.step(4.0);
  EXPECT_NEAR(r.channel_targets().blinkRatePerMinute, 20.0f, kEps);
  r.step(6.0);
  EXPECT_NEAR(r.channel_targets().blinkRatePerMinute, 10.0f, kEps);
}

}  // namespace
}  // namespace vagus
