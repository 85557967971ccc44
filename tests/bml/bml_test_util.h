// Helpers shared by the BML parser tests.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <string_view>

#include "vagus/bml/ast.h"

namespace vagus::bml::test {

// Wraps behaviours in a <bml id="b1"> block with the core, core extensions and vg namespaces.
inline std::string block(std::string_view body, std::string_view attributes = "") {
  return std::string(
             "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" "
             "xmlns:ext=\"http://www.bml-initiative.org/bml/coreextensions-1.0\" "
             "xmlns:vg=\"urn:vagus:bml:1.0\" id=\"b1\"") +
         (attributes.empty() ? "" : " ") + std::string(attributes) + ">" + std::string(body) +
         "</bml>";
}

inline const Behaviour* find_behaviour(const ParseResult& result, std::string_view id) {
  if (!result.block) return nullptr;
  for (const Behaviour& b : result.block->behaviours) {
    if (b.id == id) return &b;
  }
  return nullptr;
}

inline const SyncSpec* find_sync(const Behaviour& b, std::string_view sync) {
  for (const SyncSpec& s : b.timing) {
    if (s.sync == sync) return &s;
  }
  return nullptr;
}

inline std::string attribute(const Behaviour& b, const std::string& name) {
  const auto it = b.attributes.find(name);
  return it == b.attributes.end() ? std::string("<absent>") : it->second;
}

inline int count_warnings(const ParseResult& result, WarningType type) {
  return static_cast<int>(std::count_if(result.warnings.begin(), result.warnings.end(),
                                        [&](const Warning& w) { return w.type == type; }));
}

// The first warning of `type` whose id is `id`, or nullptr.
inline const Warning* find_warning(const ParseResult& result, WarningType type,
                                   std::string_view id) {
  for (const Warning& w : result.warnings) {
    if (w.type == type && w.id == id) return &w;
  }
  return nullptr;
}

inline bool contains(std::string_view text, std::string_view part) {
  return text.find(part) != std::string_view::npos;
}

// True when some warning of `type` for `id` mentions `part`.
inline bool has_warning(const ParseResult& result, WarningType type, std::string_view id,
                        std::string_view part) {
  return std::any_of(result.warnings.begin(), result.warnings.end(), [&](const Warning& w) {
    return w.type == type && w.id == id && contains(w.description, part);
  });
}

// Prints the warnings of a result, for failure messages.
inline std::string dump(const ParseResult& result) {
  std::string out;
  for (const Warning& w : result.warnings) {
    out += std::string(warning_type_name(w.type)) + " [" + w.id + "] " + w.description + "\n";
  }
  return out;
}

}  // namespace vagus::bml::test
