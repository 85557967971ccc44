// Cost of the expression layer per tick: clip sampling (shipped clips and a dense synthetic
// one), Bezier evaluation, appraisal expansion, bundle evaluation, and the authoring paths
// (reading a clip, finishing a recording).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "vagus/appraisal.h"
#include "vagus/clip.h"
#include "vagus/realizer.h"
#include "vagus/expressions.h"

namespace {

using namespace vagus;

const ClipLibrary& clips() {
  static const ClipLibrary library = ClipLibrary::with_builtin();
  return library;
}

const Clip& shipped(const char* name) {
  const Clip* clip = clips().find(name);
  if (clip == nullptr) {
    std::fprintf(stderr, "bench_expressions: clip %s not found (VAGUS_DATA?)\n", name);
    std::exit(1);
  }
  return *clip;
}

// 30 AU tracks (the paper's 30 main AUs) with a key every 100 ms over 60 s, Bezier.
Clip dense_clip() {
  Clip clip;
  clip.name = "dense";
  for (int track = 0; track < 30; ++track) {
    ClipTrack t;
    t.kind = TrackKind::ActionUnit;
    t.au = track + 1;
    for (int k = 0; k < 600; ++k) {
      t.keys.push_back({k * 0.1, static_cast<float>(0.5 + 0.5 * std::sin(k * 0.3 + track)),
                        Interpolation::Bezier, BezierHandle{-0.03, 0.01}, BezierHandle{0.04, -0.02}});
    }
    // No handle where no Bezier segment uses it (the reader would warn about those).
    t.keys.front().in.reset();
    t.keys.back().out.reset();
    clip.tracks.push_back(std::move(t));
  }
  return clip;
}

void BM_SampleShippedClip(benchmark::State& state, const char* name) {
  const Clip& clip = shipped(name);
  const double duration = clip.duration();
  double t = 0.0;
  for (auto _ : state) {
    ClipSample s = clip.sample(t, 0.8f);
    benchmark::DoNotOptimize(s);
    t += 1.0 / 60.0;
    if (t > duration) t = 0.0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_CAPTURE(BM_SampleShippedClip, surprised_look, "surprised_look");
BENCHMARK_CAPTURE(BM_SampleShippedClip, embarrassed, "embarrassed");

void BM_SampleDenseClip(benchmark::State& state) {
  const Clip clip = dense_clip();
  double t = 0.0;
  for (auto _ : state) {
    ClipSample s = clip.sample(t, 1.0f);
    benchmark::DoNotOptimize(s);
    t += 1.0 / 60.0;
    if (t > 60.0) t = 0.0;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["tracks"] = 30;
}
BENCHMARK(BM_SampleDenseClip);

void BM_BezierValue(benchmark::State& state) {
  const Clip clip = dense_clip();
  const ClipTrack& track = clip.tracks[0];
  double t = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(track.value_at(t));
    t += 0.0137;
    if (t > 60.0) t = 0.0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BezierValue);

void BM_ExpandAppraisal(benchmark::State& state) {
  const AppraisalTable::Loaded loaded = AppraisalTable::builtin();
  if (!loaded.table) {
    state.SkipWithError("appraisal table not found");
    return;
  }
  bml::Behaviour b;
  b.id = "a1";
  b.type = bml::BehaviourType::Appraisal;
  b.attributes = {{"novelty", "0.8"},        {"pleasantness", "-0.6"},
                  {"goalConduciveness", "-0.5"}, {"copingPotential", "-0.7"},
                  {"normCompatibility", "-0.4"}};
  std::size_t produced = 0;
  for (auto _ : state) {
    AppraisalExpansion e = expand_appraisal(b, *loaded.table);
    produced = e.behaviours.size();
    benchmark::DoNotOptimize(e);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["behaviours"] = static_cast<double>(produced);
}
BENCHMARK(BM_ExpandAppraisal);

void BM_EvaluateBundle(benchmark::State& state) {
  const ExpressionLibrary library = ExpressionLibrary::with_builtin();
  for (auto _ : state) {
    auto v = library.evaluate("fear", 0.7f, AnsMode::Consistent);
    benchmark::DoNotOptimize(v);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EvaluateBundle);

void BM_ReadClip(benchmark::State& state) {
  const std::string text = write_clip(dense_clip());
  for (auto _ : state) {
    ClipReadResult r = read_clip(text, "dense.json");
    benchmark::DoNotOptimize(r);
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(text.size()));
}
BENCHMARK(BM_ReadClip)->Unit(benchmark::kMillisecond);

// Ten seconds at 60 fps with 12 moving AUs, tones, head and gaze.
void BM_RecorderFinish(benchmark::State& state) {
  ClipRecorder recorder;
  for (int i = 0; i < 600; ++i) {
    FaceState s;
    s.time = i / 60.0;
    for (int au = 1; au <= 12; ++au) {
      s.actionUnits.set(au, Side::Both, static_cast<float>(0.5 + 0.5 * std::sin(s.time * au)));
    }
    s.sympathetic = static_cast<float>(50 + 40 * std::sin(s.time));
    s.head.yaw = static_cast<float>(0.2 * std::sin(s.time * 2));
    s.gazeTarget = Vec3f{static_cast<float>(0.1 * std::sin(s.time)), 0.0f, 1.0f};
    recorder.add(s);
  }
  std::size_t keys = 0;
  for (auto _ : state) {
    Clip clip = recorder.finish("take");
    keys = 0;
    for (const auto& t : clip.tracks) keys += t.keys.size();
    benchmark::DoNotOptimize(clip);
  }
  state.counters["frames"] = 600;
  state.counters["keys"] = static_cast<double>(keys);
}
BENCHMARK(BM_RecorderFinish)->Unit(benchmark::kMicrosecond);

// A minute of what the realizer really produces at 60 Hz (an emotion, gaze shifts, the eyes'
// own blinks, saccades, microsaccades and drift): finishing the take as a clip, eye tracks
// included, and the size of its file. What <?vagus clip stop?> costs vagusd.
void BM_RecorderFinishLive(benchmark::State& state) {
  RealizerOptions options;
  options.synthesizeSpeech = false;
  Realizer realizer(options);
  realizer.perform(R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:vg="urn:vagus:bml:1.0" id="b">
    <vg:target id="l" name="left" position="0.4 0.1 1.2" start="0"/>
    <vg:emotion id="joy" name="happiness" amount="0.7" start="1" attackPeak="2" relax="20" end="25"/>
    <gazeShift id="g1" target="left" start="5" end="5.3"/>
    <gazeShift id="g2" target="camera" start="15" end="15.3"/>
    <gazeShift id="g3" target="left" start="40" end="40.3"/>
  </bml>)", 1, 0.0);
  ClipRecorder recorder;
  for (int i = 0; i <= 60 * 60; ++i) {
    realizer.step(i / 60.0);
    recorder.add(realizer.state());
  }
  std::size_t keys = 0, bytes = 0, eyeKeys = 0;
  for (auto _ : state) {
    Clip clip = recorder.finish("take");
    keys = eyeKeys = 0;
    for (const auto& t : clip.tracks) {
      keys += t.keys.size();
      if (t.kind == TrackKind::Eye) eyeKeys += t.keys.size();
    }
    benchmark::DoNotOptimize(clip);
    state.PauseTiming();
    bytes = write_clip(clip).size();
    state.ResumeTiming();
  }
  state.counters["frames"] = static_cast<double>(recorder.frames());
  state.counters["keys"] = static_cast<double>(keys);
  state.counters["eye_keys"] = static_cast<double>(eyeKeys);
  state.counters["file_kB"] = static_cast<double>(bytes) / 1024.0;
}
BENCHMARK(BM_RecorderFinishLive)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
