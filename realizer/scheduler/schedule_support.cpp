// The support check: what a timed behaviour can show on this character. A behaviour that
// cannot is kept on the timeline (timed, with feedback) and marked unsupported, with a
// BEHAVIOR_TYPE_NOT_SUPPORTED or CANNOT_CREATE_BEHAVIOR warning; a face bundle or emotion that
// can is evaluated here, once, for the realizer to play.
#include <algorithm>
#include <cstdlib>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "schedule_detail.h"
#include "vagus/bml/ast.h"
#include "vagus/bml/warning.h"
#include "vagus/expressions.h"
#include "vagus/face_state.h"
#include "vagus/scheduler.h"

namespace vagus::schedule_detail {

using bml::BehaviourType;
using bml::Warning;
using bml::WarningType;

void check_support(TimedBehaviour& b, const std::string& blockId, const ScheduleContext& ctx,
                   const Resources& res, std::vector<Warning>& warnings) {
  const std::string id = blockId + ":" + b.id();
  const auto& a = b.source.attributes;
  auto attr = [&](const char* k) -> std::string {
    auto it = a.find(k);
    return it == a.end() ? std::string() : it->second;
  };
  const char* name = bml::behaviour_type_name(b.source.type);
  switch (b.source.type) {
    case BehaviourType::Gesture:
    case BehaviourType::Pointing:
    case BehaviourType::Posture:
    case BehaviourType::PostureShift:
    case BehaviourType::Locomotion:
      if (ctx.headOnly) {
        b.supported = false;
        warnings.push_back({id, WarningType::BehaviourTypeNotSupported,
                            std::string(name) + " needs a body; the character has only a head "
                            "(timed, no motion)"});
      }
      break;
    case BehaviourType::Gaze:
    case BehaviourType::GazeShift: {
      const std::string inf = attr("influence");
      if (ctx.headOnly && (inf == "SHOULDER" || inf == "WAIST" || inf == "WHOLE")) {
        warnings.push_back({id, WarningType::BehaviourTypeNotSupported,
                            "gaze influence " + inf + " realized with eyes, head and neck only"});
      }
      break;
    }
    case BehaviourType::Appraisal:
      // The anchor of its expansion: its own feedback, no effect of its own.
      if (!res.appraisal) {
        b.supported = false;
        warnings.push_back({id, WarningType::CannotCreateBehaviour,
                            res.appraisalProblem + " (timed, no effect)"});
      }
      break;
    case BehaviourType::Animation:
      if (!b.animation) b.supported = false;  // answered when the clip was looked up
      break;
    case BehaviourType::FaceLexeme:
    case BehaviourType::Face:
    case BehaviourType::FaceShift: {
      const std::string lex = attr("lexeme");
      if (lex.size() > 3 && lex.compare(0, 3, "VG:") == 0) {
        // A bundle of the expression library played as a face lexeme.
        std::string reason;
        const ExpressionBundle* bundle = res.expressions->find(lex.substr(3), &reason);
        if (!bundle) {
          b.supported = false;
          warnings.push_back(
              {id, WarningType::CannotCreateBehaviour, reason + " (timed, no effect)"});
        } else {
          const float amount = std::clamp(
              a.count("amount") ? std::strtof(attr("amount").c_str(), nullptr) : 0.5f, 0.0f, 1.0f);
          b.expression = evaluate_bundle(*bundle, amount, AnsMode::None);
        }
      } else if (!lex.empty() && lexeme_action_units(lex).empty()) {
        b.supported = false;
        warnings.push_back({id, WarningType::CannotCreateBehaviour,
                            "unknown lexeme '" + lex + "' (timed, no effect)"});
      } else if (lex.empty() && attr("au").empty()) {
        b.supported = false;
        warnings.push_back({id, WarningType::CannotCreateBehaviour,
                            std::string(name) + " without lexeme or au (timed, no effect)"});
      }
      break;
    }
    case BehaviourType::Emotion: {
      std::vector<Warning> found;
      std::optional<EmotionRequest> request = resolve_emotion(b.source, *res.expressions, found);
      for (auto& w : found) {
        w.id = blockId + ":" + w.id;
        if (!request) w.description += " (timed, no effect)";
        warnings.push_back(std::move(w));
      }
      if (request) b.expression = std::move(request->value);
      else b.supported = false;
      break;
    }
    case BehaviourType::Head: {
      const std::string lex = attr("lexeme");
      if (lex != "NOD" && lex != "SHAKE" && lex != "TILT") {
        b.supported = false;
        warnings.push_back({id, WarningType::CannotCreateBehaviour,
                            "unknown head lexeme '" + lex + "' (timed, no motion)"});
      }
      break;
    }
    case BehaviourType::Effector:
    case BehaviourType::EffectorShift: {
      const std::string n = attr("name");
      bool known = false;
      for (const char* e : kEffectorNames) known = known || n == e;
      if (!known) {
        b.supported = false;
        warnings.push_back({id, WarningType::CannotCreateBehaviour,
                            "unknown effector '" + n + "' (timed, no effect)"});
      }
      break;
    }
    default: break;
  }
}

}  // namespace vagus::schedule_detail
