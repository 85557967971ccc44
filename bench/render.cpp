// Renderer speed: frame time (rig + upload + shadow + face pass + resolve + readback) with
// the ICT-FaceKit head and every effect on, at 640x480 .. 3840x2160, and the time from
// create() to the first frame with a cold and a warm Mesa shader cache.
// Wall-clock time (llvmpipe rasterises on its own threads). Prints fps per size.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <ctime>
#include <unistd.h>

#include <benchmark/benchmark.h>

#include "frame_timing.h"
#include "vagus/character_io.h"
#include "vagus/renderer.h"

namespace {

using vagus::bench::per_iteration;
using vagus::bench::process_cpu_ms;

std::shared_ptr<const vagus::Character> character() {
  static auto c = [] {
    std::string log;
    return std::make_shared<vagus::Character>(vagus::load_default_character(&log));
  }();
  return c;
}

// A state with every effect engaged: expression, flush, dilated pupils, red sclera, tear
// line, a full sweat/tear texture and a head turn.
vagus::FaceState busy_state(double t) {
  vagus::FaceState s;
  s.character = character()->name;
  s.time = t;
  s.actionUnits.set(6, vagus::Side::Both, 0.8f);
  s.actionUnits.set(12, vagus::Side::Both, 0.9f);
  s.actionUnits.set(26, vagus::Side::Both, 0.3f);
  s.effectors.skinTone = 0.8f;
  s.effectors.pupil = 0.7f;
  s.effectors.scleraRedness = 0.8f;
  s.effectors.sweat = 0.6f;
  s.effectors.tearLine = 0.7f;
  s.head.yaw = 0.15f * static_cast<float>(std::sin(t));
  s.sweatTear.width = s.sweatTear.height = 256;
  s.sweatTear.rg.assign(256 * 256 * 2, 0);
  for (std::size_t i = 0; i < 256 * 256; ++i) {
    s.sweatTear.rg[i * 2] = static_cast<std::uint8_t>((i * 7) % 97 < 5 ? 255 : 0);
    s.sweatTear.rg[i * 2 + 1] = static_cast<std::uint8_t>((i * 13) % 89 < 9 ? 200 : 0);
  }
  s.sweatTear.revision = static_cast<std::uint64_t>(t * 30.0);  // re-uploaded every frame
  return s;
}

// Arg 2 of the frame benchmarks: how the skin is shaded (vagus::SkinShading: 0 the default,
// deferred on llvmpipe; 1 forward; 2 deferred).
vagus::SkinShading skin_shading(const benchmark::State& state, int arg) {
  return static_cast<vagus::SkinShading>(std::clamp<std::int64_t>(state.range(arg), 0, 2));
}

std::string label(const vagus::Renderer& r) {
  return r.info().device + ", " + std::to_string(r.info().samples) + "x MSAA, " +
         (r.info().deferredSkin ? "deferred" : "forward") + " skin";
}

// Times draw() of the busy state (every effect on, the pose changing each frame).
void time_frames(benchmark::State& state, const vagus::RendererDesc& desc,
                 const std::string& labelSuffix = {}) {
  auto made = vagus::create_renderer(desc, character());
  if (!made.renderer) {
    state.SkipWithError(made.error.c_str());
    return;
  }
  double t = 0.0;
  made.renderer->draw(busy_state(t));  // first frame outside the timing
  const double cpu0 = process_cpu_ms();
  for (auto _ : state) {
    t += 1.0 / 30.0;
    vagus::Image f = made.renderer->draw(busy_state(t));
    benchmark::DoNotOptimize(f.rgba.data());
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                             benchmark::Counter::kIsRate);
  state.counters["cpu_ms"] = (process_cpu_ms() - cpu0) / per_iteration(state);
  state.SetLabel(label(*made.renderer) + labelSuffix);
}

void BM_Frame(benchmark::State& state) {
  vagus::RendererDesc desc;
  desc.width = static_cast<int>(state.range(0));
  desc.height = static_cast<int>(state.range(1));
  desc.skinShading = skin_shading(state, 2);
  time_frames(state, desc);
}
BENCHMARK(BM_Frame)
    ->Args({640, 480, 0})
    ->Args({640, 480, 1})
    ->Args({1280, 720, 0})
    ->Args({1280, 720, 1})
    ->Args({1920, 1080, 0})
    ->Args({3840, 2160, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

// The same at 1280x720 single-sampled with FXAA (vagus-render's stills), for comparison.
// The hair's cost: arg 2 the HairStyle (0 none, 1 short), arg 3 its shells (0: the default),
// against the bald head in the same run.
void BM_FrameHair(benchmark::State& state) {
  vagus::RendererDesc desc;
  desc.width = static_cast<int>(state.range(0));
  desc.height = static_cast<int>(state.range(1));
  desc.hair.style = static_cast<vagus::HairStyle>(state.range(2));
  desc.hair.shells = static_cast<int>(state.range(3));
  time_frames(state, desc, std::string(", hair ") + vagus::hair_style_name(desc.hair.style));
}
BENCHMARK(BM_FrameHair)
    ->Args({640, 480, 0, 0})
    ->Args({640, 480, 1, 8})
    ->Args({640, 480, 1, 0})
    ->Args({1280, 720, 0, 0})
    ->Args({1280, 720, 1, 0})
    ->Args({1920, 1080, 0, 0})
    ->Args({1920, 1080, 1, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

// Times a changing face (busy_state, a frame apart each iteration) after one untimed draw;
// counters fps and cpu_ms.
void time_busy_frames(benchmark::State& state, vagus::Renderer& renderer) {
  double t = 0.0;
  renderer.draw(busy_state(t));
  const double cpu0 = process_cpu_ms();
  for (auto _ : state) {
    t += 1.0 / 30.0;
    vagus::Image f = renderer.draw(busy_state(t));
    benchmark::DoNotOptimize(f.rgba.data());
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                             benchmark::Counter::kIsRate);
  state.counters["cpu_ms"] = (process_cpu_ms() - cpu0) / per_iteration(state);
}

void BM_FrameFxaa(benchmark::State& state) {
  vagus::RendererDesc desc;
  desc.width = 1280;
  desc.height = 720;
  desc.samples = 1;
  desc.fxaa = true;
  auto made = vagus::create_renderer(desc, character());
  if (!made.renderer) {
    state.SkipWithError(made.error.c_str());
    return;
  }
  time_busy_frames(state, *made.renderer);
  state.SetLabel(label(*made.renderer));
}
BENCHMARK(BM_FrameFxaa)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

// The live tier's coarse triangles (RendererDesc::coarseGeometry: the mouth interior, the
// shadow casters and the hair shells) against the whole meshes, vagusd's live frame (8 hair
// shells), a changing face with every effect on. Arg 2: 0 whole, 1 coarse (the default).
void BM_FrameCoarse(benchmark::State& state) {
  vagus::RendererDesc desc;
  desc.width = static_cast<int>(state.range(0));
  desc.height = static_cast<int>(state.range(1));
  desc.hair.shells = 8;
  desc.coarseGeometry = state.range(2) != 0;
  time_frames(state, desc, desc.coarseGeometry ? ", coarse" : ", whole");
}
BENCHMARK(BM_FrameCoarse)
    ->Args({640, 480, 0})
    ->Args({640, 480, 1})
    ->Args({640, 480, 0})
    ->Args({640, 480, 1})
    ->Args({1280, 720, 0})
    ->Args({1280, 720, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

// The draw a BML change waits for in vagusd (bench_stream's BmlToStreamedFrame): its live
// frame (640x480, 8 hair shells) of a jaw drop after the face held still, the rasteriser
// threads idle and the shadow map to redraw. Only that draw is timed. Arg 0: 0 the whole
// meshes, 1 the coarse triangles (the default); arg 1: how long the face held still (ms),
// which is what separates this draw from a back-to-back frame's; arg 2: the rasteriser
// threads pinned (1, the default) or left to the scheduler (0).
void BM_FrameAfterStill(benchmark::State& state) {
  vagus::RendererDesc desc;
  desc.width = 640;
  desc.height = 480;
  desc.hair.shells = 8;
  desc.coarseGeometry = state.range(0) != 0;
  desc.pinRasteriserThreads = state.range(2) != 0;
  const auto still_for = std::chrono::milliseconds(state.range(1));
  auto made = vagus::create_renderer(desc, character());
  if (!made.renderer) {
    state.SkipWithError(made.error.c_str());
    return;
  }
  vagus::FaceState still;
  still.character = character()->name;
  double t = 0.0;
  for (auto _ : state) {
    still.time = t;
    made.renderer->draw(still);
    std::this_thread::sleep_for(still_for);
    vagus::FaceState jaw = still;
    jaw.time = t += 0.3;
    jaw.actionUnits.set(26, vagus::Side::Both, 1.0f);
    jaw.actionUnits.set(27, vagus::Side::Both, 1.0f);
    const auto t0 = std::chrono::steady_clock::now();
    vagus::Image f = made.renderer->draw(jaw);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(f.rgba.data());
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
    t += 0.3;
  }
  state.SetLabel(std::string(desc.coarseGeometry ? "coarse" : "whole") + ", still for " +
                 std::to_string(state.range(1)) + " ms, " +
                 std::to_string(made.renderer->info().pinnedThreads) + " threads pinned");
}
BENCHMARK(BM_FrameAfterStill)
    ->Args({0, 300, 1})
    ->Args({1, 300, 1})
    ->Args({1, 300, 0})
    ->Args({1, 300, 1})
    ->Args({1, 300, 0})
    ->Args({1, 0, 0})
    ->Args({1, 30, 0})
    ->Args({1, 100, 0})
    ->Args({1, 0, 1})
    ->Iterations(20)
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime();

// Where a frame's time goes: RendererDesc::profile waits for the GPU after each stage, and
// the mean stage times are reported as counters (ms). Arg 0: the shadow map is redrawn every
// frame (shadowReuseTexels < 0); 1: the default reuse; 2: redrawn every frame, and the face
// pass with the flat material-id shader (what the geometry alone costs). Args 1, 2: frame
// size; arg 3: skin shading (see skin_shading); arg 4: hair shells (0: vagus-render's 16, 8:
// vagusd's live default).
void BM_FrameStages(benchmark::State& state) {
  vagus::RendererDesc desc;
  desc.width = static_cast<int>(state.range(1));
  desc.height = static_cast<int>(state.range(2));
  desc.skinShading = skin_shading(state, 3);
  desc.hair.shells = static_cast<int>(state.range(4));
  desc.profile = true;
  if (state.range(0) != 1) desc.shadowReuseTexels = -1.0f;
  if (state.range(0) == 2) desc.debugView = vagus::DebugView::MaterialId;
  auto made = vagus::create_renderer(desc, character());
  if (!made.renderer) {
    state.SkipWithError(made.error.c_str());
    return;
  }
  double t = 0.0;
  made.renderer->draw(busy_state(t));
  vagus::bench::StageSums stages;
  const double cpu0 = process_cpu_ms();
  for (auto _ : state) {
    t += 1.0 / 30.0;
    vagus::Image f = made.renderer->draw(busy_state(t));
    benchmark::DoNotOptimize(f.rgba.data());
    stages.add(made.renderer->last_timings());
  }
  stages.report(state);
  const double n = per_iteration(state);
  state.counters["cpu_ms"] = (process_cpu_ms() - cpu0) / n;
  state.SetLabel(label(*made.renderer));
}
BENCHMARK(BM_FrameStages)
    ->Args({0, 1280, 720, 0, 0})
    ->Args({1, 1280, 720, 0, 0})
    ->Args({1, 1280, 720, 1, 0})
    ->Args({2, 1280, 720, 0, 0})
    ->Args({1, 640, 480, 0, 0})
    ->Args({1, 640, 480, 1, 0})
    ->Args({0, 640, 480, 0, 8})
    ->Args({1, 640, 480, 0, 8})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

// Partial redraw in the live tier (FrameTimings::partial): the face still but for the eyes, a
// blink under way (arg 0), drawn within the eyes' rectangle; against the jaw moving instead
// (arg 1), drawn whole. vagusd's live frame: 640x480, its 8 hair shells.
void BM_FramePartial(benchmark::State& state) {
  vagus::RendererDesc desc;
  desc.width = 640;
  desc.height = 480;
  desc.hair.shells = 8;
  auto made = vagus::create_renderer(desc, character());
  if (!made.renderer) {
    state.SkipWithError(made.error.c_str());
    return;
  }
  const bool eyes = state.range(0) == 0;
  vagus::FaceState s;
  s.character = character()->name;
  int frame = 0, partial = 0;
  auto next = [&] {
    const float phase = static_cast<float>(frame++ % 10) / 9.0f;  // a blink or a jaw in 10 frames
    if (eyes) s.leftEye.lidClosure = s.rightEye.lidClosure = phase;
    else s.actionUnits.set(26, vagus::Side::Both, 0.5f * phase);
    s.time += 1.0 / 30.0;
  };
  next();
  made.renderer->draw(s);
  const double cpu0 = process_cpu_ms();
  for (auto _ : state) {
    next();
    vagus::Image f = made.renderer->draw(s);
    benchmark::DoNotOptimize(f.rgba.data());
    partial += made.renderer->last_timings().partial ? 1 : 0;
  }
  state.counters["cpu_ms"] = (process_cpu_ms() - cpu0) / per_iteration(state);
  state.counters["partial"] = static_cast<double>(partial) / per_iteration(state);
  state.SetLabel(eyes ? "the eyes only" : "the jaw");
}
BENCHMARK(BM_FramePartial)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

// A still pose (a held expression, the camera and light at rest): the rig, the uploads and
// the shadow map are all skipped, only the face pass and the readback remain.
void BM_FrameStill(benchmark::State& state) {
  vagus::RendererDesc desc;
  desc.width = static_cast<int>(state.range(0));
  desc.height = static_cast<int>(state.range(1));
  desc.skinShading = skin_shading(state, 2);
  auto made = vagus::create_renderer(desc, character());
  if (!made.renderer) {
    state.SkipWithError(made.error.c_str());
    return;
  }
  const vagus::FaceState still = busy_state(0.5);
  made.renderer->draw(still);
  const double cpu0 = process_cpu_ms();
  for (auto _ : state) {
    vagus::Image f = made.renderer->draw(still);
    benchmark::DoNotOptimize(f.rgba.data());
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                             benchmark::Counter::kIsRate);
  state.counters["cpu_ms"] = (process_cpu_ms() - cpu0) / per_iteration(state);
  state.SetLabel(label(*made.renderer));
}
BENCHMARK(BM_FrameStill)
    ->Args({640, 480, 0})
    ->Args({640, 480, 1})
    ->Args({1280, 720, 0})
    ->Args({1280, 720, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

// The quality tiers side by side: a changing face (busy_state) drawn by the live tier
// (arg 2 = 0) and by the still tier (1: supersampled, subsurface scattering, per-pixel
// penumbrae), at the sizes of issue-grade stills. Counters: supersample, subsurface.
void BM_FrameQuality(benchmark::State& state) {
  vagus::RendererDesc desc;
  desc.width = static_cast<int>(state.range(0));
  desc.height = static_cast<int>(state.range(1));
  desc.quality = state.range(2) == 1 ? vagus::Quality::Still : vagus::Quality::Live;
  auto made = vagus::create_renderer(desc, character());
  if (!made.renderer) {
    state.SkipWithError(made.error.c_str());
    return;
  }
  time_busy_frames(state, *made.renderer);
  state.counters["supersample"] = made.renderer->info().supersample;
  state.counters["subsurface"] = made.renderer->info().subsurface ? 1 : 0;
  state.SetLabel(std::string(vagus::quality_name(desc.quality)) + ", " + label(*made.renderer));
}
BENCHMARK(BM_FrameQuality)
    ->ArgsProduct({{640}, {480}, {0, 1}})
    ->ArgsProduct({{1280}, {720}, {0, 1}})
    ->ArgsProduct({{1920}, {1080}, {0, 1}})
    ->ArgsProduct({{3840}, {2160}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

// create() + first frame. Cold: a fresh, empty Mesa shader cache; warm: the same cache again.
void startup(benchmark::State& state, bool warm) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("vagus-bench-shader-cache-" + std::to_string(getpid()));
  for (auto _ : state) {
    state.PauseTiming();
    if (!warm) std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    setenv("MESA_SHADER_CACHE_DIR", dir.c_str(), 1);
    character();
    state.ResumeTiming();
    vagus::RendererDesc desc;
    desc.width = 640;
    desc.height = 480;
    auto made = vagus::create_renderer(desc, character());
    if (!made.renderer) {
      state.SkipWithError(made.error.c_str());
      break;
    }
    vagus::Image f = made.renderer->draw(busy_state(0.0));
    benchmark::DoNotOptimize(f.rgba.data());
  }
  if (!warm) std::filesystem::remove_all(dir);
}
void BM_StartupCold(benchmark::State& state) { startup(state, false); }
void BM_StartupWarm(benchmark::State& state) {
  // One untimed run fills the cache.
  startup(state, true);
}
BENCHMARK(BM_StartupCold)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BM_StartupWarm)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
