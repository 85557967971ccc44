// The face outputs (docs/OUTPUTS.md): the cost of one frame of every output at 60 Hz (map the
// state through the ARKit mapping, encode the LiveLink packet and the VMC bundle, send both on
// loopback), and the latency from the clock thread's tick() to the datagram's arrival at a
// receiver on loopback, through the sink's queue and worker.
#include <benchmark/benchmark.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "vagus/outputs/face_output_sink.h"
#include "vagus/outputs/livelink.h"
#include "vagus/outputs/vmc.h"

using namespace vagus;
using namespace vagus::outputs;

namespace {

// A face mid-expression: a smile with the jaw open, a blink half way, the eyes off centre.
FaceState busy_state() {
  FaceState s;
  for (int au : {1, 2, 6, 12, 25, 26}) s.actionUnits.set(au, Side::Both, 0.6f);
  s.actionUnits.set(45, Side::Both, 0.5f);
  s.leftEye = {0.2f, -0.05f, 0.5f};
  s.rightEye = {0.18f, -0.05f, 0.5f};
  s.head = {0.1f, 0.05f, 0.02f};
  s.effectors.skinTone = 0.6f;
  return s;
}

// A UDP socket on 127.0.0.1 with a free port, drained by nobody unless asked.
struct Receiver {
  int fd = -1;
  std::uint16_t port = 0;
  Receiver() {
    fd = ::socket(AF_INET, SOCK_DGRAM, 0);
    int big = 4 << 20;
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t n = sizeof a;
    if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n) != 0)
      throw std::runtime_error("no UDP port");
    port = ntohs(a.sin_port);
  }
  ~Receiver() { ::close(fd); }
  // Everything waiting, without blocking.
  void drain() {
    char buf[65536];
    while (::recv(fd, buf, sizeof buf, MSG_DONTWAIT) > 0) {
    }
  }
  bool wait_one(int timeoutMs) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, timeoutMs) <= 0) return false;
    char buf[65536];
    return ::recv(fd, buf, sizeof buf, 0) > 0;
  }
};

void BM_MapFrame(benchmark::State& st) {
  FaceChannelMapper mapper;
  const FaceState s = busy_state();
  for (auto _ : st) benchmark::DoNotOptimize(mapper.map(s));
}
BENCHMARK(BM_MapFrame);

void BM_EncodeLiveLink(benchmark::State& st) {
  const FaceChannels c = FaceChannelMapper().map(busy_state());
  std::vector<std::uint8_t> packet;
  double t = 0;
  for (auto _ : st) {
    encode_livelink(c, livelink_frame_time(t += 1.0 / 60, 60.0), "vagusd", "ict-facekit", packet);
    benchmark::DoNotOptimize(packet.data());
  }
  st.counters["bytes"] = static_cast<double>(packet.size());
}
BENCHMARK(BM_EncodeLiveLink);

void BM_EncodeVmc(benchmark::State& st) {
  const FaceChannels c = FaceChannelMapper().map(busy_state());
  std::size_t bytes = 0;
  for (auto _ : st) {
    auto b = encode_vmc_bundle(vmc_blends(c, VmcNames::Vrm0), vmc_bones(c), 1.0);
    bytes = b.size();
    benchmark::DoNotOptimize(b.data());
  }
  st.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_EncodeVmc);

// What the worker does per frame with both outputs on: map once, encode and send each.
void BM_AllOutputsPerFrame(benchmark::State& st) {
  Receiver ll, vmc;
  FaceChannelMapper mapper;
  LiveLinkOutput livelink({"127.0.0.1", ll.port}, 60.0, 0.0, "ict-facekit", "vagusd");
  VmcOutput v({"127.0.0.1", vmc.port}, VmcNames::Vrm0, 0.0);
  const FaceState s = busy_state();
  double t = 0;
  int i = 0;
  for (auto _ : st) {
    t += 1.0 / 60;
    const FaceChannels c = mapper.map(s);
    benchmark::DoNotOptimize(livelink.send(t, c));
    benchmark::DoNotOptimize(v.send(t, c));
    if (++i % 64 == 0) {
      st.PauseTiming();
      ll.drain();
      vmc.drain();
      st.ResumeTiming();
    }
  }
  // The share of one core at 60 Hz.
  st.counters["frames"] = benchmark::Counter(static_cast<double>(st.iterations()));
}
BENCHMARK(BM_AllOutputsPerFrame);

// tick() on this thread (the clock thread's call) to the LiveLink datagram arriving at a
// receiver on loopback: the queue, the worker's mapping and encoding, the kernel's UDP path.
void BM_TickToReceiverLatency(benchmark::State& st) {
  Receiver rx;
  std::vector<std::unique_ptr<FaceOutput>> outs;
  outs.push_back(std::make_unique<LiveLinkOutput>(HostPort{"127.0.0.1", rx.port}, 60.0, 0.0,
                                                  "ict-facekit", "vagusd"));
  FaceOutputSink sink(std::move(outs));
  sink.start();
  const FaceState s = busy_state();
  std::vector<double> us;
  us.reserve(4096);
  double t = 0;
  double tickUs = 0;
  for (auto _ : st) {
    const auto t0 = std::chrono::steady_clock::now();
    sink.tick(t += 1.0 / 60, s);
    const auto t1 = std::chrono::steady_clock::now();
    if (!rx.wait_one(1000)) {
      st.SkipWithError("no datagram within 1 s");
      break;
    }
    const auto t2 = std::chrono::steady_clock::now();
    tickUs += std::chrono::duration<double, std::micro>(t1 - t0).count();
    us.push_back(std::chrono::duration<double, std::micro>(t2 - t0).count());
  }
  sink.stop();
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  auto pct = [&](double p) { return us[std::min(us.size() - 1, static_cast<std::size_t>(p * us.size()))]; };
  st.counters["p50_us"] = pct(0.50);
  st.counters["p99_us"] = pct(0.99);
  st.counters["max_us"] = us.back();
  st.counters["tick_us"] = tickUs / static_cast<double>(us.size());
}
BENCHMARK(BM_TickToReceiverLatency)->Iterations(2000)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
