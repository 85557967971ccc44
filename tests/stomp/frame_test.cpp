// The STOMP 1.2 frame parser and encoder (vagus/stomp/frame.h): the grammar, escapes,
// heart-beats, any split of the stream, and every limit.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "vagus/stomp/frame.h"

using namespace std::string_literals;

namespace {

using vagus::stomp::Frame;
using vagus::stomp::FrameLimits;
using vagus::stomp::FrameParser;

std::vector<Frame> parse_all(std::string_view wire, FrameParser& p, bool expectOk = true) {
  std::vector<Frame> out;
  EXPECT_EQ(p.feed(wire, out), expectOk) << p.error();
  return out;
}

TEST(StompFrame, ParsesAMessageWithHeadersAndBody) {
  FrameParser p;
  auto frames = parse_all(
      "MESSAGE\nsubscription:0\nmessage-id:ID\\c1\ndestination:/topic/a\n\n<bml/>\0"
      "\n\n"
      "RECEIPT\nreceipt-id:7\n\n\0"s,
      p);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].command, "MESSAGE");
  EXPECT_EQ(frames[0].header("message-id").value(), "ID:1");  // \c unescaped
  EXPECT_EQ(frames[0].header("destination").value(), "/topic/a");
  EXPECT_EQ(frames[0].body, "<bml/>");
  EXPECT_EQ(frames[1].command, "RECEIPT");
  EXPECT_EQ(p.heartbeats(), 2u);
}

TEST(StompFrame, ParsesTheSameFramesWhateverTheSplit) {
  const std::string wire = "MESSAGE\r\na:b\\nc\r\ncontent-length:5\r\n\r\nx\0y\0z"s +
                           '\0' + "\r\n" + "ERROR\nmessage:no\n\nbad\0"s;
  FrameParser whole;
  auto expected = parse_all(wire, whole);
  ASSERT_EQ(expected.size(), 2u);
  EXPECT_EQ(expected[0].body, "x\0y\0z"s);
  EXPECT_EQ(expected[0].header("a").value(), "b\nc");
  for (std::size_t cut = 1; cut < wire.size(); ++cut) {
    FrameParser p;
    std::vector<Frame> out;
    ASSERT_TRUE(p.feed(std::string_view(wire).substr(0, cut), out));
    ASSERT_TRUE(p.feed(std::string_view(wire).substr(cut), out));
    ASSERT_EQ(out.size(), 2u) << cut;
    EXPECT_EQ(out[0].body, expected[0].body);
    EXPECT_EQ(out[1].body, "bad");
  }
  FrameParser bytewise;
  std::vector<Frame> out;
  for (char c : wire) ASSERT_TRUE(bytewise.feed(std::string_view(&c, 1), out));
  EXPECT_EQ(out.size(), 2u);
}

TEST(StompFrame, RepeatedHeadersKeepTheirFirstValue) {
  FrameParser p;
  auto f = parse_all("MESSAGE\nk:first\nk:second\n\n\0"s, p);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].header("k").value(), "first");
}

TEST(StompFrame, ConnectedHeadersAreNotUnescaped) {
  FrameParser p;
  auto f = parse_all("CONNECTED\nserver:a\\b\nheart-beat:0,0\n\n\0"s, p);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].header("server").value(), "a\\b");
}

TEST(StompFrame, RefusesUndefinedEscapesAndMalformedLines) {
  for (std::string bad : {"MESSAGE\nk:a\\tb\n\n"s, "MESSAGE\nk:a\\\n\n"s,
                          "MESSAGE\nno colon\n\n"s, "MESSAGE\n:v\n\n"s,
                          "message\n\n"s, "MESS AGE\n\n"s,
                          "MESSAGE\ncontent-length:x\n\n"s,
                          "MESSAGE\ncontent-length:3\n\nabcX"s}) {
    FrameParser p;
    std::vector<Frame> out;
    EXPECT_FALSE(p.feed(bad, out)) << bad;
    EXPECT_TRUE(p.failed());
    EXPECT_TRUE(out.empty());
    // A failed parser takes nothing more until reset.
    EXPECT_FALSE(p.feed("RECEIPT\n\n\0"s, out));
    p.reset();
    EXPECT_TRUE(p.feed("RECEIPT\n\n\0"s, out));
    EXPECT_EQ(out.size(), 1u);
  }
}

