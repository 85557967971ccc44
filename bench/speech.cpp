// Speech latency: request -> first audio sample, -> complete utterance (words, phonemes, marks,
// visemes) -> first mouth pose, for a 10-word sentence; and the cost of sampling the mouth.
// Target for first audio and first mouth movement: < 100 ms. Fresh synthesis every iteration
// (the utterance cache is cleared outside the timed region).
#include <benchmark/benchmark.h>

#include <chrono>

#include "vagus/speech.h"

namespace {

using Clock = std::chrono::steady_clock;
using vagus::speech::SpeechRequest;
using vagus::speech::SpeechSynthesizer;

SpeechRequest ten_words() {
  SpeechRequest r;
  r.tokens = vagus::speech::tokens_from_text(
      "the old fisherman #s1 told us a story about the sea");
  return r;
}

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void BM_SpeechTenWords(benchmark::State& state) {
  SpeechSynthesizer synth;
  const SpeechRequest request = ten_words();
  double firstAudio = 0.0, complete = 0.0, firstMouth = 0.0, audioSeconds = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    SpeechSynthesizer::clear_cache();
    state.ResumeTiming();
    const auto t0 = Clock::now();
    double first = -1.0;
    const auto u = synth.synthesize(request, [&](const vagus::speech::PcmChunk&) {
      if (first < 0.0) first = ms_since(t0);
    });
    const double done = ms_since(t0);
    // The first mouth pose needs the phoneme timing, i.e. the complete utterance.
    const auto pose = vagus::speech::sample_mouth(u, u.words.empty() ? 0.0 : u.words[0].start);
    benchmark::DoNotOptimize(pose);
    firstMouth += ms_since(t0);
    firstAudio += first;
    complete += done;
    audioSeconds += u.duration;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["first_audio_ms"] = firstAudio / n;
  state.counters["complete_ms"] = complete / n;
  state.counters["first_mouth_ms"] = firstMouth / n;
  state.counters["audio_s"] = audioSeconds / n;
  state.counters["realtime_x"] = audioSeconds / (complete / 1000.0);
}
BENCHMARK(BM_SpeechTenWords)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_SpeechCached(benchmark::State& state) {
  SpeechSynthesizer synth;
  const SpeechRequest request = ten_words();
  synth.synthesize(request);
  for (auto _ : state) benchmark::DoNotOptimize(synth.synthesize(request));
}
BENCHMARK(BM_SpeechCached)->Unit(benchmark::kMicrosecond);

void BM_SampleMouth(benchmark::State& state) {
  const auto u = SpeechSynthesizer().synthesize(ten_words());
  double t = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(vagus::speech::sample_mouth(u, t));
    t += 1.0 / 60.0;
    if (t > u.duration) t = 0.0;
  }
}
BENCHMARK(BM_SampleMouth)->Unit(benchmark::kMicrosecond);

void BM_SampleMouthArkit(benchmark::State& state) {
  const auto u = SpeechSynthesizer().synthesize(ten_words());
  double t = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(vagus::speech::sample_mouth_arkit(u, t));
    t += 1.0 / 60.0;
    if (t > u.duration) t = 0.0;
  }
}
BENCHMARK(BM_SampleMouthArkit)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
