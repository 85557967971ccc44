// Speech synthesis (espeak-ng), timing, visemes, coarticulation, blending and audio helpers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <thread>

#include "vagus/speech.h"

namespace vagus::speech {
namespace {

SpeechUtterance say(const std::string& text, int rate = kDefaultRateWpm,
                    const std::string& voice = kDefaultVoice) {
  SpeechRequest r;
  r.tokens = tokens_from_text(text);
  r.rateWpm = rate;
  r.voice = voice;
  return SpeechSynthesizer().synthesize(r);
}

// How far espeak-ng's carried pitch-flutter phase can move a time between two fresh
// syntheses of the same text (measured: up to about 12 ms over a sentence).
constexpr double kFlutterJitter = 0.03;

double centre(const TimedPhoneme& p) { return 0.5 * (p.start + p.end); }

TEST(SpeechSynthesizer, IsAvailableAndProducesAudio) {
  SpeechSynthesizer s;
  ASSERT_TRUE(s.available());
  const SpeechUtterance u = say("Papa #w1 made a map");
  EXPECT_EQ(u.sampleRate, s.sample_rate());
  EXPECT_GT(u.sampleRate, 8000);
  ASSERT_FALSE(u.samples.empty());
  EXPECT_DOUBLE_EQ(u.duration, static_cast<double>(u.samples.size()) / u.sampleRate);
  EXPECT_GT(u.duration, 0.5);
  EXPECT_LT(u.duration, 3.0);
  EXPECT_TRUE(u.warnings.empty());
  const auto loud = std::count_if(u.samples.begin(), u.samples.end(),
                                  [](std::int16_t v) { return std::abs(v) > 1000; });
  EXPECT_GT(loud, 1000) << "audio is not silent";
}

TEST(SpeechSynthesizer, WordsAreInOrderAndCoverTheSpeech) {
  const SpeechUtterance u = say("the quick brown fox jumps over the lazy dog");
  ASSERT_EQ(u.words.size(), 9u);
  const char* expected[] = {"the", "quick", "brown", "fox", "jumps", "over", "the", "lazy", "dog"};
  for (std::size_t i = 0; i < u.words.size(); ++i) {
    EXPECT_EQ(u.words[i].text, expected[i]);
    EXPECT_EQ(u.words[i].token, i);
    EXPECT_GT(u.words[i].end, u.words[i].start) << u.words[i].text;
    if (i > 0) {
      EXPECT_GE(u.words[i].start, u.words[i - 1].end);
      EXPECT_LT(u.words[i].start - u.words[i - 1].end, 0.05) << "gap before " << u.words[i].text;
    }
  }
  EXPECT_LT(u.words.front().start, 0.1);
  EXPECT_LE(u.words.back().end, u.duration);
  // After the last word there is only the sentence-final pause.
  EXPECT_GT(u.words.back().end, u.duration - 0.6);
  for (const TimedPhoneme& p : u.phonemes) {
    EXPECT_LE(p.start, p.end);
    EXPECT_LE(p.end, u.duration + 1e-9);
  }
  for (std::size_t i = 1; i < u.phonemes.size(); ++i) {
    EXPECT_GE(u.phonemes[i].start, u.phonemes[i - 1].end - 1e-9);
  }
}

TEST(SpeechSynthesizer, SyncMarksComeFromMarkEventsBetweenWords) {
  const SpeechUtterance u = say("#begin Hello #w1 wonderful #w2 world #end");
  ASSERT_EQ(u.marks.size(), 4u);
  ASSERT_EQ(u.words.size(), 3u);
  EXPECT_EQ(u.marks[0].id, "begin");
  EXPECT_EQ(u.marks[1].id, "w1");
  EXPECT_EQ(u.marks[2].id, "w2");
  EXPECT_EQ(u.marks[3].id, "end");
  EXPECT_TRUE(u.warnings.empty());
  for (const SyncMark& m : u.marks) {
    // espeak-ng reports event times in whole milliseconds: an interpolated time would not be.
    EXPECT_NEAR(m.time * 1000.0, std::round(m.time * 1000.0), 1e-6) << m.id;
  }
  EXPECT_LE(u.marks[0].time, u.words[0].start + 1e-9);
  for (int k = 1; k <= 2; ++k) {
    const SyncMark& m = u.marks[static_cast<std::size_t>(k)];
    EXPECT_GE(m.time, u.words[static_cast<std::size_t>(k - 1)].end - 1e-9) << m.id;
    EXPECT_LE(m.time, u.words[static_cast<std::size_t>(k)].start + 1e-9) << m.id;
    EXPECT_GT(m.time, 0.1) << m.id;
  }
  EXPECT_GE(u.marks[3].time, u.words[2].end - 1e-9);
  EXPECT_LE(u.marks[3].time, u.duration);
}

TEST(SpeechSynthesizer, SyncMarksDoNotChangeTheAudioAndMoveWithTheirPosition) {
  const SpeechUtterance plain = say("one two three four");
  const SpeechUtterance early = say("one #s two three four");
  const SpeechUtterance late = say("one two three #s four");
  // Equal up to espeak-ng's carried flutter phase (tens of milliseconds at most).
  EXPECT_NEAR(plain.duration, early.duration, kFlutterJitter);
  EXPECT_NEAR(plain.duration, late.duration, kFlutterJitter);
  ASSERT_EQ(early.words.size(), plain.words.size());
  for (std::size_t i = 0; i < plain.words.size(); ++i) {
    EXPECT_NEAR(early.words[i].start, plain.words[i].start, kFlutterJitter);
    EXPECT_NEAR(late.words[i].end, plain.words[i].end, kFlutterJitter);
  }
  ASSERT_EQ(early.marks.size(), 1u);
  ASSERT_EQ(late.marks.size(), 1u);
  EXPECT_LT(early.marks[0].time, late.marks[0].time);
  EXPECT_NEAR(early.marks[0].time, early.words[1].start, 0.0015);
  EXPECT_NEAR(late.marks[0].time, late.words[3].start, 0.0015);
}

TEST(SpeechSynthesizer, IsDeterministic) {
  const SpeechUtterance a = say("Papa #w1 made a map, and then she smiled");
  const SpeechUtterance b = say("Papa #w1 made a map, and then she smiled");
  EXPECT_EQ(a.samples, b.samples);
  ASSERT_EQ(a.phonemes.size(), b.phonemes.size());
  for (std::size_t i = 0; i < a.phonemes.size(); ++i) {
    EXPECT_EQ(a.phonemes[i].mnemonic, b.phonemes[i].mnemonic);
    EXPECT_EQ(a.phonemes[i].start, b.phonemes[i].start);
    EXPECT_EQ(a.phonemes[i].end, b.phonemes[i].end);
  }
  ASSERT_EQ(a.words.size(), b.words.size());
  for (std::size_t i = 0; i < a.words.size(); ++i) EXPECT_EQ(a.words[i].start, b.words[i].start);
  ASSERT_EQ(a.marks.size(), 1u);
  EXPECT_EQ(a.marks[0].time, b.marks[0].time);
  for (double t = 0.0; t < a.duration; t += 0.05) {
    EXPECT_EQ(sample_mouth(a, t).weights, sample_mouth(b, t).weights);
  }
}

TEST(SpeechSynthesizer, FreshSynthesisDiffersOnlyByMilliseconds) {
  const SpeechUtterance a = say("fresh synthesis keeps its timing");
  SpeechSynthesizer::clear_cache();
  say("something else in between, to move the synthesiser's state");
  const SpeechUtterance b = say("fresh synthesis keeps its timing");
  EXPECT_NEAR(a.duration, b.duration, kFlutterJitter);
  ASSERT_EQ(a.phonemes.size(), b.phonemes.size());
  for (std::size_t i = 0; i < a.phonemes.size(); ++i) {
    EXPECT_EQ(a.phonemes[i].mnemonic, b.phonemes[i].mnemonic);
    EXPECT_NEAR(a.phonemes[i].start, b.phonemes[i].start, kFlutterJitter);
  }
}

TEST(SpeechSynthesizer, ConcurrentCallsAreSerialisedAndGiveTheSameResult) {
  const SpeechUtterance reference = say("concurrent speech stays correct");
  const SpeechUtterance other = say("a different sentence entirely", 250);
  SpeechSynthesizer::clear_cache();
  SpeechUtterance r1, r2;
  std::thread t1([&] { r1 = say("concurrent speech stays correct"); });
  std::thread t2([&] { r2 = say("a different sentence entirely", 250); });
  t1.join();
  t2.join();
  // Interleaved synthesis would garble words; serialised synthesis keeps every phoneme.
  for (const auto& [got, want] : {std::pair{&r1, &reference}, std::pair{&r2, &other}}) {
    ASSERT_EQ(got->phonemes.size(), want->phonemes.size());
    for (std::size_t i = 0; i < want->phonemes.size(); ++i) {
      EXPECT_EQ(got->phonemes[i].mnemonic, want->phonemes[i].mnemonic);
    }
    EXPECT_NEAR(got->duration, want->duration, kFlutterJitter);
  }
}

TEST(SpeechSynthesizer, RateChangesDurationInTheRightDirection) {
  const std::string text = "speaking slowly takes longer than speaking quickly";
  const SpeechUtterance slow = say(text, 120);
  const SpeechUtterance normal = say(text, 175);
  const SpeechUtterance fast = say(text, 300);
  EXPECT_GT(slow.duration, normal.duration * 1.15);
  EXPECT_GT(normal.duration, fast.duration * 1.15);
  EXPECT_GT(slow.words.back().end, fast.words.back().end);
  const SpeechUtterance clamped = say(text, 5000);
  EXPECT_FALSE(clamped.warnings.empty());
  EXPECT_EQ(clamped.samples, say(text, kMaxRateWpm).samples);
}

TEST(SpeechSynthesizer, PitchChangesTheAudioNotTheTiming) {
  SpeechRequest r;
  r.tokens = tokens_from_text("pitch test sentence");
  r.pitch = 20;
  const SpeechUtterance low = SpeechSynthesizer().synthesize(r);
  r.pitch = 80;
  const SpeechUtterance high = SpeechSynthesizer().synthesize(r);
  EXPECT_NE(low.samples, high.samples);
  ASSERT_EQ(low.words.size(), high.words.size());
  EXPECT_NEAR(low.duration, high.duration, 0.15 * low.duration);
}

TEST(SpeechSynthesizer, EmptyInputIsAZeroLengthUtterance) {
  SpeechSynthesizer s;
  SpeechRequest r;
  SpeechUtterance u = s.synthesize(r);
  EXPECT_EQ(u.duration, 0.0);
  EXPECT_TRUE(u.samples.empty());
  EXPECT_TRUE(u.words.empty());
  EXPECT_TRUE(u.warnings.empty());

  r.tokens = {{bml::SpeechToken::Kind::Sync, "only"}, {bml::SpeechToken::Kind::Word, "   "}};
  u = s.synthesize(r);
  EXPECT_EQ(u.duration, 0.0);
  ASSERT_EQ(u.marks.size(), 1u);
  EXPECT_EQ(u.marks[0].id, "only");
  EXPECT_EQ(u.marks[0].time, 0.0);
  EXPECT_TRUE(u.words.empty());
  EXPECT_EQ(sample_mouth(u, 0.0).activity, 0.0f);
}

TEST(SpeechSynthesizer, OddTextIsEscapedNotInterpreted) {
  SpeechRequest r;
  r.tokens = {{bml::SpeechToken::Kind::Word, "Tom"},
              {bml::SpeechToken::Kind::Word, "&"},
              {bml::SpeechToken::Kind::Word, "<mark name=\"x\"/>"},
              {bml::SpeechToken::Kind::Word, "caf\xc3\xa9"},
              {bml::SpeechToken::Kind::Word, "bad\xff\xfe" "bytes"},
              {bml::SpeechToken::Kind::Sync, "s1"},
              {bml::SpeechToken::Kind::Word, "end"}};
  const SpeechUtterance u = SpeechSynthesizer().synthesize(r);
  EXPECT_GT(u.duration, 0.5);
  ASSERT_EQ(u.words.size(), 6u);
  for (std::size_t i = 1; i < u.words.size(); ++i) EXPECT_GE(u.words[i].start, u.words[i - 1].end);
  EXPECT_EQ(u.words[3].text, "caf\xc3\xa9");
  EXPECT_GT(u.words[3].end, u.words[3].start);
  ASSERT_EQ(u.marks.size(), 1u);
  EXPECT_GE(u.marks[0].time, u.words[4].end - 1e-9);
  EXPECT_LE(u.marks[0].time, u.words[5].start + 1e-9);
}

TEST(SpeechSynthesizer, NumbersSpokenAsSeveralWordsStayOneToken) {
  const SpeechUtterance u = say("I have 1234 apples");
  ASSERT_EQ(u.words.size(), 4u);
  EXPECT_EQ(u.words[2].text, "1234");
  EXPECT_GT(u.words[2].end - u.words[2].start, u.words[0].end - u.words[0].start);
}

TEST(SpeechSynthesizer, VoicesAndFallback) {
  const SpeechUtterance us = say("hello there", kDefaultRateWpm, "en-us");
  EXPECT_TRUE(us.warnings.empty());
  EXPECT_EQ(us.voice, "en-us");
  const SpeechUtterance fr = say("bonjour le monde", kDefaultRateWpm, "fr");
  EXPECT_TRUE(fr.warnings.empty());
  EXPECT_EQ(fr.words.size(), 3u);
  const SpeechUtterance bad = say("hello there", kDefaultRateWpm, "xx-nonexistent");
  ASSERT_EQ(bad.warnings.size(), 1u);
  EXPECT_NE(bad.warnings[0].find("xx-nonexistent"), std::string::npos);
  EXPECT_EQ(bad.voice, kDefaultVoice);
  EXPECT_EQ(bad.samples, say("hello there").samples);
  const SpeechUtterance junk = say("hello there", kDefaultRateWpm, "<evil voice>");
  EXPECT_EQ(junk.voice, kDefaultVoice);
  EXPECT_FALSE(junk.warnings.empty());
}

TEST(SpeechSynthesizer, StreamsChunksThatMakeTheWholeAudio) {
  SpeechRequest r;
  r.tokens = tokens_from_text("streaming audio arrives in pieces while it is made");
  std::vector<std::int16_t> streamed;
  std::size_t chunks = 0;
  const SpeechUtterance u = SpeechSynthesizer().synthesize(r, [&](const PcmChunk& c) {
    EXPECT_EQ(c.firstSample, streamed.size());
    EXPECT_DOUBLE_EQ(c.start, static_cast<double>(c.firstSample) / 22050.0);
    streamed.insert(streamed.end(), c.samples.begin(), c.samples.end());
    ++chunks;
  });
  EXPECT_EQ(streamed, u.samples);
  EXPECT_GT(chunks, 5u);
}

TEST(SpeechSynthesizer, AudioIsCappedAtTheUtteranceLimit) {
  // 4,096 words at the slowest rate would be about 50 minutes of audio (150 MB of samples).
  std::string text;
  for (int i = 0; i < 4096; ++i) text += i % 2 ? "tomorrow " : "morning ";
  SpeechRequest r;
  r.tokens = tokens_from_text(text);
  r.rateWpm = kMinRateWpm;
  std::size_t streamed = 0;
  const SpeechUtterance u = SpeechSynthesizer().synthesize(r, [&](const PcmChunk& c) {
    streamed += c.samples.size();
  });
  EXPECT_LE(u.duration, kMaxUtteranceSeconds);
  EXPECT_GT(u.duration, kMaxUtteranceSeconds - 1.0);
  EXPECT_EQ(streamed, u.samples.size());
  EXPECT_LE(u.samples.size(), static_cast<std::size_t>(kMaxUtteranceSeconds * u.sampleRate));
  bool warned = false;
  for (const auto& w : u.warnings) warned = warned || w.find("kMaxUtteranceSeconds") != std::string::npos;
  EXPECT_TRUE(warned);
  ASSERT_FALSE(u.words.empty());
  EXPECT_LE(u.words.back().end, u.duration);
  // The words that fit are spoken and timed; the rest are not.
  EXPECT_GT(u.words[100].end, u.words[100].start);

  // The synthesiser is not left in the stopped state: the next text is spoken whole.
  SpeechRequest next;
  next.tokens = tokens_from_text("after the cut a short sentence");
  const SpeechUtterance after = SpeechSynthesizer().synthesize(next);
  EXPECT_GT(after.duration, 1.0);
  EXPECT_LT(after.duration, 5.0);
  EXPECT_TRUE(after.warnings.empty());
  ASSERT_EQ(after.words.size(), 6u);
  EXPECT_GT(after.words.back().end, after.words.back().start);
}

TEST(SsmlText, LimitsAndRanges) {
  std::vector<bml::SpeechToken> many(kMaxSpeechTokens + 10, {bml::SpeechToken::Kind::Word, "la"});
  const SsmlText big = build_ssml(many);
  EXPECT_EQ(big.tokensUsed, kMaxSpeechTokens);
  EXPECT_LE(big.text.size(), kMaxSpeechTextBytes);

  const SsmlText s = build_ssml(tokens_from_text("ab #x c&d"));
  EXPECT_EQ(s.text, "<speak> ab <mark name=\"m1\"/> c&amp;d</speak>");
  ASSERT_EQ(s.tokenRange.size(), 3u);
  EXPECT_EQ(s.tokenRange[0], std::make_pair(9, 10));  // 1-based code points
  EXPECT_EQ(s.tokenRange[2].second - s.tokenRange[2].first + 1, 7);
}

// ---- visemes and mouth --------------------------------------------------------------

TEST(Visemes, PhonemeTable) {
  EXPECT_EQ(phoneme_to_viseme("p"), Viseme::PP);
  EXPECT_EQ(phoneme_to_viseme("b"), Viseme::PP);
  EXPECT_EQ(phoneme_to_viseme("m"), Viseme::PP);
  EXPECT_EQ(phoneme_to_viseme("f"), Viseme::FF);
  EXPECT_EQ(phoneme_to_viseme("T"), Viseme::TH);
  EXPECT_EQ(phoneme_to_viseme("tS"), Viseme::CH);
  EXPECT_EQ(phoneme_to_viseme("s"), Viseme::SS);
  EXPECT_EQ(phoneme_to_viseme("A:"), Viseme::aa);
  EXPECT_EQ(phoneme_to_viseme("i:"), Viseme::ih);
  EXPECT_EQ(phoneme_to_viseme("u:"), Viseme::ou);
  EXPECT_EQ(phoneme_to_viseme("oU"), Viseme::oh);
  EXPECT_EQ(phoneme_to_viseme("_:"), Viseme::sil);
  EXPECT_EQ(phoneme_to_viseme(""), Viseme::sil);
  EXPECT_EQ(phoneme_to_viseme("b<"), Viseme::PP);  // unknown mnemonic: leading-symbol rule
  EXPECT_STREQ(viseme_name(Viseme::kk), "kk");
}

TEST(Visemes, TablesAreInRangeAndSilenceIsNeutral) {
  for (int v = 0; v < kVisemeCount; ++v) {
    for (float w : viseme_action_units(static_cast<Viseme>(v))) {
      EXPECT_GE(w, 0.0f);
      EXPECT_LE(w, 1.0f);
    }
    for (float w : viseme_arkit_weights(static_cast<Viseme>(v))) {
      EXPECT_GE(w, 0.0f);
      EXPECT_LE(w, 1.0f);
    }
    EXPECT_GT(viseme_dominance(static_cast<Viseme>(v)).magnitude, 0.0f);
  }
  for (float w : viseme_action_units(Viseme::sil)) EXPECT_EQ(w, 0.0f);
  const MouthAuWeights& pp = viseme_action_units(Viseme::PP);
  EXPECT_EQ(pp[7], 0.0f);  // AU25: lips closed
  EXPECT_GT(pp[6], 0.0f);  // AU24: pressed
  EXPECT_STREQ(kArkitMouthShapes[0], "jawOpen");
}

TEST(LipSync, MouthOpensOnVowelsAndClosesOnBilabials) {
  const SpeechUtterance u = say("Papa made a map, Bob");
  int vowels = 0, bilabials = 0;
  for (const TimedPhoneme& p : u.phonemes) {
    const MouthPose m = sample_mouth(u, centre(p));
    if (p.viseme == Viseme::aa) {
      ++vowels;
      EXPECT_GT(m.au(25), 0.45f) << p.mnemonic << " at " << centre(p);
      EXPECT_GT(m.au(26), 0.4f) << p.mnemonic << " at " << centre(p);
      EXPECT_LT(m.lipClosure, 0.4f);
    } else if (p.viseme == Viseme::PP) {
      ++bilabials;
      EXPECT_LT(m.au(25), 0.25f) << p.mnemonic << " at " << centre(p);
      EXPECT_LT(m.au(26), 0.25f) << p.mnemonic << " at " << centre(p);
      EXPECT_GT(m.au(24), 0.3f) << p.mnemonic << " at " << centre(p);
      EXPECT_GT(m.lipClosure, 0.5f);
    }
  }
  EXPECT_GE(vowels, 4);
  EXPECT_GE(bilabials, 5);
}

TEST(LipSync, ArkitVariantFollowsTheSameArticulation) {
  const SpeechUtterance u = say("Papa made a map");
  for (const TimedPhoneme& p : u.phonemes) {
    const ArkitWeights w = sample_mouth_arkit(u, centre(p));
    if (p.viseme == Viseme::aa) {
      EXPECT_GT(w[0], 0.35f) << "jawOpen at " << p.mnemonic;
    }
    if (p.viseme == Viseme::PP) {
      EXPECT_LT(w[0], 0.25f) << "jawOpen at " << p.mnemonic;
      EXPECT_GT(w[4], 0.3f) << "mouthPress_L at " << p.mnemonic;
    }
  }
}

// Largest change of any mouth AU between consecutive frames at `fps`.
float max_frame_change(const SpeechUtterance& u, double fps) {
  float worst = 0.0f;
  MouthPose prev = sample_mouth(u, -0.5);
  for (double t = -0.5; t < u.duration + 0.5; t += 1.0 / fps) {
    const MouthPose m = sample_mouth(u, t);
    for (int k = 0; k < kMouthAuCount; ++k) {
      worst = std::max(worst, std::abs(m.weights[static_cast<std::size_t>(k)] -
                                       prev.weights[static_cast<std::size_t>(k)]));
    }
    prev = m;
  }
  return worst;
}

TEST(LipSync, CoarticulationLimitsThePerFrameChange) {
  for (const char* text : {"Papa made a map", "Bob went to the shop and bought five apples",
                           "we were away all week"}) {
    const SpeechUtterance u = say(text);
    // Without coarticulation the mouth would jump between viseme targets.
    float raw = 0.0f;
    for (std::size_t i = 1; i < u.visemes.size(); ++i) {
      const MouthAuWeights& a = viseme_action_units(u.visemes[i - 1].viseme);
      const MouthAuWeights& b = viseme_action_units(u.visemes[i].viseme);
      for (int k = 0; k < kMouthAuCount; ++k) {
        raw = std::max(raw, std::abs(a[static_cast<std::size_t>(k)] - b[static_cast<std::size_t>(k)]));
      }
    }
    EXPECT_GT(raw, 0.5f) << text;
    EXPECT_LT(max_frame_change(u, 60.0), 0.22f) << text;
  }
}

TEST(LipSync, MouthIsAtRestOutsideSpeechAndContinuousAtItsEdges) {
  const SpeechUtterance u = say("hello");
  const MouthPose before = sample_mouth(u, -1.0);
  const MouthPose after = sample_mouth(u, u.duration + 1.0);
  for (float w : before.weights) EXPECT_EQ(w, 0.0f);
  for (float w : after.weights) EXPECT_EQ(w, 0.0f);
  EXPECT_EQ(before.activity, 0.0f);
  EXPECT_EQ(sample_mouth(u, std::nan("")).activity, 0.0f);
  EXPECT_FLOAT_EQ(sample_mouth(u, u.words[0].start + 0.05).activity, 1.0f);
  // The activity ramp has no jump.
  float prev = 0.0f;
  for (double t = -0.3; t < 0.3; t += 0.001) {
    const float a = sample_mouth(u, t).activity;
    EXPECT_LT(std::abs(a - prev), 0.03f);
    prev = a;
  }
}

TEST(LipSync, BlendingRule) {
  ActionUnits face;
  face.set(26, Side::Both, 0.8f);  // surprised jaw drop
  face.set(12, Side::Both, 0.8f);  // smile
  face.set(20, Side::Both, 0.1f);
  face.set(1, Side::Both, 0.7f);   // brows: not a mouth channel
  MouthPose closed;
  closed.activity = 1.0f;
  closed.weights = viseme_action_units(Viseme::PP);
  closed.lipClosure = 1.0f;
  ActionUnits out = face;
  blend_mouth(out, closed);
  EXPECT_FLOAT_EQ(out.get(26), 0.0f);                 // speech owns the jaw
  EXPECT_FLOAT_EQ(out.get(24), closed.au(24));
  EXPECT_FLOAT_EQ(out.get(12), 0.8f * (1.0f - kCornerAttenuation));
  EXPECT_FLOAT_EQ(out.get(20), 0.1f);                 // max(0.1, 0)
  EXPECT_FLOAT_EQ(out.get(1), 0.7f);

  MouthPose spread;
  spread.activity = 0.5f;
  spread.weights = viseme_action_units(Viseme::ih);
  out = face;
  blend_mouth(out, spread);
  EXPECT_FLOAT_EQ(out.get(26), 0.8f + (spread.au(26) - 0.8f) * 0.5f);
  EXPECT_FLOAT_EQ(out.get(20), spread.au(20));        // max wins
  EXPECT_FLOAT_EQ(out.get(12), 0.8f);                 // lips open: corners kept

  MouthPose idle;
  out = face;
  blend_mouth(out, idle);
  for (int au = 1; au <= kMaxActionUnit; ++au) EXPECT_EQ(out.get(au), face.get(au)) << au;
}

// ---- audio helpers ------------------------------------------------------------------

std::uint32_t u32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return b[at] | (b[at + 1] << 8) | (b[at + 2] << 16) | (static_cast<std::uint32_t>(b[at + 3]) << 24);
}
std::uint16_t u16(const std::vector<std::uint8_t>& b, std::size_t at) {
  return static_cast<std::uint16_t>(b[at] | (b[at + 1] << 8));
}

TEST(Audio, WavHeaderIsRiffPcm16Mono) {
  const std::vector<std::int16_t> samples = {0, 1, -1, 32767, -32768};
  const std::vector<std::uint8_t> b = encode_wav(samples, 22050);
  ASSERT_EQ(b.size(), 44u + 10u);
  EXPECT_EQ(std::string(b.begin(), b.begin() + 4), "RIFF");
  EXPECT_EQ(u32(b, 4), 36u + 10u);
  EXPECT_EQ(std::string(b.begin() + 8, b.begin() + 16), "WAVEfmt ");
  EXPECT_EQ(u32(b, 16), 16u);
  EXPECT_EQ(u16(b, 20), 1u);       // PCM
  EXPECT_EQ(u16(b, 22), 1u);       // mono
  EXPECT_EQ(u32(b, 24), 22050u);
  EXPECT_EQ(u32(b, 28), 44100u);   // byte rate
  EXPECT_EQ(u16(b, 32), 2u);       // block align
  EXPECT_EQ(u16(b, 34), 16u);      // bits
  EXPECT_EQ(std::string(b.begin() + 36, b.begin() + 40), "data");
  EXPECT_EQ(u32(b, 40), 10u);
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(static_cast<std::int16_t>(u16(b, 44 + 2 * i)), samples[i]);
  }
}

