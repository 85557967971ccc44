// Speech wired into the scheduler and the realizer: the synthesiser's timing places <speech>
// and its <sync> points, its phonemes move the mouth through Realizer::state().
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <future>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "vagus/bml/ast.h"
#include "vagus/realizer.h"
#include "vagus/scheduler.h"
#include "vagus/speech.h"

namespace vagus {
namespace {

constexpr double kExact = 1e-9;  // sync times are the synthesiser's, not approximations

std::string block_xml(const std::string& body, const std::string& id = "bml1",
                      const std::string& composition = "MERGE",
                      const std::string& extra = "") {
  return "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" "
         "xmlns:vg=\"urn:vagus:bml:1.0\" "
         "xmlns:ext=\"http://www.bml-initiative.org/bml/coreextensions-1.0\" id=\"" + id + "\" composition=\"" + composition +
         "\"" + extra + ">" + body + "</bml>";
}

bml::Block parse(const std::string& xml) {
  bml::ParseResult p = bml::parse_block(xml);
  EXPECT_TRUE(p.block.has_value()) << xml;
  for (const auto& w : p.warnings) ADD_FAILURE() << "parse warning: " << w.description;
  return p.block ? *p.block : bml::Block{};
}

const TimedBehaviour* find(const ScheduleResult& r, const std::string& id) {
  for (const auto& b : r.block.behaviours)
    if (b.id() == id) return &b;
  return nullptr;
}

// The utterance the synthesiser gives for a parsed behaviour: equal requests get the identical
// utterance (docs/SPEECH.md, Determinism), so this is what the scheduler saw.
speech::SpeechUtterance synthesize(const bml::Behaviour& b) {
  static const speech::SpeechSynthesizer synth;
  return synth.synthesize(speech_request(b));
}

const bml::Behaviour& behaviour(const bml::Block& block, const std::string& id) {
  for (const auto& b : block.behaviours)
    if (b.id == id) return b;
  static const bml::Behaviour none;
  ADD_FAILURE() << "no behaviour " << id;
  return none;
}

const speech::SyncMark* mark(const speech::SpeechUtterance& u, const std::string& id) {
  for (const auto& m : u.marks)
    if (m.id == id) return &m;
  return nullptr;
}

template <class T>
std::vector<T> of_type(const std::vector<FeedbackEvent>& fb) {
  std::vector<T> out;
  for (const auto& e : fb)
    if (auto* p = std::get_if<T>(&e.feedback)) out.push_back(*p);
  return out;
}

std::optional<SyncPointProgress> sync_progress(const std::vector<FeedbackEvent>& fb,
                                               const std::string& id) {
  for (const auto& s : of_type<SyncPointProgress>(fb))
    if (s.id == id) return s;
  return std::nullopt;
}

std::optional<BlockProgress> block_progress(const std::vector<FeedbackEvent>& fb,
                                            const std::string& id) {
  for (const auto& s : of_type<BlockProgress>(fb))
    if (s.id == id) return s;
  return std::nullopt;
}

// Centres of the phonemes of one viseme class, at least `margin` seconds from the first and
// last speech sound (inside full activity).
std::vector<double> centres(const speech::SpeechUtterance& u,
                            std::initializer_list<speech::Viseme> classes, double margin = 0.1) {
  double first = 1e9, last = -1e9;
  for (const auto& p : u.phonemes) {
    if (p.viseme == speech::Viseme::sil) continue;
    first = std::min(first, p.start);
    last = std::max(last, p.end);
  }
  std::vector<double> out;
  for (const auto& p : u.phonemes) {
    if (std::find(classes.begin(), classes.end(), p.viseme) == classes.end()) continue;
    const double c = 0.5 * (p.start + p.end);
    if (c > first + margin && c < last - margin && p.end - p.start > 0.04) out.push_back(c);
  }
  return out;
}

constexpr const char* kMarkedSpeech =
    R"(<speech id="s"><text>Hello <sync id="m1"/> brave new <sync id="m2"/> world</text></speech>)";

TEST(SpeechWiring, ScheduleUsesTheSynthesiserMarkTimes) {
  speech::SpeechSynthesizer synth;
  ASSERT_TRUE(synth.available()) << "espeak-ng data files are missing";
  const bml::Block block = parse(block_xml(kMarkedSpeech));
  ScheduleContext ctx;
  ctx.blockStart = 2.0;
  const SpeechUtterances speech = synthesize_speech(block, synth);
  ctx.speech = &speech;
  const ScheduleResult r = schedule_block(block, ctx);
  EXPECT_TRUE(r.warnings.empty());
  const TimedBehaviour* s = find(r, "s");
  ASSERT_NE(s, nullptr);
  ASSERT_NE(s->utterance, nullptr);
  const speech::SpeechUtterance u = synthesize(behaviour(block, "s"));
  ASSERT_EQ(u.marks.size(), 2u);
  EXPECT_GT(u.marks[0].time, 0.1);
  EXPECT_GT(u.marks[1].time, u.marks[0].time + 0.1);
  EXPECT_NEAR(s->start(), 2.0, kExact);
  EXPECT_NEAR(*s->sync("m1"), 2.0 + u.marks[0].time, kExact);
  EXPECT_NEAR(*s->sync("m2"), 2.0 + u.marks[1].time, kExact);
  EXPECT_NEAR(s->end(), 2.0 + u.duration, kExact);
  EXPECT_NEAR(r.block.end, 2.0 + u.duration, kExact);
  // The scheduled utterance is the one the synthesiser answers (cached, identical).
  EXPECT_EQ(s->utterance->samples, u.samples);
}

TEST(SpeechWiring, FeedbackCarriesTheMarkTimes) {
  Realizer r;
  const bml::Block block = parse(block_xml(kMarkedSpeech));
  const speech::SpeechUtterance u = synthesize(behaviour(block, "s"));
  r.step(1.0);
  r.perform(block_xml(kMarkedSpeech), 3, 1.0);
  auto fb = r.take_feedback();
  const auto predictions = of_type<PredictionFeedback>(fb);
  ASSERT_EQ(predictions.size(), 1u);
  EXPECT_NEAR(predictions[0].globalEnd, 1.0 + u.duration, kExact);
  ASSERT_EQ(predictions[0].behaviours.size(), 1u);
  int predicted = 0;
  for (const auto& ps : predictions[0].behaviours[0].syncs) {
    if (const speech::SyncMark* m = mark(u, ps.sync)) {
      EXPECT_NEAR(ps.globalTime, 1.0 + m->time, kExact) << ps.sync;
      ++predicted;
    }
  }
  EXPECT_EQ(predicted, 2);
  for (double t = 1.0; t < 1.0 + u.duration + 0.5; t += 1.0 / 60.0) r.step(t);
  fb = r.take_feedback();
  for (const char* id : {"m1", "m2"}) {
    auto p = sync_progress(fb, std::string("bml1:s:") + id);
    ASSERT_TRUE(p) << id;
    EXPECT_NEAR(p->time, mark(u, id)->time, kExact);
    EXPECT_NEAR(p->globalTime, 1.0 + mark(u, id)->time, kExact);
  }
  // Speech end feedback comes at the audio end.
  auto end = sync_progress(fb, "bml1:s:end");
  ASSERT_TRUE(end);
  EXPECT_NEAR(end->globalTime, 1.0 + u.duration, kExact);
  auto blockEnd = block_progress(fb, "bml1:end");
  ASSERT_TRUE(blockEnd);
  EXPECT_NEAR(blockEnd->globalTime, 1.0 + u.duration, kExact);
}

TEST(SpeechWiring, AlignedBehaviourMovesWithTheSpeech) {
  speech::SpeechSynthesizer synth;
  const char* body =
      R"(<speech id="s" vg:rate="%d"><text>Hello <sync id="m1"/> brave new <sync id="m2"/> world</text></speech>
         <faceLexeme id="f" lexeme="RAISE_BROWS" start="s:m1" end="s:m2+0.2"/>)";
  std::vector<double> starts;
  for (int rate : {120, 175, 300}) {
    char buf[512];
    std::snprintf(buf, sizeof buf, body, rate);
    const bml::Block block = parse(block_xml(buf));
    ScheduleContext ctx;
    const SpeechUtterances speech = synthesize_speech(block, synth);
    ctx.speech = &speech;
    const ScheduleResult r = schedule_block(block, ctx);
    const speech::SpeechUtterance u = synthesize(behaviour(block, "s"));
    const TimedBehaviour* f = find(r, "f");
    ASSERT_NE(f, nullptr);
    EXPECT_NEAR(f->start(), u.marks[0].time, kExact) << rate;
    EXPECT_NEAR(f->end(), u.marks[1].time + 0.2, kExact) << rate;
    starts.push_back(f->start());
  }
  // Faster speech: the marks, and the face aligned to them, come sooner.
  EXPECT_GT(starts[0], starts[1] + 0.02);
  EXPECT_GT(starts[1], starts[2] + 0.02);
  // Without the synthesiser the estimate places them: not the audio's times.
  const ScheduleResult est = schedule_block(parse(block_xml(R"(<speech id="s"><text>Hello <sync id="m1"/> brave new <sync id="m2"/> world</text></speech>
         <faceLexeme id="f" lexeme="RAISE_BROWS" start="s:m1"/>)")), ScheduleContext{});
  EXPECT_EQ(find(est, "s")->utterance, nullptr);
  EXPECT_GT(std::abs(find(est, "f")->start() - starts[1]), 1e-3);
}

TEST(SpeechWiring, SpeechIsNotTimeStretched) {
  speech::SpeechSynthesizer synth;
  // start and end given: the start places the audio, end is the audio end, with a warning.
  const bml::Block block =
      parse(block_xml(R"(<speech id="s" start="1" end="9"><text>Hello <sync id="m1"/> world</text></speech>)"));
  const SpeechUtterances speech = synthesize_speech(block, synth);
  ScheduleContext ctx;
  ctx.speech = &speech;
  const speech::SpeechUtterance u = synthesize(behaviour(block, "s"));
  ScheduleResult r = schedule_block(block, ctx);
  const TimedBehaviour* s = find(r, "s");
  ASSERT_NE(s, nullptr);
  EXPECT_NEAR(s->start(), 1.0, kExact);
  EXPECT_NEAR(*s->sync("m1"), 1.0 + u.marks[0].time, kExact);
  EXPECT_NEAR(s->end(), 1.0 + u.duration, kExact);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0].type, bml::WarningType::ImpossibleToSchedule);
  EXPECT_EQ(r.warnings[0].id, "bml1:s");
  EXPECT_NE(r.warnings[0].description.find("not time-stretched"), std::string::npos);
  // Only the end given: the audio ends there and starts its duration earlier.
  const bml::Block endOnly =
      parse(block_xml(R"(<speech id="s" end="5"><text>Hello <sync id="m1"/> world</text></speech>)"));
  r = schedule_block(endOnly, ctx);
  s = find(r, "s");
  ASSERT_NE(s, nullptr);
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_NEAR(s->end(), 5.0, kExact);
  EXPECT_NEAR(s->start(), 5.0 - u.duration, kExact);
  // A behaviour synchronised to a mark places the speech through it.
  const bml::Block byMark = parse(block_xml(
      R"(<speech id="s" m1="3"><text>Hello <sync id="m1"/> world</text></speech>)"));
  r = schedule_block(byMark, ctx);
  s = find(r, "s");
  ASSERT_NE(s, nullptr);
  EXPECT_NEAR(*s->sync("m1"), 3.0, kExact);
  EXPECT_NEAR(s->start(), 3.0 - u.marks[0].time, kExact);
}

TEST(SpeechWiring, MouthOpensOnVowelsAndClosesOnBilabials) {
  const std::string body = R"(<speech id="s"><text>Bob may map a papa bomb, mama.</text></speech>)";
  const bml::Block block = parse(block_xml(body));
  const speech::SpeechUtterance u = synthesize(behaviour(block, "s"));
  const std::vector<double> closed = centres(u, {speech::Viseme::PP});
  const std::vector<double> open = centres(u, {speech::Viseme::aa, speech::Viseme::oh});
  ASSERT_GE(closed.size(), 4u);
  ASSERT_GE(open.size(), 3u);
  std::vector<std::pair<double, bool>> probes;  // (time from start, should be open)
  for (double c : closed) probes.emplace_back(c, false);
  for (double c : open) probes.emplace_back(c, true);
  std::sort(probes.begin(), probes.end());

  Realizer r;
  constexpr double kStart = 0.5;
  r.step(kStart);
  r.perform(block_xml(body), 1, kStart);
  for (const auto& [c, shouldOpen] : probes) {
    r.step(kStart + c);
    const ActionUnits& au = r.state().actionUnits;
    if (shouldOpen) {
      EXPECT_GT(au.get(25), 0.45f) << "vowel at " << c;
      EXPECT_GT(au.get(26), 0.25f) << "vowel at " << c;
    } else {
      EXPECT_LT(au.get(25), 0.25f) << "bilabial at " << c;
      EXPECT_GT(au.get(24), 0.3f) << "bilabial at " << c;
    }
  }
  // After the audio the mouth is at rest again.
  r.step(kStart + u.duration + 0.5);
  EXPECT_EQ(r.state().actionUnits.get(25), 0.0f);
  EXPECT_EQ(r.state().actionUnits.get(24), 0.0f);
}

// Inside a running block the lips anticipate the first sound (here a /b/) and relax after the
// last: no frame jumps, even at the onset.
TEST(SpeechWiring, MouthMovesSmoothlyFromOnsetToRest) {
  const std::string body =
      R"(<speech id="s" start="0.5"><text>Bob may map a papa bomb, mama.</text></speech>)";
  const bml::Block block = parse(block_xml(body));
  const speech::SpeechUtterance u = synthesize(behaviour(block, "s"));
  Realizer r;
  r.perform(block_xml(body), 1, 0.0);
  ActionUnits before{};
  float largest = 0.0f;
  for (int i = 0; i <= static_cast<int>((0.5 + u.duration + 0.3) * 60.0); ++i) {
    r.step(i / 60.0);
    const ActionUnits& now = r.state().actionUnits;
    for (int au : speech::kMouthActionUnits) {
      const float d = std::abs(now.get(au) - before.get(au));
      largest = std::max(largest, d);
    }
    before = now;
  }
  EXPECT_LT(largest, 0.25f);  // sample_mouth alone: < 0.22 (docs/SPEECH.md)
  EXPECT_GT(largest, 0.05f);  // it did move
}

TEST(SpeechWiring, MouthBlendsOverExpression) {
  // A surprised open mouth (AU26 from a faceFacs) is closed by the speech's bilabials.
  const std::string body =
      R"(<speech id="s"><text>Bob may map a papa bomb, mama.</text></speech>)"
      R"(<ext:faceFacs id="j" au="26" amount="0.8" start="0" end="10"/>)";
  const bml::Block block = parse(block_xml(body));
  const speech::SpeechUtterance u = synthesize(behaviour(block, "s"));
  const std::vector<double> closed = centres(u, {speech::Viseme::PP});
  ASSERT_FALSE(closed.empty());
  Realizer r;
  r.perform(block_xml(body), 1, 0.0);
  r.step(closed.front());
  EXPECT_LT(r.state().actionUnits.get(26), 0.2f);
  EXPECT_GT(r.channel_targets().actionUnits.get(24), 0.3f);
  r.step(u.duration + 1.0);  // speech over: the expression has the jaw again
  EXPECT_NEAR(r.state().actionUnits.get(26), 0.8f, 1e-3);
}

TEST(SpeechWiring, ReplaceInterruptsSpeechMidWord) {
  const std::string body = R"(<speech id="s"><text>A banana bandana, mama.</text></speech>)";
  const bml::Block block = parse(block_xml(body, "b1"));
  const speech::SpeechUtterance u = synthesize(behaviour(block, "s"));
  const std::vector<double> open = centres(u, {speech::Viseme::aa});
  ASSERT_GE(open.size(), 2u);
  const double cut = open[1];  // inside "banana"
  bool midWord = false;
  for (const auto& w : u.words) midWord = midWord || (w.start < cut && cut < w.end);
  ASSERT_TRUE(midWord);

  Realizer r;
  r.perform(block_xml(body, "b1"), 1, 0.0);
  r.step(cut);
  EXPECT_GT(r.state().actionUnits.get(25), 0.3f);
  ASSERT_EQ(r.speech_audio().size(), 1u);
  r.take_feedback();
  r.perform(block_xml(R"(<faceLexeme id="f" lexeme="RAISE_BROWS"/>)", "b2", "REPLACE"), 1, cut);
  auto fb = r.take_feedback();
  auto end = block_progress(fb, "b1:end");
  ASSERT_TRUE(end);
  EXPECT_NEAR(end->globalTime, cut, kExact);
  r.step(cut);
  EXPECT_EQ(r.state().actionUnits.get(25), 0.0f);
  EXPECT_EQ(r.state().actionUnits.get(26), 0.0f);
  EXPECT_TRUE(r.speech_audio().empty());
  for (double t = cut; t < u.duration + 1.0; t += 1.0 / 60.0) {
    r.step(t);
    EXPECT_EQ(r.state().actionUnits.get(25), 0.0f) << t;
  }
  fb = r.take_feedback();
  EXPECT_FALSE(sync_progress(fb, "b1:s:end"));  // the speech's remaining sync points never fire
  EXPECT_FALSE(block_progress(fb, "b1:end"));   // and its end is not sent twice
}

TEST(SpeechWiring, SpeechAudioGivesUtterancesAtTheirStart) {
  Realizer r;
  r.perform(block_xml(R"(<speech id="a"><text>first words</text></speech>)", "b1"), 4, 0.0);
  r.perform(block_xml(R"(<speech id="b"><text>then more</text></speech>)", "b2", "APPEND"), 4, 0.0);
  const auto audio = r.speech_audio();
  ASSERT_EQ(audio.size(), 2u);
  EXPECT_EQ(audio[0].block, "b1");
  EXPECT_EQ(audio[0].behaviour, "a");
  EXPECT_EQ(audio[0].client, 4u);
  EXPECT_NEAR(audio[0].start, 0.0, kExact);
  ASSERT_NE(audio[0].utterance, nullptr);
  EXPECT_GT(audio[0].utterance->samples.size(), 1000u);
  // APPEND: the second starts where the first's audio ends.
  EXPECT_NEAR(audio[1].start, audio[0].utterance->duration, kExact);
  r.step(audio[1].start + audio[1].utterance->duration + 0.1);
  EXPECT_TRUE(r.speech_audio().empty());
}

TEST(SpeechWiring, SameBmlTwiceGivesIdenticalStates) {
  const std::string xml = block_xml(
      R"(<speech id="s"><text>Tomorrow <sync id="m"/> we meet at the old mill.</text></speech>
         <faceLexeme id="f" lexeme="RAISE_MOUTH_CORNERS" start="s:m" end="s:end"/>)");
  auto run = [&]() {
    Realizer r;
    r.perform(xml, 1, 0.0);
    std::vector<ActionUnits> states;
    for (int i = 0; i < 240; ++i) {
      r.step(i / 60.0);
      states.push_back(r.state().actionUnits);
    }
    return states;
  };
  const auto a = run();
  const auto b = run();
  ASSERT_EQ(a.size(), b.size());
  bool moved = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].left, b[i].left) << "frame " << i;
    EXPECT_EQ(a[i].right, b[i].right) << "frame " << i;
    moved = moved || a[i].get(25) > 0.3f;
  }
  EXPECT_TRUE(moved);
}

