// vagusd end to end, the real binary with its live renderer (the default character, 640x480 at
// 30 fps) and its HTTP side.
//
//  BM_BmlToStreamedFrame: from sending a BML block (a jaw drop at once) on the BML port to the
//    arrival of the first frame on GET /stream.raw?format=rgba whose mouth region shows the
//    change, detected in the pixels. Reports p50, p99 and max in ms against one frame period. The
//    face is still before each block (fixational drift aside), so this is a change after a
//    still spell: drawn at once, not at the next frame slot.
//    (The raw RGBA stream has no encode; the MJPEG stream adds one JPEG encode, measured in
//    bench_http.)
//  BM_RenderRateWithViewers/N/raw: the renderer's frames per second (from /status, over a few
//    seconds, the jaw moving all along so that every tick changes the face) while N viewers
//    read /stream.mjpg (raw 0) or /stream.raw?format=rgba (raw 1).
//    Reports fps and the ratio to the rate with no viewer measured just before (target: 8
//    viewers cost 10 % or less), and vagusd's CPU time per drawn frame (user + system, from
//    /proc) alone and watched: the rate is capped at 30 fps, the CPU time shows the cost.
//
// VAGUSD=/path/to/vagusd runs another build of the daemon (a before/after comparison).
// The machine is usually shared: run it on an idle one for figures to quote.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "loopback.h"
#include "vagusd_process.h"
#include "vagus/http/raw_frame.h"

namespace {

using Clock = std::chrono::steady_clock;

using vagus::bench::connect_to;
using vagus::bench::fill;
using vagus::bench::send_all;

// vagusd with rendering and HTTP on free ports; stopped with SIGTERM at the end.
struct Vagusd : vagus::bench::VagusdProcess {
  Vagusd()
      : VagusdProcess({"--render-size", "640x480", "--render-fps", "30", "--output-dir", "/tmp"}) {}
};

// A GET whose answer is a stream: returns the socket once the header has been read, with the
// bytes after it in `rest`.
int open_stream(int port, const std::string& path, std::string& rest) {
  int fd = connect_to(port);
  if (fd < 0) return -1;
  send_all(fd, "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
  std::string buf;
  while (buf.find("\r\n\r\n") == std::string::npos)
    if (!fill(fd, buf, buf.size() + 1, 30.0)) {
      ::close(fd);
      return -1;
    }
  rest = buf.substr(buf.find("\r\n\r\n") + 4);
  return fd;
}

struct RawReader {
  int fd = -1;
  std::string buf;
  // Next frame's RGBA pixels; empty on error.
  std::string next(double timeout, Clock::time_point* arrival) {
    if (!fill(fd, buf, vagus::http::kRawFrameHeaderBytes, timeout)) return {};
    auto header = vagus::http::decode_raw_frame_header(std::span<const std::uint8_t>(
        reinterpret_cast<const std::uint8_t*>(buf.data()), vagus::http::kRawFrameHeaderBytes));
    if (!header) return {};
    const std::size_t total = vagus::http::kRawFrameHeaderBytes + header->payloadBytes;
    if (!fill(fd, buf, total, timeout)) return {};
    if (arrival) *arrival = Clock::now();
    std::string pixels = buf.substr(vagus::http::kRawFrameHeaderBytes, header->payloadBytes);
    buf.erase(0, total);
    return pixels;
  }
};

// Pixels of the lower middle of the frame (mouth and chin, below the eyes so blinks do not
// count) that differ clearly from the baseline.
std::size_t mouth_change(const std::string& a, const std::string& b, int w, int h) {
  std::size_t changed = 0;
  for (int y = h * 55 / 100; y < h * 90 / 100; ++y)
    for (int x = w * 30 / 100; x < w * 70 / 100; ++x) {
      std::size_t i = (static_cast<std::size_t>(y) * w + x) * 4;
      int d = 0;
      for (int c = 0; c < 3; ++c)
        d += std::abs(static_cast<int>(static_cast<unsigned char>(a[i + c])) -
                      static_cast<int>(static_cast<unsigned char>(b[i + c])));
      if (d > 40) ++changed;
    }
  return changed;
}

constexpr int kW = 640, kH = 480;
constexpr std::size_t kChangedPixels = 300;
constexpr int kLiveWaitMs = 10;  // a frame that took longer to arrive was drawn after we asked

const char* kJawDrop = R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:bmlext="http://www.bml-initiative.org/bml/coreextensions-1.0" id="jaw%d">
  <bmlext:faceFacs id="au26" au="26" side="BOTH" amount="1" start="0" attackPeak="0.001" relax="0.5" end="0.6"/>
  <bmlext:faceFacs id="au27" au="27" side="BOTH" amount="1" start="0" attackPeak="0.001" relax="0.5" end="0.6"/>
</bml>)";

// The jaw opening and closing slowly over 40 s: the face changes at every tick.
const char* kSlowJaw = R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" xmlns:bmlext="http://www.bml-initiative.org/bml/coreextensions-1.0" id="slowjaw">
  <bmlext:faceFacs id="au26" au="26" side="BOTH" amount="1" start="0" attackPeak="20" relax="20" end="40"/>
</bml>)";

