#include "vagus_paths.h"  // generated: where the tree lies
#include "json_support.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <system_error>

namespace vagus {

std::filesystem::path data_directory() {
  if (const char* env = std::getenv("VAGUS_DATA"); env != nullptr && *env != '\0') {
    return std::filesystem::path(env);
  }
#ifdef VAGUS_SOURCE_DIR
  return std::filesystem::path(VAGUS_SOURCE_DIR) / "data";
#else
  return std::filesystem::path("data");
#endif
}

std::string DataIssue::to_string() const {
  std::string out = file.empty() ? std::string("<text>") : file;
  if (line > 0) out += ":" + std::to_string(line);
  out += ": ";
  if (warning) out += "warning: ";
  if (!field.empty()) out += field + ": ";
  out += message;
  return out;
}

}  // namespace vagus

namespace vagus::detail {
namespace {

// A minimal JSON scanner over the original text: enough to skip values and follow a pointer.
class Scanner {
 public:
  explicit Scanner(std::string_view s) : s_(s) {}

  // Offset of the value at `tokens` below the value starting at the current position.
  std::optional<std::size_t> find(const std::vector<std::string>& tokens, std::size_t depth) {
    ws();
    if (depth == tokens.size()) return i_;
    if (i_ >= s_.size()) return std::nullopt;
    if (s_[i_] == '{') {
      ++i_;
      while (true) {
        ws();
        if (i_ >= s_.size() || s_[i_] == '}') return std::nullopt;
        std::string key;
        if (!string(&key)) return std::nullopt;
        ws();
        if (i_ >= s_.size() || s_[i_] != ':') return std::nullopt;
        ++i_;
        if (key == tokens[depth]) return find(tokens, depth + 1);
        if (!skip()) return std::nullopt;
        ws();
        if (i_ < s_.size() && s_[i_] == ',') ++i_;
      }
    }
    if (s_[i_] == '[') {
      ++i_;
      char* end = nullptr;
      const unsigned long want = std::strtoul(tokens[depth].c_str(), &end, 10);
      if (end == tokens[depth].c_str() || *end != '\0') return std::nullopt;
      for (unsigned long index = 0;; ++index) {
        ws();
        if (i_ >= s_.size() || s_[i_] == ']') return std::nullopt;
        if (index == want) return find(tokens, depth + 1);
        if (!skip()) return std::nullopt;
        ws();
        if (i_ < s_.size() && s_[i_] == ',') ++i_;
      }
    }
    return std::nullopt;
  }

 private:
  void ws() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool string(std::string* out) {
    if (i_ >= s_.size() || s_[i_] != '"') return false;
    ++i_;
    while (i_ < s_.size() && s_[i_] != '"') {
      if (s_[i_] == '\\' && i_ + 1 < s_.size()) {
        // Keys in our files are plain; keep escapes literally, which is enough to match.
        if (out) out->push_back(s_[i_ + 1]);
        i_ += 2;
        continue;
      }
      if (out) out->push_back(s_[i_]);
      ++i_;
    }
    if (i_ >= s_.size()) return false;
    ++i_;
    return true;
  }
  bool skip() {
    ws();
    if (i_ >= s_.size()) return false;
    const char c = s_[i_];
    if (c == '"') return string(nullptr);
    if (c == '{' || c == '[') {
      const char close = c == '{' ? '}' : ']';
      ++i_;
      while (true) {
        ws();
        if (i_ >= s_.size()) return false;
        if (s_[i_] == close) { ++i_; return true; }
        if (c == '{') {
          if (!string(nullptr)) return false;
          ws();
          if (i_ >= s_.size() || s_[i_] != ':') return false;
          ++i_;
        }
        if (!skip()) return false;
        ws();
        if (i_ < s_.size() && s_[i_] == ',') ++i_;
      }
    }
    while (i_ < s_.size() && s_[i_] != ',' && s_[i_] != '}' && s_[i_] != ']' &&
           !std::isspace(static_cast<unsigned char>(s_[i_]))) {
      ++i_;
    }
    return true;
  }

  std::string_view s_;
  std::size_t i_ = 0;
};

int line_of(std::string_view text, std::size_t offset) {
  offset = std::min(offset, text.size());
  return 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(offset), '\n'));
}

