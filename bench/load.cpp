// vagusd under load, the real binary (no rendering, HTTP on), for docs/SECURITY.md's claim that
// one client cannot freeze the agent for the others.
//
//  BM_Load/0: 64 well-behaved clients with mixed traffic (waits, Action Units, gaze shifts, now
//    and then a short speech), each sending its next block when the last one ended.
//  BM_Load/1: the same, plus one hostile client that runs every attack of docs/SECURITY.md in
//    turn on fresh connections (attribute floods, long speeches, pipelined big documents,
//    waits that never end left behind, idle connections, unread WebSocket pings, cross-origin
//    POSTs, hostile still and clip paths, foreign stops).
//  Both report, for the well-behaved clients: feedback lateness (arrival against the clock
//    time the feedback names) p50/p99/max in ms, blocks completed, blocks lost (no end) or
//    duplicated (two starts or ends), and vagusd's peak RSS. Target: p99 with the hostile client
//    within 2x of the run without, and under 20 ms; nothing lost or duplicated.
//
// VAGUS_LOAD_SECONDS sets the length of each run (default 20; the soak figures in
// bench/README.md are 600). VAGUS_LOAD_ATTACK=N makes the hostile client repeat attack N only
// (0-7, in the order of hostile() below), to see what each one costs the others; a list
// ("2,5") cycles through those, to find what a combination costs. The machine
// is shared with the clients: figures include them.
#include <sys/socket.h>
#include <unistd.h>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "loopback.h"
#include "vagusd_process.h"

