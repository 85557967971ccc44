// Child processes for the media library (ffmpeg, ffprobe, a sound player): spawned without a
// shell, written through pipes without SIGPIPE. Internal to vagus_media.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

namespace vagus::media::detail {

inline constexpr double kForever = std::numeric_limits<double>::infinity();

std::string errno_text(const char* what, int err);

// A child with stdin from `stdinFd` (-1: /dev/null), stdout to `stdoutFd` (-1: /dev/null)
// and stderr to `stderrFile` (empty: /dev/null); default dispositions for SIGPIPE, SIGINT,
// SIGTERM and SIGHUP and an empty signal mask. -1 and `error` when it could not start.
// `keepFd` (>= 3) stays open in the child under the same number (a folder it reaches as
// /proc/self/fd/N); every other descriptor of this process is close-on-exec.
pid_t spawn(const std::vector<std::string>& args, int stdinFd, int stdoutFd,
            const std::filesystem::path& stderrFile, std::string& error, int keepFd = -1);

// waitpid, retried on EINTR; -1 when the child was lost. With a finite `timeoutSeconds`, a
// child still running then is killed (SIGKILL) and reaped, and *timedOut is set.
int wait_child(pid_t pid, double timeoutSeconds = kForever, bool* timedOut = nullptr);
bool exited_ok(int status);
// "PROGRAM failed (exit status N): <its last stderr lines>".
std::string exit_text(const std::string& program, int status, const std::filesystem::path& log);

// Writes every byte to a pipe with SIGPIPE blocked on this thread: a reader that has gone
// gives EPIPE (false and `error`), never a signal that ends the process. On a non-blocking
// `fd`, a reader that takes nothing for `stallSeconds` is an error too (it has stopped).
bool write_all(int fd, const std::uint8_t* data, std::size_t size, std::string& error,
               double stallSeconds = kForever);

}  // namespace vagus::media::detail
