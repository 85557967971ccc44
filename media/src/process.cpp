#include "process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <thread>

extern char** environ;

namespace vagus::media::detail {
namespace {

namespace fs = std::filesystem;

// A child's last lines of stderr quoted in an error: enough to say what went wrong.
constexpr std::size_t kMaxQuotedLogBytes = 600;

}  // namespace

std::string errno_text(const char* what, int err) { return std::string(what) + ": " + std::strerror(err); }

pid_t spawn(const std::vector<std::string>& args, int stdinFd, int stdoutFd,
            const fs::path& stderrFile, std::string& error, int keepFd) {
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  // First, so that a stderr file named through /proc/self/fd/N is opened in the child.
  // dup2 onto itself clears close-on-exec (POSIX 2017, glibc 2.29).
  if (keepFd > 2) posix_spawn_file_actions_adddup2(&actions, keepFd, keepFd);
  if (stdinFd >= 0) {
    posix_spawn_file_actions_adddup2(&actions, stdinFd, 0);
  } else {
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  }
  if (stdoutFd >= 0) {
    posix_spawn_file_actions_adddup2(&actions, stdoutFd, 1);
  } else {
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  }
  const std::string errPath = stderrFile.empty() ? std::string("/dev/null") : stderrFile.string();
  posix_spawn_file_actions_addopen(&actions, 2, errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  // The child must not inherit this process's blocked SIGPIPE (see write_all) or ignored
  // signals (vagusd ignores SIGPIPE): it gets default dispositions and an empty mask.
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none, reset;
  sigemptyset(&none);
  sigemptyset(&reset);
  for (int sig : {SIGPIPE, SIGINT, SIGTERM, SIGHUP}) sigaddset(&reset, sig);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &reset);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, argv[0], &actions, &attr, argv.data(), environ);
  posix_spawnattr_destroy(&attr);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    error = rc == ENOENT ? args[0] + " not found on PATH" : errno_text(args[0].c_str(), rc);
    return -1;
  }
  return pid;
}

int wait_child(pid_t pid, double timeoutSeconds, bool* timedOut) {
  int status = 0;
  if (timedOut) *timedOut = false;
  if (std::isfinite(timeoutSeconds)) {
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(std::max(0.0, timeoutSeconds)));
    for (;;) {
      const pid_t r = waitpid(pid, &status, WNOHANG);
      if (r == pid) return status;
      if (r < 0 && errno != EINTR) return -1;
      if (std::chrono::steady_clock::now() >= deadline) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    // Still running: it will not finish by itself in any useful time.
    ::kill(pid, SIGKILL);
    if (timedOut) *timedOut = true;
  }
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return status;
}

std::string tail_of(const fs::path& log) {
  std::ifstream in(log, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r' || text.back() == ' '))
    text.pop_back();
  if (text.size() > kMaxQuotedLogBytes) text = "..." + text.substr(text.size() - kMaxQuotedLogBytes);
  for (char& c : text)
    if (c == '\n' || c == '\r') c = ' ';
  return text;
}

std::string exit_text(const std::string& program, int status, const fs::path& log) {
  std::string why;
  if (status < 0) {
    why = program + ": lost the child process";
  } else if (WIFSIGNALED(status)) {
    why = program + " was killed by signal " + std::to_string(WTERMSIG(status));
  } else {
    why = program + " failed (exit status " + std::to_string(WEXITSTATUS(status)) + ")";
  }
  const std::string said = log.empty() ? std::string() : tail_of(log);
  return said.empty() ? why : why + ": " + said;
}

bool exited_ok(int status) { return status >= 0 && WIFEXITED(status) && WEXITSTATUS(status) == 0; }

// A SIGPIPE made pending by this write is consumed before the mask is restored; one that was
// pending before is left alone.
bool write_all(int fd, const std::uint8_t* data, std::size_t size, std::string& error,
               double stallSeconds) {
  sigset_t pipeSet, old, pending;
  sigemptyset(&pipeSet);
  sigaddset(&pipeSet, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &pipeSet, &old);
  sigpending(&pending);
  const bool wasPending = sigismember(&pending, SIGPIPE) == 1;
  bool ok = true;
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      // The pipe is full: wait for the reader to take something, but not for ever.
      const int ms = std::isfinite(stallSeconds)
                         ? static_cast<int>(std::clamp(stallSeconds * 1e3, 0.0, 2.0e9))
                         : -1;
      pollfd p{fd, POLLOUT, 0};
      const int ready = ::poll(&p, 1, ms);
      if (ready < 0 && errno == EINTR) continue;
      if (ready == 0) {
        char seconds[32];
        std::snprintf(seconds, sizeof seconds, "%g", stallSeconds);
        error = std::string("the child read nothing for ") + seconds + " s (stalled)";
        ok = false;
        break;
      }
      continue;  // writable, or an error condition the next write reports
    }
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      if (err == EPIPE && !wasPending) {
        const timespec zero{0, 0};
        sigtimedwait(&pipeSet, nullptr, &zero);
      }
      error = err == EPIPE ? "the child stopped reading" : errno_text("write to child", err);
      ok = false;
      break;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  return ok;
}

}  // namespace vagus::media::detail
