// What Vagus accepts of BML: for every behaviour element, its namespace, sync points and
// attributes with their value kinds, ranges and enumerations. The parser is driven by these
// tables, and bml_schema/ and its README describe the same vocabulary; change them together.
#pragma once

#include <initializer_list>
#include <span>
#include <string_view>

#include "vagus/bml/ast.h"

namespace vagus::bml::vocabulary {

enum class Namespace { Core, CoreExtensions, Vagus };

enum class ValueKind {
  Number,   // a decimal number within [min, max]; outside: clamped (clamp) or refused
  Integer,  // a whole number within [min, max]; outside: clamped (clamp) or refused
  Enum,     // one of `values`, matched case-insensitively, stored as spelled in `values`
  Lexeme,   // an open set of upper-case names (lexemes): any name, stored in upper case
  Text,     // free text such as a target name, stored trimmed; must not be empty
  Vector3,  // "x y z": three numbers, stored as "x y z"
};

struct AttributeSpec {
  std::string_view name;
  ValueKind kind = ValueKind::Text;
  bool required = false;
  double min = 0.0;
  double max = 0.0;
  bool clamp = true;
  std::span<const std::string_view> values = {};
  // Number and Integer: words accepted besides a number (vg:effectorShift value="release"),
  // matched case-insensitively and stored as spelled here.
  std::span<const std::string_view> words = {};
};

struct BehaviourSpec {
  BehaviourType type;
  std::string_view element;  // local name
  Namespace ns;
  std::span<const std::string_view> syncs;       // sync points in their temporal order
  std::span<const AttributeSpec> attributes;     // every attribute besides id and the syncs
  // Names of attributes of which at least one must be given (ans: a tone; appraisal: a
  // check); empty when there is no such rule.
  std::span<const std::string_view> at_least_one = {};
};

// The spec of an element, or nullptr when the namespace does not define it. faceFacs is
// found in the core extensions namespace and, for clients that put it there, in the core one.
const BehaviourSpec* find_behaviour(Namespace ns, std::string_view element);

const BehaviourSpec& spec_of(BehaviourType type);

// Every behaviour spec, in BehaviourType order.
std::span<const BehaviourSpec> all_behaviours();

const AttributeSpec* find_attribute(const BehaviourSpec& spec, std::string_view name);
bool has_sync(const BehaviourSpec& spec, std::string_view sync);

// Sync point names that some BML 1.0 behaviour has (start, ready, strokeStart, ...).
bool is_standard_sync(std::string_view name);

// <posture>/<postureShift> children: <stance type=...> and <pose part=... lexeme=...>.
std::span<const std::string_view> stance_types();

}  // namespace vagus::bml::vocabulary
