// Expression bundles: the shipped EMFACS files, evaluation, precedence and file errors.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include "expressions_test_support.h"
#include "vagus/expressions.h"

namespace vagus {
namespace {

using test::TempDir;

std::vector<DataIssue> errors_of(const std::vector<DataIssue>& issues) {
  std::vector<DataIssue> out;
  for (const auto& i : issues) {
    if (!i.warning) out.push_back(i);
  }
  return out;
}

TEST(ExpressionBundle, EvaluateScalesWeightsAndTones) {
  ExpressionBundle b;
  b.name = "test";
  b.actionUnits = {{6, Side::Both, 100.0f}, {14, Side::Right, 40.0f}};
  b.sympathetic = 20.0f;
  b.parasympathetic = 80.0f;
  const ExpressionValue v = evaluate_bundle(b, 0.5f);
  EXPECT_FLOAT_EQ(v.actionUnits.left[6], 0.5f);
  EXPECT_FLOAT_EQ(v.actionUnits.right[6], 0.5f);
  EXPECT_FLOAT_EQ(v.actionUnits.right[14], 0.2f);
  EXPECT_FLOAT_EQ(v.actionUnits.left[14], 0.0f);
  EXPECT_TRUE(v.hasTones);
  EXPECT_FLOAT_EQ(v.sympathetic, 10.0f);
  EXPECT_FLOAT_EQ(v.parasympathetic, 40.0f);
  EXPECT_EQ(v.units, (std::vector<int>{6, 14}));
}

TEST(ExpressionBundle, AnsModesAndClamping) {
  ExpressionBundle b;
  b.name = "t";
  b.actionUnits = {{4, Side::Both, 70.0f}, {4, Side::Both, 70.0f}};  // adds up, clamps to 1
  b.sympathetic = 90.0f;
  b.parasympathetic = 10.0f;
  const auto inconsistent = evaluate_bundle(b, 1.0f, AnsMode::Inconsistent);
  EXPECT_FLOAT_EQ(inconsistent.sympathetic, 10.0f);
  EXPECT_FLOAT_EQ(inconsistent.parasympathetic, 90.0f);
  EXPECT_FLOAT_EQ(inconsistent.actionUnits.get(4), 1.0f);
  const auto none = evaluate_bundle(b, 1.0f, AnsMode::None);
  EXPECT_FALSE(none.hasTones);
  EXPECT_FLOAT_EQ(none.sympathetic, 0.0f);
  const auto over = evaluate_bundle(b, 7.0f);  // amount clamped to 1
  EXPECT_FLOAT_EQ(over.sympathetic, 90.0f);
  const auto under = evaluate_bundle(b, -1.0f);
  EXPECT_FLOAT_EQ(under.actionUnits.get(4), 0.0f);
  EXPECT_EQ(parse_ans_mode("Inconsistent"), AnsMode::Inconsistent);
  EXPECT_EQ(parse_ans_mode("none"), AnsMode::None);
  EXPECT_FALSE(parse_ans_mode("sometimes").has_value());
}

TEST(ExpressionLibrary, EveryShippedBundleLoadsWithoutIssues) {
  const ExpressionLibrary library = ExpressionLibrary::with_builtin();
  for (const auto& issue : library.issues()) ADD_FAILURE() << issue.to_string();
  EXPECT_EQ(library.names(), (std::vector<std::string>{"anger", "contempt", "disgust", "fear",
                                                        "happiness", "sadness", "surprise"}));
}

// Figure 6 of the paper fixes happiness and fear. Fear keeps Figure 6's AUs and tones at the
// intensities an expression classifier reads as fear, with AU25 scored beside the jaw drop
// (docs/EXPRESSIONS.md); examples/grids/figure6 keeps the paper's own.
TEST(ExpressionLibrary, HappinessAndFearMatchFigure6) {
  const ExpressionLibrary library = ExpressionLibrary::with_builtin();
  const auto happy = library.evaluate("happiness", 1.0f);
  ASSERT_TRUE(happy);
  EXPECT_EQ(happy->units, (std::vector<int>{6, 12}));
  EXPECT_FLOAT_EQ(happy->actionUnits.get(6), 1.0f);
  EXPECT_FLOAT_EQ(happy->actionUnits.get(12), 1.0f);
  EXPECT_FLOAT_EQ(happy->parasympathetic, 100.0f);
  EXPECT_FLOAT_EQ(happy->sympathetic, 0.0f);

  const auto fear = library.evaluate("fear", 1.0f);
  ASSERT_TRUE(fear);
  // Figure 6's AUs and tones, plus AU25 (the lips part as the jaw drops). AU4, AU5 and AU20
  // at their apex and AU7 at 0.3, the documented intensity variant that tells fear from
  // surprise and sadness (docs/EXPRESSIONS.md); AU1 and AU2 at Figure 6's 0.75, AU26 at 0.6
  // (the jaw dropped less than in surprise, which read surprised at amount 0.6).
  EXPECT_EQ(fear->units, (std::vector<int>{1, 2, 4, 5, 7, 20, 25, 26}));
  for (int au : {1, 2, 25}) EXPECT_FLOAT_EQ(fear->actionUnits.get(au), 0.75f) << au;
  EXPECT_FLOAT_EQ(fear->actionUnits.get(26), 0.6f);
  for (int au : {4, 5, 20}) EXPECT_FLOAT_EQ(fear->actionUnits.get(au), 1.0f) << au;
  EXPECT_FLOAT_EQ(fear->actionUnits.get(7), 0.3f);
  EXPECT_FLOAT_EQ(fear->sympathetic, 100.0f);
  EXPECT_FLOAT_EQ(fear->parasympathetic, 0.0f);

  // The inconsistent variant of Figure 6 is the swap.
  const auto fearInconsistent = library.evaluate("fear", 1.0f, AnsMode::Inconsistent);
  EXPECT_FLOAT_EQ(fearInconsistent->sympathetic, 0.0f);
  EXPECT_FLOAT_EQ(fearInconsistent->parasympathetic, 100.0f);
}

TEST(ExpressionLibrary, AliasesAndCaseInsensitiveNames) {
  const ExpressionLibrary library = ExpressionLibrary::with_builtin();
  ASSERT_NE(library.find("joy"), nullptr);
  EXPECT_EQ(library.find("joy"), library.find("happiness"));
  EXPECT_EQ(library.find("FEAR"), library.find("fear"));
  std::string reason;
  EXPECT_EQ(library.find("ennui", &reason), nullptr);
  EXPECT_NE(reason.find("no expression named \"ennui\""), std::string::npos) << reason;
  EXPECT_NE(reason.find("happiness"), std::string::npos) << reason;
  EXPECT_FALSE(library.evaluate("ennui", 1.0f).has_value());
}

// The EMFACS prototypes (facts: OpenDBM / FACS table) in the documented variants the bundles
// chose (docs/EXPRESSIONS.md: sadness 1+4+15+17, anger 4+5+7+10+23+25, disgust 9 and 10
// with 15 and 17; AU25 with AU26 where the lips part): the AU sets and the sides.
TEST(ExpressionLibrary, EmfacsPrototypes) {
  const ExpressionLibrary library = ExpressionLibrary::with_builtin();
  const std::map<std::string, std::vector<int>> prototypes = {
      {"sadness", {1, 4, 15, 17}},         {"surprise", {1, 2, 5, 25, 26}},
      {"anger", {4, 5, 7, 10, 23, 25}},    {"disgust", {9, 10, 15, 17}},
      {"contempt", {12, 14}}};
  for (const auto& [name, aus] : prototypes) {
    const auto v = library.evaluate(name, 1.0f);
    ASSERT_TRUE(v) << name;
    EXPECT_EQ(v->units, aus) << name;
  }
  const auto contempt = library.evaluate("contempt", 1.0f);
  for (int au : {12, 14}) {  // R12A + R14A: right side only, low intensity
    EXPECT_GT(contempt->actionUnits.right[au], 0.0f);
    EXPECT_LE(contempt->actionUnits.right[au], 0.3f);
    EXPECT_EQ(contempt->actionUnits.left[au], 0.0f);
  }
}

// Whatever the shipped files say (read here independently), evaluate() gives.
TEST(ExpressionLibrary, EvaluateGivesWhatEachFileSays) {
  const ExpressionLibrary library = ExpressionLibrary::with_builtin();
  const auto dir = data_directory() / "expressions";
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".json") continue;
    ++files;
    std::ifstream in(entry.path());
    const auto j = nlohmann::json::parse(in);
    const auto v = library.evaluate(j.at("name").get<std::string>(), 0.6f);
    ASSERT_TRUE(v) << entry.path();
    ActionUnits expected;
    for (const auto& unit : j.at("actionUnits")) {
      const int au = unit.at("au").get<int>();
      const std::string side = unit.value("side", "BOTH");
      const float value = unit.at("weight").get<float>() / 100.0f * 0.6f;
      if (side != "RIGHT") expected.left[au] += value;
      if (side != "LEFT") expected.right[au] += value;
    }
    for (int au = 1; au <= kMaxActionUnit; ++au) {
      EXPECT_FLOAT_EQ(v->actionUnits.left[au], expected.left[au]) << entry.path() << " AU" << au;
      EXPECT_FLOAT_EQ(v->actionUnits.right[au], expected.right[au]) << entry.path() << " AU" << au;
    }
    EXPECT_FLOAT_EQ(v->sympathetic, j.at("ans").at("sympathetic").get<float>() * 0.6f);
    EXPECT_FLOAT_EQ(v->parasympathetic, j.at("ans").at("parasympathetic").get<float>() * 0.6f);
  }
  EXPECT_EQ(files, 7);
}

