// The BML parser behind parse_block(), shared by its source files; internal to realizer/bml/.
// Its members are defined by job:
//   parser.cpp              the driver: the document, the <bml> root, warnings, parse_block()
//   parser_namespaces.cpp   namespace scopes, xml:lang, an element's attributes by namespace
//   parser_elements.cpp     behaviour elements, attribute values, ids, <posture> content
//   parser_speech.cpp       <speech> text: words, <sync> markers, language
//   parser_constraints.cpp  <constraint> and its sync references
#pragma once

#include <pugixml.hpp>

#include <cstddef>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "lexical.h"
#include "vagus/bml/ast.h"
#include "vocabulary.h"

namespace vagus::bml::detail {

namespace voc = vocabulary;
using lexical::quoted;
using lexical::trim;

// Deepest element nesting the parser descends into (nested <required>, markup inside a
// speech <text>); deeper content is reported and skipped, so hostile nesting cannot exhaust
// the stack. BML itself needs four levels: bml, required, speech, text.
inline constexpr int kMaxNesting = 32;

enum class NsClass { Core, CoreExtensions, Vagus, Foreign };

struct QName {
  std::string_view prefix;
  std::string_view local;
};

inline QName split_name(const char* raw) {
  const std::string_view name(raw);
  const std::size_t colon = name.find(':');
  if (colon == std::string_view::npos) return {{}, name};
  return {name.substr(0, colon), name.substr(colon + 1)};
}

inline bool is_namespace_declaration(const QName& name) {
  return (name.prefix.empty() && name.local == "xmlns") || name.prefix == "xmlns";
}

// BML without any namespace is read as core BML: many clients omit xmlns, and nothing else
// could be meant by an unqualified <bml>. The schema in bml_schema/ requires the namespace.
inline NsClass classify(std::string_view uri) {
  if (uri.empty() || uri == kCoreNamespace) return NsClass::Core;
  if (uri == kCoreExtensionsNamespace) return NsClass::CoreExtensions;
  if (uri == kVagusNamespace) return NsClass::Vagus;
  return NsClass::Foreign;
}

// An attribute of the element's own namespace (or none), by local name.
struct OwnAttribute {
  std::string_view local;
  std::string_view value;
  // A urn:vagus:bml:1.0 attribute on a core element (vg:blinkRate on <gaze>): looked up in
  // the element's spec as "vg:<local>".
  bool extension = false;
};

// A limit of ast.h was exceeded: the parse ends at once and the document is refused.
struct Refusal {
  std::string description;
};

class Parser {
 public:
  explicit Parser(std::string_view xml) : xml_(xml) {}

  ParseResult run();

 private:
  static constexpr const char* kIdRule =
      "a letter or '_' first, then letters, digits, '_', '-' or '.'";

  // What an element's attributes declare for itself and its descendants. Elements that
  // declare nothing share their parent's scope, so a lookup walks only the declaring ancestors.
  struct Scope {
    const Scope* parent = nullptr;
    // prefix ("" for the default namespace) -> URI, sorted by prefix; the first declaration
    // of a prefix wins when an element repeats it.
    std::vector<std::pair<std::string_view, std::string_view>> prefixes;
    const char* lang = nullptr;  // xml:lang of the declaring element, when it has one
    pugi::xml_node lang_element;
  };

  // A warning about an element's attributes, given once the element's id is known.
  struct Note {
    WarningType type;
    std::string text;
  };

  // ---- warnings (parser.cpp) -------------------------------------------------------------

  int line_at(std::ptrdiff_t offset) const;
  int line_of(pugi::xml_node node) const { return line_at(node.offset_debug()); }

  std::string behaviour_id(std::string_view id) const {
    if (id.empty() || !lexical::is_identifier(id)) return block_.id;
    return block_.id + ":" + std::string(id);
  }

  void warn(WarningType type, std::string id, int line, std::string description);
  void final_warning(std::string id, std::string description);

  void fail_required(bool required, std::string what) {
    if (required) required_failures_.push_back(std::move(what));
  }

  // ---- the document and the <bml> root (parser.cpp) ----------------------------------------

  // What makes the document unreadable as a whole (not XML 1.0 text, too many attributes).
  std::optional<std::string> check_document(const pugi::xml_document& document) const;
  void parse_block_attributes(pugi::xml_node root);

  // ---- namespaces, xml:lang and attributes (parser_namespaces.cpp) -------------------------

  // The scope in force at `node` (nullptr at the document), built once per element.
  const Scope* scope_of(pugi::xml_node node);
  // The namespace bound to `prefix` at `node`; nullopt when the prefix is undeclared.
  std::optional<std::string_view> namespace_of(pugi::xml_node node, std::string_view prefix);
  // The value of an attribute of the element's own namespace; "" when absent.
  std::string_view own_attribute(pugi::xml_node element, std::string_view local);
  // Sorts the attributes of `element` into its own ones (returned) and notes about the rest.
  std::vector<OwnAttribute> own_attributes(pugi::xml_node element, std::string_view own,
                                           std::vector<Note>& notes, bool keep_vagus = false);
  // True when `child` is a core element named `local`.
  bool is_core_child(pugi::xml_node child, std::string_view local);
  bool is_core_element(pugi::xml_node child);

  // ---- elements and behaviours (parser_elements.cpp) ---------------------------------------

  // An attribute value checked against the vocabulary: normalised, or nullopt (warned).
  std::optional<std::string> check_value(const voc::AttributeSpec& spec, std::string_view raw,
                                         const std::string& label, const std::string& id,
                                         int line);
  void parse_children(pugi::xml_node parent, bool required, int depth = 0);
  void parse_element(pugi::xml_node element, bool required, int depth);
  void parse_behaviour(pugi::xml_node element, const voc::BehaviourSpec& spec, bool required,
                       std::string_view ns);
  bool claim_id(const std::string& id, const std::string& wid, int line,
                const std::string& label);
  void check_no_children(pugi::xml_node element, const std::string& wid,
                         const std::string& label);
  bool parse_posture(pugi::xml_node element, Behaviour& behaviour, const std::string& wid,
                     const std::string& label);

  // ---- speech text (parser_speech.cpp) -----------------------------------------------------

  void speech_language(pugi::xml_node element, Behaviour& behaviour, const std::string& wid);
  bool parse_speech(pugi::xml_node element, Behaviour& behaviour,
                    std::set<std::string, std::less<>>& syncs, const std::string& wid);
  void collect_speech(pugi::xml_node node, Behaviour& behaviour,
                      std::set<std::string, std::less<>>& syncs, const std::string& wid,
                      int depth);

  // ---- constraints (parser_constraints.cpp) ------------------------------------------------

  void count_constraint_point(pugi::xml_node at);
  void parse_constraint(pugi::xml_node element, bool required, std::string_view ns);

  std::string_view xml_;
  std::vector<std::size_t> newlines_;
  ParseResult result_;
  Block block_;
  std::map<std::string, int, std::less<>> ids_;  // id -> line of its first use
  std::vector<std::string> required_failures_;
  std::size_t behaviours_seen_ = 0;
  std::size_t speech_bytes_ = 0;
  std::size_t speech_syncs_ = 0;
  std::size_t constraint_points_ = 0;
  bool capped_ = false;
  std::unordered_map<const void*, const Scope*> scopes_;  // element -> its scope
  std::deque<Scope> scope_storage_;                        // stable addresses
};

}  // namespace vagus::bml::detail
