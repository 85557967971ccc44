// Scheduler and Realizer speed: parse + schedule of a 10-behaviour block with cross-references
// (target: median <= 20 us) and one Realizer::step with 50 active behaviours (target <= 50 us);
// the same for the expression layer (appraisal expansion, clips, bundles); and a speech
// block from perform() to the first frame whose mouth moves (target < 100 ms).
#include <benchmark/benchmark.h>

#include <string>

#include "vagus/bml/ast.h"
#include "vagus/oculomotor.h"
#include "vagus/physiology.h"
#include "vagus/realizer.h"
#include "vagus/scheduler.h"
#include "vagus/speech.h"

namespace {

const std::string kTenBehaviours = R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0"
    xmlns:vg="urn:vagus:bml:1.0" xmlns:ext="http://www.bml-initiative.org/bml/coreextensions-1.0"
    id="bench" characterId="ict">
  <speech id="s1"><text>Well, <sync id="tm1"/> I did not expect <sync id="tm2"/> that at all.</text></speech>
  <gaze id="g1" target="camera" start="s1:start" end="s1:end"/>
  <head id="h1" lexeme="NOD" repetition="2" stroke="s1:tm1"/>
  <faceLexeme id="f1" lexeme="RAISE_BROWS" amount="0.7" attackPeak="s1:tm1" relax="s1:tm2"/>
  <ext:faceFacs id="f2" au="12" amount="0.6" start="f1:relax" end="s1:end+0.5"/>
  <vg:emotion id="e1" name="surprise" amount="0.8" ans="consistent" start="0.2"/>
  <vg:ans id="a1" sympathetic="70" start="e1:attackPeak" end="e1:end"/>
  <vg:effector id="x1" name="sweat" value="0.4" start="a1:start" end="a1:end+1"/>
  <vg:tears id="t1" frequency="0.3" start="h1:end"/>
  <faceShift id="fs1" lexeme="RAISE_MOUTH_CORNERS" amount="0.3" start="f2:end"/>
  <constraint id="c1"><synchronize><sync ref="h1:stroke:2"/><sync ref="e1:attackPeak"/></synchronize></constraint>
</bml>)";

void BM_ParseAndSchedule10(benchmark::State& state) {
  for (auto _ : state) {
    vagus::bml::ParseResult p = vagus::bml::parse_block(kTenBehaviours);
    vagus::ScheduleContext ctx;
    ctx.blockStart = 1.0;
    vagus::ScheduleResult r = vagus::schedule_block(*p.block, ctx);
    benchmark::DoNotOptimize(r.block.end);
  }
}
BENCHMARK(BM_ParseAndSchedule10)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

// The expression layer: an appraisal of five checks (expanded into ~30 behaviours), a clip
// and two bundles, against the built-in data read once.
const std::string kExpressions = R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0"
    xmlns:vg="urn:vagus:bml:1.0" id="expr">
  <vg:appraisal id="ap" novelty="0.8" pleasantness="-0.6" goalConduciveness="-0.5"
                copingPotential="-0.7" normCompatibility="-0.3"/>
  <vg:animation id="an" name="surprised_look" speed="1.5" start="ap:relax"/>
  <vg:emotion id="e1" name="fear" amount="0.6" start="an:end"/>
  <faceLexeme id="f1" lexeme="vg:happiness" amount="0.4" start="e1:end"/>
  <gaze id="g1" target="camera" start="ap:start"/>
</bml>)";

void BM_ParseAndScheduleExpressions(benchmark::State& state) {
  for (auto _ : state) {
    vagus::bml::ParseResult p = vagus::bml::parse_block(kExpressions);
    vagus::ScheduleContext ctx;
    ctx.blockStart = 1.0;
    vagus::ScheduleResult r = vagus::schedule_block(*p.block, ctx);
    benchmark::DoNotOptimize(r.block.end);
  }
  vagus::bml::ParseResult p = vagus::bml::parse_block(kExpressions);
  state.counters["behaviours"] =
      static_cast<double>(vagus::schedule_block(*p.block, {}).block.behaviours.size());
}
BENCHMARK(BM_ParseAndScheduleExpressions)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_Schedule10(benchmark::State& state) {
  vagus::bml::ParseResult p = vagus::bml::parse_block(kTenBehaviours);
  for (auto _ : state) {
    vagus::ScheduleContext ctx;
    ctx.blockStart = 1.0;
    vagus::ScheduleResult r = vagus::schedule_block(*p.block, ctx);
    benchmark::DoNotOptimize(r.block.end);
  }
}
BENCHMARK(BM_Schedule10)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