// Everything a run of documents gives: feedback lines, the face and the audio, per frame.
struct DocumentRun {
  std::vector<std::string> feedback;
  std::vector<ActionUnits> faces;
  std::vector<std::vector<std::int16_t>> audio;
};

// The documents performed at 0, 0.5, 1.0 ... s (each through `perform`), stepped at 60 Hz.
template <class Perform>
DocumentRun run_documents(const std::vector<std::string>& docs, Perform perform) {
  Realizer r;
  DocumentRun out;
  int next = 0;
  for (int i = 0; i < 60 * 6; ++i) {
    const double t = i / 60.0;
    if (next < static_cast<int>(docs.size()) && t >= next * 0.5) {
      perform(r, docs[static_cast<std::size_t>(next)], t);
      ++next;
    }
    r.step(t);
    out.faces.push_back(r.state().actionUnits);
    for (const auto& ev : r.take_feedback()) out.feedback.push_back(to_xml(ev.feedback));
  }
  for (const auto& a : r.speech_audio()) out.audio.push_back(a.utterance->samples);
  return out;
}

const std::vector<std::string>& mixed_documents() {
  static const std::vector<std::string> docs = {
      block_xml(R"(<speech id="s"><text>Tomorrow <sync id="m"/> we meet at the old mill.</text></speech>
                   <faceLexeme id="f" lexeme="RAISE_MOUTH_CORNERS" start="s:m" end="s:end"/>)"),
      block_xml(R"(<faceLexeme id="g" lexeme="RAISE_BROWS" start="0" end="0.4"/>)", "bml2"),
      block_xml(R"(<speech id="t"><text>Bob may map a papa bomb.</text></speech>)", "bml3", "APPEND"),
      block_xml(R"(<speech id="u"><text>Refused: bml2's id is still running.</text></speech>)", "bml1"),
      block_xml(R"(<speech id="v"><text>And now, <sync id="n"/> all at once.</text></speech>)", "bml4",
                "REPLACE"),
  };
  return docs;
}

