// BmlFramer: document boundaries on a byte stream, under every split.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "vagus/server/framer.h"

using vagus::server::BmlFramer;
using vagus::server::BmlMessage;

namespace {

using Kind = BmlMessage::Kind;

std::vector<BmlMessage> feed_all(std::string_view stream, std::size_t chunk,
                            std::size_t maxBytes = vagus::server::kDefaultMaxDocumentBytes) {
  BmlFramer framer({.maxDocumentBytes = maxBytes});
  std::vector<BmlMessage> out;
  for (std::size_t i = 0; i < stream.size(); i += chunk) framer.feed(stream.substr(i, chunk), out);
  framer.finish(out);
  return out;
}

std::vector<BmlMessage> feed_split(std::string_view stream, std::size_t at) {
  BmlFramer framer;
  std::vector<BmlMessage> out;
  framer.feed(stream.substr(0, at), out);
  framer.feed(stream.substr(at), out);
  framer.finish(out);
  return out;
}

void expect_same(const std::vector<BmlMessage>& a, const std::vector<BmlMessage>& b,
                 const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].kind, b[i].kind) << what << " frame " << i;
    EXPECT_EQ(a[i].text, b[i].text) << what << " frame " << i;
    EXPECT_EQ(a[i].bytes, b[i].bytes) << what << " frame " << i;
    EXPECT_EQ(a[i].blockId, b[i].blockId) << what << " frame " << i;
  }
}

// Documents chosen to hit every lexical case the framer must get right.
const std::vector<std::string> kDocuments = {
    R"(<bml id="a"/>)",
    R"(<?xml version="1.0" encoding="UTF-8"?>
<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b" characterId="vagus">
  <gaze id="g1" target="camera" start="0" end="2"/>
</bml>)",
    R"(<bml id='c'><speech id="s1"><text>Hello <sync id="w1"/> world &lt;/bml&gt;</text></speech></bml>)",
    R"(<bml id="d" note="a > b and </bml> inside quotes"><!-- a comment with </bml> and <bml id="x"> -->
<head id="h" lexeme="NOD" note='single "quoted" > also'/></bml>)",
    R"(<bml id="e"><![CDATA[ </bml> <bml id="y"/> ]]><wait id="w" end="1"/></bml>)",
    R"(<!DOCTYPE bml [ <!ENTITY greet "<hello>"> ]><bml id="f">&greet;</bml>)",
    R"(<bml id="g"><bml id="nested"/><face id="f1"></face></bml>)",
    R"(<bml id="h"><?vagus advance 1?><?other pi > with gt?></bml>)",
    R"(<bml
  id="i"
  >
</bml
>)",
};

std::string joined_stream() {
  std::string s;
  for (std::size_t i = 0; i < kDocuments.size(); ++i) {
    s += kDocuments[i];
    s += i % 2 ? "\n" : "  \r\n\t";
  }
  return s;
}

}  // namespace

TEST(BmlFramer, FindsEveryDocumentBoundary) {
  auto frames = feed_all(joined_stream(), std::string::npos);
  ASSERT_EQ(frames.size(), kDocuments.size());
  const char* ids[] = {"a", "b", "c", "d", "e", "f", "g", "h", "i"};
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].kind, Kind::Document);
    EXPECT_EQ(frames[i].text, kDocuments[i]);
    EXPECT_EQ(frames[i].blockId, ids[i]);
  }
}

TEST(BmlFramer, SameFramesWhateverTheSplit) {
  const std::string stream = joined_stream();
  const auto whole = feed_all(stream, std::string::npos);
  for (std::size_t at = 0; at <= stream.size(); ++at)
    expect_same(whole, feed_split(stream, at), "split at " + std::to_string(at));
  for (std::size_t chunk : {1, 2, 3, 5, 7, 13, 64})
    expect_same(whole, feed_all(stream, chunk), "chunk " + std::to_string(chunk));
}

TEST(BmlFramer, RandomChunksMatchWholeFeed) {
  const std::string stream = joined_stream();
  const auto whole = feed_all(stream, std::string::npos);
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    BmlFramer framer;
    std::vector<BmlMessage> out;
    for (std::size_t i = 0; i < stream.size();) {
      std::size_t n = 1 + rng() % 40;
      framer.feed(std::string_view(stream).substr(i, n), out);
      i += n;
    }
    framer.finish(out);
    expect_same(whole, out, "trial " + std::to_string(trial));
  }
}

