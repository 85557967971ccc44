// Frames, state and audio out: /ws channels, GET /stream.raw, GET /stream.audio, and
// instructions passed through unchanged.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "http_fixture.h"
#include "vagus/http/audio_chunk.h"
#include "vagus/http/raw_frame.h"
#include "vagus/image_io.h"

namespace vagus::http {
namespace {

using namespace vagus::http::test;

std::span<const std::uint8_t> bytes(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

struct RawFrame {
  RawFrameHeader header;
  std::string payload;
};

// One VGFR frame from a byte stream.
RawFrame read_raw_frame(Client& c) {
  RawFrame f;
  const std::string head = c.read_exactly(kRawFrameHeaderBytes);
  std::string error;
  auto h = decode_raw_frame_header(bytes(head), &error);
  EXPECT_TRUE(h) << error;
  if (!h) return f;
  f.header = *h;
  f.payload = c.read_exactly(h->payloadBytes);
  return f;
}

// One VGFR frame from a whole message.
RawFrame parse_raw_frame(const std::string& message) {
  RawFrame f;
  std::string error;
  auto h = decode_raw_frame_header(bytes(message), &error);
  EXPECT_TRUE(h) << error;
  if (!h) return f;
  f.header = *h;
  EXPECT_EQ(message.size(), kRawFrameHeaderBytes + h->payloadBytes);
  f.payload = message.substr(kRawFrameHeaderBytes);
  return f;
}

struct Audio {
  AudioChunkHeader header;
  std::vector<std::int16_t> samples;
};

Audio parse_audio(const std::string& message) {
  Audio a;
  std::string error;
  auto h = decode_audio_chunk_header(bytes(message), &error);
  EXPECT_TRUE(h) << error;
  if (!h) return a;
  a.header = *h;
  EXPECT_EQ(message.size(), kAudioChunkHeaderBytes + h->payloadBytes());
  auto samples = decode_audio_chunk_samples(bytes(message), &error);
  EXPECT_TRUE(samples) << error;
  if (samples) a.samples = *samples;
  return a;
}

Audio read_audio(Client& c) {
  std::string message = c.read_exactly(kAudioChunkHeaderBytes);
  auto h = decode_audio_chunk_header(bytes(message));
  EXPECT_TRUE(h);
  if (!h) return {};
  message += c.read_exactly(h->payloadBytes());
  return parse_audio(message);
}

HttpAudioChunk make_chunk(std::size_t frames, double start, int channels = 1) {
  HttpAudioChunk chunk;
  chunk.sampleRate = 22050;
  chunk.channels = channels;
  chunk.start = start;
  chunk.samples.resize(frames * static_cast<std::size_t>(channels));
  for (std::size_t i = 0; i < chunk.samples.size(); ++i)
    chunk.samples[i] = static_cast<std::int16_t>((static_cast<int>(i) * 977) % 65536 - 32768);
  return chunk;
}

// The next binary message; text messages (status, feedback, state) on the way are skipped.
std::string next_binary(Client& c) {
  while (true) {
    auto m = read_ws_message(c);
    if (m.opcode == 2) return m.payload;
    EXPECT_EQ(m.opcode, 1);
  }
}

class ChannelsTest : public HttpServerTest {
 protected:
  // Waits until `n` viewers (frame or audio takers) are registered.
  void wait_viewers(std::size_t n) {
    ASSERT_TRUE(eventually([&] { return server_->stats().viewers.size() == n; }));
  }
};

HttpOptions quiet() {
  HttpOptions o;
  o.ws_status_interval_s = 0;  // the status line on connect only
  return o;
}

// ---- /ws -------------------------------------------------------------------------------

TEST_F(ChannelsTest, WsStatusMessageSaysItsType) {
  start(quiet());
  Client c(server_->port());
  ASSERT_EQ(status_of(ws_connect(c, "")), 101);
  const std::string text = read_ws_text(c);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.front(), '{');
  const auto j = nlohmann::json::parse(text);
  EXPECT_EQ(j["type"], "status");
  EXPECT_EQ(j["daemon"]["clients"], 2);
  EXPECT_EQ(j["http"]["websockets"], 1);
}

TEST_F(ChannelsTest, WsStateComesAtTheAskedRate) {
  start(quiet());
  Client c(server_->port());
  ASSERT_EQ(status_of(ws_connect(c, "?state=20")), 101);
  EXPECT_EQ(nlohmann::json::parse(read_ws_text(c))["type"], "status");
  const auto first = nlohmann::json::parse(read_ws_text(c));
  EXPECT_EQ(first["type"], "state");
  EXPECT_EQ(first["tones"]["sympathetic"], 40);
  const auto t0 = std::chrono::steady_clock::now();
  double last_time = first["time"];
  int count = 0;
  while (std::chrono::steady_clock::now() - t0 < 1s) {
    const auto j = nlohmann::json::parse(read_ws_text(c));
    ASSERT_EQ(j["type"], "state");
    EXPECT_GT(j["time"].get<double>(), last_time);  // a fresh snapshot each time
    last_time = j["time"];
    ++count;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double rate = count / seconds;
  EXPECT_GT(rate, 20 * 0.6) << count << " in " << seconds << " s";
  EXPECT_LT(rate, 20 * 1.4) << count << " in " << seconds << " s";
}

TEST_F(ChannelsTest, WsStateRateIsClampedToTheMaximum) {
  HttpOptions o = quiet();
  o.ws_max_state_rate = 10;
  start(o);
  Client c(server_->port());
  ASSERT_EQ(status_of(ws_connect(c, "?state=1000")), 101);
  read_ws_text(c);  // status
  read_ws_text(c);  // the first state, at once
  const auto t0 = std::chrono::steady_clock::now();
  int count = 0;
  while (std::chrono::steady_clock::now() - t0 < 1000ms) {
    read_ws_text(c);
    ++count;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Clamped to the maximum: not above it, and not to nothing either.
  EXPECT_LT(count / seconds, 10 * 1.5) << count << " in " << seconds << " s";
  EXPECT_GT(count / seconds, 10 * 0.5) << count << " in " << seconds << " s";
}

TEST_F(ChannelsTest, WsWithoutStateHookSendsNoState) {
  state_hook_ = false;
  start(quiet());
  Client c(server_->port());
  ASSERT_EQ(status_of(ws_connect(c, "?state=50")), 101);
  EXPECT_EQ(nlohmann::json::parse(read_ws_text(c))["type"], "status");
  std::this_thread::sleep_for(100ms);  // five state periods
  const std::string ping = {static_cast<char>(0x89), static_cast<char>(0x80), 0, 0, 0, 0};
  c.write(ping);
  EXPECT_EQ(read_ws_message(c).opcode, 10);  // the pong, nothing before it
}

TEST_F(ChannelsTest, WsBadChannelValuesAre400) {
  start(quiet());
  for (const char* q : {"?frames=gif", "?state=abc", "?state=-1", "?state=5x", "?audio=2",
                        "?state=%zz"}) {
    Client c(server_->port());
    EXPECT_EQ(status_of(ws_connect(c, q)), 400) << q;
  }
  Client ok(server_->port());
  EXPECT_EQ(status_of(ws_connect(ok, "?frames=none&state=0&audio=0&unknown=1")), 101);
}

TEST_F(ChannelsTest, WsJpegFramesDecode) {
  start(quiet());
  Client c(server_->port());
  ASSERT_EQ(status_of(ws_connect(c, "?frames=jpeg")), 101);
  wait_viewers(1);
  for (std::uint64_t seq = 1; seq <= 3; ++seq) {
    server_->publish(*make_frame(48, 32, seq));
    const RawFrame f = parse_raw_frame(next_binary(c));
    EXPECT_EQ(f.header.format, RawFrameFormat::Jpeg);
    EXPECT_EQ(f.header.width, 48u);
    EXPECT_EQ(f.header.height, 32u);
    EXPECT_EQ(f.header.sequence, seq);
    EXPECT_DOUBLE_EQ(f.header.timestamp, 0.5 * static_cast<double>(seq));
    std::string error;
    auto image = decode_jpeg(std::vector<std::uint8_t>(f.payload.begin(), f.payload.end()), &error);
    ASSERT_TRUE(image) << error;
    EXPECT_EQ(image->width, 48);
    EXPECT_EQ(image->height, 32);
  }
  const auto v = server_->stats().viewers;
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].kind, "ws");
  EXPECT_EQ(v[0].format, "jpeg");
}

TEST_F(ChannelsTest, WsRgbaFramesAreExact) {
  start(quiet());
  Client c(server_->port());
  ASSERT_EQ(status_of(ws_connect(c, "?frames=rgba")), 101);
  wait_viewers(1);
  const auto frame = make_frame(40, 30, 9, true);
  server_->publish(*frame);
  const RawFrame f = parse_raw_frame(next_binary(c));
  EXPECT_EQ(f.header.format, RawFrameFormat::Rgba8);
  EXPECT_EQ(f.header.sequence, 9u);
  ASSERT_EQ(f.payload.size(), frame->rgba->size());
  EXPECT_TRUE(std::equal(frame->rgba->begin(), frame->rgba->end(),
                         reinterpret_cast<const std::uint8_t*>(f.payload.data())));
  EXPECT_EQ(server_->stats().framesEncoded, 0u);  // RGBA needs no encoding
}

TEST_F(ChannelsTest, WsAudioChunksDecode) {
  start(quiet());
  Client c(server_->port());
  ASSERT_EQ(status_of(ws_connect(c, "?audio=1")), 101);
  wait_viewers(1);
  const auto a = make_chunk(441, 2.5);
  const auto b = make_chunk(100, 2.52, 2);
  server_->publish_audio(a);
  server_->publish_audio(b);
  const Audio first = parse_audio(next_binary(c));
  EXPECT_EQ(first.header.sampleRate, 22050u);
  EXPECT_EQ(first.header.channels, 1);
  EXPECT_EQ(first.header.frames, 441u);
  EXPECT_DOUBLE_EQ(first.header.start, 2.5);
  EXPECT_EQ(first.samples, a.samples);
  const Audio second = parse_audio(next_binary(c));
  EXPECT_EQ(second.header.channels, 2);
  EXPECT_EQ(second.header.frames, 100u);
  EXPECT_EQ(second.header.sequence, first.header.sequence + 1);
  EXPECT_EQ(second.samples, b.samples);
  // Frames are not sent to a socket that asked only for audio.
  server_->publish(*make_frame(16, 16, 1));
  server_->publish_audio(make_chunk(10, 3.0));
  EXPECT_EQ(parse_audio(next_binary(c)).header.frames, 10u);
}

TEST_F(ChannelsTest, WsAllChannelsTogetherKeepFeedback) {
  start(quiet());
  Client c(server_->port());
  ASSERT_EQ(status_of(ws_connect(c, "?state=30&frames=jpeg&audio=1")), 101);
  wait_viewers(1);
  c.write(masked_text_frame("<bml id=\"b1\"/>"));
  server_->publish(*make_frame(32, 32, 1));
  server_->publish_audio(make_chunk(64, 0.0));
  bool frame = false, audio = false, ended = false, state = false;
  const auto t0 = std::chrono::steady_clock::now();
  while (!(frame && audio && ended && state) && std::chrono::steady_clock::now() - t0 < 5s) {
    const auto m = read_ws_message(c);
    if (m.opcode == 2) {
      if (m.payload.rfind("VGFR", 0) == 0) frame = true;
      if (m.payload.rfind("VGAU", 0) == 0) audio = true;
    } else if (!m.payload.empty() && m.payload.front() == '<') {
      if (m.payload.find("b1:end") != std::string::npos) ended = true;
    } else {
      const auto j = nlohmann::json::parse(m.payload);
      if (j["type"] == "state") state = true;
    }
  }
  EXPECT_TRUE(frame && audio && ended && state);
}

// ---- instructions pass through ---------------------------------------------------------

TEST_F(ChannelsTest, InstructionsPassThroughUnchanged) {
  start(quiet());
  const std::string still = "<?vagus still a.png?>";
  const auto r = get("POST /bml HTTP/1.1\r\nContent-Length: " + std::to_string(still.size()) +
                     "\r\n\r\n" + still);
  EXPECT_EQ(status_of(r), 200);
  Client c(server_->port());
  ASSERT_EQ(status_of(ws_connect(c, "")), 101);
  read_ws_text(c);
  const std::string record = "<?vagus record start a.mp4?>";
  c.write(masked_text_frame(record));
  // The fake's feedback, to its last line: the hook has run and is done.
  while (read_ws_text(c).find("b1:end") == std::string::npos) {
  }
  ASSERT_EQ(performed_.size(), 2u);
  EXPECT_EQ(performed_[0], still);
  EXPECT_EQ(performed_[1], record);
}

// ---- /stream.raw -----------------------------------------------------------------------

TEST_F(ChannelsTest, RawStreamCarriesJpegFramesBackToBack) {
  start();
  Client c(server_->port());
  c.write("GET /stream.raw?format=jpeg HTTP/1.1\r\n\r\n");
  const auto head = c.read_until("\r\n\r\n");
  EXPECT_EQ(status_of(head), 200);
  EXPECT_EQ(header_of(head, "Content-Type"), "application/x-vagus-frames");
  EXPECT_EQ(header_of(head, "X-Vagus-Format"), "jpeg");
  EXPECT_EQ(header_of(head, "Content-Length"), "");
  wait_viewers(1);
  for (std::uint64_t seq = 1; seq <= 3; ++seq) {
    server_->publish(*make_frame(64, 48, seq));
    const RawFrame f = read_raw_frame(c);
    EXPECT_EQ(f.header.format, RawFrameFormat::Jpeg);
    EXPECT_EQ(f.header.sequence, seq);
    std::string error;
    auto image = decode_jpeg(std::vector<std::uint8_t>(f.payload.begin(), f.payload.end()), &error);
    ASSERT_TRUE(image) << error;
    EXPECT_EQ(image->width, 64);
  }
  ASSERT_TRUE(eventually([&] {
    auto v = server_->stats().viewers;
    return v.size() == 1 && v[0].framesSent == 3;
  }));
  const auto j = nlohmann::json::parse(body_of(get("GET /status HTTP/1.1\r\n\r\n")));
  ASSERT_EQ(j["http"]["viewers"].size(), 1u);
  EXPECT_EQ(j["http"]["viewers"][0]["kind"], "raw");
  EXPECT_EQ(j["http"]["viewers"][0]["format"], "jpeg");
  EXPECT_EQ(j["http"]["viewers"][0]["framesSent"], 3);
}

TEST_F(ChannelsTest, RawStreamRgbaIsExactAndDefaultFormatIsJpeg) {
  start();
  Client rgba(server_->port());
  rgba.write("GET /stream.raw?format=rgba HTTP/1.1\r\n\r\n");
  EXPECT_EQ(header_of(rgba.read_until("\r\n\r\n"), "X-Vagus-Format"), "rgba");
  Client plain(server_->port());
  plain.write("GET /stream.raw HTTP/1.1\r\n\r\n");
  EXPECT_EQ(header_of(plain.read_until("\r\n\r\n"), "X-Vagus-Format"), "jpeg");
  wait_viewers(2);
  const auto frame = make_frame(20, 10, 4, true);
  server_->publish(*frame);
  const RawFrame f = read_raw_frame(rgba);
  EXPECT_EQ(f.header.format, RawFrameFormat::Rgba8);
  EXPECT_EQ(f.header.width, 20u);
  EXPECT_EQ(f.header.height, 10u);
  EXPECT_EQ(f.payload, std::string(frame->rgba->begin(), frame->rgba->end()));
  EXPECT_EQ(read_raw_frame(plain).header.format, RawFrameFormat::Jpeg);
}

TEST_F(ChannelsTest, RawStreamBadFormatIs400) {
  start();
  EXPECT_EQ(status_of(get("GET /stream.raw?format=gif HTTP/1.1\r\n\r\n")), 400);
  EXPECT_EQ(status_of(get("GET /stream.raw?format=none HTTP/1.1\r\n\r\n")), 400);
  EXPECT_EQ(status_of(get("POST /stream.raw HTTP/1.1\r\n\r\n")), 405);
}

TEST_F(ChannelsTest, OneJpegEncodeServesEveryKindOfViewer) {
  start(quiet());
  Client mjpeg(server_->port()), raw(server_->port()), ws(server_->port());
  mjpeg.write("GET /stream.mjpg HTTP/1.1\r\n\r\n");
  mjpeg.read_until("\r\n\r\n");
  raw.write("GET /stream.raw?format=jpeg HTTP/1.1\r\n\r\n");
  raw.read_until("\r\n\r\n");
  ASSERT_EQ(status_of(ws_connect(ws, "?frames=jpeg")), 101);
  wait_viewers(3);
  server_->publish(*make_frame(32, 32, 1));
  const std::string from_raw = read_raw_frame(raw).payload;
  EXPECT_EQ(parse_raw_frame(next_binary(ws)).payload, from_raw);  // the same bytes
  EXPECT_EQ(server_->stats().framesEncoded, 1u);
}

TEST_F(ChannelsTest, SlowRawViewerDropsFramesWithoutSlowingPublish) {
  HttpOptions o;
  o.viewer_send_buffer_bytes = 64 * 1024;
  start(o);
  Client slow(server_->port(), 4096);  // never reads
  slow.write("GET /stream.raw?format=rgba HTTP/1.1\r\n\r\n");
  Client fast(server_->port());
  fast.write("GET /stream.raw?format=rgba HTTP/1.1\r\n\r\n");
  fast.read_until("\r\n\r\n");
  wait_viewers(2);
  constexpr int kFrames = 60;
  std::chrono::steady_clock::duration in_publish{}, longest{};
  for (int seq = 1; seq <= kFrames; ++seq) {
    const auto frame = make_frame(256, 256, static_cast<std::uint64_t>(seq), true);
    const auto t0 = std::chrono::steady_clock::now();
    server_->publish(*frame);
    const auto spent = std::chrono::steady_clock::now() - t0;
    in_publish += spent;
    longest = std::max(longest, spent);
    ASSERT_EQ(read_raw_frame(fast).header.sequence, static_cast<std::uint64_t>(seq));
  }
  // A publish() that waited for the stalled viewer would never return; one that copies a
  // 256 KiB frame takes well under a millisecond (generous for sanitizers and a busy machine).
  EXPECT_LT(std::chrono::duration<double>(longest).count(), 0.5);
  EXPECT_LT(std::chrono::duration<double>(in_publish).count(), 3.0);
  ASSERT_TRUE(eventually([&] {
    for (const auto& v : server_->stats().viewers)
      if (v.framesSent == kFrames) return true;
    return false;
  }));
  std::uint64_t fast_dropped = 1, slow_dropped = 0, slow_sent = kFrames;
  for (const auto& v : server_->stats().viewers) {
    if (v.framesSent == kFrames) {
      fast_dropped = v.framesDropped;
    } else {
      slow_dropped = v.framesDropped;
      slow_sent = v.framesSent;
    }
  }
  EXPECT_EQ(fast_dropped, 0u);
  EXPECT_GT(slow_dropped, 0u);
  EXPECT_LT(slow_sent, static_cast<std::uint64_t>(kFrames));
}

// ---- /stream.audio ---------------------------------------------------------------------

TEST_F(ChannelsTest, AudioStreamCarriesChunksBackToBack) {
  start();
  server_->publish_audio(make_chunk(10, 0.0));  // nobody listening: counted, not sent
  Client c(server_->port());
  c.write("GET /stream.audio HTTP/1.1\r\n\r\n");
  const auto head = c.read_until("\r\n\r\n");
  EXPECT_EQ(status_of(head), 200);
  EXPECT_EQ(header_of(head, "Content-Type"), "application/x-vagus-audio");
  wait_viewers(1);
  std::vector<HttpAudioChunk> sent;
  for (int i = 0; i < 4; ++i) {
    sent.push_back(make_chunk(2205, 1.0 + 0.1 * i));
    server_->publish_audio(sent.back());
  }
  std::uint64_t last_sequence = 0;
  for (const auto& chunk : sent) {
    const Audio a = read_audio(c);
    EXPECT_DOUBLE_EQ(a.header.start, chunk.start);
    EXPECT_EQ(a.samples, chunk.samples);
    if (last_sequence) {
      EXPECT_EQ(a.header.sequence, last_sequence + 1);
    }
    last_sequence = a.header.sequence;
  }
  EXPECT_EQ(last_sequence, 5u);  // the one nobody heard took sequence 1
  server_->publish(*make_frame(16, 16, 1));  // an audio listener takes no frames
  EXPECT_EQ(server_->stats().framesEncoded, 0u);
  const auto stats = server_->stats();
  EXPECT_EQ(stats.audioPublished, 5u);
  ASSERT_EQ(stats.viewers.size(), 1u);
  EXPECT_EQ(stats.viewers[0].kind, "audio");
  EXPECT_TRUE(stats.viewers[0].audio);
  EXPECT_TRUE(eventually([&] { return server_->stats().viewers[0].audioSent == 4; }));
}

TEST_F(ChannelsTest, InvalidAudioChunksAreCountedAndDropped) {
  start();
  Client c(server_->port());
  c.write("GET /stream.audio HTTP/1.1\r\n\r\n");
  c.read_until("\r\n\r\n");
  wait_viewers(1);
  HttpAudioChunk bad = make_chunk(10, 0.0);
  bad.channels = 0;
  server_->publish_audio(bad);
  bad = make_chunk(10, 0.0);
  bad.sampleRate = 0;
  server_->publish_audio(bad);
  bad = make_chunk(5, 0.0, 2);
  bad.samples.pop_back();  // not a whole frame
  server_->publish_audio(bad);
  server_->publish_audio(make_chunk(kMaxAudioChunkFrames + 1, 0.0));
  server_->publish_audio(make_chunk(3, 7.0));
  const Audio a = read_audio(c);  // only the valid one arrives
  EXPECT_EQ(a.header.frames, 3u);
  EXPECT_EQ(a.header.sequence, 1u);
  EXPECT_EQ(server_->stats().audioRefused, 4u);
  EXPECT_EQ(server_->stats().audioPublished, 1u);
}

TEST_F(ChannelsTest, WholeUtteranceAtOnceReachesAReadingListener) {
  start();
  Client c(server_->port());
  c.write("GET /stream.audio HTTP/1.1\r\n\r\n");
  c.read_until("\r\n\r\n");
  wait_viewers(1);
  // 20 s of speech in 100 ms chunks, published in one go as a speech sink may when the
  // utterance is scheduled: far more chunks than a socket takes at once, far under the bytes.
  constexpr int kChunks = 200;
  for (int i = 0; i < kChunks; ++i) server_->publish_audio(make_chunk(2205, 0.1 * i));
  for (int i = 0; i < kChunks; ++i) {
    const Audio a = read_audio(c);
    ASSERT_EQ(a.header.sequence, static_cast<std::uint64_t>(i + 1));
    EXPECT_DOUBLE_EQ(a.header.start, 0.1 * i);
  }
  EXPECT_EQ(server_->stats().viewers[0].audioDropped, 0u);
}

TEST_F(ChannelsTest, StalledAudioListenerDropsBeyondItsQueue) {
  HttpOptions o;
  o.audio_queue_bytes = 2 * (kAudioChunkHeaderBytes + 2 * kMaxAudioChunkFrames);  // two chunks
  start(o);
  Client stalled(server_->port(), 4096);
  stalled.write("GET /stream.audio HTTP/1.1\r\n\r\n");
  wait_viewers(1);
  constexpr int kChunks = 24;  // ~23 MB: more than any kernel buffer holds
  for (int i = 0; i < kChunks; ++i) server_->publish_audio(make_chunk(kMaxAudioChunkFrames, i));
  ASSERT_TRUE(eventually([&] {
    const auto v = server_->stats().viewers;
    return v.size() == 1 && v[0].audioSent + v[0].audioDropped + 2 >= kChunks &&
           v[0].audioDropped > 0;
  }));
}

}  // namespace
}  // namespace vagus::http
