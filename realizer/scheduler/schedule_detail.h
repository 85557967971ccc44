// What the parts of schedule_block() share; not part of vagus/scheduler.h.
//   schedule.cpp          schedule_block(): expansion, then the solver; the speech requests
//   schedule_expand.cpp   vg:appraisal, vg:animation and synthesised speech into layouts
//   schedule_solve.cpp    the constraint solver: every sync point onto the clock
//   schedule_support.cpp  what each timed behaviour can show on this character
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "vagus/appraisal.h"
#include "vagus/bml/ast.h"
#include "vagus/bml/warning.h"
#include "vagus/clip.h"
#include "vagus/expressions.h"
#include "vagus/scheduler.h"
#include "vagus/speech.h"

namespace vagus::schedule_detail {

// The data behind vg:emotion, vg:appraisal and vg:animation: the context's, or the built-in
// files read once per process.
struct Resources {
  const ExpressionLibrary* expressions = nullptr;
  const AppraisalTable* appraisal = nullptr;  // null: the table could not be read
  std::string appraisalProblem;               // why, when null
  const ClipLibrary* clips = nullptr;
};

// What expansion works out for one behaviour of the expanded block before times are resolved.
struct BehaviourExtras {
  std::optional<SyncLayout> layout;  // replaces the default layout
  std::optional<AnimationRequest> animation;
  int repeat = 1;
  std::string expandedFrom;  // the vg:appraisal it came from
  bool unsupported = false;  // already answered (CANNOT_CREATE_BEHAVIOR) in the warnings
  // Synthesised speech and, per sync point of its layout, the exact offset from its start.
  std::shared_ptr<const speech::SpeechUtterance> utterance;
  std::vector<double> offsets;
};

// Per behaviour of the block the solver is given (empty: none has extras), and the warnings
// of the expansion, reported before the solver's.
struct Extras {
  std::vector<BehaviourExtras> behaviours;
  std::vector<bml::Warning> warnings;
};

struct Expansion {
  bml::Block block;  // the block with every vg:appraisal followed by its actions
  Extras extras;     // aligned with block.behaviours
};

// False when no behaviour of the block needs expanding: the solver takes the block as it is.
bool needs_expansion(const bml::Block& block, const ScheduleContext& context);
Expansion expand_block(const bml::Block& block, const ScheduleContext& context,
                       const Resources& resources);

// Resolves every sync point of `block` (schedule_solve.cpp).
ScheduleResult solve_block(const bml::Block& block, const ScheduleContext& context,
                           const Resources& resources, Extras extras);

// Marks a timed behaviour unsupported where this character cannot show it, with its warning,
// and evaluates its expression bundle.
void check_support(TimedBehaviour& behaviour, const std::string& blockId,
                   const ScheduleContext& context, const Resources& resources,
                   std::vector<bml::Warning>& warnings);

}  // namespace vagus::schedule_detail
