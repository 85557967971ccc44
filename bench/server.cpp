// vagusd on loopback, in-process, real time.
//
//  BM_FeedbackLatency: from a sync point's scheduled time (the daemon's clock origin plus the
//    syncPointProgress globalTime) to the moment its bytes are read on the client socket.
//    Reports p50, p99 and max in milliseconds over every sync point of a burst of blocks.
//    Target: p99 <= 2 ms. VAGUS_BENCH_TRACE=1 prints every sample on stderr
//    (sync point id, ms late, arrival in seconds on the monotonic clock, as perf -k mono).
//  BM_FeedbackLatencyWhileRendering: the same with vagusd's live renderer on (RenderSink,
//    640x480 at 30 fps, the default character, its jaw opening slowly all along so that every
//    tick changes the face): rendering must not make feedback later. LP_NUM_THREADS=N sizes
//    llvmpipe's rasteriser.
//  BM_FeedbackLatencyWhileSynthesising: the same while another client's four speeches of 4,096
//    words are being synthesised (off the clock thread, in the speech pool).
//  BM_Throughput16Clients: 16 clients together send 1,000 blocks/s for a few seconds; every
//    block's start and end feedback is counted per client: lost, duplicated and misrouted
//    lines must all be zero.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <pthread.h>
#include <sys/socket.h>
#include <unistd.h>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "loopback.h"
#include "vagus/server/daemon.h"
#ifdef VAGUS_BENCH_RENDER
#include "vagus/character_io.h"
#include "vagus/server/render_sink.h"
#endif

