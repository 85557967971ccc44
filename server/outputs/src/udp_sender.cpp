#include "vagus/outputs/udp_sender.h"

#include <charconv>
#include <stdexcept>

namespace vagus::outputs {

std::optional<HostPort> parse_host_port(std::string_view text, std::uint16_t defaultPort,
                                        std::string* error) {
  auto fail = [&](std::string why) -> std::optional<HostPort> {
    if (error) *error = std::move(why);
    return std::nullopt;
  };
  HostPort hp;
  hp.port = defaultPort;
  std::string_view host = text, port;
  if (text.starts_with('[')) {
    const auto close = text.find(']');
    if (close == std::string_view::npos) return fail("'" + std::string(text) + "': no closing ]");
    host = text.substr(1, close - 1);
    std::string_view rest = text.substr(close + 1);
    if (!rest.empty()) {
      if (!rest.starts_with(':')) return fail("'" + std::string(text) + "': expected [HOST]:PORT");
      port = rest.substr(1);
      if (port.empty()) return fail("'" + std::string(text) + "': empty port");
    }
  } else if (const auto colon = text.rfind(':'); colon != std::string_view::npos) {
    if (text.find(':') != colon) return fail("'" + std::string(text) + "': write IPv6 as [ADDR]:PORT");
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
    if (port.empty()) return fail("'" + std::string(text) + "': empty port");
  }
  if (host.empty()) return fail("'" + std::string(text) + "': no host");
  if (!port.empty()) {
    unsigned v = 0;
    auto [p, ec] = std::from_chars(port.data(), port.data() + port.size(), v);
    if (ec != std::errc() || p != port.data() + port.size() || v < 1 || v > 65535)
      return fail("'" + std::string(text) + "': the port must be 1..65535");
    hp.port = static_cast<std::uint16_t>(v);
  }
  hp.host = std::string(host);
  return hp;
}

UdpSender::UdpSender(const HostPort& to) : socket_(io_) {
  boost::system::error_code ec;
  asio::ip::udp::resolver resolver(io_);
  auto found = resolver.resolve(to.host, std::to_string(to.port), ec);
  if (ec || found.empty())
    throw std::runtime_error("cannot resolve " + to.host + ": " +
                             (ec ? ec.message() : std::string("no address")));
  endpoint_ = found.begin()->endpoint();
  socket_.open(endpoint_.protocol(), ec);
  if (ec) throw std::runtime_error("cannot open a UDP socket: " + ec.message());
  destination_ = to.host + ":" + std::to_string(to.port);
}

bool UdpSender::send(const void* data, std::size_t size) {
  boost::system::error_code ec;
  const std::size_t n = socket_.send_to(asio::buffer(data, size), endpoint_, 0, ec);
  return !ec && n == size;
}

}  // namespace vagus::outputs
