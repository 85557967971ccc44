// BML over a message broker against TCP, in the same run (docs/BROKER.md).
//
//  BM_FeedbackLatencyBrokerVsTcp: an in-process vagusd (real time) with its StompBridge, and a
//    private ActiveMQ started here (only a STOMP connector on a free port, nothing persisted).
//    Blocks with a head nod (seven sync points each) go alternately over a TCP connection and
//    over the broker (published on asap.bml.request by a second STOMP client, which reads
//    asap.bml.feedback). Latency: from a sync point's scheduled time (the daemon's clock origin
//    plus its globalTime) to the moment its feedback is read, on the socket or from the
//    broker. Reports p50 and p99 of each path in milliseconds, and prints them. Skips, saying
//    why, where no Java or no ActiveMQ is installed or the broker does not come up.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "loopback.h"
#include "vagus/server/daemon.h"
#include "vagus/stomp/bridge.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

constexpr int kBlocksPerPath = 40;
constexpr auto kBlockGap = 60ms;      // between two blocks (alternating paths)
constexpr double kBrokerStartSeconds = 90.0;

std::uint16_t free_port() {
  asio::io_context io;
  asio::ip::tcp::acceptor a(io, {asio::ip::make_address("127.0.0.1"), 0});
  return a.local_endpoint().port();
}

bool port_open(std::uint16_t port) {
  asio::io_context io;
  asio::ip::tcp::socket s(io);
  boost::system::error_code ec;
  s.connect({asio::ip::make_address("127.0.0.1"), port}, ec);
  return !ec;
}

std::string java_binary() {
  if (const char* home = std::getenv("JAVA_HOME"); home && *home) {
    fs::path p = fs::path(home) / "bin" / "java";
    if (::access(p.c_str(), X_OK) == 0) return p;
  }
  for (const char* p : {"/usr/bin/java", "/usr/local/bin/java"})
    if (::access(p, X_OK) == 0) return p;
  return {};
}

// A private ActiveMQ in a temporary folder, stopped (SIGTERM, then SIGKILL) at scope end.
class Broker {
 public:
  Broker(const std::string& java, const std::string& home, std::uint16_t port)
      : dir_(fs::temp_directory_path() / ("vagus-bench-broker-" + std::to_string(::getpid()))) {
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "conf");
    fs::create_directories(dir_ / "data");
    std::ofstream(dir_ / "conf" / "activemq.xml")
        << "<beans xmlns=\"http://www.springframework.org/schema/beans\" "
           "xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
           "xsi:schemaLocation=\"http://www.springframework.org/schema/beans "
           "http://www.springframework.org/schema/beans/spring-beans-2.0.xsd "
           "http://activemq.apache.org/schema/core "
           "http://activemq.apache.org/schema/core/activemq-core.xsd\"><broker "
           "xmlns=\"http://activemq.apache.org/schema/core\" useJmx=\"false\" "
           "persistent=\"false\" brokerName=\"vagus-bench\" dataDirectory=\""
        << (dir_ / "data").string()
        << "\"><transportConnectors><transportConnector name=\"stomp\" "
           "uri=\"stomp://127.0.0.1:"
        << port << "\"/></transportConnectors></broker></beans>\n";
    std::vector<std::string> argv = {java, "-Xms64m", "-Xmx256m",
                                     "-Dactivemq.classpath=" + (dir_ / "conf").string(),
                                     "-Dactivemq.home=" + home, "-Dactivemq.base=" + dir_.string(),
                                     "-Dactivemq.conf=" + (dir_ / "conf").string(),
                                     "-Dactivemq.data=" + (dir_ / "data").string(), "-jar",
                                     home + "/bin/activemq.jar", "start",
                                     "xbean:file:" + (dir_ / "conf" / "activemq.xml").string()};
    pid_ = ::fork();
    if (pid_ == 0) {
      int fd = ::open((dir_ / "broker.log").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
      if (fd >= 0) ::dup2(fd, 1), ::dup2(fd, 2), ::close(fd);
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      std::_Exit(127);
    }
    auto until = Clock::now() + std::chrono::duration<double>(kBrokerStartSeconds);
    while (Clock::now() < until && !port_open(port)) std::this_thread::sleep_for(200ms);
    up_ = port_open(port);
  }
  ~Broker() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int status = 0;
      for (int i = 0; i < 100 && ::waitpid(pid_, &status, WNOHANG) == 0; ++i)
        std::this_thread::sleep_for(50ms);
      if (::waitpid(pid_, &status, WNOHANG) == 0) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
      }
    }
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  bool up() const { return up_; }

 private:
  fs::path dir_;
  pid_t pid_ = -1;
  bool up_ = false;
};

