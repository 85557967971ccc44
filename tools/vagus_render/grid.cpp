#include "grid.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <variant>

#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <glm/gtc/matrix_transform.hpp>
#include <nlohmann/json.hpp>
#include <openssl/evp.h>
#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/yaml.h>

#include "vagus/assets.h"
#include "vagus/character_io.h"
#include "vagus/expressions.h"
#include "vagus/image_io.h"
#include "vagus/media/video_writer.h"
#include "vagus/realizer.h"
#include "vagus/rig.h"
#include "vagus/sidecar.h"
#include "vagus/xml_escape.h"

namespace vagus::grid {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// ---- small text helpers ----

// Shortest decimal text that reads back as the same float (std::to_chars: the same on every
// platform, fixed notation unless the exponent form is shorter).
std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, static_cast<float>(v));
  return std::string(buf, r.ptr);
}

// A name as a file-name and BML-id safe slug part: lower-case letters and digits, '-' for
// anything else (runs collapsed).
std::string slug(std::string_view name) {
  std::string out;
  for (char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u)) out += static_cast<char>(std::tolower(u));
    else if (c == '.') out += 'p';
    else if (!out.empty() && out.back() != '-') out += '-';
  }
  while (!out.empty() && out.back() == '-') out.pop_back();
  return out.empty() ? "x" : out;
}

std::string hex64(std::uint64_t v, int digits) {
  static const char* kHex = "0123456789abcdef";
  std::string s(static_cast<std::size_t>(digits), '0');
  for (int i = digits - 1; i >= 0; --i, v >>= 4) s[static_cast<std::size_t>(i)] = kHex[v & 15u];
  return s;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

int line_of_offset(std::string_view text, std::size_t offset) {
  offset = std::min(offset, text.size());
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(offset), '\n'));
}

// The manifest's word for an item's autonomic signs.
const char* autonomic_kind(const Autonomic& a) {
  return a.mode ? ans_mode_name(*a.mode) : "explicit";
}

const char* kind_name(Identity::Kind k) {
  switch (k) {
    case Identity::Kind::Mean: return "mean";
    case Identity::Kind::Random: return "random";
    case Identity::Kind::Weights: break;
  }
  return "weights";
}

// ---- the grid reader: every problem collected with its JSON pointer ----

// The line (1-based) of each node of a YAML grid, by the JSON pointer the reader builds for it
// (pointer + "/" + key, unescaped, as Reader's callers do; "" is the root).
using LineMap = std::map<std::string, int>;

class Reader {
 public:
  Reader(std::string file, std::vector<std::string>& errors, const LineMap* lines = nullptr)
      : file_(std::move(file)), errors_(errors), lines_(lines) {}

  void error(const std::string& pointer, const std::string& message) {
    std::string where = file_;
    if (const int line = line_of(pointer); line > 0) where += ":" + std::to_string(line);
    errors_.push_back(where + ": " + (pointer.empty() ? std::string("/") : pointer) + ": " + message);
  }

  // A missing field ("/autonomic/0/parasympathetic: required") has no node: its nearest
  // ancestor's line is where it belongs.
  int line_of(std::string pointer) const {
    if (!lines_) return 0;
    for (;;) {
      if (const auto it = lines_->find(pointer); it != lines_->end()) return it->second;
      if (pointer.empty()) return 0;
      pointer.erase(pointer.rfind('/'));
    }
  }

  // Fields of an object not among `known` are errors: a typo must never be silent.
  void only(const json& object, const std::string& pointer, std::initializer_list<const char*> known) {
    for (auto it = object.begin(); it != object.end(); ++it) {
      bool ok = false;
      for (const char* k : known) ok = ok || it.key() == k;
      if (!ok) {
        std::string list;
        for (const char* k : known) list += std::string(list.empty() ? "" : ", ") + k;
        error(pointer + "/" + it.key(), "unknown field (known: " + list + ")");
      }
    }
  }

  std::optional<double> number(const json& v, const std::string& pointer, double lo, double hi) {
    if (!v.is_number()) {
      error(pointer, "wants a number, got " + std::string(v.type_name()));
      return std::nullopt;
    }
    const double d = v.get<double>();
    if (!(d >= lo && d <= hi)) {
      error(pointer, "value " + num(d) + " outside " + num(lo) + " .. " + num(hi));
      return std::nullopt;
    }
    return d;
  }

  std::optional<std::uint64_t> integer(const json& v, const std::string& pointer) {
    if (v.is_number_unsigned()) return v.get<std::uint64_t>();
    if (v.is_number_integer() && v.get<std::int64_t>() >= 0) return static_cast<std::uint64_t>(v.get<std::int64_t>());
    error(pointer, "wants a non-negative integer");
    return std::nullopt;
  }

  std::optional<std::string> string(const json& v, const std::string& pointer) {
    if (!v.is_string() || v.get<std::string>().empty()) {
      error(pointer, "wants a non-empty string");
      return std::nullopt;
    }
    return v.get<std::string>();
  }

  std::optional<bool> boolean(const json& v, const std::string& pointer) {
    if (!v.is_boolean()) {
      error(pointer, "wants true or false");
      return std::nullopt;
    }
    return v.get<bool>();
  }

  // An axis: one value or an array of values, each read by `read`; empty arrays are errors.
  template <typename F>
  void axis(const json& v, const std::string& pointer, F read) {
    if (!v.is_array()) {
      read(v, pointer);
      return;
    }
    if (v.empty()) error(pointer, "an axis needs at least one value");
    if (v.size() > kMaxAxisValues) {
      error(pointer, "more than " + std::to_string(kMaxAxisValues) + " values");
      return;
    }
    for (std::size_t i = 0; i < v.size(); ++i) read(v[i], pointer + "/" + std::to_string(i));
  }

 private:
  std::string file_;
  std::vector<std::string>& errors_;
  const LineMap* lines_;
};

template <typename T>
void unique_names(Reader& r, const std::vector<T>& values, const std::string& pointer) {
  std::set<std::string> seen;
  for (const auto& v : values)
    if (!seen.insert(slug(v.name)).second)
      r.error(pointer, "two values named '" + v.name + "' (names must differ after slugging)");
}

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

}  // namespace

// ---- parsing ----

GridSyntax grid_syntax_of(const std::string& file) {
  const std::string ext = lower(fs::path(file).extension().string());
  return ext == ".yaml" || ext == ".yml" ? GridSyntax::Yaml : GridSyntax::Json;
}

