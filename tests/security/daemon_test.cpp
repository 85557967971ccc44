// Attacks on the BML port and the daemon's limits (docs/DAEMON.md, "Token and protected
// mode", "Limits"), each against the real vagusd: the refusal, or that another client's block
// still runs.
#include "vagus_tool_paths.h"  // generated: the programs built
#include <gtest/gtest.h>

#include <ifaddrs.h>
#include <net/if.h>
#include <sys/stat.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "daemon_process.h"

namespace {

using vagus::testing::Clock;
using vagus::testing::Connection;
using vagus::testing::DaemonProcess;
using vagus::testing::Environment;
using vagus::testing::Feedback;
using vagus::testing::Rendering;

constexpr const char* kToken = "s3cret-token_for.tests";

std::string bml(const std::string& id, const std::string& body) {
  return "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"" + id + "\">" + body +
         "</bml>\n";
}

// A private XDG_RUNTIME_DIR, so that parallel tests and the user's own daemons never meet.
class RuntimeDir {
 public:
  RuntimeDir() {
    char tmpl[] = "/tmp/vagus-sec-XXXXXX";
    if (!::mkdtemp(tmpl)) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~RuntimeDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  Environment env() const { return {{"XDG_RUNTIME_DIR", path_}}; }
  std::string token_file(int port) const { return path_ + "/vagus/token-" + std::to_string(port); }

 private:
  std::string path_;
};

struct ProcessResult {
  int status = -1;  // exit status; -1: killed or timed out
  std::string output;  // stdout and stderr together
};

// Runs a program to its end (or kills it after `timeout`), with `env` added to ours.
ProcessResult run_program(std::vector<std::string> argv, const Environment& env,
                          double timeout = 30.0, const std::vector<std::string>& unset = {}) {
  int out[2];
  if (::pipe(out) != 0) throw std::runtime_error("pipe failed");
  pid_t pid = ::fork();
  if (pid == 0) vagus::testing::exec_child(std::move(argv), env, out, true, unset);
  ::close(out[1]);
  ProcessResult r;
  auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(timeout));
  while (Clock::now() < deadline) {
    pollfd p{out[0], POLLIN, 0};
    if (::poll(&p, 1, 100) <= 0) continue;
    char buf[4096];
    ssize_t n = ::read(out[0], buf, sizeof buf);
    if (n <= 0) break;
    r.output.append(buf, static_cast<std::size_t>(n));
  }
  ::close(out[0]);
  int status = 0;
  if (::waitpid(pid, &status, WNOHANG) == 0) {
    while (Clock::now() < deadline && ::waitpid(pid, &status, WNOHANG) == 0)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (::waitpid(pid, &status, WNOHANG) == 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return r;
    }
  }
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

long rss_kib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);)
    if (line.starts_with("VmRSS:")) return std::atol(line.c_str() + 6);
  return -1;
}

bool is_warning_with(const Feedback& f, const std::string& text) {
  return f.element == "warningFeedback" && f.raw.find(text) != std::string::npos;
}

// The first IPv4 address of this machine that is not loopback, or "".
std::string non_loopback_ipv4() {
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return {};
  std::string found;
  for (ifaddrs* i = list; i && found.empty(); i = i->ifa_next) {
    if (!i->ifa_addr || i->ifa_addr->sa_family != AF_INET || (i->ifa_flags & IFF_LOOPBACK) ||
        !(i->ifa_flags & IFF_UP))
      continue;
    char text[INET_ADDRSTRLEN];
    auto* a = reinterpret_cast<sockaddr_in*>(i->ifa_addr);
    if (::inet_ntop(AF_INET, &a->sin_addr, text, sizeof text)) found = text;
  }
  ::freeifaddrs(list);
  return found;
}

}  // namespace

