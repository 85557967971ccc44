// Reading the expression data files: JSON with precise, collected errors.
//
// nlohmann::json gives no source positions for values, so JsonContext finds the line of a
// field itself by walking the original text along the field's JSON pointer.
#pragma once

#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "vagus/expressions.h"
#include "vagus/face_state.h"

namespace vagus::detail {

using nlohmann::json;

// 1-based line of the value at `pointer` ("/a/0/b") in `text`; 0 when it cannot be found.
int locate_line(std::string_view text, std::string_view pointer);

// Reads a whole file (refusing more than kMaxDataFileBytes). nullopt + issue on failure.
std::optional<std::string> read_text_file(const std::filesystem::path& file,
                                          std::vector<DataIssue>& issues);

// The *.json files of a directory in file-name order; an issue when it cannot be listed.
std::vector<std::filesystem::path> json_files(const std::filesystem::path& dir,
                                              std::vector<DataIssue>& issues);

std::string lower(std::string_view text);
std::string pointer_append(const std::string& pointer, std::string_view key);
std::string pointer_append(const std::string& pointer, std::size_t index);

// Parsing state of one file: where issues go and whether any error made the file unusable.
class JsonContext {
 public:
  JsonContext(std::string_view text, std::string file, std::vector<DataIssue>& issues)
      : text_(text), file_(std::move(file)), issues_(issues) {}

  // Parses the text; nullopt (and an issue with the line) when it is not JSON.
  std::optional<json> parse();

  void error(const std::string& pointer, std::string message);
  void warn(const std::string& pointer, std::string message);
  bool failed() const { return failed_; }
  const std::string& file() const { return file_; }

  // Field readers. Each reports its own problems and returns nullopt on a missing (when
  // required) or malformed field. Ranges are inclusive.
  const json* member(const json& object, const std::string& pointer, std::string_view key,
                     bool required);
  std::optional<double> number(const json& object, const std::string& pointer,
                               std::string_view key, bool required, double min, double max);
  std::optional<std::string> string(const json& object, const std::string& pointer,
                                    std::string_view key, bool required);
  std::optional<Side> side(const json& object, const std::string& pointer,
                           std::string_view key);  // absent -> BOTH
  std::vector<std::string> string_list(const json& object, const std::string& pointer,
                                       std::string_view key);
  bool is_object(const json& value, const std::string& pointer);
  // Header check: "format" must equal `format`, "version" must be 1.
  // format must match; version must lie in oldest..version (oldest < 0: exactly version).
  // The version read goes to *read.
  bool header(const json& root, std::string_view format, int version, int oldest = -1,
              int* read = nullptr);
  // Warns about every key of `object` not in `known` (typos must not pass silently).
  void unknown_fields(const json& object, const std::string& pointer,
                      std::initializer_list<std::string_view> known);

 private:
  void report(const std::string& pointer, std::string message, bool warning);

  std::string_view text_;
  std::string file_;
  std::vector<DataIssue>& issues_;
  bool failed_ = false;
  std::size_t reported_ = 0;
};

std::optional<Side> parse_side(std::string_view text);  // LEFT | RIGHT | BOTH, any case
const char* side_name(Side side);                          // "LEFT", "RIGHT", "BOTH"

}  // namespace vagus::detail