GridReadResult parse_grid(std::string_view text, const std::string& file, GridSyntax syntax) {
  GridReadResult result;
  std::vector<std::string>& errors = result.errors;
  if (text.size() > kMaxGridFileBytes) {
    errors.push_back(file + ": larger than " + std::to_string(kMaxGridFileBytes) + " bytes");
    return result;
  }
  if (syntax == GridSyntax::Auto) syntax = grid_syntax_of(file);
  json root;
  LineMap lines;  // YAML only: JSON field errors name the pointer alone
  if (syntax == GridSyntax::Yaml) {
    auto converted = yaml_to_json(text, file, lines, errors);
    if (!converted) return result;
    root = std::move(*converted);
  } else {
    try {
      root = json::parse(text.begin(), text.end());
    } catch (const json::parse_error& e) {
      errors.push_back(file + ":" + std::to_string(line_of_offset(text, e.byte > 0 ? e.byte - 1 : 0)) +
                       ": not JSON: " + e.what());
      return result;
    } catch (const json::exception& e) {  // e.g. out_of_range: a number beyond a double
      errors.push_back(file + ": not a usable JSON grid: " + e.what());
      return result;
    }
  }
  Reader r(file, errors, syntax == GridSyntax::Yaml ? &lines : nullptr);
  if (!root.is_object()) {
    r.error("", syntax == GridSyntax::Yaml ? "a grid is a YAML mapping" : "a grid is a JSON object");
    return result;
  }
  r.only(root, "", {"format", "version", "name", "description", "expressions", "emotions",
                    "intensities", "autonomic", "identities", "views", "lights", "seed", "output",
                    "performance"});
  if (!root.contains("format") || root["format"] != kGridFormat)
    r.error("/format", std::string("must be \"") + kGridFormat + "\"");
  if (!root.contains("version") || root["version"] != kGridVersion)
    r.error("/version", "must be " + std::to_string(kGridVersion));

  Grid g;
  g.file = file;
  if (root.contains("name"))
    if (auto s = r.string(root["name"], "/name")) g.name = *s;
  if (root.contains("description")) {
    if (root["description"].is_string()) g.description = root["description"].get<std::string>();
    else r.error("/description", "wants a string");
  }

  // User bundles first: the emotions axis may name them.
  ExpressionLibrary library = ExpressionLibrary::with_builtin();
  const ExpressionLibrary builtin = library;
  if (root.contains("expressions")) {
    const json& dirs = root["expressions"];
    if (!dirs.is_array()) {
      r.error("/expressions", "wants an array of directories");
    } else {
      for (std::size_t i = 0; i < dirs.size(); ++i) {
        const std::string p = "/expressions/" + std::to_string(i);
        auto d = r.string(dirs[i], p);
        if (!d) continue;
        fs::path dir(*d);
        if (dir.is_relative()) dir = fs::path(file).parent_path() / dir;
        std::error_code ec;
        if (!fs::is_directory(dir, ec)) {
          r.error(p, "'" + dir.string() + "' is not a directory");
          continue;
        }
        g.expressionDirectories.push_back(dir.lexically_normal().string());
        library.add_directory(dir);
      }
    }
  }
  if (root.contains("emotions")) {
    g.emotions.clear();
    r.axis(root["emotions"], "/emotions", [&](const json& v, const std::string& p) {
      auto s = r.string(v, p);
      if (!s) return;
      const std::string name = lower(*s);
      if (name != "neutral") {
        std::string reason;
        const ExpressionBundle* b = library.find(name, &reason);
        if (!b) {
          r.error(p, "unknown emotion '" + *s + "': " + reason + " (or \"neutral\")");
          return;
        }
        g.emotions.push_back(b->name);  // aliases resolve to the bundle's own name
        const ExpressionBundle* same = builtin.find(b->name);
        if (!same || same->file != b->file) g.userBundles.push_back(*b);
        return;
      }
      g.emotions.push_back(name);
    });
    std::set<std::string> seen;
    for (const auto& e : g.emotions)
      if (!seen.insert(e).second) r.error("/emotions", "'" + e + "' given twice (aliases count)");
  }

  if (root.contains("intensities")) {
    g.intensities.clear();
    r.axis(root["intensities"], "/intensities", [&](const json& v, const std::string& p) {
      if (auto d = r.number(v, p, 0.0, 1.0)) g.intensities.push_back(static_cast<float>(*d));
    });
    std::set<float> seen;
    for (float f : g.intensities)
      if (!seen.insert(f).second) r.error("/intensities", "intensity " + num(f) + " given twice");
  }

  if (root.contains("autonomic")) {
    r.axis(root["autonomic"], "/autonomic", [&](const json& v, const std::string& p) {
      Autonomic a;
      if (v.is_string()) {
        const std::string s = lower(v.get<std::string>());
        const auto mode = parse_ans_mode(s);
        if (!mode) {
          r.error(p, "'" + v.get<std::string>() +
                         "' is not consistent, inconsistent or none (or an object with tones)");
          return;
        }
        a.mode = *mode;
        a.name = ans_mode_name(*mode);
      } else if (v.is_object()) {
        r.only(v, p, {"name", "sympathetic", "parasympathetic"});
        a.mode = std::nullopt;
        std::optional<double> s, q;
        if (v.contains("sympathetic")) s = r.number(v["sympathetic"], p + "/sympathetic", 0, 100);
        else r.error(p + "/sympathetic", "required (0..100)");
        if (v.contains("parasympathetic")) q = r.number(v["parasympathetic"], p + "/parasympathetic", 0, 100);
        else r.error(p + "/parasympathetic", "required (0..100)");
        if (!s || !q) return;
        a.sympathetic = static_cast<float>(*s);
        a.parasympathetic = static_cast<float>(*q);
        a.name = "S" + num(*s) + "-P" + num(*q);
        if (v.contains("name"))
          if (auto n = r.string(v["name"], p + "/name")) a.name = *n;
      } else {
        r.error(p, "wants \"consistent\", \"inconsistent\", \"none\" or {sympathetic, parasympathetic}");
        return;
      }
      g.autonomic.push_back(a);
    });
    unique_names(r, g.autonomic, "/autonomic");
  }
  if (g.autonomic.empty()) g.autonomic.push_back({"consistent", AnsMode::Consistent, 0, 0});

  if (root.contains("identities")) {
    r.axis(root["identities"], "/identities", [&](const json& v, const std::string& p) {
      if (v.is_string() && v.get<std::string>() == "mean") {
        g.identities.push_back({"mean", Identity::Kind::Mean, 0, 1.0f, {}, -1.0f});
        return;
      }
      if (!v.is_object()) {
        r.error(p, "wants \"mean\" or an object (seed, random, weights, melanin)");
        return;
      }
      r.only(v, p, {"name", "seed", "random", "sigma", "weights", "melanin"});
      Identity id;
      float melanin = -1.0f;
      if (v.contains("melanin"))
        if (auto d = r.number(v["melanin"], p + "/melanin", 0, 1)) melanin = static_cast<float>(*d);
      float sigma = 1.0f;
      if (v.contains("sigma"))
        if (auto d = r.number(v["sigma"], p + "/sigma", 0, 10)) sigma = static_cast<float>(*d);
      std::optional<std::string> name;
      if (v.contains("name")) name = r.string(v["name"], p + "/name");
      const int kinds = int(v.contains("seed")) + int(v.contains("weights"));
      if (kinds > 1) {
        r.error(p, "give seed (random) or weights (named), not both");
        return;
      }
      if (v.contains("random")) {
        // {"random": n, "seed": first}: n seeded random identities, seeds first .. first+n-1.
        auto n = r.integer(v["random"], p + "/random");
        std::uint64_t first = 1;
        if (v.contains("seed"))
          if (auto s = r.integer(v["seed"], p + "/seed")) first = *s;
        if (v.contains("weights")) r.error(p + "/weights", "not with random");
        if (name) r.error(p + "/name", "random identities are named r<seed>");
        if (!n || *n == 0 || *n > kMaxAxisValues) {
          if (n) r.error(p + "/random", "wants 1 .. " + std::to_string(kMaxAxisValues));
          return;
        }
        for (std::uint64_t k = 0; k < *n; ++k)
          g.identities.push_back({"r" + std::to_string(first + k), Identity::Kind::Random,
                                  first + k, sigma, {}, melanin});
        return;
      }
      id.melanin = melanin;
      id.sigma = sigma;
      if (v.contains("seed")) {
        auto s = r.integer(v["seed"], p + "/seed");
        if (!s) return;
        id.kind = Identity::Kind::Random;
        id.seed = *s;
        id.name = name ? *name : "r" + std::to_string(*s);
      } else if (v.contains("weights")) {
        const json& w = v["weights"];
        if (!w.is_array() || w.size() > kMaxIdentityWeights) {
          r.error(p + "/weights", "wants an array of at most " + std::to_string(kMaxIdentityWeights) + " numbers");
          return;
        }
        for (std::size_t i = 0; i < w.size(); ++i)
          if (auto d = r.number(w[i], p + "/weights/" + std::to_string(i), -10, 10))
            id.weights.push_back(static_cast<float>(*d));
        if (!name) {
          r.error(p + "/name", "named identities (weights) need a name");
          return;
        }
        id.kind = Identity::Kind::Weights;
        id.name = *name;
      } else {
        id.kind = Identity::Kind::Mean;
        id.name = name ? *name : (melanin >= 0 ? "mean-m" + num(melanin) : "mean");
      }
      g.identities.push_back(id);
    });
    unique_names(r, g.identities, "/identities");
  }
  if (g.identities.empty()) g.identities.push_back({"mean", Identity::Kind::Mean, 0, 1.0f, {}, -1.0f});

  if (root.contains("views")) {
    r.axis(root["views"], "/views", [&](const json& v, const std::string& p) {
      View view;
      if (v.is_string()) {
        const std::string s = v.get<std::string>();
        // The renderer's presets, at camera_preset's own angles (0.61 and 1.5708 rad), so a
        // preset view here frames the face exactly as vagus-render --view does.
        if (s == "front") view = {"front", 0.0f, 0.0f, 1.0f};
        else if (s == "three-quarter") view = {"three-quarter", glm::degrees(0.61f), 0.0f, 1.0f};
        else if (s == "profile") view = {"profile", glm::degrees(1.5708f), 0.0f, 1.0f};
        else {
          r.error(p, "'" + s + "' is not front, three-quarter or profile (or {name, yaw, pitch, zoom})");
          return;
        }
      } else if (v.is_object()) {
        r.only(v, p, {"name", "yaw", "pitch", "zoom"});
        if (auto n = v.contains("name") ? r.string(v["name"], p + "/name") : std::nullopt) view.name = *n;
        else if (!v.contains("name")) r.error(p + "/name", "required");
        if (v.contains("yaw"))
          if (auto d = r.number(v["yaw"], p + "/yaw", -180, 180)) view.yawDegrees = static_cast<float>(*d);
        if (v.contains("pitch"))
          if (auto d = r.number(v["pitch"], p + "/pitch", -80, 80)) view.pitchDegrees = static_cast<float>(*d);
        if (v.contains("zoom"))
          if (auto d = r.number(v["zoom"], p + "/zoom", 0.1, 20)) view.zoom = static_cast<float>(*d);
        if (view.name.empty()) return;
      } else {
        r.error(p, "wants a preset name or {name, yaw, pitch, zoom}");
        return;
      }
      g.views.push_back(view);
    });
    unique_names(r, g.views, "/views");
  }
  if (g.views.empty()) g.views.push_back({"front", 0.0f, 0.0f, 1.0f});

  if (root.contains("lights")) {
    r.axis(root["lights"], "/lights", [&](const json& v, const std::string& p) {
      Light l;
      if (v.is_number()) {
        auto d = r.number(v, p, 0.001, 1e6);
        if (!d) return;
        l.luminance = static_cast<float>(*d);
        l.name = "L" + num(*d);
      } else if (v.is_object()) {
        r.only(v, p, {"name", "luminance", "exposure", "keyIntensity", "sceneExposure"});
        if (v.contains("luminance"))
          if (auto d = r.number(v["luminance"], p + "/luminance", 0.001, 1e6)) l.luminance = static_cast<float>(*d);
        if (v.contains("exposure"))
          if (auto d = r.number(v["exposure"], p + "/exposure", 0.01, 100)) l.exposure = static_cast<float>(*d);
        if (v.contains("keyIntensity"))
          if (auto d = r.number(v["keyIntensity"], p + "/keyIntensity", 0.01, 100)) l.keyIntensity = static_cast<float>(*d);
        if (v.contains("sceneExposure"))
          if (auto b = r.boolean(v["sceneExposure"], p + "/sceneExposure")) l.sceneExposure = *b;
        l.name = "L" + num(l.luminance);
        if (v.contains("name"))
          if (auto n = r.string(v["name"], p + "/name")) l.name = *n;
      } else {
        r.error(p, "wants a luminance (cd/m2) or {name, luminance, exposure, keyIntensity, sceneExposure}");
        return;
      }
      g.lights.push_back(l);
    });
    unique_names(r, g.lights, "/lights");
  }
  if (g.lights.empty()) g.lights.push_back({"L100", kDefaultLuminance, 0.0f, 0.0f, false});

  if (root.contains("seed")) {
    g.seeds.clear();
    r.axis(root["seed"], "/seed", [&](const json& v, const std::string& p) {
      if (auto s = r.integer(v, p)) g.seeds.push_back(*s);
    });
    std::set<std::uint64_t> seen;
    for (auto s : g.seeds)
      if (!seen.insert(s).second) r.error("/seed", "seed " + std::to_string(s) + " given twice");
  }

  if (root.contains("output")) {
    const json& o = root["output"];
    if (!o.is_object()) {
      r.error("/output", "wants an object");
    } else {
      r.only(o, "/output", {"still", "video", "size", "fps", "samples", "fxaa", "crf", "character"});
      if (o.contains("still")) {
        if (o["still"].is_boolean()) g.still = o["still"].get<bool>();
        else if (auto d = r.number(o["still"], "/output/still", 0, kMaxItemTime)) g.stillTime = *d;
      }
      if (o.contains("video")) {
        if (o["video"].is_boolean() && !o["video"].get<bool>()) {
          g.video = false;
        } else if (auto d = r.number(o["video"], "/output/video", 0.001, kMaxItemTime)) {
          g.video = true;
          g.videoDuration = *d;
        }
      }
      if (o.contains("size")) {
        const json& s = o["size"];
        int w = 0, h = 0;
        bool ok = false;
        if (s.is_string()) {
          char tail = 0;
          ok = std::sscanf(s.get<std::string>().c_str(), "%dx%d%c", &w, &h, &tail) == 2;
        } else if (s.is_array() && s.size() == 2 && s[0].is_number_integer() && s[1].is_number_integer()) {
          w = s[0].get<int>();
          h = s[1].get<int>();
          ok = true;
        }
        if (!ok || w < 1 || h < 1 || w > kMaxFrameWidth || h > kMaxFrameHeight)
          r.error("/output/size", "wants \"WxH\" or [W, H] within 1x1 .. " + std::to_string(kMaxFrameWidth) +
                                      "x" + std::to_string(kMaxFrameHeight));
        else {
          g.width = w;
          g.height = h;
        }
      }
      if (o.contains("fps"))
        if (auto d = r.number(o["fps"], "/output/fps", 1, 240)) g.frameRate = *d;
      if (o.contains("samples"))
        if (auto d = r.number(o["samples"], "/output/samples", 0, 16)) g.samples = static_cast<int>(*d);
      if (o.contains("fxaa"))
        if (auto b = r.boolean(o["fxaa"], "/output/fxaa")) g.fxaa = *b;
      if (o.contains("crf"))
        if (auto d = r.number(o["crf"], "/output/crf", 0, 51)) g.crf = static_cast<int>(*d);
      if (o.contains("character"))
        if (auto s = r.string(o["character"], "/output/character")) g.character = *s;
    }
  }
  if (!g.still && !g.video) r.error("/output", "neither a still nor a video: nothing to render");
  if (g.video && (g.width % 2 || g.height % 2))
    r.error("/output/size", "video (yuv420p) needs an even width and height");

  if (root.contains("performance")) {
    const json& p = root["performance"];
    if (!p.is_object()) {
      r.error("/performance", "wants an object");
    } else {
      r.only(p, "/performance", {"attack", "blinks", "gaze"});
      if (p.contains("attack"))
        if (auto d = r.number(p["attack"], "/performance/attack", 0.01, 60)) g.attack = *d;
      if (p.contains("blinks"))
        if (auto b = r.boolean(p["blinks"], "/performance/blinks")) g.blinks = *b;
      if (p.contains("gaze")) {
        if (p["gaze"].is_string()) g.gaze = p["gaze"].get<std::string>();
        else r.error("/performance/gaze", "wants a target name (\"\" leaves the gaze alone)");
      }
    }
  }
  if (!g.blinks && g.gaze.empty())
    r.error("/performance", "blinks off needs a gaze target (the gazeShift carries vg:blinkRate)");

  if (errors.empty()) {
    const std::uint64_t n = item_count(g);
    if (n > kMaxGridItems)
      r.error("", (n == UINT64_MAX ? std::string("over 2^64") : std::to_string(n)) + " items: more than " +
                      std::to_string(kMaxGridItems) + " (split the grid)");
  }
  if (errors.empty()) result.grid = std::move(g);
  return result;
}

