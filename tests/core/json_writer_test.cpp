// One-line JSON objects: exact bytes of strings, numbers, arrays and nesting.
#include "core/json_writer.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

namespace wts {
namespace {

constexpr JsonNumberFormat kFixed4{true, 4};
constexpr JsonNumberFormat kGeneral5{false, 5};

TEST(JsonWriterTest, StringEscapesQuoteBackslashAndControlCharacters) {
  EXPECT_EQ(JsonString("plain"), "\"plain\"");
  EXPECT_EQ(JsonString(""), "\"\"");
  EXPECT_EQ(JsonString("a\"b\\c/d"), "\"a\\\"b\\\\c/d\"");
  EXPECT_EQ(JsonString("\b\t\n\f\r"), "\"\\u0008\\u0009\\u000a\\u000c\\u000d\"");
  EXPECT_EQ(JsonString(std::string("\x01\x1f\x7f", 3)), "\"\\u0001\\u001f\x7f\"");
  EXPECT_EQ(JsonString(std::string("a\0b", 3)), "\"a\\u0000b\"");
  // An escaped backslash followed by a letter stays two characters, not a control escape.
  EXPECT_EQ(JsonString("\\n"), "\"\\\\n\"");
}

TEST(JsonWriterTest, StringPassesUtf8AndReplacesInvalidBytes) {
  EXPECT_EQ(JsonString("caf\xc3\xa9 \xe2\x82\xac"), "\"caf\xc3\xa9 \xe2\x82\xac\"");
  EXPECT_EQ(JsonString("a\xff"
                       "b"),
            "\"a\xef\xbf\xbd"
            "b\"");
}

TEST(JsonWriterTest, NumbersUseTheFormatAndNullForNonFinite) {
  EXPECT_EQ(JsonNumber(1.5, kFixed4), "1.5000");
  EXPECT_EQ(JsonNumber(-0.00004, kFixed4), "-0.0000");
  EXPECT_EQ(JsonNumber(123456.789, kGeneral5), "1.2346e+05");
  EXPECT_EQ(JsonNumber(0.1, kJsonRoundTrip), "0.10000000000000001");
  EXPECT_EQ(JsonNumber(1e300, kJsonRoundTrip), "1.0000000000000001e+300");
  EXPECT_EQ(JsonNumber(std::numeric_limits<double>::quiet_NaN(), kFixed4), "null");
  EXPECT_EQ(JsonNumber(std::numeric_limits<double>::infinity(), kGeneral5), "null");
  EXPECT_EQ(JsonNumber(-std::numeric_limits<double>::infinity(), kJsonRoundTrip), "null");
  EXPECT_EQ(JsonNumber(1e30, kFixed4), "1000000000000000019884624838656.0000");  // not cut short
}

TEST(JsonWriterTest, ObjectFieldsInOrder) {
  const std::vector<double> q = {0.25, std::numeric_limits<double>::quiet_NaN(), -1};
  const std::string inner = JsonObjectWriter().Number("ms", 2.0, kFixed4).Finish();
  const std::string line = JsonObjectWriter()
                               .String("method", "na\"ive")
                               .Integer("env", 3)
                               .Integer("seed", uint64_t{18446744073709551615u})
                               .Integer("steps", -7L)
                               .Bool("success", false)
                               .Bool("held", true)
                               .Numbers("q", q, kFixed4)
                               .Numbers("none", {}, kFixed4)
                               .Integers("head", {640, 480})
                               .Raw("detail", inner)
                               .Number("x", 0.5, kGeneral5)
                               .Finish();
  EXPECT_EQ(
      line,
      "{\"method\":\"na\\\"ive\",\"env\":3,\"seed\":18446744073709551615,\"steps\":-7,\"success\":false,"
      "\"held\":true,\"q\":[0.2500,null,-1.0000],\"none\":[],\"head\":[640,480],\"detail\":{\"ms\":2.0000},"
      "\"x\":0.5}");
  EXPECT_EQ(JsonObjectWriter().Finish(), "{}");
}

}  // namespace
}  // namespace wts
