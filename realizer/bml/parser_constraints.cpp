// The parser's constraints: <constraint> with its <synchronize>, <before> and <after>
// groups, each sync reference read with the time-value grammar (sync_ref.cpp).
#include <pugixml.hpp>

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "lexical.h"
#include "parser_detail.h"
#include "vagus/bml/ast.h"

namespace vagus::bml::detail {

void Parser::count_constraint_point(pugi::xml_node at) {
  if (++constraint_points_ <= kMaxConstraintPoints) return;
  throw Refusal{"constraints of the block name more than " +
                std::to_string(kMaxConstraintPoints) +
                " sync points (kMaxConstraintPoints) at line " + std::to_string(line_of(at))};
}

void Parser::parse_constraint(pugi::xml_node element, bool required, std::string_view ns) {
  const int line = line_of(element);
  std::vector<Note> notes;
  std::string id;
  for (const OwnAttribute& a : own_attributes(element, ns, notes)) {
    if (a.local == "id") {
      id = trim(a.value);
    } else {
      notes.push_back({WarningType::CustomAttributeNotSupported,
                       quoted(a.local) + " is not an attribute of <constraint>: ignored"});
    }
  }
  const std::string wid = behaviour_id(id);
  if (!id.empty()) {
    if (!lexical::is_identifier(id)) {
      warn(WarningType::ParsingFailure, wid, line,
           "<constraint> id " + quoted(id) + " is not a valid id (" + kIdRule + "): skipped");
      fail_required(required, "<constraint>");
      return;
    }
    if (!claim_id(id, wid, line, "<constraint>")) {
      fail_required(required, quoted(id));
      return;
    }
  }
  for (Note& note : notes) warn(note.type, wid, line, std::move(note.text));
  const std::string what = id.empty() ? "<constraint> at line " + std::to_string(line)
                                      : quoted(id);

  int groups = 0;
  for (pugi::xml_node child : element.children()) {
    if (child.type() != pugi::node_element) continue;
    const int child_line = line_of(child);
    Constraint constraint;
    constraint.id = id;
    constraint.required = required;
    if (is_core_child(child, "synchronize")) {
      constraint.kind = Constraint::Kind::Synchronize;
    } else if (is_core_child(child, "before")) {
      constraint.kind = Constraint::Kind::Before;
    } else if (is_core_child(child, "after")) {
      constraint.kind = Constraint::Kind::After;
    } else {
      if (is_core_element(child)) {
        warn(WarningType::ParsingFailure, wid, child_line,
             "<" + std::string(child.name()) + "> inside <constraint> is not BML 1.0: ignored");
      }
      continue;
    }
    ++groups;
    const std::string group = "<" + std::string(child.name()) + ">";
    bool sound = true;
    const std::string_view anchor = own_attribute(child, "ref");
    if (!trim(anchor).empty()) {
      count_constraint_point(child);
      std::string error;
      constraint.anchor = parse_time_value(anchor, &error);
      if (!constraint.anchor) {
        warn(WarningType::ParsingFailure, wid, child_line,
             group + " ref=" + quoted(anchor) + ": " + error + ": constraint skipped");
        sound = false;
      }
    } else if (constraint.kind != Constraint::Kind::Synchronize) {
      warn(WarningType::ParsingFailure, wid, child_line,
           group + " needs a ref to order against: constraint skipped");
      sound = false;
    }
    for (pugi::xml_node sync : child.children()) {
      if (sync.type() != pugi::node_element) continue;
      if (!is_core_child(sync, "sync")) {
        if (is_core_element(sync)) {
          warn(WarningType::ParsingFailure, wid, line_of(sync),
               "<" + std::string(sync.name()) + "> inside " + group +
                   " is not BML 1.0: ignored");
        }
        continue;
      }
      count_constraint_point(sync);
      const std::string_view ref = own_attribute(sync, "ref");
      std::string error;
      std::optional<TimeValue> value = parse_time_value(ref, &error);
      if (!value) {
        warn(WarningType::ParsingFailure, wid, line_of(sync),
             "<sync ref=" + quoted(ref) + "> in " + group + ": " + error +
                 ": constraint skipped");
        sound = false;
        continue;
      }
      constraint.members.push_back(std::move(*value));
    }
    const std::size_t points = constraint.members.size() + (constraint.anchor ? 1 : 0);
    if (sound && constraint.kind == Constraint::Kind::Synchronize && points < 2) {
      warn(WarningType::ParsingFailure, wid, child_line,
           group + " needs at least two sync points: constraint skipped");
      sound = false;
    }
    if (sound && constraint.kind != Constraint::Kind::Synchronize &&
        constraint.members.empty()) {
      warn(WarningType::ParsingFailure, wid, child_line,
           group + " has no <sync ref> to order: constraint skipped");
      sound = false;
    }
    if (!sound) {
      fail_required(required, what);
      continue;
    }
    block_.constraints.push_back(std::move(constraint));
  }
  if (groups == 0) {
    warn(WarningType::ParsingFailure, wid, line,
         "<constraint> has no <synchronize>, <before> or <after>: ignored");
  }
}

}  // namespace vagus::bml::detail
