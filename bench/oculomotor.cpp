// Per-tick cost of the oculomotor system (gaze, fixation, blinks, head), at 60 ticks per
// simulated second. The budget is 20 us per tick for the whole update.
#include <benchmark/benchmark.h>

#include <cmath>

#include "vagus/oculomotor.h"

namespace {

using vagus::ChannelTargets;
using vagus::FaceState;
using vagus::GazeInfluence;
using vagus::GazeRequest;
using vagus::HeadGesture;
using vagus::HeadLexeme;
using vagus::Oculomotor;
using vagus::OculomotorOptions;

constexpr double kTick = 1.0 / 60.0;

HeadGesture gesture(HeadLexeme lexeme, int n, double start) {
  const double p = vagus::head_gesture_default_period(lexeme);
  HeadGesture g;
  g.lexeme = lexeme;
  g.amount = 0.7f;
  g.repetition = n;
  g.start = g.ready = start;
  g.strokeStart = start + 0.1;
  g.stroke = g.strokeStart + 0.5 * p;
  g.strokeEnd = g.stroke + (n - 0.5) * p;
  g.relax = g.strokeEnd + 0.1;
  g.end = g.relax + 0.2;
  return g;
}

// One iteration is one tick: the Time/CPU columns are the cost per tick.
void report(benchmark::State& state) { state.SetItemsProcessed(state.iterations()); }

// Fixating one target: drift, microsaccades and spontaneous blinks only.
void BM_StepFixation(benchmark::State& state) {
  Oculomotor eyes(OculomotorOptions{});
  ChannelTargets targets;
  GazeRequest g;
  g.target = {0.1f, 0.05f, 1.2f};
  targets.gaze = g;
  FaceState face;
  double t = 0.0;
  for (auto _ : state) {
    eyes.step(t, targets, face);
    benchmark::DoNotOptimize(face.leftEye);
    t += kTick;
  }
  report(state);
}
BENCHMARK(BM_StepFixation);

// A conversation: a gaze shift every second (influences EYES, HEAD, NECK in turn), gaze
// aversion (fixation 70 %), a nod and a shake running, blinks at the conversation rate.
void BM_StepConversation(benchmark::State& state) {
  OculomotorOptions o;
  o.fixationPercentage = 0.7f;
  o.blinkRatePerMinute = vagus::kBlinkRateConversation;
  Oculomotor eyes(o);
  ChannelTargets targets;
  FaceState face;
  double t = 0.0;
  long tick = 0;
  for (auto _ : state) {
    if (tick % 60 == 0) {
      const long k = tick / 60;
      GazeRequest g;
      g.target = {0.4f * static_cast<float>(std::sin(0.7 * k)), 0.1f * static_cast<float>(k % 3), 1.0f};
      g.influence = static_cast<GazeInfluence>(k % 3);
      g.start = t;
      g.ready = t + vagus::predict_gaze_shift_duration(20.0f, g.influence, o);
      targets.gaze = g;
      targets.headGestures = {gesture(HeadLexeme::Nod, 2, t), gesture(HeadLexeme::Shake, 3, t + 0.2)};
    }
    eyes.step(t, targets, face);
    benchmark::DoNotOptimize(face.head);
    t += kTick;
    ++tick;
  }
  report(state);
}
BENCHMARK(BM_StepConversation);

// Worst case for head gestures: 8 gestures of kMaxHeadRepetitions repetitions at once.
void BM_StepManyGestures(benchmark::State& state) {
  Oculomotor eyes(OculomotorOptions{});
  ChannelTargets targets;
  auto layout = [&](double start) {
    targets.headGestures.clear();
    for (int i = 0; i < 8; ++i)
      targets.headGestures.push_back(
          gesture(static_cast<HeadLexeme>(i % 3), vagus::kMaxHeadRepetitions, start));
  };
  layout(0.0);
  FaceState face;
  double t = 0.0;
  for (auto _ : state) {
    eyes.step(t, targets, face);
    benchmark::DoNotOptimize(face.head);
    t += kTick;
    if (t > targets.headGestures[0].end) layout(t);  // always inside the gestures
  }
  report(state);
}
BENCHMARK(BM_StepManyGestures);

}  // namespace

BENCHMARK_MAIN();
