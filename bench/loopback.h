// Plain loopback sockets for the benchmarks that talk to a daemon or server (no asio, so the
// client side costs as little as possible and is the same everywhere).
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace vagus::bench {

// A TCP_NODELAY connection to 127.0.0.1:port, or -1.
inline int connect_to(int port) {
  int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return -1;
  int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// The value of attribute `name` in one feedback line ("" when absent).
inline std::string attr(const std::string& line, const char* name) {
  std::string key = std::string(" ") + name + "=\"";
  auto p = line.find(key);
  if (p == std::string::npos) return {};
  p += key.size();
  return line.substr(p, line.find('"', p) - p);
}

inline void send_all(int fd, const std::string& s) {
  std::size_t off = 0;
  while (off < s.size()) {
    ssize_t n = ::send(fd, s.data() + off, s.size() - off, MSG_NOSIGNAL);
    if (n <= 0) return;
    off += static_cast<std::size_t>(n);
  }
}

}  // namespace vagus::bench