// 50 behaviours of every face/ANS kind, all running for the whole measurement. With `tones`
// false the emotions carry no tones and vg:ans is replaced by faceFacs, so that physiology
// stays at rest (no sweat droplets to simulate) and the timeline's own cost shows.
std::string fifty_behaviours(bool tones = true) {
  std::string body;
  const char* toneKinds[] = {
      R"(<ext:faceFacs id="b%d" au="%d" amount="0.5" start="0" end="100000"/>)",
      R"(<faceLexeme id="b%d" lexeme="RAISE_BROWS" amount="0.%d" start="0" end="100000"/>)",
      R"(<vg:emotion id="b%d" name="fear" amount="0.%d" ans="consistent" start="0" end="100000"/>)",
      R"(<vg:ans id="b%d" sympathetic="%d" start="0" end="100000"/>)",
      R"(<head id="b%d" lexeme="NOD" repetition="%d" start="0" end="100000"/>)",
  };
  const char* quietKinds[] = {
      R"(<ext:faceFacs id="b%d" au="%d" amount="0.5" start="0" end="100000"/>)",
      R"(<faceLexeme id="b%d" lexeme="RAISE_BROWS" amount="0.%d" start="0" end="100000"/>)",
      R"(<vg:emotion id="b%d" name="fear" amount="0.%d" ans="none" start="0" end="100000"/>)",
      R"(<ext:faceFacs id="b%d" au="2%d" amount="0.4" start="0" end="100000"/>)",
      R"(<head id="b%d" lexeme="NOD" repetition="%d" start="0" end="100000"/>)",
  };
  const char* const* kinds = tones ? toneKinds : quietKinds;
  for (int i = 0; i < 50; ++i) {
    char buf[256];
    std::snprintf(buf, sizeof buf, kinds[i % 5], i, 1 + i % 9);
    body += buf;
  }
  body += R"(<gaze id="g" target="camera" start="0" end="100000"/>)";
  return "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" xmlns:vg=\"urn:vagus:bml:1.0\" "
         "xmlns:ext=\"http://www.bml-initiative.org/bml/coreextensions-1.0\" id=\"load\">" +
         body + "</bml>";
}

// Steps at 60 Hz, one step per iteration, from what `r` holds at time 0.
void step_at_60hz(benchmark::State& state, vagus::Realizer& r) {
  double t = 0.0;
  r.step(t);
  r.take_feedback();
  for (auto _ : state) {
    t += 1.0 / 60.0;
    r.step(t);
    benchmark::DoNotOptimize(r.state().actionUnits.left[12]);
  }
  state.counters["active_blocks"] = static_cast<double>(r.active_blocks());
}

void step_bench(benchmark::State& state, bool instant, bool tones = true) {
  vagus::RealizerOptions o;
  o.instantPhysiology = instant;
  vagus::Realizer r(o);
  r.perform(fifty_behaviours(tones), 1, 0.0);
  step_at_60hz(state, r);
}

// The hostile client of bench_load: many blocks of one endless wait each (a quarter of
// max-active-blocks per client, another quarter for the clients that have left), stepped as
// the daemon steps them between everyone else's feedback.
void BM_StepEndlessWaits(benchmark::State& state) {
  vagus::Realizer r;
  const int blocks = static_cast<int>(state.range(0));
  for (int i = 0; i < blocks; ++i)
    r.perform("<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"forever" +
                  std::to_string(i) + "\"><wait id=\"w\" end=\"1000000\"/></bml>",
              1, 0.0);
  step_at_60hz(state, r);
}
BENCHMARK(BM_StepEndlessWaits)
    ->Arg(0)
    ->Arg(256)
    ->Arg(512)
    ->Unit(benchmark::kMicrosecond)
    ->Repetitions(3)
    ->ReportAggregatesOnly(true);

void BM_Step50Active(benchmark::State& state) { step_bench(state, false); }
BENCHMARK(BM_Step50Active)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_Step50ActiveInstantPhysiology(benchmark::State& state) { step_bench(state, true); }
BENCHMARK(BM_Step50ActiveInstantPhysiology)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_Step50ActiveQuietPhysiology(benchmark::State& state) { step_bench(state, false, false); }

