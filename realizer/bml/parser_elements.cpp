// The parser's elements: the children of <bml> and <required>, each behaviour element with
// its attributes checked against the vocabulary (vocabulary.cpp), the block's ids, and the
// content of <posture> and <postureShift>.
#include <pugixml.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "lexical.h"
#include "parser_detail.h"
#include "vagus/bml/ast.h"
#include "vocabulary.h"

namespace vagus::bml::detail {

namespace {

std::string join(std::span<const std::string_view> names, std::string_view separator = ", ") {
  std::string out;
  for (std::string_view name : names) {
    if (!out.empty()) out += separator;
    out += name;
  }
  return out;
}

}  // namespace

// Checks one attribute value against its spec. Returns the normalised value, or nullopt
// (with a warning) when it cannot be used.
std::optional<std::string> Parser::check_value(const voc::AttributeSpec& spec, std::string_view raw,
                                               const std::string& label, const std::string& id,
                                               int line) {
  const std::string_view text = trim(raw);
  // Messages are built only when needed: this runs for every attribute of every behaviour.
  auto what = [&] {
    return spec.name.empty() ? label
                             : std::string(spec.name) + "=" + quoted(text) + " of " + label;
  };
  auto bad = [&](const std::string& why) -> std::optional<std::string> {
    warn(WarningType::ParsingFailure, id, line,
         what() + " " + why + (spec.required ? ": behaviour skipped" : ": ignored"));
    return std::nullopt;
  };
  auto range = [&] {
    return lexical::format_number(spec.min) + ".." + lexical::format_number(spec.max);
  };

  switch (spec.kind) {
    case voc::ValueKind::Number:
    case voc::ValueKind::Integer: {
      for (std::string_view word : spec.words) {
        if (lexical::iequals(word, text)) return std::string(word);
      }
      const std::optional<double> number = lexical::parse_number(text);
      if (!number) {
        return bad(spec.words.empty() ? "is not a number"
                                      : "is not a number or one of " + join(spec.words));
      }
      double value = *number;
      if (spec.kind == voc::ValueKind::Integer && value != std::floor(value)) {
        return bad("is not a whole number");
      }
      if (value < spec.min || value > spec.max) {
        if (!spec.clamp) return bad("is outside " + range());
        value = std::clamp(value, spec.min, spec.max);
        warn(WarningType::ParsingFailure, id, line,
             what() + " is outside " + range() + ": clamped to " +
                 lexical::format_number(value));
        return lexical::format_number(value);
      }
      return spec.kind == voc::ValueKind::Integer ? lexical::format_number(value)
                                                  : std::string(text);
    }
    case voc::ValueKind::Enum:
      for (std::string_view value : spec.values) {
        if (lexical::iequals(value, text)) return std::string(value);
      }
      return bad("is not one of " + join(spec.values));
    case voc::ValueKind::Lexeme:
      if (text.empty()) return bad("is empty");
      // "vg:NAME" names an expression bundle (faceLexeme playing a vg:emotion bundle).
      if (text.size() > 3 && lexical::iequals(text.substr(0, 3), "vg:") &&
          lexical::is_identifier(text.substr(3))) {
        return lexical::to_upper(text);
      }
      if (!lexical::is_identifier(text)) return bad("is not a lexeme name");
      return lexical::to_upper(text);
    case voc::ValueKind::Text:
      if (text.empty()) return bad("is empty");
      return std::string(text);
    case voc::ValueKind::Vector3: {
      std::vector<std::string_view> parts;
      std::size_t i = 0;
      while (i < text.size()) {
        while (i < text.size() && lexical::is_space(text[i])) ++i;
        std::size_t j = i;
        while (j < text.size() && !lexical::is_space(text[j])) ++j;
        if (j > i) parts.push_back(text.substr(i, j - i));
        i = j;
      }
      if (parts.size() != 3) return bad("is not three numbers \"x y z\"");
      std::string out;
      for (std::string_view part : parts) {
        const std::optional<double> number = lexical::parse_number(part);
        if (!number) return bad("is not three numbers \"x y z\"");
        if (!out.empty()) out += ' ';
        out += lexical::format_number(*number);
      }
      return out;
    }
  }
  return std::nullopt;
}

void Parser::parse_children(pugi::xml_node parent, bool required, int depth) {
  for (pugi::xml_node child : parent.children()) {
    switch (child.type()) {
      case pugi::node_element:
        parse_element(child, required, depth);
        break;
      case pugi::node_pcdata:
      case pugi::node_cdata:
        if (!trim(child.value()).empty()) {
          warn(WarningType::ParsingFailure, block_.id, line_of(child),
               "text outside any behaviour: ignored");
        }
        break;
      default:  // comments, processing instructions
        break;
    }
  }
}

void Parser::parse_element(pugi::xml_node element, bool required, int depth) {
  const QName name = split_name(element.name());
  const std::string label = "<" + std::string(element.name()) + ">";
  const int line = line_of(element);
  const std::string id = behaviour_id(trim(own_attribute(element, "id")));
  const std::optional<std::string_view> ns = namespace_of(element, name.prefix);
  if (!ns) {
    warn(WarningType::ParsingFailure, id, line,
         label + " has an undeclared namespace prefix: skipped");
    fail_required(required, label);
    return;
  }
  const NsClass kind = classify(*ns);
  const voc::BehaviourSpec* spec = nullptr;
  switch (kind) {
    case NsClass::Core:
      if (name.local == "required") {
        // Nested <required> adds nothing: everything inside is required already.
        if (depth >= kMaxNesting) {
          warn(WarningType::ParsingFailure, id, line,
               "<required> nested more than " + std::to_string(kMaxNesting) +
                   " deep: skipped");
          fail_required(true, label);
          return;
        }
        parse_children(element, /*required=*/true, depth + 1);
        return;
      }
      if (name.local == "constraint") {
        parse_constraint(element, required, *ns);
        return;
      }
      spec = voc::find_behaviour(voc::Namespace::Core, name.local);
      if (!spec) {
        // Vagus realizes every core behaviour type, so an unknown name in the core
        // namespace is not an unsupported behaviour (BEHAVIOR_TYPE_NOT_SUPPORTED) nor a
        // custom one (CUSTOM_BEHAVIOUR_NOT_SUPPORTED: that is for other namespaces): it is
        // not BML 1.0 at all, typically a misspelling, hence PARSING_FAILURE.
        warn(WarningType::ParsingFailure, id, line,
             label + " is not a BML 1.0 element: skipped");
        fail_required(required, label);
        return;
      }
      break;
    case NsClass::CoreExtensions:
      spec = voc::find_behaviour(voc::Namespace::CoreExtensions, name.local);
      break;
    case NsClass::Vagus:
      spec = voc::find_behaviour(voc::Namespace::Vagus, name.local);
      break;
    case NsClass::Foreign:
      break;
  }
  if (!spec) {
    warn(WarningType::CustomBehaviourNotSupported, id, line,
         label + " of namespace " + quoted(*ns) + " is not supported: skipped");
    fail_required(required, label);
    return;
  }
  parse_behaviour(element, *spec, required, *ns);
}

void Parser::parse_behaviour(pugi::xml_node element, const voc::BehaviourSpec& spec, bool required,
                             std::string_view ns) {
  const std::string label = "<" + std::string(element.name()) + ">";
  const int line = line_of(element);
  std::vector<Note> notes;
  const std::vector<OwnAttribute> attributes = own_attributes(element, ns, notes, true);
  auto find = [&](std::string_view local) -> std::optional<std::string_view> {
    for (const OwnAttribute& a : attributes) {
      if (!a.extension && a.local == local) return a.value;
    }
    return std::nullopt;
  };

  // vg:target may be named by id or by name alone.
  std::string id(trim(find("id").value_or("")));
  if (id.empty() && spec.type == BehaviourType::Target) id = trim(find("name").value_or(""));
  const std::string wid = behaviour_id(id);
  if (id.empty()) {
    warn(WarningType::ParsingFailure, wid, line, label + " has no id: skipped");
    fail_required(required, label);
    return;
  }
  if (!lexical::is_identifier(id)) {
    warn(WarningType::ParsingFailure, wid, line,
         label + " id " + quoted(id) + " is not a valid id (" + kIdRule + "): skipped");
    fail_required(required, label);
    return;
  }
  if (!claim_id(id, wid, line, label)) {
    fail_required(required, quoted(id));
    return;
  }
  for (Note& note : notes) warn(note.type, wid, line, std::move(note.text));
  if (++behaviours_seen_ > kMaxParsedBehaviours) {
    throw Refusal{"block has more than " + std::to_string(kMaxParsedBehaviours) +
                  " behaviours"};
  }

  Behaviour behaviour;
  behaviour.timing.reserve(attributes.size());
  behaviour.id = id;
  behaviour.type = spec.type;
  behaviour.element = std::string(spec.element);
  behaviour.required = required;
  behaviour.line = line;
  bool sound = true;

  std::set<std::string, std::less<>> speech_syncs;
  if (spec.type == BehaviourType::Speech) {
    sound = parse_speech(element, behaviour, speech_syncs, wid) && sound;
    speech_language(element, behaviour, wid);
  }

  std::set<std::string_view> refused;  // attributes given but unusable
  for (const OwnAttribute& a : attributes) {
    if (a.extension) {
      const std::string key = "vg:" + std::string(a.local);
      const voc::AttributeSpec* attribute = voc::find_attribute(spec, key);
      if (!attribute) {
        warn(WarningType::CustomAttributeNotSupported, wid, line,
             "attribute " + quoted(a.local) + " of namespace " + quoted(kVagusNamespace) +
                 " on " + label + " is not supported: ignored");
      } else if (std::optional<std::string> value =
                     check_value(*attribute, a.value, label, wid, line)) {
        behaviour.attributes[key] = std::move(*value);
      }
      continue;
    }
    if (a.local == "id") continue;
    if (voc::has_sync(spec, a.local) || speech_syncs.count(a.local) != 0) {
      std::string error;
      std::optional<TimeValue> value = parse_time_value(a.value, &error);
      if (!value) {
        warn(WarningType::ParsingFailure, wid, line,
             std::string(a.local) + "=" + quoted(a.value) + " of " + label + ": " + error +
                 ": behaviour skipped");
        sound = false;
        continue;
      }
      behaviour.timing.push_back({std::string(a.local), std::move(*value)});
      continue;
    }
    const voc::AttributeSpec* attribute = voc::find_attribute(spec, a.local);
    if (!attribute) {
      // Kept for completeness (the scheduler reads only what it knows), but reported,
      // because a dialect spelling such as stroke_start would otherwise pass unnoticed.
      behaviour.attributes[std::string(a.local)] = std::string(a.value);
      if (voc::is_standard_sync(a.local)) {
        warn(WarningType::CustomAttributeNotSupported, wid, line,
             quoted(a.local) + " is not a sync point of " + label + " (" +
                 join(spec.syncs) + "): ignored");
      } else {
        warn(WarningType::CustomAttributeNotSupported, wid, line,
             quoted(a.local) + " is not an attribute of " + label + ": ignored");
      }
      continue;
    }
    if (std::optional<std::string> value = check_value(*attribute, a.value, label, wid, line)) {
      behaviour.attributes[std::string(a.local)] = std::move(*value);
    } else {
      refused.insert(a.local);
      if (attribute->required) sound = false;
    }
  }

  for (const voc::AttributeSpec& attribute : spec.attributes) {
    if (!attribute.required || behaviour.attributes.count(std::string(attribute.name)) != 0 ||
        refused.count(attribute.name) != 0) {
      continue;
    }
    warn(WarningType::ParsingFailure, wid, line,
         label + " needs attribute " + quoted(attribute.name) + ": behaviour skipped");
    sound = false;
  }
  if (!spec.at_least_one.empty()) {
    const bool any = std::any_of(spec.at_least_one.begin(), spec.at_least_one.end(),
                                 [&](std::string_view name) {
                                   return behaviour.attributes.count(std::string(name)) != 0;
                                 });
    if (!any) {
      warn(WarningType::ParsingFailure, wid, line,
           label + " needs at least one of " + join(spec.at_least_one) +
               ": behaviour skipped");
      sound = false;
    }
  }
  if (spec.type == BehaviourType::Target && behaviour.attributes.count("name") == 0) {
    behaviour.attributes["name"] = id;
  }

  if (spec.type == BehaviourType::Posture || spec.type == BehaviourType::PostureShift) {
    sound = parse_posture(element, behaviour, wid, label) && sound;
  } else if (spec.type != BehaviourType::Speech) {
    check_no_children(element, wid, label);
  }

  if (!sound) {
    fail_required(required, quoted(id));
    return;
  }
  block_.behaviours.push_back(std::move(behaviour));
}

// Registers an id of the block; false (with a warning) when it is taken.
bool Parser::claim_id(const std::string& id, const std::string& wid, int line,
                      const std::string& label) {
  const auto [it, fresh] = ids_.emplace(id, line);
  if (fresh) return true;
  warn(WarningType::ParsingFailure, wid, line,
       label + " id " + quoted(id) + " is already used" +
           (it->second > 0 ? " at line " + std::to_string(it->second) : std::string()) +
           ": skipped");
  return false;
}

// Children of behaviours that have none in BML 1.0: <description> (alternative
// realizations in another language) is allowed and not used; extension elements of other
// namespaces are ignored silently, as the standard allows; stray core elements are reported.
void Parser::check_no_children(pugi::xml_node element, const std::string& wid,
                               const std::string& label) {
  for (pugi::xml_node child : element.children()) {
    if (child.type() != pugi::node_element) continue;
    if (is_core_child(child, "description") || !is_core_element(child)) continue;
    warn(WarningType::ParsingFailure, wid, line_of(child),
         "<" + std::string(child.name()) + "> inside " + label + " is not BML 1.0: ignored");
  }
}

// <stance type="STANDING"/> -> attributes["stance"]; <pose part="ARMS" lexeme="..."/> ->
// attributes["pose.ARMS"]. Posture needs at least one of them.
bool Parser::parse_posture(pugi::xml_node element, Behaviour& behaviour, const std::string& wid,
                           const std::string& label) {
  static constexpr voc::AttributeSpec kStance{"type", voc::ValueKind::Enum, true, 0, 0, true,
                                              {}};
  static constexpr voc::AttributeSpec kPart{"part", voc::ValueKind::Lexeme, true};
  static constexpr voc::AttributeSpec kLexeme{"lexeme", voc::ValueKind::Lexeme, true};
  bool any = false;
  for (pugi::xml_node child : element.children()) {
    if (child.type() != pugi::node_element) continue;
    const int line = line_of(child);
    if (is_core_child(child, "stance")) {
      if (behaviour.attributes.count("stance") != 0) {
        warn(WarningType::ParsingFailure, wid, line, label + " has a second <stance>: ignored");
        continue;
      }
      voc::AttributeSpec stance = kStance;
      stance.values = voc::stance_types();
      stance.required = false;  // a bad stance drops the stance, not the posture
      if (auto value = check_value(stance, own_attribute(child, "type"), "<stance>", wid, line)) {
        behaviour.attributes["stance"] = *value;
        any = true;
      }
    } else if (is_core_child(child, "pose")) {
      voc::AttributeSpec part = kPart, lexeme = kLexeme;
      part.required = lexeme.required = false;
      auto p = check_value(part, own_attribute(child, "part"), "<pose>", wid, line);
      auto l = p ? check_value(lexeme, own_attribute(child, "lexeme"), "<pose>", wid, line)
                 : std::nullopt;
      if (!p || !l) continue;
      const std::string key = "pose." + *p;
      if (behaviour.attributes.count(key) != 0) {
        warn(WarningType::ParsingFailure, wid, line,
             label + " has a second <pose> for part " + quoted(*p) + ": ignored");
        continue;
      }
      behaviour.attributes[key] = *l;
      any = true;
    } else if (is_core_element(child) && !is_core_child(child, "description")) {
      warn(WarningType::ParsingFailure, wid, line,
           "<" + std::string(child.name()) + "> inside " + label + " is not BML 1.0: ignored");
    }
  }
  if (!any) {
    warn(WarningType::ParsingFailure, wid, behaviour.line,
         label + " needs a <stance> or a <pose>: behaviour skipped");
  }
  return any;
}

}  // namespace vagus::bml::detail
