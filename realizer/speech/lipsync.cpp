// Coarticulation (Cohen-Massaro dominance blending) and the speech/expression blending rule.
#include <algorithm>
#include <cmath>

#include "vagus/speech.h"

namespace vagus::speech {
namespace {

// Shortest half-duration a dominance function is scaled by: keeps 1-frame phonemes from
// becoming needle-thin pulls that the eye would read as a snap.
constexpr double kMinHalfDuration = 0.03;

double smoothstep(double edge0, double edge1, double x) {
  if (edge1 <= edge0) return x >= edge1 ? 1.0 : 0.0;
  const double u = std::clamp((x - edge0) / (edge1 - edge0), 0.0, 1.0);
  return u * u * (3.0 - 2.0 * u);
}

bool is_pause(const TimedPhoneme& p) { return p.viseme == Viseme::sil; }

// Fraction of the mouth speech owns at t: 1 from the first to the last speech sound, with
// kActivityRamp smoothstep ramps outside them (so the mouth never snaps into speech).
double activity_at(const SpeechUtterance& u, double t) {
  const auto& ph = u.phonemes;
  const auto first = std::find_if(ph.begin(), ph.end(), [](const TimedPhoneme& p) { return !is_pause(p); });
  if (first == ph.end()) return 0.0;
  const auto last = std::find_if(ph.rbegin(), ph.rend(), [](const TimedPhoneme& p) { return !is_pause(p); });
  if (t < first->start) return smoothstep(first->start - kActivityRamp, first->start, t);
  if (t > last->end) return 1.0 - smoothstep(last->end, last->end + kActivityRamp, t);
  return 1.0;
}

// sum_i D_i(t) * target_i / sum_i D_i(t) over the phonemes within reach of t.
template <std::size_t N, typename TargetFn>
std::array<float, N> dominance_blend(const SpeechUtterance& u, double t, TargetFn target) {
  std::array<double, N> acc{};
  double total = 0.0;
  // Phonemes are sorted and non-overlapping: only those ending after t - reach and starting
  // before t + reach can pull (|t - centre| <= half + reach; half may be kMinHalfDuration).
  const double window = kDominanceReach + kMinHalfDuration;
  auto it = std::lower_bound(u.phonemes.begin(), u.phonemes.end(), t - window,
                             [](const TimedPhoneme& p, double x) { return p.end < x; });
  for (; it != u.phonemes.end() && it->start <= t + window; ++it) {
    const TimedPhoneme& p = *it;
    const double half = std::max(0.5 * (p.end - p.start), kMinHalfDuration);
    const double centre = 0.5 * (p.start + p.end);
    const double distance = std::abs(t - centre);
    if (distance > half + kDominanceReach) continue;
    const Dominance& d = viseme_dominance(p.viseme);
    const double theta = t < centre ? d.anticipation : d.carryover;
    const double w = d.magnitude * std::exp(-theta * distance / half);
    const std::array<float, N>& goal = target(p.viseme);
    for (std::size_t k = 0; k < N; ++k) acc[k] += w * goal[k];
    total += w;
  }
  std::array<float, N> out{};
  if (total <= 0.0) return out;
  for (std::size_t k = 0; k < N; ++k) out[k] = static_cast<float>(acc[k] / total);
  return out;
}

// Articulator inertia: the dominance blend is low-passed with a Gaussian of kInertia seconds
// (evaluated on kInertiaTaps taps over +-3 sigma), so that sample_mouth stays a pure function
// of t yet its rate of change is bounded by about 0.4 * swing / kInertia per second.
template <std::size_t N, typename TargetFn>
std::array<float, N> smoothed_blend(const SpeechUtterance& u, double t, TargetFn target) {
  constexpr int kInertiaTaps = 9;
  std::array<double, N> acc{};
  double total = 0.0;
  for (int k = 0; k < kInertiaTaps; ++k) {
    const double x = -3.0 + 6.0 * k / (kInertiaTaps - 1);  // in sigmas
    const double w = std::exp(-0.5 * x * x);
    const std::array<float, N> v = dominance_blend<N>(u, t + x * kInertia, target);
    for (std::size_t i = 0; i < N; ++i) acc[i] += w * v[i];
    total += w;
  }
  std::array<float, N> out{};
  for (std::size_t i = 0; i < N; ++i) out[i] = static_cast<float>(acc[i] / total);
  return out;
}

int mouth_index(int actionUnit) {
  for (int k = 0; k < kMouthAuCount; ++k) {
    if (kMouthActionUnits[static_cast<std::size_t>(k)] == actionUnit) return k;
  }
  return -1;
}

}  // namespace

float MouthPose::au(int actionUnit) const {
  const int k = mouth_index(actionUnit);
  return k < 0 ? 0.0f : weights[static_cast<std::size_t>(k)];
}

MouthPose sample_mouth(const SpeechUtterance& utterance, double t) {
  MouthPose pose;
  if (!std::isfinite(t)) return pose;
  const double activity = activity_at(utterance, t);
  if (activity <= 0.0) return pose;
  pose.weights = smoothed_blend<kMouthAuCount>(utterance, t, viseme_action_units);
  for (float& w : pose.weights) w = std::clamp(static_cast<float>(w * activity), 0.0f, 1.0f);
  pose.activity = static_cast<float>(activity);
  // Closure relative to the bilabial target's AU24, so a full PP reads as 1.
  const float pressTarget = viseme_action_units(Viseme::PP)[6];
  pose.lipClosure = std::clamp(pose.au(24) / pressTarget, 0.0f, 1.0f);
  return pose;
}

ArkitWeights sample_mouth_arkit(const SpeechUtterance& utterance, double t) {
  ArkitWeights out{};
  if (!std::isfinite(t)) return out;
  const double activity = activity_at(utterance, t);
  if (activity <= 0.0) return out;
  out = smoothed_blend<kArkitMouthShapeCount>(utterance, t, viseme_arkit_weights);
  for (float& w : out) w = std::clamp(static_cast<float>(w * activity), 0.0f, 1.0f);
  return out;
}

void blend_mouth(ActionUnits& face, const MouthPose& mouth) {
  const float a = std::clamp(mouth.activity, 0.0f, 1.0f);
  if (a <= 0.0f) return;
  auto each_side = [&](int au, auto&& fn) {
    face.left[static_cast<std::size_t>(au)] = fn(face.left[static_cast<std::size_t>(au)]);
    face.right[static_cast<std::size_t>(au)] = fn(face.right[static_cast<std::size_t>(au)]);
  };
  // Speech-owned channels: the articulators must follow the phonemes to stay intelligible.
  for (int au : {16, 18, 22, 23, 24, 25, 26, 27}) {
    const float s = mouth.au(au);
    each_side(au, [&](float e) { return e + (s - e) * a; });
  }
  // Shared channels: expressive in their own right, so the stronger of the two wins.
  for (int au : {10, 20}) {
    const float s = mouth.au(au);
    each_side(au, [&](float e) { return std::max(e, s); });
  }
  // Lip-corner pull fights bilabial closure (zygomaticus vs orbicularis oris): attenuate it
  // while the lips close, so a smiling speaker still seals /p b m/.
  const float keep = 1.0f - kCornerAttenuation * std::clamp(mouth.lipClosure, 0.0f, 1.0f) * a;
  for (int au : {12, 13, 14, 15}) {
    each_side(au, [&](float e) { return e * keep; });
  }
}

}  // namespace vagus::speech
