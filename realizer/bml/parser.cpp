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
#include <pugixml.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <deque>
#include <map>
#include <set>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <utility>
#include <vector>

#include "lexical.h"
#include "vagus/bml/ast.h"
#include "vagus/utf8.h"
#include "vocabulary.h"

namespace vagus::bml {

namespace {

namespace voc = vocabulary;
using lexical::quoted;
using lexical::trim;

constexpr std::string_view kXmlNamespace = "http://www.w3.org/XML/1998/namespace";
constexpr std::size_t kMaxLanguageTagBytes = 35;  // longest well-formed BCP 47 tag in practice

// Deepest element nesting the parser descends into (nested <required>, markup inside a
// speech <text>); deeper content is reported and skipped, so hostile nesting cannot exhaust
// the stack. BML itself needs four levels: bml, required, speech, text.
constexpr int kMaxNesting = 32;

// <sync> markers in all speeches of a block. Each becomes a sync point that references and the
// synthesiser's marks are matched against; 1,024 is one every few words at
// kMaxSpeechBytesPerBlock. More: PARSING_FAILURE, no block.
constexpr std::size_t kMaxSpeechSyncsPerBlock = 1024;

enum class NsClass { Core, CoreExtensions, Vagus, Foreign };

struct QName {
  std::string_view prefix;
  std::string_view local;
};

QName split_name(const char* raw) {
  const std::string_view name(raw);
  const std::size_t colon = name.find(':');
  if (colon == std::string_view::npos) return {{}, name};
  return {name.substr(0, colon), name.substr(colon + 1)};
}

bool is_namespace_declaration(const QName& name) {
  return (name.prefix.empty() && name.local == "xmlns") || name.prefix == "xmlns";
}

// BML without any namespace is read as core BML: many clients omit xmlns, and nothing else
// could be meant by an unqualified <bml>. The schema in bml_schema/ requires the namespace.
NsClass classify(std::string_view uri) {
  if (uri.empty() || uri == kCoreNamespace) return NsClass::Core;
  if (uri == kCoreExtensionsNamespace) return NsClass::CoreExtensions;
  if (uri == kVagusNamespace) return NsClass::Vagus;
  return NsClass::Foreign;
}

std::string join(std::span<const std::string_view> names, std::string_view separator = ", ") {
  std::string out;
  for (std::string_view name : names) {
    if (!out.empty()) out += separator;
    out += name;
  }
  return out;
}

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

// XML 1.0 text: well-formed UTF-8 without the C0 controls it forbids (tab, LF and CR are
// allowed where `whitespace`). pugixml checks neither, and these strings reach feedback.
bool is_xml_text(std::string_view text, bool whitespace) {
  return valid_utf8(text) && !has_control_characters(text, whitespace);
}

class Parser {
 public:
  explicit Parser(std::string_view xml) : xml_(xml) {}