GridReadResult load_grid(const std::filesystem::path& file) {
  GridReadResult result;
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  if (ec) {
    result.errors.push_back(file.string() + ": cannot read: " + ec.message());
    return result;
  }
  if (size > kMaxGridFileBytes) {
    result.errors.push_back(file.string() + ": larger than " + std::to_string(kMaxGridFileBytes) + " bytes");
    return result;
  }
  std::ifstream in(file, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (!in && !in.eof()) {
    result.errors.push_back(file.string() + ": cannot read");
    return result;
  }
  return parse_grid(ss.str(), file.string());
}

// ---- expansion and ids ----

std::uint64_t fnv1a64(std::string_view text) {
  std::uint64_t h = 14695981039346656037ull;
  for (char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

std::string item_parameters(const Grid& g, const Item& item) {
  json j;
  j["emotion"] = item.emotion;
  j["intensity"] = num(item.intensity);
  j["autonomic"] = {{"name", item.autonomic.name},
                    {"kind", autonomic_kind(item.autonomic)},
                    {"sympathetic", num(item.autonomic.sympathetic)},
                    {"parasympathetic", num(item.autonomic.parasympathetic)}};
  json w = json::array();
  for (float f : item.identity.weights) w.push_back(num(f));
  j["identity"] = {{"name", item.identity.name},  {"kind", kind_name(item.identity.kind)},
                   {"seed", item.identity.seed},  {"sigma", num(item.identity.sigma)},
                   {"weights", w},                {"melanin", num(item.identity.melanin)}};
  j["view"] = {{"name", item.view.name},
               {"yaw", num(item.view.yawDegrees)},
               {"pitch", num(item.view.pitchDegrees)},
               {"zoom", num(item.view.zoom)}};
  j["light"] = {{"name", item.light.name},
                {"luminance", num(item.light.luminance)},
                {"exposure", num(item.light.exposure)},
                {"keyIntensity", num(item.light.keyIntensity)},
                {"sceneExposure", item.light.sceneExposure}};
  for (const auto& b : g.userBundles) {
    if (b.name != item.emotion) continue;
    // What the bundle is, not only its name: an edited bundle gives new ids.
    json aus = json::array();
    for (const auto& a : b.actionUnits)
      aus.push_back({a.au, a.side == Side::Left ? "LEFT" : a.side == Side::Right ? "RIGHT" : "BOTH",
                     num(a.weight)});
    j["bundle"] = {{"actionUnits", aus},
                   {"sympathetic", num(b.sympathetic)},
                   {"parasympathetic", num(b.parasympathetic)}};
  }
  j["seed"] = item.seed;
  j["output"] = {{"still", g.still ? json(num(g.stillTime)) : json(false)},
                 {"video", g.video ? json(num(g.videoDuration)) : json(false)},
                 {"size", std::to_string(g.width) + "x" + std::to_string(g.height)},
                 {"fps", num(g.frameRate)},
                 {"samples", g.samples},
                 {"fxaa", g.fxaa},
                 {"crf", g.crf},
                 {"character", g.character}};
  j["performance"] = {{"attack", num(g.attack)}, {"blinks", g.blinks}, {"gaze", g.gaze}};
  j["format"] = std::string(kGridFormat) + "/" + std::to_string(kGridVersion);
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);  // nlohmann::json sorts object keys: canonical
}

std::uint64_t item_count(const Grid& g) {
  // In doubles, which cannot overflow for 7 axes of at most 2^64 values each.
  const double rest = static_cast<double>(g.identities.size()) * static_cast<double>(g.views.size()) *
                      static_cast<double>(g.lights.size()) * static_cast<double>(g.seeds.size());
  const auto explicitTones = static_cast<double>(std::count_if(
      g.autonomic.begin(), g.autonomic.end(), [](const Autonomic& a) { return !a.mode; }));
  double n = 0.0;
  for (const auto& e : g.emotions)
    n += e == "neutral" ? explicitTones + (explicitTones < static_cast<double>(g.autonomic.size()) ? 1.0 : 0.0)
                        : static_cast<double>(g.intensities.size()) * static_cast<double>(g.autonomic.size());
  n *= rest;
  return n >= 18446744073709551615.0 ? UINT64_MAX : static_cast<std::uint64_t>(n);
}

std::vector<Item> expand(const Grid& g) {
  std::vector<Item> items;
  // The product is checked before anything is made (parse_grid refuses such a grid).
  const std::uint64_t count = item_count(g);
  if (count > kMaxGridItems) return items;
  items.reserve(static_cast<std::size_t>(count));
  std::set<std::string> seen;  // parameters of neutral items already emitted
  for (const auto& emotion : g.emotions) {
    const bool neutral = emotion == "neutral";
    const std::vector<float> intensities = neutral ? std::vector<float>{0.0f} : g.intensities;
    for (float intensity : intensities)
      for (const auto& ans : g.autonomic) {
        // A neutral face has no bundle tones: consistent, inconsistent and none are one item.
        Autonomic a = ans;
        if (neutral && a.mode) a = {"none", AnsMode::None, 0, 0};
        for (const auto& identity : g.identities)
          for (const auto& view : g.views)
            for (const auto& light : g.lights)
              for (std::uint64_t seed : g.seeds) {
                Item it;
                it.emotion = emotion;
                it.intensity = intensity;
                it.autonomic = a;
                it.identity = identity;
                it.view = view;
                it.light = light;
                it.seed = seed;
                const std::string params = item_parameters(g, it);
                if (neutral && !seen.insert(params).second) continue;
                it.index = items.size();
                it.id = slug(emotion) + "_" + slug(num(std::round(intensity * 1000.0f) / 10.0f)) + "_" +
                        slug(a.name) + "_" + slug(identity.name) + "_" + slug(view.name) + "_" +
                        slug(light.name) + "_s" + std::to_string(seed) + "_" +
                        hex64(fnv1a64(params), 12);
                items.push_back(std::move(it));
              }
      }
  }
  return items;
}

double item_hold_time(const Grid& g) {
  return std::max(g.still ? g.stillTime : 0.0, g.video ? g.videoDuration : 0.0) + 1.0;
}

std::string item_bml(const Grid& g, const Item& item) {
  const double hold = item_hold_time(g);
  const double peak = std::min(g.attack, hold - 0.01);
  std::ostringstream b;
  b << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
    << "<!-- Stimulus " << item.id << " of grid '" << slug(g.name) << "': " << slug(item.emotion);
  if (item.emotion != "neutral") b << " at " << num(item.intensity);
  // Slugs only inside the comment: a user's name could hold "--", which ends an XML comment.
  b << ", autonomic " << slug(item.autonomic.name) << ", seed " << item.seed
    << ". Generated from the item's parameters (docs/STIMULI.md). -->\n"
    << "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\"\n"
    << "     xmlns:vg=\"urn:vagus:bml:1.0\"\n"
    << "     id=\"" << item.id << "\" characterId=\"vagus\">\n";
  if (!g.gaze.empty()) {
    b << "  <gazeShift id=\"look\" target=\"" << vagus::xml_escaped(g.gaze)
      << "\" influence=\"EYES\"";
    if (!g.blinks) b << " vg:blinkRate=\"0\" vg:fixation=\"1\"";
    b << " start=\"0\" end=\"0.25\"/>\n";
  }
  if (!item.autonomic.mode)
    b << "  <vg:ansShift id=\"tones\" sympathetic=\"" << num(item.autonomic.sympathetic)
      << "\" parasympathetic=\"" << num(item.autonomic.parasympathetic) << "\" start=\"0\" end=\""
      << num(peak) << "\"/>\n";
  if (item.emotion != "neutral") {
    const char* ans = ans_mode_name(item.autonomic.mode.value_or(AnsMode::None));
    b << "  <vg:emotion id=\"emotion\" name=\"" << vagus::xml_escaped(item.emotion)
      << "\" amount=\"" << num(item.intensity) << "\" ans=\"" << ans
      << "\" start=\"0\" attackPeak=\"" << num(peak) << "\" relax=\"" << num(hold) << "\" end=\""
      << num(hold + 1.0) << "\"/>\n";
  }
  if (item.light.luminance != kDefaultLuminance)
    b << "  <vg:light id=\"light\" luminance=\"" << num(item.light.luminance)
      << "\" start=\"0\" attackPeak=\"0.01\" relax=\"" << num(hold) << "\" end=\"" << num(hold + 1.0)
      << "\"/>\n";
  b << "</bml>\n";
  return b.str();
}

std::vector<float> identity_weights(const Identity& identity, std::size_t modes) {
  switch (identity.kind) {
    case Identity::Kind::Mean: return {};
    case Identity::Kind::Random: return random_identity(modes, identity.seed, identity.sigma);
    case Identity::Kind::Weights: break;
  }
  std::vector<float> w = identity.weights;
  if (w.size() > modes) w.resize(modes);  // modes the character lacks cannot be shown
  return w;
}

Camera view_camera(const View& view, const Character& character, float aspect) {
  Camera c = camera_preset(CameraView::Front, character, aspect);
  glm::vec3 offset = c.eye - c.target;
  const float yaw = glm::radians(view.yawDegrees), pitch = glm::radians(view.pitchDegrees);
  offset = glm::vec3(glm::rotate(glm::mat4(1.0f), yaw, glm::vec3(0, 1, 0)) * glm::vec4(offset, 0.0f));
  const glm::vec3 right = glm::normalize(glm::cross(glm::vec3(0, 1, 0), offset));
  // Positive pitch lifts the camera: rotate about the axis that turns +offset toward +Y.
  offset = glm::vec3(glm::rotate(glm::mat4(1.0f), -pitch, right) * glm::vec4(offset, 0.0f));
  c.eye = c.target + offset;
  if (view.zoom != 1.0f) {  // closer, as vagus-render --zoom moves it
    offset /= std::max(view.zoom, 0.01f);
    c.eye = c.target + offset;
    c.nearPlane = std::max(0.005f, glm::length(offset) * 0.3f);
  }
  return c;
}

// ---- shards ----

namespace {

// A decimal number of 1..6 digits, the whole of `text` (no sign, no spaces).
std::optional<int> small_number(std::string_view text) {
  if (text.empty() || text.size() > 6) return std::nullopt;
  int v = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + (c - '0');
  }
  return v;
}

}  // namespace

std::optional<Shard> parse_shard(std::string_view text) {
  const auto slash = text.find('/');
  if (slash == std::string_view::npos) return std::nullopt;
  const auto i = small_number(text.substr(0, slash)), n = small_number(text.substr(slash + 1));
  if (!i || !n) return std::nullopt;
  const Shard sh{*i, *n};
  if (sh.count < 1 || sh.count > kMaxShards || sh.index < 1 || sh.index > sh.count) return std::nullopt;
  return sh;
}

std::string manifest_name(const Shard& shard) {
  if (shard.count == 1) return "manifest.csv";
  return "manifest-" + std::to_string(shard.index) + "-of-" + std::to_string(shard.count) + ".csv";
}

// ---- manifests ----

const std::vector<std::string>& manifest_columns() {
  static const std::vector<std::string> columns = {
      "index", "id", "grid", "grid_items", "emotion", "intensity", "autonomic", "autonomic_kind",
      "sympathetic", "parasympathetic", "identity", "identity_kind", "identity_seed",
      "identity_sigma", "identity_weights", "melanin", "view", "yaw_deg", "pitch_deg", "zoom",
      "light", "luminance", "exposure", "key_intensity", "scene_exposure", "seed", "still_time",
      "video_duration", "width", "height", "fps", "character", "bml", "png", "png_bytes",
      "png_sha256", "mp4", "mp4_bytes", "mp4_sha256", "status", "error"};
  return columns;
}

const char* status_name(ItemResult::Status s) {
  switch (s) {
    case ItemResult::Status::Rendered: return "rendered";
    case ItemResult::Status::Existing: return "existing";
    case ItemResult::Status::Failed: return "failed";
    case ItemResult::Status::Planned: break;
  }
  return "planned";
}

ManifestRow manifest_row(const Grid& g, std::size_t gridItems, const Item& item, const ItemResult& res) {
  const ItemFiles files = item_files(g, item);
  // The tones the item asks for: the bundle's (scaled, maybe swapped), explicit ones, or none.
  std::string s, p;
  if (!item.autonomic.mode) {
    s = num(item.autonomic.sympathetic);
    p = num(item.autonomic.parasympathetic);
  } else if (*item.autonomic.mode != AnsMode::None && item.emotion != "neutral") {
    static const ExpressionLibrary library = ExpressionLibrary::with_builtin();
    const AnsMode mode = *item.autonomic.mode;
    std::optional<ExpressionValue> v;
    for (const auto& b : g.userBundles)
      if (b.name == item.emotion) v = evaluate_bundle(b, item.intensity, mode);
    if (!v) v = library.evaluate(item.emotion, item.intensity, mode);
    if (v) {
      s = num(v->sympathetic);
      p = num(v->parasympathetic);
    }
  }
  std::string weights;
  for (float w : item.identity.weights) weights += (weights.empty() ? "" : ";") + num(w);
  auto file_cols = [](const std::optional<FileRecord>& f, const std::string& name, bool wanted) {
    if (!wanted) return std::array<std::string, 3>{"", "", ""};
    if (!f) return std::array<std::string, 3>{name, "", ""};
    return std::array<std::string, 3>{f->name, std::to_string(f->bytes), f->sha256};
  };
  const auto png = file_cols(res.png, files.png, g.still);
  const auto mp4 = file_cols(res.mp4, files.mp4, g.video);
  return {std::to_string(item.index),
          item.id,
          g.name,
          std::to_string(gridItems),
          item.emotion,
          num(item.intensity),
          item.autonomic.name,
          autonomic_kind(item.autonomic),
          s,
          p,
          item.identity.name,
          kind_name(item.identity.kind),
          item.identity.kind == Identity::Kind::Random ? std::to_string(item.identity.seed) : "",
          item.identity.kind == Identity::Kind::Random ? num(item.identity.sigma) : "",
          weights,
          item.identity.melanin >= 0 ? num(item.identity.melanin) : "",
          item.view.name,
          num(item.view.yawDegrees),
          num(item.view.pitchDegrees),
          num(item.view.zoom),
          item.light.name,
          num(item.light.luminance),
          item.light.exposure > 0 ? num(item.light.exposure) : "",
          item.light.keyIntensity > 0 ? num(item.light.keyIntensity) : "",
          item.light.sceneExposure ? "true" : "false",
          std::to_string(item.seed),
          g.still ? num(g.stillTime) : "",
          g.video ? num(g.videoDuration) : "",
          std::to_string(g.width),
          std::to_string(g.height),
          num(g.frameRate),
          g.character,
          files.bml,
          png[0], png[1], png[2],
          mp4[0], mp4[1], mp4[2],
          status_name(res.status),
          res.error};
}

std::string format_csv(const std::vector<std::string>& header, const std::vector<ManifestRow>& rows) {
  std::string out;
  auto line = [&](const std::vector<std::string>& fields) {
    for (std::size_t i = 0; i < fields.size(); ++i) {
      if (i) out += ',';
      const std::string& f = fields[i];
      if (f.find_first_of(",\"\r\n") == std::string::npos) {
        out += f;
        continue;
      }
      out += '"';
      for (char c : f) {
        if (c == '"') out += '"';
        out += c;
      }
      out += '"';
    }
    out += '\n';
  };
  line(header);
  for (const auto& r : rows) line(r);
  return out;
}

bool parse_csv(std::string_view text, std::vector<std::string>& header,
               std::vector<ManifestRow>& rows, std::string& error) {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> record;
  std::string field;
  bool quoted = false, fieldStarted = false;
  int line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < text.size() && text[i + 1] == '"') {
          field += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        if (c == '\n') ++line;
        field += c;
      }
      continue;
    }
    if (c == '"') {
      if (fieldStarted && !field.empty()) {
        error = "line " + std::to_string(line) + ": quote inside an unquoted field";
        return false;
      }
      quoted = fieldStarted = true;
    } else if (c == ',') {
      record.push_back(std::move(field));
      field.clear();
      fieldStarted = false;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      record.push_back(std::move(field));
      field.clear();
      fieldStarted = false;
      records.push_back(std::move(record));
      record.clear();
      ++line;
    } else {
      field += c;
      fieldStarted = true;
    }
  }
  if (quoted) {
    error = "line " + std::to_string(line) + ": unterminated quoted field";
    return false;
  }
  if (fieldStarted || !record.empty()) {
    record.push_back(std::move(field));
    records.push_back(std::move(record));
  }
  if (records.empty()) {
    error = "empty file (no header)";
    return false;
  }
  header = std::move(records.front());
  rows.clear();
  for (std::size_t r = 1; r < records.size(); ++r) {
    if (records[r].size() != header.size()) {
      error = "row " + std::to_string(r) + " has " + std::to_string(records[r].size()) +
              " fields, the header " + std::to_string(header.size());
      return false;
    }
    rows.push_back(std::move(records[r]));
  }
  return true;
}

