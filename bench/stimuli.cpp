// Stimulus rendering speed: one 3840x2160 still with every autonomic effect on (sweat, tears,
// flush, dilated pupils) from a real performance, and stills per minute at 1024x1024 over a
// small grid through the grid runner's one reused renderer (realizer stepping to the still's
// time, draw, PNG, sidecar, checksums, item record: everything an item costs).
// Wall-clock time (llvmpipe rasterises on its own threads); prints ms per still and
// stills per minute.
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <unistd.h>

#include <benchmark/benchmark.h>

#include "grid.h"
#include "vagus/character_io.h"
#include "vagus/image_io.h"
#include "vagus/realizer.h"
#include "vagus/renderer.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / (name + "-" + std::to_string(::getpid()));
  fs::create_directories(p);
  return p;
}

// Fear's AUs under full sympathetic tone (maximal sweat, dilated pupils), a flush held by an
// effector over the pallor the tone would give, tears for ten seconds: sweat droplets, tears
// and the tear line are on the face when the still is taken.
const char* kEveryEffect = R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0"
     xmlns:vg="urn:vagus:bml:1.0" id="every_effect">
  <gazeShift id="look" target="camera" influence="EYES" vg:blinkRate="0" start="0" end="0.25"/>
  <vg:emotion id="fear" name="fear" amount="1" ans="none" start="0" attackPeak="1" relax="20" end="21"/>
  <vg:ansShift id="tones" sympathetic="100" parasympathetic="0" start="0" end="1"/>
  <vg:effector id="flush" name="skinTone" value="0.85" start="0" attackPeak="1" relax="20" end="21"/>
  <vg:tears id="cry" frequency="1" side="BOTH" start="0" end="20"/>
</bml>)";

void BM_Still4kEveryEffect(benchmark::State& state) {
  std::string log;
  auto character = std::make_shared<vagus::Character>(vagus::load_default_character(&log));
  vagus::RealizerOptions options;
  options.characterId = character->name;
  options.synthesizeSpeech = false;
  vagus::Realizer realizer(options);
  realizer.perform(kEveryEffect, 1, 0.0);
  for (int k = 0; k <= 300; ++k) realizer.step(k / 30.0);  // 10 s
  const vagus::FaceState s = realizer.state();
  vagus::RendererDesc desc;
  desc.width = 3840;
  desc.height = 2160;
  desc.fxaa = true;  // as vagus-render and the grid runner draw
  auto made = vagus::create_renderer(desc, character);
  if (!made.renderer) {
    state.SkipWithError(made.error.c_str());
    return;
  }
  const fs::path dir = scratch("vagus_bench_still4k");
  double drawMs = 0, pngMs = 0;
  for (auto _ : state) {
    auto t0 = Clock::now();
    const vagus::Image frame = made.renderer->draw(s);
    drawMs += ms_since(t0);
    t0 = Clock::now();
    std::string error;
    if (!vagus::write_png(dir / "still.png", frame, &error)) state.SkipWithError(error.c_str());
    pngMs += ms_since(t0);
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["draw_ms"] = drawMs / n;
  state.counters["png_ms"] = pngMs / n;
  state.counters["still_ms"] = (drawMs + pngMs) / n;
  state.counters["sweat"] = s.effectors.sweat;
  state.counters["tearLine"] = s.effectors.tearLine;
  state.counters["pupil"] = s.effectors.pupil;
  state.counters["skinTone"] = s.effectors.skinTone;
  state.SetLabel(character->name + " on " + made.renderer->info().device);
  fs::remove_all(dir);
}
BENCHMARK(BM_Still4kEveryEffect)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

// 2 emotions x 2 autonomic conditions x 2 views = 8 stills at 1024x1024, each at the
// default 30 s (so the realizer steps 900 frames per item, as a real grid does).
const char* kSmallGrid = R"({
  "format": "vagus-grid", "version": 1, "name": "bench",
  "emotions": ["happiness", "fear"], "autonomic": ["consistent", "inconsistent"],
  "views": ["front", "three-quarter"], "output": {"size": "1024x1024"}
})";

void BM_GridStills1024(benchmark::State& state) {
  auto read = vagus::grid::parse_grid(kSmallGrid, "bench.json");
  if (!read.grid) {
    state.SkipWithError(read.errors.front().c_str());
    return;
  }
  const auto items = vagus::grid::expand(*read.grid);
  std::string error;
  const auto t0 = Clock::now();
  auto stim = vagus::grid::StimulusRenderer::create(*read.grid, vagus::DevicePreference::Default, error);
  const double startupMs = ms_since(t0);
  if (!stim) {
    state.SkipWithError(error.c_str());
    return;
  }
  const fs::path dir = scratch("vagus_bench_grid");
  double itemMs = 0;
  std::size_t stills = 0;
  for (auto _ : state) {
    for (const auto& item : items) {
      const auto t1 = Clock::now();
      const auto r = stim->render(item, dir);
      itemMs += ms_since(t1);
      if (r.status != vagus::grid::ItemResult::Status::Rendered) state.SkipWithError(r.error.c_str());
      ++stills;
    }
  }
  state.counters["startup_ms"] = startupMs;
  state.counters["ms_per_still"] = itemMs / static_cast<double>(stills);
  state.counters["stills_per_min"] = 60000.0 * static_cast<double>(stills) / itemMs;
  state.SetLabel(stim->renderer().character().name + " on " + stim->info().device);
  fs::remove_all(dir);
}
BENCHMARK(BM_GridStills1024)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
