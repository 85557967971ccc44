// Character benchmarks: CPU rig blending per frame (target <= 2 ms with every shape active)
// and character loading, cold (OBJ import) and warm (binary cache).
// ICT-FaceKit is used when found along the asset search path, else the built-in head; each
// benchmark's label says which.
#include <benchmark/benchmark.h>

#include <chrono>
#include <filesystem>

#include "vagus/assets.h"
#include "vagus/character_io.h"
#include "vagus/rig.h"

namespace {

using namespace vagus;

const Character& character() {
  static const Character c = [] {
    std::string log;
    return load_default_character(&log);
  }();
  return c;
}

RigPose all_shapes_pose(const Character& c, float weight) {
  RigPose p;
  p.expressionWeights.assign(c.expressions.size(), weight);
  p.identityWeights = random_identity(c.identities.size(), 11, 0.7f);
  p.head = {0.2f, 0.1f, 0.05f};
  p.leftEye = {0.2f, 0.1f, 0.0f};
  p.rightEye = {0.2f, 0.1f, 0.0f};
  return p;
}

std::size_t active_deltas(const Character& c) {
  std::size_t n = 0;
  for (const auto& t : c.expressions) n += t.vertices.size();
  return n;
}

// Every expression shape at 0.5, eyes and head turned, normals recomputed: one frame.
void BM_BlendAllShapes(benchmark::State& state) {
  const Character& c = character();
  DeformerOptions opt;
  opt.normals = state.range(0) != 0;
  Deformer d(c, opt);
  const RigPose pose = all_shapes_pose(c, 0.5f);
  DeformedMesh mesh;
  d.deform(pose, mesh);  // builds the identity base once
  for (auto _ : state) {
    d.deform(pose, mesh);
    benchmark::DoNotOptimize(mesh.positions.data());
  }
  state.SetLabel(c.name + (opt.normals ? " with normals" : " positions only"));
  state.counters["vertices"] = static_cast<double>(c.positions.size());
  state.counters["shapes"] = static_cast<double>(c.expressions.size());
  state.counters["deltas"] = static_cast<double>(active_deltas(c));
}
BENCHMARK(BM_BlendAllShapes)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// The identity changes every frame too (the worst case: the cached base is rebuilt).
void BM_BlendAllShapesNewIdentity(benchmark::State& state) {
  const Character& c = character();
  Deformer d(c);
  RigPose pose = all_shapes_pose(c, 0.5f);
  DeformedMesh mesh;
  float sign = 1.0f;
  for (auto _ : state) {
    sign = -sign;
    if (!pose.identityWeights.empty()) pose.identityWeights[0] = 0.5f * sign;
    d.deform(pose, mesh);
    benchmark::DoNotOptimize(mesh.positions.data());
  }
  state.SetLabel(c.name + ", " + std::to_string(c.identities.size()) + " identity modes");
}
BENCHMARK(BM_BlendAllShapesNewIdentity)->Unit(benchmark::kMillisecond);

// FaceState -> morph weights (the mapping evaluation alone).
void BM_RigEvaluate(benchmark::State& state) {
  const Character& c = character();
  auto mapping = default_au_mapping(c, nullptr);
  if (!mapping) {
    state.SkipWithError("no mapping file");
    return;
  }
  Rig rig(c, *mapping);
  FaceState s;
  for (int au = 1; au <= kMaxActionUnit; ++au) s.actionUnits.set(au, Side::Both, 0.3f);
  RigPose pose;
  for (auto _ : state) {
    rig.evaluate(s, pose);
    benchmark::DoNotOptimize(pose.expressionWeights.data());
  }
  state.SetLabel(c.name);
}
BENCHMARK(BM_RigEvaluate)->Unit(benchmark::kMicrosecond);

// Cold load: the ICT-FaceKit OBJ import (every shape and identity file), no cache.
void BM_LoadIctCold(benchmark::State& state) {
  auto neutral = find_asset(kIctNeutralAsset);
  if (!neutral) {
    state.SkipWithError("ICT-FaceKit not found");
    return;
  }
  for (auto _ : state) {
    std::string error;
    auto c = import_ict_facekit(neutral->parent_path(), &error);
    if (!c) state.SkipWithError(error.c_str());
    benchmark::DoNotOptimize(c);
  }
}
BENCHMARK(BM_LoadIctCold)->Iterations(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Warm load: the same character from the binary cache (validated by key and hash).
void BM_LoadIctWarm(benchmark::State& state) {
  auto neutral = find_asset(kIctNeutralAsset);
  if (!neutral) {
    state.SkipWithError("ICT-FaceKit not found");
    return;
  }
  const auto cacheDir = std::filesystem::temp_directory_path() / "vagus-bench-character-cache";
  std::string log;
  CachedLoadInfo info;
  if (!load_ict_facekit_cached(neutral->parent_path(), &log, &info, cacheDir)) {
    state.SkipWithError(log.c_str());
    return;
  }
  for (auto _ : state) {
    auto c = load_ict_facekit_cached(neutral->parent_path(), nullptr, &info, cacheDir);
    if (!c || !info.fromCache) state.SkipWithError("cache miss");
    benchmark::DoNotOptimize(c);
  }
  state.counters["cacheMB"] =
      static_cast<double>(std::filesystem::file_size(info.cacheFile)) / 1e6;
}
BENCHMARK(BM_LoadIctWarm)->Iterations(5)->Unit(benchmark::kMillisecond)->UseRealTime();

// The compact ICT-FaceKit head that ships in data/assets: a quantised glTF, read without a cache.
void BM_LoadCompactHead(benchmark::State& state) {
  const auto file = bundled_assets_dir() / kIctCompactAsset;
  for (auto _ : state) {
    std::string error;
    auto c = load_gltf(file, &error);
    if (!c) state.SkipWithError(error.c_str());
    benchmark::DoNotOptimize(c);
  }
}
BENCHMARK(BM_LoadCompactHead)->Iterations(5)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BuiltinHead(benchmark::State& state) {
  for (auto _ : state) {
    Character c = make_builtin_head();
    benchmark::DoNotOptimize(c.positions.data());
  }
}
BENCHMARK(BM_BuiltinHead)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