// Protected mode: a non-loopback bind without a token does not start, and says how to give one.
TEST(DaemonSecurity, NonLoopbackBindWithoutTokenRefusesToStart) {
  RuntimeDir dir;
  auto r = run_program({VAGUSD_PATH, "--bind", "0.0.0.0", "--bml-port", "0", "--no-render",
                        "--no-http"},
                       dir.env(), 20.0);
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.status, -1) << "vagusd did not exit: " << r.output;
  EXPECT_NE(r.output.find("protected mode"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--token"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("bml-port="), std::string::npos) << r.output;
}

// With a token, a non-loopback bind starts, warns loudly, and prints the panel URL with it.
TEST(DaemonSecurity, NonLoopbackBindWithTokenWarns) {
  RuntimeDir dir;
  auto r = run_program({VAGUSD_PATH, "--bind", "0.0.0.0", "--bml-port", "0", "--http-port", "0",
                        "--no-render", "--token", kToken, "--shutdown-timeout", "0.2"},
                       dir.env(), 3.0);  // killed after 3 s: what it printed by then counts
  EXPECT_NE(r.output.find("bml-port="), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("WARNING: listening on 0.0.0.0"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(std::string("?token=") + kToken), std::string::npos) << r.output;
}

TEST(DaemonSecurity, WithTokenBmlWithoutAuthIsRefusedAndClosed) {
  RuntimeDir dir;
  DaemonProcess d({"--virtual-time", "--no-http", "--token", kToken}, Rendering::Off, dir.env());
  {
    // A plain BML client, as on an open daemon.
    Connection c(d.port());
    c.send(bml("b1", "<wait id=\"w\" end=\"1\"/>"));
    auto got = c.until([](const Feedback& f) { return f.element == "warningFeedback"; });
    EXPECT_TRUE(is_warning_with(got.back(), "vagus auth TOKEN")) << got.back().raw;
    EXPECT_TRUE(c.at_eof());
  }
  {
    Connection c(d.port());
    c.send("<?vagus auth wrong-token?>\n" + bml("b2", "<wait id=\"w\" end=\"1\"/>"));
    auto got = c.until([](const Feedback& f) { return f.element == "warningFeedback"; });
    EXPECT_TRUE(is_warning_with(got.back(), "wrong token")) << got.back().raw;
    EXPECT_TRUE(c.at_eof());
  }
  {
    // A prefix of the right token is not the token.
    Connection c(d.port());
    c.send("<?vagus auth " + std::string(kToken).substr(0, 5) + "?>\n");
    auto got = c.until([](const Feedback& f) { return f.element == "warningFeedback"; });
    EXPECT_TRUE(is_warning_with(got.back(), "wrong token")) << got.back().raw;
  }
  {
    // An endless first line is cut off at the auth line's limit, not buffered.
    Connection c(d.port());
    c.send("<?vagus auth " + std::string(100000, 'a'));
    auto got = c.until([](const Feedback& f) { return f.element == "warningFeedback"; });
    EXPECT_TRUE(is_warning_with(got.back(), "longer than")) << got.back().raw;
  }
  // None of them was performed.
  Connection ok(d.port());
  ok.send(std::string("<?vagus auth ") + kToken + "?>\n");
  auto status = ok.status();
  EXPECT_EQ(vagus::testing::status_value(status, "documents"), 0) << status;
  EXPECT_EQ(vagus::testing::status_value(status, "refusedAuth"), 4) << status;
}

TEST(DaemonSecurity, WithTokenAuthLineOpensTheStream) {
  RuntimeDir dir;
  DaemonProcess d({"--virtual-time", "--no-http", "--token", kToken}, Rendering::Off, dir.env());
  Connection c(d.port());
  // The auth line and the first document in one write: what follows the line is framed.
  c.send(std::string("  <?vagus auth ") + kToken + "?>" + bml("b1", "<wait id=\"w\" end=\"1\"/>"));
  auto got = c.advance(2.0);
  bool ended = false;
  for (const auto& f : got) ended |= f.id == "b1:end";
  EXPECT_TRUE(ended);
  // A second auth line is accepted and ignored.
  c.send(std::string("<?vagus auth ") + kToken + "?>\n");
  for (const auto& f : c.barrier()) EXPECT_NE(f.element, "warningFeedback") << f.raw;
}

// On a loopback bind with no token, standard BML clients work unchanged (no auth line), and a
// client that sends one anyway is not refused.
TEST(DaemonSecurity, LoopbackWithoutTokenStaysOpen) {
  RuntimeDir dir;
  DaemonProcess d({"--virtual-time", "--no-http"}, Rendering::Off, dir.env());
  Connection c(d.port());
  c.send("<?vagus auth anything?>\n" + bml("b1", "<wait id=\"w\" end=\"1\"/>"));
  auto got = c.advance(2.0);
  bool ended = false;
  for (const auto& f : got) {
    ended |= f.id == "b1:end";
    EXPECT_NE(f.element, "warningFeedback") << f.raw;
  }
  EXPECT_TRUE(ended);
  EXPECT_FALSE(std::filesystem::exists(dir.token_file(d.port())));
}

// The token file: per port (parallel daemons do not collide), mode 0600 in a 0700 directory,
// holding the token, removed at shutdown.
TEST(DaemonSecurity, TokenFileIsPrivatePerPortAndRemovedAtShutdown) {
  RuntimeDir dir;
  DaemonProcess a({"--no-http", "--token", kToken}, Rendering::Off, dir.env());
  DaemonProcess b({"--no-http", "--token", "auto"}, Rendering::Off, dir.env());
  ASSERT_NE(a.port(), b.port());
  const std::string fa = dir.token_file(a.port()), fb = dir.token_file(b.port());
  struct stat st {};
  ASSERT_EQ(::lstat(fa.c_str(), &st), 0) << fa;
  EXPECT_TRUE(S_ISREG(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  ASSERT_EQ(::stat((dir.path() + "/vagus").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0700u);
  EXPECT_EQ(vagus::testing::read_file(fa), std::string(kToken) + "\n");
  const std::string generated = vagus::testing::read_file(fb);
  EXPECT_EQ(generated.size(), 49u) << generated;  // 48 hex digits and a newline
  EXPECT_NE(generated, std::string(kToken) + "\n");
  a.signal(SIGTERM);
  EXPECT_EQ(a.wait_exit(10.0), 0);
  EXPECT_FALSE(std::filesystem::exists(fa));
  EXPECT_TRUE(std::filesystem::exists(fb));
}

// A symlink planted where the token file goes is replaced, not followed.
TEST(DaemonSecurity, TokenFileDoesNotFollowAPlantedSymlink) {
  RuntimeDir dir;
  DaemonProcess probe({"--no-http", "--token", kToken}, Rendering::Off, dir.env());
  const int port = probe.port();
  probe.signal(SIGTERM);
  ASSERT_EQ(probe.wait_exit(10.0), 0);
  const std::string victim = dir.path() + "/victim";
  std::ofstream(victim) << "precious\n";
  std::filesystem::create_symlink(victim, dir.token_file(port));
  // The same port again: the stale link is where its file goes.
  auto r = run_program({VAGUSD_PATH, "--bml-port", std::to_string(port), "--no-render",
                        "--no-http", "--token", kToken},
                       dir.env(), 2.0);
  EXPECT_NE(r.output.find("bml-port="), std::string::npos) << r.output;
  EXPECT_EQ(vagus::testing::read_file(victim), "precious\n");
}

// vagus-send finds the token by itself: the per-port file, else VAGUS_TOKEN, else --token.
TEST(DaemonSecurity, VagusSendFindsTheToken) {
  RuntimeDir dir;
  DaemonProcess d({"--virtual-time", "--no-http", "--token", kToken}, Rendering::Off, dir.env());
  const std::string file = dir.path() + "/one.bml";
  std::ofstream(file) << bml("s1", "<wait id=\"w\" start=\"0\" end=\"0.5\"/>");
  auto send = [&](std::vector<std::string> extra, const Environment& env) {
    std::vector<std::string> argv = {VAGUS_SEND_PATH, "--port", std::to_string(d.port()),
                                     "--advance", "0.25", "--timeout", "20", "--strict"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    argv.push_back(file);
    return run_program(argv, env, 30.0, {"VAGUS_TOKEN"});
  };
  auto fromFile = send({}, dir.env());
  EXPECT_EQ(fromFile.status, 0) << fromFile.output;
  EXPECT_NE(fromFile.output.find("s1:end"), std::string::npos) << fromFile.output;

  RuntimeDir elsewhere;  // no token file there
  auto none = send({}, elsewhere.env());
  EXPECT_NE(none.status, 0) << none.output;
  EXPECT_NE(none.output.find("vagus auth TOKEN"), std::string::npos) << none.output;

  Environment env = elsewhere.env();
  env.emplace_back("VAGUS_TOKEN", kToken);
  auto fromEnv = send({}, env);
  EXPECT_EQ(fromEnv.status, 0) << fromEnv.output;
  auto fromArg = send({"--token", kToken}, elsewhere.env());
  EXPECT_EQ(fromArg.status, 0) << fromArg.output;
}

// 300 pipelined 0.9 MB documents: the socket is no longer read while the clock thread is
// behind, so memory stays bounded; SIGTERM ends the daemon within shutdown-timeout behind the
// backlog.
TEST(DaemonSecurity, PipelinedBigDocumentsAreHeldBackAndShutdownOvertakesThem) {
  constexpr int kDocuments = 300;
  constexpr double kShutdownTimeout = 1.0;
  // The smallest input queue (1 KiB): every document framed holds the socket until the clock
  // thread has taken it, so the pause and the resume are exercised 300 times however fast this
  // machine parses. (With the default 4 MiB, a machine whose large-document pool refuses these
  // documents as fast as loopback delivers them never falls behind, and never pauses.)
  DaemonProcess d({"--no-http", "--shutdown-timeout", "1", "--max-input-queue", "1024"});
  const long before = rss_kib(d.pid());
  ASSERT_GT(before, 0);
  // Thousands of foreign attributes: each document costs the parse some milliseconds, the
  // network next to nothing, so without backpressure the inbox grows by hundreds of
  // megabytes.
  std::string attrs;
  for (int i = 0; attrs.size() < 900 * 1000; ++i)
    attrs += " x:a" + std::to_string(i) + "=\"" + std::string(290, 'v') + "\"";
  Connection c(d.port());
  std::atomic<int> sent{0};
  std::atomic<bool> stop{false};
  std::thread sender([&] {
    for (int i = 0; i < kDocuments && !stop; ++i) {
      std::string doc = bml("big" + std::to_string(i),
                            "<wait id=\"w\" start=\"0\" end=\"0.01\" xmlns:x=\"urn:example:x\"" +
                                attrs + "/>");
      std::string_view rest = doc;
      while (!rest.empty() && !stop) {
        pollfd p{c.fd(), POLLOUT, 0};
        if (::poll(&p, 1, 100) <= 0) continue;
        ssize_t n = ::send(c.fd(), rest.data(), rest.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) continue;
        if (n <= 0) return;
        rest.remove_prefix(static_cast<std::size_t>(n));
      }
      ++sent;
    }
  });
  // The client reads its warnings (one per ignored attribute, capped per block), so that only
  // the input side is tested.
  std::thread reader([&] {
    char buf[65536];
    while (!stop) {
      pollfd p{c.fd(), POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      if (::recv(c.fd(), buf, sizeof buf, MSG_DONTWAIT) == 0) return;
    }
  });
  long peak = 0;
  auto until = Clock::now() + std::chrono::seconds(4);
  while (Clock::now() < until) {
    peak = std::max(peak, rss_kib(d.pid()));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Bounded: the input queue (one document) plus the framer's document and the documents in
  // the prepare pool's and the clock thread's hands, far from the 270 MB sent.
  // Under AddressSanitizer freed memory is held in quarantine (256 MB), so RSS says nothing
  // there; ThreadSanitizer's shadow memory grows with every byte touched. pausedReads below
  // still shows the socket was held back.
#if !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
  EXPECT_LT(peak - before, 48 * 1024) << "RSS grew from " << before << " KiB to " << peak
                                       << " KiB; documents sent: " << sent.load();
#endif
  {
    Connection other(d.port());
    auto status = other.status();
    // The socket was left unread while the clock thread was behind.
    EXPECT_GT(vagus::testing::status_value(status, "pausedReads"), 0) << status;
  }
  const auto term = Clock::now();
  d.signal(SIGTERM);
  const int rc = d.wait_exit(kShutdownTimeout + 5.0);
  const double took = std::chrono::duration<double>(Clock::now() - term).count();
  stop = true;
  sender.join();
  reader.join();
  EXPECT_EQ(rc, 0) << "vagusd did not end within shutdown-timeout + 5 s of SIGTERM";
  EXPECT_LT(took, kShutdownTimeout + 5.0);
}

// 1,100 endless waits from one client that then disconnects take only its share of
// max-active-blocks; another client's block is still performed.
TEST(DaemonSecurity, OneClientsWaitsTakeOnlyItsShareOfActiveBlocks) {
  constexpr int kWaits = 1100;
  DaemonProcess d({"--virtual-time", "--no-http"});  // max-active-blocks 1024: share 256
  {
    Connection hog(d.port());
    std::string all;
    for (int i = 0; i < kWaits; ++i)
      all += bml("w" + std::to_string(i), "<wait id=\"w\" end=\"1000000\"/>");
    hog.send(all);
    auto got = hog.barrier();
    int refused = 0;
    for (const auto& f : got) refused += is_warning_with(f, "max-blocks-per-client=256") ? 1 : 0;
    EXPECT_EQ(refused, kWaits - 256);
    hog.abort();
  }
  Connection other(d.port());
  auto status = other.status();
  EXPECT_EQ(vagus::testing::status_value(status, "activeBlocks"), 256) << status;
  other.send(bml("mine", "<wait id=\"w\" end=\"1\"/>"));
  auto got = other.advance(2.0);
  bool ended = false;
  for (const auto& f : got) {
    ended |= f.id == "mine:end";
    EXPECT_NE(f.element, "warningFeedback") << f.raw;
  }
  EXPECT_TRUE(ended) << "another client's block was not performed";
}

// The same from a client that comes back again and again on fresh loopback connections (each
// has its own share there): what the gone connections left behind holds one share in all, the
// rest of each leaver's blocks end, and the agent stays free for the others.
TEST(DaemonSecurity, ClientsThatComeAndGoHoldOneShareInAll) {
  DaemonProcess d({"--virtual-time", "--no-http", "--max-active-blocks", "40"});  // share 10
  for (int round = 0; round < 8; ++round) {
    Connection hog(d.port());
    std::string all;
    for (int i = 0; i < 25; ++i)
      all += bml("r" + std::to_string(round) + "w" + std::to_string(i), "<wait id=\"w\" end=\"1000000\"/>");
    hog.send(all);
    hog.barrier();
    hog.abort();
  }
  Connection other(d.port());
  std::size_t active = 0;
  for (int i = 0; i < 100; ++i) {  // the daemon sees the last close a moment later
    active = static_cast<std::size_t>(vagus::testing::status_value(other.status(), "activeBlocks"));
    if (active <= 10) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(active, 10u) << "one share kept for the connections that have gone";
  std::string mine;
  for (int i = 0; i < 10; ++i) mine += bml("mine" + std::to_string(i), "<wait id=\"w\" end=\"1\"/>");
  other.send(mine);
  int ended = 0;
  for (const auto& f : other.advance(2.0)) {
    ended += f.element == "blockProgress" && f.id.starts_with("mine") && f.id.ends_with(":end") ? 1 : 0;
    EXPECT_NE(f.element, "warningFeedback") << f.raw;
  }
  EXPECT_EQ(ended, 10) << "another client's share was free";
}

// Per-address connection cap (on by default beyond loopback; forced here on loopback).
TEST(DaemonSecurity, ConnectionsPerAddressAreCapped) {
  DaemonProcess d({"--no-http", "--max-clients-per-address", "2"});
  Connection a(d.port()), b(d.port());
  a.barrier();
  b.barrier();
  Connection third(d.port());
  auto got = third.until([](const Feedback& f) { return f.element == "warningFeedback"; });
  EXPECT_TRUE(is_warning_with(got.back(), "max-clients-per-address=2")) << got.back().raw;
  EXPECT_TRUE(third.at_eof());
  a.close();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  Connection again(d.port());
  for (const auto& f : again.barrier()) EXPECT_NE(f.element, "warningFeedback") << f.raw;
}

// 64 idle connections do not lock everyone out: an idle one is closed after idle-timeout,
// one with a block running is not.
TEST(DaemonSecurity, IdleConnectionsAreClosedButNotWhileTheirBlockRuns) {
  DaemonProcess d({"--no-http", "--idle-timeout", "1", "--max-clients", "4"});
  std::vector<std::unique_ptr<Connection>> idle;
  for (int i = 0; i < 3; ++i) idle.push_back(std::make_unique<Connection>(d.port()));
  Connection busy(d.port());
  busy.send(bml("long", "<wait id=\"w\" start=\"0\" end=\"3\"/>"));
  const auto start = Clock::now();
  for (auto& c : idle) {
    auto got = c->until([](const Feedback& f) { return f.element == "warningFeedback"; }, 5.0);
    EXPECT_TRUE(is_warning_with(got.back(), "idle-timeout=1")) << got.back().raw;
    EXPECT_TRUE(c->at_eof());
  }
  // The busy client's block ran to its end, then the connection went idle.
  auto got = busy.until_id("long:end", 10.0);
  EXPECT_GE(std::chrono::duration<double>(Clock::now() - start).count(), 2.5);
  for (const auto& f : got) EXPECT_NE(f.element, "warningFeedback") << f.raw;
  auto closing = busy.until([](const Feedback& f) { return f.element == "warningFeedback"; }, 5.0);
  EXPECT_TRUE(is_warning_with(closing.back(), "idle-timeout")) << closing.back().raw;
  // The slots are free again.
  Connection fresh(d.port());
  for (const auto& f : fresh.barrier()) EXPECT_NE(f.element, "warningFeedback") << f.raw;
}

// Beyond loopback the defaults apply by themselves: at most 8 connections per address.
TEST(DaemonSecurity, NonLoopbackBindCapsConnectionsPerAddressByDefault) {
  const std::string address = non_loopback_ipv4();
  if (address.empty()) GTEST_SKIP() << "this machine has no non-loopback IPv4 address";
  RuntimeDir dir;
  DaemonProcess d({"--no-http", "--bind", address, "--token", kToken}, Rendering::Off,
                  dir.env());
  std::vector<std::unique_ptr<Connection>> conns;
  for (int i = 0; i < 8; ++i) {
    conns.push_back(std::make_unique<Connection>(d.port(), 0, address));
    conns.back()->send(std::string("<?vagus auth ") + kToken + "?>\n");
    conns.back()->barrier();
  }
  Connection ninth(d.port(), 0, address);
  auto got = ninth.until([](const Feedback& f) { return f.element == "warningFeedback"; });
  EXPECT_TRUE(is_warning_with(got.back(), "max-clients-per-address=8")) << got.back().raw;
}