namespace {

bool write_text_atomic(const fs::path& file, const std::string& text, std::string& error) {
  fs::path tmp = file;
  tmp += ".part";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out << text;
    if (!out) {
      error = "cannot write " + tmp.string();
      return false;
    }
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    error = "cannot rename to " + file.string() + ": " + ec.message();
    fs::remove(tmp, ec);
    return false;
  }
  return true;
}

std::optional<std::string> read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::size_t column(const std::string& name) {
  const auto& c = manifest_columns();
  return static_cast<std::size_t>(std::find(c.begin(), c.end(), name) - c.begin());
}

}  // namespace

std::optional<std::size_t> merge_manifests(const std::filesystem::path& dir, std::string& error) {
  std::map<int, std::map<int, fs::path>> byCount;  // N -> i -> file
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    // manifest-<i>-of-<N>.csv
    const std::string name = e.path().filename().string();
    const std::string_view prefix = "manifest-", suffix = ".csv", of = "-of-";
    if (name.size() <= prefix.size() + suffix.size() || name.compare(0, prefix.size(), prefix) != 0 ||
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const std::string_view middle =
        std::string_view(name).substr(prefix.size(), name.size() - prefix.size() - suffix.size());
    const auto at = middle.find(of);
    if (at == std::string_view::npos) continue;
    const auto i = small_number(middle.substr(0, at)), n = small_number(middle.substr(at + of.size()));
    if (i && n) byCount[*n][*i] = e.path();
  }
  if (ec) {
    error = "cannot list " + dir.string() + ": " + ec.message();
    return std::nullopt;
  }
  if (byCount.empty()) {
    error = "no manifest-<i>-of-<N>.csv in " + dir.string();
    return std::nullopt;
  }
  if (byCount.size() > 1) {
    error = "shard manifests of different shard counts in " + dir.string() + " (";
    for (const auto& [n, files] : byCount) error += " " + std::to_string(n);
    error += " ): remove the stale ones";
    return std::nullopt;
  }
  const int count = byCount.begin()->first;
  const auto& files = byCount.begin()->second;
  for (int i = 1; i <= count; ++i)
    if (!files.count(i)) {
      error = "shard " + std::to_string(i) + " of " + std::to_string(count) + " is missing (" +
              manifest_name({i, count}) + ")";
      return std::nullopt;
    }
  if (files.rbegin()->first > count) {
    error = "manifest-" + std::to_string(files.rbegin()->first) + "-of-" + std::to_string(count) +
            ".csv: shard index beyond the count";
    return std::nullopt;
  }
  std::map<std::size_t, ManifestRow> rows;
  std::set<std::string> ids;
  std::string gridItems;
  const std::size_t cIndex = column("index"), cId = column("id"), cItems = column("grid_items");
  for (const auto& [i, file] : files) {
    auto text = read_text(file);
    if (!text) {
      error = "cannot read " + file.string();
      return std::nullopt;
    }
    std::vector<std::string> header;
    std::vector<ManifestRow> shardRows;
    if (!parse_csv(*text, header, shardRows, error)) {
      error = file.filename().string() + ": " + error;
      return std::nullopt;
    }
    if (header != manifest_columns()) {
      error = file.filename().string() + ": not a vagus grid manifest (other columns)";
      return std::nullopt;
    }
    for (const auto& r : shardRows) {
      char* end = nullptr;
      const unsigned long long k = std::strtoull(r[cIndex].c_str(), &end, 10);
      if (r[cIndex].empty() || *end != '\0') {
        error = file.filename().string() + ": bad index '" + r[cIndex] + "'";
        return std::nullopt;
      }
      if (!in_shard(static_cast<std::size_t>(k), {i, count})) {
        error = file.filename().string() + ": item " + r[cIndex] + " does not belong to shard " +
                std::to_string(i) + " of " + std::to_string(count);
        return std::nullopt;
      }
      if (gridItems.empty()) gridItems = r[cItems];
      if (r[cItems] != gridItems) {
        error = file.filename().string() + ": rows of different grids (grid_items " + r[cItems] +
                " vs " + gridItems + ")";
        return std::nullopt;
      }
      if (!ids.insert(r[cId]).second || !rows.emplace(static_cast<std::size_t>(k), r).second) {
        error = file.filename().string() + ": item " + r[cIndex] + " (" + r[cId] + ") listed twice";
        return std::nullopt;
      }
    }
  }
  const std::size_t expected = gridItems.empty() ? 0 : std::stoull(gridItems);
  if (rows.size() != expected || (!rows.empty() && rows.rbegin()->first + 1 != expected)) {
    error = "the shards hold " + std::to_string(rows.size()) + " items of a grid of " +
            std::to_string(expected) + ": a shard ran with another grid or was cut short";
    return std::nullopt;
  }
  std::vector<ManifestRow> ordered;
  for (auto& [k, r] : rows) ordered.push_back(std::move(r));
  if (!write_text_atomic(dir / "manifest.csv", format_csv(manifest_columns(), ordered), error))
    return std::nullopt;
  return ordered.size();
}

