// The parser's namespaces: the scope of prefixes and xml:lang in force at each element (XML
// Namespaces 1.0), the namespace of a name, and an element's attributes sorted by namespace.
#include <pugixml.hpp>

#include <algorithm>
#include <cstring>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

#include "lexical.h"
#include "parser_detail.h"
#include "vagus/bml/ast.h"

namespace vagus::bml::detail {

namespace {

constexpr std::string_view kXmlNamespace = "http://www.w3.org/XML/1998/namespace";

}  // namespace

// The scope in force at `node` (nullptr at the document), built once per element. The
// parser reaches an element only through its parent, so the recursion is as deep as the
// parser's own (kMaxNesting), whatever the document's nesting.
const Parser::Scope* Parser::scope_of(pugi::xml_node node) {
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
std::optional<std::string_view> Parser::namespace_of(pugi::xml_node node, std::string_view prefix) {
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

// The value of an attribute of the element's own namespace (unprefixed, or prefixed with
// a prefix bound to the element's namespace); "" when absent.
std::string_view Parser::own_attribute(pugi::xml_node element, std::string_view local) {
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

// Sorts the attributes of `element` into its own ones (returned) and notes about the rest.
// `own` is the element's namespace.
// With `keep_vagus`, Vagus-namespace attributes of a core element are kept (extension).
std::vector<OwnAttribute> Parser::own_attributes(pugi::xml_node element, std::string_view own,
                                                 std::vector<Note>& notes, bool keep_vagus) {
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

// True when `child` is a core element named `local` (BML's own structure inside behaviours
// is unprefixed core, or in the parent's namespace).
bool Parser::is_core_child(pugi::xml_node child, std::string_view local) {
  const QName name = split_name(child.name());
  if (name.local != local) return false;
  const std::optional<std::string_view> ns = namespace_of(child, name.prefix);
  return ns && classify(*ns) == NsClass::Core;
}

bool Parser::is_core_element(pugi::xml_node child) {
  const QName name = split_name(child.name());
  const std::optional<std::string_view> ns = namespace_of(child, name.prefix);
  return ns && classify(*ns) == NsClass::Core;
}

}  // namespace vagus::bml::detail
