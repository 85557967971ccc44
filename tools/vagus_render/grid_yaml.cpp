// vagus_grid, YAML: a YAML grid converted into the JSON tree the grid reader validates, with
// the line of every node, its size and depth bounded before anything is built.
#include "grid_detail.h"

#include <cctype>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

namespace vagus::grid::detail {
namespace {

using nlohmann::json;

// ---- YAML grids: converted into the JSON tree the reader validates ----

// UTF-8 as nlohmann::json accepts it (RFC 3629: no overlong forms, no surrogates, at most
// U+10FFFF). A JSON grid is checked by its parser; a YAML scalar passes through yaml-cpp
// byte for byte, and a string json cannot dump must not reach item_parameters.
bool valid_utf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    std::size_t n = 0;
    std::uint32_t cp = 0, min = 0;
    if (c < 0x80) { ++i; continue; }
    if ((c & 0xe0) == 0xc0) { n = 1; cp = c & 0x1fu; min = 0x80; }
    else if ((c & 0xf0) == 0xe0) { n = 2; cp = c & 0x0fu; min = 0x800; }
    else if ((c & 0xf8) == 0xf0) { n = 3; cp = c & 0x07u; min = 0x10000; }
    else return false;
    for (std::size_t k = 1; k <= n; ++k) {
      if (i + k >= s.size()) return false;
      const auto d = static_cast<unsigned char>(s[i + k]);
      if ((d & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (d & 0x3fu);
    }
    if (cp < min || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return false;
    i += n + 1;
  }
  return true;
}

bool all_of_chars(std::string_view s, const char* set) {
  return !s.empty() && s.find_first_not_of(set) == std::string_view::npos;
}

// A plain scalar resolved by the YAML 1.2 core schema (10.3.2): null, bool, int (decimal,
// 0o octal, 0x hex), float (with .inf / .nan); anything else is a string. Integers stay
// integers, unsigned when not negative, as nlohmann::json reads them from JSON text; an
// integer beyond 64 bits becomes a float, as in JSON. nullopt: a number out of range.
std::optional<json> core_scalar(const std::string& s) {
  if (s.empty() || s == "~" || s == "null" || s == "Null" || s == "NULL") return json(nullptr);
  if (s == "true" || s == "True" || s == "TRUE") return json(true);
  if (s == "false" || s == "False" || s == "FALSE") return json(false);
  const bool negative = s[0] == '-';
  const std::string_view digits = std::string_view(s).substr(s[0] == '-' || s[0] == '+' ? 1 : 0);
  auto radix = [&](std::string_view body, int base) -> std::optional<json> {
    std::uint64_t u = 0;
    const auto r = std::from_chars(body.data(), body.data() + body.size(), u, base);
    if (r.ec == std::errc() && r.ptr == body.data() + body.size()) {
      if (!negative) return json(u);
      if (u <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()) + 1u)
        return json(u == 0 ? std::int64_t{0} : -static_cast<std::int64_t>(u - 1u) - 1);
    }
    double d = 0.0;  // beyond 64 bits: a float, as nlohmann::json reads such a JSON integer
    for (char c : body) {
      const int digit = std::tolower(static_cast<unsigned char>(c));
      d = d * base + (std::isdigit(digit) ? digit - '0' : digit - 'a' + 10);
    }
    return json(negative ? -d : d);
  };
  if (all_of_chars(digits, "0123456789")) return radix(digits, 10);
  if (s.size() > 2 && s[0] == '0' && s[1] == 'o' && all_of_chars(std::string_view(s).substr(2), "01234567"))
    return radix(std::string_view(s).substr(2), 8);
  if (s.size() > 2 && s[0] == '0' && s[1] == 'x' &&
      all_of_chars(std::string_view(s).substr(2), "0123456789abcdefABCDEF"))
    return radix(std::string_view(s).substr(2), 16);
  if (digits == ".inf" || digits == ".Inf" || digits == ".INF")
    return json(negative ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity());
  if (s == ".nan" || s == ".NaN" || s == ".NAN") return json(std::numeric_limits<double>::quiet_NaN());
  // [-+]? ( \. [0-9]+ | [0-9]+ ( \. [0-9]* )? ) ( [eE] [-+]? [0-9]+ )?
  std::size_t i = 0, mantissa = 0;
  auto run = [&] {
    const std::size_t from = i;
    while (i < digits.size() && std::isdigit(static_cast<unsigned char>(digits[i]))) ++i;
    return i - from;
  };
  mantissa += run();
  if (i < digits.size() && digits[i] == '.') {
    ++i;
    const std::size_t frac = run();
    if (mantissa == 0 && frac == 0) return json(s);
    mantissa += frac;
  }
  if (mantissa == 0) return json(s);
  if (i < digits.size() && (digits[i] == 'e' || digits[i] == 'E')) {
    ++i;
    if (i < digits.size() && (digits[i] == '+' || digits[i] == '-')) ++i;
    if (run() == 0) return json(s);
  }
  if (i != digits.size()) return json(s);
  double d = 0.0;
  // from_chars reads no leading '+' (and is locale-free, unlike strtod): the text after the
  // sign, then the sign.
  const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), d);
  if (r.ec != std::errc() || r.ptr != digits.data() + digits.size()) return std::nullopt;
  return json(negative ? -d : d);
}

