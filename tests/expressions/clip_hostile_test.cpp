// Hostile clip files, built in code: bounded tracks, keys and nesting, finite numbers, and
// the file-size limit for text from memory as for files.
#include <gtest/gtest.h>

#include <string>

#include "vagus/appraisal.h"
#include "vagus/clip.h"
#include "vagus/expressions.h"

namespace vagus {
namespace {

const DataIssue* first_error(const ClipReadResult& r) {
  for (const auto& i : r.issues)
    if (!i.warning) return &i;
  return nullptr;
}

void expect_refused(const std::string& text, const std::string& why) {
  const ClipReadResult r = read_clip(text, "hostile.json");
  EXPECT_FALSE(r.clip.has_value());
  const DataIssue* e = first_error(r);
  ASSERT_NE(e, nullptr);
  EXPECT_NE(e->message.find(why), std::string::npos) << e->to_string();
}

std::string track_of(std::size_t keys) {
  std::string t = "{\"type\": \"au\", \"au\": 12, \"keys\": [";
  for (std::size_t k = 0; k < keys; ++k) t += (k ? ",{\"time\":" : "{\"time\":") + std::to_string(k) + ",\"value\":0}";
  return t + "]}";
}

TEST(ClipHostile, DeepNestingIsRefusedBeforeParsing) {
  // The issue locator walks the text recursively: 200,000 levels would overflow its stack.
  expect_refused("{\"format\": \"vagus-clip\", \"version\": 2, \"note\": " + std::string(200000, '[') +
                     std::string(200000, ']') + "}",
                 "kMaxClipJsonDepth");
  // Brackets inside strings are text, not nesting.
  const ClipReadResult r = read_clip("{\"format\": \"vagus-clip\", \"version\": 2, \"note\": \"" +
                                         std::string(1000, '[') + "\", \"tracks\": [" + track_of(2) + "]}",
                                     "note.json");
  EXPECT_TRUE(r.clip.has_value());
}

TEST(ClipHostile, GazePositionsMustBeFiniteAndBounded) {
  // 1e300 does not fit a float: narrowed unchecked, it was undefined behaviour.
  expect_refused(R"({"format": "vagus-clip", "version": 2, "gaze": [{"time": 0, "position": [1e300, 0, 1]}]})",
                 "kMaxGazeCoordinate");
  expect_refused(R"({"format": "vagus-clip", "version": 2, "gaze": [{"time": 0, "position": [0, -2e6, 1]}]})",
                 "kMaxGazeCoordinate");
  const ClipReadResult r =
      read_clip(R"({"format": "vagus-clip", "version": 2, "gaze": [{"time": 0, "position": [0.1, 1.6, 2]}]})");
  ASSERT_TRUE(r.clip.has_value());
  EXPECT_FLOAT_EQ(r.clip->gaze[0].position->y, 1.6f);
}

TEST(ClipHostile, KeysOfAllTracksTogetherAreBounded) {
  // Five tracks at kMaxKeysPerTrack are allowed (500,000 keys), one key more is not.
  std::string text = "{\"format\": \"vagus-clip\", \"version\": 2, \"tracks\": [";
  for (int t = 0; t < 5; ++t) text += (t ? "," : "") + track_of(kMaxKeysPerTrack);
  text += "," + track_of(1) + "]}";
  ASSERT_LT(text.size(), kMaxDataFileBytes);
  expect_refused(text, "kMaxClipKeys");
}

TEST(ClipHostile, TracksAndKeysPerTrackAreBounded) {
  std::string text = "{\"format\": \"vagus-clip\", \"version\": 2, \"tracks\": [";
  for (std::size_t t = 0; t <= kMaxClipTracks; ++t) text += (t ? "," : "") + track_of(1);
  expect_refused(text + "]}", "kMaxClipTracks");
  expect_refused("{\"format\": \"vagus-clip\", \"version\": 2, \"tracks\": [" + track_of(kMaxKeysPerTrack + 1) + "]}",
                 "kMaxKeysPerTrack");
}

TEST(ClipHostile, NumbersBeyondADoubleAreAnIssueNotAnException) {
  // nlohmann::json throws out_of_range (not parse_error) for them.
  expect_refused("{\"format\": \"vagus-clip\", \"version\": 2, \"note\": 1" + std::string(400, '7') + "}",
                 "not usable JSON");
}

TEST(ClipHostile, TextFromMemoryHasTheFileSizeLimit) {
  expect_refused(std::string(kMaxDataFileBytes + 1, ' '), "kMaxDataFileBytes");
}

}  // namespace
}  // namespace vagus

// The bundle and appraisal readers share the clip's JSON front end: a number beyond a double
// is an issue for them too, never an exception on the thread that loads them.
TEST(DataFilesHostile, NumbersBeyondADoubleAreAnIssueInBundlesAndAppraisalTables) {
  const std::string huge = "1" + std::string(400, '7');
  std::vector<vagus::DataIssue> issues;
  EXPECT_FALSE(vagus::parse_bundle("{\"name\": \"x\", \"amount\": " + huge + "}", "x.json", issues));
  ASSERT_FALSE(issues.empty());
  EXPECT_NE(issues.back().message.find("not usable JSON"), std::string::npos);
  issues.clear();
  EXPECT_FALSE(vagus::parse_appraisal_table("{\"checks\": " + huge + "}", "a.json", issues));
  ASSERT_FALSE(issues.empty());
  EXPECT_NE(issues.back().message.find("not usable JSON"), std::string::npos);
}
