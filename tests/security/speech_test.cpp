// Attack: long speech sent to vagusd. Speech is synthesised off the clock thread (the speech
// pool), so another client's block still ends on time while it runs, the audio of one speech is
// capped (kMaxUtteranceSeconds), and a client's speech waiting for synthesis is bounded
// (kMaxPendingSpeechBytesPerClient). In --virtual-time, advance waits for the synthesis.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cmath>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "daemon_process.h"
#include "vagus/realizer.h"
#include "vagus/server/prepare_pool.h"
#include "vagus/speech.h"

using vagus::testing::Clock;
using vagus::testing::Connection;
using vagus::testing::DaemonProcess;
using vagus::testing::Feedback;

namespace {

const char* kNs = "xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\"";

// A speech of `words` distinct-looking words (so that nothing is answered from a cache).
std::string speech_document(const std::string& id, int words, int seed) {
  static const char* kWords[] = {"morning", "tomorrow", "river", "castle", "window",
                                 "yellow",  "garden",   "paper", "silver", "number"};
  std::string text;
  for (int i = 0; i < words; ++i) {
    text += kWords[(i * 7 + seed) % 10];
    text += ' ';
  }
  return "<bml " + std::string(kNs) + " id=\"" + id + "\"><speech id=\"s\"><text>" + text +
         "</text></speech></bml>\n";
}

// Resident memory of a process from /proc/PID/status (`field`: "VmHWM" for the peak,
// "VmRSS" for now), in bytes; 0 when unreadable.
std::size_t memory_of(pid_t pid, const std::string& field) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.starts_with(field + ":")) return std::stoull(line.substr(field.size() + 1)) * 1024;
  return 0;
}
std::size_t peak_rss(pid_t pid) { return memory_of(pid, "VmHWM"); }

// The block's prediction, or the warning that refuses it (the cap's warning on its speech,
// "block:s", is neither).
bool is_end_or_refusal(const Feedback& f, const std::string& block) {
  return (f.element == "predictionFeedback" && f.blockId == block) ||
         (f.element == "warningFeedback" &&
          (f.id == block || (f.id.starts_with(block + ":") && f.type == "PARSING_FAILURE")));
}

}  // namespace

TEST(SpeechAttack, LongSpeechDoesNotHoldUpAnotherClient) {
  DaemonProcess daemon({});
  Connection attacker(daemon.port());
  Connection other(daemon.port());
  // 4 speeches of 4,096 words (129 KB): 34 s of synthesis on the clock thread before.
  std::string attack;
  for (int i = 0; i < 4; ++i) attack += speech_document("long" + std::to_string(i), 4096, i);
  ASSERT_GT(attack.size(), 110000u);
  attacker.send(attack);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // synthesis is running

  const auto sent = Clock::now();
  other.send("<bml " + std::string(kNs) + " id=\"b2\"><wait id=\"w\" start=\"0\" end=\"0.2\"/></bml>\n");
  other.until_id("b2:end", 5.0);
  const double took = std::chrono::duration<double>(other.last_arrival() - sent).count();
  EXPECT_LT(took, 1.5) << "b2 ended " << took << " s after it was sent";
  EXPECT_GE(took, 0.19);

  // Every long speech is performed (or refused) in the end, its audio capped.
  int capped = 0, performed = 0;
  for (int i = 0; i < 4; ++i) {
    const std::string id = "long" + std::to_string(i);
    auto got = attacker.until([&](const Feedback& f) { return is_end_or_refusal(f, id); }, 180.0);
    for (const auto& w : got)
      capped += w.raw.find("kMaxUtteranceSeconds") != std::string::npos ? 1 : 0;
    const Feedback& f = got.back();
    if (f.element != "predictionFeedback") continue;
    ++performed;
    // The prediction: start and end of the block on the daemon's clock.
    pugi::xml_document doc;
    ASSERT_TRUE(doc.load_string(f.raw.c_str()));
    const double start = doc.document_element().child("bml").attribute("globalStart").as_double();
    const double end = doc.document_element().child("bml").attribute("globalEnd").as_double();
    EXPECT_LE(end - start, vagus::speech::kMaxUtteranceSeconds + 0.01) << f.raw;
    EXPECT_GT(end - start, vagus::speech::kMaxUtteranceSeconds - 1.0) << f.raw;
  }
  // Performed speeches were cut at the cap, and said so.
  EXPECT_EQ(capped, performed);
  std::printf("b2 ended %.3f s after it was sent; %d speeches capped; vagusd peak RSS %zu MB\n",
              took, capped, peak_rss(daemon.pid()) >> 20);
  // 4 capped utterances and the cache: tens of MB, not the 2.8 GB of before.
  const std::size_t peak = peak_rss(daemon.pid());
  ASSERT_GT(peak, 0u);
  EXPECT_LT(peak, 300u << 20) << "peak RSS " << (peak >> 20) << " MB";

  // And the daemon still answers at once.
  other.send("<bml " + std::string(kNs) + " id=\"b3\"><wait id=\"w\" start=\"0\" end=\"0.1\"/></bml>\n");
  other.until_id("b3:end", 2.0);
}