void BM_BmlToStreamedFrame(benchmark::State& state) {
  Vagusd d;
  if (!d.ok()) {
    state.SkipWithError("vagusd did not start");
    return;
  }
  RawReader raw;
  raw.fd = open_stream(d.http, "/stream.raw?format=rgba", raw.buf);
  int bml = connect_to(d.bml);
  if (raw.fd < 0 || bml < 0) {
    state.SkipWithError("cannot connect");
    return;
  }
  std::vector<double> ms;
  int n = 0;
  for (auto _ : state) {
    // A neutral baseline: a live frame drawn after the last jaw drop has relaxed. Frames that
    // waited in the socket's buffers during the pause are old; one that had to be waited for
    // is live.
    std::this_thread::sleep_for(std::chrono::milliseconds(900));
    std::string base;
    for (int i = 0; i < 200; ++i) {
      const auto asked = Clock::now();
      Clock::time_point got{};
      base = raw.next(10.0, &got);
      if (base.empty() || got - asked > std::chrono::milliseconds(kLiveWaitMs)) break;
    }
    if (base.size() != static_cast<std::size_t>(kW) * kH * 4) {
      state.SkipWithError("no frames");
      break;
    }
    char doc[1024];
    std::snprintf(doc, sizeof doc, kJawDrop, ++n);
    const auto sent = Clock::now();
    send_all(bml, doc);
    Clock::time_point arrival{};
    bool seen = false;
    for (int i = 0; i < 60 && !seen; ++i) {
      std::string f = raw.next(10.0, &arrival);
      if (f.size() != base.size()) break;
      // Frames already queued before the block was sent cannot show it.
      if (arrival < sent) continue;
      seen = mouth_change(base, f, kW, kH) >= kChangedPixels;
    }
    if (!seen) {
      state.SkipWithError("the change never showed");
      break;
    }
    ms.push_back(std::chrono::duration<double, std::milli>(arrival - sent).count());
    state.SetIterationTime(ms.back() / 1000.0);
  }
  ::close(bml);
  ::close(raw.fd);
  if (ms.empty()) return;
  std::sort(ms.begin(), ms.end());
  state.counters["p50_ms"] = ms[ms.size() / 2];
  state.counters["p99_ms"] = ms[std::min(ms.size() - 1, ms.size() * 99 / 100)];
  state.counters["max_ms"] = ms.back();
  state.counters["frame_period_ms"] = 1000.0 / 30.0;
}
BENCHMARK(BM_BmlToStreamedFrame)->UseManualTime()->Iterations(30)->Unit(benchmark::kMillisecond);

struct RenderStatus {
  double fps = 0.0;
  double framesDrawn = 0.0;
};

