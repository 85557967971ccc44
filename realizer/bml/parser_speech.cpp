// The parser's speech: the words and <sync> markers of a <speech>'s <text>, and its language.
#include <pugixml.hpp>

#include <algorithm>
#include <cctype>
#include <cstddef>
#include <functional>
#include <set>
#include <string>
#include <string_view>

#include "lexical.h"
#include "parser_detail.h"
#include "vagus/bml/ast.h"

namespace vagus::bml::detail {

namespace {

constexpr std::size_t kMaxLanguageTagBytes = 35;  // longest well-formed BCP 47 tag in practice

// <sync> markers in all speeches of a block. Each becomes a sync point that references and the
// synthesiser's marks are matched against; 1,024 is one every few words at
// kMaxSpeechBytesPerBlock. More: PARSING_FAILURE, no block.
constexpr std::size_t kMaxSpeechSyncsPerBlock = 1024;

// BCP 47 shape: alphanumeric subtags of 1..8 characters separated by '-', the first letters.
bool is_language_tag(std::string_view tag) {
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

}  // namespace

// The language of a speech: xml:lang on the element or the nearest ancestor (XML scoping:
// <speech>, <required>, <bml>), kept lower-cased as attributes["xml:lang"] for the voice.
void Parser::speech_language(pugi::xml_node element, Behaviour& behaviour, const std::string& wid) {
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

bool Parser::parse_speech(pugi::xml_node element, Behaviour& behaviour,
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
void Parser::collect_speech(pugi::xml_node node, Behaviour& behaviour,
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

}  // namespace vagus::bml::detail