TEST(BmlFramer, TopLevelVagusInstructionIsAControlFrame) {
  auto frames = feed_all("<?vagus advance 0.5?>\n<bml id=\"a\"/><?vagus   time  ?><?vagus?>", 1);
  ASSERT_EQ(frames.size(), 4u);
  EXPECT_EQ(frames[0].kind, Kind::Instruction);
  EXPECT_EQ(frames[0].text, "advance 0.5");
  EXPECT_EQ(frames[1].kind, Kind::Document);
  EXPECT_EQ(frames[2].kind, Kind::Instruction);
  EXPECT_EQ(frames[2].text, "time");
  EXPECT_EQ(frames[3].kind, Kind::Instruction);
  EXPECT_EQ(frames[3].text, "");
}

TEST(BmlFramer, InstructionBetweenPrologAndRootLeavesThePrologIntact) {
  auto frames = feed_all("<?xml version=\"1.0\"?><?vagus time?><bml id=\"p\"/>", 1);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].kind, Kind::Instruction);
  EXPECT_EQ(frames[1].kind, Kind::Document);
  EXPECT_EQ(frames[1].text, "<?xml version=\"1.0\"?><bml id=\"p\"/>");
  EXPECT_EQ(frames[1].blockId, "p");
}

TEST(BmlFramer, OtherTargetsAreNotInstructions) {
  auto frames = feed_all("<?vagusx advance 1?><bml id=\"a\"/>", 3);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].kind, Kind::Document);
  EXPECT_EQ(frames[0].text, "<?vagusx advance 1?><bml id=\"a\"/>");
}

TEST(BmlFramer, StrayTextBetweenDocumentsIsReportedOncePerRun) {
  const std::string stream = "hello world\n<bml id=\"a\"/> junk </stray> <bml id=\"b\"/>trailing";
  for (std::size_t chunk : {std::string::npos, std::size_t{1}, std::size_t{4}}) {
    auto frames = feed_all(stream, chunk);
    ASSERT_EQ(frames.size(), 6u) << chunk;
    EXPECT_EQ(frames[0].kind, Kind::StrayText);
    EXPECT_EQ(frames[0].text, "hello world");
    EXPECT_EQ(frames[1].kind, Kind::Document);
    EXPECT_EQ(frames[1].blockId, "a");
    EXPECT_EQ(frames[2].kind, Kind::StrayText);
    EXPECT_EQ(frames[2].text, "junk");
    EXPECT_EQ(frames[3].kind, Kind::StrayText);
    EXPECT_EQ(frames[3].text, "</stray>");
    EXPECT_EQ(frames[4].kind, Kind::Document);
    EXPECT_EQ(frames[4].blockId, "b");
    EXPECT_EQ(frames[5].kind, Kind::StrayText);
    EXPECT_EQ(frames[5].text, "trailing");
  }
}

TEST(BmlFramer, MalformedDocumentStillFramedAtItsRootEnd) {
  // Mismatched tags: the framer counts depth only; the realizer judges well-formedness.
  auto frames = feed_all("<bml id=\"m\"><gaze></head></bml><bml id=\"n\"/>", 2);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].text, "<bml id=\"m\"><gaze></head></bml>");
  EXPECT_EQ(frames[1].blockId, "n");
}

TEST(BmlFramer, GarbageNeverWedgesIt) {
  // Random bytes, then a good document: the framer must stay bounded and find it.
  std::mt19937 rng(42);
  const char kAlphabet[] = "<>/?!-[]\"'= abcbml\n\0\xff";
  const std::string alphabet(kAlphabet, sizeof kAlphabet - 1);
  for (int trial = 0; trial < 300; ++trial) {
    BmlFramer framer({.maxDocumentBytes = 512});
    std::vector<BmlMessage> out;
    std::string junk;
    for (int i = 0; i < 2000; ++i) junk += alphabet[rng() % alphabet.size()];
    framer.feed(junk, out);
    EXPECT_LE(framer.buffered_bytes(), 512u);
    // Close whatever may be open (quotes, comments, CDATA, tags), then send two documents:
    // the second must come out, whatever state the junk left behind, thanks to the size limit.
    framer.feed("\"'-->]]>?>>", out);
    std::string filler(600, ' ');
    framer.feed(filler, out);
    out.clear();
    framer.feed("<bml id=\"ok1\"/>\n<bml id=\"ok2\"></bml>", out);
    framer.feed(std::string(600, ' '), out);
    framer.feed("<bml id=\"ok3\"/>", out);
    bool found = false;
    for (auto& f : out) found |= f.kind == Kind::Document && f.blockId == "ok3";
    EXPECT_TRUE(found) << "trial " << trial;
  }
}

