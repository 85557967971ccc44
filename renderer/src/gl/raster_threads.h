#pragma once
// llvmpipe's rasteriser threads ("llvmpipe-0", "llvmpipe-1", ...), each kept on a CPU of its
// own. Left to the scheduler, threads that slept through a still spell wake with their load
// history decayed, and Linux places them beside the thread that woke them: on two cores the
// first frame after a rest was drawn with both rasteriser threads on one core, 42-44 ms
// against 33-34 ms back to back (bench_render BM_FrameAfterStill), and that frame is the one a
// BML change waits for. Pinned, it takes 33-34 ms whatever the rest.
#include <string>

namespace vagus::gl {

struct PinnedThreads {
  int threads = 0;  // rasteriser threads found in this process
  int cpus = 0;     // CPUs the process may run on (they are spread over these)
  std::string error;  // why a thread could not be pinned (empty: all were)
};

// Pins llvmpipe-N to the ((pid + N) mod cpus)-th CPU of the process's affinity mask, for every
// such thread of this process (every renderer's: the same N lands on the same CPU; another
// process starts at another CPU). Linux only; elsewhere, with one allowed CPU, or where no
// such thread exists, nothing changes.
PinnedThreads pin_rasteriser_threads();

}  // namespace vagus::gl
