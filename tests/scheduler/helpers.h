// Shared helpers of the scheduler tests: parse + schedule, feedback filters.
#pragma once

#include <algorithm>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "vagus/bml/ast.h"
#include "vagus/realizer.h"
#include "vagus/scheduler.h"

namespace vagus::test {

inline constexpr double kTol = 1e-6;

// Wraps behaviour elements in a block with the core and Vagus namespaces.
inline std::string block_xml(std::string_view body, std::string_view id = "bml1",
                             std::string_view composition = "MERGE") {
  return std::string("<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" "
                     "xmlns:vg=\"urn:vagus:bml:1.0\" "
                     "xmlns:ext=\"http://www.bml-initiative.org/bml/coreextensions-1.0\" id=\"") +
         std::string(id) + "\" composition=\"" + std::string(composition) + "\">" +
         std::string(body) + "</bml>";
}

inline bml::Block parse_ok(std::string_view body, std::string_view id = "bml1") {
  bml::ParseResult p = bml::parse_block(block_xml(body, id));
  EXPECT_TRUE(p.block.has_value()) << block_xml(body, id);
  for (const auto& w : p.warnings) ADD_FAILURE() << "parse warning: " << w.description;
  return p.block ? *p.block : bml::Block{};
}

inline ScheduleResult schedule(std::string_view body, double blockStart = 0.0,
                               ScheduleContext ctx = {}) {
  ctx.blockStart = blockStart;
  return schedule_block(parse_ok(body), ctx);
}

inline const TimedBehaviour* find(const ScheduleResult& r, std::string_view id) {
  for (const auto& b : r.block.behaviours)
    if (b.id() == id) return &b;
  return nullptr;
}

// Time of sync point `sync` of behaviour `id`; fails the test when absent.
inline double at(const ScheduleResult& r, std::string_view id, std::string_view sync) {
  const TimedBehaviour* b = find(r, id);
  if (!b) {
    ADD_FAILURE() << "behaviour " << id << " not scheduled";
    return -1e9;
  }
  auto t = b->sync(sync);
  if (!t) {
    ADD_FAILURE() << "behaviour " << id << " has no sync " << sync;
    return -1e9;
  }
  return *t;
}

inline bool has_warning(const ScheduleResult& r, bml::WarningType type, std::string_view idPart) {
  for (const auto& w : r.warnings)
    if (w.type == type && w.id.find(idPart) != std::string::npos) return true;
  return false;
}

inline std::vector<std::string> progress_ids(const std::vector<FeedbackEvent>& events) {
  std::vector<std::string> out;
  for (const auto& e : events) {
    if (auto* b = std::get_if<BlockProgress>(&e.feedback)) out.push_back(b->id);
    if (auto* s = std::get_if<SyncPointProgress>(&e.feedback)) out.push_back(s->id);
  }
  return out;
}

inline const BlockProgress* block_progress(const std::vector<FeedbackEvent>& events,
                                           std::string_view id) {
  for (const auto& e : events)
    if (auto* b = std::get_if<BlockProgress>(&e.feedback); b && b->id == id) return b;
  return nullptr;
}

inline int count_warnings(const std::vector<FeedbackEvent>& events, bml::WarningType type) {
  int n = 0;
  for (const auto& e : events)
    if (auto* w = std::get_if<bml::Warning>(&e.feedback); w && w->type == type) ++n;
  return n;
}

inline bool has(const std::vector<std::string>& ids, const std::string& id) {
  return std::find(ids.begin(), ids.end(), id) != ids.end();
}

// A Realizer stepped by hand; progress feedback and warnings are collected across steps.
struct Timeline {
  Realizer r;
  std::vector<std::string> ids;
  std::vector<bml::Warning> warnings;
  explicit Timeline(RealizerOptions o = {}) : r(std::move(o)) {}
  void perform(std::string_view body, std::string_view id, double t,
               std::string_view composition = "MERGE") {
    r.perform(block_xml(body, id, composition), 1, t);
    collect();
  }
  const ChannelTargets& at(double t) {
    r.step(t);
    collect();
    return r.channel_targets();
  }
  void collect() {
    const std::vector<FeedbackEvent> events = r.take_feedback();
    for (auto& id : progress_ids(events)) ids.push_back(id);
    for (const auto& e : events)
      if (auto* w = std::get_if<bml::Warning>(&e.feedback)) warnings.push_back(*w);
  }
  // True when a warning of `type` about `id` says `text`.
  bool warned(bml::WarningType type, std::string_view id, std::string_view text) const {
    return std::any_of(warnings.begin(), warnings.end(), [&](const bml::Warning& w) {
      return w.type == type && w.id == id && w.description.find(text) != std::string::npos;
    });
  }
  std::string dump() const {
    std::string out;
    for (const auto& w : warnings) out += w.id + ": " + w.description + "\n";
    return out;
  }
};

}  // namespace vagus::test