TEST(BmlFramer, OversizeCompleteDocumentIsRefusedAndFramingGoesOn) {
  std::string big = "<bml id=\"big\">" + std::string(300, 'x') + "</bml>";
  auto frames = feed_all(big + "<bml id=\"next\"/>", std::string::npos, 200);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].kind, Kind::Oversize);
  EXPECT_EQ(frames[0].blockId, "big");
  EXPECT_TRUE(frames[0].text.empty());
  EXPECT_EQ(frames[1].kind, Kind::Document);
  EXPECT_EQ(frames[1].blockId, "next");
}

TEST(BmlFramer, OversizeDocumentResynchronisesAtTheNextBml) {
  std::string big = "<bml id=\"big\"><speech id=\"s\"><text>" + std::string(5000, 'w') +
                    "</text></speech></bml>\n";
  std::string stream = big + "<bmlx/> <bml id=\"after\"><wait id=\"w\"/></bml>";
  for (std::size_t chunk : {std::size_t{1}, std::size_t{7}, std::size_t{100}, std::string::npos}) {
    BmlFramer framer({.maxDocumentBytes = 1000});
    std::vector<BmlMessage> out;
    std::size_t peak = 0;
    for (std::size_t i = 0; i < stream.size(); i += chunk) {
      framer.feed(std::string_view(stream).substr(i, chunk), out);
      peak = std::max(peak, framer.buffered_bytes());
    }
    EXPECT_EQ(framer.finish(out), 0u);
    EXPECT_LE(peak, 1000u + (chunk == std::string::npos ? stream.size() : chunk));
    ASSERT_EQ(out.size(), 2u) << chunk;
    EXPECT_EQ(out[0].kind, Kind::Oversize);
    EXPECT_EQ(out[0].blockId, "big");
    EXPECT_GT(out[0].bytes, 1000u);
    EXPECT_EQ(out[1].kind, Kind::Document);
    EXPECT_EQ(out[1].text, "<bml id=\"after\"><wait id=\"w\"/></bml>");
  }
}

TEST(BmlFramer, EndlessDocumentStaysBounded) {
  BmlFramer framer({.maxDocumentBytes = 4096});
  std::vector<BmlMessage> out;
  framer.feed("<bml id=\"endless\"><speech id=\"s\"><text>", out);
  const std::string words(1000, 'a');
  for (int i = 0; i < 10000; ++i) {  // 10 MB, never closed
    framer.feed(words, out);
    ASSERT_LE(framer.buffered_bytes(), 4096u + words.size());
  }
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].kind, Kind::Oversize);
  EXPECT_EQ(out[0].blockId, "endless");
  EXPECT_TRUE(framer.resynchronising());
  framer.feed("</text></speech></bml><bml id=\"back\"/>", out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[1].blockId, "back");
  EXPECT_FALSE(framer.resynchronising());
}

TEST(BmlFramer, UnclosedQuoteIsCaughtByTheLimit) {
  BmlFramer framer({.maxDocumentBytes = 256});
  std::vector<BmlMessage> out;
  framer.feed("<bml id=\"q\" note=\"never closed>", out);
  framer.feed(std::string(300, 'z'), out);
  framer.feed(" <bml id=\"r\"/>", out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].kind, Kind::Oversize);
  EXPECT_EQ(out[1].blockId, "r");
}

TEST(BmlFramer, HugeDocumentWithinLimitIsFramedWhole) {
  std::string text;
  for (int i = 0; i < 20000; ++i)
    text += "word" + std::to_string(i) + " <sync id=\"s" + std::to_string(i) + "\"/> ";
  std::string doc = "<bml id=\"huge\"><speech id=\"sp\"><text>" + text + "</text></speech></bml>";
  ASSERT_GT(doc.size(), 500000u);
  auto frames = feed_all(doc + doc, 4093, 1 << 20);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].text, doc);
  EXPECT_EQ(frames[1].text, doc);
}

TEST(BmlFramer, FinishReportsAnUnfinishedDocument) {
  BmlFramer framer;
  std::vector<BmlMessage> out;
  framer.feed("<bml id=\"cut\"><gaze id=\"g\" tar", out);
  EXPECT_TRUE(framer.in_document());
  EXPECT_EQ(framer.finish(out), std::string("<bml id=\"cut\"><gaze id=\"g\" tar").size());
  EXPECT_TRUE(out.empty());
  EXPECT_FALSE(framer.in_document());
  // Trailing whitespace is a clean end.
  framer.feed("<bml id=\"x\"/>\n\n", out);
  EXPECT_EQ(framer.finish(out), 0u);
  EXPECT_EQ(out.size(), 1u);
}

TEST(BmlFramer, RootIdReadFromAnyQuotingAndSpacing) {
  auto frames = feed_all("<bml characterId=\"c\" xml:id=\"no\" id = 'yes'/><bml idx=\"no\"/>", 1);
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].blockId, "yes");
  EXPECT_EQ(frames[1].blockId, "");
}
