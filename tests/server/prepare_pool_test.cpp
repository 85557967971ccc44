// The prepare pools (speech and large documents off the clock thread) and how the daemon
// keeps each client's order around them.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "daemon_process.h"
#include "vagus/server/prepare_pool.h"

using vagus::testing::Connection;
using vagus::testing::DaemonProcess;
using vagus::testing::Feedback;

namespace {

const char* kNs = "xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\"";

// A gate the fake preparation waits at, so that a test controls when the worker is busy.
struct Gate {
  std::mutex m;
  std::condition_variable cv;
  bool open = false;
  int entered = 0;
  void wait() {
    std::unique_lock l(m);
    ++entered;
    cv.notify_all();
    cv.wait(l, [this] { return open; });
  }
  void wait_entered(int n) {
    std::unique_lock l(m);
    cv.wait(l, [&] { return entered >= n; });
  }
  void release() {
    std::lock_guard l(m);
    open = true;
    cv.notify_all();
  }
};

struct Results {
  std::mutex m;
  std::condition_variable cv;
  std::vector<vagus::server::PreparePool::Result> got;
  void add(vagus::server::PreparePool::Result r) {
    std::lock_guard l(m);
    got.push_back(std::move(r));
    cv.notify_all();
  }
  bool wait_for(std::size_t n) {
    std::unique_lock l(m);
    return cv.wait_for(l, std::chrono::seconds(10), [&] { return got.size() >= n; });
  }
};

// An attribute of a predictionFeedback's <bml> (globalStart, globalEnd).
double predicted(const std::string& xml, const char* name) {
  pugi::xml_document doc;
  if (!doc.load_string(xml.c_str())) return -1.0;
  return doc.document_element().child("bml").attribute(name).as_double(-1.0);
}

std::string speech(const std::string& id, const std::string& text,
                   const std::string& composition = "MERGE") {
  return "<bml " + std::string(kNs) + " id=\"" + id + "\" composition=\"" + composition +
         "\"><speech id=\"s\"><text>" + text + "</text></speech></bml>\n";
}

// Sends `first` (id `firstId`), an APPEND wait behind it, then stray text and an instruction;
// expects them answered in that order. Returns the first block's predicted end and the wait's
// predicted start.
std::pair<double, double> expect_order_behind(Connection& c, const std::string& first,
                                              const std::string& firstId) {
  c.send(first);
  c.send("<bml " + std::string(kNs) +
         " id=\"after\" composition=\"APPEND\"><wait id=\"w\" start=\"0\" end=\"0.5\"/></bml>\n");
  c.send("stray\n<?vagus time?>\n");
  auto got = c.until([](const Feedback& f) { return f.element == "?"; });
  std::vector<std::string> order;
  double firstEnd = -1.0, afterStart = -1.0;
  for (const auto& f : got) {
    if (f.element == "predictionFeedback") {
      order.push_back(f.blockId);
      if (f.blockId == firstId) firstEnd = predicted(f.raw, "globalEnd");
      if (f.blockId == "after") afterStart = predicted(f.raw, "globalStart");
    } else if (f.element == "warningFeedback") {
      order.push_back("warning");
    }
  }
  EXPECT_EQ(order, (std::vector<std::string>{firstId, "after", "warning"}));
  return {firstEnd, afterStart};
}

}  // namespace

TEST(PreparePool, QueueIsBoundedAndEveryJobAnswers) {
  Gate gate;
  Results results;
  std::atomic<int> prepared{0};
  {
    vagus::server::PreparePool pool(
        {.workers = 1, .maxQueued = 2},
        [&](std::string_view) {
          gate.wait();
          ++prepared;
          return vagus::PreparedDocument{};
        },
        [&](vagus::server::PreparePool::Result r) { results.add(std::move(r)); });
    ASSERT_TRUE(pool.submit(1, "a"));
    gate.wait_entered(1);  // the worker holds the first; two more fit the queue
    EXPECT_TRUE(pool.submit(2, "b"));
    EXPECT_TRUE(pool.submit(3, "c"));
    EXPECT_EQ(pool.queued(), 2u);
    EXPECT_FALSE(pool.submit(4, "d"));
    gate.release();
    ASSERT_TRUE(results.wait_for(3));
    EXPECT_EQ(pool.queued(), 0u);
  }
  EXPECT_EQ(prepared, 3);
  ASSERT_EQ(results.got.size(), 3u);
  // One worker takes them in order.
  EXPECT_EQ(results.got[0].client, 1u);
  EXPECT_EQ(results.got[1].client, 2u);
  EXPECT_EQ(results.got[2].client, 3u);
  for (const auto& r : results.got) EXPECT_TRUE(r.error.empty());
}

TEST(PreparePool, WhatEscapesPreparationIsAnErrorNotADeadWorker) {
  Results results;
  vagus::server::PreparePool pool(
      {},
      [&](std::string_view xml) -> vagus::PreparedDocument {
        if (xml == "bad") throw std::runtime_error("out of memory");
        return {};
      },
      [&](vagus::server::PreparePool::Result r) { results.add(std::move(r)); });
  ASSERT_TRUE(pool.submit(1, "bad"));
  ASSERT_TRUE(pool.submit(2, "good"));
  ASSERT_TRUE(results.wait_for(2));
  EXPECT_EQ(results.got[0].error, "out of memory");
  EXPECT_TRUE(results.got[1].error.empty());
}

