// vagus_http costs on the producer's side (docs/HTTP.md).
//
//  BM_JpegEncode/<w>/<h>/<noise>: one RGBA frame to JPEG at HttpOptions' default quality, as
//    publish() and /frame.jpg do. Target at 1280x720: <= 3 ms. `noise` 0 is a smooth, face-like
//    image (what the renderer produces); 1 adds per-pixel noise, the hard case for JPEG.
//  BM_Publish/<viewers>: HttpServer::publish() of a 640x480 frame with 0, 1 and 8 MJPEG
//    viewers on real loopback sockets, each read by its own thread. Timed is the publish()
//    call alone (the producer's cost: one encode whatever the number of viewers, then a post
//    to the I/O thread), at a 60 Hz pace as a renderer would call it. Counters: frames
//    encoded, skipped (I/O thread behind), delivered and dropped over all viewers.
//  BM_FramePath/<w>/<h>/<viewers>/<mjpeg>: vagusd's whole per-frame path on the render thread,
//    from the Image the renderer returns to the viewer queues and the /frame.* slot, exactly as
//    RenderSink and server/main.cpp do it: the Image becomes one shared frame, an HttpFrame on
//    its pixels, publish(), the latest-frame slot. Viewers read /stream.raw?format=rgba (no
//    encode: what is left is the hand-off, where copies would show) or /stream.mjpg (one JPEG
//    encode). Counters: CPU microseconds per frame of the publishing thread (producer_cpu_us)
//    and of the HTTP I/O thread (io_cpu_us), which a loaded machine does not inflate the way
//    it does wall time.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <pthread.h>
#include <time.h>

#include <benchmark/benchmark.h>

#include "vagus/image_io.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "loopback.h"
#include "vagus/http/http_server.h"
#include "vagus/http/live_frame.h"

namespace {

using namespace std::chrono_literals;

// A smooth skin-toned oval on a darker background with soft shading, like a rendered head;
// `noise` adds +-24 per channel from a fixed LCG.
vagus::http::HttpFrame test_frame(int w, int h, bool noise, std::uint64_t sequence = 1) {
  vagus::http::HttpFrame f;
  f.width = w;
  f.height = h;
  f.sequence = sequence;
  f.time = static_cast<double>(sequence) / 60.0;
  std::vector<std::uint8_t> rgba(static_cast<std::size_t>(w) * h * 4);
  std::uint32_t state = 2463534242u;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double u = (x - 0.5 * w) / (0.28 * w), v = (y - 0.5 * h) / (0.42 * h);
      const double r2 = u * u + v * v;
      const double shade = r2 < 1.0 ? 0.55 + 0.45 * std::sqrt(1.0 - r2) : 0.0;
      double rgb[3] = {r2 < 1.0 ? 224 * shade : 40 + 20.0 * y / h,
                       r2 < 1.0 ? 172 * shade : 44 + 20.0 * y / h,
                       r2 < 1.0 ? 150 * shade : 52 + 24.0 * y / h};
      std::uint8_t* p = &rgba[(static_cast<std::size_t>(y) * w + x) * 4];
      for (int c = 0; c < 3; ++c) {
        double value = rgb[c];
        if (noise) {
          state = state * 1664525u + 1013904223u;
          value += static_cast<double>(state >> 24) / 255.0 * 48.0 - 24.0;
        }
        p[c] = static_cast<std::uint8_t>(std::clamp(value, 0.0, 255.0));
      }
      p[3] = 255;
    }
  }
  f.rgba = vagus::http::share_pixels(std::move(rgba));
  return f;
}