namespace {

using Clock = std::chrono::steady_clock;
using vagus::bench::connect_to;
using vagus::bench::attr;
using vagus::bench::send_all;
using vagus::bench::VagusdProcess;

constexpr int kClients = 64;
constexpr const char* kNs = "http://www.bml-initiative.org/bml/bml-1.0";

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

constexpr int kAttacks = 8;

// The attacks to cycle through, in hostile()'s numbering: VAGUS_LOAD_ATTACK lists them
// ("3" or "2,5"); unset, empty or with no valid number, all of them.
std::vector<int> chosen_attacks() {
  std::vector<int> chosen;
  if (const char* env = std::getenv("VAGUS_LOAD_ATTACK")) {
    for (const char* p = env; *p;) {
      char* end = nullptr;
      const long n = std::strtol(p, &end, 10);
      if (end == p) {
        ++p;
        continue;
      }
      if (n >= 0 && n < kAttacks) chosen.push_back(static_cast<int>(n));
      p = end;
    }
  }
  if (chosen.empty())
    for (int n = 0; n < kAttacks; ++n) chosen.push_back(n);
  return chosen;
}

double run_seconds() {
  const char* env = std::getenv("VAGUS_LOAD_SECONDS");
  double s = env ? std::atof(env) : 20.0;
  return s > 0 ? s : 20.0;
}

// What one well-behaved client saw.
struct ClientLog {
  // (arrival on the client's clock, globalTime the feedback names), every sync point and
  // block end: lateness is arrival - origin - globalTime.
  std::vector<std::pair<double, double>> samples;
  int blocks = 0, lost = 0, duplicated = 0, misrouted = 0;
};

// The next block of a well-behaved client: mostly short waits and Action Units, a gaze shift
// now and then, a short speech rarely.
std::string mixed_block(const std::string& id, std::mt19937& rng) {
  std::uniform_real_distribution<double> len(0.05, 0.4);
  const double d = len(rng);
  const int kind = static_cast<int>(rng() % 20);
  std::string b = "<bml xmlns=\"" + std::string(kNs) +
                  "\" xmlns:bmlext=\"http://www.bml-initiative.org/bml/coreextensions-1.0\" "
                  "composition=\"MERGE\" id=\"" + id + "\">";
  char end[32];
  std::snprintf(end, sizeof end, "%.3f", d);
  if (kind == 0) {
    b += "<speech id=\"s\"><text>Nice to see you.</text></speech>";
  } else if (kind < 4) {
    b += "<gaze id=\"g\" target=\"camera\" influence=\"EYES\" start=\"0\" end=\"" +
         std::string(end) + "\"/>";
  } else if (kind < 10) {
    b += "<bmlext:faceFacs id=\"f\" au=\"12\" side=\"BOTH\" amount=\"0.5\" start=\"0\" end=\"" +
         std::string(end) + "\"/>";
  }
  b += "<wait id=\"w\" start=\"0\" end=\"" + std::string(end) + "\"/></bml>\n";
  return b;
}

void well_behaved(int port, int index, double seconds, ClientLog& log, const Clock::time_point t0) {
  int fd = connect_to(port);
  if (fd < 0) return;
  timeval tv{1, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::mt19937 rng(static_cast<unsigned>(index) * 7919u + 1u);
  const std::string mine = "c" + std::to_string(index) + "_";
  std::string buf;
  char chunk[16384];
  const auto deadline = t0 + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(seconds));
  for (int k = 0; Clock::now() < deadline; ++k) {
    const std::string id = "c" + std::to_string(index) + "_" + std::to_string(k);
    send_all(fd, mixed_block(id, rng));
    int starts = 0, ends = 0;
    const auto give_up = Clock::now() + std::chrono::seconds(10);
    while (ends == 0 && Clock::now() < give_up) {
      ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
      const double arrival = seconds_since(t0);
      if (n <= 0) continue;
      buf.append(chunk, static_cast<std::size_t>(n));
      for (std::size_t nl; (nl = buf.find('\n')) != std::string::npos;) {
        const std::string line = buf.substr(0, nl);
        buf.erase(0, nl + 1);
        const std::string fid = attr(line, "id");
        if (line.starts_with("<syncPointProgress")) {
          log.samples.emplace_back(arrival, std::atof(attr(line, "globalTime").c_str()));
        } else if (line.starts_with("<blockProgress")) {
          if (fid.starts_with(id + ":")) {
            log.samples.emplace_back(arrival, std::atof(attr(line, "globalTime").c_str()));
            if (fid.ends_with(":start")) ++starts;
            if (fid.ends_with(":end")) ++ends;
          } else if (fid.starts_with(mine)) {
            ++log.duplicated;  // feedback of an earlier block, after its end
          } else {
            ++log.misrouted;  // another client's block
          }
        }
      }
    }
    ++log.blocks;
    if (ends == 0) ++log.lost;
    if (starts > 1 || ends > 1) ++log.duplicated;
    std::this_thread::sleep_for(std::chrono::milliseconds(rng() % 50));
  }
  ::close(fd);
}

// ---- the hostile client -------------------------------------------------------------------

std::string attribute_flood() {  // ~0.9 MB, 80k attributes on one element
  std::string d = "<bml xmlns=\"" + std::string(kNs) + "\" id=\"flood\"><wait id=\"w\" end=\"0.1\"";
  for (int i = 0; i < 80000; ++i) d += " a" + std::to_string(i) + "=\"1\"";
  return d + "/></bml>\n";
}

std::string long_speeches() {  // 4 speeches of 4,096 words
  std::string d;
  for (int s = 0; s < 4; ++s) {
    d += "<bml xmlns=\"" + std::string(kNs) + "\" id=\"talk" + std::to_string(s) +
         "\" composition=\"APPEND\"><speech id=\"s\"><text>";
    for (int w = 0; w < 4096; ++w) d += "word ";
    d += "</text></speech></bml>\n";
  }
  return d;
}

std::string endless_waits() {  // 1,100 blocks that never end
  std::string d;
  for (int i = 0; i < 1100; ++i)
    d += "<bml xmlns=\"" + std::string(kNs) + "\" id=\"forever" + std::to_string(i) +
         "\"><wait id=\"w\" end=\"1000000\"/></bml>\n";
  return d;
}

// Sends without reading anything back, for at most `seconds`, then closes.
void hit(int port, const std::string& bytes, double seconds) {
  int fd = connect_to(port);
  if (fd < 0) return;
  timeval tv{static_cast<long>(seconds), 0};
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  send_all(fd, bytes);
  ::close(fd);
}

std::string ws_frame(unsigned char opcode, const std::string& payload) {
  std::string f;
  f += static_cast<char>(0x80 | opcode);
  const std::size_t n = payload.size();
  if (n < 126) {
    f += static_cast<char>(0x80 | n);
  } else if (n < 65536) {
    f += static_cast<char>(0x80 | 126);
    f += static_cast<char>(n >> 8);
    f += static_cast<char>(n & 0xff);
  } else {
    f += static_cast<char>(0x80 | 127);
    for (int i = 7; i >= 0; --i) f += static_cast<char>((n >> (8 * i)) & 0xff);
  }
  f += std::string("\x01\x02\x03\x04", 4);
  for (std::size_t i = 0; i < n; ++i) f += static_cast<char>(payload[i] ^ "\x01\x02\x03\x04"[i % 4]);
  return f;
}

// Every payload of the hostile client, built once before the clients start: the attacker's
// own work is not the daemon's, and on two cores it would compete with the clients measured.
struct Payloads {
  std::string flood = attribute_flood(), talk = long_speeches(), waits = endless_waits();
  std::string pipelined, pings =
      "GET /ws HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
  std::string crossOrigin =
      "POST /bml HTTP/1.1\r\nHost: 127.0.0.1\r\nOrigin: http://evil.example\r\n"
      "Content-Type: text/plain\r\nContent-Length: 40\r\n\r\n<?vagus clip start ../../evil.json?>\n   ";
  Payloads() {
    for (int i = 0; i < 300 && pipelined.size() < (std::size_t{300} << 20); ++i) pipelined += flood;
    const std::string megaPing = ws_frame(0x9, std::string(1 << 20, 'p'));
    for (int i = 0; i < 200; ++i) pings += megaPing;
  }
};

void hostile(const VagusdProcess& d, const Payloads& p, std::atomic<bool>& stop, int& attacks) {
  const std::vector<int> chosen = chosen_attacks();
  for (std::size_t round = 0; !stop; ++round) {
    switch (chosen[round % chosen.size()]) {
      case 0: hit(d.bml, p.flood, 2); break;
      case 1: hit(d.bml, p.talk, 2); break;
      case 2: hit(d.bml, p.pipelined, 2); break;
      case 3: hit(d.bml, p.waits, 2); break;
      case 4: {
        std::vector<int> idle;
        for (int i = 0; i < 64; ++i) idle.push_back(connect_to(d.bml));
        std::this_thread::sleep_for(std::chrono::seconds(2));
        for (int fd : idle)
          if (fd >= 0) ::close(fd);
        break;
      }
      case 5: hit(d.http, p.pings, 2); break;
      case 6: hit(d.http, p.crossOrigin, 1); break;
      case 7:
        hit(d.bml,
            "<?vagus still \xff\xfe.png?>\n<?vagus clip stop?>\n<?vagus record stop?>\n"
            "<?vagus clip start /tmp/evil.json?>\n",
            1);
        break;
    }
    ++attacks;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
}

void BM_Load(benchmark::State& state) {
  const bool withHostile = state.range(0) != 0;
  const double seconds = run_seconds();
  const Payloads payloads;
  for (auto _ : state) {
    VagusdProcess d({"--no-render", "--max-clients", "256", "--output-dir", "/tmp/vagus-load"});
    if (!d.ok()) {
      state.SkipWithError("vagusd did not start");
      return;
    }
    std::vector<ClientLog> logs(kClients);
    std::atomic<bool> stop{false};
    double rssMax = 0;
    int attacks = 0;
    const auto t0 = Clock::now();
    std::thread sampler([&] {
      while (!stop) {
        rssMax = std::max(rssMax, d.rss_mib());
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    });
    std::thread bad;
    if (withHostile) bad = std::thread([&] { hostile(d, payloads, stop, attacks); });
    std::vector<std::thread> good;
    for (int i = 0; i < kClients; ++i)
      good.emplace_back([&, i] { well_behaved(d.bml, i, seconds, logs[static_cast<std::size_t>(i)], t0); });
    for (auto& t : good) t.join();
    stop = true;
    if (bad.joinable()) bad.join();
    sampler.join();

    // The clock origin on the client's clock: the earliest feedback is the least late.
    double origin = INFINITY;
    for (const auto& l : logs)
      for (auto [arrival, gt] : l.samples) origin = std::min(origin, arrival - gt);
    std::vector<double> late;
    int blocks = 0, lost = 0, duplicated = 0, misrouted = 0;
    for (const auto& l : logs) {
      for (auto [arrival, gt] : l.samples) late.push_back((arrival - origin - gt) * 1e3);
      blocks += l.blocks;
      lost += l.lost;
      duplicated += l.duplicated;
      misrouted += l.misrouted;
    }
    std::sort(late.begin(), late.end());
    auto pct = [&](double p) {
      return late.empty() ? 0.0 : late[std::min(late.size() - 1, static_cast<std::size_t>(p * static_cast<double>(late.size())))];
    };
    state.counters["p50_ms"] = pct(0.50);
    state.counters["p99_ms"] = pct(0.99);
    state.counters["max_ms"] = late.empty() ? 0.0 : late.back();
    state.counters["blocks"] = blocks;
    state.counters["lost"] = lost;
    state.counters["duplicated"] = duplicated;
    state.counters["misrouted"] = misrouted;
    state.counters["rss_max_MiB"] = rssMax;
    state.counters["attacks"] = attacks;
    state.counters["seconds"] = seconds;
  }
}
BENCHMARK(BM_Load)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
