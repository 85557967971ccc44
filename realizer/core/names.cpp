// The standard's spellings of warning types and behaviour element names.
#include "vagus/bml/ast.h"
#include "vagus/bml/warning.h"

namespace vagus::bml {

const char* warning_type_name(WarningType type) {
  switch (type) {
    case WarningType::ParsingFailure: return "PARSING_FAILURE";
    case WarningType::NoSuchTarget: return "NO_SUCH_TARGET";
    case WarningType::ImpossibleToSchedule: return "IMPOSSIBLE_TO_SCHEDULE";
    case WarningType::BehaviourTypeNotSupported: return "BEHAVIOR_TYPE_NOT_SUPPORTED";
    case WarningType::CustomBehaviourNotSupported: return "CUSTOM_BEHAVIOUR_NOT_SUPPORTED";
    case WarningType::CustomAttributeNotSupported: return "CUSTOM_ATTRIBUTE_NOT_SUPPORTED";
    case WarningType::CannotCreateBehaviour: return "CANNOT_CREATE_BEHAVIOR";
  }
  return "PARSING_FAILURE";
}

const char* behaviour_type_name(BehaviourType type) {
  switch (type) {
    case BehaviourType::Face: return "face";
    case BehaviourType::FaceLexeme: return "faceLexeme";
    case BehaviourType::FaceShift: return "faceShift";
    case BehaviourType::FaceFacs: return "faceFacs";
    case BehaviourType::Gaze: return "gaze";
    case BehaviourType::GazeShift: return "gazeShift";
    case BehaviourType::Head: return "head";
    case BehaviourType::HeadDirectionShift: return "headDirectionShift";
    case BehaviourType::Posture: return "posture";
    case BehaviourType::PostureShift: return "postureShift";
    case BehaviourType::Gesture: return "gesture";
    case BehaviourType::Pointing: return "pointing";
    case BehaviourType::Speech: return "speech";
    case BehaviourType::Wait: return "wait";
    case BehaviourType::Locomotion: return "locomotion";
    case BehaviourType::Ans: return "ans";
    case BehaviourType::AnsShift: return "ansShift";
    case BehaviourType::Effector: return "effector";
    case BehaviourType::EffectorShift: return "effectorShift";
    case BehaviourType::Tears: return "tears";
    case BehaviourType::Emotion: return "emotion";
    case BehaviourType::Light: return "light";
    case BehaviourType::Appraisal: return "appraisal";
    case BehaviourType::Animation: return "animation";
    case BehaviourType::Target: return "target";
    case BehaviourType::LightShift: return "lightShift";
    case BehaviourType::TearsShift: return "tearsShift";
  }
  return "wait";
}

}  // namespace vagus::bml
