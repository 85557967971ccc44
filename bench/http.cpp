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
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <benchmark/benchmark.h>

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
#include "vagus/image_io.h"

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
  f.rgba.resize(static_cast<std::size_t>(w) * h * 4);
  std::uint32_t state = 2463534242u;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double u = (x - 0.5 * w) / (0.28 * w), v = (y - 0.5 * h) / (0.42 * h);
      const double r2 = u * u + v * v;
      const double shade = r2 < 1.0 ? 0.55 + 0.45 * std::sqrt(1.0 - r2) : 0.0;
      double rgb[3] = {r2 < 1.0 ? 224 * shade : 40 + 20.0 * y / h,
                       r2 < 1.0 ? 172 * shade : 44 + 20.0 * y / h,
                       r2 < 1.0 ? 150 * shade : 52 + 24.0 * y / h};
      std::uint8_t* p = &f.rgba[(static_cast<std::size_t>(y) * w + x) * 4];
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
  return f;
}

void BM_JpegEncode(benchmark::State& state) {
  const auto f = test_frame(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
                            state.range(2) != 0);
  vagus::Frame frame;
  frame.width = f.width;
  frame.height = f.height;
  frame.rgba = f.rgba;
  const int quality = vagus::http::HttpOptions{}.jpeg_quality;
  std::size_t bytes = 0;
  for (auto _ : state) {
    std::string error;
    auto jpeg = vagus::encode_jpeg(frame, quality, &error);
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

void BM_Publish(benchmark::State& state) {
  const int viewers = static_cast<int>(state.range(0));
  asio::io_context io;
  vagus::http::HttpServer server(io, {});
  auto guard = asio::make_work_guard(io);
  std::thread io_thread([&] { io.run(); });

  // Each viewer: a socket that asked for /stream.mjpg, drained by its own thread.
  std::vector<int> fds;
  std::vector<std::thread> readers;
  std::atomic<std::uint64_t> received{0};
  const std::string request = "GET /stream.mjpg HTTP/1.1\r\nHost: bench\r\n\r\n";
  for (int i = 0; i < viewers; ++i) {
    const int fd = connect_to(server.port());
    if (fd < 0) {
      state.SkipWithError("cannot connect");
      break;
    }
    if (::send(fd, request.data(), request.size(), MSG_NOSIGNAL) < 0) {
      state.SkipWithError("cannot send the request");
      break;
    }
    fds.push_back(fd);
    readers.emplace_back([fd, &received] {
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

  // A few distinct frames, so nothing is cached between calls.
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
  state.counters["MiBread"] = static_cast<double>(received.load()) / (1 << 20);

  for (int fd : fds) ::shutdown(fd, SHUT_RDWR);
  for (auto& t : readers) t.join();
  for (int fd : fds) ::close(fd);
  asio::post(io, [&] {
    server.stop();
    guard.reset();
  });
  io_thread.join();
}
BENCHMARK(BM_Publish)
    ->Arg(0)
    ->Arg(1)
    ->Arg(8)
    ->UseManualTime()
    ->Iterations(240)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
