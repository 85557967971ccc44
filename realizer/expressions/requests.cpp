// vg:emotion and vg:animation attributes, checked against the bundle and clip libraries.
#include <algorithm>
#include <charconv>
#include <cmath>

#include "json_support.h"
#include "vagus/clip.h"
#include "vagus/expressions.h"

namespace vagus {
namespace {

std::string shortest(double v) {
  char buffer[64];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);
  return std::string(buffer, r.ptr);
}

// The attribute as a number in lo..hi: absent -> fallback; malformed -> fallback with a
// warning; outside -> clamped with a warning.
double number_attribute(const bml::Behaviour& b, const std::string& name, double lo, double hi,
                        double fallback, std::vector<bml::Warning>& warnings) {
  const auto it = b.attributes.find(name);
  if (it == b.attributes.end()) return fallback;
  const std::string& text = it->second;
  double v = 0.0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v)) {
    warnings.push_back({b.id, bml::WarningType::ParsingFailure,
                        name + "=\"" + text + "\" is not a number; using " + shortest(fallback)});
    return fallback;
  }
  if (v < lo || v > hi) {
    const double c = std::clamp(v, lo, hi);
    warnings.push_back({b.id, bml::WarningType::ParsingFailure,
                        name + "=" + text + " outside " + shortest(lo) + " .. " + shortest(hi) +
                            ", clamped to " + shortest(c)});
    return c;
  }
  return v;
}

}  // namespace

std::optional<EmotionRequest> resolve_emotion(const bml::Behaviour& emotion,
                                              const ExpressionLibrary& library,
                                              std::vector<bml::Warning>& warnings) {
  const auto name = emotion.attributes.find("name");
  if (name == emotion.attributes.end() || name->second.empty()) {
    warnings.push_back({emotion.id, bml::WarningType::CannotCreateBehaviour,
                        "vg:emotion needs a name (" + [&] {
                          std::string known;
                          for (const auto& n : library.names()) known += (known.empty() ? "" : ", ") + n;
                          return known;
                        }() + ")"});
    return std::nullopt;
  }
  std::string reason;
  const ExpressionBundle* bundle = library.find(name->second, &reason);
  if (bundle == nullptr) {
    warnings.push_back({emotion.id, bml::WarningType::CannotCreateBehaviour, reason});
    return std::nullopt;
  }
  EmotionRequest request;
  request.bundle = bundle;
  request.amount = static_cast<float>(number_attribute(emotion, "amount", 0.0, 1.0, 1.0, warnings));
  if (const auto ans = emotion.attributes.find("ans"); ans != emotion.attributes.end()) {
    if (const auto mode = parse_ans_mode(ans->second)) {
      request.ans = *mode;
    } else {
      warnings.push_back({emotion.id, bml::WarningType::ParsingFailure,
                          "ans=\"" + ans->second +
                              "\" is not consistent, inconsistent or none; using consistent"});
    }
  }
  request.value = evaluate_bundle(*bundle, request.amount, request.ans);
  return request;
}

std::optional<AnimationRequest> resolve_animation(const bml::Behaviour& animation,
                                                  const ClipLibrary& library,
                                                  std::vector<bml::Warning>& warnings) {
  const auto name = animation.attributes.find("name");
  std::string reason;
  const Clip* clip = nullptr;
  if (name == animation.attributes.end() || name->second.empty()) {
    reason = "vg:animation needs the name of a clip";
  } else {
    clip = library.find(name->second, &reason);
  }
  if (clip == nullptr) {
    warnings.push_back({animation.id, bml::WarningType::CannotCreateBehaviour, reason});
    return std::nullopt;
  }
  AnimationRequest request;
  request.clip = clip;
  request.speed = number_attribute(animation, "speed", kMinAnimationSpeed, kMaxAnimationSpeed,
                                   1.0, warnings);
  request.amount =
      static_cast<float>(number_attribute(animation, "amount", 0.0, 1.0, 1.0, warnings));
  request.duration = clip->duration() / request.speed;
  return request;
}

}  // namespace vagus