TEST(SpeechWiring, PrepareThenPerformEqualsPerform) {
  const DocumentRun direct = run_documents(mixed_documents(), [](Realizer& r, const std::string& xml, double t) {
    r.perform(xml, 1, t);
  });
  const DocumentRun twoPhase = run_documents(mixed_documents(), [](Realizer& r, const std::string& xml, double t) {
    r.perform(r.prepare(xml), 1, t);
  });
  EXPECT_EQ(direct.feedback, twoPhase.feedback);
  ASSERT_EQ(direct.faces.size(), twoPhase.faces.size());
  bool spoke = false;
  for (std::size_t i = 0; i < direct.faces.size(); ++i) {
    EXPECT_EQ(direct.faces[i].left, twoPhase.faces[i].left) << "frame " << i;
    EXPECT_EQ(direct.faces[i].right, twoPhase.faces[i].right) << "frame " << i;
    spoke = spoke || direct.faces[i].get(25) > 0.3f;
  }
  EXPECT_TRUE(spoke);
  EXPECT_EQ(direct.audio, twoPhase.audio);
  // The run really had speech, a refusal and a replacement in it.
  auto has = [&](const std::string& part) {
    return std::any_of(direct.feedback.begin(), direct.feedback.end(),
                       [&](const std::string& l) { return l.find(part) != std::string::npos; });
  };
  EXPECT_TRUE(has("bml1:s:m"));
  EXPECT_TRUE(has("still scheduled or running"));
  EXPECT_TRUE(has("bml4:v:n"));
}

