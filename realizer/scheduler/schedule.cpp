// schedule_block(): resolves every sync point of a parsed BML block onto the clock.
//
// A pure function of the block and its context: no clock, no I/O (but for the built-in data,
// read once per process when the context brings none) and no speech synthesis. A <speech> is
// timed by the utterance that the caller synthesised beforehand, off the clock thread
// (synthesize_speech() into ScheduleContext::speech), or else by the text estimate.
//
// Two steps: expansion (schedule_expand.cpp) turns vg:appraisal, vg:animation and synthesised
// speech into behaviours and layouts; the solver (schedule_solve.cpp) places every sync point
// and checks what the character can show (schedule_support.cpp).
#include <cmath>
#include <cstdlib>
#include <memory>
#include <string>
#include <utility>

#include "schedule_detail.h"
#include "vagus/appraisal.h"
#include "vagus/bml/ast.h"
#include "vagus/clip.h"
#include "vagus/expressions.h"
#include "vagus/scheduler.h"
#include "vagus/speech.h"

namespace vagus {

namespace {

using schedule_detail::Resources;

Resources resources_of(const ScheduleContext& ctx) {
  Resources r;
  if (ctx.expressions) {
    r.expressions = ctx.expressions;
  } else {
    static const ExpressionLibrary builtin = ExpressionLibrary::with_builtin();
    r.expressions = &builtin;
  }
  if (ctx.clips) {
    r.clips = ctx.clips;
  } else {
    static const ClipLibrary builtin = ClipLibrary::with_builtin();
    r.clips = &builtin;
  }
  if (ctx.appraisal) {
    r.appraisal = ctx.appraisal;
  } else {
    static const AppraisalTable::Loaded builtin = AppraisalTable::builtin();
    if (builtin.table) {
      r.appraisal = &*builtin.table;
    } else {
      r.appraisalProblem = "the appraisal table could not be read";
      if (!builtin.issues.empty()) r.appraisalProblem += ": " + builtin.issues.front().to_string();
    }
  }
  return r;
}

}  // namespace

speech::SpeechRequest speech_request(const bml::Behaviour& behaviour) {
  speech::SpeechRequest r;
  r.tokens = behaviour.speech;
  const auto& a = behaviour.attributes;
  if (auto it = a.find("vg:voice"); it != a.end() && !it->second.empty()) {
    r.voice = it->second;
  } else if (auto lang = a.find("xml:lang"); lang != a.end() && !lang->second.empty()) {
    r.voice = lang->second;
  }
  if (auto it = a.find("vg:rate"); it != a.end()) {
    // The parser has range-checked it; the synthesiser clamps again (with a warning).
    r.rateWpm = static_cast<int>(std::lround(std::strtod(it->second.c_str(), nullptr)));
  }
  return r;
}

SpeechUtterances synthesize_speech(const bml::Block& block,
                                   const speech::SpeechSynthesizer& synthesizer) {
  SpeechUtterances out;
  for (const auto& b : block.behaviours) {
    if (b.type != bml::BehaviourType::Speech) continue;
    auto& slot = out.byId[b.id];
    if (synthesizer.available())
      slot = std::make_shared<const speech::SpeechUtterance>(
          synthesizer.synthesize(speech_request(b)));
  }
  return out;
}

ScheduleResult schedule_block(const bml::Block& block, const ScheduleContext& context) {
  const Resources res = resources_of(context);
  if (!schedule_detail::needs_expansion(block, context))
    return schedule_detail::solve_block(block, context, res, {});
  schedule_detail::Expansion expansion = schedule_detail::expand_block(block, context, res);
  return schedule_detail::solve_block(expansion.block, context, res, std::move(expansion.extras));
}

}  // namespace vagus
