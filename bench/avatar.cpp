// Imported avatars: the benchmark avatar of tests/support/avatar_fixture.h (a full-body
// Ready Player Me-named figure, detail 3: about 50k triangles, the 52 ARKit shapes and 8
// visemes, 4 textures, hair cards) loaded cold from its GLB and warm through the binary
// cache, and drawn with the GL renderer with the camera on its head.
// Targets: warm load <= 100 ms; >= 25 fps at 640x480.
// VAGUS_BENCH_AVATAR_FRAME=file.png writes the first timed frame of each size there
// (the size appended to the name) to show what was drawn.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <benchmark/benchmark.h>

#include "avatar_fixture.h"
#include "frame_timing.h"
#include "temp_dir.h"
#include "vagus/character_io.h"
#include "vagus/image_io.h"
#include "vagus/renderer.h"

namespace {

namespace fs = std::filesystem;

// The cache key is the benchmark's own: its file is written here, never by a source scan.
constexpr std::uint64_t kBenchCacheKey = 0xA7A7A2;

struct Avatar {
  fs::path folder, glb, cache;
  vagus::test::AvatarTruth truth;
  std::size_t bytes = 0;
};

vagus::test::AvatarOptions benchmark_options() {
  vagus::test::AvatarOptions o;
  o.detail = 3;
  o.extraMorphTargets = 8;
  return o;
}

const Avatar& avatar() {
  static const Avatar a = [] {
    Avatar made;
    made.folder = vagus::test::unique_temp_dir("vagus-bench-avatar");
    fs::create_directories(made.folder);
    made.glb = made.folder / "avatar.glb";
    made.cache = made.folder / "avatar.vcache";
    vagus::test::write_avatar_glb(made.glb, benchmark_options(), &made.truth);
    made.bytes = static_cast<std::size_t>(fs::file_size(made.glb));
    return made;
  }();
  return a;
}

// Removes the benchmark's folder when the process ends.
struct Cleanup {
  ~Cleanup() {
    std::error_code ec;
    fs::remove_all(vagus::test::unique_temp_dir("vagus-bench-avatar"), ec);
  }
} cleanup;

using vagus::bench::per_iteration;
using vagus::bench::process_cpu_ms;

void counters(benchmark::State& state, const vagus::Character& c) {
  state.counters["triangles"] = static_cast<double>(c.indices.size() / 3);
  state.counters["shapes"] = static_cast<double>(c.expressions.size());
  state.counters["textures"] = static_cast<double>(c.textures.size());
}

void BM_ImportAvatarCold(benchmark::State& state) {
  const Avatar& a = avatar();
  std::optional<vagus::Character> c;
  std::string error;
  for (auto _ : state) {
    c = vagus::load_gltf(a.glb, &error);
    if (!c) {
      state.SkipWithError(error.c_str());
      return;
    }
    benchmark::DoNotOptimize(c->positions.data());
  }
  counters(state, *c);
  state.counters["MB"] = static_cast<double>(a.bytes) / 1e6;
}
BENCHMARK(BM_ImportAvatarCold)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

void BM_ImportAvatarWarm(benchmark::State& state) {
  const Avatar& a = avatar();
  std::string error;
  auto imported = vagus::load_gltf(a.glb, &error);
  if (!imported || !vagus::save_character_cache(*imported, a.cache, kBenchCacheKey, &error)) {
    state.SkipWithError(error.c_str());
    return;
  }
  std::optional<vagus::Character> c;
  for (auto _ : state) {
    c = vagus::load_character_cache(a.cache, kBenchCacheKey, &error);
    if (!c) {
      state.SkipWithError(error.c_str());
      return;
    }
    benchmark::DoNotOptimize(c->positions.data());
  }
  counters(state, *c);
  state.counters["MB"] = static_cast<double>(fs::file_size(a.cache)) / 1e6;
}
BENCHMARK(BM_ImportAvatarWarm)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

// Jaw, pucker, a smile (the ARKit mapping's mouthSmile_L reaches the avatar's mouthSmileLeft
// through the other spelling of a side) and a head turn that change every frame, so the rig
// and upload run each time; every effect on, as BM_Frame has them: flushed skin with sweat,
// red sclera, dilated pupils.
vagus::FaceState moving_state(const std::string& name, double t) {
  vagus::FaceState s;
  s.character = name;
  s.time = t;
  s.actionUnits.set(26, vagus::Side::Both, 0.4f + 0.3f * static_cast<float>(std::sin(3.0 * t)));
  s.actionUnits.set(18, vagus::Side::Both, 0.3f);
  s.actionUnits.set(12, vagus::Side::Both, 0.5f + 0.3f * static_cast<float>(std::sin(2.0 * t)));
  s.head.yaw = 0.15f * static_cast<float>(std::sin(t));
  s.effectors.skinTone = 0.9f;
  s.effectors.sweat = 0.8f;
  s.effectors.scleraRedness = 0.9f;
  s.effectors.pupil = 0.8f;
  s.effectors.tearLine = 0.5f;
  return s;
}

// The avatar and a renderer with its camera on the head, or nullopt (the benchmark skipped).
struct AvatarRenderer {
  std::shared_ptr<const vagus::Character> character;
  std::unique_ptr<vagus::Renderer> renderer;
};

std::optional<AvatarRenderer> avatar_renderer(benchmark::State& state, vagus::RendererDesc desc) {
  const Avatar& a = avatar();
  std::string error;
  auto loaded = vagus::load_gltf(a.glb, &error);
  if (!loaded) {
    state.SkipWithError(error.c_str());
    return std::nullopt;
  }
  AvatarRenderer made;
  made.character = std::make_shared<const vagus::Character>(std::move(*loaded));
  desc.width = static_cast<int>(state.range(0));
  desc.height = static_cast<int>(state.range(1));
  auto created = vagus::create_renderer(desc, made.character);
  if (!created.renderer) {
    state.SkipWithError(created.error.c_str());
    return std::nullopt;
  }
  made.renderer = std::move(created.renderer);
  // The front view as the anatomy frames it (the face at least 40 % of the height).
  made.renderer->set_camera(vagus::camera_preset(vagus::CameraView::Front, *made.character,
                                                 static_cast<float>(desc.width) / desc.height));
  return made;
}

void BM_FrameAvatar(benchmark::State& state) {
  auto made = avatar_renderer(state, {});
  if (!made) return;
  const vagus::Character& character = *made->character;
  std::string error;
  double t = 0.0;
  vagus::Image first = made->renderer->draw(moving_state(character.name, t));  // outside the timing
  if (const char* out = std::getenv("VAGUS_BENCH_AVATAR_FRAME")) {
    fs::path file(out);
    file.replace_filename(file.stem().string() + "-" + std::to_string(first.width) + "x" +
                          std::to_string(first.height) + file.extension().string());
    if (!vagus::write_png(file, first, &error)) state.SkipWithError(error.c_str());
  }
  const double cpu0 = process_cpu_ms();
  for (auto _ : state) {
    t += 1.0 / 30.0;
    vagus::Image f = made->renderer->draw(moving_state(character.name, t));
    benchmark::DoNotOptimize(f.rgba.data());
  }
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                             benchmark::Counter::kIsRate);
  state.counters["cpu_ms"] = (process_cpu_ms() - cpu0) / per_iteration(state);
  counters(state, character);
  state.SetLabel(made->renderer->info().device);
}
BENCHMARK(BM_FrameAvatar)
    ->Args({640, 480})
    ->Args({1280, 720})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

// Where the avatar frame's time goes: RendererDesc::profile waits for the GPU after each
// stage, and the mean stage times are counters (ms). Arg 2: 1 draws with the flat
// material-id shader (what the geometry alone costs).
void BM_FrameAvatarStages(benchmark::State& state) {
  vagus::RendererDesc desc;
  desc.profile = true;
  if (state.range(2) == 1) desc.debugView = vagus::DebugView::MaterialId;
  auto made = avatar_renderer(state, desc);
  if (!made) return;
  const std::string& name = made->character->name;
  double t = 0.0;
  made->renderer->draw(moving_state(name, t));
  vagus::bench::StageSums stages;
  const double cpu0 = process_cpu_ms();
  for (auto _ : state) {
    t += 1.0 / 30.0;
    vagus::Image f = made->renderer->draw(moving_state(name, t));
    benchmark::DoNotOptimize(f.rgba.data());
    stages.add(made->renderer->last_timings());
  }
  stages.report(state);
  state.counters["cpu_ms"] = (process_cpu_ms() - cpu0) / per_iteration(state);
  state.SetLabel(made->renderer->info().device);
}
BENCHMARK(BM_FrameAvatarStages)
    ->Args({640, 480, 0})
    ->Args({640, 480, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
