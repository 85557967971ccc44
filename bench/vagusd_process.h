// The real vagusd binary for the end-to-end benchmarks: started on free ports, its ports read
// from its stdout, stopped with SIGTERM. VAGUSD=/path/to/vagusd runs another build (a
// before/after comparison).
#pragma once

#include "vagus_tool_paths.h"  // generated: the programs built
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

namespace vagus::bench {

// Reads until `want` bytes are buffered or the timeout passes; false on end of stream.
inline bool fill(int fd, std::string& buf, std::size_t want, double timeout) {
  using Clock = std::chrono::steady_clock;
  auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                     std::chrono::duration<double>(timeout));
  char chunk[1 << 16];
  while (buf.size() < want) {
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
    ssize_t n = ::read(fd, chunk, sizeof chunk);  // read(): also the daemon's stdout pipe
    if (n <= 0) return false;
    buf.append(chunk, static_cast<std::size_t>(n));
  }
  return true;
}

class VagusdProcess {
 public:
  // `args` after --bml-port 0 --http-port 0.
  explicit VagusdProcess(const std::vector<std::string>& args) {
    int out[2];
    if (::pipe(out) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(out[1], 1);
      ::close(out[0]);
      ::close(out[1]);
      const char* env = std::getenv("VAGUSD");
      std::string path = env && *env ? env : VAGUSD_PATH;
      std::vector<std::string> all = {path, "--bml-port", "0", "--http-port", "0"};
      all.insert(all.end(), args.begin(), args.end());
      std::vector<char*> argv;
      for (auto& a : all) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(path.c_str(), argv.data());
      std::_Exit(127);
    }
    ::close(out[1]);
    std::string got;
    while (got.find("http-port=") == std::string::npos || got.back() != '\n') {
      if (!fill(out[0], got, got.size() + 1, 300.0)) break;
    }
    ::close(out[0]);
    if (auto p = got.find("bml-port="); p != std::string::npos) bml = std::atoi(got.c_str() + p + 9);
    if (auto p = got.find("http-port="); p != std::string::npos) http = std::atoi(got.c_str() + p + 10);
  }
  ~VagusdProcess() { stop(); }
  VagusdProcess(const VagusdProcess&) = delete;
  VagusdProcess& operator=(const VagusdProcess&) = delete;

  // SIGTERM, then waits; the exit status (-1 when already stopped).
  int stop() {
    if (pid_ <= 0) return -1;
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }
  bool ok() const { return bml > 0 && http > 0; }
  pid_t pid() const { return pid_; }
  // Resident set size now, in MiB (VmRSS), or 0.
  double rss_mib() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/status");
    for (std::string line; std::getline(in, line);)
      if (line.starts_with("VmRSS:")) return std::atof(line.c_str() + 6) / 1024.0;
    return 0.0;
  }
  int bml = 0, http = 0;

 private:
  pid_t pid_ = -1;
};

}  // namespace vagus::bench