std::string nod(const std::string& id) {
  return "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"" + id +
         "\" composition=\"MERGE\"><head id=\"h1\" lexeme=\"NOD\" start=\"0.2\" end=\"0.6\"/>"
         "</bml>\n";
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

struct Samples {
  std::mutex m;
  std::vector<double> ms;
  int ends = 0;
  // One feedback line read at `at`: a sync point's lateness, and block ends counted.
  void take(const std::string& line, Clock::time_point at, Clock::time_point origin) {
    std::lock_guard lock(m);
    if (line.find("<syncPointProgress") != std::string::npos) {
      std::string t = vagus::bench::attr(line, "globalTime");
      if (t.empty()) return;
      auto due = origin + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(std::atof(t.c_str())));
      ms.push_back(std::chrono::duration<double, std::milli>(at - due).count());
    } else if (line.find("<blockProgress") != std::string::npos &&
               vagus::bench::attr(line, "id").ends_with(":end")) {
      ++ends;
    }
  }
};

void BM_FeedbackLatencyBrokerVsTcp(benchmark::State& state) {
  const std::string java = java_binary();
  const char* homeEnv = std::getenv("VAGUS_ACTIVEMQ_HOME");
  const std::string home = homeEnv && *homeEnv ? homeEnv : "/usr/share/activemq";
  std::string why;
  if (java.empty()) why = "no Java (default-jre-headless): no broker";
  else if (!fs::exists(home + "/bin/activemq.jar")) why = "no ActiveMQ at " + home;
  if (!why.empty()) {
    std::printf("bench_broker: skipped: %s\n", why.c_str());
    state.SkipWithError(why.c_str());
    for (auto _ : state) {
    }
    return;
  }
  const std::uint16_t port = free_port();
  Broker broker(java, home, port);
  if (!broker.up()) {
    std::printf("bench_broker: skipped: the broker did not come up within %.0f s\n",
                kBrokerStartSeconds);
    state.SkipWithError("no broker");
    for (auto _ : state) {
    }
    return;
  }

  vagus::server::DaemonOptions o;
  o.bmlPort = 0;
  o.handleSignals = false;
  o.tokenFilePath = "-";
  vagus::server::Daemon daemon(o);
  if (!daemon.listen().ok()) {
    state.SkipWithError("cannot listen");
    return;
  }
  vagus::stomp::BridgeOptions so;
  so.client.port = port;
  auto bridge = std::make_shared<vagus::stomp::StompBridge>(
      daemon.io_context(), so,
      [&daemon](std::string text, vagus::server::ExternalCallback cb, std::string owner) {
        daemon.submit(std::move(text), std::move(cb), std::move(owner));
      });
  daemon.on_shutdown([bridge] { bridge->stop(); });
  asio::post(daemon.io_context(), [bridge] { bridge->start(); });
  std::thread daemonThread([&] { daemon.run(); });
  const auto origin = daemon.clock_origin();

  // The broker's other client: publishes requests, reads feedback.
  Samples overBroker, overTcp;
  asio::io_context io;
  auto work = asio::make_work_guard(io);
  std::atomic<bool> subscribed{false};
  std::shared_ptr<vagus::stomp::StompClient> client;
  vagus::stomp::ClientOptions co;
  co.port = port;
  co.subscriptions = {vagus::stomp::destination_of(vagus::stomp::kDefaultFeedbackTopic)};
  vagus::stomp::ClientHandlers h;
  h.on_message = [&](const vagus::stomp::Frame& f, std::size_t, std::uint64_t session) {
    overBroker.take(f.body, Clock::now(), origin);
    if (auto a = f.header("ack")) client->ack(*a, session);
  };
  h.log = [&](const std::string& l) {
    if (l.find("subscribed") != std::string::npos) subscribed = true;
  };
  client = std::make_shared<vagus::stomp::StompClient>(io, co, h);
  asio::post(io, [&] { client->start(); });
  std::thread clientThread([&] { io.run(); });
  auto publish = [&](std::string doc) {
    asio::post(io, [&client, doc = std::move(doc)]() mutable {
      client->publish(vagus::stomp::destination_of(vagus::stomp::kDefaultRequestTopic),
                      std::move(doc));
    });
  };

  // Until both sides are subscribed, a warm-up block goes round (the daemon's subscription
  // is seen by its first feedback).
  auto until = Clock::now() + 60s;
  while (!subscribed && Clock::now() < until) std::this_thread::sleep_for(50ms);
  for (int i = 0; Clock::now() < until; ++i) {
    publish(nod("warm" + std::to_string(i)));
    std::this_thread::sleep_for(1s);
    std::lock_guard lock(overBroker.m);
    if (overBroker.ends > 0) break;
  }
  {
    std::lock_guard lock(overBroker.m);
    overBroker.ms.clear();
    overBroker.ends = 0;
  }

  int fd = vagus::bench::connect_to(daemon.bml_port());
  std::atomic<bool> reading{true};
  std::thread tcpReader([&] {
    std::string buf;
    char chunk[4096];
    while (reading) {
      ssize_t n = ::recv(fd, chunk, sizeof chunk, 0);
      if (n <= 0) break;
      auto at = Clock::now();
      buf.append(chunk, static_cast<std::size_t>(n));
      for (auto nl = buf.find('\n'); nl != std::string::npos; nl = buf.find('\n')) {
        overTcp.take(buf.substr(0, nl), at, origin);
        buf.erase(0, nl + 1);
      }
    }
  });

  for (auto _ : state) {
    for (int i = 0; i < kBlocksPerPath; ++i) {
      vagus::bench::send_all(fd, nod("tcp" + std::to_string(i)));
      std::this_thread::sleep_for(kBlockGap / 2);
      publish(nod("amq" + std::to_string(i)));
      std::this_thread::sleep_for(kBlockGap / 2);
    }
    auto end = Clock::now() + 20s;
    while (Clock::now() < end) {
      {
        std::lock_guard a(overBroker.m), b(overTcp.m);
        if (overBroker.ends >= kBlocksPerPath && overTcp.ends >= kBlocksPerPath) break;
      }
      std::this_thread::sleep_for(20ms);
    }
  }
  reading = false;
  ::shutdown(fd, SHUT_RDWR);
  tcpReader.join();
  ::close(fd);
  asio::post(io, [&] {
    client->stop();
    work.reset();
  });
  clientThread.join();
  daemon.request_shutdown();
  daemonThread.join();

  std::lock_guard a(overBroker.m), b(overTcp.m);
  const double tp50 = percentile(overTcp.ms, 0.5), tp99 = percentile(overTcp.ms, 0.99);
  const double bp50 = percentile(overBroker.ms, 0.5), bp99 = percentile(overBroker.ms, 0.99);
  state.counters["tcp_p50_ms"] = tp50;
  state.counters["tcp_p99_ms"] = tp99;
  state.counters["broker_p50_ms"] = bp50;
  state.counters["broker_p99_ms"] = bp99;
  state.counters["tcp_samples"] = static_cast<double>(overTcp.ms.size());
  state.counters["broker_samples"] = static_cast<double>(overBroker.ms.size());
  std::printf(
      "bench_broker: feedback latency, %zu sync points over TCP: p50 %.3f ms, p99 %.3f ms; "
      "%zu over ActiveMQ (STOMP): p50 %.3f ms, p99 %.3f ms (%d of %d blocks ended)\n",
      overTcp.ms.size(), tp50, tp99, overBroker.ms.size(), bp50, bp99, overBroker.ends,
      kBlocksPerPath);
  if (overBroker.ends < kBlocksPerPath || overTcp.ends < kBlocksPerPath)
    state.SkipWithError("feedback missing");
}
BENCHMARK(BM_FeedbackLatencyBrokerVsTcp)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
