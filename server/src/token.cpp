#include "vagus/server/token.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>


namespace vagus::server {
namespace {

std::string errno_text() { return std::strerror(errno); }

bool token_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
         c == '_' || c == '~' || c == '-';
}

// mkdir -p, each new directory 0700.
std::string make_directories(const std::filesystem::path& dir) {
  std::filesystem::path sofar;
  for (const auto& part : dir) {
    sofar /= part;
    if (::mkdir(sofar.c_str(), 0700) != 0 && errno != EEXIST)
      return "cannot create " + sofar.string() + ": " + errno_text();
  }
  return {};
}

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

Status check_token(std::string_view token) {
  if (token.empty()) return Status::failure("the token is empty");
  if (token.size() > kMaxTokenBytes)
    return Status::failure("the token is longer than " + std::to_string(kMaxTokenBytes) +
                           " characters");
  for (char c : token)
    if (!token_char(c)) return Status::failure("a token holds only letters, digits and . _ ~ -");
  return {};
}

std::string generate_token() {
  unsigned char bytes[kAutoTokenBytes];
  Fd fd(::open("/dev/urandom", O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) return {};
  std::size_t got = 0;
  while (got < sizeof bytes) {
    ssize_t n = ::read(fd.get(), bytes + got, sizeof bytes - got);
    if (n <= 0) {
      if (n < 0 && errno == EINTR) continue;
      return {};
    }
    got += static_cast<std::size_t>(n);
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  for (unsigned char b : bytes) {
    out += kHex[b >> 4];
    out += kHex[b & 15];
  }
  return out;
}

bool tokens_equal(std::string_view a, std::string_view b) {
  // Always runs over the expected length, whatever the guess.
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < a.size(); ++i) {
    unsigned char other = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= static_cast<unsigned char>(static_cast<unsigned char>(a[i]) ^ other);
  }
  volatile unsigned char result = diff;
  return result == 0;
}

std::string token_file_path(std::uint16_t bmlPort) {
  const std::string name = "token-" + std::to_string(bmlPort);
  if (const char* xdg = std::getenv("XDG_RUNTIME_DIR"); xdg && *xdg)
    return (std::filesystem::path(xdg) / "vagus" / name).string();
  if (const char* home = std::getenv("HOME"); home && *home)
    return (std::filesystem::path(home) / ".cache" / "vagus" / name).string();
  return {};
}

Status write_token_file(const std::string& path, std::string_view token) {
  const std::filesystem::path file(path);
  const std::filesystem::path dir = file.parent_path();
  if (dir.empty() || !file.has_filename())
    return Status::failure("no directory in token path " + path);
  if (auto error = make_directories(dir); !error.empty()) return Status::failure(error);
  Fd dirFd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC));
  if (dirFd.get() < 0) return Status::failure("cannot open " + dir.string() + ": " + errno_text());
  struct stat st {};
  if (::fstat(dirFd.get(), &st) != 0)
    return Status::failure("cannot stat " + dir.string() + ": " + errno_text());
  if (st.st_uid != ::geteuid() || (st.st_mode & 077) != 0)
    return Status::failure(dir.string() +
                           " must belong to this user and be closed to others (mode 0700)");
  const std::string name = file.filename().string();
  const int flags = O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC;
  int fd = ::openat(dirFd.get(), name.c_str(), flags, 0600);
  if (fd < 0 && errno == EEXIST) {
    // Left by an instance that was killed: this process holds the port now. unlinkat removes
    // a planted symlink itself, never its target.
    if (::unlinkat(dirFd.get(), name.c_str(), 0) == 0)
      fd = ::openat(dirFd.get(), name.c_str(), flags, 0600);
  }
  if (fd < 0) return Status::failure("cannot create " + path + ": " + errno_text());
  Fd out(fd);
  std::string text(token);
  text += '\n';
  if (::fchmod(out.get(), 0600) != 0 ||
      ::write(out.get(), text.data(), text.size()) != static_cast<ssize_t>(text.size())) {
    ::unlinkat(dirFd.get(), name.c_str(), 0);
    return Status::failure("cannot write " + path + ": " + errno_text());
  }
  return {};
}

std::string read_token_file(const std::string& path, std::string* error) {
  auto fail = [&](std::string why) {
    if (error) *error = std::move(why);
    return std::string();
  };
  Fd fd(::open(path.c_str(), O_RDONLY | O_CLOEXEC));
  if (fd.get() < 0) return fail("cannot read " + path + ": " + errno_text());
  // Only the first line matters, and a token is short: read no more than one can be.
  char buf[kMaxTokenBytes + 2];
  std::size_t got = 0;
  while (got < sizeof buf) {
    ssize_t n = ::read(fd.get(), buf + got, sizeof buf - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    got += static_cast<std::size_t>(n);
  }
  std::string_view text(buf, got);
  text = text.substr(0, text.find('\n'));
  while (!text.empty() && (text.back() == '\r' || text.back() == ' ' || text.back() == '\t'))
    text.remove_suffix(1);
  if (Status s = check_token(text); !s.ok()) return fail(path + ": " + s.message());
  return std::string(text);
}

std::string find_client_token(std::string_view given, std::uint16_t bmlPort) {
  if (!given.empty()) return std::string(given);
  if (const char* env = std::getenv(kTokenEnvironment); env && *env) return env;
  const std::string path = token_file_path(bmlPort);
  if (path.empty()) return {};
  return read_token_file(path);
}

std::string auth_line(std::string_view token) {
  return "<?vagus auth " + std::string(token) + "?>\n";
}

std::string protected_mode_refusal(const std::string& bindAddress) {
  return "refusing to listen on " + bindAddress +
         " without a token (protected mode): anyone who can reach that address could drive "
         "the daemon. Give --token TOKEN, --token-file PATH or --token auto, or bind 127.0.0.1";
}

bool is_loopback_address(const std::string& address) {
  in_addr v4{};
  if (::inet_pton(AF_INET, address.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  if (::inet_pton(AF_INET6, address.c_str(), &v6) != 1) return false;
  if (IN6_IS_ADDR_LOOPBACK(&v6)) return true;
  return IN6_IS_ADDR_V4MAPPED(&v6) && v6.s6_addr[12] == 127;
}

}  // namespace vagus::server