int line_of(const YAML::Node& node, int fallback) {
  const int line = node.Mark().line;
  return line >= 0 ? line + 1 : fallback;
}

// Counts the tree as reading it would walk it, aliases expanded, and stops at the first node
// past kMaxYamlNodes or kMaxYamlDepth: the walk costs at most that many steps and allocates
// nothing that lasts, so an alias bomb is refused before any of it is copied.
bool yaml_size_ok(const YAML::Node& node, int depth, std::size_t& nodes, int line, const std::string& file,
                  std::vector<std::string>& errors) {
  line = line_of(node, line);
  if (++nodes > kMaxYamlNodes) {
    errors.push_back(file + ":" + std::to_string(line) + ": more than " + std::to_string(kMaxYamlNodes) +
                     " YAML nodes once aliases are expanded (kMaxYamlNodes): an alias bomb?");
    return false;
  }
  if (!node.IsSequence() && !node.IsMap()) return true;
  if (depth >= kMaxYamlDepth) {
    errors.push_back(file + ":" + std::to_string(line) + ": collections nested deeper than " +
                     std::to_string(kMaxYamlDepth) + " (kMaxYamlDepth)");
    return false;
  }
  for (auto it = node.begin(); it != node.end(); ++it) {
    if (node.IsMap()) {
      if (!yaml_size_ok(it->first, depth + 1, nodes, line, file, errors) ||
          !yaml_size_ok(it->second, depth + 1, nodes, line, file, errors))
        return false;
    } else if (!yaml_size_ok(*it, depth + 1, nodes, line, file, errors)) {
      return false;
    }
  }
  return true;
}

class YamlConverter {
 public:
  YamlConverter(const std::string& file, LineMap& lines, std::vector<std::string>& errors)
      : file_(file), lines_(lines), errors_(errors) {}

  // The node as JSON; sets failed() and reports instead of throwing. The tree has passed
  // yaml_size_ok: its size and depth are bounded.
  json convert(const YAML::Node& node, const std::string& pointer, int line) {
    lines_.emplace(pointer, line);
    const std::string& tag = node.Tag();
    switch (node.Type()) {
      case YAML::NodeType::Null:  // a plain null, ~ or nothing; a tagged one is a Scalar
        return nullptr;
      case YAML::NodeType::Scalar:
        return scalar(node, tag, pointer, line);
      case YAML::NodeType::Sequence: {
        if (!collection(tag, kSeq, pointer, line)) return nullptr;
        json out = json::array();
        std::size_t i = 0;
        for (auto it = node.begin(); it != node.end(); ++it, ++i)
          out.push_back(convert(*it, pointer + "/" + std::to_string(i), line_of(*it, line)));
        return out;
      }
      case YAML::NodeType::Map: {
        if (!collection(tag, kMap, pointer, line)) return nullptr;
        json out = json::object();
        for (auto it = node.begin(); it != node.end(); ++it) {
          const int keyLine = line_of(it->first, line);
          if (!it->first.IsScalar()) {
            report(keyLine, pointer, "a key must be a string, not " +
                                         std::string(it->first.IsNull() ? "null" : "a collection"));
            continue;
          }
          const std::string& key = it->first.Scalar();
          const std::string child = pointer + "/" + key;
          if (!valid_utf8(key)) {
            report(keyLine, pointer, "a key is not valid UTF-8");
            continue;
          }
          if (key == "<<" && it->first.Tag() == "?") {
            report(keyLine, child, "merge keys are not read: write the fields out (anchors and aliases are read)");
            continue;
          }
          if (out.contains(key)) {
            report(keyLine, child, "duplicate key (first on line " + std::to_string(lines_[child]) + ")");
            continue;
          }
          // The entry's line is its key's: a block value starts on the line after it.
          out[key] = convert(it->second, child, keyLine);
        }
        return out;
      }
      case YAML::NodeType::Undefined: break;
    }
    report(line, pointer, "not a YAML node");
    return nullptr;
  }

  bool failed() const { return failed_; }

 private:
  // The core schema's tags as yaml-cpp resolves "!!str" and the others; "?" is a plain node
  // (resolved by its text), "!" a quoted or block scalar, or a collection without a tag.
  static constexpr std::string_view kCore = "tag:yaml.org,2002:";
  static constexpr const char* kStr = "tag:yaml.org,2002:str";
  static constexpr const char* kNull = "tag:yaml.org,2002:null";
  static constexpr const char* kBool = "tag:yaml.org,2002:bool";
  static constexpr const char* kInt = "tag:yaml.org,2002:int";
  static constexpr const char* kFloat = "tag:yaml.org,2002:float";
  static constexpr const char* kSeq = "tag:yaml.org,2002:seq";
  static constexpr const char* kMap = "tag:yaml.org,2002:map";