// ---- SHA-256 (OpenSSL libcrypto, EVP) ----

namespace {

// One EVP digest context: released on every path, so a failed read leaks nothing.
class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new()) {
    ok_ = ctx_ != nullptr && EVP_DigestInit_ex(ctx_, EVP_sha256(), nullptr) == 1;
  }
  ~Sha256() { EVP_MD_CTX_free(ctx_); }
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void update(const void* p, std::size_t n) {
    if (ok_ && n > 0) ok_ = EVP_DigestUpdate(ctx_, p, n) == 1;
  }
  std::optional<std::string> hex() {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int size = 0;
    if (!ok_ || EVP_DigestFinal_ex(ctx_, digest, &size) != 1) return std::nullopt;
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string out;
    out.reserve(2 * size);
    for (unsigned int i = 0; i < size; ++i) {
      out += kDigits[digest[i] >> 4];
      out += kDigits[digest[i] & 15];
    }
    return out;
  }

 private:
  EVP_MD_CTX* ctx_;
  bool ok_ = false;
};

}  // namespace

std::string sha256_hex(const void* data, std::size_t bytes) {
  Sha256 s;
  s.update(data, bytes);
  // libcrypto fails only when it cannot allocate its context: no digest to give.
  return s.hex().value_or(std::string());
}

