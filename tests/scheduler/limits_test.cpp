// The scheduler's work per block at the limits of the parser and the Realizer: it runs on the
// daemon's clock thread, so a block built to make constraint solving slow must not freeze the
// agent. Times are compared between sizes, not against a wall clock, so that the tests hold
// under a sanitizer.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <string>

#include "helpers.h"

namespace vagus {
namespace {

// n waits, each starting at the end of the next one (resolved last to first), and one
// <synchronize> of `points` members spread over them, which every placement consults.
std::string constrained_block(int n, int points) {
  std::string body;
  for (int i = 0; i < n; ++i) {
    body += "<wait id=\"w" + std::to_string(i) + "\"" +
            (i + 1 < n ? " start=\"w" + std::to_string(i + 1) + ":end\"" : std::string()) +
            " end=\"" + (i + 1 < n ? "w" + std::to_string(i + 1) + ":end+0.5" : "0.5") + "\"/>";
  }
  body += "<constraint id=\"c\"><synchronize>";
  for (int p = 0; p < points; ++p) body += "<sync ref=\"w" + std::to_string(p % n) + ":start\"/>";
  body += "</synchronize></constraint>";
  return test::block_xml(body);
}

double schedule_seconds(const bml::Block& block) {
  double best = 1e9;
  for (int i = 0; i < 3; ++i) {
    const auto start = std::chrono::steady_clock::now();
    ScheduleContext ctx;
    const ScheduleResult r = schedule_block(block, ctx);
    static_cast<void>(r);
    const std::chrono::duration<double> took = std::chrono::steady_clock::now() - start;
    best = std::min(best, took.count());
  }
  return best;
}

TEST(ScheduleLimits, ConstraintWorkGrowsWithTheBlockNotItsSquare) {
  const bml::ParseResult small = bml::parse_block(constrained_block(64, 1024));
  const bml::ParseResult large = bml::parse_block(constrained_block(256, 4096));
  ASSERT_TRUE(small.block && large.block);
  const double t_small = schedule_seconds(*small.block);
  const double t_large = schedule_seconds(*large.block);
  // Four times the behaviours and points. Sweeps over behaviours in dependency order are
  // quadratic in the behaviours (16x); consulting every constraint point at every placement
  // made it 64x and more.
  EXPECT_LT(t_large, 32 * t_small + 0.002) << t_small << " s, then " << t_large << " s";
}

}  // namespace
}  // namespace vagus