TEST(SpeechWiring, PrepareRunsOnAnotherThread) {
  // Prepared on other threads, ahead of time, while the realizer steps: the same run.
  const DocumentRun direct = run_documents(mixed_documents(), [](Realizer& r, const std::string& xml, double t) {
    r.perform(xml, 1, t);
  });
  Realizer* current = nullptr;
  std::vector<std::future<PreparedDocument>> pending;
  std::size_t used = 0;
  const DocumentRun early = run_documents(mixed_documents(), [&](Realizer& r, const std::string&, double t) {
    if (current != &r) {
      current = &r;
      for (const auto& xml : mixed_documents())
        pending.push_back(std::async(std::launch::async, [&r, xml] { return r.prepare(xml); }));
    }
    r.perform(pending[used++].get(), 1, t);
  });
  EXPECT_EQ(direct.feedback, early.feedback);
  ASSERT_EQ(direct.faces.size(), early.faces.size());
  for (std::size_t i = 0; i < direct.faces.size(); ++i)
    EXPECT_EQ(direct.faces[i].left, early.faces[i].left) << "frame " << i;
  EXPECT_EQ(direct.audio, early.audio);
}

TEST(SpeechWiring, EmptyPreparedDocumentPerformsNothing) {
  Realizer r;
  r.perform(PreparedDocument{}, 1, 0.0);
  EXPECT_TRUE(r.take_feedback().empty());
  EXPECT_EQ(r.active_blocks(), 0u);
  // A document refused whatever the state is refused with its warning when performed.
  RealizerOptions o;
  o.maxBehavioursPerBlock = 1;
  Realizer small(o);
  small.perform(small.prepare(block_xml(R"(<speech id="s"><text>one</text></speech>
                                           <speech id="t"><text>two</text></speech>)")),
                1, 0.0);
  const auto warnings = of_type<bml::Warning>(small.take_feedback());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].description.find("maxBehavioursPerBlock"), std::string::npos)
      << warnings[0].description;
  EXPECT_EQ(small.active_blocks(), 0u);
}

