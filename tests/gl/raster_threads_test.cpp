// llvmpipe's rasteriser threads, each on a CPU of its own (gl/raster_threads.h).
#include <fstream>
#include <map>
#include <set>
#include <string>

#include <sched.h>

#include "gl_test_support.h"

namespace vagus {
namespace {

// Every llvmpipe-N thread of this process and the CPUs it may run on.
std::multimap<std::string, std::set<int>> rasteriser_affinity() {
  std::multimap<std::string, std::set<int>> out;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream comm(task.path() / "comm");
    std::string name;
    if (!std::getline(comm, name) || name.rfind("llvmpipe-", 0) != 0) continue;
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(std::stoi(task.path().filename().string()), sizeof set, &set) != 0)
      continue;
    std::set<int> cpus;
    for (int c = 0; c < CPU_SETSIZE; ++c)
      if (CPU_ISSET(c, &set)) cpus.insert(c);
    out.emplace(name, cpus);
  }
  return out;
}

TEST(RasteriserThreads, EachOnACpuOfItsOwn) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  ASSERT_EQ(sched_getaffinity(0, sizeof allowed, &allowed), 0);
  if (CPU_COUNT(&allowed) < 2) GTEST_SKIP() << "one CPU: nothing to spread the threads over";
  RendererDesc desc;
  desc.width = 64;
  desc.height = 64;
  auto made = create_renderer(desc, test::shared_character());
  ASSERT_NE(made.renderer, nullptr) << made.error;
  if (!made.renderer->info().software) GTEST_SKIP() << "not llvmpipe: no rasteriser threads";
  EXPECT_GE(made.renderer->info().pinnedThreads, 1);
  const auto threads = rasteriser_affinity();
  ASSERT_FALSE(threads.empty());
  // The same index on the same CPU (every renderer's threads), different indices apart.
  std::map<std::string, int> cpuOf;
  for (const auto& [name, cpus] : threads) {
    ASSERT_EQ(cpus.size(), 1u) << name;
    EXPECT_TRUE(CPU_ISSET(*cpus.begin(), &allowed)) << name;
    auto [at, fresh] = cpuOf.emplace(name, *cpus.begin());
    if (!fresh) {
      EXPECT_EQ(at->second, *cpus.begin()) << name;
    }
  }
  if (cpuOf.size() >= 2) {
    std::set<int> used;
    for (const auto& [name, cpu] : cpuOf) used.insert(cpu);
    EXPECT_GE(used.size(), 2u);
  }
  // The caller's own thread keeps every CPU it had.
  cpu_set_t mine;
  CPU_ZERO(&mine);
  ASSERT_EQ(sched_getaffinity(0, sizeof mine, &mine), 0);
  EXPECT_TRUE(CPU_EQUAL(&mine, &allowed));
}

}  // namespace
}  // namespace vagus
