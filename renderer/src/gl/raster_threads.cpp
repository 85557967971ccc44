#include "gl/raster_threads.h"

#include <charconv>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <vector>

#if defined(__linux__)
#include <sched.h>
#include <sys/types.h>
#include <unistd.h>
#endif

namespace vagus::gl {
namespace {

// Mesa names its rasteriser threads "llvmpipe-<index>" (u_thread_setname).
constexpr std::string_view kRasteriserPrefix = "llvmpipe-";
// /proc/self/task holds every thread of the process; a renderer's are a handful, but a test
// program may hold many renderers: a bound on what is read.
constexpr int kMaxThreadsScanned = 4096;

}  // namespace

PinnedThreads pin_rasteriser_threads() {
  PinnedThreads out;
#if defined(__linux__)
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) {
    out.error = "sched_getaffinity failed";
    return out;
  }
  std::vector<int> cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &allowed)) cpus.push_back(c);
  out.cpus = static_cast<int>(cpus.size());
  if (cpus.size() < 2) return out;  // nothing to spread over
  std::error_code ec;
  std::filesystem::directory_iterator tasks("/proc/self/task", ec);
  if (ec) {
    out.error = "/proc/self/task: " + ec.message();
    return out;
  }
  // Renderers of other processes (grid shards, parallel tests) start elsewhere: on a machine
  // with more cores than workers they spread instead of crowding the first cores.
  const std::size_t first = static_cast<std::size_t>(::getpid()) % cpus.size();
  int scanned = 0;
  for (const auto& task : tasks) {
    if (++scanned > kMaxThreadsScanned) break;
    std::ifstream comm(task.path() / "comm");
    std::string name;
    if (!std::getline(comm, name) || name.rfind(kRasteriserPrefix, 0) != 0) continue;
    int index = 0, tid = 0;
    const std::string id = name.substr(kRasteriserPrefix.size());
    const std::string tidText = task.path().filename().string();
    if (std::from_chars(id.data(), id.data() + id.size(), index).ec != std::errc() ||
        std::from_chars(tidText.data(), tidText.data() + tidText.size(), tid).ec != std::errc() ||
        index < 0)
      continue;
    ++out.threads;
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpus[(first + static_cast<std::size_t>(index)) % cpus.size()], &one);
    if (sched_setaffinity(static_cast<pid_t>(tid), sizeof one, &one) != 0 && out.error.empty())
      out.error = "sched_setaffinity failed for " + name;
  }
#endif
  return out;
}

}  // namespace vagus::gl