TEST(SpeechWiring, ScheduleTimesSpeechByTheGivenUtterance) {
  // schedule_block synthesises nothing: it times the speech by the utterance it is given.
  const bml::Block block = parse(block_xml(kMarkedSpeech));
  auto u = std::make_shared<speech::SpeechUtterance>();
  u->sampleRate = 22050;
  u->duration = 7.25;
  u->marks = {{"m1", 1.5}, {"m2", 4.0}};
  SpeechUtterances given;
  given.byId["s"] = u;
  ScheduleContext ctx;
  ctx.blockStart = 1.0;
  ctx.speech = &given;
  ScheduleResult r = schedule_block(block, ctx);
  EXPECT_TRUE(r.warnings.empty());
  const TimedBehaviour* s = find(r, "s");
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(s->utterance.get(), u.get());
  EXPECT_NEAR(*s->sync("m1"), 2.5, kExact);
  EXPECT_NEAR(*s->sync("m2"), 5.0, kExact);
  EXPECT_NEAR(s->end(), 8.25, kExact);
  // Synthesis unavailable for it: the estimate, with a warning that says so.
  SpeechUtterances none;
  none.byId["s"] = nullptr;
  ctx.speech = &none;
  r = schedule_block(block, ctx);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].description.find("unavailable"), std::string::npos);
  EXPECT_EQ(find(r, "s")->utterance, nullptr);
}

