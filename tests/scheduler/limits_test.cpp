// The scheduler's work per block at the limits of the parser and the Realizer: it runs on the
// daemon's clock thread, so a block built to make constraint solving slow must not freeze the
// agent. Times are compared between sizes, not against a wall clock, so that the tests hold
// under a sanitizer.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <string>

#include "cpu_time.h"
#include "helpers.h"

namespace vagus {
namespace {

// n waits and one <synchronize> of `points` members over their ends, which every placement
// consults: the shape of a block at the limits (maxBehavioursPerBlock, kMaxConstraintPoints).
std::string synchronized_block(int n, int points) {
  std::string body;
  for (int i = 0; i < n; ++i) {
    body += "<wait id=\"w" + std::to_string(i) + "\" start=\"0\" end=\"0.5\"/>";
  }
  body += "<constraint id=\"c\"><synchronize>";
  for (int p = 0; p < points; ++p) body += "<sync ref=\"w" + std::to_string(p % n) + ":end\"/>";
  body += "</synchronize></constraint>";
  return test::block_xml(body);
}

double schedule_seconds(const bml::Block& block) {
  // The shortest of several runs, in this thread's CPU time: the least disturbed by other
  // work on the machine.
  double best = 1e9;
  for (int i = 0; i < 7; ++i) {
    const double start = test::thread_cpu_seconds();
    ScheduleContext ctx;
    const ScheduleResult r = schedule_block(block, ctx);
    static_cast<void>(r);
    best = std::min(best, test::thread_cpu_seconds() - start);
  }
  return best;
}

TEST(ScheduleLimits, LargeSynchronizeGroupsCostLinearTime) {
  const bml::ParseResult small = bml::parse_block(synchronized_block(64, 1024));
  const bml::ParseResult large = bml::parse_block(synchronized_block(256, 4096));
  ASSERT_TRUE(small.block && large.block);
  const double t_small = schedule_seconds(*small.block);
  const double t_large = schedule_seconds(*large.block);
  // Four times the behaviours and points: about 4x when each placement looks at its own
  // group members only; scanning the whole group at every placement gave 16x and more
  // (0.2-0.4 s at the limits, on the clock thread).
  EXPECT_LT(t_large, 8 * t_small + 0.005) << t_small << " s, then " << t_large << " s";
  // Every member is satisfied, without a warning: all ends coincide.
  const ScheduleResult r = schedule_block(*large.block, ScheduleContext{});
  ASSERT_FALSE(r.failed);
  for (const auto& w : r.warnings) ADD_FAILURE() << w.id << ": " << w.description;
  ASSERT_EQ(r.block.behaviours.size(), 256u);
  for (const TimedBehaviour& b : r.block.behaviours) EXPECT_NEAR(*b.sync("end"), 0.5, test::kTol);
}

}  // namespace
}  // namespace vagus