TEST(StompFrame, EveryLimitEndsTheStreamBeforeTheBytesAreKept) {
  FrameLimits small;
  small.maxBodyBytes = 16;
  small.maxHeaderLineBytes = 32;
  small.maxHeaders = 3;
  small.maxHeaderBytes = 40;
  struct Case {
    std::string wire, error;
  };
  for (const Case& c : std::vector<Case>{
           {"MESSAGE\n\n" + std::string(17, 'b'), "body over 16"},
           {"MESSAGE\ncontent-length:17\n\n", "content-length"},
           {"MESSAGE\ncontent-length:99999999999999\n\n", "content-length"},
           {"MESSAGE\n" + std::string(40, 'h'), "line over 32"},
           {"MESSAGE\na:1\nb:2\nc:3\nd:4\n", "more than 3 headers"},
           {"MESSAGE\na:" + std::string(20, 'x') + "\nb:" + std::string(20, 'y') + "\n",
            "headers over 40"},
       }) {
    FrameParser p(small);
    std::vector<Frame> out;
    EXPECT_FALSE(p.feed(c.wire, out)) << c.wire;
    EXPECT_NE(p.error().find(c.error), std::string::npos) << p.error();
    EXPECT_LE(p.buffered_bytes(), 64u);
  }
  // At the limits, frames pass.
  FrameParser p(small);
  std::vector<Frame> out;
  EXPECT_TRUE(p.feed("MESSAGE\na:1\nb:2\nc:3\n\n" + std::string(16, 'b') + '\0', out))
      << p.error();
  EXPECT_EQ(out.size(), 1u);
}

TEST(StompFrame, AnEndlessBodyIsCutAtTheLimit) {
  FrameParser p;  // default limits
  std::vector<Frame> out;
  ASSERT_TRUE(p.feed("MESSAGE\n\n", out));
  std::string chunk(64 * 1024, 'x');
  bool ok = true;
  std::size_t fed = 0;
  while (ok && fed < 4 * vagus::stomp::kMaxBodyBytes) {
    ok = p.feed(chunk, out);
    fed += chunk.size();
  }
  EXPECT_FALSE(ok);
  EXPECT_LE(fed, vagus::stomp::kMaxBodyBytes + chunk.size());
}

TEST(StompFrame, EncodesEscapedHeadersAndRoundTrips) {
  Frame f{"SEND", {}, "<bml id=\"a:b\"/>"};
  f.add("destination", "/topic/x:y");
  f.add("note", "two\nlines\\");
  std::string wire = vagus::stomp::encode(f);
  EXPECT_EQ(wire, std::string("SEND\ndestination:/topic/x\\cy\nnote:two\\nlines\\\\\n\n"
                              "<bml id=\"a:b\"/>") +
                      '\0');
  EXPECT_EQ(wire.find("content-length"), std::string::npos);  // a JMS TextMessage
  FrameParser p;
  auto back = parse_all(wire, p);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].headers, f.headers);
  EXPECT_EQ(back[0].body, f.body);
  // A body with a NUL gets a content-length, and survives.
  Frame bin{"SEND", {{"destination", "/queue/q"}}, "a\0b"s};
  std::string binWire = vagus::stomp::encode(bin);
  EXPECT_NE(binWire.find("content-length:3\n"), std::string::npos);
  FrameParser q;
  auto binBack = parse_all(binWire, q);
  ASSERT_EQ(binBack.size(), 1u);
  EXPECT_EQ(binBack[0].body, bin.body);
  // CONNECT is written as it is.
  Frame c{"CONNECT", {{"login", "a\\b"}}, ""};
  EXPECT_EQ(vagus::stomp::encode(c), "CONNECT\nlogin:a\\b\n\n"s + '\0');
}

TEST(StompFrame, KnowsWhichCommandsEachSideSends) {
  EXPECT_TRUE(vagus::stomp::is_server_command("MESSAGE"));
  EXPECT_FALSE(vagus::stomp::is_server_command("SEND"));
  EXPECT_TRUE(vagus::stomp::is_client_command("SUBSCRIBE"));
  EXPECT_FALSE(vagus::stomp::is_client_command("CONNECTED"));
}

}  // namespace
