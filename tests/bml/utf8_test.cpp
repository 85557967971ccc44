#include "vagus/utf8.h"

#include <gtest/gtest.h>

namespace {

TEST(Utf8, AcceptsWellFormedText) {
  EXPECT_TRUE(vagus::valid_utf8(""));
  EXPECT_TRUE(vagus::valid_utf8("plain ascii"));
  EXPECT_TRUE(vagus::valid_utf8("caf\xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80"));  // é € 😀
  EXPECT_TRUE(vagus::valid_utf8("\xF4\x8F\xBF\xBF"));                          // U+10FFFF
}

TEST(Utf8, RefusesMalformedSequences) {
  EXPECT_FALSE(vagus::valid_utf8("\xFF"));
  EXPECT_FALSE(vagus::valid_utf8("a\x80"));              // lone continuation byte
  EXPECT_FALSE(vagus::valid_utf8("\xC0\xAF"));           // overlong '/'
  EXPECT_FALSE(vagus::valid_utf8("\xE0\x80\xAF"));       // overlong, three bytes
  EXPECT_FALSE(vagus::valid_utf8("\xED\xA0\x80"));       // surrogate U+D800
  EXPECT_FALSE(vagus::valid_utf8("\xF4\x90\x80\x80"));   // above U+10FFFF
  EXPECT_FALSE(vagus::valid_utf8("\xE2\x82"));           // truncated
}

TEST(Utf8, FindsControlCharacters) {
  EXPECT_FALSE(vagus::has_control_characters("a b"));
  EXPECT_TRUE(vagus::has_control_characters("a\nb"));
  EXPECT_FALSE(vagus::has_control_characters("a\tb\n", true));
  EXPECT_TRUE(vagus::has_control_characters(std::string("a\0b", 3), true));
  EXPECT_TRUE(vagus::has_control_characters("a\x7F"));
}

TEST(Utf8, SanitizeReplacesOnlyMalformedBytes) {
  EXPECT_EQ(vagus::sanitize_utf8("ok \xC3\xA9"), "ok \xC3\xA9");
  EXPECT_EQ(vagus::sanitize_utf8("a\xFF" "b"), "a\xEF\xBF\xBD" "b");
  EXPECT_TRUE(vagus::valid_utf8(vagus::sanitize_utf8("\xED\xA0\x80\xC0")));
}

}  // namespace
