// What the render benchmarks count per frame: the whole process's CPU time and the renderer's
// stage timings (RendererDesc::profile), as means over the iterations.
#pragma once

#include <algorithm>
#include <ctime>

#include <benchmark/benchmark.h>

#include "vagus/renderer.h"

namespace vagus::bench {

inline double per_iteration(const benchmark::State& state) {
  return static_cast<double>(std::max<benchmark::IterationCount>(state.iterations(), 1));
}

// CPU time of the whole process (every llvmpipe rasteriser thread included), ms: on a shared
// machine a steadier measure of the work per frame than wall-clock time.
inline double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

// The stage timings summed over the frames, reported as mean counters (ms).
struct StageSums {
  FrameTimings sum;
  int shadowReused = 0;

  void add(const FrameTimings& ft) {
    sum.rig += ft.rig;
    sum.upload += ft.upload;
    sum.shadow += ft.shadow;
    sum.face += ft.face;
    sum.faceSkin += ft.faceSkin;
    sum.faceParts += ft.faceParts;
    sum.faceHair += ft.faceHair;
    sum.faceBlended += ft.faceBlended;
    sum.post += ft.post;
    sum.readback += ft.readback;
    shadowReused += ft.shadowReused ? 1 : 0;
  }

  void report(benchmark::State& state) const {
    const double n = per_iteration(state);
    state.counters["rig_ms"] = sum.rig / n;
    state.counters["upload_ms"] = sum.upload / n;
    state.counters["shadow_ms"] = sum.shadow / n;
    state.counters["face_ms"] = sum.face / n;
    state.counters["skin_ms"] = sum.faceSkin / n;
    state.counters["parts_ms"] = sum.faceParts / n;
    state.counters["hair_ms"] = sum.faceHair / n;
    state.counters["blended_ms"] = sum.faceBlended / n;
    state.counters["post_ms"] = sum.post / n;
    state.counters["readback_ms"] = sum.readback / n;
    state.counters["shadow_reused"] = shadowReused / n;
  }
};

}  // namespace vagus::bench
