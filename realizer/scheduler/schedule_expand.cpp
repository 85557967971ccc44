// Expansion, before any time is resolved: vg:appraisal becomes its faceFacs and vg:ans actions,
// vg:animation takes its clip's length, and a <speech> synthesised beforehand
// (ScheduleContext::speech) takes the layout of its audio. Nothing is synthesised here.
#include <algorithm>
#include <cstdlib>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "schedule_detail.h"
#include "vagus/appraisal.h"
#include "vagus/bml/ast.h"
#include "vagus/bml/warning.h"
#include "vagus/clip.h"
#include "vagus/scheduler.h"
#include "vagus/speech.h"

namespace vagus::schedule_detail {

namespace {

using bml::BehaviourType;
using bml::Warning;
using bml::WarningType;

// The layout of a synthesised speech: start, each <sync> at its mark event, end at the end of
// the audio. `offsets` gets the exact seconds from start of each (proportions lose bits).
// Marks are never before an earlier one nor after the audio end; a mark named like start,
// end or an earlier mark is skipped, as in the estimate.
SyncLayout utterance_layout(const speech::SpeechUtterance& u, std::vector<double>& offsets) {
  const double d = std::max(0.0, u.duration);
  SyncLayout l{d, {{"start", 0.0}}};
  offsets.assign(1, 0.0);
  double last = 0.0;
  for (const auto& mark : u.marks) {
    bool clash = mark.id == "start" || mark.id == "end";
    for (const auto& s : l.syncs) clash = clash || s.first == mark.id;
    if (clash) continue;
    last = std::clamp(mark.time, last, d);
    l.syncs.emplace_back(mark.id, d > 0.0 ? last / d : 0.0);
    offsets.push_back(last);
  }
  l.syncs.emplace_back("end", 1.0);
  offsets.push_back(d);
  return l;
}

}  // namespace

bool needs_expansion(const bml::Block& block, const ScheduleContext& context) {
  return std::any_of(block.behaviours.begin(), block.behaviours.end(),
                     [&](const bml::Behaviour& b) {
                       return b.type == BehaviourType::Appraisal ||
                              b.type == BehaviourType::Animation ||
                              (b.type == BehaviourType::Speech && context.speech != nullptr);
                     });
}

// The expanded behaviours are placed right after their vg:appraisal (so they keep document
// order) and timed from its sync points.
Expansion expand_block(const bml::Block& block, const ScheduleContext& context,
                       const Resources& res) {
  Expansion out;
  bml::Block& expanded = out.block;
  Extras& extras = out.extras;
  expanded.id = block.id;
  expanded.characterId = block.characterId;
  expanded.composition = block.composition;
  expanded.constraints = block.constraints;
  expanded.behaviours.reserve(block.behaviours.size());
  extras.behaviours.reserve(block.behaviours.size());
  std::set<std::string, std::less<>> ids;
  for (const auto& b : block.behaviours) ids.insert(b.id);
  // A behaviour and its extras go in together, so that the two stay aligned.
  auto push = [&](const bml::Behaviour& b, std::optional<SyncLayout> layout,
                  std::string from = {}) -> BehaviourExtras& {
    expanded.behaviours.push_back(b);
    BehaviourExtras& extra = extras.behaviours.emplace_back();
    extra.layout = std::move(layout);
    extra.expandedFrom = std::move(from);
    return extra;
  };
  auto prefixed = [&](std::vector<Warning>& found) {
    for (auto& w : found) {
      w.id = block.id + ":" + w.id;
      extras.warnings.push_back(std::move(w));
    }
  };
  for (const auto& b : block.behaviours) {
    if (b.type == BehaviourType::Appraisal && res.appraisal) {
      AppraisalExpansion expansion = expand_appraisal(b, *res.appraisal);
      prefixed(expansion.warnings);
      push(b, appraisal_layout(expansion.minimumDuration));
      for (auto& e : expansion.behaviours) {
        if (!ids.insert(e.id).second) {
          extras.warnings.push_back({block.id + ":" + e.id, WarningType::CannotCreateBehaviour,
                                     "id of an expanded appraisal behaviour is already used in "
                                     "the block: that check's action dropped"});
          continue;
        }
        push(e, std::nullopt, b.id);
      }
    } else if (b.type == BehaviourType::Animation) {
      std::vector<Warning> found;
      std::optional<AnimationRequest> request = resolve_animation(b, *res.clips, found);
      if (!request)
        for (auto& w : found) w.description += " (timed, no effect)";
      prefixed(found);
      std::optional<SyncLayout> layout;
      int repeat = 1;
      if (auto it = b.attributes.find("repeat"); it != b.attributes.end())
        repeat = std::max(1, std::atoi(it->second.c_str()));
      if (request) {
        // The clip plays unenveloped from start to end (attackPeak and relax at the ends);
        // giving them fades it in and out.
        layout = SyncLayout{request->duration * repeat,
                            {{"start", 0.0}, {"attackPeak", 0.0}, {"relax", 1.0}, {"end", 1.0}}};
      }
      BehaviourExtras& extra = push(b, std::move(layout));
      extra.animation = request;
      extra.repeat = repeat;
      extra.unsupported = !request;
    } else if (b.type == BehaviourType::Speech && context.speech) {
      const auto found = context.speech->byId.find(b.id);
      if (found == context.speech->byId.end() || !found->second) {
        extras.warnings.push_back({block.id + ":" + b.id, WarningType::CannotCreateBehaviour,
                                   "speech synthesis is unavailable: timed by the text "
                                   "estimate, no audio and no mouth movement"});
        push(b, std::nullopt);
        continue;
      }
      const std::shared_ptr<const speech::SpeechUtterance>& utterance = found->second;
      for (const auto& text : utterance->warnings)
        extras.warnings.push_back(
            {block.id + ":" + b.id, WarningType::CustomAttributeNotSupported, text});
      std::vector<double> offsets;
      SyncLayout layout = utterance_layout(*utterance, offsets);
      BehaviourExtras& extra = push(b, std::move(layout));
      extra.utterance = utterance;
      extra.offsets = std::move(offsets);
    } else {
      push(b, std::nullopt);
    }
  }
  return out;
}

}  // namespace vagus::schedule_detail
