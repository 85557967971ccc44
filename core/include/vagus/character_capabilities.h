// CharacterCapabilities: what the loaded character's rig can show, as the realizer sees it.
//
// The realizer knows no renderer; whoever loads the character (vagusd, vagus-render) fills this
// from its AU rig (vagus::character_capabilities in vagus/character_pack.h) and gives it to
// RealizerOptions::capabilities. A block whose behaviours ask for something the character
// cannot show gets one warningFeedback naming what is missing; the rest of the block plays.
// Plain data.
#pragma once

#include <array>
#include <string>

#include "vagus/face_state.h"

namespace vagus {

struct CharacterCapabilities {
  std::string character;  // the character's name, for the warning ("character 'X' lacks ...")
  // Per Action Unit number: the rig reaches at least one morph target, joint, head or eye
  // rotation for it on this character.
  std::array<bool, kActionUnitSlots> drives{};
  // The FACS name of each AU the mapping knows ("Nose wrinkler"); empty where it names none.
  std::array<std::string, kActionUnitSlots> names{};
  bool hasEyes = false;        // fitted eyeballs: gaze turns something
  bool hasHeadMotion = false;  // the head pose turns the head (head gestures, gaze influence)

  bool drives_au(int au) const { return au > 0 && au <= kMaxActionUnit && drives[au]; }
};

}  // namespace vagus