std::optional<std::string> sha256_file(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  Sha256 s;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    s.update(buf.data(), static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) return std::nullopt;
  return s.hex();
}

// ---- files and records ----

ItemFiles item_files(const Grid& g, const Item& item) {
  ItemFiles f;
  f.bml = item.id + ".bml";
  if (g.still) {
    f.png = item.id + ".png";
    f.stillSidecar = item.id + ".json";
  }
  if (g.video) {
    f.mp4 = item.id + ".mp4";
    f.videoSidecar = item.id + ".video.json";
  }
  f.record = item.id + ".item.json";
  return f;
}

bool item_complete(const std::filesystem::path& dir, const Grid& g, const Item& item, ItemResult& result) {
  const ItemFiles files = item_files(g, item);
  auto text = read_text(dir / files.record);
  if (!text) return false;
  json rec = json::parse(*text, nullptr, false);
  if (rec.is_discarded() || !rec.is_object() || rec.value("format", "") != kItemRecordFormat ||
      rec.value("id", "") != item.id || !rec.contains("files") || !rec["files"].is_array())
    return false;
  std::map<std::string, FileRecord> listed;
  for (const auto& f : rec["files"]) {
    if (!f.is_object() || !f.contains("name") || !f["name"].is_string() || !f.contains("bytes") ||
        !f["bytes"].is_number_unsigned() || !f.contains("sha256") || !f["sha256"].is_string())
      return false;
    FileRecord r{f["name"].get<std::string>(), f["bytes"].get<std::uint64_t>(), f["sha256"].get<std::string>()};
    std::error_code ec;
    const auto size = fs::file_size(dir / r.name, ec);
    if (ec || size != r.bytes) return false;
    listed[r.name] = r;
  }
  // Every file this grid asks of the item must be listed (a grid that added video since).
  for (const std::string* name : {&files.bml, &files.png, &files.stillSidecar, &files.mp4, &files.videoSidecar})
    if (!name->empty() && !listed.count(*name)) return false;
  result = {};
  result.status = ItemResult::Status::Existing;
  if (!files.png.empty()) result.png = listed[files.png];
  if (!files.mp4.empty()) result.mp4 = listed[files.mp4];
  return true;
}

