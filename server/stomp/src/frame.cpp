// STOMP 1.2 frame parsing and encoding (vagus/stomp/frame.h).
#include "vagus/stomp/frame.h"

#include <algorithm>
#include <cstring>

namespace vagus::stomp {
namespace {

constexpr std::string_view kServerCommands[] = {"CONNECTED", "MESSAGE", "RECEIPT", "ERROR"};
constexpr std::string_view kClientCommands[] = {"CONNECT", "STOMP",  "SEND",   "SUBSCRIBE",
                                                "UNSUBSCRIBE", "ACK", "NACK", "BEGIN",
                                                "COMMIT", "ABORT",   "DISCONNECT"};

// CONNECT and CONNECTED predate escaping: their headers are taken as they are.
bool escapes_headers(std::string_view command) {
  return command != "CONNECT" && command != "CONNECTED" && command != "STOMP";
}

bool parse_length(std::string_view text, std::size_t max, std::size_t& out) {
  if (text.empty() || text.size() > 12) return false;
  std::size_t v = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<std::size_t>(c - '0');
  }
  if (v > max) return false;
  out = v;
  return true;
}

}  // namespace

std::optional<std::string_view> Frame::header(std::string_view name) const {
  for (const auto& [k, v] : headers)
    if (k == name) return std::string_view(v);
  return std::nullopt;
}

bool is_server_command(std::string_view command) {
  return std::find(std::begin(kServerCommands), std::end(kServerCommands), command) !=
         std::end(kServerCommands);
}

bool is_client_command(std::string_view command) {
  return std::find(std::begin(kClientCommands), std::end(kClientCommands), command) !=
         std::end(kClientCommands);
}

std::string escape_header(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '\r': out += "\\r"; break;
      case '\n': out += "\\n"; break;
      case ':': out += "\\c"; break;
      case '\\': out += "\\\\"; break;
      default: out += c;
    }
  }
  return out;
}

bool unescape_header(std::string_view text, std::string& out) {
  out.clear();
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '\\') {
      out += text[i];
      continue;
    }
    if (++i == text.size()) return false;
    switch (text[i]) {
      case 'r': out += '\r'; break;
      case 'n': out += '\n'; break;
      case 'c': out += ':'; break;
      case '\\': out += '\\'; break;
      default: return false;
    }
  }
  return true;
}

std::string encode(const Frame& frame) {
  const bool esc = escapes_headers(frame.command);
  std::string out;
  out.reserve(frame.command.size() + frame.body.size() + 64 * (frame.headers.size() + 1));
  out += frame.command;
  out += '\n';
  bool hasLength = false;
  for (const auto& [k, v] : frame.headers) {
    if (k == "content-length") hasLength = true;
    out += esc ? escape_header(k) : k;
    out += ':';
    out += esc ? escape_header(v) : v;
    out += '\n';
  }
  if (!hasLength && frame.body.find('\0') != std::string::npos)
    out += "content-length:" + std::to_string(frame.body.size()) + "\n";
  out += '\n';
  out += frame.body;
  out += '\0';
  return out;
}

FrameParser::FrameParser(FrameLimits limits) : limits_(limits) {}

void FrameParser::reset() {
  state_ = State::Idle;
  line_.clear();
  frame_ = Frame{};
  headerBytes_ = 0;
  contentLength_.reset();
  heartbeats_ = 0;
  error_.clear();
}

bool FrameParser::fail(std::string why) {
  error_ = std::move(why);
  line_.clear();
  frame_ = Frame{};
  return false;
}

