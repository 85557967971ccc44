// Expression bundles: named sets of weighted Action Units with their autonomic tones.
//
//   vagus::ExpressionLibrary library = vagus::ExpressionLibrary::with_builtin();
//   library.add_directory("/home/me/expressions");      // user bundles win over built-ins
//   for (const auto& issue : library.issues()) log(issue.to_string());
//   if (auto fear = library.evaluate("fear", 0.8f, vagus::AnsMode::Consistent)) {
//     targets.actionUnits = fear->actionUnits;  // per side, 0..1
//     targets.sympathetic = fear->sympathetic;  // 0..100
//   }
//
// A bundle is a JSON file (format "vagus-expression", version 1; docs/EXPRESSIONS.md): AUs
// with a weight 0..100 and a side, the consistent sympathetic/parasympathetic tones, and one
// intensity parameter (`amount`, 0..1) that scales all of them (the paper's section 4.2.1).
// The built-in EMFACS bundles live in data/expressions/. Pure data and pure functions: no
// clock, no GL; bad files become DataIssue values, never exceptions.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "vagus/bml/ast.h"
#include "vagus/bml/warning.h"
#include "vagus/face_state.h"

namespace vagus {

// ---- Data files, shared by bundles, the appraisal table and clips ----

// Root of the shipped data files: $VAGUS_DATA when set and non-empty, else
// VAGUS_SOURCE_DIR/data (the compile definition the build sets to the source root).
std::filesystem::path data_directory();

// One problem found in a data file. `line` is 1-based (0 when unknown), `field` a JSON
// pointer ("/actionUnits/2/au"; empty for the whole file).
struct DataIssue {
  std::string file;
  int line = 0;
  std::string field;
  std::string message;
  bool warning = false;  // true: the file is still used (an unknown field, a replaced name)
  // "file:line: field: message" ("file:line: warning: ..." for warnings), the form compilers
  // use, so editors can jump to it.
  std::string to_string() const;
};

// Limits on data files, named so that a hostile or broken file cannot exhaust memory.
inline constexpr std::size_t kMaxDataFileBytes = 16u << 20;  // larger files are refused
inline constexpr std::size_t kMaxIssuesPerFile = 100;        // further ones are summarised

// ---- Bundles ----

// How a bundle's autonomic tones accompany its AUs (vg:emotion ans="...").
enum class AnsMode {
  Consistent,    // the bundle's own tones
  Inconsistent,  // sympathetic and parasympathetic swapped (the paper's Figure 6, right)
  None,          // AUs only
};
// Parses "consistent" | "inconsistent" | "none" (case-insensitive).
std::optional<AnsMode> parse_ans_mode(std::string_view text);
// The name as BML writes it (vg:emotion ans="...").
const char* ans_mode_name(AnsMode mode);

struct BundleActionUnit {
  int au = 0;                 // FACS number, 1..kMaxActionUnit
  Side side = Side::Both;
  float weight = 0.0f;        // 0..100, the intensity at amount = 1
};

struct ExpressionBundle {
  std::string name;                  // lower case, unique in a library
  std::vector<std::string> aliases;  // further names ("joy" for happiness), lower case
  std::string description;
  std::vector<std::string> sources;  // citations for the AUs and tones
  std::vector<BundleActionUnit> actionUnits;
  float sympathetic = 0.0f;          // consistent tones at amount = 1, 0..100
  float parasympathetic = 0.0f;
  std::string file;                  // where it was read from (empty when built in code)
};

// What a bundle asks of the face at one amount.
struct ExpressionValue {
  ActionUnits actionUnits;        // 0..1 per side; AUs the bundle does not name stay 0
  std::vector<int> units;         // the AU numbers the bundle drives, ascending, unique
  bool hasTones = false;          // false for AnsMode::None
  float sympathetic = 0.0f;       // 0..100
  float parasympathetic = 0.0f;
};

// Evaluates one bundle: AU = weight / 100 * amount, tones = tone * amount (swapped for
// Inconsistent). `amount` is clamped to 0..1; several entries for one AU and side add up,
// clamped to 1.
ExpressionValue evaluate_bundle(const ExpressionBundle& bundle, float amount,
                                AnsMode mode = AnsMode::Consistent);

// Reads one bundle file's text. On failure returns nullopt and appends to `issues`;
// warnings that do not prevent use (an unknown field) are appended too.
std::optional<ExpressionBundle> parse_bundle(std::string_view text, const std::string& file,
                                             std::vector<DataIssue>& issues);

// Bundles by name and alias, from a sequence of directories.
//
// Precedence: directories are read in the order they are added and a later directory wins:
// a bundle whose name or alias is already known replaces the earlier meaning of that name
// (the replacement is reported as an issue so that it is never silent). Inside one
// directory, files are read in file-name order and a name defined twice keeps the first.
// Names are matched case-insensitively.
class ExpressionLibrary {
 public:
  ExpressionLibrary() = default;

  // The library holding data_directory()/expressions (the EMFACS basic emotions).
  static ExpressionLibrary with_builtin();

  // Reads every *.json in `dir` (not recursive). Returns the number of bundles taken; a
  // missing or unreadable directory is an issue, not an exception.
  std::size_t add_directory(const std::filesystem::path& dir);
  // Adds one bundle built in code, with the same precedence as a directory read last.
  void add(ExpressionBundle bundle);

  // nullptr when unknown, with a reason fit for a warning in `reason` (which file failed, or
  // the names that are known).
  const ExpressionBundle* find(std::string_view name, std::string* reason = nullptr) const;
  std::optional<ExpressionValue> evaluate(std::string_view name, float amount,
                                          AnsMode mode = AnsMode::Consistent) const;

  std::vector<std::string> names() const;  // primary names, sorted
  const std::vector<DataIssue>& issues() const { return issues_; }

 private:
  std::vector<ExpressionBundle> bundles_;
  std::map<std::string, std::size_t, std::less<>> index_;  // name or alias -> bundles_
  std::map<std::string, std::string, std::less<>> failed_;  // file stem -> first error
  std::vector<DataIssue> issues_;
};

// ---- vg:emotion ----

// What a vg:emotion behaviour asks for, once checked against a library.
struct EmotionRequest {
  const ExpressionBundle* bundle = nullptr;  // never null in a returned request
  float amount = 1.0f;                       // 0..1
  AnsMode ans = AnsMode::Consistent;
  ExpressionValue value;                     // evaluate_bundle(*bundle, amount, ans)
};

// Reads vg:emotion name="..." amount="0..1" (default 1) ans="consistent|inconsistent|none"
// (default consistent). An unknown or unreadable bundle gives nullopt with a
// CANNOT_CREATE_BEHAVIOR warning (the library's reason); an amount outside 0..1 is clamped
// and a malformed amount or ans falls back to its default, each with a PARSING_FAILURE
// warning. Warning ids are the behaviour's id (the caller prefixes the block id).
std::optional<EmotionRequest> resolve_emotion(const bml::Behaviour& emotion,
                                              const ExpressionLibrary& library,
                                              std::vector<bml::Warning>& warnings);

}  // namespace vagus