TEST(SpeechAttack, PendingSpeechPerClientIsBounded) {
  DaemonProcess daemon({"--virtual-time"});
  Connection attacker(daemon.port());
  // One long speech keeps synthesis busy; documents padded to 40 KB queue up behind it.
  std::string stream = speech_document("first", 4096, 1);
  const std::string padding = "<!--" + std::string(40000, 'x') + "-->";
  const std::size_t padded = speech_document("p0", 2, 0).size() + padding.size();
  const int count = static_cast<int>(vagus::server::kMaxPendingSpeechBytesPerClient / padded) + 3;
  for (int i = 0; i < count; ++i) {
    std::string doc = speech_document("p" + std::to_string(i), 2, i);
    doc.insert(doc.find("<speech"), padding);
    stream += doc;
  }
  attacker.send(stream);
  auto got = attacker.until([&](const Feedback& f) {
    return is_end_or_refusal(f, "p" + std::to_string(count - 1));
  }, 120.0);
  int refused = 0, performed = 0;
  std::vector<int> order;  // p<i> of each answer, in the order they came
  for (const auto& f : got) {
    std::string block;
    if (f.element == "warningFeedback" &&
        f.raw.find("max-pending-speech-bytes") != std::string::npos) {
      ++refused;
      block = f.id;
    }
    if (f.element == "predictionFeedback") {
      ++performed;
      block = f.blockId;
    }
    if (block.starts_with("p")) order.push_back(std::stoi(block.substr(1)));
  }
  EXPECT_GE(refused, 1);
  EXPECT_GE(performed, 2);  // the first, and the ones that fitted
  // Refused or performed, each in the place the client sent it.
  ASSERT_EQ(order.size(), static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) EXPECT_EQ(order[static_cast<std::size_t>(i)], i);
}

TEST(SpeechAttack, VirtualTimeAdvanceWaitsForSynthesis) {
  // A speech that takes a while to synthesise, then another client advances the clock: the
  // speech is still performed at 0, where it was sent, with the realizer's own times.
  const std::string doc = speech_document("talk", 200, 3);
  DaemonProcess daemon({"--virtual-time"});
  Connection speaker(daemon.port());
  Connection driver(daemon.port());
  speaker.send(doc);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  driver.advance(1.0);
  auto got = speaker.until([](const Feedback& f) { return f.element == "predictionFeedback"; });
  pugi::xml_document xml;
  ASSERT_TRUE(xml.load_string(got.back().raw.c_str()));
  const double start = xml.document_element().child("bml").attribute("globalStart").as_double(-1);
  const double end = xml.document_element().child("bml").attribute("globalEnd").as_double();
  EXPECT_EQ(start, 0.0);

  // The same document offline: the same timing (a fresh synthesis may differ by milliseconds,
  // docs/SPEECH.md).
  vagus::Realizer offline;
  offline.perform(doc, 1, 0.0);
  double offlineEnd = -1.0;
  for (const auto& ev : offline.take_feedback())
    if (const auto* p = std::get_if<vagus::PredictionFeedback>(&ev.feedback)) offlineEnd = p->globalEnd;
  EXPECT_NEAR(end, offlineEnd, 0.05);
  EXPECT_GT(end, 30.0);  // 200 words

  // Advancing past the end gives the end feedback exactly at the predicted time.
  driver.advance(end);
  auto ended = speaker.until_id("talk:end", 10.0);
  EXPECT_NEAR(ended.back().globalTime, end, 1e-6);
}

