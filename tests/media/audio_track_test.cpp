// AudioTrack: segments from repeated observations of the realizer's speech list, mixing,
// interruption cut-off, and the same with a real Realizer interrupted by REPLACE.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "media_test_support.h"
#include "vagus/media/audio_track.h"
#include "vagus/realizer.h"
#include "vagus/speech.h"

namespace vagus::media {
namespace {

using test::constant_utterance;
using test::listed;

constexpr int kRate = 22050;

TEST(AudioTrack, AnUtteranceThatPlaysToItsEndIsMixedWhole) {
  auto u = constant_utterance(0.5, 1000);
  AudioTrack track;
  track.observe(0.0, {listed(u, 0.25)});
  track.observe(0.5, {listed(u, 0.25)});
  track.observe(0.8, {});  // ended after its natural end (0.75): not an interruption
  ASSERT_EQ(track.segments().size(), 1u);
  const AudioSegment& s = track.segments()[0];
  EXPECT_FALSE(s.open);
  EXPECT_FALSE(s.interrupted);
  EXPECT_DOUBLE_EQ(s.end, 0.75);

  const auto pcm = track.mix(0.0, 1.0, kRate);
  ASSERT_EQ(pcm.size(), static_cast<std::size_t>(kRate));
  const auto first = static_cast<std::size_t>(0.25 * kRate + 0.5);
  const std::size_t count = u->samples.size();
  for (std::size_t i = 0; i < pcm.size(); ++i)
    ASSERT_EQ(pcm[i], (i >= first && i < first + count) ? 1000 : 0) << "sample " << i;
}

TEST(AudioTrack, AnInterruptedUtteranceIsSilentFromTheInterruptionOn) {
  auto u = constant_utterance(2.0, 1200);
  AudioTrack track;
  track.observe(0.0, {listed(u, 0.0)});
  track.observe(0.4, {listed(u, 0.0)});
  track.observe(0.6, {});  // vanished before 2.0: cut at 0.6
  ASSERT_EQ(track.segments().size(), 1u);
  EXPECT_TRUE(track.segments()[0].interrupted);
  EXPECT_DOUBLE_EQ(track.segments()[0].end, 0.6);

  const auto pcm = track.mix(0.0, 2.0, kRate);
  const auto cut = static_cast<std::size_t>(0.6 * kRate);
  for (std::size_t i = 0; i < cut; ++i) ASSERT_EQ(pcm[i], 1200) << i;
  for (std::size_t i = cut; i < pcm.size(); ++i) ASSERT_EQ(pcm[i], 0) << i;
}

TEST(AudioTrack, AnUtteranceRemovedBeforeItStartedIsSilent) {
  auto u = constant_utterance(1.0, 900);
  AudioTrack track;
  track.observe(0.0, {listed(u, 1.0)});  // scheduled for t = 1
  track.observe(0.5, {});                // replaced at 0.5: never heard, so not kept
  EXPECT_TRUE(track.segments().empty());
  for (std::int16_t s : track.mix(0.0, 3.0, kRate)) ASSERT_EQ(s, 0);
}

TEST(AudioTrack, OverlapsAreSummedAndClipped) {
  auto a = constant_utterance(1.0, 1000);
  auto b = constant_utterance(1.0, 2500);
  auto loud = constant_utterance(1.0, 30000);
  AudioTrack track;
  track.observe(0.0, {listed(a, 0.0, "b1"), listed(b, 0.5, "b2"), listed(loud, 2.0, "b3"),
                      listed(loud, 2.0, "b4")});
  const auto pcm = track.mix(0.0, 3.0, kRate);
  EXPECT_EQ(pcm[static_cast<std::size_t>(0.25 * kRate)], 1000);
  EXPECT_EQ(pcm[static_cast<std::size_t>(0.75 * kRate)], 3500);
  EXPECT_EQ(pcm[static_cast<std::size_t>(1.25 * kRate)], 2500);
  EXPECT_EQ(pcm[static_cast<std::size_t>(2.5 * kRate)], 32767);  // 60000 clipped

  auto negative = constant_utterance(1.0, -30000);
  AudioTrack low;
  low.observe(0.0, {listed(negative, 0.0, "b1"), listed(negative, 0.0, "b2")});
  EXPECT_EQ(low.mix(0.0, 1.0, kRate)[100], -32768);
}

TEST(AudioTrack, MixWindowsStartAnywhereOnTheTimeline) {
  auto u = constant_utterance(1.0, 700);
  AudioTrack track;
  track.observe(0.0, {listed(u, 1.0)});
  // [1.5, 2.5): the second half of the utterance, then silence.
  const auto pcm = track.mix(1.5, 2.5, kRate);
  ASSERT_EQ(pcm.size(), static_cast<std::size_t>(kRate));
  EXPECT_EQ(pcm[0], 700);
  EXPECT_EQ(pcm[kRate / 2 - 2], 700);
  EXPECT_EQ(pcm[kRate / 2 + 2], 0);
  EXPECT_TRUE(track.mix(2.0, 2.0, kRate).empty());
  EXPECT_TRUE(track.mix(2.0, 1.0, kRate).empty());
}

TEST(AudioTrack, OtherRatesAreResampled) {
  auto u = constant_utterance(1.0, 1000);
  AudioTrack track;
  track.observe(0.0, {listed(u, 0.0)});
  const auto pcm = track.mix(0.0, 1.0, 44100);
  ASSERT_EQ(pcm.size(), 44100u);
  EXPECT_EQ(pcm[1000], 1000);
  EXPECT_EQ(pcm[44000], 1000);
  EXPECT_EQ(track.sample_rate(), kRate);
  EXPECT_EQ(AudioTrack{}.sample_rate(), kDefaultAudioRate);
  // A ramp stays a ramp at twice the rate (linear interpolation).
  auto ramp = std::make_shared<speech::SpeechUtterance>();
  ramp->sampleRate = kRate;
  for (int i = 0; i < 1000; ++i) ramp->samples.push_back(static_cast<std::int16_t>(i * 10));
  AudioTrack r;
  r.observe(0.0, {listed(ramp, 0.0)});
  const auto up = r.mix(0.0, 1000.0 / kRate, 2 * kRate);
  EXPECT_EQ(up[200], 1000);
  EXPECT_EQ(up[201], 1005);
}

TEST(AudioTrack, TheSameUtteranceLaterIsANewSegment) {
  auto u = constant_utterance(0.2, 500);
  AudioTrack track;
  track.observe(0.0, {listed(u, 0.0)});
  track.observe(0.3, {});
  track.observe(1.0, {listed(u, 1.0)});  // same ids and samples (synthesiser cache), new start
  track.observe(1.1, {listed(u, 1.0)});
  ASSERT_EQ(track.segments().size(), 2u);
  EXPECT_FALSE(track.segments()[0].open);
  EXPECT_TRUE(track.segments()[1].open);
  track.forget_before(0.5);
  ASSERT_EQ(track.segments().size(), 1u);
  EXPECT_DOUBLE_EQ(track.segments()[0].start, 1.0);
  track.close_all(1.1);
  EXPECT_TRUE(track.segments()[0].interrupted);
  EXPECT_DOUBLE_EQ(track.segments()[0].end, 1.1);
}

// A speech scheduled far ahead and ended before it begins is never heard: its audio is not
// kept until its start time (vagusd's speech stream would hold every such PCM).
TEST(AudioTrack, SpeechCutBeforeItBeginsIsForgotten) {
  auto later = constant_utterance(2.0, 700);
  auto now = constant_utterance(1.0, 300);
  AudioTrack track;
  track.observe(0.0, {listed(now, 0.0, "a"), listed(later, 1000000.0, "b")});
  ASSERT_EQ(track.segments().size(), 2u);
  track.observe(0.5, {listed(now, 0.0, "a")});
  ASSERT_EQ(track.segments().size(), 1u);
  EXPECT_EQ(track.segments()[0].block, "a");
  EXPECT_EQ(later.use_count(), 1) << "the unheard speech's audio is still held";
  // One cut at its very start is as unheard; one cut after it began is kept.
  track.observe(0.6, {listed(now, 0.0, "a"), listed(later, 0.6, "c")});
  track.observe(0.6, {listed(now, 0.0, "a")});
  EXPECT_EQ(track.segments().size(), 1u);
  track.observe(0.7, {});
  ASSERT_EQ(track.segments().size(), 1u);
  EXPECT_TRUE(track.segments()[0].interrupted);
  EXPECT_DOUBLE_EQ(track.segments()[0].end, 0.7);
}

TEST(AudioTrack, TimeNeverRunsBackwards) {
  auto u = constant_utterance(1.0, 500);
  AudioTrack track;
  track.observe(0.5, {listed(u, 0.0)});
  track.observe(0.2, {});  // an earlier time is the latest seen: cut at 0.5, not 0.2
  EXPECT_DOUBLE_EQ(track.segments()[0].end, 0.5);
}

TEST(AudioTrack, TheSameObservationsGiveTheSameMix) {
  auto run = [] {
    auto a = constant_utterance(0.7, 800);
    auto b = constant_utterance(0.4, -300);
    AudioTrack t;
    t.observe(0.0, {listed(a, 0.1, "x"), listed(b, 0.3, "y")});
    t.observe(0.45, {listed(b, 0.3, "y")});
    return t.mix(0.0, 1.0, kRate);
  };
  EXPECT_EQ(run(), run());
}

// ---- With the real realizer and espeak-ng --------------------------------------------

std::string block(const std::string& id, const std::string& composition, const std::string& body) {
  return "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"" + id +
         "\" composition=\"" + composition + "\">" + body + "</bml>";
}

TEST(AudioTrack, SpeechReplacedMidwayIsSilentAfterTheReplacement) {
  speech::SpeechSynthesizer synth;
  if (!synth.available()) GTEST_SKIP() << "espeak-ng data not installed";
  Realizer realizer;
  realizer.perform(block("talk", "MERGE",
                         "<speech id=\"s1\"><text>This is a rather long sentence that will be "
                         "cut off before it can end.</text></speech>"),
                   1, 0.0);
  AudioTrack track;
  const double dt = 1.0 / 60.0;
  const double cut = 1.0;
  double t = 0.0;
  for (int k = 0; t < cut - 1e-9; ++k) {
    t = k * dt;
    realizer.step(t);
    track.observe(t, realizer.speech_audio());
  }
  ASSERT_EQ(track.segments().size(), 1u);
  const double natural = track.segments()[0].natural_end();
  ASSERT_GT(natural, cut + 0.5) << "the sentence should outlast the replacement";
  // A REPLACE block at `cut` interrupts the speech: the list no longer holds it.
  realizer.perform(block("quiet", "REPLACE", "<head id=\"h\" lexeme=\"NOD\"/>"), 1, cut);
  realizer.step(cut);
  track.observe(cut, realizer.speech_audio());
  ASSERT_EQ(track.segments().size(), 1u);
  const AudioSegment& s = track.segments()[0];
  EXPECT_TRUE(s.interrupted);
  EXPECT_NEAR(s.end, cut, 1e-9);

  const int rate = track.sample_rate();
  const auto pcm = track.mix(0.0, natural + 0.5, rate);
  const auto cutSample = static_cast<std::size_t>(std::ceil((cut - s.start) * rate));
  EXPECT_GT(test::rms(pcm, rate, 0.0, cut), 100.0) << "speech before the replacement";
  for (std::size_t i = cutSample; i < pcm.size(); ++i) ASSERT_EQ(pcm[i], 0) << "sample " << i;
  // Before the cut the mix is the utterance itself, sample for sample.
  const auto& source = s.utterance->samples;
  const auto startSample = static_cast<std::size_t>(std::ceil(s.start * rate - 1e-9));
  for (std::size_t i = startSample; i < cutSample; ++i)
    ASSERT_EQ(pcm[i], source[i - startSample]) << "sample " << i;
}

}  // namespace
}  // namespace vagus::media