namespace {

using Clock = std::chrono::steady_clock;

using vagus::bench::connect_to;
using vagus::bench::attr;
using vagus::bench::send_all;

vagus::server::DaemonOptions on_free_port(vagus::server::DaemonOptions o) {
  o.bmlPort = 0;
  o.handleSignals = false;
  return o;
}

// A daemon on a free port, served by its own thread.
struct LiveDaemon {
  explicit LiveDaemon(vagus::server::DaemonOptions o,
                      std::shared_ptr<vagus::server::TickSink> sink = nullptr)
      : daemon(on_free_port(std::move(o))) {
    if (!daemon.listen().ok()) std::abort();
    if (sink) daemon.add_tick_sink(std::move(sink));
    io = std::thread([this] { pthread_setname_np(pthread_self(), "vagus-io"); daemon.run(); });
  }
  ~LiveDaemon() {
    daemon.request_shutdown();
    io.join();
  }
  vagus::server::Daemon daemon;
  std::thread io;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  std::size_t i = static_cast<std::size_t>(p * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(i, v.size() - 1)];
}

// `other`: what a second client sends first (its feedback is not read).
std::vector<double> measure_latency(std::shared_ptr<vagus::server::TickSink> sink,
                                    const std::string& other = {}) {
  constexpr int kBlocks = 8, kWaitsPerBlock = 25;
  std::vector<double> latencies;
  {
    LiveDaemon live({}, std::move(sink));
    int otherFd = -1;
    if (!other.empty()) {
      otherFd = connect_to(live.daemon.bml_port());
      send_all(otherFd, other);
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    int fd = connect_to(live.daemon.bml_port());
    // Blocks whose sync points are spread over ~1.3 s, 13 ms apart and interleaved.
    std::string doc;
    for (int b = 0; b < kBlocks; ++b) {
      doc += "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"lat" +
             std::to_string(b) + "\">";
      for (int w = 0; w < kWaitsPerBlock; ++w) {
        double start = 0.2 + 0.0131 * (w * kBlocks + b) * 0.5;
        doc += "<wait id=\"w" + std::to_string(w) + "\" start=\"" + std::to_string(start) +
               "\" end=\"" + std::to_string(start + 0.0517) + "\"/>";
      }
      doc += "</bml>\n";
    }
    send_all(fd, doc);
    const auto origin = live.daemon.clock_origin();
    std::string buf;
    int ended = 0;
    char chunk[65536];
    while (ended < kBlocks) {
      ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
      const auto arrival = Clock::now();
      if (n <= 0) break;
      buf.append(chunk, static_cast<std::size_t>(n));
      std::size_t nl;
      while ((nl = buf.find('\n')) != std::string::npos) {
        std::string line = buf.substr(0, nl);
        buf.erase(0, nl + 1);
        if (line.starts_with("<syncPointProgress")) {
          double scheduled = std::stod(attr(line, "globalTime"));
          double at = std::chrono::duration<double>(arrival - origin).count();
          latencies.push_back((at - scheduled) * 1e3);
          if (std::getenv("VAGUS_BENCH_TRACE"))
            std::fprintf(stderr, "%s %.3f %.6f\n", attr(line, "id").c_str(), (at - scheduled) * 1e3,
                         std::chrono::duration<double>(arrival.time_since_epoch()).count());
        } else if (line.starts_with("<blockProgress") && attr(line, "id").ends_with(":end")) {
          ++ended;
        }
      }
    }
    ::close(fd);
    if (otherFd >= 0) ::close(otherFd);
  }
  return latencies;
}

void report_latency(benchmark::State& state, const std::vector<double>& latencies,
                    const char* what) {
  double p50 = percentile(latencies, 0.50), p99 = percentile(latencies, 0.99);
  double worst = latencies.empty() ? 0 : *std::max_element(latencies.begin(), latencies.end());
  state.counters["samples"] = static_cast<double>(latencies.size());
  state.counters["p50_ms"] = p50;
  state.counters["p99_ms"] = p99;
  state.counters["max_ms"] = worst;
  std::printf("feedback latency%s (sync point scheduled -> bytes on client socket), %zu samples: "
              "p50 %.3f ms, p99 %.3f ms, max %.3f ms (target p99 <= 2 ms)\n",
              what, latencies.size(), p50, p99, worst);
}

void BM_FeedbackLatency(benchmark::State& state) {
  std::vector<double> latencies;
  for (auto _ : state) latencies = measure_latency(nullptr);
  report_latency(state, latencies, "");
}
BENCHMARK(BM_FeedbackLatency)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_FeedbackLatencyWhileSynthesising(benchmark::State& state) {
  static const char* kWords[] = {"morning", "tomorrow", "river", "castle", "window"};
  std::string speeches;
  for (int d = 0; d < 4; ++d) {
    speeches += "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"talk" +
                std::to_string(d) + "\"><speech id=\"s\"><text>";
    for (int w = 0; w < 4096; ++w) speeches += std::string(kWords[(w + d) % 5]) + " ";
    speeches += "</text></speech></bml>\n";
  }
  std::vector<double> latencies;
  for (auto _ : state) latencies = measure_latency(nullptr, speeches);
  report_latency(state, latencies, " while another client's speech is synthesised");
}
BENCHMARK(BM_FeedbackLatencyWhileSynthesising)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

#ifdef VAGUS_BENCH_RENDER
const char* kSlowJaw = R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:bmlext="http://www.bml-initiative.org/bml/coreextensions-1.0" id="slowjaw">
  <bmlext:faceFacs id="au26" au="26" side="BOTH" amount="1" start="0" attackPeak="4" relax="4.5" end="5"/>
</bml>
)";

void BM_FeedbackLatencyWhileRendering(benchmark::State& state) {
  static auto character =
      std::make_shared<const vagus::Character>(vagus::load_default_character(nullptr));
  std::vector<double> latencies;
  vagus::server::RenderStats stats;
  for (auto _ : state) {
    auto sink = std::make_shared<vagus::server::RenderSink>(vagus::server::LiveRenderOptions{},
                                                            character);
    // A face that changes at every tick, so that frames are drawn at the cap all along (an
    // unchanged face is not redrawn at all).
    latencies = measure_latency(sink, kSlowJaw);
    stats = sink->stats();
  }
  if (!stats.ready) {
    state.SkipWithError(("no renderer: " + stats.error).c_str());
    return;
  }
  state.counters["frames"] = static_cast<double>(stats.framesDrawn);
  state.counters["dropped"] = static_cast<double>(stats.framesDropped);
  report_latency(state, latencies, " with live rendering");
  std::printf("  live rendering during it: '%s' 640x480 at 30 fps on %s: %llu frames drawn, "
              "%llu dropped, last draw %.1f ms\n",
              stats.character.c_str(), stats.device.c_str(),
              static_cast<unsigned long long>(stats.framesDrawn),
              static_cast<unsigned long long>(stats.framesDropped), stats.lastDrawMs);
}
BENCHMARK(BM_FeedbackLatencyWhileRendering)
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
#endif

void BM_Throughput16Clients(benchmark::State& state) {
  constexpr int kClients = 16;
  constexpr double kBlocksPerSecond = 1000.0;
  constexpr double kSeconds = 3.0;
  const int perClient = static_cast<int>(kBlocksPerSecond * kSeconds / kClients);
  std::atomic<long> lost{0}, duplicated{0}, misrouted{0}, starts{0}, ends{0};
  double achieved = 0.0;
  for (auto _ : state) {
    LiveDaemon live({});
    std::vector<std::thread> threads;
    const auto t0 = Clock::now();
    std::atomic<int> lastEndNs{0};
    for (int c = 0; c < kClients; ++c) {
      threads.emplace_back([&, c] {
        int fd = connect_to(live.daemon.bml_port());
        if (fd < 0) {
          lost += 2L * perClient;
          return;
        }
        std::thread reader([&, fd, c] {
          std::map<std::string, int> startCount, endCount;
          std::string buf;
          char chunk[65536];
          int ended = 0;
          while (ended < perClient) {
            ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
            if (n <= 0) break;
            buf.append(chunk, static_cast<std::size_t>(n));
            std::size_t nl;
            while ((nl = buf.find('\n')) != std::string::npos) {
              std::string line = buf.substr(0, nl);
              buf.erase(0, nl + 1);
              if (!line.starts_with("<blockProgress")) continue;
              std::string id = attr(line, "id");
              if (!id.starts_with("c" + std::to_string(c) + "_")) ++misrouted;
              if (id.ends_with(":start")) {
                ++startCount[id.substr(0, id.size() - 6)];
              } else if (id.ends_with(":end")) {
                ++endCount[id.substr(0, id.size() - 4)];
                ++ended;
              }
            }
          }
          for (int b = 0; b < perClient; ++b) {
            std::string id = "c" + std::to_string(c) + "_" + std::to_string(b);
            for (auto* counts : {&startCount, &endCount}) {
              int n = (*counts)[id];
              if (n == 0) ++lost;
              if (n > 1) duplicated += n - 1;
            }
            starts += startCount[id] > 0;
            ends += endCount[id] > 0;
          }
        });
        // Paced sending: block b of client c leaves at (b * kClients + c) / rate.
        for (int b = 0; b < perClient; ++b) {
          auto due = t0 + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                              (b * kClients + c) / kBlocksPerSecond));
          std::this_thread::sleep_until(due);
          send_all(fd, "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"c" +
                           std::to_string(c) + "_" + std::to_string(b) +
                           "\"><wait id=\"w\" end=\"0.05\"/></bml>\n");
        }
        reader.join();
        ::close(fd);
        int ns = static_cast<int>(
            std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t0).count());
        int prev = lastEndNs.load();
        while (ns > prev && !lastEndNs.compare_exchange_weak(prev, ns)) {
        }
      });
    }
    for (auto& t : threads) t.join();
    achieved = (kClients * perClient) / (lastEndNs.load() / 1e3);
  }
  state.counters["blocks"] = kClients * perClient;
  state.counters["blocks_per_s"] = achieved;
  state.counters["lost"] = static_cast<double>(lost.load());
  state.counters["duplicated"] = static_cast<double>(duplicated.load());
  state.counters["misrouted"] = static_cast<double>(misrouted.load());
  std::printf("throughput: %d clients, %d blocks offered at %.0f blocks/s; %ld started, %ld ended, "
              "%.0f blocks/s end to end; lost %ld, duplicated %ld, misrouted %ld\n",
              kClients, kClients * perClient, kBlocksPerSecond, starts.load(), ends.load(),
              achieved, lost.load(), duplicated.load(), misrouted.load());
}
BENCHMARK(BM_Throughput16Clients)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
