// Physiology on the frame path: the step with a full particle load, the texture update, and
// the tension map of the ICT-FaceKit face.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "vagus/assets.h"
#include "vagus/physiology.h"
#include "vagus/tension_map.h"


namespace {

using namespace vagus;

// Tops `fluid` up to `count` droplets spread over the face without overlapping: mostly small
// beads, a fifth of them large enough to run (the mix a long sweating run settles into).
void top_up(SurfaceFluid& fluid, int count, SplitMix64& rng) {
  // Occupancy at about one running bead per cell keeps new droplets apart, in O(1) each.
  constexpr int kCells = 160;
  std::vector<std::uint8_t> used(kCells * kCells, 0);
  auto cell = [](UvPoint p) {
    const int x = std::clamp(static_cast<int>(p.u * kCells), 0, kCells - 1);
    const int y = std::clamp(static_cast<int>(p.v * kCells), 0, kCells - 1);
    return static_cast<std::size_t>(y * kCells + x);
  };
  for (const Droplet& d : fluid.droplets()) used[cell(d.position)] = 1;
  int tries = 0;
  while (static_cast<int>(fluid.droplets().size()) < count && tries++ < 100000) {
    const UvPoint p{0.15f + 0.7f * rng.uniform(), 0.3f + 0.65f * rng.uniform()};
    if (used[cell(p)]) continue;
    used[cell(p)] = 1;
    const bool runner = rng.uniform() < 0.2f;
    const float volume = runner ? 8.0f : 0.05f + 0.5f * rng.uniform();
    fluid.add(p, volume, rng.uniform() < 0.05f ? FluidKind::Tear : FluidKind::Sweat);
  }
}

SurfaceFluid filled(int count, int textureSize = 512) {
  SurfaceFluid fluid(FaceUvLayout::ict_facekit(), FluidOptions{}, textureSize, count, 42);
  SplitMix64 rng(7);
  top_up(fluid, count, rng);
  return fluid;
}

// Physics only: one 60 Hz frame (two substeps) with 2,000 droplets kept topped up.
void BM_FluidStep2000(benchmark::State& state) {
  SurfaceFluid fluid = filled(2000);
  SplitMix64 rng(3);
  for (auto _ : state) {
    fluid.step(1.0 / 60.0, {0.0f, -1.0f}, 1.0f);
    state.PauseTiming();
    top_up(fluid, 2000, rng);
    state.ResumeTiming();
    benchmark::DoNotOptimize(fluid.droplets().data());
  }
  state.counters["droplets"] = static_cast<double>(fluid.droplets().size());
}
BENCHMARK(BM_FluidStep2000)->Unit(benchmark::kMicrosecond);

// Texture only: rasterise 2,000 moving droplets with trails into 512x512 (incremental copy).
void BM_Texture512(benchmark::State& state) {
  SurfaceFluid fluid = filled(2000);
  SweatTearTexture texture;
  for (int i = 0; i < 120; ++i) {  // lay down trails first
    fluid.step(1.0 / 60.0, {0.0f, -1.0f}, 1.0f);
    fluid.rasterise(texture);
  }
  SplitMix64 rng(3);
  for (auto _ : state) {
    state.PauseTiming();
    fluid.step(1.0 / 60.0, {0.0f, -1.0f}, 1.0f);
    top_up(fluid, 2000, rng);
    state.ResumeTiming();
    fluid.rasterise(texture);
    benchmark::DoNotOptimize(texture.rg.data());
  }
  state.counters["droplets"] = static_cast<double>(fluid.droplets().size());
}
BENCHMARK(BM_Texture512)->Unit(benchmark::kMicrosecond);

// The whole Physiology::step at 60 Hz (dynamics, light reflex, tears, fluid, texture) in
// full sweat with tears, at the 2,000-droplet bound, 512x512.
void BM_PhysiologyStep(benchmark::State& state) {
  // Secretion raised so that the 2,000-droplet bound is reached and held.
  PhysiologyOptions options{.seed = 5, .textureSize = 512, .maxParticles = 2000};
  // Whole-face sweating (cheeks and chin too), as in heavy exertion.
  options.fluid.sweatSpawnRate = 3000.0f;
  options.layout.sweatRegions.push_back({{0.30f, 0.58f}, 0.10f, 0.10f, 1.0f});
  options.layout.sweatRegions.push_back({{0.70f, 0.58f}, 0.10f, 0.10f, 1.0f});
  options.layout.sweatRegions.push_back({{0.50f, 0.31f}, 0.10f, 0.04f, 1.0f});
  Physiology body(options);
  ChannelTargets targets;
  targets.sympathetic = 100.0f;
  targets.tearFrequency = 0.5f;
  FaceState face;
  double t = 0.0;
  // Warm up until the particle bound is reached.
  while (body.fluid().droplets().size() < 1990 && t < 120.0) {
    body.step(t, targets, face);
    t += 1.0 / 60.0;
  }
  for (auto _ : state) {
    body.step(t, targets, face);
    t += 1.0 / 60.0;
    benchmark::DoNotOptimize(face.sweatTear.rg.data());
  }
  state.counters["droplets"] = static_cast<double>(body.fluid().droplets().size());
  state.counters["warmup_s"] = t;
}
BENCHMARK(BM_PhysiologyStep)->Unit(benchmark::kMicrosecond);

// ICT-FaceKit's neutral mesh and its mouthSmile_L shape, read minimally (positions and
// fan-triangulated faces), or nothing when the asset is absent.
struct Mesh {
  std::vector<glm::vec3> rest, smile;
  std::vector<std::uint32_t> triangles;
};

std::vector<glm::vec3> read_positions(const std::filesystem::path& file,
                                      std::vector<std::uint32_t>* triangles) {
  std::vector<glm::vec3> out;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("v ", 0) == 0) {
      std::istringstream s(line.substr(2));
      glm::vec3 p;
      s >> p.x >> p.y >> p.z;
      out.push_back(p);
    } else if (triangles && line.rfind("f ", 0) == 0) {
      std::istringstream s(line.substr(2));
      std::vector<std::uint32_t> idx;
      std::string c;
      while (s >> c) idx.push_back(static_cast<std::uint32_t>(std::stoul(c)) - 1);
      for (std::size_t k = 1; k + 1 < idx.size(); ++k)
        triangles->insert(triangles->end(), {idx[0], idx[k], idx[k + 1]});
    }
  }
  return out;
}

