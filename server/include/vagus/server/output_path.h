// Output paths a client names (stills, sidecars, recordings, clip takes) confined under the
// canonical --output-dir, the way a web server confines paths under its root.
//
//   vagus::server::OutputDir out("out");                 // created if missing, opened once
//   if (!out.error().empty()) report(out.error());
//   if (vagus::Status s = vagus::server::check_output_path(asked); !s.ok()) refuse(s.message());
//   if (vagus::Status s = out.write_file(asked, bytes); !s.ok()) refuse(s.message());
//
// A path is relative, in well-formed UTF-8, without control characters, `.`, `..` or empty
// components, and within kMaxOutputPathBytes / kMaxOutputPathDepth. Every folder on the way
// is opened without following symlinks (openat2 with RESOLVE_BENEATH | RESOLVE_NO_SYMLINKS
// where the kernel has it, else openat with O_NOFOLLOW per component); missing folders are
// created inside the output dir. A file is written under a fresh temporary name
// (NAME.part.<random>, O_CREAT | O_EXCL | O_NOFOLLOW) in its own folder and renamed into
// place; the rename replaces an existing regular file only: a destination that is a
// symlink, a folder or anything else is refused.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include "vagus/status.h"

namespace vagus::server {

// Longest output path a client may name (bytes), far above any sensible take name and far
// below PATH_MAX, so that what is echoed in feedback stays short.
inline constexpr std::size_t kMaxOutputPathBytes = 1024;
// Most components (folders and the file) in one output path: bounds the folders one
// instruction can create and the opens it costs.
inline constexpr std::size_t kMaxOutputPathDepth = 16;
// Longest component: the usual file system limit (NAME_MAX), less room for ".part.<random>".
inline constexpr std::size_t kMaxOutputNameBytes = 200;
// Fresh temporary names tried before giving up (each collision is a 64-bit random clash or a
// planted file).
inline constexpr int kTemporaryNameAttempts = 8;

// Ok when `asked` may name a file under the output dir, else the rule it broke (for a
// warningFeedback). Checks the text only; the file system is checked when it is written.
Status check_output_path(std::string_view asked);

// The path for a log line or a warning: malformed UTF-8 and control characters replaced.
std::string quote_output_path(std::string_view asked);

// A file descriptor that is closed with its owner.
class UniqueFd {
 public:
  UniqueFd() = default;
  explicit UniqueFd(int fd) : fd_(fd) {}
  ~UniqueFd() { reset(); }
  UniqueFd(UniqueFd&& o) noexcept : fd_(o.release()) {}
  UniqueFd& operator=(UniqueFd&& o) noexcept {
    if (this != &o) reset(o.release());
    return *this;
  }
  UniqueFd(const UniqueFd&) = delete;
  UniqueFd& operator=(const UniqueFd&) = delete;
  int get() const { return fd_; }
  explicit operator bool() const { return fd_ >= 0; }
  int release() {
    int fd = fd_;
    fd_ = -1;
    return fd;
  }
  void reset(int fd = -1);

 private:
  int fd_ = -1;
};

// Where a confined path ends up: its folder (opened, no symlink followed) and its last
// component. `error` names the rule broken or what failed, when `folder` is not open.
struct OutputPlace {
  UniqueFd folder;
  std::string name;
  std::string error;
};

// A private work folder beside a destination (NAME.part.<random>, mode 0700), made by
// make_work_folder(): a writer that cannot be given a file descriptor (ffmpeg) writes its
// temporaries there, where nothing can have been planted.
struct WorkFolder {
  UniqueFd folder;   // the work folder
  std::string name;  // its name in place.folder
  std::string error;
};

class OutputDir {
 public:
  // Creates `root` when missing (the operator's --output-dir, trusted) and opens its
  // canonical path once; later renames or symlinks of `root` itself do not move it.
  explicit OutputDir(const std::filesystem::path& root);

  const std::string& error() const { return error_; }  // "" once open
  const std::filesystem::path& root() const { return root_; }  // canonical

  // check_output_path(), then the folders on the way opened (missing ones created).
  OutputPlace place(std::string_view asked) const;
  // Writes `bytes` to `asked` atomically (temporary file, then rename). Ok, or why not.
  Status write_file(std::string_view asked, std::string_view bytes) const;

  // Replaces `to` in `toFolder` by the file `from` in `fromFolder`: only when `to` is
  // missing or a regular file. Ok, or why not (`from` is left for the caller to remove).
  static Status commit(int fromFolder, const std::string& from, int toFolder,
                       const std::string& to);
  static WorkFolder make_work_folder(const OutputPlace& place);
  // Removes a work folder and what is in it (one level: writers put no folders there).
  static void remove_work_folder(int parent, const WorkFolder& work);
  // "/proc/self/fd/N": `fd`'s folder as a path this process can open without resolving any
  // component again.
  static std::string fd_path(int fd);

 private:
  UniqueFd fd_;
  std::filesystem::path root_;
  std::string error_;
};

}  // namespace vagus::server