// One complete command or header line, its EOL removed.
bool FrameParser::take_line(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (state_ == State::Command) {
    if (line.empty()) return fail("empty command line");
    for (char c : line)
      if (c < 'A' || c > 'Z') return fail("malformed command");
    frame_.command.assign(line);
    state_ = State::Headers;
    return true;
  }
  if (line.empty()) return end_headers();
  if (frame_.headers.size() >= limits_.maxHeaders)
    return fail("more than " + std::to_string(limits_.maxHeaders) + " headers");
  headerBytes_ += line.size();
  if (headerBytes_ > limits_.maxHeaderBytes)
    return fail("headers over " + std::to_string(limits_.maxHeaderBytes) + " bytes");
  std::size_t colon = line.find(':');
  if (colon == std::string_view::npos) return fail("header line without ':'");
  if (colon == 0) return fail("header with an empty name");
  std::string name, value;
  if (escapes_headers(frame_.command)) {
    if (!unescape_header(line.substr(0, colon), name) ||
        !unescape_header(line.substr(colon + 1), value))
      return fail("undefined escape in a header");
  } else {
    name.assign(line.substr(0, colon));
    value.assign(line.substr(colon + 1));
  }
  if (name == "content-length" && !frame_.header("content-length")) {
    std::size_t n = 0;
    if (!parse_length(value, limits_.maxBodyBytes, n))
      return fail("content-length not a number of at most " +
                  std::to_string(limits_.maxBodyBytes) + " bytes");
    contentLength_ = n;
  }
  frame_.headers.emplace_back(std::move(name), std::move(value));
  return true;
}

bool FrameParser::end_headers() {
  state_ = State::Body;
  if (contentLength_) frame_.body.reserve(*contentLength_);  // at most maxBodyBytes
  return true;
}

void FrameParser::emit(std::vector<Frame>& out) {
  out.push_back(std::move(frame_));
  frame_ = Frame{};
  headerBytes_ = 0;
  contentLength_.reset();
  state_ = State::Idle;
}

bool FrameParser::feed(std::string_view bytes, std::vector<Frame>& out) {
  if (failed()) return false;
  std::size_t i = 0;
  while (i < bytes.size()) {
    switch (state_) {
      case State::Idle: {
        char c = bytes[i];
        if (c == '\n') {
          ++heartbeats_;
          ++i;
        } else if (c == '\r') {
          ++i;  // the CR of a CRLF heart-beat
        } else {
          state_ = State::Command;
        }
        break;
      }
      case State::Command:
      case State::Headers: {
        const char* start = bytes.data() + i;
        const void* nl = std::memchr(start, '\n', bytes.size() - i);
        std::size_t n = nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - start)
                           : bytes.size() - i;
        if (line_.size() + n > limits_.maxHeaderLineBytes)
          return fail("a command or header line over " +
                      std::to_string(limits_.maxHeaderLineBytes) + " bytes");
        if (std::memchr(start, '\0', n) != nullptr) return fail("NUL in a header");
        line_.append(start, n);
        i += n;
        if (nl) {
          ++i;
          std::string line = std::move(line_);
          line_.clear();
          if (!take_line(line)) return false;
        }
        break;
      }
      case State::Body: {
        std::size_t avail = bytes.size() - i;
        if (contentLength_) {
          std::size_t need = *contentLength_ - frame_.body.size();
          std::size_t n = std::min(need, avail);
          frame_.body.append(bytes.data() + i, n);
          i += n;
          if (frame_.body.size() == *contentLength_) state_ = State::Nul;
          break;
        }
        const char* start = bytes.data() + i;
        const void* nul = std::memchr(start, '\0', avail);
        std::size_t n =
            nul ? static_cast<std::size_t>(static_cast<const char*>(nul) - start) : avail;
        if (frame_.body.size() + n > limits_.maxBodyBytes)
          return fail("a body over " + std::to_string(limits_.maxBodyBytes) + " bytes");
        frame_.body.append(start, n);
        i += n;
        if (nul) {
          ++i;
          emit(out);
        }
        break;
      }
      case State::Nul:
        if (bytes[i] != '\0') return fail("no NUL after content-length bytes");
        ++i;
        emit(out);
        break;
    }
  }
  return true;
}

}  // namespace vagus::stomp
