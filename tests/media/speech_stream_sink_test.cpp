// SpeechStreamSink driven as the daemon's clock thread drives it, with a real Realizer's
// speech: the chunks join into exactly the utterance, and an interruption stops the stream.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "vagus/media/audio_track.h"
#include "vagus/realizer.h"
#include "vagus/server/speech_stream_sink.h"

namespace {

constexpr double kTick = 1.0 / 60.0;
constexpr const char* kNs = "xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\"";

struct Collected {
  std::vector<vagus::server::SpeechChunk> chunks;
  vagus::server::SpeechStreamSink::Callback callback() {
    return [this](const vagus::server::SpeechChunk& c) { chunks.push_back(c); };
  }
};

// Steps a realizer like the daemon does (step, speech, tick) from `from` to `to`.
void run(vagus::Realizer& r, vagus::server::SpeechStreamSink& sink, vagus::media::AudioTrack& ref,
         double from, double to) {
  for (double t = from; t <= to + 1e-9; t += kTick) {
    r.step(t);
    auto u = r.speech_audio();
    sink.speech(t, u);
    ref.observe(t, u);
    sink.tick(t, r.state());
  }
}

}  // namespace

TEST(SpeechStreamSink, ChunksJoinIntoTheHeardSpeechWithoutGapsOrSilence) {
  vagus::Realizer r;
  Collected got;
  vagus::server::SpeechStreamSink sink(got.callback());
  vagus::media::AudioTrack ref;
  sink.tick(0.0, r.state());
  r.perform(std::string("<bml ") + kNs +
                " id=\"b\"><speech id=\"s\" start=\"0.5\"><text>Streaming speech to a listener.</text></speech></bml>",
            1, 0.0);
  run(r, sink, ref, kTick, 5.0);
  ASSERT_FALSE(got.chunks.empty());
  ASSERT_FALSE(ref.empty());
  const int rate = got.chunks.front().sampleRate;
  EXPECT_EQ(rate, ref.sample_rate());
  // No chunk before the speech starts (silence is not sent), and chunks are contiguous.
  EXPECT_GE(got.chunks.front().start, 0.5 - kTick);
  for (std::size_t i = 1; i < got.chunks.size(); ++i) {
    const auto& prev = got.chunks[i - 1];
    const double prevEnd = prev.start + static_cast<double>(prev.samples.size()) / rate;
    EXPECT_GE(got.chunks[i].start + 0.5 / rate, prevEnd);
  }
  // Sample for sample what the track heard, at every chunk's place.
  for (const auto& c : got.chunks) {
    auto expect = ref.mix(c.start, c.start + static_cast<double>(c.samples.size()) / rate, rate);
    ASSERT_EQ(expect.size(), c.samples.size());
    EXPECT_EQ(expect, c.samples);
  }
}

TEST(SpeechStreamSink, AnInterruptionStopsTheStreamAtTheCut) {
  vagus::Realizer r;
  Collected got;
  vagus::server::SpeechStreamSink sink(got.callback());
  vagus::media::AudioTrack ref;
  sink.tick(0.0, r.state());
  r.perform(std::string("<bml ") + kNs +
                " id=\"long\"><speech id=\"s\"><text>This is a rather long sentence that will "
                "not be finished because another block replaces it.</text></speech></bml>",
            1, 0.0);
  run(r, sink, ref, kTick, 1.0);
  const double cut = 1.0 + kTick;
  r.perform(std::string("<bml ") + kNs + " id=\"stop\" composition=\"REPLACE\"/>", 1, cut);
  run(r, sink, ref, cut, 6.0);
  ASSERT_FALSE(got.chunks.empty());
  const int rate = got.chunks.front().sampleRate;
  for (const auto& c : got.chunks) {
    const double end = c.start + static_cast<double>(c.samples.size()) / rate;
    EXPECT_LE(end, cut + kTick + 1e-6) << "audio after the interruption";
  }
}