TEST(ExpressionLibrary, UserDirectoryWinsAndTakesOverAliases) {
  TempDir dir("user_bundles");
  dir.write("happy.json", R"({"format": "vagus-expression", "version": 1, "name": "Happiness",
    "actionUnits": [{"au": 12, "weight": 50}], "ans": {"sympathetic": 10, "parasympathetic": 20}})");
  dir.write("wonder.json", R"({"format": "vagus-expression", "version": 1, "name": "wonder",
    "aliases": ["awe"], "actionUnits": [{"au": 1, "weight": 30}, {"au": 2, "weight": 30, "side": "LEFT"}]})");
  ExpressionLibrary library = ExpressionLibrary::with_builtin();
  EXPECT_EQ(library.add_directory(dir.path()), 2u);
  EXPECT_TRUE(errors_of(library.issues()).empty());
  const auto happy = library.evaluate("happiness", 1.0f);
  ASSERT_TRUE(happy);
  EXPECT_EQ(happy->units, (std::vector<int>{12}));
  EXPECT_FLOAT_EQ(happy->actionUnits.get(12), 0.5f);
  EXPECT_EQ(library.find("joy"), library.find("happiness"));  // the alias follows the name
  // The replacement is reported, as a warning.
  bool reported = false;
  for (const auto& i : library.issues()) {
    reported = reported || (i.warning && i.message.find("replaces") != std::string::npos);
  }
  EXPECT_TRUE(reported);
  const auto awe = library.evaluate("awe", 1.0f, AnsMode::Consistent);
  ASSERT_TRUE(awe);
  EXPECT_FLOAT_EQ(awe->actionUnits.left[2], 0.3f);
  EXPECT_FLOAT_EQ(awe->actionUnits.right[2], 0.0f);
  EXPECT_FLOAT_EQ(awe->sympathetic, 0.0f);  // no "ans": no tones
}

