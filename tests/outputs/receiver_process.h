// Test helpers for the face outputs: an independent receiver (the Python decoder, Debian's
// oscdump) as a child process whose stdout is read line by line, and BML that holds AU26 and
// turns the gaze to the character's left.
#pragma once

#include <netinet/in.h>
#include <sys/socket.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "daemon_process.h"

namespace vagus::testing {

// The first executable called `name` on PATH, or "".
inline std::string find_program(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  std::size_t at = 0;
  while (at <= dirs.size()) {
    std::size_t end = dirs.find(':', at);
    if (end == std::string::npos) end = dirs.size();
    const std::filesystem::path candidate = std::filesystem::path(dirs.substr(at, end - at)) / name;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
    at = end + 1;
  }
  return {};
}

// A UDP port nobody had bound a moment ago (oscdump cannot be asked to choose one).
inline int free_udp_port() {
  int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t n = sizeof a;
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n) != 0)
    throw std::runtime_error("no free UDP port");
  ::close(fd);
  return ntohs(a.sin_port);
}

// A child whose stdout (and stderr) is read a line at a time; killed when it goes.
class LineProcess {
 public:
  LineProcess(std::vector<std::string> argv, const Environment& env = {}) {
    int out[2];
    if (::pipe(out) != 0) throw std::runtime_error("pipe failed");
    pid_ = ::fork();
    if (pid_ == 0) exec_child(std::move(argv), env, out, true);
    ::close(out[1]);
    fd_ = out[0];
  }
  ~LineProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
    if (fd_ >= 0) ::close(fd_);
  }
  LineProcess(const LineProcess&) = delete;
  LineProcess& operator=(const LineProcess&) = delete;

  // The next line, or nullopt at EOF or after `timeout` seconds.
  std::optional<std::string> line(double timeout) {
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(timeout));
    for (;;) {
      if (auto nl = buf_.find('\n'); nl != std::string::npos) {
        std::string l = buf_.substr(0, nl);
        buf_.erase(0, nl + 1);
        return l;
      }
      if (eof_) return std::nullopt;
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left < 0) return std::nullopt;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left)) <= 0) continue;
      char chunk[65536];
      const ssize_t n = ::read(fd_, chunk, sizeof chunk);
      if (n <= 0) {
        eof_ = true;
        continue;
      }
      buf_.append(chunk, static_cast<std::size_t>(n));
    }
  }

 private:
  pid_t pid_ = -1;
  int fd_ = -1;
  std::string buf_;
  bool eof_ = false;
};

// AU26 held at `amount` for ten minutes, and the eyes on a target at the character's left
// (+X, docs/CHARACTERS.md).
inline std::string jaw_and_gaze_bml(double amount) {
  return "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" "
         "xmlns:ext=\"http://www.bml-initiative.org/bml/coreextensions-1.0\" "
         "xmlns:vg=\"urn:vagus:bml:1.0\" id=\"out\">"
         "<ext:faceFacs id=\"jaw\" au=\"26\" amount=\"" + std::to_string(amount) +
         "\" start=\"0\" attackPeak=\"0.3\" relax=\"599\" end=\"600\"/>"
         "<vg:target id=\"t\" name=\"left\" position=\"0.25 0 0.6\"/>"
         "<gazeShift id=\"look\" target=\"left\" influence=\"EYES\" start=\"0\"/>"
         "</bml>";
}

// Waits until the face-output worker has dealt with every frame the clock thread gave it
// (one output, every tick): a virtual-time advance ticks far faster than real time, and
// beyond kFaceOutputQueueFrames the queue would drop the oldest frames.
inline void wait_face_outputs_idle(int httpPort, double timeout = 10.0) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(timeout));
  while (Clock::now() < deadline) {
    auto j = nlohmann::json::parse(http_request(httpPort, "GET", "/status").body, nullptr, false);
    const auto& fo = j["daemon"]["faceOutputs"];
    if (fo.is_object()) {
      const auto& o = fo["outputs"][0];
      if (o["sent"].get<long long>() + o["sendErrors"].get<long long>() +
              fo["dropped"].get<long long>() ==
          fo["frames"].get<long long>())
        return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  throw std::runtime_error("the face outputs did not catch up");
}

// Advances virtual time to `until` in steps the output queue holds, each sent before the next.
inline void advance_paced(Connection& c, int httpPort, double until, double step = 0.25) {
  for (double t = 0; t < until - 1e-9; t += step) {
    c.advance(std::min(step, until - t));
    wait_face_outputs_idle(httpPort);
  }
}

}  // namespace vagus::testing
