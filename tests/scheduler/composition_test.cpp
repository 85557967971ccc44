// Composition (MERGE, APPEND, REPLACE), feedback sequences, limits, next_event_time.
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>

#include "helpers.h"

namespace vagus {
namespace {

using bml::WarningType;
using test::block_progress;
using test::block_xml;
using test::count_warnings;
using test::kTol;
using test::progress_ids;

const char* kFace = R"(<faceLexeme id="f" lexeme="RAISE_BROWS"/>)";

TEST(Composition, MergeStartsAtOnce) {
  Realizer r;
  r.perform(block_xml(kFace, "b1"), 1, 0.0);
  r.step(0.5);
  r.perform(block_xml(kFace, "b2", "MERGE"), 1, 0.5);
  auto fb = r.take_feedback();
  ASSERT_NE(block_progress(fb, "b2:start"), nullptr);
  EXPECT_NEAR(block_progress(fb, "b2:start")->globalTime, 0.5, kTol);
  EXPECT_EQ(r.active_blocks(), 2u);
}

TEST(Composition, AppendStartsWhenEveryEarlierBlockHasEnded) {
  Realizer r;
  r.perform(block_xml(kFace, "b1"), 1, 0.0);
  r.perform(block_xml(R"(<faceLexeme id="f" lexeme="OPEN_LIPS" start="2"/>)", "b2"), 1, 0.0);
  r.perform(block_xml(kFace, "b3", "APPEND"), 1, 0.2);
  auto fb = r.take_feedback();
  EXPECT_EQ(block_progress(fb, "b3:start"), nullptr);
  for (double t = 0.0; t <= 5.0; t += 0.05) r.step(t);
  fb = r.take_feedback();
  ASSERT_NE(block_progress(fb, "b3:start"), nullptr);
  EXPECT_NEAR(block_progress(fb, "b3:start")->globalTime, 3.0, kTol);
  EXPECT_NEAR(block_progress(fb, "b3:end")->globalTime, 4.0, kTol);
}

TEST(Composition, AppendAfterEverythingEndedStartsNow) {
  Realizer r;
  r.perform(block_xml(kFace, "b1"), 1, 0.0);
  r.step(2.0);
  r.perform(block_xml(kFace, "b2", "APPEND"), 1, 2.0);
  auto fb = r.take_feedback();
  ASSERT_NE(block_progress(fb, "b2:start"), nullptr);
  EXPECT_NEAR(block_progress(fb, "b2:start")->globalTime, 2.0, kTol);
}

TEST(Composition, ReplaceInterruptsRunningAndPendingBlocks) {
  Realizer r;
  r.perform(block_xml(R"(<faceLexeme id="f" lexeme="RAISE_BROWS" end="3"/>)", "b1"), 1, 0.0);
  r.perform(block_xml(kFace, "b2", "APPEND"), 2, 0.0);
  r.step(1.0);
  r.take_feedback();
  r.perform(block_xml(kFace, "b3", "REPLACE"), 1, 1.5);
  auto fb = r.take_feedback();
  // b1 ends at the interruption time; b2 never ran: it starts and ends at once.
  ASSERT_NE(block_progress(fb, "b1:end"), nullptr);
  EXPECT_NEAR(block_progress(fb, "b1:end")->globalTime, 1.5, kTol);
  ASSERT_NE(block_progress(fb, "b2:start"), nullptr);
  ASSERT_NE(block_progress(fb, "b2:end"), nullptr);
  EXPECT_NEAR(block_progress(fb, "b2:end")->globalTime, 1.5, kTol);
  ASSERT_NE(block_progress(fb, "b3:start"), nullptr);
  EXPECT_NEAR(block_progress(fb, "b3:start")->globalTime, 1.5, kTol);
  // The interrupted block's remaining sync points never fire.
  for (double t = 1.5; t < 5.0; t += 0.1) r.step(t);
  for (const auto& id : progress_ids(r.take_feedback())) EXPECT_EQ(id.rfind("b1:", 0), std::string::npos) << id;
  // b2's feedback went to its own client.
  for (const auto& e : fb) {
    if (auto* b = std::get_if<BlockProgress>(&e.feedback); b && b->id.rfind("b2:", 0) == 0) {
      EXPECT_EQ(e.client, 2u);
    }
  }
}

TEST(Composition, EmptyBlockStartsAndEndsAtOnce) {
  Realizer r;
  r.step(1.0);
  r.perform(block_xml("", "e"), 1, 1.0);
  auto fb = r.take_feedback();
  auto ids = progress_ids(fb);
  ASSERT_EQ(ids.size(), 2u);
  EXPECT_EQ(ids[0], "e:start");
  EXPECT_EQ(ids[1], "e:end");
  EXPECT_EQ(r.active_blocks(), 0u);
}

TEST(Feedback, FullSequenceForOneBehaviour) {
  Realizer r;
  r.perform(block_xml(R"(<faceLexeme id="f" lexeme="RAISE_BROWS" start="0.5"/>)", "b1"), 1, 2.0);
  auto fb = r.take_feedback();
  ASSERT_GE(fb.size(), 2u);
  auto* p = std::get_if<PredictionFeedback>(&fb[0].feedback);
  ASSERT_NE(p, nullptr);
  EXPECT_NEAR(p->globalStart, 2.0, kTol);
  EXPECT_NEAR(p->globalEnd, 3.5, kTol);
  ASSERT_EQ(p->behaviours.size(), 1u);
  EXPECT_EQ(p->behaviours[0].type, "faceLexeme");
  ASSERT_EQ(p->behaviours[0].syncs.size(), 4u);
  EXPECT_NEAR(p->behaviours[0].syncs[1].globalTime, 2.6, kTol);
  for (double t = 2.0; t <= 4.0; t += 0.01) r.step(t);
  auto rest = r.take_feedback();
  fb.insert(fb.end(), rest.begin(), rest.end());
  EXPECT_EQ(progress_ids(fb), (std::vector<std::string>{"b1:start", "b1:f:start", "b1:f:attackPeak",
                                                        "b1:f:relax", "b1:f:end", "b1:end"}));
  for (const auto& e : fb) {
    if (auto* s = std::get_if<SyncPointProgress>(&e.feedback); s && s->id == "b1:f:attackPeak") {
      EXPECT_NEAR(s->time, 0.6, kTol);
      EXPECT_NEAR(s->globalTime, 2.6, kTol);
    }
  }
}

TEST(Feedback, CoarseStepStillReportsEverySyncInOrder) {
  Realizer r;
  r.perform(block_xml(R"(<head id="h" lexeme="NOD" repetition="2"/><faceLexeme id="f" lexeme="OPEN_LIPS" start="h:stroke"/>)", "b1"), 1, 0.0);
  r.step(10.0);
  auto ids = progress_ids(r.take_feedback());
  EXPECT_EQ(ids.front(), "b1:start");
  EXPECT_EQ(ids.back(), "b1:end");
  EXPECT_EQ(ids.size(), 2u + 8u + 4u);
  // h:stroke (0.4) precedes f:start (0.4, later in the document) precedes h:stroke:2 (0.8).
  auto pos = [&](const std::string& id) { return std::find(ids.begin(), ids.end(), id) - ids.begin(); };
  EXPECT_LT(pos("b1:h:stroke"), pos("b1:f:start"));
  EXPECT_LT(pos("b1:f:start"), pos("b1:h:stroke:2"));
}

TEST(Feedback, RequiredFailureGivesWarningThenStartAndEnd) {
  Realizer r;
  r.perform(block_xml(R"(<required><faceLexeme id="a" lexeme="RAISE_BROWS" start="ghost:end"/></required>)", "b1"), 1, 1.0);
  auto fb = r.take_feedback();
  ASSERT_EQ(fb.size(), 4u);  // behaviour warning, block warning, start, end
  EXPECT_TRUE(std::holds_alternative<bml::Warning>(fb[0].feedback));
  EXPECT_TRUE(std::holds_alternative<bml::Warning>(fb[1].feedback));
  EXPECT_EQ(progress_ids(fb), (std::vector<std::string>{"b1:start", "b1:end"}));
  EXPECT_EQ(r.active_blocks(), 0u);
}

TEST(Feedback, UnsupportedBehaviourStillGetsEverySyncPoint) {
  Realizer r;
  r.perform(block_xml(R"(<gesture id="g" lexeme="BEAT"/>)", "b1"), 1, 0.0);
  r.step(2.0);
  auto fb = r.take_feedback();
  EXPECT_EQ(count_warnings(fb, WarningType::BehaviourTypeNotSupported), 1);
  EXPECT_EQ(progress_ids(fb).size(), 2u + 7u);
}

TEST(Feedback, ParseFailureGivesNoProgress) {
  Realizer r;
  r.perform("<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\"><faceLexeme id=\"f\" lexeme=\"RAISE_BROWS\"/></bml>", 1, 0.0);
  auto fb = r.take_feedback();
  EXPECT_GE(count_warnings(fb, WarningType::ParsingFailure), 1);
  EXPECT_TRUE(progress_ids(fb).empty());
}

TEST(Limits, TooManyBehavioursRefusesTheBlock) {
  RealizerOptions o;
  o.maxBehavioursPerBlock = 3;
  Realizer r(o);
  std::string body;
  for (int i = 0; i < 4; ++i) body += "<faceLexeme id=\"f" + std::to_string(i) + "\" lexeme=\"OPEN_LIPS\"/>";
  r.perform(block_xml(body, "big"), 1, 0.0);
  auto fb = r.take_feedback();
  EXPECT_EQ(count_warnings(fb, WarningType::ParsingFailure), 1);
  EXPECT_TRUE(progress_ids(fb).empty());
  EXPECT_EQ(r.active_blocks(), 0u);
}

TEST(Limits, TooManyActiveBlocksRefusesTheBlock) {
  RealizerOptions o;
  o.maxActiveBlocks = 2;
  Realizer r(o);
  r.perform(block_xml(kFace, "a"), 1, 0.0);
  r.perform(block_xml(kFace, "b"), 1, 0.0);
  r.perform(block_xml(kFace, "c"), 1, 0.0);
  auto fb = r.take_feedback();
  EXPECT_EQ(count_warnings(fb, WarningType::CannotCreateBehaviour), 1);
  EXPECT_EQ(block_progress(fb, "c:start"), nullptr);
  EXPECT_EQ(r.active_blocks(), 2u);
  // REPLACE is always possible: it makes room.
  r.perform(block_xml(kFace, "d", "REPLACE"), 1, 0.0);
  EXPECT_EQ(r.active_blocks(), 1u);
}

TEST(Limits, DuplicateActiveBlockIdIsRefused) {
  Realizer r;
  r.perform(block_xml(kFace, "a"), 1, 0.0);
  r.perform(block_xml(kFace, "a"), 1, 0.1);
  auto fb = r.take_feedback();
  EXPECT_EQ(count_warnings(fb, WarningType::CannotCreateBehaviour), 1);
  int starts = 0;
  for (const auto& id : progress_ids(fb)) starts += id == "a:start";
  EXPECT_EQ(starts, 1);
}

TEST(Realizer, NextEventTime) {
  Realizer r;
  EXPECT_TRUE(std::isinf(r.next_event_time()));
  r.perform(block_xml(R"(<faceLexeme id="f" lexeme="RAISE_BROWS" start="1"/>)", "b1"), 1, 0.0);
  EXPECT_NEAR(r.next_event_time(), 1.0, kTol);
  r.step(1.0);
  EXPECT_NEAR(r.next_event_time(), 1.1, kTol);
  r.step(r.next_event_time());
  EXPECT_NEAR(r.next_event_time(), 1.9, kTol);
  r.step(5.0);
  EXPECT_TRUE(std::isinf(r.next_event_time()));
}

TEST(Realizer, CrossBlockReferenceToARunningBlock) {
  RealizerOptions o;
  o.synthesizeSpeech = false;  // the text estimate: one two three = 0.75 s
  Realizer r(o);
  r.perform(block_xml(R"(<speech id="s"><text>one two three</text></speech>)", "b1"), 1, 0.0);
  r.perform(block_xml(R"(<faceLexeme id="f" lexeme="RAISE_BROWS" start="b1:s:end"/>)", "b2"), 1, 0.2);
  auto fb = r.take_feedback();
  const PredictionFeedback* p2 = nullptr;
  for (const auto& e : fb)
    if (auto* p = std::get_if<PredictionFeedback>(&e.feedback); p && p->blockId == "b2") p2 = p;
  ASSERT_NE(p2, nullptr);
  ASSERT_EQ(p2->behaviours.size(), 1u);
  EXPECT_NEAR(p2->behaviours[0].syncs[0].globalTime, 0.75, kTol);
  EXPECT_NEAR(p2->globalStart, 0.2, kTol);
}

TEST(Realizer, EndAllEndsEverything) {
  Realizer r;
  r.perform(block_xml(kFace, "a"), 1, 0.0);
  r.perform(block_xml(kFace, "b", "APPEND"), 1, 0.0);
  r.step(0.5);
  r.end_all(0.6);
  auto fb = r.take_feedback();
  EXPECT_NEAR(block_progress(fb, "a:end")->globalTime, 0.6, kTol);
  EXPECT_NE(block_progress(fb, "b:start"), nullptr);
  EXPECT_NE(block_progress(fb, "b:end"), nullptr);
  EXPECT_EQ(r.active_blocks(), 0u);
}

TEST(Realizer, EndBlocksOfEndsOneClientsLatestBlocks) {
  Realizer r;
  const std::string wait = R"(<wait id="w" end="100"/>)";
  r.perform(block_xml(wait, "a1", "MERGE"), 1, 0.0);
  r.perform(block_xml(wait, "b1", "MERGE"), 2, 0.0);
  r.perform(block_xml(wait, "a2", "MERGE"), 1, 0.0);
  r.perform(block_xml(wait, "a3", "MERGE"), 1, 0.0);
  r.step(0.5);
  r.take_feedback();
  EXPECT_EQ(r.end_blocks_of(1, 0.6, 1), 2u);  // a1, the earliest, is kept
  auto fb = r.take_feedback();
  EXPECT_EQ(block_progress(fb, "a1:end"), nullptr);
  EXPECT_EQ(block_progress(fb, "b1:end"), nullptr);
  ASSERT_NE(block_progress(fb, "a2:end"), nullptr);
  EXPECT_NEAR(block_progress(fb, "a3:end")->globalTime, 0.6, kTol);
  EXPECT_EQ(r.active_blocks(), 2u);
  EXPECT_EQ(r.end_blocks_of(3, 0.7, 0), 0u);  // a client with no blocks: nothing
  EXPECT_EQ(r.end_blocks_of(1, 0.7, 0), 1u);
  EXPECT_EQ(r.active_blocks(), 1u);
}

// Random workloads: every accepted block gets exactly one start, then its sync points, then
// exactly one end; no feedback element is ever sent twice.
TEST(Feedback, NothingTwiceOverRandomWorkloads) {
  const char* behaviours[] = {
      R"(<faceLexeme id="x%d" lexeme="RAISE_BROWS"/>)",
      R"(<head id="x%d" lexeme="NOD" repetition="3"/>)",
      R"(<ext:faceFacs id="x%d" au="12" amount="0.7" start="0.3"/>)",
      R"(<speech id="x%d"><text>some <sync id="m"/> words here</text></speech>)",
      R"(<gaze id="x%d" target="camera"/>)",
      R"(<faceShift id="x%d" lexeme="RAISE_MOUTH_CORNERS"/>)",
      R"(<vg:ans id="x%d" sympathetic="70"/>)",
      R"(<faceLexeme id="x%d" lexeme="OPEN_LIPS" start="x0:end"/>)",
      R"(<faceLexeme id="x%d" lexeme="OPEN_LIPS" start="2" end="1"/>)",
      R"(<gesture id="x%d" lexeme="BEAT"/>)",
      R"(<vg:appraisal id="x%d" novelty="0.8" pleasantness="-0.5" power="0.4"/>)",
      R"(<vg:animation id="x%d" name="nod_smile" speed="1.5" repeat="2"/>)",
      R"(<vg:animation id="x%d" name="no_such_clip"/>)",
      R"(<vg:emotion id="x%d" name="sadness" start="x0:start"/>)",
      R"(<gaze id="x%d" target="camera" vg:blinkRate="30" influence="HEAD"/>)",
  };
  constexpr unsigned kKinds = sizeof behaviours / sizeof behaviours[0];
  const char* compositions[] = {"MERGE", "APPEND", "REPLACE"};
  for (unsigned seed = 1; seed <= 20; ++seed) {
    std::mt19937 rng(seed);
    Realizer r;
    std::vector<FeedbackEvent> all;
    double t = 0.0;
    std::set<std::string> accepted;
    for (int blk = 0; blk < 30; ++blk) {
      std::string body;
      const int n = static_cast<int>(rng() % 5);
      for (int i = 0; i < n; ++i) {
        char buf[256];
        std::snprintf(buf, sizeof buf, behaviours[rng() % kKinds], i);
        body += buf;
      }
      const std::string id = "s" + std::to_string(seed) + "b" + std::to_string(blk);
      r.perform(block_xml(body, id, compositions[rng() % 3]), blk % 3, t);
      accepted.insert(id);
      const int steps = static_cast<int>(rng() % 6);
      for (int s = 0; s < steps; ++s) {
        t += (rng() % 400) / 1000.0;
        r.step(t);
      }
      auto fb = r.take_feedback();
      all.insert(all.end(), fb.begin(), fb.end());
    }
    r.end_all(t + 0.1);
    auto fb = r.take_feedback();
    all.insert(all.end(), fb.begin(), fb.end());

    std::set<std::string> seen;
    std::map<std::string, int> state;  // 1 started, 2 ended
    for (const auto& e : all) {
      std::string key;
      if (auto* b = std::get_if<BlockProgress>(&e.feedback)) {
        key = "bp " + b->id;
        const std::string blockId = b->id.substr(0, b->id.rfind(':'));
        const bool isStart = b->id.ends_with(":start");
        EXPECT_EQ(state[blockId], isStart ? 0 : 1) << b->id;
        state[blockId] = isStart ? 1 : 2;
      } else if (auto* s = std::get_if<SyncPointProgress>(&e.feedback)) {
        key = "sp " + s->id;
        const std::string blockId = s->id.substr(0, s->id.find(':'));
        EXPECT_EQ(state[blockId], 1) << s->id << " outside its block";
      } else if (auto* p = std::get_if<PredictionFeedback>(&e.feedback)) {
        key = "pf " + p->blockId;
      } else {
        continue;  // warnings may legitimately repeat in text
      }
      EXPECT_TRUE(seen.insert(key).second) << "twice: " << key << " (seed " << seed << ")";
    }
    for (const auto& id : accepted) EXPECT_EQ(state[id], 2) << id << " (seed " << seed << ")";
  }
}

}  // namespace
}  // namespace vagus

