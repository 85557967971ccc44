// Realizer: the running timeline. perform() parses and schedules a block onto the clock,
// step() fires its sync points in time order and evaluates every channel at t.
//
// Channel rules (docs/TIMING.md):
//  - Intensity channels (AU per side, sympathetic and parasympathetic tone): each running
//    behaviour asks for lerp(persistent value, its value, envelope); the channel takes the
//    largest request, or its persistent value when nothing runs on it. Tear frequency: the
//    largest of frequency * envelope and the persistent (vg:tearsShift) frequency.
//  - Value channels (luminance, effector overrides, gaze, head direction): the behaviour that
//    started last wins.
//  - Shifts (faceShift, vg:ansShift, vg:effectorShift, vg:lightShift, vg:tearsShift,
//    gazeShift, headDirectionShift) move the persistent value from what it was at their start
//    to theirs, smoothly, and it stays. A transient behaviour on the same channel blends over
//    the persistent value by its envelope. vg:effectorShift value="release" moves the held
//    effector to its tone-driven value and then stops overriding it.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <string>
#include <unordered_map>

#include "vagus/bml/ast.h"
#include "vagus/oculomotor.h"
#include "vagus/physiology.h"
#include "vagus/realizer.h"
#include "vagus/scheduler.h"
#include "vagus/speech.h"

namespace vagus {

namespace {

using bml::BehaviourType;
using bml::WarningType;

constexpr double kInfinity = std::numeric_limits<double>::infinity();
constexpr float kDefaultLuminance = 100.0f;  // cd/m2, ChannelTargets' default
constexpr float kDefaultFaceAmount = 0.5f;   // face behaviours without `amount`
constexpr float kPi = 3.14159265358979f;

float attr_float(const bml::Behaviour& b, const char* key, float fallback) {
  auto it = b.attributes.find(key);
  if (it == b.attributes.end()) return fallback;
  char* endp = nullptr;
  const float v = std::strtof(it->second.c_str(), &endp);
  if (endp == it->second.c_str() || !std::isfinite(v)) return fallback;
  return v;
}
std::string attr_text(const bml::Behaviour& b, const char* key) {
  auto it = b.attributes.find(key);
  return it == b.attributes.end() ? std::string() : it->second;
}
Side parse_side(const std::string& s) {
  if (s == "LEFT") return Side::Left;
  if (s == "RIGHT") return Side::Right;
  return Side::Both;
}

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

struct Realizer::Impl {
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
  Ramp luminance{kDefaultLuminance, kDefaultLuminance, 0.0, 0.0, 0, true};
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

  explicit Impl(RealizerOptions o)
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

  void emit(ClientId client, Feedback f) { queue.push_back({client, std::move(f)}); }

  std::optional<Vec3f> find_target(std::string_view name) const {
    if (name == "camera") return kCameraTarget;
    auto it = targets.find(name);
    if (it == targets.end()) return std::nullopt;
    return it->second;
  }

  // --- perform ----------------------------------------------------------------------------

  // The clock never runs backwards, and a time that is not a number is the current one.
  double clamp_time(double at) const { return std::isfinite(at) ? std::max(at, now) : now; }

