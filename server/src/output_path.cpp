#include "vagus/server/output_path.h"

#include <dirent.h>
#include <fcntl.h>
#include <linux/openat2.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <random>
#include <system_error>
#include <vector>

#include "vagus/utf8.h"

namespace vagus::server {
namespace {

namespace fs = std::filesystem;

std::vector<std::string_view> components(std::string_view path) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t slash = path.find('/', start);
    out.push_back(path.substr(start, slash == std::string_view::npos ? slash : slash - start));
    if (slash == std::string_view::npos) return out;
    start = slash + 1;
  }
}

std::string random_suffix() {
  std::uint64_t r = 0;
  if (::getrandom(&r, sizeof r, 0) != static_cast<ssize_t>(sizeof r)) {
    std::random_device device;
    r = (static_cast<std::uint64_t>(device()) << 32) ^ device();
  }
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(r));
  return text;
}

std::string errno_text(int err) { return std::strerror(err); }

// openat2 appeared in Linux 5.6; without it each component is opened with O_NOFOLLOW, which
// gives the same guarantee here because no component is "..".
std::atomic<bool> haveOpenat2{true};

int open_folder(int parent, const std::string& name) {
  constexpr int flags = O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC;
  if (haveOpenat2.load(std::memory_order_relaxed)) {
    open_how how{};
    how.flags = flags;
    how.resolve = RESOLVE_BENEATH | RESOLVE_NO_SYMLINKS | RESOLVE_NO_MAGICLINKS;
    const long fd = ::syscall(SYS_openat2, parent, name.c_str(), &how, sizeof how);
    if (fd >= 0 || errno != ENOSYS) return static_cast<int>(fd);
    haveOpenat2 = false;
  }
  return ::openat(parent, name.c_str(), flags);
}

std::string not_regular(const std::string& name, const struct stat& st) {
  if (S_ISLNK(st.st_mode))
    return name + " is a symlink: refused (output paths never follow or replace symlinks)";
  if (S_ISDIR(st.st_mode)) return name + " is a folder: refused (only a regular file is replaced)";
  return name + " is not a regular file: refused (only a regular file is replaced)";
}

}  // namespace

void UniqueFd::reset(int fd) {
  if (fd_ >= 0) ::close(fd_);
  fd_ = fd;
}

Status check_output_path(std::string_view asked) {
  if (asked.empty()) return Status::failure("empty output path refused");
  if (asked.size() > kMaxOutputPathBytes)
    return Status::failure("output path longer than " + std::to_string(kMaxOutputPathBytes) +
           " bytes refused (max output path length)");
  if (!valid_utf8(asked)) return Status::failure("output path that is not valid UTF-8 refused");
  if (has_control_characters(asked))
    return Status::failure("output path with control characters refused");
  if (asked.find("?>") != std::string_view::npos)
    return Status::failure("output path containing ?> refused");
  if (asked.front() == '/')
    return Status::failure("absolute output path refused: paths are relative to --output-dir");
  const auto parts = components(asked);
  if (parts.size() > kMaxOutputPathDepth)
    return Status::failure("output path of more than " + std::to_string(kMaxOutputPathDepth) +
           " components refused (max output path depth)");
  for (std::string_view part : parts) {
    if (part.empty())
      return Status::failure("output path with an empty component (// or a trailing /) refused");
    if (part == "..")
      return Status::failure(
          "output path with a parent (..) component refused: paths stay under --output-dir");
    if (part == ".")
      return Status::failure("output path with a current-folder (.) component refused");
    if (part.size() > kMaxOutputNameBytes)
      return Status::failure("output path component longer than " +
                             std::to_string(kMaxOutputNameBytes) + " bytes refused");
  }
  return {};
}

std::string quote_output_path(std::string_view asked) {
  std::string out = sanitize_utf8(asked.substr(0, kMaxOutputPathBytes));
  for (char& c : out)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  return out;
}

