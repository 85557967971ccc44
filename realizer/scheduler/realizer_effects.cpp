// What each behaviour does to the channels, read from its attributes once when its block is
// compiled: AUs at their weights, tones, effector, tears, light, gaze and head settings.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "realizer_detail.h"
#include "vagus/bml/ast.h"
#include "vagus/channel_targets.h"
#include "vagus/expressions.h"
#include "vagus/face_state.h"
#include "vagus/oculomotor.h"
#include "vagus/scheduler.h"

namespace vagus::realizer_detail {

namespace {

using bml::BehaviourType;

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

// A bundle's AUs (one entry per side where the sides differ) and, when it has them, tones.
void add_expression(Effect& e, const ExpressionValue& v) {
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

}  // namespace

Effect effect_of(const TimedBehaviour& tb) {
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

}  // namespace vagus::realizer_detail
