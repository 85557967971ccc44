// vg:emotion and vg:animation attributes against the shipped libraries.
#include <gtest/gtest.h>

#include "vagus/clip.h"
#include "vagus/expressions.h"

namespace vagus {
namespace {

bml::Behaviour behaviour(bml::BehaviourType type, std::map<std::string, std::string> attributes) {
  bml::Behaviour b;
  b.id = "e1";
  b.type = type;
  b.attributes = std::move(attributes);
  return b;
}

TEST(ResolveEmotion, NameAmountAndAns) {
  const ExpressionLibrary library = ExpressionLibrary::with_builtin();
  std::vector<bml::Warning> warnings;
  const auto r = resolve_emotion(
      behaviour(bml::BehaviourType::Emotion, {{"name", "joy"}, {"amount", "0.5"}, {"ans", "inconsistent"}}),
      library, warnings);
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(r->bundle->name, "happiness");
  EXPECT_FLOAT_EQ(r->value.actionUnits.get(12), 0.5f);
  EXPECT_FLOAT_EQ(r->value.sympathetic, 50.0f);  // swapped: happiness P = 100
  EXPECT_FLOAT_EQ(r->value.parasympathetic, 0.0f);
}

TEST(ResolveEmotion, BadValuesWarnUnknownNamesFail) {
  const ExpressionLibrary library = ExpressionLibrary::with_builtin();
  std::vector<bml::Warning> warnings;
  const auto r = resolve_emotion(
      behaviour(bml::BehaviourType::Emotion, {{"name", "fear"}, {"amount", "3"}, {"ans", "maybe"}}),
      library, warnings);
  ASSERT_TRUE(r.has_value());
  EXPECT_FLOAT_EQ(r->amount, 1.0f);
  EXPECT_EQ(r->ans, AnsMode::Consistent);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0].type, bml::WarningType::ParsingFailure);
  EXPECT_EQ(warnings[0].id, "e1");
  warnings.clear();
  EXPECT_FALSE(resolve_emotion(behaviour(bml::BehaviourType::Emotion, {{"name", "ennui"}}), library, warnings));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].type, bml::WarningType::CannotCreateBehaviour);
  EXPECT_NE(warnings[0].description.find("ennui"), std::string::npos);
  warnings.clear();
  EXPECT_FALSE(resolve_emotion(behaviour(bml::BehaviourType::Emotion, {}), library, warnings));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].description.find("needs a name"), std::string::npos);
}

TEST(ResolveAnimation, SpeedScalesTheDuration) {
  const ClipLibrary library = ClipLibrary::with_builtin();
  std::vector<bml::Warning> warnings;
  const auto r = resolve_animation(
      behaviour(bml::BehaviourType::Animation, {{"name", "nod_smile"}, {"speed", "2"}, {"amount", "0.4"}}),
      library, warnings);
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(warnings.empty());
  EXPECT_DOUBLE_EQ(r->speed, 2.0);
  EXPECT_FLOAT_EQ(r->amount, 0.4f);
  EXPECT_DOUBLE_EQ(r->duration, r->clip->duration() / 2.0);
  EXPECT_DOUBLE_EQ(r->clip_time(0.5), 1.0);
}

TEST(ResolveAnimation, UnknownClipAndBadSpeed) {
  const ClipLibrary library = ClipLibrary::with_builtin();
  std::vector<bml::Warning> warnings;
  EXPECT_FALSE(resolve_animation(behaviour(bml::BehaviourType::Animation, {{"name", "moonwalk"}}),
                                 library, warnings));
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].type, bml::WarningType::CannotCreateBehaviour);
  EXPECT_NE(warnings[0].description.find("no clip named \"moonwalk\""), std::string::npos);
  warnings.clear();
  const auto r = resolve_animation(
      behaviour(bml::BehaviourType::Animation, {{"name", "nod_smile"}, {"speed", "0"}}), library, warnings);
  ASSERT_TRUE(r.has_value());
  EXPECT_DOUBLE_EQ(r->speed, kMinAnimationSpeed);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].description.find("clamped"), std::string::npos);
  warnings.clear();
  const auto f = resolve_animation(
      behaviour(bml::BehaviourType::Animation, {{"name", "nod_smile"}, {"speed", "fast"}}), library, warnings);
  ASSERT_TRUE(f.has_value());
  EXPECT_DOUBLE_EQ(f->speed, 1.0);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].type, bml::WarningType::ParsingFailure);
}

}  // namespace
}  // namespace vagus
