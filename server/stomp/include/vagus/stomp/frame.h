// STOMP 1.2 frames (https://stomp.github.io/stomp-specification-1.2.html): a parser for the
// byte stream a broker sends and an encoder for the frames vagusd sends. Pure: no sockets, no
// clocks, so that it can be fuzzed (tests/fuzz/stomp_frame_fuzz.cpp).
//
//   vagus::stomp::FrameParser parser;             // limits: FrameLimits
//   std::vector<vagus::stomp::Frame> frames;
//   if (!parser.feed(bytes, frames)) report(parser.error());  // the stream is unusable
//   std::string wire = vagus::stomp::encode(frame);
//
// A frame is a command line, header lines `name:value`, an empty line, the body and a NUL.
// With a content-length header the body is that many bytes (NULs allowed) followed by a NUL;
// without one it runs to the first NUL. Between frames, EOLs (LF or CRLF) are heart-beats.
// Header names and values are unescaped (\r \n \c \\; any other escape is an error), except
// in CONNECT and CONNECTED frames, as the specification says. A repeated header keeps its
// first value. Everything the broker sends is untrusted: each limit below ends the stream
// with an error as soon as it is passed, before the bytes are kept.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vagus::stomp {

// Largest body: a BML document (vagusd's default --max-document-bytes) plus a VHMsg prefix.
inline constexpr std::size_t kMaxBodyBytes = (std::size_t{1} << 20) + 4096;
// One command or header line, escapes included.
inline constexpr std::size_t kMaxHeaderLineBytes = 8 * 1024;
// Header lines of one frame, and their bytes together.
inline constexpr std::size_t kMaxHeaders = 64;
inline constexpr std::size_t kMaxHeaderBytes = 32 * 1024;

struct FrameLimits {
  std::size_t maxBodyBytes = kMaxBodyBytes;
  std::size_t maxHeaderLineBytes = kMaxHeaderLineBytes;
  std::size_t maxHeaders = kMaxHeaders;
  std::size_t maxHeaderBytes = kMaxHeaderBytes;
};

struct Frame {
  std::string command;  // CONNECTED, MESSAGE, RECEIPT, ERROR; SEND, SUBSCRIBE, ...
  std::vector<std::pair<std::string, std::string>> headers;
  std::string body;

  // The first value of a header, if present.
  std::optional<std::string_view> header(std::string_view name) const;
  Frame& add(std::string name, std::string value) {
    headers.emplace_back(std::move(name), std::move(value));
    return *this;
  }
};

// The commands a client may receive (server frames) and send (client frames).
bool is_server_command(std::string_view command);
bool is_client_command(std::string_view command);

// Header escaping of STOMP 1.2 (not applied to CONNECT and CONNECTED).
std::string escape_header(std::string_view text);
// false: an undefined escape or a trailing backslash.
bool unescape_header(std::string_view text, std::string& out);

// The wire form of a frame, NUL included. A frame whose body holds a NUL gets a
// content-length header (which ActiveMQ maps to a JMS BytesMessage); others none, so that the
// broker delivers them to JMS clients as TextMessages.
std::string encode(const Frame& frame);
// One heart-beat.
inline constexpr std::string_view kHeartbeat = "\n";

class FrameParser {
 public:
  explicit FrameParser(FrameLimits limits = {});

  // Appends every frame the bytes complete. false: the stream broke a rule or a limit
  // (error() says which); the parser then takes nothing more until reset().
  bool feed(std::string_view bytes, std::vector<Frame>& out);
  const std::string& error() const { return error_; }
  bool failed() const { return !error_.empty(); }
  // Heart-beat EOLs seen since construction or reset().
  std::size_t heartbeats() const { return heartbeats_; }
  // Bytes of the frame in progress that are held (bounded by the limits).
  std::size_t buffered_bytes() const { return line_.size() + frame_.body.size() + headerBytes_; }
  void reset();

 private:
  enum class State { Idle, Command, Headers, Body, Nul };
  bool fail(std::string why);
  bool take_line(std::string_view line);
  bool end_headers();
  void emit(std::vector<Frame>& out);

  FrameLimits limits_;
  State state_ = State::Idle;
  std::string line_;     // the command or header line so far
  Frame frame_;
  std::size_t headerBytes_ = 0;
  std::optional<std::size_t> contentLength_;
  std::size_t heartbeats_ = 0;
  std::string error_;
};

}  // namespace vagus::stomp
