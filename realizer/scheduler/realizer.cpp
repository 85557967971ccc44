// Realizer: the running timeline. perform() parses and schedules a block onto the clock,
// step() fires its sync points in time order and evaluates every channel at t. This file holds
// the facade, perform() and its events; the channel rules are in realizer_channels.cpp.
#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "realizer_detail.h"
#include "vagus/bml/ast.h"
#include "vagus/bml/warning.h"
#include "vagus/feedback.h"
#include "vagus/oculomotor.h"
#include "vagus/physiology.h"
#include "vagus/realizer.h"
#include "vagus/scheduler.h"
#include "vagus/speech.h"

namespace vagus {

namespace {

using bml::WarningType;
using realizer_detail::EventKind;
using realizer_detail::kInfinity;

// The oculomotor system of this realizer: its seed, and the character's eyes where known.
OculomotorOptions oculomotor_options(const RealizerOptions& options) {
  OculomotorOptions o;
  o.seed = options.seed;
  if (options.leftEyeCentre) o.leftEyeCentre = *options.leftEyeCentre;
  if (options.rightEyeCentre) o.rightEyeCentre = *options.rightEyeCentre;
  return o;
}

}  // namespace

struct PreparedDocument::Data {
  bml::ParseResult parsed;
  std::optional<SpeechUtterances> speech;  // nullopt: not synthesised (off, or refused)
};

PreparedDocument::PreparedDocument() = default;
PreparedDocument::~PreparedDocument() = default;
PreparedDocument::PreparedDocument(PreparedDocument&&) noexcept = default;
PreparedDocument& PreparedDocument::operator=(PreparedDocument&&) noexcept = default;

std::string PreparedDocument::block_id() const {
  return data_ && data_->parsed.block ? data_->parsed.block->id : std::string();
}

double PreparedDocument::speech_seconds() const {
  double seconds = 0.0;
  if (data_ && data_->speech)
    for (const auto& [id, utterance] : data_->speech->byId)
      if (utterance) seconds += utterance->duration;
  return seconds;
}

Realizer::Impl::Impl(RealizerOptions o)
    : options(std::move(o)),
      physiology(PhysiologyOptions{.instant = options.instantPhysiology, .seed = options.seed}),
      oculomotor(oculomotor_options(options)),
      expressions(ExpressionLibrary::with_builtin()),
      clips(ClipLibrary::with_builtin()),
      appraisal(AppraisalTable::builtin()) {
  state.seed = options.seed;
  state.character = options.characterId;
  for (const auto& dir : options.expressionDirectories) expressions.add_directory(dir);
  for (const auto& dir : options.clipDirectories) clips.add_directory(dir);
  if (options.synthesizeSpeech) synthesizer = std::make_unique<speech::SpeechSynthesizer>();
}

// What a realizer refuses whatever its state, so that prepare() need not synthesise it.
std::optional<bml::Warning> Realizer::Impl::refusal(const bml::Block& block) const {
  if (block.id.empty())
    return bml::Warning{"", WarningType::ParsingFailure, "block without id: not performed"};
  if (block.behaviours.size() > options.maxBehavioursPerBlock)
    return bml::Warning{block.id, WarningType::ParsingFailure,
                        "block has " + std::to_string(block.behaviours.size()) +
                            " behaviours, more than maxBehavioursPerBlock (" +
                            std::to_string(options.maxBehavioursPerBlock) +
                            "): block refused"};
  return std::nullopt;
}

// Reads only options and synthesizer, both fixed at construction: any thread.
PreparedDocument Realizer::Impl::prepare(std::string_view xml) const {
  PreparedDocument out;
  out.data_ = std::make_unique<PreparedDocument::Data>();
  out.data_->parsed = bml::parse_block(xml);
  const auto& block = out.data_->parsed.block;
  if (block && synthesizer && !refusal(*block))
    out.data_->speech = synthesize_speech(*block, *synthesizer);
  return out;
}

// `speech`: the block's utterances made by prepare(); nullopt: synthesised here, once the
// block has passed every check (when synthesis is on).
void Realizer::Impl::perform(bml::ParseResult parsed,
                             const std::optional<SpeechUtterances>& prepared, ClientId client,
                             double at) {
  const double t = clamp_time(at);
  advance_events(t);
  for (auto& w : parsed.warnings) emit(client, std::move(w));
  if (!parsed.block) return;
  bml::Block& block = *parsed.block;
  if (auto refused = refusal(block)) {
    emit(client, std::move(*refused));
    return;
  }
  for (const auto& b : blocks) {
    if (b.tb.id == block.id) {
      emit(client, bml::Warning{block.id, WarningType::CannotCreateBehaviour,
                                "a block with this id is still scheduled or running: block refused"});
      return;
    }
  }
  if (block.composition != bml::Composition::Replace && blocks.size() >= options.maxActiveBlocks) {
    emit(client, bml::Warning{block.id, WarningType::CannotCreateBehaviour,
                              std::to_string(blocks.size()) +
                                  " blocks are scheduled or running, the limit maxActiveBlocks: "
                                  "block refused"});
    return;
  }
  std::optional<SpeechUtterances> synthesised;
  const SpeechUtterances* speech = prepared ? &*prepared : nullptr;
  if (!prepared && synthesizer) {
    synthesised = synthesize_speech(block, *synthesizer);
    speech = &*synthesised;
  }
  if (block.composition == bml::Composition::Replace) interrupt_all(t);
  double start = t;
  if (block.composition == bml::Composition::Append)
    for (const auto& b : blocks) start = std::max(start, b.tb.end);

  ScheduleContext ctx;
  ctx.blockStart = start;
  ctx.headOnly = options.headOnly;
  ctx.targets = [this](std::string_view n) { return find_target(n); };
  ctx.expressions = &expressions;
  ctx.clips = &clips;
  ctx.appraisal = appraisal.table ? &*appraisal.table : nullptr;
  ctx.gazeFrom = state.gazeTarget;
  ctx.oculomotor = oculomotor.options();
  ctx.speech = speech;
  // References into other blocks go through maps built on first use: one block may hold
  // thousands of them, into as many running blocks (maxActiveBlocks).
  std::unordered_map<std::string_view, const TimedBlock*> blockById;
  std::unordered_map<const TimedBlock*, std::unordered_map<std::string_view, const TimedBehaviour*>>
      behaviourById;
  ctx.external = [&](std::string_view blk, std::string_view beh,
                     std::string_view sync) -> std::optional<double> {
    if (blockById.empty())
      for (const auto& b : blocks) blockById.emplace(b.tb.id, &b.tb);
    const auto found = blockById.find(blk);
    if (found == blockById.end()) return std::nullopt;
    auto [byId, fresh] = behaviourById.try_emplace(found->second);
    if (fresh)
      for (const auto& tbeh : found->second->behaviours) byId->second.emplace(tbeh.id(), &tbeh);
    const auto it = byId->second.find(beh);
    if (it == byId->second.end()) return std::nullopt;
    return it->second->sync(sync);
  };
  ScheduleResult r = schedule_block(block, ctx);
  for (auto& w : r.warnings) emit(client, std::move(w));
  const std::string character = block.characterId.empty() ? options.characterId : block.characterId;
  if (r.failed) {
    // Accepted but not performable: it starts and ends at once.
    emit(client, BlockProgress{block.id + ":start", t, character});
    emit(client, BlockProgress{block.id + ":end", t, character});
    return;
  }
  for (auto& [name, pos] : r.targets) targets[name] = pos;

  RunBlock rb;
  rb.seq = nextSeq++;
  rb.client = client;
  rb.characterId = character;
  rb.tb = std::move(r.block);
  PredictionFeedback pf{rb.tb.id, rb.tb.start, rb.tb.end, character, {}};
  for (const auto& b : rb.tb.behaviours) {
    PredictedBehaviour pb{b.id(), bml::behaviour_type_name(b.source.type), {}};
    for (const auto& s : b.syncs) pb.syncs.push_back({s.name, s.time});
    pf.behaviours.push_back(std::move(pb));
  }
  emit(client, std::move(pf));
  compile(rb);
  if (options.capabilities)
    if (auto missing = realizer_detail::missing_capabilities(rb, *options.capabilities))
      emit(client, std::move(*missing));
  blocks.push_back(std::move(rb));
  advance_events(t);
}

void Realizer::Impl::compile(RunBlock& rb) {
  const std::size_t n = rb.tb.behaviours.size();
  rb.effects.resize(n);
  rb.captured.assign(n, 0.0f);
  rb.begun.assign(n, false);
  rb.events.push_back({rb.tb.start, EventKind::BlockStart, -1, -1});
  for (std::size_t i = 0; i < n; ++i) {
    const TimedBehaviour& b = rb.tb.behaviours[i];
    for (std::size_t s = 0; s < b.syncs.size(); ++s)
      rb.events.push_back({b.syncs[s].time, EventKind::Sync, static_cast<int>(i), static_cast<int>(s)});
    rb.effects[i] = realizer_detail::effect_of(b);
  }
  rb.events.push_back({rb.tb.end, EventKind::BlockEnd, -1, -1});
  // Time order; at equal times the block starts first and ends last, and sync points keep
  // document and sync order.
  std::stable_sort(rb.events.begin(), rb.events.end(), [](const Event& a, const Event& b) {
    if (a.time != b.time) return a.time < b.time;
    auto rank = [](EventKind k) { return k == EventKind::BlockStart ? 0 : k == EventKind::Sync ? 1 : 2; };
    return rank(a.kind) < rank(b.kind);
  });
}

// Fires every event due at or before t, across blocks, in time order.
void Realizer::Impl::advance_events(double t) {
  for (;;) {
    RunBlock* best = nullptr;
    for (auto& b : blocks) {
      if (b.next >= b.events.size()) continue;
      if (b.events[b.next].time > t) continue;
      if (!best || b.events[b.next].time < best->events[best->next].time) best = &b;
    }
    if (!best) break;
    const Event ev = best->events[best->next++];
    fire(*best, ev);
  }
  blocks.erase(std::remove_if(blocks.begin(), blocks.end(),
                              [](const RunBlock& b) { return b.next >= b.events.size(); }),
               blocks.end());
}

void Realizer::Impl::fire(RunBlock& rb, const Event& ev) {
  switch (ev.kind) {
    case EventKind::BlockStart:
      rb.started = true;
      emit(rb.client, BlockProgress{rb.tb.id + ":start", ev.time, rb.characterId});
      break;
    case EventKind::BlockEnd:
      emit(rb.client, BlockProgress{rb.tb.id + ":end", ev.time, rb.characterId});
      break;
    case EventKind::Sync: {
      const TimedBehaviour& b = rb.tb.behaviours[ev.behaviour];
      emit(rb.client, SyncPointProgress{rb.tb.id + ":" + b.id() + ":" + b.syncs[ev.sync].name,
                                        ev.time - rb.tb.start, ev.time, rb.characterId});
      if (ev.sync == 0) begin_behaviour(rb, ev.behaviour, ev.time);
      break;
    }
  }
}

// REPLACE and end_all: every block ends now; shifts they were making stop where they are.
void Realizer::Impl::interrupt_all(double t) {
  for (auto& rb : blocks) interrupt(rb, t);
  blocks.clear();
}

// end_blocks_of: the blocks of `client` after its first `keep` end now.
std::size_t Realizer::Impl::interrupt_client(ClientId client, double t, std::size_t keep) {
  std::size_t seen = 0, ended = 0;
  std::vector<RunBlock> kept;
  kept.reserve(blocks.size());
  for (auto& rb : blocks) {
    if (rb.client == client && seen++ >= keep) {
      interrupt(rb, t);
      ++ended;
    } else {
      kept.push_back(std::move(rb));
    }
  }
  blocks = std::move(kept);
  return ended;
}

// end_block: that one block ends now.
bool Realizer::Impl::interrupt_block(ClientId client, std::string_view id, double t) {
  auto it = std::find_if(blocks.begin(), blocks.end(), [&](const RunBlock& rb) {
    return rb.client == client && rb.tb.id == id;
  });
  if (it == blocks.end()) return false;
  interrupt(*it, t);
  blocks.erase(it);
  return true;
}

void Realizer::Impl::interrupt(const RunBlock& rb, double t) {
  if (!rb.started) emit(rb.client, BlockProgress{rb.tb.id + ":start", t, rb.characterId});
  emit(rb.client, BlockProgress{rb.tb.id + ":end", t, rb.characterId});
  for (Ramp* r : all_ramps())
    if (r->set && r->owner == rb.seq && t < r->end) r->freeze(t);
}

void Realizer::Impl::step(double at) {
  const double t = clamp_time(at);
  advance_events(t);
  now = t;
  targetsNow = ChannelTargets{};
  evaluate(t, targetsNow);
  state.time = t;
  state.seed = options.seed;
  state.character = options.characterId;
  state.actionUnits = targetsNow.actionUnits;
  oculomotor.step(t, targetsNow, state);
  physiology.step(t, targetsNow, state);
}

double Realizer::Impl::next_event_time() const {
  double best = kInfinity;
  for (const auto& b : blocks)
    if (b.next < b.events.size()) best = std::min(best, b.events[b.next].time);
  return best;
}


Realizer::Realizer(RealizerOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}
Realizer::~Realizer() = default;
Realizer::Realizer(Realizer&&) noexcept = default;
Realizer& Realizer::operator=(Realizer&&) noexcept = default;

void Realizer::perform(std::string_view xml, ClientId client, double now) {
  impl_->perform(bml::parse_block(xml), std::nullopt, client, now);
}
PreparedDocument Realizer::prepare(std::string_view xml) const { return impl_->prepare(xml); }
void Realizer::perform(PreparedDocument document, ClientId client, double now) {
  if (!document.data_) return;
  PreparedDocument::Data& d = *document.data_;
  // A document refused before synthesis is refused again here, with its warning.
  impl_->perform(std::move(d.parsed), d.speech, client, now);
}
void Realizer::step(double t) { impl_->step(t); }
void Realizer::end_all(double t) {
  const double at = impl_->clamp_time(t);
  impl_->advance_events(at);
  impl_->interrupt_all(at);
  impl_->now = at;
}
bool Realizer::end_block(ClientId client, std::string_view blockId, double t) {
  const double at = impl_->clamp_time(t);
  impl_->advance_events(at);
  const bool ended = impl_->interrupt_block(client, blockId, at);
  impl_->now = at;
  return ended;
}

std::size_t Realizer::end_blocks_of(ClientId client, double t, std::size_t keep) {
  const double at = impl_->clamp_time(t);
  impl_->advance_events(at);
  const std::size_t ended = impl_->interrupt_client(client, at, keep);
  impl_->now = at;
  return ended;
}
std::vector<FeedbackEvent> Realizer::take_feedback() {
  std::vector<FeedbackEvent> out;
  out.swap(impl_->queue);
  return out;
}
double Realizer::next_event_time() const { return impl_->next_event_time(); }
const FaceState& Realizer::state() const { return impl_->state; }
const ChannelTargets& Realizer::channel_targets() const { return impl_->targetsNow; }
std::size_t Realizer::active_blocks() const { return impl_->blocks.size(); }
void Realizer::add_clip(Clip clip) { impl_->clips.add(std::move(clip)); }
double Realizer::now() const { return impl_->now; }
std::vector<SpeechAudio> Realizer::speech_audio() const { return impl_->speech_audio(); }

}  // namespace vagus
