// parse_block(): BML 1.0 text -> ast::Block plus warnings, with pugixml.
//
// The parser checks syntax only: names, namespaces, value kinds and ranges, the sync-reference
// grammar and id uniqueness. Whether a reference resolves, whether a schedule is possible and
// whether a behaviour type can be shown on this character is the scheduler's business.
//
// Every problem becomes a Warning with a BML 1.0 warningFeedback type and the id
// "block:behaviour" (or "block" when no behaviour id is known); the rest of the block still
// parses. Only a document that cannot be performed at all gives no Block: not XML, root not
// <bml>, no usable block id, over a limit, or a <required> part that had to be dropped.
//
// The parser runs on the daemon's clock thread, so its work is linear in the document: every
// element's namespace scope is built once from its own attributes, duplicate attributes are
// found with a hash set, and a limit (ast.h) ends the parse as soon as it is exceeded.
//
// This file is the driver: it checks the document and its <bml> root, reads the block's own
// attributes and collects the warnings; parser_detail.h says where the rest of the parser is.
#include <pugixml.hpp>

#include <algorithm>
#include <cstddef>
#include <exception>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "lexical.h"
#include "parser_detail.h"
#include "vagus/bml/ast.h"
#include "vagus/utf8.h"

namespace vagus::bml {

namespace detail {

namespace {

// Best effort for documents that are not XML: the id of the first <bml ...> start tag, so
// that the client can still tell which block failed.
std::string find_block_id_in_text(std::string_view xml) {
  std::size_t pos = 0;
  while ((pos = xml.find("bml", pos)) != std::string_view::npos) {
    const bool tag_start = pos > 0 && (xml[pos - 1] == '<' || xml[pos - 1] == ':');
    const std::size_t after = pos + 3;
    pos = after;
    if (!tag_start || after >= xml.size() || !lexical::is_space(xml[after])) continue;
    const std::size_t tag_end = xml.find('>', after);
    const std::string_view tag = xml.substr(after, tag_end - after);
    for (std::size_t i = tag.find("id"); i != std::string_view::npos; i = tag.find("id", i + 2)) {
      if (i == 0 || !lexical::is_space(tag[i - 1])) continue;
      std::size_t j = i + 2;
      while (j < tag.size() && lexical::is_space(tag[j])) ++j;
      if (j >= tag.size() || tag[j] != '=') continue;
      ++j;
      while (j < tag.size() && lexical::is_space(tag[j])) ++j;
      if (j >= tag.size() || (tag[j] != '"' && tag[j] != '\'')) continue;
      const std::size_t close = tag.find(tag[j], j + 1);
      if (close == std::string_view::npos) return {};
      const std::string_view id = tag.substr(j + 1, close - j - 1);
      return lexical::is_identifier(id) ? std::string(id) : std::string();
    }
    return {};
  }
  return {};
}

// XML 1.0 text: well-formed UTF-8 without the C0 controls it forbids (tab, LF and CR are
// allowed where `whitespace`). pugixml checks neither, and these strings reach feedback.
bool is_xml_text(std::string_view text, bool whitespace) {
  return valid_utf8(text) && !has_control_characters(text, whitespace);
}

}  // namespace

ParseResult Parser::run() {
  if (xml_.size() > kMaxDocumentBytes) {
    final_warning(find_block_id_in_text(xml_.substr(0, 4096)),
                  "document of " + std::to_string(xml_.size()) +
                      " bytes exceeds the limit of " + std::to_string(kMaxDocumentBytes) +
                      " bytes: block not performed");
    return std::move(result_);
  }
  for (std::size_t i = 0; i < xml_.size(); ++i) {
    if (xml_[i] == '\n') newlines_.push_back(i);
  }

  pugi::xml_document document;
  const pugi::xml_parse_result parsed =
      document.load_buffer(xml_.data(), xml_.size(), pugi::parse_default, pugi::encoding_auto);
  if (!parsed) {
    const int at = line_at(parsed.offset);
    final_warning(find_block_id_in_text(xml_),
                  "not well-formed XML" + (at > 0 ? " at line " + std::to_string(at) : "") +
                      ": " + parsed.description() + ": block not performed");
    return std::move(result_);
  }

  if (std::optional<std::string> bad = check_document(document)) {
    final_warning(find_block_id_in_text(xml_), std::move(*bad) + ": block not performed");
    return std::move(result_);
  }

  pugi::xml_node root;
  int roots = 0;
  for (pugi::xml_node child : document.children()) {
    if (child.type() == pugi::node_element && roots++ == 0) root = child;
    if (child.type() == pugi::node_pcdata || child.type() == pugi::node_cdata) {
      if (!trim(child.value()).empty()) ++roots;  // text beside the root: not one element
    }
  }
  if (!root) {
    final_warning({}, "document has no <bml> element: block not performed");
    return std::move(result_);
  }
  if (roots > 1) {
    final_warning(find_block_id_in_text(xml_),
                  "document has more than one top-level element: one <bml> block per "
                  "document; block not performed");
    return std::move(result_);
  }

  const QName root_name = split_name(root.name());
  const std::optional<std::string_view> root_ns = namespace_of(root, root_name.prefix);
  if (root_name.local != "bml" || !root_ns || classify(*root_ns) != NsClass::Core) {
    std::string where = root_ns ? (root_ns->empty() ? "no namespace" : "namespace " +
                                                                          quoted(*root_ns))
                                : "an undeclared prefix";
    final_warning({}, "root element <" + std::string(root.name()) + "> in " + where +
                          " is not a BML 1.0 <bml> block (namespace " +
                          std::string(kCoreNamespace) + "): block not performed");
    return std::move(result_);
  }

  const std::string_view id = trim(own_attribute(root, "id"));
  if (id.empty()) {
    final_warning({}, "<bml> has no id: block not performed");
    return std::move(result_);
  }
  if (!lexical::is_identifier(id)) {
    final_warning({}, "block id " + quoted(id) + " is not a valid id (" + kIdRule +
                          "): block not performed");
    return std::move(result_);
  }
  block_.id = std::string(id);
  std::size_t children = 0;
  for (pugi::xml_node child = root.first_child(); child; child = child.next_sibling()) ++children;
  block_.behaviours.reserve(std::min(children, kMaxParsedBehaviours));
  try {
    parse_block_attributes(root);
    parse_children(root, /*required=*/false);
  } catch (Refusal& refusal) {
    final_warning(block_.id, std::move(refusal.description) + ": block not performed");
    return std::move(result_);
  }
  if (!required_failures_.empty()) {
    std::string names;
    for (const std::string& name : required_failures_) {
      if (!names.empty()) names += ", ";
      names += name;
    }
    final_warning(block_.id, "required " + names +
                                 " could not be parsed: block not performed");
    return std::move(result_);
  }
  result_.block = std::move(block_);
  return std::move(result_);
}

int Parser::line_at(std::ptrdiff_t offset) const {
  if (offset < 0) return 0;
  const auto it = std::lower_bound(newlines_.begin(), newlines_.end(),
                                   static_cast<std::size_t>(offset));
  return static_cast<int>(it - newlines_.begin()) + 1;
}

void Parser::warn(WarningType type, std::string id, int line, std::string description) {
  if (result_.warnings.size() >= kMaxWarnings) {
    if (!capped_) {
      capped_ = true;
      result_.warnings.push_back({block_.id, WarningType::ParsingFailure,
                                  "more than " + std::to_string(kMaxWarnings) +
                                      " warnings: the rest are not reported"});
    }
    return;
  }
  if (line > 0) description = "line " + std::to_string(line) + ": " + description;
  result_.warnings.push_back({std::move(id), type, std::move(description)});
}

// The warning that explains why there is no block; never suppressed by the cap.
void Parser::final_warning(std::string id, std::string description) {
  result_.warnings.push_back({std::move(id), WarningType::ParsingFailure,
                              std::move(description)});
}

// Every name, attribute value and text of the document must be XML 1.0 text, and no element
// may have more than kMaxAttributesPerElement attributes; the first violation, or nullopt.
// One pass without recursion: the nesting depth of the document does not matter here.
std::optional<std::string> Parser::check_document(const pugi::xml_document& document) const {
  auto at = [this](pugi::xml_node node) {
    const int line = line_of(node);
    return line > 0 ? " at line " + std::to_string(line) : std::string();
  };
  pugi::xml_node node = document.first_child();
  while (node) {
    if (node.type() == pugi::node_element) {
      if (!is_xml_text(node.name(), false)) {
        return "not well-formed XML" + at(node) +
               ": an element name is not UTF-8 text (XML 1.0 characters)";
      }
      auto label = [&] { return "<" + std::string(node.name()) + ">"; };
      std::size_t count = 0;
      for (pugi::xml_attribute a = node.first_attribute(); a; a = a.next_attribute()) {
        if (++count > kMaxAttributesPerElement) {
          return label() + at(node) + " has more than " +
                 std::to_string(kMaxAttributesPerElement) +
                 " attributes (kMaxAttributesPerElement)";
        }
        if (!is_xml_text(a.name(), false)) {
          return "not well-formed XML" + at(node) + ": an attribute name of " + label() +
                 " is not UTF-8 text (XML 1.0 characters)";
        }
        if (!is_xml_text(a.value(), true)) {
          return "not well-formed XML" + at(node) + ": the value of " + quoted(a.name()) +
                 " of " + label() +
                 " is not UTF-8 text or holds a control character (XML 1.0 characters)";
        }
      }
    } else if (!is_xml_text(node.value(), true)) {
      return "not well-formed XML" + at(node) +
             ": text that is not UTF-8 or holds a control character (XML 1.0 characters)";
    }
    if (pugi::xml_node child = node.first_child()) {
      node = child;
      continue;
    }
    while (node && !node.next_sibling()) node = node.parent();
    if (node) node = node.next_sibling();
  }
  return std::nullopt;
}

void Parser::parse_block_attributes(pugi::xml_node root) {
  std::vector<Note> notes;
  const std::string_view root_ns = namespace_of(root, split_name(root.name()).prefix).value_or("");
  for (const OwnAttribute& a : own_attributes(root, root_ns, notes)) {
    if (a.local == "id") continue;
    if (a.local == "characterId") {
      block_.characterId = std::string(trim(a.value));
    } else if (a.local == "composition") {
      const std::string_view value = trim(a.value);
      if (lexical::iequals(value, "MERGE")) {
        block_.composition = Composition::Merge;
      } else if (lexical::iequals(value, "APPEND")) {
        block_.composition = Composition::Append;
      } else if (lexical::iequals(value, "REPLACE")) {
        block_.composition = Composition::Replace;
      } else {
        notes.push_back({WarningType::ParsingFailure,
                         "composition " + quoted(value) +
                             " is not MERGE, APPEND or REPLACE: MERGE used"});
      }
    } else {
      notes.push_back({WarningType::CustomAttributeNotSupported,
                       "attribute " + quoted(a.local) + " is not an attribute of <bml>: ignored"});
    }
  }
  for (Note& note : notes) warn(note.type, block_.id, line_of(root), std::move(note.text));
}

}  // namespace detail

ParseResult parse_block(std::string_view xml) {
  // pugixml reports allocation failure as a parse status, but a std::bad_alloc from our own
  // containers must not escape either: bad input is a value, never an exception.
  try {
    return detail::Parser(xml).run();
  } catch (const std::exception& e) {
    ParseResult result;
    result.warnings.push_back({{}, WarningType::ParsingFailure,
                               std::string("document could not be parsed: ") + e.what()});
    return result;
  }
}

}  // namespace vagus::bml
