#include "answer.h"

#include <cstdio>
#include <memory>
#include <string>
#include <string_view>
#include <utility>

namespace vagus::http::detail {

const char* reason(int status) {
  switch (status) {
    case 101: return "Switching Protocols";
    case 200: return "OK";
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 411: return "Length Required";
    case 413: return "Content Too Large";
    case 415: return "Unsupported Media Type";
    case 421: return "Misdirected Request";
    case 426: return "Upgrade Required";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    case 503: return "Service Unavailable";
    case 504: return "Gateway Timeout";
    case 505: return "HTTP Version Not Supported";
    default: return "Unknown";
  }
}


std::string response_head(int status, std::string_view type, std::size_t length,
                          std::string_view extra_headers) {
  std::string out = "HTTP/1.1 " + std::to_string(status) + " " + reason(status) + "\r\n";
  out += "Content-Type: ";
  out += type;
  out += "\r\nContent-Length: " + std::to_string(length) + "\r\n";
  out += "Cache-Control: no-store\r\nConnection: close\r\n";
  out += extra_headers;
  out += "\r\n";
  return out;
}

Bytes response(int status, std::string_view type, std::string_view body,
               std::string_view extra_headers) {
  std::string out = response_head(status, type, body.size(), extra_headers);
  out += body;
  return std::make_shared<const std::string>(std::move(out));
}

Bytes error_response(int status, std::string_view extra_headers) {
  return response(status, "text/plain; charset=utf-8",
                  std::to_string(status) + " " + reason(status) + "\n", extra_headers);
}

std::string format_time(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

}  // namespace vagus::http::detail