OutputDir::OutputDir(const fs::path& root) {
  std::error_code ec;
  fs::create_directories(root, ec);
  root_ = fs::canonical(root, ec);
  if (ec) {
    error_ = "output dir " + root.string() + ": " + ec.message();
    return;
  }
  fd_.reset(::open(root_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
  if (!fd_) error_ = "output dir " + root_.string() + ": " + errno_text(errno);
}

OutputPlace OutputDir::place(std::string_view asked) const {
  OutputPlace out;
  if (Status s = check_output_path(asked); !s.ok()) {
    out.error = s.message();
    return out;
  }
  if (!fd_) {
    out.error = error_;
    return out;
  }
  const auto parts = components(asked);
  UniqueFd current(::fcntl(fd_.get(), F_DUPFD_CLOEXEC, 0));
  std::string walked;
  for (std::size_t i = 0; i + 1 < parts.size() && current; ++i) {
    const std::string name(parts[i]);
    walked += walked.empty() ? name : "/" + name;
    int next = open_folder(current.get(), name);
    if (next < 0 && errno == ENOENT) {
      // Created inside the output dir only: the parent was opened without following links.
      if (::mkdirat(current.get(), name.c_str(), 0755) != 0 && errno != EEXIST) {
        out.error = "cannot create folder " + quote_output_path(walked) + ": " + errno_text(errno);
        return out;
      }
      next = open_folder(current.get(), name);
    }
    if (next < 0) {
      out.error = errno == ELOOP || errno == ENOTDIR || errno == EXDEV
                      ? "folder " + quote_output_path(walked) +
                            " is a symlink or not a folder: refused (output paths never follow "
                            "symlinks)"
                      : "cannot open folder " + quote_output_path(walked) + ": " +
                            errno_text(errno);
      return out;
    }
    current.reset(next);
  }
  if (!current) {
    out.error = "cannot open the output dir: " + errno_text(errno);
    return out;
  }
  out.folder = std::move(current);
  out.name = std::string(parts.back());
  return out;
}

Status OutputDir::commit(int fromFolder, const std::string& from, int toFolder,
                              const std::string& to) {
  struct stat st{};
  if (::fstatat(toFolder, to.c_str(), &st, AT_SYMLINK_NOFOLLOW) == 0) {
    if (!S_ISREG(st.st_mode)) return Status::failure(not_regular(quote_output_path(to), st));
  } else if (errno != ENOENT) {
    return Status::failure("cannot inspect " + quote_output_path(to) + ": " + errno_text(errno));
  }
  // rename() replaces a name, never what a link points at; a folder planted since the check
  // makes it fail (EISDIR).
  if (::renameat(fromFolder, from.c_str(), toFolder, to.c_str()) != 0)
    return Status::failure("cannot rename into " + quote_output_path(to) + ": " +
                           errno_text(errno));
  return {};
}

Status OutputDir::write_file(std::string_view asked, std::string_view bytes) const {
  OutputPlace p = place(asked);
  if (!p.error.empty()) return Status::failure(p.error);
  struct stat st{};
  if (::fstatat(p.folder.get(), p.name.c_str(), &st, AT_SYMLINK_NOFOLLOW) == 0 &&
      !S_ISREG(st.st_mode))
    return Status::failure(not_regular(quote_output_path(asked), st));
  std::string temporary;
  UniqueFd file;
  for (int attempt = 0; attempt < kTemporaryNameAttempts && !file; ++attempt) {
    temporary = p.name + ".part." + random_suffix();
    file.reset(::openat(p.folder.get(), temporary.c_str(),
                        O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644));
    if (!file && errno != EEXIST)
      return Status::failure("cannot create a temporary file beside " +
                             quote_output_path(asked) + ": " + errno_text(errno));
  }
  if (!file) return Status::failure("no fresh temporary name beside " + quote_output_path(asked));
  std::string error;
  for (std::size_t done = 0; done < bytes.size() && error.empty();) {
    const ssize_t n = ::write(file.get(), bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      error = "cannot write " + quote_output_path(asked) + ": " + errno_text(errno);
    } else {
      done += static_cast<std::size_t>(n);
    }
  }
  // On disk before the rename: after a crash the name holds the old file or the whole new one.
  if (error.empty() && ::fsync(file.get()) != 0)
    error = "cannot write " + quote_output_path(asked) + ": " + errno_text(errno);
  file.reset();
  if (error.empty()) {
    if (Status committed = commit(p.folder.get(), temporary, p.folder.get(), p.name);
        !committed.ok())
      error = committed.message();
  }
  if (error.empty()) return {};
  ::unlinkat(p.folder.get(), temporary.c_str(), 0);
  return Status::failure(error);
}

WorkFolder OutputDir::make_work_folder(const OutputPlace& place) {
  WorkFolder out;
  for (int attempt = 0; attempt < kTemporaryNameAttempts; ++attempt) {
    out.name = place.name + ".part." + random_suffix();
    if (::mkdirat(place.folder.get(), out.name.c_str(), 0700) == 0) {
      out.folder.reset(open_folder(place.folder.get(), out.name));
      if (!out.folder) {
        out.error = "cannot open a work folder beside " + quote_output_path(place.name) + ": " +
                    errno_text(errno);
        ::unlinkat(place.folder.get(), out.name.c_str(), AT_REMOVEDIR);
      }
      return out;
    }
    if (errno != EEXIST) break;
  }
  out.error = "cannot create a work folder beside " + quote_output_path(place.name) + ": " +
              errno_text(errno);
  return out;
}

void OutputDir::remove_work_folder(int parent, const WorkFolder& work) {
  if (!work.folder) return;
  if (DIR* dir = ::fdopendir(::fcntl(work.folder.get(), F_DUPFD_CLOEXEC, 0))) {
    ::rewinddir(dir);
    std::vector<std::string> names;
    while (const dirent* e = ::readdir(dir)) {
      const std::string name = e->d_name;
      if (name != "." && name != "..") names.push_back(name);
    }
    ::closedir(dir);
    for (const auto& name : names) ::unlinkat(work.folder.get(), name.c_str(), 0);
  }
  ::unlinkat(parent, work.name.c_str(), AT_REMOVEDIR);
}

std::string OutputDir::fd_path(int fd) { return "/proc/self/fd/" + std::to_string(fd); }

}  // namespace vagus::server