void BM_JpegEncode(benchmark::State& state) {
  const auto f = test_frame(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
                            state.range(2) != 0);
  const int quality = vagus::http::HttpOptions{}.jpeg_quality;
  std::size_t bytes = 0;
  for (auto _ : state) {
    std::string error;
    auto jpeg = vagus::encode_jpeg(f.pixels(), f.width, f.height, quality, &error);
    if (jpeg.empty()) state.SkipWithError(error.c_str());
    bytes = jpeg.size();
    benchmark::DoNotOptimize(jpeg.data());
  }
  state.counters["quality"] = quality;
  state.counters["jpegKiB"] = static_cast<double>(bytes) / 1024.0;
}
BENCHMARK(BM_JpegEncode)
    ->Args({1280, 720, 0})
    ->Args({1280, 720, 1})
    ->Args({640, 480, 0})
    ->Unit(benchmark::kMillisecond);

using vagus::bench::connect_to;

// An HttpServer on its own I/O thread with `viewers` sockets that asked for `request`, each
// drained by its own thread (counting bytes in `received`); torn down in that order.
struct ViewerBench {
  asio::io_context io;
  vagus::http::HttpServer server{io, {}};
  asio::executor_work_guard<asio::io_context::executor_type> guard = asio::make_work_guard(io);
  std::thread io_thread{[this] { io.run(); }};
  std::vector<int> fds;
  std::vector<std::thread> readers;
  std::atomic<std::uint64_t> received{0};

