#include "vagus/http/request.h"

#include <algorithm>
#include <cctype>
#include <charconv>

#include <boost/asio/buffer.hpp>

namespace vagus::http {
namespace {

namespace bhttp = beast::http;

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// "name[:port]" of a Host header or an origin, lower case; nullopt when malformed. IPv6
// addresses keep their brackets ("[::1]"); port 0 means none was given.
struct Authority {
  std::string name;
  std::uint32_t port = 0;
};
std::optional<Authority> split_authority(std::string_view value) {
  const std::string s = lower(trim(value));
  std::size_t name_end;
  if (!s.empty() && s.front() == '[') {
    const auto close = s.find(']');
    if (close == std::string::npos) return std::nullopt;
    name_end = close + 1;
  } else {
    name_end = std::min(s.find(':'), s.size());
  }
  Authority out{s.substr(0, name_end), 0};
  if (out.name.empty()) return std::nullopt;
  std::string_view rest = std::string_view(s).substr(name_end);
  if (!rest.empty()) {
    if (rest.front() != ':' || rest.size() < 2 || rest.size() > 6) return std::nullopt;
    rest.remove_prefix(1);
    const auto [end, err] = std::from_chars(rest.data(), rest.data() + rest.size(), out.port);
    if (err != std::errc() || end != rest.data() + rest.size() || out.port == 0 ||
        out.port > 65535)
      return std::nullopt;
  }
  for (char c : out.name)
    if (static_cast<unsigned char>(c) <= 0x20 || c == '/' || c == '@' || c == '?' || c == '#' ||
        c == '\\')
      return std::nullopt;
  return out;
}

bool name_allowed(const std::string& name, const std::vector<std::string>& allow_hosts) {
  if (name == "localhost" || name == "127.0.0.1" || name == "[::1]") return true;
  for (const auto& entry : allow_hosts) {
    const std::string e = lower(trim(entry));
    if (!e.empty() && (e == name || "[" + e + "]" == name)) return true;
  }
  return false;
}

std::string strip_slash(std::string s) {
  while (!s.empty() && s.back() == '/') s.pop_back();
  return s;
}

// Whether the request line ends in a well-formed version Beast does not take (HTTP/2.0):
// that is 505, not a malformed request.
bool names_a_version(std::string_view bytes) {
  const std::string_view line = bytes.substr(0, bytes.find("\r\n"));
  if (line.size() < 9 || line[line.size() - 9] != ' ') return false;
  const std::string_view v = line.substr(line.size() - 8);
  return v.substr(0, 5) == "HTTP/" && std::isdigit(static_cast<unsigned char>(v[5])) &&
         v[6] == '.' && std::isdigit(static_cast<unsigned char>(v[7]));
}

}  // namespace

RequestReader::RequestReader(std::size_t max_header_bytes, std::size_t max_body_bytes) {
  parser_.header_limit(static_cast<std::uint32_t>(
      std::min<std::size_t>(max_header_bytes, std::numeric_limits<std::uint32_t>::max())));
  parser_.body_limit(static_cast<std::uint64_t>(max_body_bytes));
}

std::size_t RequestReader::feed(std::string_view bytes) {
  std::size_t used = 0;
  while (!failed() && !parser_.is_done() && used < bytes.size()) {
    beast::error_code ec;
    const std::size_t n =
        parser_.put(boost::asio::buffer(bytes.data() + used, bytes.size() - used), ec);
    used += n;
    if (ec == bhttp::error::need_more) {
      if (n == 0) break;
      continue;
    }
    if (ec == bhttp::error::header_limit) status_ = 431;
    else if (ec == bhttp::error::bad_version && names_a_version(bytes)) status_ = 505;
    else if (ec == bhttp::error::body_limit) status_ = 413;
    else if (ec) status_ = 400;
    if (failed()) break;
    if (!header_done_ && parser_.is_header_done()) {
      header_done_ = true;
      check_header();
      parser_.eager(true);
    }
    if (n == 0) break;
  }
  return used;
}

void RequestReader::check_header() {
  const Request& req = parser_.get();
  const std::string_view method = sv(req.method_string());
  const std::string_view target = sv(req.target());
  if (method.empty() || target.empty() || target.front() != '/') return void(status_ = 400);
  for (char c : method)
    if (c < 'A' || c > 'Z') return void(status_ = 400);
  if (req.version() != 10 && req.version() != 11) return void(status_ = 505);
  if (req.count(bhttp::field::transfer_encoding) > 0) return void(status_ = 411);
}

std::optional<std::string> percent_decode(std::string_view s, bool plus_is_space) {
  std::string out;
  out.reserve(s.size());
  auto hexval = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  for (std::size_t i = 0; i < s.size(); ++i) {
    char c = s[i];
    if (c == '%') {
      if (i + 2 >= s.size()) return std::nullopt;
      const int hi = hexval(s[i + 1]), lo = hexval(s[i + 2]);
      if (hi < 0 || lo < 0) return std::nullopt;
      c = static_cast<char>(hi * 16 + lo);
      i += 2;
    } else if (c == '+' && plus_is_space) {
      c = ' ';
    }
    if (c == '\0') return std::nullopt;
    out += c;
  }
  return out;
}

std::optional<std::map<std::string, std::string>> parse_query(std::string_view q) {
  std::map<std::string, std::string> out;
  while (!q.empty()) {
    const auto amp = q.find('&');
    const std::string_view part = q.substr(0, amp);
    q = amp == std::string_view::npos ? std::string_view() : q.substr(amp + 1);
    if (part.empty()) continue;
    const auto eq = part.find('=');
    auto key = percent_decode(part.substr(0, eq), true);
    auto value = percent_decode(
        eq == std::string_view::npos ? std::string_view() : part.substr(eq + 1), true);
    if (!key || !value) return std::nullopt;
    out[*key] = *value;
  }
  return out;
}

Target split_target(std::string_view target) {
  const auto q = target.find('?');
  if (q == std::string_view::npos) return {std::string(target), {}};
  return {std::string(target.substr(0, q)), std::string(target.substr(q + 1))};
}

bool host_allowed(std::string_view host, const std::vector<std::string>& allow_hosts) {
  const auto a = split_authority(host);
  if (!a) return false;
  if (name_allowed(a->name, allow_hosts)) return true;
  // An --allow-host entry may name the port too.
  const std::string whole = lower(trim(host));
  for (const auto& entry : allow_hosts)
    if (lower(trim(entry)) == whole) return true;
  return false;
}

bool origin_allowed(std::string_view origin, const HttpOptions& options, std::uint16_t port) {
  const std::string o = strip_slash(lower(trim(origin)));
  for (const auto& entry : options.allow_origins)
    if (!entry.empty() && strip_slash(lower(trim(entry))) == o) return true;
  constexpr std::string_view kScheme = "http://";
  if (o.rfind(kScheme, 0) != 0) return false;  // "null", https (never served here), others
  const auto a = split_authority(std::string_view(o).substr(kScheme.size()));
  if (!a || !name_allowed(a->name, options.allow_hosts)) return false;
  return (a->port == 0 ? 80u : a->port) == port;
}

bool bml_content_type_allowed(std::string_view content_type) {
  std::string_view essence = content_type.substr(0, content_type.find(';'));
  const std::string type = lower(trim(essence));
  return type == "application/xml" || type == "text/xml";
}

bool constant_time_equal(std::string_view a, std::string_view b) {
  unsigned diff = a.size() == b.size() ? 0u : 1u;
  const std::size_t n = std::max(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) {
    const auto x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0u;
    const auto y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0u;
    diff |= x ^ y;
  }
  return diff == 0;
}

std::string token_cookie_name(std::uint16_t port) {
  return "vagus_token_" + std::to_string(port);
}

TokenPresented presented_token(const Request& request, std::string_view token,
                               std::uint16_t port) {
  bool wrong = false;
  auto check = [&](std::string_view given, TokenPresented source) {
    if (constant_time_equal(given, token)) return source;
    wrong = true;
    return TokenPresented::None;
  };
  if (auto it = request.find(bhttp::field::authorization); it != request.end()) {
    const std::string_view value = trim(sv(it->value()));
    constexpr std::string_view kBearer = "bearer ";
    if (value.size() > kBearer.size() && lower(value.substr(0, kBearer.size())) == kBearer) {
      if (auto r = check(trim(value.substr(kBearer.size())), TokenPresented::Header);
          r != TokenPresented::None)
        return r;
    } else {
      wrong = true;
    }
  }
  if (auto it = request.find("X-Vagus-Token"); it != request.end())
    if (auto r = check(trim(sv(it->value())), TokenPresented::Header); r != TokenPresented::None)
      return r;
  if (const auto query = parse_query(split_target(sv(request.target())).query)) {
    if (auto it = query->find("token"); it != query->end())
      if (auto r = check(it->second, TokenPresented::Query); r != TokenPresented::None) return r;
  }
  const std::string cookie_name = token_cookie_name(port);
  const auto cookies = request.equal_range(bhttp::field::cookie);
  for (auto it = cookies.first; it != cookies.second; ++it) {
    std::string_view rest = sv(it->value());
    while (!rest.empty()) {
      const auto semi = rest.find(';');
      const std::string_view pair = trim(rest.substr(0, semi));
      rest = semi == std::string_view::npos ? std::string_view() : rest.substr(semi + 1);
      const auto eq = pair.find('=');
      if (eq == std::string_view::npos || trim(pair.substr(0, eq)) != cookie_name) continue;
      if (auto r = check(trim(pair.substr(eq + 1)), TokenPresented::Cookie);
          r != TokenPresented::None)
        return r;
    }
  }
  return wrong ? TokenPresented::Wrong : TokenPresented::None;
}

std::optional<Refusal> screen_request(const Request& request, const HttpOptions& options,
                                      std::uint16_t port) {
  // No Host at all is a program, not a browser (browsers always send one): served.
  const auto hosts = request.count(bhttp::field::host);
  if (hosts > 1) return Refusal{400, "400 Bad Request: more than one Host\n", {}};
  if (hosts == 1 && !host_allowed(sv(request[bhttp::field::host]), options.allow_hosts))
    return Refusal{421,
                   "421 Misdirected Request: this server answers only to localhost, "
                   "127.0.0.1, [::1] and the hosts it was told to allow\n",
                   {}};
  if (!options.token.empty()) {
    const auto t = presented_token(request, options.token, port);
    if (t == TokenPresented::None || t == TokenPresented::Wrong)
      return Refusal{401,
                     t == TokenPresented::None
                         ? "401 Unauthorized: a token is required (Authorization: Bearer, "
                           "X-Vagus-Token or ?token=)\n"
                         : "401 Unauthorized: wrong token\n",
                     "WWW-Authenticate: Bearer\r\n"};
  }
  const Target target = split_target(sv(request.target()));
  const bool bml = target.path == "/bml" && request.method() == bhttp::verb::post;
  if (bml || target.path == "/ws") {
    // No Origin at all is a program, not a page: allowed.
    const auto origins = request.count(bhttp::field::origin);
    if (origins > 1 ||
        (origins == 1 && !origin_allowed(sv(request[bhttp::field::origin]), options, port)))
      return Refusal{403, "403 Forbidden: this Origin may not send BML here\n", {}};
  }
  if (bml) {
    const auto types = request.count(bhttp::field::content_type);
    if (types > 1 ||
        (types == 1 && !bml_content_type_allowed(sv(request[bhttp::field::content_type]))))
      return Refusal{415,
                     "415 Unsupported Media Type: POST /bml takes application/xml or "
                     "text/xml\n",
                     {}};
  }
  return std::nullopt;
}

}  // namespace vagus::http
