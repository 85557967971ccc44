// Attacks on the BML parser of a running vagusd: documents built to make the parse slow, or to
// make feedback carry malformed bytes. The parser runs on the clock thread, so the measure of
// success is that another client's block still ends on time.
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "daemon_process.h"
#include "hostile_bml.h"
#include "vagus/utf8.h"

namespace {

using vagus::testing::Clock;
using vagus::testing::Connection;
using vagus::testing::DaemonProcess;
using vagus::testing::Feedback;

constexpr const char* kNs = "xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\"";

// Generous: the block lasts 0.2 s; a parse that is quadratic in the attack took 7-31 s.
constexpr double kOnTime = 1.2;

// Seconds from sending a 0.2 s block on `c` until its end arrives.
double seconds_to_end(Connection& c, const std::string& id) {
  const auto sent = Clock::now();
  c.send("<bml " + std::string(kNs) + " id=\"" + id + "\"><wait id=\"w\" end=\"0.2\"/></bml>\n");
  c.until([&](const Feedback& f) { return f.element == "blockProgress" && f.id == id + ":end"; },
          60.0);
  return std::chrono::duration<double>(Clock::now() - sent).count();
}

TEST(ParserAttack, ManyAttributesDoNotHoldUpAnotherClient) {
  DaemonProcess daemon({});
  for (const bool spread : {false, true}) {
    Connection attacker(daemon.port()), other(daemon.port());
    const std::string id = spread ? "spread" : "one";
    const std::string document = vagus::test::many_attributes(80000, spread, id);
    ASSERT_GT(document.size(), 700000u);  // 0.87 MB on one element, 0.75 MB spread
    attacker.send(document + "\n");
    const double took = seconds_to_end(other, "b" + id);
    EXPECT_LT(took, kOnTime) << (spread ? "spread" : "one element") << ": " << took << " s";

    // The attacker is answered with the rule it broke, and its block is not performed.
    const std::string rule = spread ? "maxBehavioursPerBlock" : "kMaxAttributesPerElement";
    const auto got = attacker.until(
        [&](const Feedback& f) {
          return f.element == "warningFeedback" && f.raw.find(rule) != std::string::npos;
        },
        30.0);
    EXPECT_EQ(got.back().type, "PARSING_FAILURE") << got.back().raw;
    for (const Feedback& f : got) EXPECT_NE(f.element, "blockProgress") << f.raw;
  }
}

TEST(ParserAttack, MalformedUtf8IsRefusedAndNeverEchoed) {
  DaemonProcess daemon({});
  Connection attacker(daemon.port());
  const std::string documents[] = {
      "<bml " + std::string(kNs) + " id=\"x\xFF\"><wait id=\"w\" end=\"0.1\"/></bml>\n",
      "<bml " + std::string(kNs) + " id=\"u1\"><wait id=\"w\xC0\xAF\" end=\"0.1\"/></bml>\n",
      "<bml " + std::string(kNs) + " id=\"u2\"><gaze id=\"g\" target=\"\xED\xA0\x80\"/></bml>\n",
      "<bml " + std::string(kNs) + " id=\"u3\"><speech id=\"s\"><text>a &#27;[2J b</text>"
      "</speech></bml>\n",
  };
  for (const std::string& document : documents) {
    attacker.send(document);
    const auto got = attacker.until(
        [](const Feedback& f) { return f.element == "warningFeedback"; }, 10.0);
    for (const Feedback& f : got) {
      EXPECT_TRUE(vagus::valid_utf8(f.raw)) << vagus::sanitize_utf8(f.raw);
      EXPECT_FALSE(vagus::has_control_characters(f.raw)) << vagus::sanitize_utf8(f.raw);
      EXPECT_NE(f.element, "unparsable") << vagus::sanitize_utf8(f.raw);
    }
    EXPECT_EQ(got.back().type, "PARSING_FAILURE");
  }
  // Nothing of them was performed, and the daemon serves the same client on.
  EXPECT_LT(seconds_to_end(attacker, "after"), kOnTime);
}

}  // namespace