  ParseResult run() {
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

 private:
  static constexpr const char* kIdRule =
      "a letter or '_' first, then letters, digits, '_', '-' or '.'";

  // ---- warnings ----------------------------------------------------------------------

  int line_at(std::ptrdiff_t offset) const {
    if (offset < 0) return 0;
    const auto it = std::lower_bound(newlines_.begin(), newlines_.end(),
                                     static_cast<std::size_t>(offset));
    return static_cast<int>(it - newlines_.begin()) + 1;
  }
  int line_of(pugi::xml_node node) const { return line_at(node.offset_debug()); }

  std::string behaviour_id(std::string_view id) const {
    if (id.empty() || !lexical::is_identifier(id)) return block_.id;
    return block_.id + ":" + std::string(id);
  }

  void warn(WarningType type, std::string id, int line, std::string description) {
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
  void final_warning(std::string id, std::string description) {
    result_.warnings.push_back({std::move(id), WarningType::ParsingFailure,
                                std::move(description)});
  }

  void fail_required(bool required, std::string what) {
    if (required) required_failures_.push_back(std::move(what));
  }

  // ---- the whole document, before anything is read --------------------------------------

  // Every name, attribute value and text of the document must be XML 1.0 text, and no element
  // may have more than kMaxAttributesPerElement attributes; the first violation, or nullopt.
  // One pass without recursion: the nesting depth of the document does not matter here.
  std::optional<std::string> check_document(const pugi::xml_document& document) const {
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

  // ---- namespaces and xml:lang -------------------------------------------------------------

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

  // The scope in force at `node` (nullptr at the document), built once per element. The
  // parser reaches an element only through its parent, so the recursion is as deep as the
  // parser's own (kMaxNesting), whatever the document's nesting.
  const Scope* scope_of(pugi::xml_node node) {
    if (!node || node.type() != pugi::node_element) return nullptr;
    if (scopes_.empty()) scopes_.reserve(64);
    const auto cached = scopes_.find(node.internal_object());
    if (cached != scopes_.end()) return cached->second;
    const Scope* parent = scope_of(node.parent());
    Scope own{parent, {}, nullptr, {}};
    for (pugi::xml_attribute a = node.first_attribute(); a; a = a.next_attribute()) {
      const char* name = a.name();
      if (std::strncmp(name, "xmlns", 5) == 0 &&
          (name[5] == '\0' || (name[5] == ':' && name[6] != '\0'))) {
        own.prefixes.emplace_back(name[5] == '\0' ? std::string_view() : name + 6, a.value());
      } else if (!own.lang && std::strcmp(name, "xml:lang") == 0) {
        own.lang = a.value();
        own.lang_element = node;
      }
    }
    const Scope* scope = parent;
    if (!own.prefixes.empty() || own.lang) {
      std::stable_sort(own.prefixes.begin(), own.prefixes.end(),
                       [](const auto& x, const auto& y) { return x.first < y.first; });
      scope = &scope_storage_.emplace_back(std::move(own));
    }
    scopes_.emplace(node.internal_object(), scope);
    return scope;
  }

  // The namespace bound to `prefix` at `node` (XML Namespaces 1.0: the nearest declaration on
  // the node or an ancestor). nullopt when the prefix is undeclared. An unprefixed name with no
  // default namespace in scope is in no namespace: "".
  std::optional<std::string_view> namespace_of(pugi::xml_node node, std::string_view prefix) {
    if (prefix == "xml") return kXmlNamespace;
    for (const Scope* s = scope_of(node); s; s = s->parent) {
      const auto it = std::lower_bound(
          s->prefixes.begin(), s->prefixes.end(), prefix,
          [](const auto& entry, std::string_view p) { return entry.first < p; });
      if (it == s->prefixes.end() || it->first != prefix) continue;
      if (it->second.empty() && !prefix.empty()) return std::nullopt;  // not a legal binding
      return it->second;
    }
    if (prefix.empty()) return std::string_view();
    return std::nullopt;
  }

  // ---- attributes ----------------------------------------------------------------------

  // The value of an attribute of the element's own namespace (unprefixed, or prefixed with
  // a prefix bound to the element's namespace); "" when absent.
  std::string_view own_attribute(pugi::xml_node element, std::string_view local) {
    for (pugi::xml_attribute a : element.attributes()) {
      const QName name = split_name(a.name());
      if (name.local != local || is_namespace_declaration(name)) continue;
      if (name.prefix.empty()) return a.value();
      // Rare: a prefixed attribute; it counts when its prefix names the element's namespace.
      const std::optional<std::string_view> ns = namespace_of(element, name.prefix);
      const std::optional<std::string_view> own =
          namespace_of(element, split_name(element.name()).prefix);
      if (ns && own && *ns == *own) return a.value();
    }
    return {};
  }

  struct Note {
    WarningType type;
    std::string text;
  };

  // Sorts the attributes of `element` into its own ones (returned) and notes about the rest.
  // `own` is the element's namespace.
  // With `keep_vagus`, Vagus-namespace attributes of a core element are kept (extension).
  std::vector<OwnAttribute> own_attributes(pugi::xml_node element, std::string_view own,
                                           std::vector<Note>& notes, bool keep_vagus = false) {
    const std::string label = "<" + std::string(element.name()) + ">";
    std::vector<OwnAttribute> result;
    std::size_t count = 0;
    for (pugi::xml_attribute a = element.first_attribute(); a; a = a.next_attribute()) ++count;
    result.reserve(count);
    // Local names taken so far, own and vg: apart. A hash set keeps many attributes linear;
    // a short scan is faster for the handful that BML elements have.
    constexpr std::size_t kScanned = 16;
    std::unordered_set<std::string_view> taken, taken_extension;
    auto take = [&](std::unordered_set<std::string_view>& set, std::string_view local,
                    bool extension) {
      if (count > kScanned) return set.insert(local).second;
      return std::none_of(result.begin(), result.end(), [&](const OwnAttribute& o) {
        return o.extension == extension && o.local == local;
      });
    };
    for (pugi::xml_attribute a : element.attributes()) {
      const QName name = split_name(a.name());
      if (is_namespace_declaration(name)) continue;
      if (!name.prefix.empty()) {
        const std::optional<std::string_view> ns = namespace_of(element, name.prefix);
        if (!ns) {
          notes.push_back({WarningType::ParsingFailure,
                           "attribute " + quoted(a.name()) + " of " + label +
                               " has an undeclared prefix: ignored"});
          continue;
        }
        if (*ns == kXmlNamespace) continue;  // xml:lang, xml:space: markup, not behaviour
        if (keep_vagus && *ns == kVagusNamespace && (own.empty() || own == kCoreNamespace)) {
          // Kept for the behaviour's spec to accept or refuse (see parse_behaviour).
          if (take(taken_extension, name.local, true)) {
            result.push_back({name.local, a.value(), true});
          }
          continue;
        }
        if (*ns != own) {
          notes.push_back({WarningType::CustomAttributeNotSupported,
                           "attribute " + quoted(name.local) + " of namespace " + quoted(*ns) +
                               " on " + label + " is not supported: ignored"});
          continue;
        }
      }
      if (!take(taken, name.local, false)) {
        notes.push_back({WarningType::ParsingFailure,
                         "attribute " + quoted(name.local) + " of " + label +
                             " is given twice: the first is used"});
        continue;
      }
      result.push_back({name.local, a.value()});
    }
    return result;
  }

  void parse_block_attributes(pugi::xml_node root) {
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

  // Checks one attribute value against its spec. Returns the normalised value, or nullopt
  // (with a warning) when it cannot be used.
  std::optional<std::string> check_value(const voc::AttributeSpec& spec, std::string_view raw,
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

  // ---- structure ------------------------------------------------------------------------

  void parse_children(pugi::xml_node parent, bool required, int depth = 0) {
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

  void parse_element(pugi::xml_node element, bool required, int depth) {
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

  void parse_behaviour(pugi::xml_node element, const voc::BehaviourSpec& spec, bool required,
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
  bool claim_id(const std::string& id, const std::string& wid, int line,
                const std::string& label) {
    const auto [it, fresh] = ids_.emplace(id, line);
    if (fresh) return true;
    warn(WarningType::ParsingFailure, wid, line,
         label + " id " + quoted(id) + " is already used" +
             (it->second > 0 ? " at line " + std::to_string(it->second) : std::string()) +
             ": skipped");
    return false;
  }

  // True when `child` is a core element named `local` (BML's own structure inside behaviours
  // is unprefixed core, or in the parent's namespace).
  bool is_core_child(pugi::xml_node child, std::string_view local) {
    const QName name = split_name(child.name());
    if (name.local != local) return false;
    const std::optional<std::string_view> ns = namespace_of(child, name.prefix);
    return ns && classify(*ns) == NsClass::Core;
  }

  bool is_core_element(pugi::xml_node child) {
    const QName name = split_name(child.name());
    const std::optional<std::string_view> ns = namespace_of(child, name.prefix);
    return ns && classify(*ns) == NsClass::Core;
  }

  // Children of behaviours that have none in BML 1.0: <description> (alternative
  // realizations in another language) is allowed and not used; extension elements of other
  // namespaces are ignored silently, as the standard allows; stray core elements are reported.
  void check_no_children(pugi::xml_node element, const std::string& wid,
                         const std::string& label) {
    for (pugi::xml_node child : element.children()) {
      if (child.type() != pugi::node_element) continue;
      if (is_core_child(child, "description") || !is_core_element(child)) continue;
      warn(WarningType::ParsingFailure, wid, line_of(child),
           "<" + std::string(child.name()) + "> inside " + label + " is not BML 1.0: ignored");
    }
  }

  // The language of a speech: xml:lang on the element or the nearest ancestor (XML scoping:
  // <speech>, <required>, <bml>), kept lower-cased as attributes["xml:lang"] for the voice.
  void speech_language(pugi::xml_node element, Behaviour& behaviour, const std::string& wid) {
    for (const Scope* s = scope_of(element); s; s = s->parent) {
      if (!s->lang) continue;
      std::string tag(lexical::trim(s->lang));
      if (tag.empty()) return;  // xml:lang="": language explicitly unknown, the default voice
      if (!is_language_tag(tag)) {
        warn(WarningType::ParsingFailure, wid, line_of(s->lang_element),
             "xml:lang=" + quoted(tag) + " is not a language tag (BCP 47, <= " +
                 std::to_string(kMaxLanguageTagBytes) + " characters): the default voice is used");
        return;
      }
      for (char& c : tag) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      behaviour.attributes["xml:lang"] = std::move(tag);
      return;
    }
  }

  // BCP 47 shape: alphanumeric subtags of 1..8 characters separated by '-', the first letters.
  static bool is_language_tag(std::string_view tag) {
    if (tag.empty() || tag.size() > kMaxLanguageTagBytes) return false;
    std::size_t run = 0;
    bool first = true;
    for (char c : tag) {
      const auto u = static_cast<unsigned char>(c);
      if (c == '-') {
        if (run == 0) return false;
        run = 0;
        first = false;
        continue;
      }
      if (!(std::isalpha(u) || (!first && std::isdigit(u))) || ++run > 8) return false;
    }
    return run > 0;
  }

  bool parse_speech(pugi::xml_node element, Behaviour& behaviour,
                    std::set<std::string, std::less<>>& syncs, const std::string& wid) {
    pugi::xml_node text;
    for (pugi::xml_node child : element.children()) {
      if (child.type() != pugi::node_element) continue;
      if (is_core_child(child, "text")) {
        if (!text) {
          text = child;
        } else {
          warn(WarningType::ParsingFailure, wid, line_of(child),
               "<speech> has a second <text>: ignored");
        }
      } else if (is_core_element(child) && !is_core_child(child, "description")) {
        warn(WarningType::ParsingFailure, wid, line_of(child),
             "<" + std::string(child.name()) + "> inside <speech> is not BML 1.0: ignored");
      }
    }
    if (!text) {
      warn(WarningType::ParsingFailure, wid, behaviour.line,
           "<speech> has no <text>: behaviour skipped");
      return false;
    }
    collect_speech(text, behaviour, syncs, wid, 0);
    const bool has_words =
        std::any_of(behaviour.speech.begin(), behaviour.speech.end(),
                    [](const SpeechToken& t) { return t.kind == SpeechToken::Kind::Word; });
    if (!has_words) {
      warn(WarningType::ParsingFailure, wid, behaviour.line,
           "<speech> has no words to say: behaviour skipped");
      return false;
    }
    return true;
  }

  // Words are split at XML whitespace; markup of other vocabularies inside <text> (SSML
  // emphasis, say-as, ...) contributes its words and is otherwise ignored.
  void collect_speech(pugi::xml_node node, Behaviour& behaviour,
                      std::set<std::string, std::less<>>& syncs, const std::string& wid,
                      int depth) {
    for (pugi::xml_node child : node.children()) {
      if (child.type() == pugi::node_pcdata || child.type() == pugi::node_cdata) {
        const std::string_view text = child.value();
        std::size_t i = 0;
        while (i < text.size()) {
          while (i < text.size() && lexical::is_space(text[i])) ++i;
          std::size_t j = i;
          while (j < text.size() && !lexical::is_space(text[j])) ++j;
          if (j > i) {
            speech_bytes_ += j - i;
            if (speech_bytes_ > kMaxSpeechBytesPerBlock) {
              throw Refusal{"speech text of the block exceeds " +
                            std::to_string(kMaxSpeechBytesPerBlock) +
                            " bytes (kMaxSpeechBytesPerBlock) at line " +
                            std::to_string(line_of(child))};
            }
            behaviour.speech.push_back({SpeechToken::Kind::Word, std::string(text.substr(i, j - i))});
          }
          i = j;
        }
        continue;
      }
      if (child.type() != pugi::node_element) continue;
      if (!is_core_child(child, "sync")) {
        if (depth >= kMaxNesting) {
          warn(WarningType::ParsingFailure, wid, line_of(child),
               "markup in <text> nested more than " + std::to_string(kMaxNesting) +
                   " deep: ignored");
          continue;
        }
        collect_speech(child, behaviour, syncs, wid, depth + 1);
        continue;
      }
      const int line = line_of(child);
      const std::string id(trim(own_attribute(child, "id")));
      if (id.empty()) {
        warn(WarningType::ParsingFailure, wid, line, "<sync> in <speech> has no id: ignored");
      } else if (!lexical::is_identifier(id)) {
        warn(WarningType::ParsingFailure, wid, line,
             "<sync> id " + quoted(id) + " is not a valid id (" + kIdRule + "): ignored");
      } else if (id == "start" || id == "end") {
        warn(WarningType::ParsingFailure, wid, line,
             "<sync> id " + quoted(id) + " would hide the speech's own " + id +
                 " sync point: ignored");
      } else if (!syncs.insert(id).second) {
        warn(WarningType::ParsingFailure, wid, line,
             "<sync> id " + quoted(id) + " is used twice in the same <speech>: ignored");
      } else {
        if (++speech_syncs_ > kMaxSpeechSyncsPerBlock) {
          throw Refusal{"speeches of the block have more than " +
                        std::to_string(kMaxSpeechSyncsPerBlock) +
                        " <sync> markers (kMaxSpeechSyncsPerBlock) at line " +
                        std::to_string(line)};
        }
        behaviour.speech.push_back({SpeechToken::Kind::Sync, id});
      }
    }
  }

  // <stance type="STANDING"/> -> attributes["stance"]; <pose part="ARMS" lexeme="..."/> ->
  // attributes["pose.ARMS"]. Posture needs at least one of them.
  bool parse_posture(pugi::xml_node element, Behaviour& behaviour, const std::string& wid,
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

  void count_constraint_point(pugi::xml_node at) {
    if (++constraint_points_ <= kMaxConstraintPoints) return;
    throw Refusal{"constraints of the block name more than " +
                  std::to_string(kMaxConstraintPoints) +
                  " sync points (kMaxConstraintPoints) at line " + std::to_string(line_of(at))};
  }

  void parse_constraint(pugi::xml_node element, bool required, std::string_view ns) {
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

}  // namespace

ParseResult parse_block(std::string_view xml) {
  // pugixml reports allocation failure as a parse status, but a std::bad_alloc from our own
  // containers must not escape either: bad input is a value, never an exception.
  try {
    return Parser(xml).run();
  } catch (const std::exception& e) {
    ParseResult result;
    result.warnings.push_back({{}, WarningType::ParsingFailure,
                               std::string("document could not be parsed: ") + e.what()});
    return result;
  }
}

}  // namespace vagus::bml