// ---- rendering ----

namespace {

std::shared_ptr<const Character> load_character(const std::string& which, std::string& log) {
  auto c = vagus::load_character(which, &log);
  return c ? std::make_shared<const Character>(std::move(*c)) : nullptr;
}

json timeline_entry(std::uint64_t frame, const FaceState& s) {
  json j = make_sidecar(s, {});
  json out;
  out["frame"] = frame;
  for (const char* key : {"time", "actionUnits", "autonomic", "effectors", "pupilDiameterMm",
                          "luminance", "gaze", "head"})
    out[key] = j[key];
  return out;
}

std::optional<FileRecord> record_file(const fs::path& dir, const std::string& name, std::string& error) {
  std::error_code ec;
  const auto bytes = fs::file_size(dir / name, ec);
  auto sum = ec ? std::nullopt : sha256_file(dir / name);
  if (!sum) {
    error = "cannot read back " + (dir / name).string();
    return std::nullopt;
  }
  return FileRecord{name, static_cast<std::uint64_t>(bytes), *sum};
}

}  // namespace

struct StimulusRenderer::Impl {
  Grid grid;
  std::shared_ptr<const Character> character;
  std::unique_ptr<Renderer> renderer;
  RendererInfo info;
  RendererDesc desc;

  // Plays the item's BML in virtual time; `visit(frame or -1 for the still, state)`.
  Realizer make_realizer(const Item& item, const std::string& bml) const {
    RealizerOptions options;
    options.characterId = character->name;
    options.seed = item.seed;
    options.synthesizeSpeech = false;  // stimuli hold no speech
    options.expressionDirectories = grid.expressionDirectories;
    Realizer realizer(options);
    realizer.perform(bml, 1, 0.0);
    return realizer;
  }

  FaceState finish_state(const Realizer& realizer, const Item& item) const {
    FaceState s = realizer.state();
    s.seed = item.seed;
    if (s.character.empty()) s.character = character->name;
    s.identity = identity_weights(item.identity, character->identities.size());
    return s;
  }

  // Warnings of the generated BML are bugs of this file, never the user's: make them errors.
  static std::string warnings(Realizer& realizer) {
    std::string out;
    for (const auto& ev : realizer.take_feedback())
      if (std::holds_alternative<bml::Warning>(ev.feedback)) out += to_xml(ev.feedback) + "\n";
    return out;
  }

  void setup(const Item& item) {
    const float aspect = static_cast<float>(renderer->width()) / static_cast<float>(renderer->height());
    renderer->set_camera(view_camera(item.view, *character, aspect));
    LightRig light = desc.light;
    light.exposure = item.light.exposure;
    light.keyIntensity = item.light.keyIntensity;
    light.useSceneLuminance = item.light.sceneExposure;
    renderer->set_light(light);
    SkinDesc skin = desc.skin;
    if (item.identity.melanin >= 0) skin.melanin = item.identity.melanin;
    // A random identity also draws its own skin detail (pores, albedo variation).
    skin.mapSeed = item.identity.kind == Identity::Kind::Random
                       ? static_cast<std::uint32_t>(item.identity.seed % 0xffffffffu) + 1u
                       : 0u;
    renderer->set_skin(skin);
  }

  SidecarInfo sidecar_info(const Item& item, const ItemFiles& files) const {
    SidecarInfo si;
    si.renderer = info;
    si.width = renderer->width();
    si.height = renderer->height();
    si.source = files.bml;
    si.camera = renderer->camera();
    si.view = item.view.name;
    LightRig light = desc.light;
    light.exposure = item.light.exposure;
    light.keyIntensity = item.light.keyIntensity;
    light.useSceneLuminance = item.light.sceneExposure;
    si.light = light;
    si.skin = desc.skin;
    if (item.identity.melanin >= 0) si.skin.melanin = item.identity.melanin;
    return si;
  }

  json stimulus_json(const Item& item) const {
    json j;
    j["grid"] = grid.name;
    j["index"] = item.index;
    j["id"] = item.id;
    j["parameters"] = json::parse(item_parameters(grid, item));
    return j;
  }
};

StimulusRenderer::StimulusRenderer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
StimulusRenderer::~StimulusRenderer() = default;
Renderer& StimulusRenderer::renderer() { return *impl_->renderer; }
const RendererInfo& StimulusRenderer::info() const { return impl_->info; }

std::unique_ptr<StimulusRenderer> StimulusRenderer::create(const Grid& grid, DevicePreference device,
                                                           std::string& error) {
  auto impl = std::make_unique<Impl>();
  impl->grid = grid;
  std::string log;
  impl->character = load_character(grid.character, log);
  if (!impl->character) {
    error = log;
    return nullptr;
  }
  impl->desc.width = grid.width;
  impl->desc.height = grid.height;
  impl->desc.samples = grid.samples;
  impl->desc.fxaa = grid.fxaa;
  impl->desc.device = device;
  // The shadow map is redrawn whenever anything moved: reusing it within a tolerance would
  // make an item's pixels depend on the item drawn before it, and so on the shard.
  impl->desc.shadowReuseTexels = -1.0f;
  auto made = create_renderer(impl->desc, impl->character);
  if (!made.renderer) {
    error = "renderer: " + made.error;
    return nullptr;
  }
  impl->renderer = std::move(made.renderer);
  impl->info = impl->renderer->info();
  return std::unique_ptr<StimulusRenderer>(new StimulusRenderer(std::move(impl)));
}