TEST(ExpressionLibrary, DuplicateNameInOneDirectoryKeepsTheFirstFile) {
  TempDir dir("dup_bundles");
  dir.write("a.json", R"({"format": "vagus-expression", "version": 1, "name": "calm",
    "actionUnits": [{"au": 43, "weight": 20}]})");
  dir.write("b.json", R"({"format": "vagus-expression", "version": 1, "name": "calm",
    "actionUnits": [{"au": 12, "weight": 20}]})");
  ExpressionLibrary library;
  EXPECT_EQ(library.add_directory(dir.path()), 1u);
  ASSERT_EQ(errors_of(library.issues()).size(), 1u);
  EXPECT_NE(library.issues()[0].file.find("b.json"), std::string::npos);
  EXPECT_EQ(library.evaluate("calm", 1.0f)->units, (std::vector<int>{43}));
}

TEST(ExpressionLibrary, MissingDirectoryIsAnIssueNotAnException) {
  ExpressionLibrary library;
  EXPECT_EQ(library.add_directory("/nonexistent/vagus/bundles"), 0u);
  ASSERT_EQ(library.issues().size(), 1u);
  EXPECT_NE(library.issues()[0].message.find("cannot list directory"), std::string::npos);
}

struct BadBundle {
  const char* text;
  int line;
  const char* field;
  const char* message;  // a part of it
};

class BadBundleFile : public testing::TestWithParam<BadBundle> {};

TEST_P(BadBundleFile, ReportsFileLineAndField) {
  const BadBundle& bad = GetParam();
  std::vector<DataIssue> issues;
  EXPECT_FALSE(parse_bundle(bad.text, "bad.json", issues).has_value());
  const auto errors = errors_of(issues);
  ASSERT_FALSE(errors.empty());
  EXPECT_EQ(errors[0].file, "bad.json");
  EXPECT_EQ(errors[0].line, bad.line) << errors[0].to_string();
  EXPECT_EQ(errors[0].field, bad.field) << errors[0].to_string();
  EXPECT_NE(errors[0].message.find(bad.message), std::string::npos) << errors[0].to_string();
}