TEST(SpeechWiring, DisabledSynthesisFallsBackToTheEstimate) {
  RealizerOptions o;
  o.synthesizeSpeech = false;
  Realizer r(o);
  const std::string body = R"(<speech id="s"><text>Bob may map a papa bomb, mama.</text></speech>)";
  r.perform(block_xml(body), 1, 0.0);
  auto fb = r.take_feedback();
  EXPECT_TRUE(of_type<bml::Warning>(fb).empty());
  const auto predictions = of_type<PredictionFeedback>(fb);
  ASSERT_EQ(predictions.size(), 1u);
  // The estimate of docs/TIMING.md, as schedule_block gives it without a synthesiser.
  const ScheduleResult est = schedule_block(parse(block_xml(body)), ScheduleContext{});
  EXPECT_NEAR(predictions[0].globalEnd, est.block.end, kExact);
  EXPECT_TRUE(r.speech_audio().empty());
  for (double t = 0.0; t < est.block.end; t += 1.0 / 30.0) {
    r.step(t);
    EXPECT_EQ(r.state().actionUnits.get(25), 0.0f);
    EXPECT_EQ(r.state().actionUnits.get(24), 0.0f);
  }
}

TEST(SpeechWiring, VoiceAndRateFromBml) {
  bml::Block block = parse(block_xml(
      R"(<speech id="a"><text>one</text></speech>
         <speech id="b" xml:lang="fr"><text>un</text></speech>
         <speech id="c" xml:lang="fr" vg:voice="de" vg:rate="220"><text>eins</text></speech>)",
      "bml1", "MERGE", " xml:lang=\"en-GB\""));
  const auto a = speech_request(behaviour(block, "a"));
  const auto b = speech_request(behaviour(block, "b"));
  const auto c = speech_request(behaviour(block, "c"));
  EXPECT_EQ(a.voice, "en-gb");  // inherited from <bml>, lower-cased
  EXPECT_EQ(a.rateWpm, speech::kDefaultRateWpm);
  EXPECT_EQ(b.voice, "fr");     // the speech's own xml:lang wins
  EXPECT_EQ(c.voice, "de");     // vg:voice wins over xml:lang
  EXPECT_EQ(c.rateWpm, 220);
  // No language at all: the default voice.
  block = parse(block_xml(R"(<speech id="a"><text>one</text></speech>)"));
  EXPECT_EQ(speech_request(behaviour(block, "a")).voice, speech::kDefaultVoice);
}

