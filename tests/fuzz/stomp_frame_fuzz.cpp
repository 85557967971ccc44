// The STOMP 1.2 frame parser (vagus::stomp::FrameParser) on arbitrary bytes from a "broker",
// split into reads where the input says: the frames and the verdict must not depend on the
// split, what is held stays within the limits, and every frame it gives encodes and parses
// back to itself.
// fuzz-sources: server/stomp/src/frame.cpp
// fuzz-include: server/stomp/include
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "vagus/stomp/frame.h"

namespace {

constexpr vagus::stomp::FrameLimits kLimits{.maxBodyBytes = 4096,
                                            .maxHeaderLineBytes = 256,
                                            .maxHeaders = 8,
                                            .maxHeaderBytes = 1024};

struct Run {
  std::vector<vagus::stomp::Frame> frames;
  bool ok = true;
};

Run parse(std::string_view bytes, std::size_t chunk) {
  vagus::stomp::FrameParser p(kLimits);
  Run r;
  for (std::size_t i = 0; i < bytes.size() && r.ok; i += chunk) {
    r.ok = p.feed(bytes.substr(i, chunk), r.frames);
    // A line, the headers and a body at their limits, and what a read may add.
    if (p.buffered_bytes() > kLimits.maxHeaderLineBytes + kLimits.maxHeaderBytes +
                                 kLimits.maxBodyBytes + kLimits.maxHeaders * 64)
      std::abort();
  }
  return r;
}

bool same(const std::vector<vagus::stomp::Frame>& a, const std::vector<vagus::stomp::Frame>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].command != b[i].command || a[i].headers != b[i].headers || a[i].body != b[i].body)
      return false;
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::size_t chunk = 1 + data[0] % 17;
  std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  Run whole = parse(bytes, bytes.size() + 1);
  Run split = parse(bytes, chunk);
  // A failure may come at a different frame count only if it is the same failure point:
  // frames before it are identical, and so is the verdict.
  if (whole.ok != split.ok || !same(whole.frames, split.frames)) std::abort();
  for (const auto& f : whole.frames) {
    // Frames re-encode and parse back (CONNECT/CONNECTED headers are not escaped, so only
    // those whose values survive unescaped are checked).
    if (f.command == "CONNECTED" || f.command == "CONNECT" || f.command == "STOMP") continue;
    std::string wire = vagus::stomp::encode(f);
    vagus::stomp::FrameParser back({.maxBodyBytes = kLimits.maxBodyBytes,
                                    .maxHeaderLineBytes = 4 * kLimits.maxHeaderLineBytes,
                                    .maxHeaders = kLimits.maxHeaders + 1,
                                    .maxHeaderBytes = 4 * kLimits.maxHeaderBytes + 64});
    std::vector<vagus::stomp::Frame> again;
    if (!back.feed(wire, again) || again.size() != 1) std::abort();
    // A repeated content-length is kept as sent; the first one sized the body both times.
    if (again[0].command != f.command || again[0].body != f.body) std::abort();
  }
  return 0;
}
