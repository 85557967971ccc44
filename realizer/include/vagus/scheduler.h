// Scheduler: resolves every time of a parsed BML block onto the realizer's clock, and
// evaluates the resolved timeline into ChannelTargets.
//
//   vagus::ScheduleContext ctx{.blockStart = now};
//   vagus::ScheduleResult r = vagus::schedule_block(block, ctx);
//   for (const auto& b : r.block.behaviours) ... b.sync("stroke") ...
//
// Pure functions and plain data: no clock and no I/O (but for the built-in data, read once per
// process when a ScheduleContext brings none). schedule_block() synthesises no speech: it is
// given the block's utterances, made beforehand (synthesize_speech(), ScheduleContext::speech).
// The Realizer owns the running timeline; tests call schedule_block() and the layout
// functions directly. docs/TIMING.md holds the tables (default durations, sync-point
// proportions, lexemes, speech estimate). Emotions, appraisal and clips come from their
// libraries (vagus/expressions.h, appraisal.h, clip.h).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/appraisal.h"
#include "vagus/bml/ast.h"
#include "vagus/bml/warning.h"
#include "vagus/clip.h"
#include "vagus/expressions.h"
#include "vagus/face_state.h"
#include "vagus/oculomotor.h"
#include "vagus/speech.h"

namespace vagus {

// Two resolved times closer than this are the same instant (seconds).
inline constexpr double kSyncTolerance = 1e-6;

// One sync point of a resolved behaviour, on the global clock.
struct SyncTime {
  std::string name;  // "start", "stroke", "stroke:2", a speech <sync id>, ...
  double time = 0.0;
};

struct TimedBehaviour {
  bml::Behaviour source;         // as parsed
  std::vector<SyncTime> syncs;   // in the type's order, non-decreasing
  bool supported = true;         // false: timed with feedback, no effect on the face
  // vg:emotion, and faceLexeme/face/faceShift lexeme="vg:NAME": the bundle at its amount.
  std::optional<ExpressionValue> expression;
  // vg:animation: the clip, speed and amount; `repeat` plays it that many times in a row.
  std::optional<AnimationRequest> animation;
  int repeat = 1;
  // Behaviours made by expanding a vg:appraisal carry the appraisal's id (empty otherwise).
  std::string expandedFrom;
  // speech synthesised before scheduling (ScheduleContext::speech): its audio, words, phonemes
  // and marks (times from start()). Null when synthesis is off or failed (the estimate timed
  // it). Shared, so the timeline and audio output use the one utterance and evaluation never
  // re-synthesises.
  std::shared_ptr<const speech::SpeechUtterance> utterance;

