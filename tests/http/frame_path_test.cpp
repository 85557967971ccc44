// The live frame's path without copies: the span encoders, the HttpFrame made on a renderer
// Image's own pixels, and one JPEG per frame shared by the streams and /frame.jpg.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "http_fixture.h"
#include "vagus/http/live_frame.h"
#include "vagus/http/raw_frame.h"
#include "vagus/image_io.h"

namespace vagus::http {
namespace {

using namespace vagus::http::test;

vagus::Image renderer_frame(int w, int h, std::uint64_t seq) {
  vagus::Image f;
  f.width = w;
  f.height = h;
  f.sequence = seq;
  f.rgba.resize(static_cast<std::size_t>(w) * h * 4);
  for (std::size_t i = 0; i < f.rgba.size(); ++i)
    f.rgba[i] = static_cast<std::uint8_t>((i * 7 + seq * 31) % 251);
  return f;
}

TEST(FrameCodec, SpanEncodersGiveTheFrameEncodersBytes) {
  // The HTTP side encodes from a shared buffer through the span overloads; a pixel range
  // inside a larger buffer must encode exactly like the Image that holds those pixels.
  const vagus::Image f = renderer_frame(37, 21, 1);  // odd sizes: 4:2:0 edges, row strides
  std::vector<std::uint8_t> padded(f.rgba.size() + 64, 0xAB);
  std::copy(f.rgba.begin(), f.rgba.end(), padded.begin() + 32);
  const std::span<const std::uint8_t> inside(padded.data() + 32, f.rgba.size());
  std::string error;
  const auto jpeg = vagus::encode_jpeg(inside, f.width, f.height, 85, &error);
  ASSERT_FALSE(jpeg.empty()) << error;
  EXPECT_EQ(jpeg, vagus::encode_jpeg(f, 85, &error));
  const auto png = vagus::encode_png(inside, f.width, f.height, &error, 1);
  ASSERT_FALSE(png.empty()) << error;
  EXPECT_EQ(png, vagus::encode_png(f, &error, 1));
  auto back = decode_jpeg(jpeg, &error);
  ASSERT_TRUE(back) << error;
  EXPECT_EQ(back->width, 37);
  EXPECT_EQ(back->height, 21);
}

TEST(FrameCodec, InconsistentOrOversizedFramesAreRefusedWithAReason) {
  std::vector<std::uint8_t> rgba(16 * 16 * 4);
  std::string error;
  EXPECT_TRUE(vagus::encode_jpeg(std::span(rgba).first(100), 16, 16, 85, &error).empty());
  EXPECT_NE(error.find("bytes"), std::string::npos) << error;
  error.clear();
  EXPECT_TRUE(vagus::encode_png(rgba, 0, 16, &error, 1).empty());
  EXPECT_NE(error.find("outside"), std::string::npos) << error;
  EXPECT_TRUE(vagus::encode_jpeg({}, vagus::kMaxFrameWidth + 1, 1, 85, &error).empty());
  EXPECT_FALSE(vagus::valid_rgba(rgba, 16, 15, nullptr));
  EXPECT_TRUE(vagus::valid_rgba(rgba, 16, 16, nullptr));
}

TEST(LiveFrame, ShareFrameUsesTheFramesOwnPixelsAndKeepsItAlive) {
  auto frame = std::make_shared<const vagus::Image>(renderer_frame(8, 4, 9));
  const std::uint8_t* pixels = frame->rgba.data();
  std::weak_ptr<const vagus::Image> watch = frame;
  auto shared = share_frame(frame, 1.25);
  ASSERT_TRUE(shared);
  EXPECT_EQ(shared->rgba->data(), pixels);  // no copy
  EXPECT_EQ(shared->pixels().size(), 8u * 4u * 4u);
  EXPECT_EQ(shared->width, 8);
  EXPECT_EQ(shared->height, 4);
  EXPECT_EQ(shared->sequence, 9u);
  EXPECT_EQ(shared->time, 1.25);
  frame.reset();
  EXPECT_FALSE(watch.expired());  // the HttpFrame holds the renderer's Image
  shared.reset();
  EXPECT_TRUE(watch.expired());
  EXPECT_EQ(share_frame(nullptr, 0.0), nullptr);
}

TEST(LiveFrame, LatestFrameSwapsPointersOnly) {
  LatestFrame latest;
  EXPECT_EQ(latest.get(), nullptr);
  auto a = share_frame(std::make_shared<const vagus::Image>(renderer_frame(2, 2, 1)), 0.0);
  latest.set(a);
  EXPECT_EQ(latest.get(), a);
  EXPECT_EQ(latest.get()->rgba, a->rgba);
  latest.set(nullptr);
  EXPECT_EQ(latest.get(), nullptr);
}

// One MJPEG part: its head and JPEG bytes.
std::string read_part_jpeg(Client& c) {
  const std::string head = c.read_until("\r\n\r\n");
  const auto length = std::stoul(header_of("\r\n" + head, "Content-Length"));
  std::string jpeg = c.read_exactly(length);
  EXPECT_EQ(c.read_exactly(2), "\r\n");
  return jpeg;
}

TEST_F(HttpServerTest, FrameJpgServesTheStreamsJpegOfTheSameFrame) {
  start();
  Client c(server_->port());
  c.write("GET /stream.mjpg HTTP/1.1\r\n\r\n");
  c.read_until("\r\n\r\n");
  ASSERT_TRUE(eventually([&] { return server_->stats().viewers.size() == 1; }));
  auto f = make_frame(40, 30, 4);
  server_->publish(*f);
  {
    std::lock_guard lock(mutex_);
    frame_ = f;
  }
  const std::string streamed = read_part_jpeg(c);
  const auto r = get("GET /frame.jpg HTTP/1.1\r\n\r\n");
  ASSERT_EQ(status_of(r), 200);
  EXPECT_TRUE(body_of(r) == streamed);
  EXPECT_EQ(server_->stats().framesEncoded, 1u);
}

TEST_F(HttpServerTest, StreamReusesAStillJpegOfTheSameFrame) {
  start();
  auto f = make_frame(40, 30, 5);
  {
    std::lock_guard lock(mutex_);
    frame_ = f;
  }
  const std::string still = body_of(get("GET /frame.jpg HTTP/1.1\r\n\r\n"));
  ASSERT_FALSE(still.empty());
  Client c(server_->port());
  c.write("GET /stream.mjpg HTTP/1.1\r\n\r\n");
  c.read_until("\r\n\r\n");
  ASSERT_TRUE(eventually([&] { return server_->stats().viewers.size() == 1; }));
  server_->publish(*f);
  EXPECT_TRUE(read_part_jpeg(c) == still);
  EXPECT_EQ(server_->stats().framesEncoded, 0u);  // nothing new to encode for the stream
  // A different frame is encoded.
  server_->publish(*make_frame(40, 30, 6, true));
  EXPECT_TRUE(read_part_jpeg(c) != still);
  EXPECT_EQ(server_->stats().framesEncoded, 1u);
}

TEST_F(HttpServerTest, StillsFollowTheBufferNotJustTheSequence) {
  start();
  // Two frames with one sequence number (a renderer restarted): each still shows its own.
  auto a = make_frame(24, 16, 3);
  auto b = make_frame(24, 16, 3, true);
  std::string error;
  for (const char* path : {"/frame.png", "/frame.jpg"}) {
    {
      std::lock_guard lock(mutex_);
      frame_ = a;
    }
    const std::string first = body_of(get(std::string("GET ") + path + " HTTP/1.1\r\n\r\n"));
    {
      std::lock_guard lock(mutex_);
      frame_ = b;
    }
    const std::string second = body_of(get(std::string("GET ") + path + " HTTP/1.1\r\n\r\n"));
    EXPECT_TRUE(first != second) << path;
  }
  // And the PNG is b's pixels exactly.
  const std::string png = body_of(get("GET /frame.png HTTP/1.1\r\n\r\n"));
  EXPECT_EQ(std::vector<std::uint8_t>(png.begin(), png.end()),
            vagus::encode_png(b->pixels(), 24, 16, &error, HttpOptions{}.png_compression));
}

TEST_F(HttpServerTest, PublishedPixelsAreReleasedOnceSent) {
  start();
  Client c(server_->port());
  c.write("GET /stream.raw?format=rgba HTTP/1.1\r\n\r\n");
  c.read_until("\r\n\r\n");
  ASSERT_TRUE(eventually([&] { return server_->stats().viewers.size() == 1; }));
  auto frame = std::make_shared<const vagus::Image>(renderer_frame(32, 16, 1));
  std::weak_ptr<const vagus::Image> watch = frame;
  server_->publish(*share_frame(frame, 0.5));
  frame.reset();
  // The viewer's queue holds the renderer's buffer itself until it is written.
  EXPECT_EQ(c.read_exactly(kRawFrameHeaderBytes).substr(0, 4), "VGFR");
  const std::string payload = c.read_exactly(32 * 16 * 4);
  const auto expected = renderer_frame(32, 16, 1);
  EXPECT_TRUE(payload == std::string(expected.rgba.begin(), expected.rgba.end()));
  ASSERT_TRUE(eventually([&] { return server_->stats().viewers[0].framesSent == 1; }));
  EXPECT_TRUE(eventually([&] { return watch.expired(); }));
}

}  // namespace
}  // namespace vagus::http