  // What a realizer refuses whatever its state, so that prepare() need not synthesise it.
  std::optional<bml::Warning> refusal(const bml::Block& block) const {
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
  PreparedDocument prepare(std::string_view xml) const {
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
  void perform(bml::ParseResult parsed, const std::optional<SpeechUtterances>& prepared,
               ClientId client, double at) {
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
    blocks.push_back(std::move(rb));
    advance_events(t);
  }

  void compile(RunBlock& rb) {
    const std::size_t n = rb.tb.behaviours.size();
    rb.effects.resize(n);
    rb.captured.assign(n, 0.0f);
    rb.begun.assign(n, false);
    rb.events.push_back({rb.tb.start, EventKind::BlockStart, -1, -1});
    for (std::size_t i = 0; i < n; ++i) {
      const TimedBehaviour& b = rb.tb.behaviours[i];
      for (std::size_t s = 0; s < b.syncs.size(); ++s)
        rb.events.push_back({b.syncs[s].time, EventKind::Sync, static_cast<int>(i), static_cast<int>(s)});
      rb.effects[i] = effect_of(b);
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

  // A bundle's AUs (one entry per side where the sides differ) and, when it has them, tones.
  static void add_expression(Effect& e, const ExpressionValue& v) {
    for (int au : v.units) {
      if (au <= 0 || au > kMaxActionUnit) continue;
      const float l = v.actionUnits.left[au], r = v.actionUnits.right[au];
      if (l == r) {
        e.actionUnits.push_back({au, Side::Both, l});
      } else {
        if (l > 0.0f) e.actionUnits.push_back({au, Side::Left, l});
        if (r > 0.0f) e.actionUnits.push_back({au, Side::Right, r});
      }
    }
    if (v.hasTones) {
      e.sympathetic = v.sympathetic;
      e.parasympathetic = v.parasympathetic;
    }
  }

  static Effect effect_of(const TimedBehaviour& tb) {
    Effect e;
    const bml::Behaviour& b = tb.source;
    const float amount = std::clamp(attr_float(b, "amount", kDefaultFaceAmount), 0.0f, 1.0f);
    auto add_aus = [&](const std::vector<AuActivation>& aus, float scale) {
      for (auto a : aus) {
        a.weight = std::clamp(a.weight * scale, 0.0f, 1.0f);
        e.actionUnits.push_back(a);
      }
    };
    switch (b.type) {
      case BehaviourType::FaceFacs:
        add_aus({{static_cast<int>(attr_float(b, "au", 0.0f)), parse_side(attr_text(b, "side")), 1.0f}}, amount);
        break;
      case BehaviourType::Face:
      case BehaviourType::FaceLexeme:
      case BehaviourType::FaceShift: {
        // vg:faceFacsShift names an AU: a stray lexeme (the parser warned) is not played.
        const std::string lex = b.element == "faceFacsShift" ? std::string() : attr_text(b, "lexeme");
        if (tb.expression && b.element != "faceFacsShift") add_expression(e, *tb.expression);
        else if (!lex.empty()) add_aus(lexeme_action_units(lex), amount);
        else if (b.attributes.count("au"))
          add_aus({{static_cast<int>(attr_float(b, "au", 0.0f)), parse_side(attr_text(b, "side")), 1.0f}}, amount);
        break;
      }
      case BehaviourType::Emotion:
        if (tb.expression) add_expression(e, *tb.expression);
        break;
      case BehaviourType::Ans:
      case BehaviourType::AnsShift:
        if (b.attributes.count("sympathetic"))
          e.sympathetic = std::clamp(attr_float(b, "sympathetic", 0.0f), 0.0f, 100.0f);
        if (b.attributes.count("parasympathetic"))
          e.parasympathetic = std::clamp(attr_float(b, "parasympathetic", 0.0f), 0.0f, 100.0f);
        break;
      case BehaviourType::Effector:
      case BehaviourType::EffectorShift: {
        const std::string n = attr_text(b, "name");
        for (int i = 0; i < kEffectorCount; ++i)
          if (n == kEffectorNames[i]) e.effector = i;
        e.effectorRelease = b.type == BehaviourType::EffectorShift && attr_text(b, "value") == "release";
        e.effectorValue = std::clamp(attr_float(b, "value", 0.5f), 0.0f, 1.0f);
        break;
      }
      case BehaviourType::Tears:
      case BehaviourType::TearsShift:
        e.tearFrequency = std::max(0.0f, attr_float(b, "frequency", 0.5f));
        e.tearSide = parse_side(attr_text(b, "side"));
        break;
      case BehaviourType::Light:
      case BehaviourType::LightShift:
        e.luminance = std::max(0.0f, attr_float(b, "luminance", kDefaultLuminance));
        break;
      case BehaviourType::Gaze:
      case BehaviourType::GazeShift: {
        e.target = attr_text(b, "target");
        const std::string inf = attr_text(b, "influence");
        e.influence = inf == "HEAD" ? GazeInfluence::Head
                      : inf == "NECK" ? GazeInfluence::Neck
                      : inf == "SHOULDER" ? GazeInfluence::Shoulder
                      : inf == "WAIST" ? GazeInfluence::Waist
                      : inf == "WHOLE" ? GazeInfluence::Whole
                                       : GazeInfluence::Eyes;
        e.offsetAngle = attr_float(b, "offsetAngle", 0.0f);
        e.offsetDirection = attr_text(b, "offsetDirection");
        e.blinkRate = attr_float(b, "vg:blinkRate", kNoOverride);
        e.fixation = attr_float(b, "vg:fixation", kNoOverride);
        e.eyeSpeed = attr_float(b, "vg:eyeSpeed", kNoOverride);
        break;
      }
      case BehaviourType::Head: {
        const std::string lex = attr_text(b, "lexeme");
        HeadGesture& h = e.head;
        h.lexeme = lex == "SHAKE" ? HeadLexeme::Shake : lex == "TILT" ? HeadLexeme::Tilt : HeadLexeme::Nod;
        h.amount = amount;
        h.repetition = 1;
        for (const auto& s : tb.syncs)
          if (s.name.rfind("stroke:", 0) == 0) ++h.repetition;
        h.start = tb.start();
        h.ready = tb.sync("ready").value_or(h.start);
        h.strokeStart = tb.sync("strokeStart").value_or(h.ready);
        h.stroke = tb.sync("stroke").value_or(h.strokeStart);
        h.strokeEnd = tb.sync("strokeEnd").value_or(h.stroke);
        h.relax = tb.sync("relax").value_or(h.strokeEnd);
        h.end = tb.end();
        break;
      }
      case BehaviourType::HeadDirectionShift: {
        e.target = attr_text(b, "target");
        const bool angles = b.attributes.count("yaw") || b.attributes.count("pitch") || b.attributes.count("roll");
        if (angles) {
          e.hasHeadAngles = true;
          const float deg = kPi / 180.0f;
          e.headAngles = {attr_float(b, "yaw", 0.0f) * deg, attr_float(b, "pitch", 0.0f) * deg,
                          attr_float(b, "roll", 0.0f) * deg};
        }
        break;
      }
      default: break;
    }
    return e;
  }

  // --- events -----------------------------------------------------------------------------

  // Fires every event due at or before t, across blocks, in time order.
  void advance_events(double t) {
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

  void fire(RunBlock& rb, const Event& ev) {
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

  void begin_behaviour(RunBlock& rb, int i, double t) {
    rb.begun[i] = true;
    const TimedBehaviour& b = rb.tb.behaviours[i];
    if (!b.supported) return;
    const Effect& e = rb.effects[i];
    auto shift = [&](Ramp& r, float to, float from) {
      r = Ramp{from, to, b.start(), b.end(), rb.seq, true};
    };
    switch (b.source.type) {
      case BehaviourType::FaceShift:
        for (const auto& a : e.actionUnits) {
          if (a.au <= 0 || a.au > kMaxActionUnit) continue;
          if (a.side != Side::Right) shift(auLeft[a.au], a.weight, auLeft[a.au].value(t));
          if (a.side != Side::Left) shift(auRight[a.au], a.weight, auRight[a.au].value(t));
        }
        break;
      case BehaviourType::AnsShift:
        if (e.sympathetic >= 0) shift(sympathetic, e.sympathetic, sympathetic.value(t));
        if (e.parasympathetic >= 0) shift(parasympathetic, e.parasympathetic, parasympathetic.value(t));
        break;
      case BehaviourType::EffectorShift:
        if (e.effector >= 0) {
          const float held = held_effector(e.effector, t);
          // Releasing an effector the tones already drive changes nothing.
          if (e.effectorRelease && std::isnan(held)) break;
          Ramp& r = effector[e.effector];
          // A release starts toward the value the tones gave at the last evaluation.
          const float to = e.effectorRelease ? tone_driven(targetsNow)[static_cast<Effector>(e.effector)]
                                             : e.effectorValue;
          shift(r, to, effector_base(e.effector, t));
          r.release = e.effectorRelease;
        }
        break;
      case BehaviourType::Effector:
        if (e.effector >= 0) rb.captured[i] = effector_base(e.effector, t);
        break;
      case BehaviourType::LightShift:
        shift(luminance, e.luminance, luminance.value(t));
        break;
      case BehaviourType::TearsShift:
        // Tears fading out (frequency 0) keep their side; otherwise the new side holds from
        // the shift's start.
        if (e.tearFrequency > 0.0f || b.source.attributes.count("side") != 0) tearSide = e.tearSide;
        shift(tearFrequency, e.tearFrequency, tearFrequency.value(t));
        break;
      case BehaviourType::GazeShift:
        if (auto p = find_target(e.target)) {
          gazeShift = GazeRequest{*p, e.target, e.influence, e.offsetAngle, e.offsetDirection,
                                  b.start(), b.end()};
          gazeShiftOwner = rb.seq;
        }
        if (!std::isnan(e.blinkRate)) blinkRate = e.blinkRate;
        if (!std::isnan(e.fixation)) fixation = e.fixation;
        if (!std::isnan(e.eyeSpeed)) eyeSpeed = e.eyeSpeed;
        break;
      case BehaviourType::HeadDirectionShift: {
        HeadPose to;
        if (e.hasHeadAngles) {
          to = e.headAngles;
        } else if (auto p = find_target(e.target)) {
          // Face the target from the head's own origin (eye level).
          to.yaw = std::atan2(p->x, p->z);
          to.pitch = std::atan2(p->y, std::sqrt(p->x * p->x + p->z * p->z));
        } else {
          break;
        }
        shift(headYaw, to.yaw, headYaw.value(t));
        shift(headPitch, to.pitch, headPitch.value(t));
        shift(headRoll, to.roll, headRoll.value(t));
        break;
      }
      default: break;
    }
  }

  // REPLACE and end_all: every block ends now; shifts they were making stop where they are.
  void interrupt_all(double t) {
    for (auto& rb : blocks) interrupt(rb, t);
    blocks.clear();
  }

  // end_blocks_of: the blocks of `client` after its first `keep` end now.
  std::size_t interrupt_client(ClientId client, double t, std::size_t keep) {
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
  bool interrupt_block(ClientId client, std::string_view id, double t) {
    auto it = std::find_if(blocks.begin(), blocks.end(), [&](const RunBlock& rb) {
      return rb.client == client && rb.tb.id == id;
    });
    if (it == blocks.end()) return false;
    interrupt(*it, t);
    blocks.erase(it);
    return true;
  }

  void interrupt(const RunBlock& rb, double t) {
    if (!rb.started) emit(rb.client, BlockProgress{rb.tb.id + ":start", t, rb.characterId});
    emit(rb.client, BlockProgress{rb.tb.id + ":end", t, rb.characterId});
    for (Ramp* r : all_ramps())
      if (r->set && r->owner == rb.seq && t < r->end) r->freeze(t);
  }

  std::vector<Ramp*> all_ramps() {
    std::vector<Ramp*> v;
    for (auto& r : auLeft) v.push_back(&r);
    for (auto& r : auRight) v.push_back(&r);
    for (auto& r : effector) v.push_back(&r);
    for (Ramp* r : {&sympathetic, &parasympathetic, &headYaw, &headPitch, &headRoll,
                    &luminance, &tearFrequency}) {
      v.push_back(r);
    }
    return v;
  }

  // The value a vg:effectorShift holds effector k at, or NaN where the tones drive it (never
  // shifted, or released).
  float held_effector(int k, double t) const {
    const Ramp& r = effector[static_cast<std::size_t>(k)];
    if (!r.set || (r.release && t >= r.end)) return kNoOverride;
    return r.value(t);
  }
  // What a behaviour on effector k starts from: the held value, else the current one.
  float effector_base(int k, double t) const {
    const float held = held_effector(k, t);
    return std::isnan(held) ? state.effectors[static_cast<Effector>(k)] : held;
  }

  // The effectors as physiology drives them from the tones, light and tears when nothing
  // overrides them (its synergy model and pupil formula). The pupil's light term is taken at
  // its steady state for the luminance: exact once the light reflex has settled.
  Effectors tone_driven(const ChannelTargets& c) const {
    Effectors e = synergy(c.sympathetic, c.parasympathetic);
    e.tearLine = c.tearFrequency > 0.0f ? 1.0f : 0.0f;
    const PupilOptions& po = physiology.options().pupil;
    auto diameter = [&](float l) {
      return std::clamp(PupillaryLightReflex::steady_diameter_mm(l), po.minDiameterMm, po.maxDiameterMm);
    };
    const float light = diameter(std::max(c.luminance, 0.0f)) - diameter(po.referenceLuminance);
    e.pupil = std::clamp(e.pupil + light / (po.maxDiameterMm - po.minDiameterMm), 0.0f, 1.0f);
    return e;
  }

  // --- evaluation -------------------------------------------------------------------------

  void evaluate(double t, ChannelTargets& out) {
    constexpr float kNone = -1.0f;
    std::array<float, kActionUnitSlots> reqL, reqR;
    reqL.fill(kNone);
    reqR.fill(kNone);
    float reqS = kNone, reqP = kNone;
    double effStart[kEffectorCount];
    std::fill(std::begin(effStart), std::end(effStart), -kInfinity);
    std::array<float, kEffectorCount> effValue{};
    double lightStart = -kInfinity;
    const float lightBase = luminance.value(t);
    float light = lightBase;
    // Transient tears take the largest frequency * envelope, the persistent tears the floor.
    float tears = tearFrequency.value(t);
    Side tearSideNow = tearSide;
    double gazeStart = -kInfinity;
    std::optional<GazeRequest> gaze;
    out.headGestures.clear();
    // Oculomotor settings of running gazes: the one that started last wins.
    double eyeSettingsStart = -kInfinity;
    float eyeBlink = blinkRate, eyeFixation = fixation, eyeSpeedNow = eyeSpeed;
    // Head angles of running clips (value channel per axis, the clip started last wins).
    std::array<double, 3> headStart{-kInfinity, -kInfinity, -kInfinity};
    std::array<float, 3> headValue{};
    std::array<float, 3> headWeight{};
    // Eye tracks of running clips: the clip started last wins.
    double eyeStart = -kInfinity;
    out.eyeOverride = EyeOverride{};
    auto intensity = [&](int au, Side side, float value, float w) {
      if (au <= 0 || au > kMaxActionUnit) return;
      if (side != Side::Right) {
        const float base = auLeft[au].value(t);
        reqL[au] = std::max(reqL[au], base + (value - base) * w);
      }
      if (side != Side::Left) {
        const float base = auRight[au].value(t);
        reqR[au] = std::max(reqR[au], base + (value - base) * w);
      }
    };

    for (auto& rb : blocks) {
      if (!rb.started) continue;
      for (std::size_t i = 0; i < rb.tb.behaviours.size(); ++i) {
        const TimedBehaviour& b = rb.tb.behaviours[i];
        if (!b.supported || !rb.begun[i] || t > b.end()) continue;
        const Effect& e = rb.effects[i];
        const float w = static_cast<float>(envelope(b, t));
        switch (b.source.type) {
          case BehaviourType::FaceFacs:
          case BehaviourType::Face:
          case BehaviourType::FaceLexeme:
          case BehaviourType::Emotion:
            for (const auto& a : e.actionUnits) intensity(a.au, a.side, a.weight, w);
            [[fallthrough]];
          case BehaviourType::Ans:
            if (e.sympathetic >= 0) {
              const float base = sympathetic.value(t);
              reqS = std::max(reqS, base + (e.sympathetic - base) * w);
            }
            if (e.parasympathetic >= 0) {
              const float base = parasympathetic.value(t);
              reqP = std::max(reqP, base + (e.parasympathetic - base) * w);
            }
            break;
          case BehaviourType::Effector:
            if (e.effector >= 0 && b.start() >= effStart[e.effector] && t < b.end()) {
              effStart[e.effector] = b.start();
              effValue[e.effector] = rb.captured[i] + (e.effectorValue - rb.captured[i]) * w;
            }
            break;
          case BehaviourType::Tears:
            if (e.tearFrequency * w > tears) {
              tears = e.tearFrequency * w;
              tearSideNow = e.tearSide;
            }
            break;
          case BehaviourType::Light:
            if (b.start() >= lightStart) {
              lightStart = b.start();
              light = lightBase + (e.luminance - lightBase) * w;
            }
            break;
          case BehaviourType::Animation: {
            if (!b.animation) break;
            const AnimationRequest& req = *b.animation;
            const ClipSample s = req.clip->sample(clip_time(b, t), req.amount);
            for (const auto& a : s.actionUnits) intensity(a.au, a.side, a.value, w);
            if (s.sympathetic) {
              const float base = sympathetic.value(t);
              reqS = std::max(reqS, base + (*s.sympathetic - base) * w);
            }
            if (s.parasympathetic) {
              const float base = parasympathetic.value(t);
              reqP = std::max(reqP, base + (*s.parasympathetic - base) * w);
            }
            for (int k = 0; k < kEffectorCount; ++k) {
              if (std::isnan(s.effectors[k]) || b.start() < effStart[k] || t >= b.end()) continue;
              const float base = effector_base(k, t);
              effStart[k] = b.start();
              effValue[k] = base + (s.effectors[k] - base) * w;
            }
            const std::optional<float> axes[3] = {s.headYaw, s.headPitch, s.headRoll};
            for (int k = 0; k < 3; ++k) {
              if (!axes[k] || b.start() < headStart[k]) continue;
              headStart[k] = b.start();
              headValue[k] = *axes[k];
              headWeight[k] = w;
            }
            std::optional<Vec3f> clipGaze;
            if (s.gaze) clipGaze = s.gaze->position ? s.gaze->position : find_target(s.gaze->target);
            const EyeOverride eyes{s.eyes, w, clipGaze};
            if (eyes.any() && b.start() >= eyeStart) {
              // The recorded eyes themselves, over what the oculomotor system makes of the
              // gaze keys (it still plans from them, so the eyes carry on after the clip).
              eyeStart = b.start();
              out.eyeOverride = eyes;
            }
            if (s.gaze && b.start() >= gazeStart) {
              const std::optional<Vec3f>& p = clipGaze;
              if (p) {
                gazeStart = b.start();
                gaze = GazeRequest{*p, s.gaze->target, GazeInfluence::Eyes, 0.0f, "", b.start(),
                                   b.start()};
              }
            }
            break;
          }
          case BehaviourType::Gaze: {
            if (b.start() >= eyeSettingsStart &&
                (!std::isnan(e.blinkRate) || !std::isnan(e.fixation) || !std::isnan(e.eyeSpeed))) {
              eyeSettingsStart = b.start();
              if (!std::isnan(e.blinkRate)) eyeBlink = e.blinkRate;
              if (!std::isnan(e.fixation)) eyeFixation = e.fixation;
              if (!std::isnan(e.eyeSpeed)) eyeSpeedNow = e.eyeSpeed;
            }
            // A gaze holds its target until relax; then the persistent gaze takes over again.
            const double relax = b.sync("relax").value_or(b.end());
            if (t < relax && b.start() >= gazeStart) {
              if (auto p = find_target(e.target)) {
                gazeStart = b.start();
                gaze = GazeRequest{*p, e.target, e.influence, e.offsetAngle, e.offsetDirection,
                                   b.start(), b.sync("ready").value_or(b.start())};
              }
            }
            break;
          }
          case BehaviourType::Head:
            out.headGestures.push_back(e.head);
            break;
          default: break;
        }
      }
    }
    for (int au = 1; au <= kMaxActionUnit; ++au) {
      const float l = reqL[au] >= 0 ? reqL[au] : auLeft[au].value(t);
      const float r = reqR[au] >= 0 ? reqR[au] : auRight[au].value(t);
      out.actionUnits.left[au] = std::clamp(l, 0.0f, 1.0f);
      out.actionUnits.right[au] = std::clamp(r, 0.0f, 1.0f);
    }
    speak(t, out.actionUnits);
    out.sympathetic = std::clamp(reqS >= 0 ? reqS : sympathetic.value(t), 0.0f, 100.0f);
    out.parasympathetic = std::clamp(reqP >= 0 ? reqP : parasympathetic.value(t), 0.0f, 100.0f);
    out.luminance = light;
    out.tearFrequency = tears;
    out.tearSide = tearSideNow;
    // Only a release in progress needs the tone-driven values.
    const bool releasing = std::any_of(effector.begin(), effector.end(),
                                       [](const Ramp& r) { return r.set && r.release; });
    const Effectors toneDriven = releasing ? tone_driven(out) : Effectors{};
    for (int i = 0; i < kEffectorCount; ++i) {
      Ramp& r = effector[i];
      if (r.set && r.release) {
        // A release follows the tone-driven value; at its end the override is gone.
        if (t >= r.end) r = Ramp{};
        else r.to = toneDriven[static_cast<Effector>(i)];
      }
      const float held = held_effector(i, t);
      if (effStart[i] > -kInfinity && (std::isnan(held) || effStart[i] >= r.start)) out.effectorOverride[i] = effValue[i];
      else out.effectorOverride[i] = held;
    }
    if (gazeShift && (!gaze || gazeShift->start >= gazeStart)) out.gaze = gazeShift;
    else out.gaze = gaze;
    out.headDirection = {headYaw.value(t), headPitch.value(t), headRoll.value(t)};
    float* axes[3] = {&out.headDirection.yaw, &out.headDirection.pitch, &out.headDirection.roll};
    for (int k = 0; k < 3; ++k)
      if (headStart[k] > -kInfinity) *axes[k] += (headValue[k] - *axes[k]) * headWeight[k];
    out.blinkRatePerMinute = eyeBlink;
    out.fixationPercentage = eyeFixation;
    out.eyeSpeed = eyeSpeedNow;
  }

  // The mouth of the speech running at t, merged into the combined AUs by the blending rule
  // of docs/SPEECH.md (speech owns the articulators, AU10/AU20 by max, corners attenuated
  // while the lips close). From kActivityRamp before its start (the lips anticipate the first
  // sound, e.g. close before an initial /b/) once its block runs, to its end; an interrupted
  // speech (REPLACE) is gone and its mouth with it. Overlapping speeches blend in start order.
  void speak(double t, ActionUnits& aus) const {
    std::vector<const TimedBehaviour*> running;
    for (const auto& rb : blocks) {
      if (!rb.started) continue;
      for (std::size_t i = 0; i < rb.tb.behaviours.size(); ++i) {
        const TimedBehaviour& b = rb.tb.behaviours[i];
        if (b.utterance && t >= b.start() - speech::kActivityRamp && t <= b.end())
          running.push_back(&b);
      }
    }
    std::stable_sort(running.begin(), running.end(),
                     [](const TimedBehaviour* a, const TimedBehaviour* b) {
                       return a->start() < b->start();
                     });
    for (const TimedBehaviour* b : running)
      speech::blend_mouth(aus, speech::sample_mouth(*b->utterance, t - b->start()));
  }

  std::vector<SpeechAudio> speech_audio() const {
    std::vector<SpeechAudio> out;
    for (const auto& rb : blocks)
      for (const auto& b : rb.tb.behaviours)
        if (b.utterance) out.push_back({rb.client, rb.tb.id, b.id(), b.start(), b.utterance});
    std::stable_sort(out.begin(), out.end(), [](const SpeechAudio& a, const SpeechAudio& b) {
      return a.start < b.start;
    });
    return out;
  }

  // Clip time of a vg:animation at global time t: the clip plays `repeat` times at its speed,
  // then holds its last key until the behaviour ends.
  static double clip_time(const TimedBehaviour& b, double t) {
    const AnimationRequest& req = *b.animation;
    const double length = req.clip->duration();
    const double period = length / req.speed;  // timeline seconds of one play
    const double elapsed = std::max(0.0, t - b.start());
    if (period <= 0.0 || elapsed >= period * b.repeat) return length;
    return std::fmod(elapsed, period) * req.speed;
  }

  void step(double at) {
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

  double next_event_time() const {
    double best = kInfinity;
    for (const auto& b : blocks)
      if (b.next < b.events.size()) best = std::min(best, b.events[b.next].time);
    return best;
  }
};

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
