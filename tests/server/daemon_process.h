// Test helpers: start the real vagusd binary on a free port, talk to it over TCP, read its
// feedback line by line with timeouts.
#pragma once

#include "vagus_paths.h"  // generated: where the tree lies
#include "vagus_tool_paths.h"  // generated: the programs built
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <pugixml.hpp>

namespace vagus::testing {

using Clock = std::chrono::steady_clock;

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::string example(const std::string& name) {
  return read_file(std::string(VAGUS_EXAMPLES_DIR) + "/" + name);
}

// One feedback line, parsed.
struct Feedback {
  std::string raw;
  std::string element;  // blockProgress, syncPointProgress, warningFeedback, ...; "?" for <?vagus
  std::string id;
  std::string type;     // warningFeedback type
  double time = 0.0, globalTime = 0.0;
  std::string blockId;  // predictionFeedback: its <bml id>
};

inline Feedback parse_feedback(const std::string& line) {
  Feedback f;
  f.raw = line;
  if (line.starts_with("<?vagus")) {
    f.element = "?";
    f.id = line.substr(8, line.size() >= 10 ? line.size() - 10 : 0);
    return f;
  }
  pugi::xml_document doc;
  if (!doc.load_buffer(line.data(), line.size())) {
    f.element = "unparsable";
    return f;
  }
  auto root = doc.document_element();
  f.element = root.name();
  f.id = root.attribute("id").value();
  f.type = root.attribute("type").value();
  f.time = root.attribute("time").as_double();
  f.globalTime = root.attribute("globalTime").as_double();
  if (f.element == "predictionFeedback") f.blockId = root.child("bml").attribute("id").value();
  return f;
}

class Connection {
 public:
  // `address`: an IPv4 address of this machine (a non-loopback one tests the remote defaults).
  explicit Connection(int port, int rcvbuf = 0, const std::string& address = "127.0.0.1") {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    if (fd_ < 0) throw std::runtime_error("socket failed");
    if (rcvbuf > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    if (::inet_pton(AF_INET, address.c_str(), &a.sin_addr) != 1) {
      close();
      throw std::runtime_error("bad address " + address);
    }
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0)
      throw std::runtime_error("connect failed");
  }
  ~Connection() { close(); }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  void send(std::string_view data) {
    while (!data.empty()) {
      ssize_t n = ::send(fd_, data.data(), data.size(), MSG_NOSIGNAL);
      if (n <= 0) throw std::runtime_error("send failed");
      data.remove_prefix(static_cast<std::size_t>(n));
    }
  }
  void shutdown_write() { ::shutdown(fd_, SHUT_WR); }
  // Closes with a TCP reset, as a crashed client would.
  void abort() {
    linger l{1, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_LINGER, &l, sizeof l);
    close();
  }
  void close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

  // The next line, or nullopt at EOF or after `timeout`.
  std::optional<std::string> line(double timeout = 10.0) {
    auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(timeout));
    while (true) {
      if (auto nl = buf_.find('\n'); nl != std::string::npos) {
        std::string l = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        lastArrival_ = arrival_;
        return l;
      }
      if (eof_) return std::nullopt;
      auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() < 0) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
      char chunk[65536];
      ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
      arrival_ = Clock::now();
      if (n <= 0) {
        eof_ = true;
        continue;
      }
      buf_.append(chunk, static_cast<std::size_t>(n));
    }
  }

  // Reads parsed lines until one matches `done` (included); throws after `timeout`.
  template <class Pred>
  std::vector<Feedback> until(Pred done, double timeout = 10.0) {
    std::vector<Feedback> out;
    auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(timeout));
    while (true) {
      double left = std::chrono::duration<double>(deadline - Clock::now()).count();
      auto l = line(std::max(left, 0.0));
      if (!l) {
        std::string got;
        for (auto& f : out) got += "\n  " + f.raw;
        throw std::runtime_error(std::string(eof_ ? "EOF" : "timeout") +
                                 " before the expected line; got:" + got);
      }
      out.push_back(parse_feedback(*l));
      if (done(out.back())) return out;
    }
  }
  std::vector<Feedback> until_id(const std::string& id, double timeout = 10.0) {
    return until([&](const Feedback& f) { return f.id == id; }, timeout);
  }
  // Sends <?vagus advance S?> and reads everything up to its answer.
  std::vector<Feedback> advance(double seconds) {
    send("<?vagus advance " + std::to_string(seconds) + "?>\n");
    return until([](const Feedback& f) { return f.element == "?" && f.id.starts_with("time"); });
  }
  // Round trip: everything the daemon had for us before it read this.
  std::vector<Feedback> barrier() {
    send("<?vagus time?>\n");
    return until([](const Feedback& f) { return f.element == "?" && f.id.starts_with("time"); });
  }
  std::string status() {
    send("<?vagus status?>\n");
    auto got =
        until([](const Feedback& f) { return f.element == "?" && f.id.starts_with("status"); });
    return got.back().raw;
  }
  bool at_eof(double timeout = 5.0) {
    while (auto l = line(timeout)) {
    }
    return eof_;
  }
  Clock::time_point last_arrival() const { return lastArrival_; }
  int fd() const { return fd_; }

  // Everything the peer sends until it closes (or the timeout passes), buffered text included.
  std::string read_to_eof(double timeout) {
    std::string all = std::move(buf_);
    buf_.clear();
    auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(timeout));
    while (!eof_ && Clock::now() < deadline) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 100) <= 0) continue;
      char chunk[65536];
      ssize_t n = ::recv(fd_, chunk, sizeof chunk, 0);
      if (n <= 0) {
        eof_ = true;
        break;
      }
      all.append(chunk, static_cast<std::size_t>(n));
    }
    return all;
  }

 private:
  int fd_ = -1;
  std::string buf_;
  bool eof_ = false;
  Clock::time_point arrival_{}, lastArrival_{};
};

