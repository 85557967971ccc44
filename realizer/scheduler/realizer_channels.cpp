// The Realizer's channels: what a behaviour does to them as it starts, and every channel
// evaluated at t.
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
#include <array>
#include <cmath>
#include <iterator>
#include <optional>
#include <vector>

#include "realizer_detail.h"
#include "vagus/bml/ast.h"
#include "vagus/channel_targets.h"
#include "vagus/clip.h"
#include "vagus/face_state.h"
#include "vagus/oculomotor.h"
#include "vagus/physiology.h"
#include "vagus/realizer.h"
#include "vagus/scheduler.h"
#include "vagus/speech.h"

namespace vagus {

namespace {

using bml::BehaviourType;
using realizer_detail::Effect;
using realizer_detail::kInfinity;

// Clip time of a vg:animation at global time t: the clip plays `repeat` times at its speed,
// then holds its last key until the behaviour ends.
double clip_time(const TimedBehaviour& b, double t) {
  const AnimationRequest& req = *b.animation;
  const double length = req.clip->duration();
  const double period = length / req.speed;  // timeline seconds of one play
  const double elapsed = std::max(0.0, t - b.start());
  if (period <= 0.0 || elapsed >= period * b.repeat) return length;
  return std::fmod(elapsed, period) * req.speed;
}

}  // namespace

void Realizer::Impl::begin_behaviour(RunBlock& rb, int i, double t) {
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

std::vector<realizer_detail::Ramp*> Realizer::Impl::all_ramps() {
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
float Realizer::Impl::held_effector(int k, double t) const {
  const Ramp& r = effector[static_cast<std::size_t>(k)];
  if (!r.set || (r.release && t >= r.end)) return kNoOverride;
  return r.value(t);
}

// What a behaviour on effector k starts from: the held value, else the current one.
float Realizer::Impl::effector_base(int k, double t) const {
  const float held = held_effector(k, t);
  return std::isnan(held) ? state.effectors[static_cast<Effector>(k)] : held;
}

// The effectors as physiology drives them from the tones, light and tears when nothing
// overrides them (its synergy model and pupil formula). The pupil's light term is taken at
// its steady state for the luminance: exact once the light reflex has settled.
Effectors Realizer::Impl::tone_driven(const ChannelTargets& c) const {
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

void Realizer::Impl::evaluate(double t, ChannelTargets& out) {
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
void Realizer::Impl::speak(double t, ActionUnits& aus) const {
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

std::vector<SpeechAudio> Realizer::Impl::speech_audio() const {
  std::vector<SpeechAudio> out;
  for (const auto& rb : blocks)
    for (const auto& b : rb.tb.behaviours)
      if (b.utterance) out.push_back({rb.client, rb.tb.id, b.id(), b.start(), b.utterance});
  std::stable_sort(out.begin(), out.end(), [](const SpeechAudio& a, const SpeechAudio& b) {
    return a.start < b.start;
  });
  return out;
}

}  // namespace vagus