const Mesh& ict() {
  static const Mesh mesh = [] {
    Mesh m;
    if (auto neutral = find_asset("ict-facekit/FaceXModel/generic_neutral_mesh.obj")) {
      m.rest = read_positions(*neutral, &m.triangles);
      m.smile = read_positions(neutral->parent_path() / "mouthSmile_L.obj", nullptr);
    }
    return m;
  }();
  return mesh;
}

// The face region (vertices 0..9408, its 9,230 quads as triangles) or the whole head.
void BM_TensionMap(benchmark::State& state) {
  const Mesh& m = ict();
  if (m.rest.empty() || m.smile.size() != m.rest.size()) {
    state.SkipWithError("ICT-FaceKit not on the asset search path");
    return;
  }
  const bool faceOnly = state.range(0) == 0;
  std::vector<std::uint32_t> tris;
  for (std::size_t i = 0; i + 2 < m.triangles.size(); i += 3)
    if (!faceOnly || (m.triangles[i] < 9409 && m.triangles[i + 1] < 9409 && m.triangles[i + 2] < 9409))
      tris.insert(tris.end(), m.triangles.begin() + static_cast<std::ptrdiff_t>(i),
                  m.triangles.begin() + static_cast<std::ptrdiff_t>(i) + 3);
  const TensionMap map(m.rest, tris);
  std::vector<glm::vec2> out(m.rest.size());
  for (auto _ : state) {
    map.compute(m.smile, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["vertices"] = static_cast<double>(m.rest.size());
  state.counters["triangles"] = static_cast<double>(map.triangle_count());
  state.SetLabel(faceOnly ? "face region" : "whole mesh");
}
BENCHMARK(BM_TensionMap)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