ItemResult StimulusRenderer::render(const Item& item, const std::filesystem::path& dir) {
  Impl& m = *impl_;
  const Grid& g = m.grid;
  ItemResult result;
  result.status = ItemResult::Status::Failed;
  const ItemFiles files = item_files(g, item);
  const std::string bml = item_bml(g, item);
  std::string error;
  std::vector<FileRecord> written;
  auto keep = [&](const std::string& name) {
    auto r = record_file(dir, name, error);
    if (r) written.push_back(*r);
    return r;
  };
  if (!write_text_atomic(dir / files.bml, bml, error) || !keep(files.bml)) {
    result.error = error;
    return result;
  }
  m.setup(item);
  const double dt = 1.0 / g.frameRate;
  const SidecarInfo base = m.sidecar_info(item, files);

  if (g.still) {
    // Step at the frame rate up to the still's time, as vagus-render does, so the still is
    // that frame of the item's video.
    Realizer realizer = m.make_realizer(item, bml);
    std::string problems = Impl::warnings(realizer);
    const double t = g.stillTime;
    const auto frames = static_cast<std::uint64_t>(std::floor(t / dt + 1e-9));
    for (std::uint64_t k = 0; k < frames; ++k) realizer.step(static_cast<double>(k) * dt);
    realizer.step(t);
    problems += Impl::warnings(realizer);
    if (!problems.empty()) {
      result.error = "the generated BML was not realized cleanly: " + problems;
      return result;
    }
    const FaceState s = m.finish_state(realizer, item);
    const Image frame = m.renderer->draw(s);
    if (!write_png(dir / files.png, frame, &error)) {
      result.error = error;
      return result;
    }
    result.png = keep(files.png);
    if (!result.png) {
      result.error = error;
      return result;
    }
    SidecarInfo si = base;
    si.imageFile = files.png;
    json j = make_sidecar(s, si);
    j["stimulus"] = m.stimulus_json(item);
    if (!write_sidecar(dir / files.stillSidecar, j, &error) || !keep(files.stillSidecar)) {
      result.error = error;
      return result;
    }
  }

  if (g.video) {
    Realizer realizer = m.make_realizer(item, bml);
    media::VideoWriter videoOut;
    media::VideoOptions vo;
    vo.width = m.renderer->width();
    vo.height = m.renderer->height();
    vo.fps = g.frameRate;
    vo.crf = g.crf;
    vo.threads = 1;  // the same frames always give the same bytes
    if (vagus::Status opened = videoOut.open(dir / files.mp4, vo); !opened.ok()) {
      result.error = opened.message();
      return result;
    }
    json timeline = json::array();
    FaceState last;
    std::uint64_t frame = 0;
    for (;; ++frame) {
      const double t = static_cast<double>(frame) * dt;
      if (t > g.videoDuration - 1e-9) break;  // S seconds give S * fps frames
      realizer.step(t);
      last = m.finish_state(realizer, item);
      const Image drawn = m.renderer->draw(last);
      if (!videoOut.add_frame(drawn.rgba.data(), drawn.rgba.size(), t)) {
        result.error = "writing to ffmpeg failed: " + videoOut.finish().error;
        return result;
      }
      timeline.push_back(timeline_entry(frame, last));
    }
    const std::string problems = Impl::warnings(realizer);
    if (!problems.empty()) {
      videoOut.abort();
      result.error = "the generated BML was not realized cleanly: " + problems;
      return result;
    }
    // The file is renamed into place only once ffmpeg has finished it.
    if (const media::VideoResult done = videoOut.finish(); !done.ok) {
      result.error = done.error;
      return result;
    }
    result.mp4 = keep(files.mp4);
    if (!result.mp4) {
      result.error = error;
      return result;
    }
    SidecarInfo si = base;
    si.imageFile = files.mp4;
    si.frameRate = g.frameRate;
    si.frames = frame;
    json j = make_sidecar(last, si);
    j["timeline"] = std::move(timeline);
    j["stimulus"] = m.stimulus_json(item);
    if (!write_sidecar(dir / files.videoSidecar, j, &error) || !keep(files.videoSidecar)) {
      result.error = error;
      return result;
    }
  }

  // The record comes last: its presence says every file above is complete.
  json rec;
  rec["format"] = kItemRecordFormat;
  rec["version"] = 1;
  rec["id"] = item.id;
  rec["index"] = item.index;
  rec["grid"] = g.name;
  rec["parameters"] = json::parse(item_parameters(g, item));
  rec["files"] = json::array();
  for (const auto& f : written) rec["files"].push_back({{"name", f.name}, {"bytes", f.bytes}, {"sha256", f.sha256}});
  if (!write_text_atomic(dir / files.record, rec.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n", error)) {
    result.error = error;
    return result;
  }
  result.status = ItemResult::Status::Rendered;
  return result;
}

int run_grid(const Grid& grid, const RunOptions& options) {
  const std::vector<Item> items = expand(grid);
  std::vector<const Item*> mine;
  for (const auto& it : items)
    if (in_shard(it.index, options.shard)) mine.push_back(&it);
  std::vector<ManifestRow> rows;
  std::error_code ec;

  if (options.dryRun) {
    for (const Item* it : mine) {
      ItemResult r;
      if (!item_complete(options.out, grid, *it, r)) r.status = ItemResult::Status::Planned;
      rows.push_back(manifest_row(grid, items.size(), *it, r));
    }
    std::fputs(format_csv(manifest_columns(), rows).c_str(), stdout);
    if (!options.quiet)
      std::fprintf(stderr, "vagus-render: grid '%s': %zu items, %zu in shard %d/%d (dry run, nothing written)\n",
                   grid.name.c_str(), items.size(), mine.size(), options.shard.index, options.shard.count);
    return 0;
  }

  fs::create_directories(options.out, ec);
  if (ec) {
    std::fprintf(stderr, "vagus-render: cannot create %s: %s\n", options.out.string().c_str(), ec.message().c_str());
    return 2;
  }
  std::unique_ptr<StimulusRenderer> stim;
  int failed = 0;
  std::size_t rendered = 0, existing = 0;
  const auto start = std::chrono::steady_clock::now();
  for (const Item* it : mine) {
    ItemResult r;
    if (item_complete(options.out, grid, *it, r)) {
      ++existing;
    } else {
      if (!stim) {  // start-up only when something is left to render
        std::string error;
        stim = StimulusRenderer::create(grid, options.device, error);
        if (!stim) {
          std::fprintf(stderr, "vagus-render: %s\n", error.c_str());
          return 1;
        }
        if (!options.quiet)
          std::fprintf(stderr, "vagus-render: %s on %s, %dx%d, ready in %.2f s\n",
                       stim->renderer().character().name.c_str(), stim->info().device.c_str(),
                       grid.width, grid.height, stim->info().startupSeconds);
      }
      r = stim->render(*it, options.out);
      if (r.status == ItemResult::Status::Failed) {
        ++failed;
        std::fprintf(stderr, "vagus-render: item %zu (%s) failed: %s\n", it->index, it->id.c_str(), r.error.c_str());
      } else {
        ++rendered;
        if (!options.quiet) std::fprintf(stderr, "vagus-render: [%zu] %s\n", it->index, it->id.c_str());
      }
    }
    rows.push_back(manifest_row(grid, items.size(), *it, r));
  }
  std::string error;
  const fs::path manifest = options.out / manifest_name(options.shard);
  if (!write_text_atomic(manifest, format_csv(manifest_columns(), rows), error)) {
    std::fprintf(stderr, "vagus-render: %s\n", error.c_str());
    return 1;
  }
  if (!options.quiet) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr,
                 "vagus-render: grid '%s' shard %d/%d: %zu rendered, %zu existing, %d failed in %.1f s; %s\n",
                 grid.name.c_str(), options.shard.index, options.shard.count, rendered, existing, failed,
                 s, manifest.string().c_str());
  }
  return failed ? 1 : 0;
}

}  // namespace vagus::grid