// 50 behaviours of which 10 are clips (sampled every tick, Bezier tracks included) and 10
// emotion bundles, physiology at rest as in the quiet variant.
void BM_Step50WithClips(benchmark::State& state) {
  std::string body;
  const char* kinds[] = {
      R"(<vg:animation id="b%d" name="surprised_look" repeat="1000" amount="0.%d" start="0"/>)",
      R"(<vg:emotion id="b%d" name="sadness" amount="0.%d" ans="none" start="0" end="100000"/>)",
      R"(<ext:faceFacs id="b%d" au="%d" amount="0.5" start="0" end="100000"/>)",
      R"(<vg:animation id="b%d" name="nod_smile" repeat="1000" amount="0.%d" start="0"/>)",
      R"(<head id="b%d" lexeme="NOD" repetition="%d" start="0" end="100000"/>)",
  };
  for (int i = 0; i < 50; ++i) {
    char buf[256];
    std::snprintf(buf, sizeof buf, kinds[i % 5], i, 1 + i % 9);
    body += buf;
  }
  vagus::Realizer r;
  r.perform("<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" xmlns:vg=\"urn:vagus:bml:1.0\" "
            "xmlns:ext=\"http://www.bml-initiative.org/bml/coreextensions-1.0\" id=\"clips\">" +
                body + "</bml>",
            1, 0.0);
  double t = 0.0;
  r.step(t);
  r.take_feedback();
  for (auto _ : state) {
    t += 1.0 / 60.0;
    r.step(t);
    benchmark::DoNotOptimize(r.state().actionUnits.left[1]);
  }
  state.counters["active_blocks"] = static_cast<double>(r.active_blocks());
}
BENCHMARK(BM_Step50WithClips)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_Step50ActiveQuietPhysiology)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

// The same step without the timeline: only the oculomotor system and physiology, fed the
// targets the 50 behaviours produce. Realizer::step minus this is the scheduler's own share.
void BM_BodyOnly50(benchmark::State& state) {
  vagus::Realizer r;
  r.perform(fifty_behaviours(), 1, 0.0);
  r.step(1.0);
  const vagus::ChannelTargets targets = r.channel_targets();
  vagus::Oculomotor eyes;
  vagus::Physiology body;
  vagus::FaceState face;
  double t = 0.0;
  for (auto _ : state) {
    t += 1.0 / 60.0;
    face.actionUnits = targets.actionUnits;
    eyes.step(t, targets, face);
    body.step(t, targets, face);
    benchmark::DoNotOptimize(face.effectors.pupil);
  }
}
BENCHMARK(BM_BodyOnly50)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

// A speech block from perform() (parse, schedule, fresh espeak-ng synthesis: the cache is
// cleared every iteration) to the first 60 Hz step whose mouth has opened: the compute
// latency before a renderer can show the lips moving. The timeline seconds until the first
// speech sound are not compute and are reported as the counter first_sound_ms.
void BM_SpeechPerformToFirstMouth(benchmark::State& state) {
  vagus::Realizer r;
  double t = 0.0;
  int n = 0;
  double steps = 0.0, firstSound = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    vagus::speech::SpeechSynthesizer::clear_cache();
    const std::string xml =
        "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"say" +
        std::to_string(++n) +
        "\" composition=\"REPLACE\"><speech id=\"s\"><text>Hello, I am glad to <sync id=\"m\"/> "
        "see you again today.</text></speech></bml>";
    t += 10.0;
    state.ResumeTiming();
    r.perform(xml, 1, t);
    double at = t;
    int k = 0;
    do {
      at = t + k / 60.0;
      r.step(at);
    } while (r.state().actionUnits.get(25) < 0.05f && ++k < 120);
    benchmark::DoNotOptimize(r.state().actionUnits.left[25]);
    state.PauseTiming();
    steps += k + 1;
    firstSound += (at - t) * 1000.0;
    r.take_feedback();
    state.ResumeTiming();
  }
  state.counters["steps_to_mouth"] = steps / static_cast<double>(state.iterations());
  state.counters["first_sound_ms"] = firstSound / static_cast<double>(state.iterations());
}
BENCHMARK(BM_SpeechPerformToFirstMouth)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

// One 60 Hz step while a synthesised speech is running (mouth sampled and blended): a long
// utterance, performed again (REPLACE, cached synthesis, untimed) before it ends.
void BM_StepWithSpeech(benchmark::State& state) {
  std::string words;
  for (int i = 0; i < 40; ++i) words += "and then we spoke about the weather ";
  vagus::Realizer r;
  int n = 0;
  double t = 0.0, until = 0.0;
  auto say = [&]() {
    r.perform("<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"talk" +
                  std::to_string(++n) + "\" composition=\"REPLACE\"><speech id=\"s\"><text>" +
                  words + "</text></speech></bml>",
              1, t);
    until = t + r.speech_audio().front().utterance->duration - 0.5;
    r.take_feedback();
  };
  say();
  for (auto _ : state) {
    t += 1.0 / 60.0;
    if (t > until) {
      state.PauseTiming();
      say();
      state.ResumeTiming();
    }
    r.step(t);
    benchmark::DoNotOptimize(r.state().actionUnits.left[25]);
  }
  state.counters["speech_s"] = r.speech_audio().front().utterance->duration;
}
BENCHMARK(BM_StepWithSpeech)->Unit(benchmark::kMicrosecond)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
