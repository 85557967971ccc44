// Child processes for the media library (ffmpeg, ffprobe, a sound player): spawned without a
// shell, written through pipes without SIGPIPE. Internal to vagus_media.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace vagus::media::detail {

std::string errno_text(const char* what, int err);

// A child with stdin from `stdinFd` (-1: /dev/null), stdout to `stdoutFd` (-1: /dev/null)
// and stderr to `stderrFile` (empty: /dev/null); default dispositions for SIGPIPE, SIGINT,
// SIGTERM and SIGHUP and an empty signal mask. -1 and `error` when it could not start.
pid_t spawn(const std::vector<std::string>& args, int stdinFd, int stdoutFd,
            const std::filesystem::path& stderrFile, std::string& error);

// waitpid, retried on EINTR; -1 when the child was lost.
int wait_child(pid_t pid);
bool exited_ok(int status);
// "PROGRAM failed (exit status N): <its last stderr lines>".
std::string exit_text(const std::string& program, int status, const std::filesystem::path& log);

// Writes every byte to a pipe with SIGPIPE blocked on this thread: a reader that has gone
// gives EPIPE (false and `error`), never a signal that ends the process.
bool write_all(int fd, const std::uint8_t* data, std::size_t size, std::string& error);

}  // namespace vagus::media::detail