namespace {

// The same 300 words each time (answered from the synthesiser's cache after the first): about
// 100 s of audio, under kMaxUtteranceSeconds.
std::string long_speech(const std::string& id) {
  static const std::string text = [] {
    std::string t;
    for (int i = 0; i < 300; ++i) t += i % 2 ? "river " : "garden ";
    return t;
  }();
  return "<bml " + std::string(kNs) + " id=\"" + id +
         "\" composition=\"APPEND\"><speech id=\"s\"><text>" + text + "</text></speech></bml>\n";
}

// Sends long speeches until one is refused; the seconds of those accepted and how many.
struct Scheduled {
  double seconds = 0.0, each = 0.0, firstEnd = 0.0;
  int accepted = 0;
  bool refused = false;
};
Scheduled fill_speech_share(Connection& c, const std::string& prefix) {
  Scheduled s;
  for (int i = 0; i < 20 && !s.refused; ++i) {
    const std::string id = prefix + std::to_string(i);
    c.send(long_speech(id));
    auto got = c.until(
        [&](const Feedback& f) {
          return (f.element == "predictionFeedback" && f.blockId == id) ||
                 (f.element == "warningFeedback" && f.id == id);
        },
        60.0);
    if (got.empty()) break;
    const Feedback& last = got.back();
    if (last.element == "warningFeedback") {
      EXPECT_NE(last.raw.find("max-speech-seconds-per-share"), std::string::npos) << last.raw;
      s.refused = true;
      break;
    }
    pugi::xml_document xml;
    EXPECT_TRUE(xml.load_string(last.raw.c_str()));
    const auto b = xml.document_element().child("bml");
    const double d = b.attribute("globalEnd").as_double() - b.attribute("globalStart").as_double();
    if (s.accepted == 0) s.firstEnd = b.attribute("globalEnd").as_double();
    s.each = d;
    s.seconds += d;
    ++s.accepted;
  }
  return s;
}

}  // namespace

TEST(SpeechAttack, SpeechHeldPerShareIsCapped) {
  // Scheduled speech keeps its audio in memory until its block ends: one share holds at most
  // kMaxSpeechSecondsPerShare, and what has played is free again.
  DaemonProcess daemon({"--virtual-time"});
  Connection c(daemon.port());
  const Scheduled s = fill_speech_share(c, "talk");
  ASSERT_TRUE(s.refused) << s.accepted << " speeches, " << s.seconds << " s, none refused";
  ASSERT_GT(s.accepted, 1);
  EXPECT_LE(s.seconds, vagus::server::kMaxSpeechSecondsPerShare);
  EXPECT_GT(s.seconds + s.each, vagus::server::kMaxSpeechSecondsPerShare);
  // Another client has a share of its own.
  Connection other(daemon.port());
  other.send(long_speech("theirs"));
  auto theirs = other.until([](const Feedback& f) {
    return f.element == "predictionFeedback" || f.element == "warningFeedback";
  }, 60.0);
  ASSERT_FALSE(theirs.empty());
  EXPECT_EQ(theirs.back().element, "predictionFeedback") << theirs.back().raw;
  // Once the first speech has played, its seconds are free again.
  c.advance(s.firstEnd + 0.5);
  c.send(long_speech("again"));
  auto again = c.until([](const Feedback& f) {
    return (f.element == "predictionFeedback" && f.blockId == "again") ||
           (f.element == "warningFeedback" && f.id == "again");
  }, 60.0);
  ASSERT_FALSE(again.empty());
  EXPECT_EQ(again.back().element, "predictionFeedback") << again.back().raw;
}

