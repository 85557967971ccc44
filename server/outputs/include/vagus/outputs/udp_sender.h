// A UDP destination the operator named on the command line (`--livelink HOST:PORT`): never one a
// client chose (docs/SECURITY.md). Boost.Asio, blocking sends on the face-output worker.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "vagus/asio.h"

namespace vagus::outputs {

struct HostPort {
  std::string host;
  std::uint16_t port = 0;
};

// "HOST", "HOST:PORT" or "[IPV6]:PORT"; the port defaults to `defaultPort`. nullopt, with the
// reason in `error`, for an empty host or a port outside 1..65535.
std::optional<HostPort> parse_host_port(std::string_view text, std::uint16_t defaultPort,
                                        std::string* error);

class UdpSender {
 public:
  // Resolves the host once; throws std::runtime_error saying why it cannot.
  explicit UdpSender(const HostPort& to);
  // One datagram; false when the socket refused it (a receiver's ICMP error included).
  bool send(const void* data, std::size_t size);
  const std::string& destination() const { return destination_; }

 private:
  asio::io_context io_;
  asio::ip::udp::socket socket_;
  asio::ip::udp::endpoint endpoint_;
  std::string destination_;
};

}  // namespace vagus::outputs
