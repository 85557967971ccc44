// CPU time of the calling thread, for tests that compare how work grows: a busy machine
// (ctest -j, a build beside it) preempting the thread does not count, as it does on a wall
// clock.
#pragma once

#include <ctime>

namespace vagus::test {

inline double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

}  // namespace vagus::test