TEST(Audio, WriteWavRoundTripsTheUtterance) {
  const SpeechUtterance u = say("write me to disk");
  const std::string path = ::testing::TempDir() + "vagus_speech_test.wav";
  ASSERT_TRUE(write_wav(path, u));
  std::ifstream f(path, std::ios::binary);
  const std::vector<std::uint8_t> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_EQ(b, encode_wav(u.samples, u.sampleRate));
  EXPECT_EQ(u32(b, 40), u.samples.size() * 2u);
  std::remove(path.c_str());
  EXPECT_FALSE(write_wav("/nonexistent-dir/x.wav", u));
}

TEST(Audio, SplitPcmIntoTimestampedChunks) {
  const SpeechUtterance u = say("split into chunks");
  const std::vector<PcmChunk> chunks = split_pcm(u, 0.1);
  ASSERT_GT(chunks.size(), 3u);
  std::vector<std::int16_t> joined;
  for (std::size_t i = 0; i < chunks.size(); ++i) {
    EXPECT_EQ(chunks[i].firstSample, joined.size());
    EXPECT_NEAR(chunks[i].start, 0.1 * static_cast<double>(i), 1e-4);
    EXPECT_LE(chunks[i].samples.size(), 2205u);
    joined.insert(joined.end(), chunks[i].samples.begin(), chunks[i].samples.end());
  }
  EXPECT_EQ(joined, u.samples);
  EXPECT_EQ(split_pcm(u, 0.0).size(), 1u);
  EXPECT_EQ(split_pcm(u, std::nan("")).size(), 1u);
  EXPECT_TRUE(split_pcm(SpeechUtterance{}, 0.1).empty());
}

}  // namespace
}  // namespace vagus::speech
