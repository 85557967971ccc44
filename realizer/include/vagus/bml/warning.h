// BML 1.0 warningFeedback types and the warning record shared by parser and scheduler.
#pragma once

#include <string>

namespace vagus::bml {

enum class WarningType {
  ParsingFailure,
  NoSuchTarget,
  ImpossibleToSchedule,
  BehaviourTypeNotSupported,
  CustomBehaviourNotSupported,
  CustomAttributeNotSupported,
  CannotCreateBehaviour,
};

// The standard's spelling: "PARSING_FAILURE", "NO_SUCH_TARGET", ...
const char* warning_type_name(WarningType type);

struct Warning {
  std::string id;  // "bml1" for the block, "bml1:beh1" for a behaviour (block id may be empty)
  WarningType type = WarningType::ParsingFailure;
  std::string description;  // human readable
};

}  // namespace vagus::bml
