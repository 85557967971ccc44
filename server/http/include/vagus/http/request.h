// How the HTTP server reads and screens a request, from memory: bytes in (as they arrive, in
// any pieces), a Beast request out, or the status that refuses it. The server drives it from
// its socket; tests/fuzz/http_request_fuzz.cpp drives it from arbitrary bytes. docs/HTTP.md
// ("Who may ask") is the reference for the rules.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <boost/beast/http.hpp>

#include "vagus/http/http_server.h"

namespace vagus::http {

namespace beast = boost::beast;
using Request = beast::http::request<beast::http::string_body>;

// Beast's string_view (Boost's in 1.74) as the standard one.
inline std::string_view sv(beast::string_view s) { return {s.data(), s.size()}; }

// One request, read with Beast's parser under the server's limits: the header at most
// `max_header_bytes` (431 beyond), the body at most `max_body_bytes` (413, known from
// Content-Length before the body is read). Refused besides: a malformed request (400), a
// version other than HTTP/1.0 and 1.1 (505), a target that does not start with '/' or a
// method that is not upper case (400), and Transfer-Encoding (411: bodies need a length).
class RequestReader {
 public:
  RequestReader(std::size_t max_header_bytes, std::size_t max_body_bytes);

  // Takes what it can from the front of `bytes` (all unread input so far: the header is
  // parsed once it is whole) and returns how many bytes it used; the rest is the caller's to
  // keep and offer again with more. Nothing is taken once done() or failed().
  std::size_t feed(std::string_view bytes);

  bool header_done() const { return header_done_; }
  bool done() const { return status_ == 0 && parser_.is_done(); }
  bool failed() const { return status_ != 0; }
  int error_status() const { return status_; }  // 400, 411, 413, 431 or 505 once failed()

  // The header once header_done(), the body too once done().
  const Request& request() const { return parser_.get(); }
  Request release() { return parser_.release(); }

 private:
  void check_header();

  beast::http::request_parser<beast::http::string_body> parser_;
  bool header_done_ = false;
  int status_ = 0;
};

// %XX decoding of a path or a query part; nullopt for a malformed escape or a NUL byte.
std::optional<std::string> percent_decode(std::string_view s, bool plus_is_space);
// key=value pairs of a query string (the last of a repeated key wins); nullopt: malformed.
std::optional<std::map<std::string, std::string>> parse_query(std::string_view query);

// The target split at its first '?'.
struct Target {
  std::string path;   // still %-encoded
  std::string query;  // after '?', still %-encoded
};
Target split_target(std::string_view target);

// Whether a Host header value names this server: loopback by name or address (`localhost`,
// `127.0.0.1`, `[::1]`, any port) or a name in `allow_hosts` (with or without a port).
bool host_allowed(std::string_view host, const std::vector<std::string>& allow_hosts);

// Whether an Origin header value is the daemon's own (http://HOST:PORT with an allowed HOST
// and this server's port) or one in `allow_origins`.
bool origin_allowed(std::string_view origin, const HttpOptions& options, std::uint16_t port);

// Whether a POST /bml Content-Type may drive the daemon: none at all, application/xml or
// text/xml (parameters such as charset allowed). Every type a page may send cross-origin
// without a preflight (text/plain, forms) is refused.
bool bml_content_type_allowed(std::string_view content_type);

// Equal bytes, in a time that depends only on the lengths.
bool constant_time_equal(std::string_view a, std::string_view b);

// The cookie that carries the token for a browser that opened the panel with ?token=, one
// name per port so that daemons side by side keep theirs apart.
std::string token_cookie_name(std::uint16_t port);

// How a request presented the token in force.
enum class TokenPresented { None, Wrong, Header, Query, Cookie };
TokenPresented presented_token(const Request& request, std::string_view token,
                               std::uint16_t port);

// A request refused before it reaches its route: the status, one line saying why, and any
// extra header lines (each ending in CRLF).
struct Refusal {
  int status = 0;
  std::string text;
  std::string headers;
};

// The trust rules every request passes once its header is read, in this order: the Host
// (421), the token when one is in force (401), and for POST /bml and /ws the Origin (403),
// for POST /bml the Content-Type (415). nullopt: it may go on to its route.
std::optional<Refusal> screen_request(const Request& request, const HttpOptions& options,
                                      std::uint16_t port);

}  // namespace vagus::http