  void report(int line, const std::string& pointer, const std::string& message) {
    failed_ = true;
    errors_.push_back(file_ + ":" + std::to_string(line) + ": " + (pointer.empty() ? "/" : pointer) + ": " + message);
  }

  bool collection(const std::string& tag, const char* own, const std::string& pointer, int line) {
    if (tag != "?" && tag != "!" && tag != own) {
      report(line, pointer, "unsupported tag '" + tag + "'");
      return false;
    }
    return true;
  }

  json scalar(const YAML::Node& node, const std::string& tag, const std::string& pointer, int line) {
    const std::string& text = node.Scalar();
    if (!valid_utf8(text)) {
      report(line, pointer, "not valid UTF-8");
      return nullptr;
    }
    // Quoted and block scalars ("!") are strings whatever they hold: "true" stays a string.
    if (tag == "!" || tag == kStr) return text;
    const std::optional<json> v = core_scalar(text);
    if (!v) {
      report(line, pointer, "number '" + text + "' out of range");
      return nullptr;
    }
    if (tag == "?") return *v;
    // An explicit core tag must agree with what the text resolves to (!!float 1 is 1.0).
    if (tag == kNull || tag == kBool || tag == kInt || tag == kFloat) {
      if (tag == kNull && v->is_null()) return nullptr;
      if (tag == kBool && v->is_boolean()) return *v;
      if (tag == kInt && v->is_number_integer()) return *v;
      if (tag == kFloat && v->is_number()) return v->get<double>();
      report(line, pointer, "'" + text + "' is not a !!" + tag.substr(kCore.size()));
      return nullptr;
    }
    report(line, pointer, "unsupported tag '" + tag + "'");
    return nullptr;
  }

  const std::string& file_;
  LineMap& lines_;
  std::vector<std::string>& errors_;
  bool failed_ = false;
};

// Counts documents and nothing else: the first pass over a YAML grid.
class YamlEventsIgnored : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark&) override {}
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

// How many documents `text` holds, counting no further than 2. YAML::LoadAll is not used: in
// yaml-cpp 0.7 (Debian's) it never returns on some malformed input (a `,` on a line of its own),
// where the parser reports a document without consuming a token, and it grows a vector of
// null nodes until memory runs out (fixed upstream in yaml-cpp PR 1319). Parser exceptions
// pass through.
int yaml_documents_up_to_two(const std::string& text) {
  std::istringstream in(text);
  YAML::Parser parser(in);
  YamlEventsIgnored ignored;
  int documents = 0;
  while (documents < 2 && parser.HandleNextDocument(ignored)) ++documents;
  return documents;
}


}  // namespace

// The YAML text as the JSON tree of the grid reader, with the line of every pointer.
// nullopt when it is not YAML or breaks a rule above (the errors say why and where).
std::optional<json> yaml_to_json(std::string_view text, const std::string& file, LineMap& lines,
                                 std::vector<std::string>& errors) {
  YAML::Node root;
  try {
    const std::string owned(text);
    const int count = yaml_documents_up_to_two(owned);
    if (count != 1) {
      // More than one, or input the parser keeps reporting as documents without reading on.
      errors.push_back(file + ":1: not YAML: " +
                       (count == 0 ? std::string("no document") : "one document wanted, found more"));
      return std::nullopt;
    }
    root = YAML::Load(owned);
  } catch (const YAML::DeepRecursion& e) {  // its own message is not about the depth
    errors.push_back(file + ":" + std::to_string(e.mark.line >= 0 ? e.mark.line + 1 : 1) +
                     ": not YAML: collections nested deeper than the parser's limit (" +
                     std::to_string(e.depth()) + ")");
    return std::nullopt;
  } catch (const YAML::ParserException& e) {
    errors.push_back(file + ":" + std::to_string(e.mark.line >= 0 ? e.mark.line + 1 : 1) + ": not YAML: " + e.msg);
    return std::nullopt;
  } catch (const YAML::Exception& e) {
    errors.push_back(file + ":1: not YAML: " + e.msg);
    return std::nullopt;
  }
  YamlConverter converter(file, lines, errors);
  try {
    std::size_t nodes = 0;
    if (!yaml_size_ok(root, 0, nodes, 1, file, errors)) return std::nullopt;
    json out = converter.convert(root, "", line_of(root, 1));
    if (converter.failed()) return std::nullopt;
    return out;
  } catch (const YAML::Exception& e) {  // yaml-cpp's accessors throw on a broken tree
    errors.push_back(file + ":" + std::to_string(e.mark.line >= 0 ? e.mark.line + 1 : 1) + ": not YAML: " + e.msg);
    return std::nullopt;
  }
}

}  // namespace vagus::grid::detail