  double start() const { return syncs.empty() ? 0.0 : syncs.front().time; }
  double end() const { return syncs.empty() ? 0.0 : syncs.back().time; }
  std::optional<double> sync(std::string_view name) const;
  const std::string& id() const { return source.id; }
};

struct TimedBlock {
  std::string id;
  std::string characterId;
  bml::Composition composition = bml::Composition::Merge;
  double start = 0.0;  // global
  double end = 0.0;    // global: the last sync point of any behaviour, or start
  std::vector<TimedBehaviour> behaviours;  // the ones that survived, in document order
};

// Where a named gaze target sits, in character space; nullopt when unknown.
using TargetLookup = std::function<std::optional<Vec3f>(std::string_view name)>;
// Global time of a sync point of another block already scheduled or running.
using ExternalSyncLookup = std::function<std::optional<double>(
    std::string_view block, std::string_view behaviour, std::string_view sync)>;

// The synthesised <speech> of one block, by behaviour id (null: synthesis unavailable).
// Made before scheduling, so that schedule_block() stays pure and quick and the synthesis (the
// slow part, seconds for a long text) can run on another thread.
struct SpeechUtterances {
  std::map<std::string, std::shared_ptr<const speech::SpeechUtterance>, std::less<>> byId;
};

// Synthesises every <speech> of the block, in document order. Thread-safe: the synthesiser
// serialises syntheses process-wide (vagus/speech.h).
SpeechUtterances synthesize_speech(const bml::Block& block,
                                   const speech::SpeechSynthesizer& synthesizer);

struct ScheduleContext {
  double blockStart = 0.0;     // global time the block starts (composition already applied)
  bool headOnly = true;        // the character has no body: see docs/TIMING.md
  TargetLookup targets;        // may be empty: only "camera" and the block's vg:target exist
  ExternalSyncLookup external; // may be empty: references to other blocks fail
  // Data the behaviours are realized from; null: the built-in data (data_directory()), read
  // once per process. They must outlive the TimedBlock (its requests point into them).
  const ExpressionLibrary* expressions = nullptr;  // vg:emotion, faceLexeme vg:NAME
  const AppraisalTable* appraisal = nullptr;       // vg:appraisal
  const ClipLibrary* clips = nullptr;              // vg:animation
  // Where the eyes fixate when the block is scheduled (character space): the origin of the
  // first gaze shift, whose arrival (gaze ready, gazeShift end) is predicted from it.
  Vec3f gazeFrom{0.0f, 0.0f, 1.0f};
  OculomotorOptions oculomotor;  // the character's eyes, for the same prediction
  // The block's <speech> already synthesised (synthesize_speech()): each is timed by its
  // audio (duration = the audio, <sync> = its mark events). null: every speech is timed by the
  // text estimate (docs/TIMING.md). A speech missing from it, or null there, is timed by the
  // estimate with a warning (synthesis unavailable). Must outlive the call only: the
  // TimedBlock shares the utterances.
  const SpeechUtterances* speech = nullptr;
};

struct ScheduleResult {
  TimedBlock block;
  std::vector<bml::Warning> warnings;  // in the order found
  // A required behaviour or constraint failed: the whole block is not performed.
  bool failed = false;
  // vg:target registrations made by the block, in document order (name, position).
  std::vector<std::pair<std::string, Vec3f>> targets;
};

ScheduleResult schedule_block(const bml::Block& block, const ScheduleContext& context);

// The default layout of a behaviour: its sync points in order, each at a proportion 0..1 of
// its default duration (seconds). Depends on the type and, for head repetition and speech
// text, on the behaviour's content.
struct SyncLayout {
  double duration = 1.0;
  std::vector<std::pair<std::string, double>> syncs;  // (name, proportion)
};
SyncLayout default_layout(const bml::Behaviour& behaviour);

// The synthesiser request of a <speech>: its tokens, vg:voice (else xml:lang, else en) and
// vg:rate (words per minute, else the default).
speech::SpeechRequest speech_request(const bml::Behaviour& behaviour);

// Estimated spoken duration of one word (seconds), used when speech is not synthesised
// (ScheduleContext::speech null, or synthesis unavailable): see docs/TIMING.md.
double estimate_word_duration(std::string_view word);
int estimate_syllables(std::string_view word);

// The built-in gaze target "camera": a point on +Z in front of the face.
inline constexpr Vec3f kCameraTarget{0.0f, 0.0f, 0.6f};

// AU activations of a standard faceLexeme (BML 1.0), empty when the lexeme is unknown.
struct AuActivation {
  int au = 0;
  Side side = Side::Both;
  float weight = 1.0f;  // multiplied by the behaviour's amount
};
std::vector<AuActivation> lexeme_action_units(std::string_view lexeme);

// Timeline seconds a gaze (to `ready`) or gazeShift (to `end`) takes to arrive when the BML
// leaves it open: predict_gaze_shift_duration over gaze_shift_amplitude(from, to).
double predicted_gaze_arrival(const Vec3f& from, const Vec3f& to, GazeInfluence influence,
                              const OculomotorOptions& options);

// Layout of a vg:appraisal whose expansion needs `minimumDuration` seconds to its relax:
// the check peaks are held kAppraisalHoldSeconds, then released over kAppraisalReleaseSeconds.
inline constexpr double kAppraisalHoldSeconds = 0.5;
inline constexpr double kAppraisalReleaseSeconds = 0.3;
SyncLayout appraisal_layout(double minimumDuration);

// Smooth 0..1 ramp: 3x^2 - 2x^3, clamped.
double smoothstep01(double x);
// Attack/sustain/decay weight of a behaviour at global time t (0 outside start..end).
double envelope(const TimedBehaviour& behaviour, double t);

}  // namespace vagus