TEST(PreparePool, StoppingDropsQueuedJobsAndWaitsForTheRunningOne) {
  Gate gate;
  Results results;
  auto pool = std::make_unique<vagus::server::PreparePool>(
      vagus::server::PreparePoolOptions{.workers = 1, .maxQueued = 8},
      [&](std::string_view) {
        gate.wait();
        return vagus::PreparedDocument{};
      },
      [&](vagus::server::PreparePool::Result r) { results.add(std::move(r)); });
  ASSERT_TRUE(pool->submit(1, "running"));
  gate.wait_entered(1);
  ASSERT_TRUE(pool->submit(2, "queued"));
  std::thread opener([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    gate.release();
  });
  pool.reset();
  opener.join();
  ASSERT_EQ(results.got.size(), 1u);
  EXPECT_EQ(results.got[0].client, 1u);
}

TEST(DaemonSpeech, AClientsDocumentsKeepTheirOrderBehindSynthesis) {
  DaemonProcess daemon({"--virtual-time"});
  Connection c(daemon.port());
  // The speech goes to the pool; the wait behind it must still APPEND to it, and the
  // instruction and stray text behind them answer after both.
  auto [talkEnd, afterStart] = expect_order_behind(
      c, speech("talk", "one speech to be synthesised first, before anything else happens"),
      "talk");
  EXPECT_GT(talkEnd, 1.0);
  EXPECT_DOUBLE_EQ(afterStart, talkEnd);
  // The speech was performed at 0, where it was sent (the clock waits in virtual time).
  auto ended = c.advance(talkEnd + 1.0);
  bool talkEnded = false;
  for (const auto& f : ended)
    if (f.id == "talk:end") {
      talkEnded = true;
      EXPECT_NEAR(f.globalTime, talkEnd, 1e-6);
    }
  EXPECT_TRUE(talkEnded);
}

TEST(DaemonSpeech, ReplaceBehindASpeechReplacesIt) {
  DaemonProcess daemon({"--virtual-time"});
  Connection c(daemon.port());
  c.send(speech("first", "a sentence that the next block replaces"));
  c.send(speech("second", "and this one replaces it", "REPLACE"));
  c.send("<?vagus time?>\n");
  auto got = c.until([](const Feedback& f) { return f.element == "?"; });
  std::vector<std::string> ids;
  for (const auto& f : got)
    if (f.element == "predictionFeedback" || f.element == "blockProgress")
      ids.push_back(f.element == "predictionFeedback" ? "predict " + f.blockId : f.id);
  // first is predicted and started, then ended by second's REPLACE, at time 0.
  EXPECT_EQ(ids, (std::vector<std::string>{"predict first", "first:start", "first:end",
                                           "predict second", "second:start"}));
}

TEST(DaemonSpeech, HttpPostWithSpeechAnswersAfterItsBlockEnds) {
  DaemonProcess daemon({"--virtual-time"});
  Connection driver(daemon.port());
  std::thread advancer([&] {
    // The POST answer comes when its block has ended: move the clock until then.
    for (int i = 0; i < 40; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      driver.advance(1.0);
    }
  });
  auto a = vagus::testing::http_request(daemon.http_port(), "POST", "/bml",
                                        speech("posted", "hello over HTTP"), 30.0);
  advancer.join();
  EXPECT_EQ(a.status, 200);
  EXPECT_NE(a.body.find("posted:end"), std::string::npos) << a.body;
  EXPECT_NE(a.body.find("predictionFeedback"), std::string::npos) << a.body;
}

namespace {

// A document of about `bytes` without speech: a wait, padded with a comment to reach the
// large-document pool (kMinLargeDocumentBytes).
std::string large_wait(const std::string& id, std::size_t bytes,
                       const std::string& composition = "MERGE") {
  std::string d = "<bml " + std::string(kNs) + " id=\"" + id + "\" composition=\"" +
                  composition + "\"><!--";
  d += std::string(bytes, 'x');
  return d + "--><wait id=\"w\" start=\"0\" end=\"0.25\"/></bml>\n";
}

}  // namespace

TEST(DaemonLargeDocument, KeepsItsClientsOrder) {
  DaemonProcess daemon({"--virtual-time"});
  Connection c(daemon.port());
  // The large document is parsed on the pool; the APPEND behind it must follow it, and the
  // instruction and stray text behind both answer after them.
  auto [bigEnd, afterStart] =
      expect_order_behind(c, large_wait("big", 2 * vagus::server::kMinLargeDocumentBytes), "big");
  EXPECT_DOUBLE_EQ(bigEnd, 0.25);
  EXPECT_DOUBLE_EQ(afterStart, 0.25);
}

TEST(DaemonLargeDocument, PipelinedLargeDocumentsAreAllPerformedNoneDropped) {
  // More than kMaxHeldInputBytesPerClient of large documents sent behind a long synthesis:
  // what waits behind it still counts against the client's input cap, so the socket is not
  // read until they are performed, and nothing is dropped.
  DaemonProcess daemon({"--virtual-time"});
  Connection c(daemon.port());
  constexpr int kDocuments = 40;
  constexpr std::size_t kBytes = 300u << 10;
  static_assert(kDocuments * kBytes > vagus::server::kMaxHeldInputBytesPerClient);
  std::string words;
  for (int w = 0; w < 400; ++w) words += "word ";
  std::thread sender([&] {
    c.send(speech("talk", words));
    for (int i = 0; i < kDocuments; ++i)
      c.send(large_wait("big" + std::to_string(i), kBytes, "APPEND"));
    c.send("<?vagus time?>\n");
  });
  auto got = c.until([](const Feedback& f) { return f.element == "?"; }, 60.0);
  sender.join();
  int predicted = 0;
  for (const auto& f : got) {
    if (f.element == "predictionFeedback") ++predicted;
    EXPECT_NE(f.element, "warningFeedback") << f.raw;
  }
  EXPECT_EQ(predicted, kDocuments + 1);
}
