// Realizer: BML in, feedback and FaceState out, on an explicit clock.
//
//   vagus::Realizer realizer({.characterId = "ict"});
//   realizer.perform(xml, client, now);   // queue a block (parse + synthesise + schedule)
//   realizer.step(now);                   // advance the timeline, fire sync points
//   for (auto& ev : realizer.take_feedback()) send(ev.client, vagus::to_xml(ev.feedback));
//   renderer.draw(realizer.state());
//
// A caller that must not wait for speech synthesis (the daemon's clock thread) splits perform
// in two: prepare() (parse and synthesise, on any thread) and perform(prepared, ...) (quick).
//
// No wall clock, no sleeps, no sockets, no threads: the caller owns time. The same BML
// performed at the same times with the same seed gives the same FaceState sequence.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/channel_targets.h"
#include "vagus/character_capabilities.h"
#include "vagus/face_state.h"
#include "vagus/feedback.h"

namespace vagus {

namespace speech {
struct SpeechUtterance;
}
struct Clip;

struct RealizerOptions {
  std::string characterId = "vagus";
  // The character has only a head: gesture, pointing, posture and locomotion are timed with
  // full feedback but answered with BEHAVIOR_TYPE_NOT_SUPPORTED.
  bool headOnly = true;
  std::uint64_t seed = 1;
  std::size_t maxBehavioursPerBlock = 256;  // more: PARSING_FAILURE, block refused
  std::size_t maxActiveBlocks = 1024;       // more: CANNOT_CREATE_BEHAVIOR, block refused
  bool instantPhysiology = false;           // see PhysiologyOptions::instant
  // Directories of user expression bundles (vg:emotion) and key-frame clips (vg:animation),
  // read after the built-in data/ ones in this order: a later directory wins a name.
  std::vector<std::string> expressionDirectories;
  std::vector<std::string> clipDirectories;
  // Synthesise <speech> with espeak-ng when it is scheduled: its audio timing places the
  // behaviour and its <sync> points, and its phonemes move the mouth. false: the text
  // estimate of docs/TIMING.md times it and the mouth does not move.
  bool synthesizeSpeech = true;
  // The character's eye rotation centres (character space, metres), so that vergence and gaze
  // timing aim from where its eyes really are. Unset: OculomotorOptions' defaults.
  std::optional<Vec3f> leftEyeCentre, rightEyeCentre;
  // What the character's rig can show (vagus/character_capabilities.h). Set: a block that asks
  // for an AU the rig does not drive, gaze without eyes or head motion without a head gets one
  // BEHAVIOR_TYPE_NOT_SUPPORTED warning naming all of it, and the rest plays. Unset: no check.
  std::optional<CharacterCapabilities> capabilities;
};

// A synthesised speech on the timeline, for audio output: its first sample plays at `start`.
struct SpeechAudio {
  ClientId client = 0;
  std::string block, behaviour;
  double start = 0.0;  // global time
  std::shared_ptr<const speech::SpeechUtterance> utterance;
};

// A document parsed, with its <speech> synthesised: Realizer::prepare()'s answer, to be
// performed once. Move-only; empty (default-constructed) performs nothing.
class PreparedDocument {
 public:
  PreparedDocument();
  ~PreparedDocument();
  PreparedDocument(PreparedDocument&&) noexcept;
  PreparedDocument& operator=(PreparedDocument&&) noexcept;

  // The block's id ("" when the document has no block), and the seconds of audio its
  // speech holds: what performing it will keep in memory until the block ends.
  std::string block_id() const;
  double speech_seconds() const;

 private:
  friend class Realizer;
  struct Data;
  std::unique_ptr<Data> data_;
};

class Realizer {
 public:
  explicit Realizer(RealizerOptions options = {});
  ~Realizer();
  Realizer(Realizer&&) noexcept;
  Realizer& operator=(Realizer&&) noexcept;

  // Parses and schedules one BML document sent by `client` at global time `now`. Feedback
  // (warnings, prediction, block start when it is due) is queued, never thrown.
  // The same as perform(prepare(xml), client, now), except that a block refused for the
  // realizer's state (its id still running, maxActiveBlocks) is refused before synthesis.
  void perform(std::string_view xml, ClientId client, double now);

  // The slow half of perform(xml): parses the document and synthesises its <speech> (seconds
  // for a long text). It reads only what is fixed at construction (the options and the
  // synthesiser), never the timeline, so it may run on any thread while this realizer is
  // used on another; syntheses are serialised process-wide (vagus/speech.h). A document the
  // realizer will refuse whatever its state (no block, no id, more than
  // maxBehavioursPerBlock) is not synthesised.
  PreparedDocument prepare(std::string_view xml) const;
  // The quick half: checks and schedules the prepared block at `now` with the utterances
  // made by prepare() (nothing is synthesised here). Feedback as for perform(xml).
  void perform(PreparedDocument document, ClientId client, double now);

  // Advances the clock to t (non-decreasing): fires sync points, starts and ends blocks,
  // evaluates every channel and steps physiology and the oculomotor system.
  void step(double t);

  // Ends every running and pending block at time t with its end feedback (shutdown).
  void end_all(double t);
  // Ends the blocks of `client` beyond its `keep` earliest (in arrival order) at time t, with
  // their end feedback; the number ended. vagusd uses it to hold the blocks left behind by
  // clients that have gone to their share.
  std::size_t end_blocks_of(ClientId client, double t, std::size_t keep);
  // Ends the block `blockId` of `client` at time t, with its end feedback; false when it is
  // not running or pending. vagusd uses it to hold speech left behind to its share.
  bool end_block(ClientId client, std::string_view blockId, double t);

  // Feedback queued since the last call, in the order it happened.
  std::vector<FeedbackEvent> take_feedback();

  // Global time of the next thing that will happen by itself (a sync point, a block start
  // or end), or +infinity when nothing is scheduled. Lets the caller tick exactly then.
  double next_event_time() const;

  const FaceState& state() const;
  // What the timeline asked of the body at the last step, before physiology and the eyes.
  const ChannelTargets& channel_targets() const;
  std::size_t active_blocks() const;  // scheduled or running, not yet ended
  double now() const;
  // Synthesised speech of every block scheduled or running (not yet ended or interrupted),
  // by start time. The utterances are shared with the timeline: nothing is re-synthesised.
  std::vector<SpeechAudio> speech_audio() const;

  // Makes a clip playable by vg:animation name="clip.name" from the next document on (e.g. a
  // performance just recorded); it wins over a clip of the same name from the directories.
  // Blocks already scheduled keep the clip they resolved.
  void add_clip(Clip clip);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vagus