TEST(SpeechWiring, UnknownVoiceIsAWarningNotAFailure) {
  Realizer r;
  r.perform(block_xml(R"(<speech id="s" vg:voice="xx-nonexistent"><text>still spoken</text></speech>)"),
            1, 0.0);
  auto fb = r.take_feedback();
  const auto warnings = of_type<bml::Warning>(fb);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].id, "bml1:s");
  EXPECT_NE(warnings[0].description.find("xx-nonexistent"), std::string::npos);
  ASSERT_EQ(r.speech_audio().size(), 1u);
  EXPECT_GT(r.speech_audio()[0].utterance->duration, 0.3);
  EXPECT_EQ(r.speech_audio()[0].utterance->voice, speech::kDefaultVoice);
}

TEST(SpeechWiring, LanguageSelectsTheVoice) {
  Realizer r;
  r.perform(block_xml(R"(<speech id="s"><text>bonjour le monde</text></speech>)", "fr1", "MERGE",
                      " xml:lang=\"fr\""),
            1, 0.0);
  EXPECT_TRUE(of_type<bml::Warning>(r.take_feedback()).empty());
  ASSERT_EQ(r.speech_audio().size(), 1u);
  const auto& u = *r.speech_audio()[0].utterance;
  EXPECT_EQ(u.voice, "fr");
  EXPECT_EQ(u.words.size(), 3u);
}

}  // namespace
}  // namespace vagus