RenderStatus render_status(int httpPort) {
  int fd = connect_to(httpPort);
  if (fd < 0) return {};
  send_all(fd, "GET /status HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
  std::string all;
  while (fill(fd, all, all.size() + 1, 5.0)) {
  }
  ::close(fd);
  auto p = all.find("\r\n\r\n");
  if (p == std::string::npos) return {};
  auto j = nlohmann::json::parse(all.substr(p + 4), nullptr, false);
  if (j.is_discarded() || !j["daemon"]["render"].is_object()) return {};
  const auto& r = j["daemon"]["render"];
  return {r["fps"].get<double>(), r["framesDrawn"].get<double>()};
}

// User + system CPU seconds of a process so far (/proc/PID/stat fields 14 and 15).
double process_cpu_seconds(pid_t pid) {
  std::FILE* f = std::fopen(("/proc/" + std::to_string(pid) + "/stat").c_str(), "r");
  if (!f) return 0.0;
  char line[2048] = {};
  const std::size_t n = std::fread(line, 1, sizeof line - 1, f);
  std::fclose(f);
  line[n] = '\0';
  const char* p = std::strrchr(line, ')');  // the command name may hold spaces
  if (!p) return 0.0;
  unsigned long long utime = 0, stime = 0;
  // After ") ": state, then fields 4..13, then utime (14) and stime (15).
  if (std::sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %llu %llu", &utime,
                  &stime) != 2)
    return 0.0;
  return static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

// The daemon's CPU milliseconds per frame drawn over a window.
struct CpuWindow {
  double cpu0 = 0.0, frames0 = 0.0;
  void begin(pid_t pid, int httpPort) {
    cpu0 = process_cpu_seconds(pid);
    frames0 = render_status(httpPort).framesDrawn;
  }
  double ms_per_frame(pid_t pid, int httpPort) const {
    const double frames = render_status(httpPort).framesDrawn - frames0;
    return frames > 0 ? 1000.0 * (process_cpu_seconds(pid) - cpu0) / frames : 0.0;
  }
};

// Mean of the renderer's own 1 s fps figure, sampled every 0.5 s for `seconds`.
double mean_fps(int httpPort, double seconds) {
  double sum = 0.0;
  int samples = 0;
  auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                std::chrono::duration<double>(seconds));
  while (Clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    sum += render_status(httpPort).fps;
    ++samples;
  }
  return samples ? sum / samples : 0.0;
}

void BM_RenderRateWithViewers(benchmark::State& state) {
  const int viewers = static_cast<int>(state.range(0));
  const bool raw = state.range(1) != 0;
  const std::string path = raw ? "/stream.raw?format=rgba" : "/stream.mjpg";
  Vagusd d;
  if (!d.ok()) {
    state.SkipWithError("vagusd did not start");
    return;
  }
  // A face that changes at every tick for the whole run: an unchanged one is not redrawn.
  int bml = connect_to(d.bml);
  if (bml < 0) {
    state.SkipWithError("cannot connect");
    return;
  }
  send_all(bml, kSlowJaw);
  std::this_thread::sleep_for(std::chrono::seconds(2));  // past the first frames
  double alone = 0.0, watched = 0.0, cpu_alone = 0.0, cpu_watched = 0.0;
  for (auto _ : state) {
    CpuWindow window;
    window.begin(d.pid(), d.http);
    alone = mean_fps(d.http, 6.0);
    cpu_alone = window.ms_per_frame(d.pid(), d.http);
    std::atomic<bool> quit{false};
    std::vector<std::thread> readers;
    std::atomic<long long> bytes{0};
    for (int v = 0; v < viewers; ++v)
      readers.emplace_back([&] {
        std::string rest;
        int fd = open_stream(d.http, path, rest);
        if (fd < 0) return;
        char chunk[1 << 16];
        while (!quit) {
          pollfd p{fd, POLLIN, 0};
          if (::poll(&p, 1, 100) <= 0) continue;
          ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
          if (n <= 0) break;
          bytes += n;
        }
        ::close(fd);
      });
    std::this_thread::sleep_for(std::chrono::seconds(1));
    window.begin(d.pid(), d.http);
    watched = mean_fps(d.http, 6.0);
    cpu_watched = window.ms_per_frame(d.pid(), d.http);
    quit = true;
    for (auto& t : readers) t.join();
    state.counters["stream_MB"] = static_cast<double>(bytes.load()) / 1e6;
  }
  ::close(bml);
  state.counters["fps_alone"] = alone;
  state.counters["fps_watched"] = watched;
  state.counters["ratio"] = alone > 0 ? watched / alone : 0.0;
  state.counters["cpu_ms_per_frame_alone"] = cpu_alone;
  state.counters["cpu_ms_per_frame_watched"] = cpu_watched;
}
BENCHMARK(BM_RenderRateWithViewers)
    ->ArgNames({"viewers", "raw"})
    ->Args({1, 0})
    ->Args({8, 0})
    ->Args({1, 1})
    ->Args({8, 1})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