INSTANTIATE_TEST_SUITE_P(
    Errors, BadBundleFile,
    testing::Values(
        BadBundle{"{\n \"format\": \"vagus-expression\",\n \"version\": 1,\n \"name\": \"x\"\n"
                  " \"actionUnits\": []\n}",
                  5, "", "not valid JSON"},
        BadBundle{"{\n \"format\": \"vagus-expression\",\n \"version\": 1,\n \"name\": \"x\",\n"
                  " \"actionUnits\": [\n  {\"au\": 6, \"weight\": 100},\n  {\"weight\": 50}\n ]\n}",
                  7, "/actionUnits/1", "missing required field \"au\""},
        BadBundle{"{\"format\": \"vagus-expression\", \"version\": 1, \"name\": \"x\",\n"
                  " \"actionUnits\": [{\"au\": 6,\n   \"weight\": 140}]}",
                  3, "/actionUnits/0/weight", "outside 0 .. 100"},
        BadBundle{"{\"format\": \"vagus-expression\", \"version\": 1, \"name\": \"x\",\n"
                  " \"actionUnits\": [{\"au\": 6, \"weight\": 10, \"side\": \"UP\"}]}",
                  2, "/actionUnits/0/side", "not LEFT, RIGHT or BOTH"},
        BadBundle{"{\"format\": \"vagus-expression\", \"version\": 1, \"name\": \"x\",\n"
                  " \"actionUnits\": [{\"au\": 6.5, \"weight\": 10}]}",
                  2, "/actionUnits/0/au", "integer"},
        BadBundle{"{\"format\": \"vagus-clip\", \"version\": 1, \"name\": \"x\", \"actionUnits\": []}",
                  1, "/format", "is not \"vagus-expression\""},
        BadBundle{"{\"format\": \"vagus-expression\",\n\"version\": 3,\n\"name\": \"x\", \"actionUnits\": []}",
                  2, "/version", "not supported"},
        BadBundle{"{\"format\": \"vagus-expression\", \"version\": 1, \"name\": \"x\",\n"
                  "\"actionUnits\": [],\n\"ans\": {\"sympathetic\": \"high\", \"parasympathetic\": 0}}",
                  3, "/ans/sympathetic", "expected a number, found a string"},
        BadBundle{"[1, 2]", 1, "", "expected an object, found an array"}));

TEST(ExpressionBundleFile, UnknownFieldIsAWarningWithItsLine) {
  std::vector<DataIssue> issues;
  const auto b = parse_bundle(
      "{\"format\": \"vagus-expression\", \"version\": 1, \"name\": \"x\",\n"
      "\"actionUnits\": [{\"au\": 6, \"wieght\": 10, \"weight\": 20}]}",
      "typo.json", issues);
  ASSERT_TRUE(b.has_value());
  ASSERT_EQ(issues.size(), 1u);
  EXPECT_TRUE(issues[0].warning);
  EXPECT_EQ(issues[0].line, 2);
  EXPECT_EQ(issues[0].field, "/actionUnits/0/wieght");
  EXPECT_EQ(issues[0].to_string(),
            "typo.json:2: warning: /actionUnits/0/wieght: unknown field \"wieght\" ignored");
}

TEST(ExpressionLibrary, FailedFileExplainsTheLookup) {
  TempDir dir("broken_bundles");
  dir.write("pride.json", "{\"format\": \"vagus-expression\", \"version\": 1, \"name\": \"pride\",\n"
                          "\"actionUnits\": [{\"au\": 200, \"weight\": 10}]}");
  ExpressionLibrary library;
  library.add_directory(dir.path());
  std::string reason;
  EXPECT_EQ(library.find("pride", &reason), nullptr);
  EXPECT_NE(reason.find("could not be read"), std::string::npos) << reason;
  EXPECT_NE(reason.find("pride.json:2"), std::string::npos) << reason;
}

TEST(DataDirectory, EnvironmentOverride) {
  const char* env = std::getenv("VAGUS_DATA");
  const std::string original = env ? env : "";
  ::unsetenv("VAGUS_DATA");
  const auto builtin = data_directory();
  EXPECT_TRUE(std::filesystem::exists(builtin / "expressions" / "fear.json")) << builtin;
  ::setenv("VAGUS_DATA", "/somewhere/else", 1);
  EXPECT_EQ(data_directory(), std::filesystem::path("/somewhere/else"));
  ::setenv("VAGUS_DATA", "", 1);  // empty means unset
  EXPECT_EQ(data_directory(), builtin);
  if (env != nullptr) ::setenv("VAGUS_DATA", original.c_str(), 1);
  else ::unsetenv("VAGUS_DATA");
}

}  // namespace
}  // namespace vagus
