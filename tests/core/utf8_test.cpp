// core/utf8.h: the first byte that is not well-formed UTF-8 (RFC 3629) or is a NUL.
#include "core/utf8.h"

#include <gtest/gtest.h>

#include <string>

namespace {

TEST(Utf8, WellFormedTextHasNoInvalidByte) {
  EXPECT_TRUE(wts::IsUtf8(""));
  EXPECT_TRUE(wts::IsUtf8("plain ascii <robot/>"));
  EXPECT_TRUE(wts::IsUtf8("K\xc3\xb6ln \xe2\x82\xac \xf0\x9f\xa4\x96"));  // 2-, 3- and 4-byte sequences
}

TEST(Utf8, NamesTheFirstBadByte) {
  EXPECT_EQ(wts::FirstInvalidUtf8("ab\xde"), 2u);  // a lead byte at the end (truncated)
  EXPECT_EQ(wts::FirstInvalidUtf8("ab\xde"
                                  "c"),
            2u);                                             // a lead byte without its continuation
  EXPECT_EQ(wts::FirstInvalidUtf8("\x80"), 0u);              // a continuation byte alone
  EXPECT_EQ(wts::FirstInvalidUtf8("a\xc0\xaf"), 1u);         // overlong '/'
  EXPECT_EQ(wts::FirstInvalidUtf8("\xe0\x80\xaf"), 0u);      // overlong, 3 bytes
  EXPECT_EQ(wts::FirstInvalidUtf8("x\xed\xa0\x80"), 1u);     // a UTF-16 surrogate
  EXPECT_EQ(wts::FirstInvalidUtf8("\xf4\x90\x80\x80"), 0u);  // above U+10FFFF
  EXPECT_EQ(wts::FirstInvalidUtf8("\xff"), 0u);
  EXPECT_EQ(wts::FirstInvalidUtf8(std::string("ok\0no", 5)), 2u);  // NUL
}

}  // namespace
