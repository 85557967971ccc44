// The Realizer's internals, shared by its source files; not part of vagus/realizer.h.
//   realizer.cpp           the facade, perform() and prepare(), the events of the running
//                          timeline, interruptions
//   realizer_effects.cpp   what each behaviour does to the channels, read from its attributes
//   realizer_channels.cpp  the channels: shifts at a behaviour's start, evaluation at t, the
//                          mouth and audio of speech
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/appraisal.h"
#include "vagus/bml/ast.h"
#include "vagus/bml/warning.h"
#include "vagus/channel_targets.h"
#include "vagus/character_capabilities.h"
#include "vagus/clip.h"
#include "vagus/expressions.h"
#include "vagus/face_state.h"
#include "vagus/feedback.h"
#include "vagus/oculomotor.h"
#include "vagus/physiology.h"
#include "vagus/realizer.h"
#include "vagus/scheduler.h"
#include "vagus/speech.h"

namespace vagus::realizer_detail {

inline constexpr double kInfinity = std::numeric_limits<double>::infinity();
inline constexpr float kDefaultLuminance = 100.0f;  // cd/m2, ChannelTargets' default
inline constexpr float kDefaultFaceAmount = 0.5f;   // face behaviours without `amount`

// A persistent channel value moving from `from` to `to` over [start, end].
struct Ramp {
  float from = 0.0f, to = 0.0f;
  double start = 0.0, end = 0.0;
  std::uint64_t owner = 0;  // block sequence number that set it (0: none)
  bool set = false;
  // vg:effectorShift value="release": `to` is kept at the effector's tone-driven value (each
  // tick), and from `end` on the effector is no longer overridden.
  bool release = false;
  float value(double t) const {
    if (!set) return 0.0f;
    if (t >= end || end <= start) return t >= start ? to : from;
    if (t <= start) return from;
    return from + (to - from) * static_cast<float>(smoothstep01((t - start) / (end - start)));
  }
  void freeze(double t) {
    const float v = value(t);
    from = to = v;
    start = end = t;
    release = false;  // an interrupted release holds where it got to
  }
};

// What one behaviour does to the channels, read from its attributes once.
struct Effect {
  std::vector<AuActivation> actionUnits;  // weights already times amount
  float sympathetic = -1.0f, parasympathetic = -1.0f;  // < 0: not set
  int effector = -1;
  float effectorValue = 0.0f;
  bool effectorRelease = false;  // vg:effectorShift value="release"
  float tearFrequency = 0.0f;
  Side tearSide = Side::Both;
  float luminance = -1.0f;
  std::string target;  // gaze / headDirectionShift
  GazeInfluence influence = GazeInfluence::Eyes;
  float offsetAngle = 0.0f;
  std::string offsetDirection;
  // Oculomotor settings of a gaze (while it runs) or gazeShift (from its start); NaN: unset.
  float blinkRate = kNoOverride, fixation = kNoOverride, eyeSpeed = kNoOverride;
  HeadGesture head;
  bool hasHeadAngles = false;
  HeadPose headAngles;
};

enum class EventKind { BlockStart, Sync, BlockEnd };
struct Event {
  double time = 0.0;
  EventKind kind = EventKind::Sync;
  int behaviour = -1;
  int sync = -1;
};

struct RunBlock {
  std::uint64_t seq = 0;
  ClientId client = 0;
  TimedBlock tb;
  std::string characterId;
  std::vector<Effect> effects;      // per behaviour
  std::vector<float> captured;      // per behaviour: effector value at its start
  std::vector<bool> begun;          // per behaviour: start sync fired
  std::vector<Event> events;        // sorted
  std::size_t next = 0;
  bool started = false;
};

// What a behaviour does to the channels, read from its attributes once (realizer_effects.cpp).
Effect effect_of(const TimedBehaviour& behaviour);

// One warning naming everything the block asks of the character that it cannot show (AUs its
// rig does not drive, gaze without eyes, head motion without a head); nullopt when it can show
// all of it (capabilities.cpp).
std::optional<bml::Warning> missing_capabilities(const RunBlock& block,
                                                 const CharacterCapabilities& capabilities);

}  // namespace vagus::realizer_detail

