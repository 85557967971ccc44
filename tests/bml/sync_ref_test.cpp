// The time-value grammar: numbers and [block:]behaviour:sync[:N][+|-offset] references.
#include <gtest/gtest.h>

#include <string>

#include "vagus/bml/ast.h"

namespace vagus::bml {
namespace {

struct NumberCase {
  const char* text;
  double seconds;
};

class NumberTimeValue : public ::testing::TestWithParam<NumberCase> {};

TEST_P(NumberTimeValue, ParsesAsSeconds) {
  std::string error;
  const std::optional<TimeValue> value = parse_time_value(GetParam().text, &error);
  ASSERT_TRUE(value) << GetParam().text << ": " << error;
  ASSERT_TRUE(value->seconds);
  EXPECT_FALSE(value->ref);
  EXPECT_DOUBLE_EQ(*value->seconds, GetParam().seconds);
}

INSTANTIATE_TEST_SUITE_P(Grammar, NumberTimeValue,
                         ::testing::Values(NumberCase{"0", 0.0}, NumberCase{"1.5", 1.5},
                                           NumberCase{"  2.25\t", 2.25}, NumberCase{"+3", 3.0},
                                           NumberCase{"-0.3", -0.3}, NumberCase{".5", 0.5},
                                           NumberCase{"5.", 5.0}, NumberCase{"1e2", 100.0},
                                           NumberCase{"1.5E-1", 0.15},
                                           NumberCase{"-2e+1", -20.0},
                                           NumberCase{"0007", 7.0},
                                           NumberCase{"\n10\n", 10.0}));

struct RefCase {
  const char* text;
  const char* block;
  const char* behaviour;
  const char* sync;
  int index;
  double offset;
};

class RefTimeValue : public ::testing::TestWithParam<RefCase> {};

TEST_P(RefTimeValue, ParsesItsParts) {
  const RefCase& c = GetParam();
  std::string error;
  const std::optional<TimeValue> value = parse_time_value(c.text, &error);
  ASSERT_TRUE(value) << c.text << ": " << error;
  ASSERT_TRUE(value->ref) << c.text;
  EXPECT_FALSE(value->seconds);
  EXPECT_EQ(value->ref->block, c.block) << c.text;
  EXPECT_EQ(value->ref->behaviour, c.behaviour) << c.text;
  EXPECT_EQ(value->ref->sync, c.sync) << c.text;
  EXPECT_EQ(value->ref->index, c.index) << c.text;
  EXPECT_DOUBLE_EQ(value->ref->offset, c.offset) << c.text;
}

INSTANTIATE_TEST_SUITE_P(
    Grammar, RefTimeValue,
    ::testing::Values(
        RefCase{"beh1:start", "", "beh1", "start", 0, 0.0},
        RefCase{"beh1:end+0.5", "", "beh1", "end", 0, 0.5},
        RefCase{"beh1:end-0.3", "", "beh1", "end", 0, -0.3},
        RefCase{"beh1:end + 0.5", "", "beh1", "end", 0, 0.5},
        RefCase{"beh1:end -\t0.3 ", "", "beh1", "end", 0, -0.3},
        RefCase{"  g1:stroke  ", "", "g1", "stroke", 0, 0.0},
        RefCase{"bml2:g1:end", "bml2", "g1", "end", 0, 0.0},
        RefCase{"bml2:g1:end+1", "bml2", "g1", "end", 0, 1.0},
        RefCase{"g1:stroke:2", "", "g1", "stroke", 2, 0.0},
        RefCase{"g1:stroke:2-0.3", "", "g1", "stroke", 2, -0.3},
        RefCase{"bml1:h1:stroke:3+0.25", "bml1", "h1", "stroke", 3, 0.25},
        RefCase{"beh1:end+1e-1", "", "beh1", "end", 0, 0.1},
        RefCase{"beh1:end-1E+1", "", "beh1", "end", 0, -10.0},
        RefCase{"beh1:end+.5", "", "beh1", "end", 0, 0.5},
        RefCase{"my-beh:end-0.5", "", "my-beh", "end", 0, -0.5},
        RefCase{"a.b:my-sync", "", "a.b", "my-sync", 0, 0.0},
        RefCase{"a:my-sync-0.5", "", "a", "my-sync", 0, -0.5},
        RefCase{"s1:w_3", "", "s1", "w_3", 0, 0.0},
        RefCase{"beh1 : start", "", "beh1", "start", 0, 0.0},
        RefCase{"_x:_y", "", "_x", "_y", 0, 0.0},
        RefCase{"g1:strokeStart:12", "", "g1", "strokeStart", 12, 0.0}));

struct BadCase {
  const char* text;
  const char* message_part;  // a fragment the error message must contain
};

class BadTimeValue : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadTimeValue, IsRefusedWithAMessage) {
  std::string error;
  EXPECT_FALSE(parse_time_value(GetParam().text, &error)) << GetParam().text;
  EXPECT_NE(error.find(GetParam().message_part), std::string::npos)
      << GetParam().text << " -> " << error;
}

INSTANTIATE_TEST_SUITE_P(
    Grammar, BadTimeValue,
    ::testing::Values(BadCase{"", "empty"}, BadCase{"   ", "empty"},
                      BadCase{"abc", "neither a number nor a sync reference"},
                      BadCase{"1.5s", "not a number"}, BadCase{"1,5", "not a number"},
                      BadCase{"--1", "not a number"}, BadCase{"1e", "not a number"},
                      BadCase{"+", "not a number"}, BadCase{".", "not a number"},
                      BadCase{"inf", "neither"}, BadCase{"nan", "neither"},
                      BadCase{"0x10", "not a number"}, BadCase{"1e999", "not a number"},
                      BadCase{"beh1:", "missing sync point"},
                      BadCase{":start", "missing behaviour id"},
                      BadCase{"beh1:end+", "bad offset"},
                      BadCase{"beh1:end+x", "bad offset"},
                      BadCase{"beh1:end+0.5s", "bad offset"},
                      BadCase{"beh1:end++0.5", "bad offset"},
                      BadCase{"beh1:stroke:0", "must be 1 or more"},
                      BadCase{"a:b:c:d:e", "too many"}, BadCase{"a:b:c:d", "too many parts"},
                      BadCase{"1beh:start", "bad behaviour id"},
                      BadCase{"beh 1:start", "bad behaviour id"},
                      BadCase{"beh1:st art", "bad sync point"},
                      BadCase{"beh1:2", "bad sync point"},
                      BadCase{":g1:start", "missing block id"},
                      BadCase{"b 2:g1:start", "bad block id"},
                      BadCase{"beh1:stroke:99999999999", "bad sync point"}));

TEST(TimeValue, ErrorPointerIsOptional) {
  EXPECT_FALSE(parse_time_value("??"));
  EXPECT_TRUE(parse_time_value("1"));
}

TEST(TimeValue, ErrorIsUntouchedOnSuccess) {
  std::string error = "unchanged";
  EXPECT_TRUE(parse_time_value("g1:end", &error));
  EXPECT_EQ(error, "unchanged");
}

TEST(TimeValue, NegativeNumbersAreSyntacticallyValid) {
  // Whether a time before the block start is schedulable is the scheduler's decision.
  const std::optional<TimeValue> value = parse_time_value("-2");
  ASSERT_TRUE(value && value->seconds);
  EXPECT_DOUBLE_EQ(*value->seconds, -2.0);
}

}  // namespace
}  // namespace vagus::bml