namespace vagus {
namespace {

TEST(Realizer, BadClockValuesAreTheCurrentTime) {
  Realizer r;
  r.perform(test::block_xml(R"(<faceLexeme id="f" lexeme="RAISE_BROWS" start="1"/>)", "b1"), 1, 0.0);
  r.step(0.5);
  r.step(std::nan(""));
  r.step(0.2);  // earlier: ignored
  EXPECT_NEAR(r.now(), 0.5, test::kTol);
  auto ids = test::progress_ids(r.take_feedback());
  EXPECT_EQ(ids, (std::vector<std::string>{"b1:start"}));
  r.step(std::numeric_limits<double>::infinity());
  EXPECT_NEAR(r.now(), 0.5, test::kTol);
  EXPECT_EQ(r.active_blocks(), 1u);
}

TEST(Realizer, EndBlockEndsThatBlockOfThatClientOnly) {
  Realizer r;
  const std::string wait = R"(<wait id="w" end="100"/>)";
  r.perform(block_xml(wait, "a1", "MERGE"), 1, 0.0);
  r.perform(block_xml(wait, "a2", "MERGE"), 1, 0.0);
  r.perform(block_xml(wait, "b1", "MERGE"), 2, 0.0);
  r.step(0.5);
  r.take_feedback();
  EXPECT_TRUE(r.end_block(1, "a2", 0.6));
  auto fb = r.take_feedback();
  ASSERT_NE(block_progress(fb, "a2:end"), nullptr);
  EXPECT_NEAR(block_progress(fb, "a2:end")->globalTime, 0.6, kTol);
  EXPECT_EQ(block_progress(fb, "a1:end"), nullptr);
  EXPECT_EQ(r.active_blocks(), 2u);
  EXPECT_FALSE(r.end_block(1, "a2", 0.7));  // ended already
  EXPECT_FALSE(r.end_block(2, "a1", 0.7));  // not that client's
  EXPECT_TRUE(r.end_block(2, "b1", 0.7));
  EXPECT_EQ(r.active_blocks(), 1u);
}

}  // namespace
}  // namespace vagus
