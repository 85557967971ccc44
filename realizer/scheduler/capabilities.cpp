// What a block asks of the character that its rig cannot show: one warning per block, so that a
// user whose avatar lacks a shape learns it once, by name, and the rest of the block plays.
#include <algorithm>
#include <cctype>
#include <optional>
#include <string>

#include "realizer_detail.h"

namespace vagus::realizer_detail {

namespace {

using bml::BehaviourType;

std::string lower_first(std::string s) {
  if (!s.empty()) s[0] = static_cast<char>(std::tolower(static_cast<unsigned char>(s[0])));
  return s;
}

}  // namespace

std::optional<bml::Warning> missing_capabilities(const RunBlock& rb,
                                                 const CharacterCapabilities& caps) {
  // Indexed by AU number (kActionUnitSlots entries), so the list below is bounded by it.
  std::array<bool, kActionUnitSlots> lacking{};
  bool gazeWithoutEyes = false, headWithoutMotion = false;
  for (std::size_t i = 0; i < rb.tb.behaviours.size() && i < rb.effects.size(); ++i) {
    const TimedBehaviour& b = rb.tb.behaviours[i];
    if (!b.supported) continue;  // already answered with its own warning
    const Effect& e = rb.effects[i];
    for (const AuActivation& a : e.actionUnits)
      if (a.au > 0 && a.au <= kMaxActionUnit && a.weight > 0.0f && !caps.drives[a.au])
        lacking[a.au] = true;
    switch (b.source.type) {
      case BehaviourType::Gaze:
      case BehaviourType::GazeShift:
        if (!caps.hasEyes) gazeWithoutEyes = true;
        if (!caps.hasHeadMotion && e.influence != GazeInfluence::Eyes) headWithoutMotion = true;
        break;
      case BehaviourType::Head:
      case BehaviourType::HeadDirectionShift:
        if (!caps.hasHeadMotion) headWithoutMotion = true;
        break;
      default: break;
    }
  }
  std::string aus;
  for (int au = 1; au <= kMaxActionUnit; ++au) {
    if (!lacking[au]) continue;
    aus += aus.empty() ? "" : ", ";
    aus += "AU " + std::to_string(au);
    if (!caps.names[au].empty()) aus += " (" + lower_first(caps.names[au]) + ")";
  }
  if (aus.empty() && !gazeWithoutEyes && !headWithoutMotion) return std::nullopt;
  std::string text = "character '" + caps.character + "'";
  text += aus.empty() ? ":" : " lacks " + aus;
  std::string sep = aus.empty() ? " " : "; ";
  if (gazeWithoutEyes) {
    text += sep + "gaze: no eyes";
    sep = "; ";
  }
  if (headWithoutMotion) text += sep + "head motion: no movable head";
  text += " (the rest of the block plays)";
  return bml::Warning{rb.tb.id, bml::WarningType::BehaviourTypeNotSupported, std::move(text)};
}

}  // namespace vagus::realizer_detail