namespace vagus {

struct Realizer::Impl {
  using Ramp = realizer_detail::Ramp;
  using RunBlock = realizer_detail::RunBlock;
  using Event = realizer_detail::Event;

  RealizerOptions options;
  Physiology physiology;
  Oculomotor oculomotor;
  FaceState state;
  ChannelTargets targetsNow;
  double now = 0.0;
  std::uint64_t nextSeq = 1;
  std::vector<RunBlock> blocks;  // in arrival order
  std::vector<FeedbackEvent> queue;
  std::map<std::string, Vec3f, std::less<>> targets;

  // Persistent (shift) channels.
  std::array<Ramp, kActionUnitSlots> auLeft{}, auRight{};
  Ramp sympathetic, parasympathetic;
  std::array<Ramp, kEffectorCount> effector{};
  Ramp headYaw, headPitch, headRoll;
  // Scene light and tears (vg:lightShift, vg:tearsShift). The light rests at the default
  // luminance and the tears at 0 until a shift moves them.
  Ramp luminance{realizer_detail::kDefaultLuminance, realizer_detail::kDefaultLuminance,
                 0.0, 0.0, 0, true};
  Ramp tearFrequency;
  Side tearSide = Side::Both;
  std::optional<GazeRequest> gazeShift;
  std::uint64_t gazeShiftOwner = 0;
  // Oculomotor settings made persistent by a gazeShift (NaN: never set).
  float blinkRate = kNoOverride, fixation = kNoOverride, eyeSpeed = kNoOverride;

  // Data the behaviours are realized from; the TimedBlocks point into these.
  ExpressionLibrary expressions;
  ClipLibrary clips;
  AppraisalTable::Loaded appraisal;
  // Times <speech> and gives it audio and a mouth; null: the text estimate, no mouth. Set at
  // construction only: prepare() reads it from other threads.
  std::unique_ptr<const speech::SpeechSynthesizer> synthesizer;

  explicit Impl(RealizerOptions o);

  void emit(ClientId client, Feedback f) { queue.push_back({client, std::move(f)}); }

  std::optional<Vec3f> find_target(std::string_view name) const {
    if (name == "camera") return kCameraTarget;
    auto it = targets.find(name);
    if (it == targets.end()) return std::nullopt;
    return it->second;
  }

  // The clock never runs backwards, and a time that is not a number is the current one.
  double clamp_time(double at) const { return std::isfinite(at) ? std::max(at, now) : now; }

  // ---- perform, events and interruptions (realizer.cpp) ------------------------------------

  std::optional<bml::Warning> refusal(const bml::Block& block) const;
  PreparedDocument prepare(std::string_view xml) const;
  void perform(bml::ParseResult parsed, const std::optional<SpeechUtterances>& prepared,
               ClientId client, double at);
  void compile(RunBlock& rb);
  void advance_events(double t);
  void fire(RunBlock& rb, const Event& ev);
  void interrupt_all(double t);
  std::size_t interrupt_client(ClientId client, double t, std::size_t keep);
  bool interrupt_block(ClientId client, std::string_view id, double t);
  void interrupt(const RunBlock& rb, double t);
  void step(double at);
  double next_event_time() const;

  // ---- channels (realizer_channels.cpp) ----------------------------------------------------

  void begin_behaviour(RunBlock& rb, int i, double t);
  std::vector<Ramp*> all_ramps();
  float held_effector(int k, double t) const;
  float effector_base(int k, double t) const;
  Effectors tone_driven(const ChannelTargets& c) const;
  void evaluate(double t, ChannelTargets& out);
  void speak(double t, ActionUnits& aus) const;
  std::vector<SpeechAudio> speech_audio() const;
};

}  // namespace vagus