  // false (and the benchmark skipped) when a viewer cannot be opened.
  bool open_viewers(benchmark::State& state, int viewers, const std::string& request) {
    for (int i = 0; i < viewers; ++i) {
      const int fd = connect_to(server.port());
      if (fd < 0 || ::send(fd, request.data(), request.size(), MSG_NOSIGNAL) < 0) {
        if (fd >= 0) ::close(fd);
        state.SkipWithError("cannot open a viewer");
        return false;
      }
      fds.push_back(fd);
      readers.emplace_back([fd, this] {
        std::vector<char> buf(1 << 16);
        while (true) {
          const ssize_t n = ::recv(fd, buf.data(), buf.size(), 0);
          if (n <= 0) return;
          received += static_cast<std::uint64_t>(n);
        }
      });
    }
    const auto deadline = std::chrono::steady_clock::now() + 5s;
    while (server.stats().viewers.size() < static_cast<std::size_t>(viewers) &&
           std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(1ms);
    return true;
  }
  // Frames sent to and dropped for all viewers, and the encode counters, as counters.
  void count(benchmark::State& state, int viewers) {
    const auto stats = server.stats();
    std::uint64_t sent = 0, dropped = 0;
    for (const auto& v : stats.viewers) {
      sent += v.framesSent;
      dropped += v.framesDropped;
    }
    state.counters["viewers"] = viewers;
    state.counters["encoded"] = static_cast<double>(stats.framesEncoded);
    state.counters["skipped"] = static_cast<double>(stats.framesSkipped);
    state.counters["delivered"] = static_cast<double>(sent);
    state.counters["dropped"] = static_cast<double>(dropped);
  }
  ~ViewerBench() {
    for (int fd : fds) ::shutdown(fd, SHUT_RDWR);
    for (auto& t : readers) t.join();
    for (int fd : fds) ::close(fd);
    asio::post(io, [this] {
      server.stop();
      guard.reset();
    });
    io_thread.join();
  }
};

void BM_Publish(benchmark::State& state) {
  const int viewers = static_cast<int>(state.range(0));
  ViewerBench bench;
  vagus::http::HttpServer& server = bench.server;
  if (!bench.open_viewers(state, viewers, "GET /stream.mjpg HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n")) return;

  // A few distinct frames, so nothing is cached between calls (the server keeps the JPEG of
  // the last buffer it encoded only).
  std::vector<vagus::http::HttpFrame> frames;
  for (int i = 0; i < 4; ++i) frames.push_back(test_frame(640, 480, false, 1 + i));
  std::uint64_t sequence = 0;
  auto next = std::chrono::steady_clock::now();
  for (auto _ : state) {
    auto& f = frames[sequence % frames.size()];
    f.sequence = ++sequence;
    const auto t0 = std::chrono::steady_clock::now();
    server.publish(f);
    const auto t1 = std::chrono::steady_clock::now();
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
    next += std::chrono::microseconds(16667);  // 60 Hz, as a renderer publishes
    std::this_thread::sleep_until(next);
  }
  std::this_thread::sleep_for(50ms);  // the last frames reach the viewers
  bench.count(state, viewers);
  state.counters["MiBread"] = static_cast<double>(bench.received.load()) / (1 << 20);
}
BENCHMARK(BM_Publish)
    ->Arg(0)
    ->Arg(1)
    ->Arg(8)
    ->UseManualTime()
    ->Iterations(240)
    ->Unit(benchmark::kMillisecond);

// CPU time of one thread (its own or another's), in seconds.
double thread_cpu_seconds(clockid_t clock) {
  timespec ts{};
  ::clock_gettime(clock, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void BM_FramePath(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const int viewers = static_cast<int>(state.range(2));
  const bool mjpeg = state.range(3) != 0;
  ViewerBench bench;
  vagus::http::HttpServer& server = bench.server;
  vagus::http::LatestFrame latest;  // what GET /frame.* reads in vagusd
  clockid_t io_clock{};
  ::pthread_getcpuclockid(bench.io_thread.native_handle(), &io_clock);
  const std::string request = mjpeg ? "GET /stream.mjpg HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n"
                                    : "GET /stream.raw?format=rgba HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  if (!bench.open_viewers(state, viewers, request)) return;

  const auto source = test_frame(w, h, false);
  std::uint64_t sequence = 0;
  double producer_cpu = 0.0;
  const double io_cpu0 = thread_cpu_seconds(io_clock);
  auto next = std::chrono::steady_clock::now();
  for (auto _ : state) {
    // Untimed: the renderer's read-back, a new buffer each frame as draw() returns it.
    vagus::Image drawn;
    drawn.width = w;
    drawn.height = h;
    drawn.rgba = *source.rgba;
    drawn.sequence = ++sequence;
    const double time = static_cast<double>(sequence) / 60.0;
    const double c0 = thread_cpu_seconds(CLOCK_THREAD_CPUTIME_ID);
    const auto t0 = std::chrono::steady_clock::now();
    // RenderSink: the read-back becomes the one shared frame.
    auto frame = std::make_shared<const vagus::Image>(std::move(drawn));
    // vagusd's frame listener.
    auto shared = vagus::http::share_frame(frame, time);
    server.publish(*shared);
    latest.set(std::move(shared));
    const auto t1 = std::chrono::steady_clock::now();
    producer_cpu += thread_cpu_seconds(CLOCK_THREAD_CPUTIME_ID) - c0;
    state.SetIterationTime(std::chrono::duration<double>(t1 - t0).count());
    next += std::chrono::microseconds(16667);  // 60 Hz, as a renderer publishes
    std::this_thread::sleep_until(next);
  }
  std::this_thread::sleep_for(50ms);  // the last frames reach the viewers
  const double io_cpu = thread_cpu_seconds(io_clock) - io_cpu0;
  const double frames = static_cast<double>(std::max<std::uint64_t>(1, sequence));
  bench.count(state, viewers);
  state.counters["producer_cpu_us"] = 1e6 * producer_cpu / frames;
  state.counters["io_cpu_us"] = 1e6 * io_cpu / frames;
}
BENCHMARK(BM_FramePath)
    ->ArgNames({"w", "h", "viewers", "mjpeg"})
    ->Args({640, 480, 0, 0})
    ->Args({640, 480, 1, 0})
    ->Args({640, 480, 8, 0})
    ->Args({640, 480, 1, 1})
    ->Args({640, 480, 8, 1})
    ->Args({1920, 1080, 0, 0})
    ->Args({1920, 1080, 1, 0})
    ->Args({1920, 1080, 8, 0})
    ->UseManualTime()
    ->Iterations(240)
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