std::string describe(const json& value) {
  switch (value.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return "a boolean";
    case json::value_t::string: return "a string";
    case json::value_t::array: return "an array";
    case json::value_t::object: return "an object";
    default: return "a number";
  }
}

}  // namespace

int locate_line(std::string_view text, std::string_view pointer) {
  std::vector<std::string> tokens;
  if (!pointer.empty()) {
    std::size_t pos = 1;  // skip the leading '/'
    while (pos <= pointer.size()) {
      const std::size_t next = std::min(pointer.find('/', pos), pointer.size());
      std::string token(pointer.substr(pos, next - pos));
      // RFC 6901 escapes.
      for (std::size_t k = 0; (k = token.find('~', k)) != std::string::npos; ++k) {
        if (k + 1 < token.size()) token.replace(k, 2, token[k + 1] == '1' ? "/" : "~");
      }
      tokens.push_back(std::move(token));
      pos = next + 1;
    }
  }
  Scanner scanner(text);
  const auto offset = scanner.find(tokens, 0);
  return offset ? line_of(text, *offset) : 0;
}

std::optional<std::string> read_text_file(const std::filesystem::path& file,
                                          std::vector<DataIssue>& issues) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(file, ec);
  if (ec) {
    issues.push_back({file.string(), 0, "", "cannot read: " + ec.message()});
    return std::nullopt;
  }
  if (size > kMaxDataFileBytes) {
    issues.push_back({file.string(), 0, "",
                      "file of " + std::to_string(size) + " bytes exceeds kMaxDataFileBytes (" +
                          std::to_string(kMaxDataFileBytes) + ")"});
    return std::nullopt;
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    issues.push_back({file.string(), 0, "", "cannot open"});
    return std::nullopt;
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::vector<std::filesystem::path> json_files(const std::filesystem::path& dir,
                                              std::vector<DataIssue>& issues) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  std::filesystem::directory_iterator it(dir, ec);
  if (ec) {
    issues.push_back({dir.string(), 0, "", "cannot list directory: " + ec.message()});
    return files;
  }
  for (const auto& entry : it) {
    std::error_code fec;
    if (entry.is_regular_file(fec) && entry.path().extension() == ".json") {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::string lower(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string pointer_append(const std::string& pointer, std::string_view key) {
  std::string out = pointer + "/";
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

std::string pointer_append(const std::string& pointer, std::size_t index) {
  return pointer + "/" + std::to_string(index);
}

std::optional<json> JsonContext::parse() {
  try {
    return json::parse(text_.begin(), text_.end());
  } catch (const json::parse_error& e) {
    // e.byte is 1-based, the position just past the offending character.
    const std::size_t at = e.byte > 0 ? e.byte - 1 : 0;
    std::string what = e.what();
    // Keep the useful tail of nlohmann's message ("syntax error while parsing ...").
    const auto pos = what.find("syntax error");
    issues_.push_back({file_, line_of(text_, at), "",
                       "not valid JSON: " + (pos != std::string::npos ? what.substr(pos) : what)});
    failed_ = true;
    return std::nullopt;
  } catch (const json::exception& e) {
    // Not a syntax error: a number beyond a double (out_of_range). Every reader of bundles,
    // appraisal tables and clips comes through here, so none of them lets it escape.
    issues_.push_back({file_, 1, "", std::string("not usable JSON: ") + e.what()});
    failed_ = true;
    return std::nullopt;
  }
}

void JsonContext::error(const std::string& pointer, std::string message) {
  failed_ = true;
  report(pointer, std::move(message), false);
}

void JsonContext::warn(const std::string& pointer, std::string message) {
  report(pointer, std::move(message), true);
}

void JsonContext::report(const std::string& pointer, std::string message, bool warning) {
  // Each issue costs a walk of the text to find its line: cap them, so that a huge broken
  // file costs O(size), not O(size x issues).
  if (reported_ == kMaxIssuesPerFile) {
    issues_.push_back({file_, 0, "", "further issues in this file not reported (kMaxIssuesPerFile)",
                       true});
  }
  if (reported_++ >= kMaxIssuesPerFile) return;
  issues_.push_back({file_, locate_line(text_, pointer), pointer, std::move(message), warning});
}

const json* JsonContext::member(const json& object, const std::string& pointer,
                                std::string_view key, bool required) {
  const auto it = object.find(key);
  if (it == object.end()) {
    if (required) error(pointer, "missing required field \"" + std::string(key) + "\"");
    return nullptr;
  }
  return &*it;
}

std::optional<double> JsonContext::number(const json& object, const std::string& pointer,
                                          std::string_view key, bool required, double min,
                                          double max) {
  const json* value = member(object, pointer, key, required);
  if (value == nullptr) return std::nullopt;
  const std::string where = pointer_append(pointer, key);
  if (!value->is_number()) {
    error(where, "expected a number, found " + describe(*value));
    return std::nullopt;
  }
  const double v = value->get<double>();
  if (!std::isfinite(v) || v < min || v > max) {
    std::ostringstream msg;
    msg << "value " << v << " outside " << min << " .. " << max;
    error(where, msg.str());
    return std::nullopt;
  }
  return v;
}

std::optional<std::string> JsonContext::string(const json& object, const std::string& pointer,
                                               std::string_view key, bool required) {
  const json* value = member(object, pointer, key, required);
  if (value == nullptr) return std::nullopt;
  if (!value->is_string()) {
    error(pointer_append(pointer, key), "expected a string, found " + describe(*value));
    return std::nullopt;
  }
  return value->get<std::string>();
}

std::optional<Side> JsonContext::side(const json& object, const std::string& pointer,
                                      std::string_view key) {
  const auto text = string(object, pointer, key, false);
  if (!text) return object.contains(key) ? std::nullopt : std::optional<Side>(Side::Both);
  const auto s = parse_side(*text);
  if (!s) error(pointer_append(pointer, key), "side \"" + *text + "\" is not LEFT, RIGHT or BOTH");
  return s;
}

std::vector<std::string> JsonContext::string_list(const json& object, const std::string& pointer,
                                                  std::string_view key) {
  std::vector<std::string> out;
  const json* value = member(object, pointer, key, false);
  if (value == nullptr) return out;
  const std::string where = pointer_append(pointer, key);
  if (value->is_string()) {  // one entry may be written without the array
    out.push_back(value->get<std::string>());
    return out;
  }
  if (!value->is_array()) {
    error(where, "expected an array of strings, found " + describe(*value));
    return out;
  }
  for (std::size_t i = 0; i < value->size(); ++i) {
    if (!(*value)[i].is_string()) {
      error(pointer_append(where, i), "expected a string, found " + describe((*value)[i]));
      continue;
    }
    out.push_back((*value)[i].get<std::string>());
  }
  return out;
}

bool JsonContext::is_object(const json& value, const std::string& pointer) {
  if (value.is_object()) return true;
  error(pointer, "expected an object, found " + describe(value));
  return false;
}

bool JsonContext::header(const json& root, std::string_view format, int version, int oldest,
                         int* read) {
  const auto f = string(root, "", "format", true);
  if (f && *f != format) {
    error("/format", "format \"" + *f + "\" is not \"" + std::string(format) + "\"");
    return false;
  }
  const auto v = number(root, "", "version", true, 0, 1e9);
  if (oldest < 0) oldest = version;
  if (v && (*v < oldest || *v > version || std::floor(*v) != *v)) {
    std::ostringstream msg;
    msg << "version " << *v << " is not supported (this reader knows version ";
    if (oldest == version) msg << version << ")";
    else msg << oldest << " to " << version << ")";
    error("/version", msg.str());
    return false;
  }
  if (v && read != nullptr) *read = static_cast<int>(*v);
  return f && v;
}

void JsonContext::unknown_fields(const json& object, const std::string& pointer,
                                 std::initializer_list<std::string_view> known) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    if (std::find(known.begin(), known.end(), it.key()) == known.end()) {
      warn(pointer_append(pointer, it.key()), "unknown field \"" + it.key() + "\" ignored");
    }
  }
}

std::optional<Side> parse_side(std::string_view text) {
  const std::string s = lower(text);
  if (s == "both") return Side::Both;
  if (s == "left") return Side::Left;
  if (s == "right") return Side::Right;
  return std::nullopt;
}

const char* side_name(Side side) {
  switch (side) {
    case Side::Left: return "LEFT";
    case Side::Right: return "RIGHT";
    case Side::Both: break;
  }
  return "BOTH";
}

}  // namespace vagus::detail