TEST(SpeechAttack, SpeechLeftBehindFitsOneShareForAllWhoLeft) {
  // Two loopback connections fill their own shares with speech and go: the speech they leave
  // behind moves to the one share of the connections that have gone, and the newest of it
  // ends until that share's audio fits.
  DaemonProcess daemon({"--virtual-time", "--no-http"});
  Scheduled first, second;
  {
    Connection a(daemon.port());
    first = fill_speech_share(a, "a");
    a.abort();
  }
  {
    Connection b(daemon.port());
    second = fill_speech_share(b, "b");
    b.abort();
  }
  ASSERT_GT(first.accepted, 1);
  ASSERT_EQ(first.accepted, second.accepted);
  const auto fits = static_cast<std::size_t>(
      std::floor(vagus::server::kMaxSpeechSecondsPerShare / first.each));
  Connection watcher(daemon.port());
  std::size_t active = 0;
  for (int i = 0; i < 100; ++i) {  // the daemon sees the last close a moment later
    active = static_cast<std::size_t>(vagus::testing::status_value(watcher.status(), "activeBlocks"));
    if (active <= fits) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(active, fits) << "speech left behind: " << first.accepted + second.accepted
                          << " blocks of " << first.each << " s each";
}

// Documents in a prepare pool count against their share from the moment they are accepted:
// connections that send speech with endless waits and reset while it waits for synthesis
// (behind long speeches of other clients) still leave only one share behind in all.
TEST(SpeechAttack, DocumentsInThePoolWhenTheirClientGoesHoldOneShareInAll) {
  DaemonProcess daemon({"--virtual-time", "--no-http", "--max-active-blocks", "40"});  // share 10
  Connection other(daemon.port());
  auto status_of = [&](const char* key) {
    return vagus::testing::status_value(other.status(), key);
  };
  std::vector<std::unique_ptr<Connection>> slow;
  for (int i = 0; i < 4; ++i) {
    slow.push_back(std::make_unique<Connection>(daemon.port()));
    slow.back()->send(speech_document("slow" + std::to_string(i), 1000, i));
  }
  for (int round = 0; round < 4; ++round) {
    const long long before = status_of("documents");
    Connection hog(daemon.port());
    std::string all;
    for (int i = 0; i < 10; ++i)
      all += "<bml " + std::string(kNs) + " id=\"p" + std::to_string(round) + "w" +
             std::to_string(i) + "\"><speech id=\"s\"><text>hello</text></speech>"
             "<wait id=\"w\" end=\"1000000\"/></bml>\n";
    hog.send(all);
    // Once its first document is in the pool and the rest are read, the connection resets:
    // the daemon sees it go at once, not after its documents are performed.
    for (int i = 0; i < 500 && status_of("documents") == before; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    hog.abort();
  }
  for (int i = 0; i < 500 && status_of("clients") != 5; ++i)  // every reset seen
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_GT(status_of("preparing"), 0) << "the hogs went before their documents were prepared";
  other.advance(0.0);  // waits for every synthesis
  const std::string status = other.status();
  EXPECT_EQ(vagus::testing::status_value(status, "preparing"), 0) << status;
  EXPECT_EQ(vagus::testing::status_value(status, "activeBlocks"), 10 + 4)
      << "one share kept for the connections that have gone, and the long speeches: " << status;
  std::string mine;
  for (int i = 0; i < 10; ++i)
    mine += "<bml " + std::string(kNs) + " id=\"mine" + std::to_string(i) +
            "\"><wait id=\"w\" end=\"1\"/></bml>\n";
  other.send(mine);
  int ended = 0;
  for (const auto& f : other.advance(2.0)) {
    ended += f.element == "blockProgress" && f.id.starts_with("mine") && f.id.ends_with(":end");
    EXPECT_NE(f.element, "warningFeedback") << f.raw;
  }
  EXPECT_EQ(ended, 10) << "another client's share was free";
}

// Long APPEND speeches scheduled behind another client's endless block, from connections that
// reset, end before they begin (the departed share's speech cap). Their audio must go with
// them: the speech stream (HTTP on) once kept every such PCM until its start time, and this
// attack took vagusd past 3 GB in two minutes.
TEST(SpeechAttack, SpeechEndedBeforeItBeginsIsNotKept) {
  // HTTP on: the speech stream follows all speech. Under AddressSanitizer, a small quarantine,
  // so that freed audio leaves the process as it would without it.
  const char* asan = std::getenv("ASAN_OPTIONS");
  DaemonProcess daemon(
      {"--virtual-time"}, vagus::testing::Rendering::Off,
      {{"ASAN_OPTIONS", std::string(asan ? asan : "") + (asan && *asan ? ":" : "") +
                            "quarantine_size_mb=8"}});
  Connection other(daemon.port());
  Connection endless(daemon.port());
  endless.send("<bml " + std::string(kNs) + " id=\"forever\"><wait id=\"w\" end=\"1000000\"/></bml>\n");
  endless.barrier();
  const std::string words = speech_document("x", 1000, 0);  // 120 s of audio once capped
  const std::string text = words.substr(words.find("<text>"));
  std::size_t before = 0;
  for (int round = 0; round < 20; ++round) {
    if (round == 3) before = memory_of(daemon.pid(), "VmRSS");
    Connection talk(daemon.port());
    std::string all;
    for (int s = 0; s < 4; ++s)
      all += "<bml " + std::string(kNs) + " id=\"talk" + std::to_string(round) + "_" +
             std::to_string(s) + "\" composition=\"APPEND\"><speech id=\"s\">" + text + "\n";
    talk.send(all);
    talk.barrier();       // scheduled, behind the endless wait
    other.advance(0.01);  // the speech stream has seen them
    talk.abort();
    for (int i = 0; i < 500 && vagus::testing::status_value(other.status(), "clients") != 2; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    other.advance(0.01);  // and sees them end
  }
  const std::size_t after = memory_of(daemon.pid(), "VmRSS");
  ASSERT_GT(before, 0u);
  // Each round's four speeches are about 21 MB of PCM: 17 rounds kept would be 360 MB.
  EXPECT_LT(after, before + (100u << 20))
      << "RSS " << (before >> 20) << " MiB after 3 rounds, " << (after >> 20) << " MiB after 20";
}
