// BML 1.0 feedback, as the realizer emits it and the daemon writes it (one element per line).
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "vagus/bml/warning.h"

namespace vagus {

using ClientId = std::uint64_t;

struct BlockProgress {
  std::string id;  // "bml1:start" or "bml1:end"
  double globalTime = 0.0;
  std::string characterId;
};

struct SyncPointProgress {
  std::string id;  // "bml1:beh1:stroke"
  double time = 0.0;        // relative to the block's start
  double globalTime = 0.0;  // realizer clock
  std::string characterId;
};

struct PredictedSync {
  std::string sync;
  double globalTime = 0.0;
};
struct PredictedBehaviour {
  std::string id;
  std::string type;  // element name
  std::vector<PredictedSync> syncs;
};
struct PredictionFeedback {
  std::string blockId;
  double globalStart = 0.0, globalEnd = 0.0;
  std::string characterId;
  std::vector<PredictedBehaviour> behaviours;
};

using Feedback = std::variant<BlockProgress, SyncPointProgress, bml::Warning, PredictionFeedback>;

// One feedback element addressed to the client whose block caused it.
struct FeedbackEvent {
  ClientId client = 0;
  Feedback feedback;
};

// The standard's XML for a feedback element, on one line, without a trailing newline.
std::string to_xml(const Feedback& feedback);

}  // namespace vagus