// A value from a <?vagus status k=v ...?> line.
inline long long status_value(const std::string& status, const std::string& key) {
  auto p = status.find(" " + key + "=");
  if (p == std::string::npos) return -1;
  return std::atoll(status.c_str() + p + key.size() + 2);
}

// Rendering::Off (the default) starts vagusd with --no-render: the protocol tests need no GL
// and no character; the live-rendering tests (tests/server/render/) ask for it.
enum class Rendering { Off, On };

// Environment variables set for the daemon only (XDG_RUNTIME_DIR for its token file).
using Environment = std::vector<std::pair<std::string, std::string>>;

// In a forked child: `env` set (`unset` removed), stdout (and stderr if `alsoStderr`) to the
// pipe's write end, then `argv` executed.
[[noreturn]] inline void exec_child(std::vector<std::string> argv, const Environment& env,
                                    const int (&pipeFds)[2], bool alsoStderr,
                                    const std::vector<std::string>& unset = {}) {
  for (const auto& name : unset) ::unsetenv(name.c_str());
  for (const auto& [name, value] : env) ::setenv(name.c_str(), value.c_str(), 1);
  ::dup2(pipeFds[1], 1);
  if (alsoStderr) ::dup2(pipeFds[1], 2);
  ::close(pipeFds[0]);
  ::close(pipeFds[1]);
  std::vector<char*> cargv;
  for (auto& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  ::execv(cargv[0], cargv.data());
  std::_Exit(127);
}

class DaemonProcess {
 public:
  explicit DaemonProcess(std::vector<std::string> args, Rendering rendering = Rendering::Off,
                         const Environment& env = {}) {
    int out[2];
    if (::pipe(out) != 0) throw std::runtime_error("pipe failed");
    std::vector<std::string> argv = {VAGUSD_PATH, "--bml-port", "0"};
    if (rendering == Rendering::Off) argv.push_back("--no-render");
    // HTTP on a free port (tests run in parallel), unless the test chose.
    bool httpChosen = false;
    for (const auto& a : args)
      httpChosen |= a.starts_with("--http-port") || a == "--no-http";
    if (!httpChosen) argv.insert(argv.end(), {"--http-port", "0"});
    const bool httpOn = std::find(args.begin(), args.end(), "--no-http") == args.end();
    argv.insert(argv.end(), args.begin(), args.end());
    pid_ = ::fork();
    if (pid_ == 0) exec_child(argv, env, out, false);
    ::close(out[1]);
    out_ = out[0];
    // First stdout line: bml-port=N (with rendering: after the character is loaded, which
    // may mean importing it once into the cache).
    std::string got;
    auto deadline = Clock::now() + std::chrono::seconds(rendering == Rendering::On ? 120 : 20);
    auto lines_wanted = [&] {
      auto first = got.find('\n');
      if (first == std::string::npos) return false;
      return !httpOn || got.find('\n', first + 1) != std::string::npos ||
             !got.starts_with("bml-port=");
    };
    while (!lines_wanted() && Clock::now() < deadline) {
      pollfd p{out_, POLLIN, 0};
      if (::poll(&p, 1, 200) <= 0) continue;
      char c[256];
      ssize_t n = ::read(out_, c, sizeof c);
      if (n <= 0) break;
      got.append(c, static_cast<std::size_t>(n));
    }
    if (!got.starts_with("bml-port=")) {
      kill_now();
      throw std::runtime_error("vagusd did not announce its port: '" + got + "'");
    }
    port_ = std::atoi(got.c_str() + 9);
    if (auto h = got.find("http-port="); h != std::string::npos)
      httpPort_ = std::atoi(got.c_str() + h + 10);
  }
  ~DaemonProcess() { kill_now(); }
  DaemonProcess(const DaemonProcess&) = delete;
  DaemonProcess& operator=(const DaemonProcess&) = delete;

  int port() const { return port_; }
  int http_port() const { return httpPort_; }  // 0 with --no-http
  pid_t pid() const { return pid_; }

  void signal(int sig) { ::kill(pid_, sig); }

  // Waits for the process to exit; its exit status, or -1 after timeout / on a signal.
  int wait_exit(double timeout = 10.0) {
    auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(timeout));
    while (Clock::now() < deadline) {
      int status = 0;
      pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return -1;
  }

 private:
  void kill_now() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
      pid_ = -1;
    }
    if (out_ >= 0) ::close(out_);
    out_ = -1;
  }
  pid_t pid_ = -1;
  int out_ = -1;
  int port_ = 0;
  int httpPort_ = 0;
};

// One HTTP/1.1 request to 127.0.0.1:port; the whole answer (status line, headers, body),
// read until the server closes (every vagusd answer is Connection: close).
struct HttpAnswer {
  int status = 0;
  std::string headers, body;
};

inline HttpAnswer http_request(int port, const std::string& method, const std::string& path,
                               const std::string& body = {}, double timeout = 30.0) {
  Connection c(port);
  std::string req = method + " " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n";
  if (!body.empty() || method == "POST")
    req += "Content-Type: application/xml\r\nContent-Length: " + std::to_string(body.size()) +
           "\r\n";
  req += "\r\n" + body;
  c.send(req);
  std::string all = c.read_to_eof(timeout);
  HttpAnswer a;
  auto end = all.find("\r\n\r\n");
  if (all.size() >= 12 && all.starts_with("HTTP/1.")) a.status = std::atoi(all.c_str() + 9);
  if (end != std::string::npos) {
    a.headers = all.substr(0, end);
    a.body = all.substr(end + 4);
  }
  return a;
}

}  // namespace vagus::testing
